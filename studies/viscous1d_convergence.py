"""The 1D viscous disc (sphcore.viscous1d): its convergence against the analytic solutions, and the
mass the reference disc loses through its open edges, the reference for the particle disc's
boundaries.

Command: python studies/viscous1d_convergence.py [--params params/reference.yaml] [--cells 1600]

It prints
- the convergence table: for 100-1600 cells the mass-weighted L1 error of the cell averages
  against the Lynden-Bell & Pringle ring (R0 = 1, from tau0 = 0.02 at tau = 0.05, 0.1, 0.2; zero
  torque at r_in = 1e-6 R0, r_out = 4 R0) and against the constant-nu similarity solution
  (`viscous1d.similarity_sigma`, r1 = 1, from T = 1 at T = 2, 4; zero torque at r_in = 1e-10 r1,
  r_out = 10 r1), each with the observed order log2(e(N/2) / e(N)). Both solutions have zero
  torque at the origin; zero torque at r_in instead lowers nu Sigma by a factor
  1 - (r_in/r)^1/2 near the inner edge, an error floor independent of the cells (with the
  tests' r_in = 1e-4 R0 the ring's order at tau = 0.2 falls to 1.7 from 800 to 1600 cells and to
  1.2 from 1600 to 3200);
- for the run of --params with zero-torque edges and nu = 0, 1, 2, 4 times its viscosity.nu: the
  fractions of the initial mass lost through the inner and the outer edge at 20, 50, 100 orbits
  (its output.time_unit) on --cells cells;
- the convergence of those fractions with the cell count (100-6400 cells, n_steps = 4 cells): each
  N's largest relative deviation from the Richardson extrapolation of 3200 and 6400 cells
  (second order), and the fewest cells that give every fraction to 0.1 %. (With 1 or 16 steps
  per cell instead of 4 the fractions change by < 1e-6; nu enters only as nu t, so 2 nu0 at 50
  orbits repeats nu0 at 100.) About 35 s on one core.
"""
import argparse

import numpy as np

from sphcore import config, units, viscous1d
from sphcore.analytic import viscous_ring_sigma
from sphcore.viscous1d import Problem, l1_error, similarity_sigma, solve

CELLS = (100, 200, 400, 800, 1600)
LOSS_CELLS = (100, 200, 400, 800, 1600, 3200, 6400)
TIMES = (20.0, 50.0, 100.0)
NU_FACTORS = (0.0, 1.0, 2.0, 4.0)
NU = 1.0 / 12.0     # R0 = r1 = 1: tau = t + tau0, t_s = 1
TAU0, TAUS = 0.02, (0.05, 0.1, 0.2)
BIG_TS = (2.0, 4.0)


def analytic_errors(n_cells):
    """L1 errors against the ring at TAUS and against the similarity solution at BIG_TS."""
    ring = Problem(1e-6, 4.0, NU, lambda r: viscous_ring_sigma(r, TAU0), (0.0, np.inf))
    sol = solve(ring, [tau - TAU0 for tau in TAUS], n_cells)
    errors = [l1_error(sol, lambda r, tau=tau: viscous_ring_sigma(r, tau), k) for k, tau in enumerate(TAUS)]
    similar = Problem(1e-10, 10.0, NU, lambda r: similarity_sigma(r, 0.0, NU, 1.0, 1.0), (0.0, np.inf))
    sol = solve(similar, [big_t - 1.0 for big_t in BIG_TS], n_cells)
    errors += [l1_error(sol, lambda r, t=t - 1.0: similarity_sigma(r, t, NU, 1.0, 1.0), k)
               for k, t in enumerate(BIG_TS)]
    return np.array(errors)


def convergence_table():
    heads = [f"ring tau={tau:g}" for tau in TAUS] + [f"similar T={t:g}" for t in BIG_TS]
    print("L1 error of the cell averages (observed order)")
    print(f"{'cells':>6} " + " ".join(f"{h:>17}" for h in heads))
    previous = None
    for n in CELLS:
        e = analytic_errors(n)
        order = np.log2(previous / e) if previous is not None else np.full(e.size, np.nan)
        print(f"{n:6d} " + " ".join(f"{x:10.3e} ({o:4.2f})" if np.isfinite(o) else f"{x:10.3e}       "
                                    for x, o in zip(e, order)))
        previous = e


