"""Cost of the held annuli (`disc.buffer`) in a late state of a run, where the planet has
accreted most of the disc (a few hundred disc particles, ~2,000 held ones).

    python benchmarks/held_annuli.py --restart FILE [--params PARAMS] [--years 200]
                                     [--baseline REV] [--profile-years 50]

FILE: a restart file of a run with held annuli (params.yaml beside it unless --params).
Prints
  - the per-pass wall times per step of the current code (the `timer` of `evaluate`, as in
    benchmarks/step.py), the number of evaluations per step that are full (every row, at the
    synchronisation points) and partial (individual steps), and the active rows of each kind
    (disc, held) per step;
  - the wall and CPU seconds of the same restart continued for --years of simulated time with
    the baseline revision (--baseline, default HEAD: the code before an uncommitted change; give
    the commit before the change once it is committed) and with the current code, in one
    process, one step of each in turn, and their ratio (then --repeat - 1 whole runs of each);
  - the agreement of the two end states on the disc particles (matched by pid): the max
    relative difference of the positions |dr| / r and of Sigma, h, vx, vy, and whether the
    particle sets are the same.
Runs with NUMBA_NUM_THREADS as set in the environment (1 for the figures in the commit).

Caveat (measured): with both packages in one process the dispatch of the current code's numba
functions took the slow typeof path (32,000 Python-level typeof calls in 100 steps, absent in
a process with one package), so the in-process ratio came out 0.99x while separate processes,
one after the other, gave 12.68 s -> 9.32 s wall (1.36x) for the same 200 yr of the late
migration_growing state. Trust the end-state agreement from here; time the two codes in
separate processes (PYTHONPATH=<tree> python -c ... `advance`) for the speed-up.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402
from step import baseline_package  # noqa: E402

PASSES = ("reorder", "leaf_candidates", "leaf_neighbours", "leaf_density", "leaf_gradient", "shear_tensor",
          "leaf_force", "gas_accel_from_bodies", "particle_timesteps")


def load(package, restart, params):
    import importlib
    cli_io = importlib.import_module(f"{package}.io")
    config = importlib.import_module(f"{package}.config")
    simulation = importlib.import_module(f"{package}.simulation")
    cfg = config.load_config(params)
    return simulation.Simulation.from_dataset(cli_io.read_verified(restart), cfg, log=lambda m: None)


def advance(sim, years):
    """Steps until `years` of simulated time (output.time_unit) have passed; wall seconds, steps
    (and the CPU seconds in advance.cpu: on a loaded machine the wall time of one thread
    varies by +-30 % between runs, its CPU time less)."""
    t_end = sim.t + years * sim.params.output.time_unit
    s0 = sim.step_count
    w0, c0 = time.perf_counter(), time.process_time()
    while sim.t < t_end and sim.gas.n:
        sim.step()
        sim.recorder.due(sim)
    advance.cpu = time.process_time() - c0
    return time.perf_counter() - w0, sim.step_count - s0


def profile(restart, params, years):
    """Per-pass wall times per step, full and partial evaluations, active rows by kind."""
    sim = load("sphcore", restart, params)
    advance(sim, min(years, 5.0))   # compile / warm up
    t = _util.Timer()
    count = {"full": 0, "partial": 0, "active_disc": 0, "active_held": 0}

    def timed(name, f, *a, **k):
        return t.time(name, f, *a, **k) if name in PASSES else f(*a, **k)
    plain = sim.evaluate

    def evaluate(vx, vy, sigma, active=None):
        held = sim.gas.buffer != 0
        if active is None or active.all():
            count["full"] += 1
            act = np.ones(sim.gas.n, dtype=bool)
        else:
            count["partial"] += 1
            act = active
        count["active_held"] += int(np.count_nonzero(act & held))
        count["active_disc"] += int(np.count_nonzero(act & ~held))
        return t.time("evaluate", plain, vx, vy, sigma, active)
    sim.timer, sim.evaluate = timed, evaluate
    n0 = sim.gas.n
    held = int(np.count_nonzero(sim.gas.buffer))
    wall, steps = t.time("step", advance, sim, years)
    steps = max(steps, 1)
    print(f"state: {n0 - held} disc + {held} held particles at step {sim.step_count - steps}; "
          f"{steps} steps in {wall:.2f} s ({steps / wall:.1f} steps/s, {n0 * steps / wall:.3g} particle-steps/s)")
    print(f"evaluations per step: {count['full'] / steps:.2f} full, {count['partial'] / steps:.2f} partial; "
          f"active rows per step: {count['active_disc'] / steps:.1f} disc, {count['active_held'] / steps:.1f} held")
    print("ms per step:  " + "  ".join(f"{k} {1e3 * t.wall.get(k, 0.0) / steps:.3f}"
                                       for k in ("step", "evaluate") + PASSES))
    rest = t.wall["step"] - t.wall["evaluate"]
    inside = t.wall["evaluate"] - sum(t.wall.get(k, 0.0) for k in PASSES if k != "particle_timesteps")
    print(f"  outside evaluate: {1e3 * rest / steps:.3f} ms; evaluate outside the timed passes: "
          f"{1e3 * inside / steps:.3f} ms")


def disc_state(sim):
    g = sim.gas
    own = g.buffer == 0
    return {k: getattr(g, k)[own].copy() for k in ("pid", "x", "y", "vx", "vy", "sigma", "h")}, sim.t


def agreement(a, b):
    (sa, ta), (sb, tb) = a, b
    same = np.array_equal(np.sort(sa["pid"]), np.sort(sb["pid"]))
    common, ia, ib = np.intersect1d(sa["pid"], sb["pid"], return_indices=True)
    out = {"same_particles": bool(same), "n_disc": (sa["pid"].size, sb["pid"].size), "same_time": ta == tb}
    r = np.hypot(sa["x"][ia], sa["y"][ia])
    dr = np.hypot(sa["x"][ia] - sb["x"][ib], sa["y"][ia] - sb["y"][ib])
    out["pos"] = float(np.max(dr / r)) if common.size else 0.0
    for k in ("sigma", "h"):
        out[k] = float(np.max(np.abs(sa[k][ia] - sb[k][ib]) / np.abs(sa[k][ia]))) if common.size else 0.0
    v = np.hypot(sa["vx"][ia], sa["vy"][ia])
    dv = np.hypot(sa["vx"][ia] - sb["vx"][ib], sa["vy"][ia] - sb["vy"][ib])
    out["vel"] = float(np.max(dv / v)) if common.size else 0.0
    return out


def compare(restart, params, years, baseline, repeat):
    """Both codes from the same restart, stepped alternately (one step of each in turn: the
    dynamics are the same, so are their steps), with the wall and CPU seconds of each step
    summed per code: drifts of the machine's speed (a loaded machine's share of a core varies by
    +-30 % over minutes) fall on both alike. Then whole runs, one after the other (--repeat)."""
    path = baseline_package(baseline)
    sys.path.insert(0, str(path))
    labels = (("sphcore_baseline", "baseline"), ("sphcore", "current"))
    for pkg, lab in labels:   # compile / warm up both first
        advance(load(pkg, restart, params), 2.0)
    sims = {lab: load(pkg, restart, params) for pkg, lab in labels}
    t = _util.Timer()
    t_end = sims["current"].t + years * sims["current"].params.output.time_unit
    while any(s.t < t_end and s.gas.n for s in sims.values()):
        for lab, sim in sims.items():
            if sim.t < t_end and sim.gas.n:
                t.time(lab, sim.step)
                sim.recorder.due(sim)
    steps = {lab: sim.step_count for lab, sim in sims.items()}
    wb, wc, cb, cc = t.wall["baseline"], t.wall["current"], t.cpu["baseline"], t.cpu["current"]
    print(f"alternated steps, {years:g} yr ({steps['baseline'] - steps['current']} steps apart at the end): "
          f"baseline ({baseline}) {wb:.2f} s wall {cb:.2f} s CPU, current (working tree) {wc:.2f} s wall "
          f"{cc:.2f} s CPU: speed-up {wb / wc:.2f}x wall, {cb / cc:.2f}x CPU (load {_util.load_average():.2f})",
          flush=True)
    ends = {lab: disc_state(sim) for lab, sim in sims.items()}
    for rep in range(repeat - 1):
        for pkg, lab in labels:
            sim = load(pkg, restart, params)
            wall, n_steps = advance(sim, years)
            print(f"{lab:9s} alone: {years:g} yr, {n_steps} steps in {wall:.2f} s wall, {advance.cpu:.2f} s CPU "
                  f"(load {_util.load_average():.2f})", flush=True)
    ag = agreement(ends["baseline"], ends["current"])
    print(f"end states (disc particles): same particles {ag['same_particles']} {ag['n_disc']}, same time "
          f"{ag['same_time']}; max relative difference: position {ag['pos']:.3g}, velocity {ag['vel']:.3g}, "
          f"Sigma {ag['sigma']:.3g}, h {ag['h']:.3g}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--restart", required=True)
    ap.add_argument("--params", default="")
    ap.add_argument("--years", type=float, default=200.0)
    ap.add_argument("--profile-years", type=float, default=50.0)
    ap.add_argument("--baseline", default="HEAD")
    ap.add_argument("--repeat", type=int, default=1, help="1 + whole runs of each after the alternated one")
    ap.add_argument("--skip", choices=("profile", "compare"), default=None)
    a = ap.parse_args()
    params = a.params or str(Path(a.restart).parent / "params.yaml")
    if a.skip != "profile":
        profile(a.restart, params, a.profile_years)
    if a.skip != "compare":
        compare(a.restart, params, a.years, a.baseline, a.repeat)


if __name__ == "__main__":
    main()
