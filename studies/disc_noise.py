"""Particle noise of a planet-free Keplerian disc: where the workstation discs' drain comes from.

Docs: docs/stability.md, "Particle noise in the Keplerian disc with the paper's scheme": its table
and docs/img/disc_noise.png.
Command: python studies/disc_noise.py   (also run by `make stress`)

    python studies/disc_noise.py [--n 9000] [--orbits 4] [--jobs 2] [--variants a,b,...]

A planet-free disc, 2-10 AU, Sigma ~ r^-3/4, 0.005 Msun, H/r = 0.05, v_phi with the power-law
pressure correction, and open boundaries far from the edges (1 and 20 AU), so that nothing is
removed and only the flow is watched. Every 1/3 orbit (of 5.2 AU) it records, in 1 AU bands,
the rms radial velocity in units of the local sound speed, rms(v_r) / cs. An inviscid, quiet
disc keeps this ~0.01 (the lattice's own noise); a value ~1 means particle motions as fast as
sound, i.e. a numerical "turbulence" whose transport dwarfs nu0.

Variants (each in its own process, one numba thread; `--jobs` at once):
    reference      nu0 + bulk viscosity + XSPH, 100 neighbours (the paper's scheme)
    pressure       pressure only (no nu, no bulk term, no XSPH)
    reference_4n   the reference at 4 N (h halves)
    reference_mg   the reference + Monaghan-Gingold alpha = 1, beta = 2 (pairwise dissipation)
    reference_hr10 the reference at H/r = 0.1
Writes results/studies/disc_noise.csv, results/studies/disc_noise.png (rms v_r / cs
against radius and time for each variant, and a snapshot of v_r / cs of the reference) and
prints the table of docs/stability.md ("Particle noise in the Keplerian disc").
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))   # the shared _util
import _util  # noqa: E402

BANDS = [(2.0 + k, 3.0 + k) for k in range(8)]     # AU
VARIANTS = {
    "reference": ({}, {}),
    "pressure": ({"viscosity": {"nu": 0.0, "bulk": False, "xsph": False}}, {}),
    "reference_4n": ({}, {"n_factor": 4}),
    "reference_mg": ({"viscosity": {"mg": True, "mg_alpha": 1.0, "mg_beta": 2.0}}, {}),
    "reference_hr10": ({"eos": {"h_over_r": 0.1}}, {}),
}


def config(n, change):
    cfg = {
        "name": "disc_noise",
        "scheme": "paper",   # the study is of the paper's scheme (the default, quiet, holds its edges)
        "disc": {"n_particles": n, "r_in": 2.0, "r_out": 10.0, "mass": 0.005,
                 "boundary_in": 1.0, "boundary_out": 20.0, "pressure_corrected": True},
        "sph": {"n_neighbours": 100},
        "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9},
    }
    for key, sub in change.items():
        cfg.setdefault(key, {}).update(sub)
    return cfg


def worker(args):
    """Run one variant and print its series (JSON) as the last line."""
    import time

    import numpy as np

    from sphcore.config import validate
    from sphcore.simulation import Simulation

    change, n, orbits, snap_at = json.loads(args.cfg_change), args.n, args.orbits, args.snapshot
    cfg = validate(config(n, change))
    h_over_r = cfg["eos"]["h_over_r"]
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    rows, snapshot = [], None
    t0 = time.process_time()
    samples = int(round(3 * orbits))
    for k in range(1, samples + 1):
        t_orb = k / 3.0
        while sim.t < t_orb * sim.params.output.time_unit:
            sim.step()
        gas, b = sim.gas, sim.bodies
        x, y = gas.x - b.x[0], gas.y - b.y[0]
        r = np.hypot(x, y)
        cs = h_over_r * np.sqrt(sim.params.m_star / r)
        vr_cs = (gas.vx * x + gas.vy * y) / r / cs
        for lo, hi in BANDS:
            sel = (r >= lo) & (r < hi)
            rows.append({"orbit": round(t_orb, 3), "r_lo": lo, "r_hi": hi,
                         "rms_vr_over_cs": float(np.sqrt(np.mean(vr_cs[sel] ** 2))) if sel.any() else float("nan")})
        if snapshot is None and t_orb >= snap_at - 1e-9:
            snapshot = {"orbit": round(t_orb, 3), "x": x.tolist(), "y": y.tolist(), "vr_cs": vr_cs.tolist()}
    _util.emit({"rows": rows, "steps": sim.step_count, "cpu_s": time.process_time() - t0,
                "snapshot": snapshot})


def run(name, n, orbits):
    change, opts = VARIANTS[name]
    n_run = n * opts.get("n_factor", 1)
    res = _util.run_worker(Path(__file__).resolve(), ["--cfg-change", json.dumps(change), "--n", str(n_run),
                                             "--orbits", str(orbits), "--snapshot", "2"], threads=1)
    print(f"  {name}: N = {n_run}, {res['steps']} steps, {res['cpu_s']:.0f} s CPU", flush=True)
    return name, n_run, res


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = list(results)
    fig, axes = plt.subplots(1, len(names) + 1, figsize=(3.6 * (len(names) + 1), 3.6), constrained_layout=True)
    mid = [0.5 * (lo + hi) for lo, hi in BANDS]
    for ax, name in zip(axes, names):
        n_run, res = results[name]
        orbits = sorted({row["orbit"] for row in res["rows"]})
        cmap = plt.get_cmap("viridis")
        for k, t in enumerate(orbits):
            if k % 2:
                continue
            vals = [row["rms_vr_over_cs"] for row in res["rows"] if row["orbit"] == t]
            ax.semilogy(mid, vals, "o-", ms=3, color=cmap(k / max(1, len(orbits) - 1)), label=f"{t:.2f}")
        ax.set_ylim(3e-3, 3)
        ax.set_xlabel("r [AU]")
        ax.set_title(f"{name} (N = {n_run})", fontsize=9)
    axes[0].set_ylabel("rms $v_r$ / $c_s$")
    axes[0].legend(title="orbits of 5.2 AU", fontsize=7, title_fontsize=7)
    snap = results["reference"][1]["snapshot"] if "reference" in results else results[names[0]][1]["snapshot"]
    ax = axes[-1]
    sc = ax.scatter(snap["x"], snap["y"], c=np.clip(snap["vr_cs"], -1, 1), s=1, cmap="RdBu", vmin=-1, vmax=1)
    ax.set_xlim(-6, 6)
    ax.set_ylim(-6, 6)
    ax.set_aspect(1)
    ax.set_xlabel("x [AU]")
    ax.set_title(f"reference, $v_r/c_s$ at {snap['orbit']} orbits", fontsize=9)
    fig.colorbar(sc, ax=ax, shrink=0.8)
    fig.savefig(path, dpi=110)
    print(f"wrote {Path(path).relative_to(_util.ROOT)}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--cfg-change", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--snapshot", type=float, default=2.0, help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, default=9000, help="particles of the base disc")
    ap.add_argument("--orbits", type=float, default=4.0, help="simulated time [orbits of 5.2 AU]")
    ap.add_argument("--jobs", type=int, default=2, help="variants run at once")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated, of: " + ", ".join(VARIANTS))
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        ap.error(f"--variants: unknown {unknown}; choose from {list(VARIANTS)}")
    names.sort(key=lambda v: -VARIANTS[v][1].get("n_factor", 1))     # the longest first
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        done = list(pool.map(lambda v: run(v, args.n, args.orbits), names))
    results = {name: (n_run, res) for name, n_run, res in sorted(done, key=lambda d: list(VARIANTS).index(d[0]))}
    rows = [{"variant": name, "n": n_run, **row} for name, (n_run, res) in results.items() for row in res["rows"]]
    _util.write_csv("disc_noise.csv", rows, out=_util.STUDIES)
    plot(results, _util.STUDIES / "disc_noise.png")
    t_show = sorted({row["orbit"] for row in rows})
    t_show = [t for t in t_show if abs(t * 3 - round(t * 3)) < 1e-6 and round(t * 3) % 3 == 0] or t_show[-1:]
    print("\nrms v_r / cs in 1 AU bands (a quiet disc: ~0.01)\n")
    print("| variant | N | orbit | " + " | ".join(f"{lo:.0f}-{hi:.0f} AU" for lo, hi in BANDS) + " |")
    print("|---|---|---|" + "---|" * len(BANDS))
    for name, (n_run, res) in results.items():
        for t in t_show:
            vals = [row["rms_vr_over_cs"] for row in res["rows"] if row["orbit"] == t]
            print(f"| {name} | {n_run} | {t:g} | " + " | ".join(f"{v:.2f}" if math.isfinite(v) else "-" for v in vals) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
