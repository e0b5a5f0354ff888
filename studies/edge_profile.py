"""A planet-free disc's surface density next to its inner edge against the 1D viscous disc.

Docs: docs/stability.md, "The conveyor edge".

    python studies/edge_profile.py RESTART.nc [RESTART2.nc ...] [--r-max 2.5] [--dr 0.1] [--plot FILE.png]

For each restart file (`quiet_disc.py --checkpoint DIR`, or a run's own), the azimuthal mass
of the disc's own particles (the held annuli left out) in radial bins of --dr from disc.r_in
to --r-max, as Sigma / Sigma_0, beside the 1D disc of the same problem at the same time
(`sphcore.viscous1d`: the run's disc, nu and zero-torque edges at its boundaries), and the mass
each has lost from inside r (M(<r, t) - M_0(<r), in units of the initial disc mass). Where the
particle disc keeps more of Sigma_0 at the edge than the 1D disc, its edge holds back the flow
that its viscosity drives; where it keeps less with nu = 0 (the 1D disc then keeps Sigma_0),
the edge drains on its own. Below each table: the rms of Sigma_particles / Sigma_1D - 1 over
the bins from r_in + 0.3 AU to --r-max (the disc's rings away from the edge itself); the last
column, the mass-weighted v_phi / v_K - 1, shows whether a ring is in pressure balance. --plot
draws every file's Sigma / Sigma_0 (solid) and its 1D disc's (dashed) against r.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sphcore import viscous1d  # noqa: E402


RING_FROM = 0.3   # AU beyond r_in where ring_rms starts: the edge's own deficit is left out


def ring_rms(rows, dr):
    """(r_from, rms): r_from = r_in + RING_FROM, and the rms of Sigma_particles / Sigma_1D - 1
    over the bins (of width dr, centres rows[:, 0]) whose inner edge is at r_from or beyond."""
    r_from = rows[0, 0] - 0.5 * dr + RING_FROM
    far = rows[:, 0] - 0.5 * dr >= r_from - 1e-9
    return r_from, float(np.sqrt(np.mean((rows[far, 1] / rows[far, 2] - 1.0) ** 2)))


def profile(path, r_max, dr, n_cells=1600):
    """(header line, rows (r, Sigma/Sigma_0 particles, 1D, lost from inside r particles, 1D,
    the particles' mass-weighted v_phi / v_K - 1 about the star), label)."""
    import xarray as xr
    from sphcore.simulation import Simulation
    with xr.open_dataset(path) as ds:
        ds.load()
    sim = Simulation.from_dataset(ds, log=lambda msg: None)
    problem = viscous1d.problem_from_config(sim.cfg)
    sol = viscous1d.solve(problem, [sim.t], n_cells=n_cells)
    g, b = sim.gas, sim.bodies
    x, y, vx, vy, m = g.own("x", "y", "vx", "vy", "m")
    dx, dy = x - b.x[0], y - b.y[0]
    r = np.hypot(dx, dy)
    v_phi = (dx * (vy - b.vy[0]) - dy * (vx - b.vx[0])) / r
    d = sim.cfg["disc"]
    edges = np.arange(d["r_in"], r_max + 0.5 * dr, dr)
    mid = 0.5 * (edges[1:] + edges[:-1])
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    m0 = sim.mass_initial
    mass = np.histogram(r, edges, weights=m)[0]
    l_mass = np.histogram(r, edges, weights=m * v_phi / np.sqrt(sim.params.m_star / r))[0]
    sigma0 = problem.sigma0(mid)
    cell_mass = sol.sigma[-1] * np.pi * (sol.r_edges[1:] ** 2 - sol.r_edges[:-1] ** 2)
    inside_1d = np.array([cell_mass[sol.r_edges[1:] <= e + 1e-12].sum() for e in edges[1:]]) / sol.mass0
    inside_0 = np.cumsum(sigma0 * area) / m0
    rows = np.column_stack([mid, mass / area / sigma0, np.interp(mid, sol.r, sol.sigma[-1]) / sigma0,
                            inside_0 - np.cumsum(mass) / m0, inside_0 - inside_1d,
                            l_mass / np.where(mass > 0.0, mass, np.nan) - 1.0])
    orbits, nu = sim.t / sim.params.output.time_unit, sim.cfg["viscosity"]["nu"]
    head = (f"{Path(path).name}: t = {orbits:.2f} orbits, nu = {nu:g} cm^2/s, inner edge {d['inner_edge']}; "
            f"lost through r_in: particles {sim.ledger.lost_inner / m0:.5f}, 1D {sol.mass_in[-1] / sol.mass0:.5f}")
    label = f"nu {nu:g} cm^2/s, {orbits:.0f} orbits"
    return head, rows, label


def plot(curves, path):
    """Sigma / Sigma_0 of the particles (solid) and of the 1D disc (dashed) against r, one colour
    per restart file."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for k, (label, rows) in enumerate(curves):
        colour = f"C{k % 10}"
        ax.plot(rows[:, 0], rows[:, 1], "-", color=colour, label=label)
        ax.plot(rows[:, 0], rows[:, 2], "--", color=colour, lw=0.8)
    ax.axhline(1.0, color="0.6", lw=0.5)
    ax.set_xlabel("r [AU]")
    ax.set_ylabel(r"$\Sigma / \Sigma_0$ (dashed: the 1D disc)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("restart", nargs="+")
    ap.add_argument("--r-max", type=float, default=2.5, help="outer end of the table [AU]")
    ap.add_argument("--dr", type=float, default=0.1, help="bin width [AU]")
    ap.add_argument("--plot", default=None, help="a PNG of the profiles")
    args = ap.parse_args(argv)
    curves = []
    for path in args.restart:
        head, rows, label = profile(path, args.r_max, args.dr)
        curves.append((label, rows))
        print(head)
        print("| r [AU] | Sigma/Sigma_0 particles | 1D | lost from inside r, particles | 1D | v_phi/v_K - 1, particles |")
        print("|---|---|---|---|---|---|")
        for r, sp, s1, lp, l1, dv in rows:
            print(f"| {r:.2f} | {sp:.3f} | {s1:.3f} | {lp:.5f} | {l1:.5f} | {dv:+.5f} |")
        r_from, rms = ring_rms(rows, args.dr)
        print(f"rms of Sigma / Sigma_1D - 1 beyond {r_from:.2f} AU: {rms:.3f}")
        print()
    if args.plot:
        plot(curves, args.plot)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
