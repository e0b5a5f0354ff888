"""Where an individual-timestep gap run spends its CPU: per rung, per radius, and with the
default scheme's parts switched off one at a time.

    NUMBA_NUM_THREADS=1 python benchmarks/rung_cost.py [--n 16000] [--orbits 2,8] [--variants default,no_held,...]

The reference gap of `studies/grid_gap.py` (a fixed Jupiter at 5.2 AU that does not accrete,
h/r 0.05, 60 neighbours, individual timesteps), run from t = 0 to the second number of --orbits
and measured from the first (the early gap; the cost per orbit changes as the gap opens). Every
force evaluation is timed (process CPU) with the particles it evaluates for (the active ones:
those whose step ends at that tick). An evaluation's CPU is shared equally among its active
particles, which attributes it to their rungs (step dt_max / 2^k) and to their radii. Prints,
per variant: CPU per orbit, the share inside the evaluations, evaluations and particle updates
per orbit, a linear fit of an evaluation's CPU against its active particles (a fixed cost and
one per particle) and the share of the small evaluations (< 1 % of the particles active); the
share of CPU and of particles on each rung; the share of CPU by radius (held annuli apart). Variants:

  default      the default scheme (reconstructed-jump viscosity, damping zones, held annuli)
  no_held      without held annuli (disc.buffer 0)
  no_damping   without the wave-damping zones (disc.damping_in / damping_out 0)
  no_rav       without the reconstructed-jump viscosity (viscosity.rav false)
  paper        the paper's scheme (scheme: paper)
  mfm          the meshless finite-mass scheme (scheme: mfm), the `figures` gap group's
  mfm_graded   mfm on the graded disc with the conveyor inner edge (disc.max_h_over_H 0.6,
               keplerian zone targets, disc.inner_edge conveyor); give it its own --n (88000)

One process; the variants run one after the other (compare their CPU with the machine's load
in mind; the shares within a run do not depend on it). Recorded in docs/performance.md ("Where
an individual-step run spends its CPU").
"""
import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "studies"))

VARIANTS = {"default": {}, "no_held": {"disc": {"buffer": 0.0}},
            "no_damping": {"disc": {"damping_in": 0.0, "damping_out": 0.0}},
            "no_rav": {"viscosity": {"rav": False}}, "paper": {"scheme": "paper"}, "mfm": {"scheme": "mfm"},
            "mfm_graded": {"scheme": "mfm", "disc": {"max_h_over_H": 0.6, "damping_interpolation": "keplerian",
                                                     "inner_edge": "conveyor"}}}
RADII = (1.0, 2.0, 3.0, 4.5, 6.0, 7.5, 10.0)   # AU: the bins of the CPU-by-radius table