def edge_losses(cfg, n_cells):
    """{nu factor: (fraction lost through r_in, through r_out), each at TIMES}."""
    t = viscous1d.code_times(cfg, TIMES)
    out = {}
    for f in NU_FACTORS:
        sol = solve(viscous1d.problem_from_config(cfg, nu_factor=f), t, n_cells)
        out[f] = (sol.mass_in / sol.mass0, sol.mass_out / sol.mass0)
    return out


def loss_tables(cfg, n_cells):
    unit = cfg["output"]["time_unit"]
    nu0 = cfg["viscosity"]["nu"]
    p = viscous1d.problem_from_config(cfg)
    print(f"\n{cfg['name']}: disc {cfg['disc']['r_in']:g}-{cfg['disc']['r_out']:g} AU, domain {p.r_in:g}-{p.r_out:g} AU, "
          f"zero-torque edges, nu0 = {nu0:.3g} cm^2/s, one {unit[:-1]} = "
          f"{units.code_to_years(viscous1d.code_times(cfg, 1.0)):.4g} yr")
    print(f"fraction of the initial mass lost through each edge, {n_cells} cells")
    print(f"{'nu':>6} " + " ".join(f"{'in ' + format(t, 'g'):>9}" for t in TIMES)
          + "  " + " ".join(f"{'out ' + format(t, 'g'):>9}" for t in TIMES) + "  " + " ".join(
              f"{'both ' + format(t, 'g'):>9}" for t in TIMES))
    for f, (lost_in, lost_out) in edge_losses(cfg, n_cells).items():
        print(f"{f:4g}nu0 " + " ".join(f"{x:9.5f}" for x in lost_in) + "  " + " ".join(f"{x:9.5f}" for x in lost_out)
              + "  " + " ".join(f"{x:9.5f}" for x in lost_in + lost_out))

    print("\nconvergence with the cell count: largest relative deviation from the extrapolation "
          f"(4 f_{LOSS_CELLS[-1]} - f_{LOSS_CELLS[-2]}) / 3 over the 3 times")
    runs = {n: edge_losses(cfg, n) for n in LOSS_CELLS}
    exact = {f: [(4.0 * runs[LOSS_CELLS[-1]][f][e] - runs[LOSS_CELLS[-2]][f][e]) / 3.0 for e in (0, 1)]
             for f in NU_FACTORS[1:]}
    print(f"{'cells':>6} " + " ".join(f"{format(f, 'g') + 'nu0 ' + e:>10}" for f in NU_FACTORS[1:] for e in ("in", "out")))
    worst = {}
    for n in LOSS_CELLS:
        dev = [np.max(np.abs(runs[n][f][e] / exact[f][e] - 1.0)) for f in NU_FACTORS[1:] for e in (0, 1)]
        worst[n] = max(dev)
        print(f"{n:6d} " + " ".join(f"{d:10.2e}" for d in dev))
    enough = min(n for n in LOSS_CELLS if all(worst[m] < 1e-3 for m in LOSS_CELLS if m >= n))
    print(f"every fraction to 0.1 % from {enough} cells on (largest deviation there {worst[enough]:.1e})")
    print(f"extrapolated nu0 fractions: in {' '.join(f'{x:.5f}' for x in exact[1.0][0])}, "
          f"out {' '.join(f'{x:.5f}' for x in exact[1.0][1])}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--params", default="params/reference.yaml", help="the run's parameter file")
    p.add_argument("--cells", type=int, default=1600, help="cells of the edge-loss table (default 1600)")
    args = p.parse_args()
    convergence_table()
    loss_tables(config.load_config(args.params), args.cells)


if __name__ == "__main__":
    main()