def measure(name, n, orbits):
    import numpy as np

    import grid_gap
    from sphcore.simulation import Simulation
    sim = Simulation.from_config(grid_gap.config(n, 60, 1, VARIANTS[name]), log=lambda m: None)
    unit = sim.params.output.time_unit
    t_start, t_end = orbits[0] * unit, orbits[1] * unit
    n_rung = 32
    cpu_rung = np.zeros(n_rung)
    count_rung = np.zeros(n_rung)
    cpu_radius = np.zeros(len(RADII))   # len(RADII) - 1 radial bins, the last entry: held annuli
    totals = {"eval_cpu": 0.0, "evals": 0, "updates": 0}
    per_eval = []   # (active particles, CPU s) of every evaluation measured
    evaluate = sim.evaluate

    def timed(vx, vy, sigma, active=None):
        c0 = time.process_time()
        out = evaluate(vx, vy, sigma, active)
        dt = time.process_time() - c0
        if sim.t < t_start:
            return out
        gas = sim.gas
        rows = np.ones(gas.n, bool) if active is None else active.astype(bool)
        k = int(rows.sum())
        if k == 0:
            return out
        share = dt / k
        per_eval.append((k, dt))
        totals["eval_cpu"] += dt
        totals["evals"] += 1
        totals["updates"] += k
        rung = gas.rung[rows] if gas.rung is not None else np.zeros(k, np.int64)
        np.add.at(cpu_rung, np.minimum(rung, n_rung - 1), share)
        np.add.at(count_rung, np.minimum(rung, n_rung - 1), 1)
        held = gas.buffer[rows] != 0 if gas.buffer is not None else np.zeros(k, bool)
        r = np.hypot(gas.x[rows], gas.y[rows])
        b = np.clip(np.searchsorted(RADII, r) - 1, 0, len(RADII) - 2)
        np.add.at(cpu_radius, np.where(held, len(RADII) - 1, b), share)
        return out

    sim.evaluate = timed
    while sim.t < t_start:
        sim.step()
    c0 = time.process_time()
    while sim.t < t_end:
        sim.step()
    cpu = time.process_time() - c0
    span = (sim.t - t_start) / unit
    k, t = np.array(per_eval, float).T
    fixed, per_particle = np.linalg.lstsq(np.vstack([np.ones_like(k), k]).T, t, rcond=None)[0]
    small = k < 0.01 * sim.gas.n
    return {"fixed_ms": 1e3 * fixed, "per_particle_us": 1e6 * per_particle, "evals": k.size,
            "small_share": float(t[small].sum() / t.sum()), "small_evals": int(small.sum()),
            "name": name, "n": sim.gas.n, "cpu_orbit": cpu / span, "eval_share": totals["eval_cpu"] / cpu,
            "evals_orbit": totals["evals"] / span, "updates_orbit": totals["updates"] / span,
            "cpu_rung": cpu_rung / max(cpu_rung.sum(), 1e-300), "count_rung": count_rung / max(count_rung.sum(), 1),
            "cpu_radius": cpu_radius / max(cpu_radius.sum(), 1e-300)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=16000)
    ap.add_argument("--orbits", default="2,8", help="measure from,to (orbits at 5.2 AU)")
    ap.add_argument("--variants", default="default,no_held,no_damping,no_rav,paper")
    a = ap.parse_args()
    orbits = tuple(float(v) for v in a.orbits.split(","))
    if len(orbits) != 2 or not 0 <= orbits[0] < orbits[1]:
        raise SystemExit(f"--orbits: give FROM,TO with 0 <= FROM < TO, got {a.orbits}")
    names = a.variants.split(",")
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"--variants: unknown {', '.join(unknown)}; known: {', '.join(VARIANTS)}")
    results = []
    for name in names:
        res = measure(name, a.n, orbits)
        results.append(res)
        print(f"{name}: {res['cpu_orbit']:.2f} s CPU per orbit ({res['eval_share']:.0%} in the evaluations), "
              f"{res['evals_orbit']:.0f} evaluations and {res['updates_orbit']:.3g} particle updates per orbit, "
              f"{res['n']} particles at the end; an evaluation costs {res['fixed_ms']:.2f} ms + "
              f"{res['per_particle_us']:.2f} us per active particle (fit over {res['evals']}); the "
              f"{res['small_evals']} that update < 1 % of the particles take {res['small_share']:.0%} of the "
              f"evaluations' CPU", flush=True)
    rungs = sorted({k for r in results for k in range(r["cpu_rung"].size) if r["count_rung"][k] > 0})
    print("\n| variant | CPU s per orbit | in evaluations | evaluations per orbit | particle updates per orbit | "
          + " | ".join(f"rung {k}: CPU / particles" for k in rungs) + " |")
    print("|" + "---|" * (5 + len(rungs)))
    for r in results:
        print(f"| {r['name']} | {r['cpu_orbit']:.2f} | {r['eval_share']:.0%} | {r['evals_orbit']:.0f} | "
              f"{r['updates_orbit']:.3g} | " + " | ".join(f"{r['cpu_rung'][k]:.0%} / {r['count_rung'][k]:.0%}"
                                                         for k in rungs) + " |")
    labels = [f"{lo:g}-{hi:g} AU" for lo, hi in zip(RADII[:-1], RADII[1:])] + ["held annuli"]
    print("\n| variant | " + " | ".join(labels) + " |")
    print("|" + "---|" * (1 + len(labels)))
    for r in results:
        print(f"| {r['name']} | " + " | ".join(f"{v:.0%}" for v in r["cpu_radius"]) + " |")
    print(f"\n1-minute load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
