"""Cost of the held annuli (`disc.buffer`) in a late state of a run, where the planet has
accreted most of the disc (a few hundred disc particles, ~2,000 held ones).

    python benchmarks/held_annuli.py --restart FILE [--params PARAMS] [--years 200]
                                     [--baseline REV] [--profile-years 50] [--repeat 2]

FILE: a restart file of a run with held annuli (params.yaml beside it unless --params).
Prints
  - the per-pass wall times per step of the current code (the `timer` of `evaluate`, as in
    benchmarks/step.py), the number of evaluations per step that are full (every row, at the
    synchronisation points) and partial (individual steps), and the active rows of each kind
    (disc, held) per step;
  - the wall and CPU seconds of the same restart continued for --years of simulated time with
    the baseline revision (--baseline, default HEAD: the code before an uncommitted change; give
    the commit before the change once it is committed) and with the current code, each in a
    process of its own, --repeat rounds of baseline then current, and their ratios;
  - the agreement of the two end states on the disc particles (matched by pid): the max
    relative difference of the positions |dr| / r and of Sigma, h, vx, vy, and whether the
    particle sets are the same.
Runs with NUMBA_NUM_THREADS as set in the environment (1 for the figures in the commit).

Each code runs in its own process because, with both packages in one process, the dispatch of
the current code's numba functions took the slow typeof path (32,000 Python-level typeof calls
in 100 steps, absent with one package), and an in-process ratio came out 0.99x where separate
processes gave 12.68 s -> 9.32 s wall (1.36x) for the same 200 yr of the late
migration_growing state.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402
from step import baseline_package  # noqa: E402

DISC_FIELDS = ("pid", "x", "y", "vx", "vy", "sigma", "h")   # the end state compared between the codes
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
    return {k: getattr(g, k)[own].copy() for k in DISC_FIELDS}, sim.t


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


def worker(package, tree, restart, params, years, out):
    """One code in a process of its own: warm up (compile) on a 2-yr continuation, then step a
    fresh load of the restart for `years`; writes the disc particles' end state to `out` (npz)
    and prints one JSON line with the wall and CPU seconds and the steps."""
    import json
    if tree:
        sys.path.insert(0, tree)
    advance(load(package, restart, params), 2.0)
    sim = load(package, restart, params)
    wall, steps = advance(sim, years)
    state, t = disc_state(sim)
    np.savez(out, t=t, **state)
    print(json.dumps({"wall": wall, "cpu": advance.cpu, "steps": steps}), flush=True)


def compare(restart, params, years, baseline, repeat):
    """The baseline revision and the current code, each in a process of its own (one package
    per process: with both in one, numba's dispatch of the second took a slow path and the
    ratio came out biased), one after the other, `repeat` rounds of baseline-then-current; a
    drift of the machine's speed shows as the spread of the rounds' ratios. Then the agreement
    of the two codes' end states on the disc particles."""
    import json
    import subprocess
    import tempfile
    tree = str(baseline_package(baseline))
    work = Path(tempfile.mkdtemp(prefix="held_annuli_"))
    codes = (("sphcore_baseline", tree, "baseline"), ("sphcore", "", "current"))
    times = {lab: [] for _, _, lab in codes}
    for rep in range(repeat):
        for package, path, lab in codes:
            out = work / f"{lab}.npz"
            cmd = [sys.executable, __file__, "--restart", restart, "--params", params, "--years", str(years),
                   "--worker", package, "--tree", path, "--out", str(out)]
            res = subprocess.run(cmd, capture_output=True, text=True, cwd=_util.ROOT)
            if res.returncode:
                raise SystemExit(f"{lab} worker failed:\n{res.stderr}")
            rec = json.loads(res.stdout.strip().splitlines()[-1])
            times[lab].append(rec)
            print(f"round {rep + 1} {lab:9s}: {years:g} yr, {rec['steps']} steps in {rec['wall']:.2f} s wall, "
                  f"{rec['cpu']:.2f} s CPU (load {_util.load_average():.2f})", flush=True)
    for kind in ("wall", "cpu"):
        ratios = [b[kind] / c[kind] for b, c in zip(times["baseline"], times["current"])]
        print(f"speed-up baseline ({baseline}) / current, {kind}: " + ", ".join(f"{r:.2f}x" for r in ratios)
              + f" (median {np.median(ratios):.2f}x over {len(ratios)} rounds)")
    ends = {}
    for _, _, lab in codes:
        z = np.load(work / f"{lab}.npz")
        ends[lab] = ({k: z[k] for k in DISC_FIELDS}, float(z["t"]))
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
    ap.add_argument("--repeat", type=int, default=2, help="rounds of baseline-then-current, each in its own process")
    ap.add_argument("--skip", choices=("profile", "compare"), default=None)
    ap.add_argument("--worker", default="", help=argparse.SUPPRESS)   # package name, in a subprocess
    ap.add_argument("--tree", default="", help=argparse.SUPPRESS)     # directory holding it
    ap.add_argument("--out", default="", help=argparse.SUPPRESS)      # its end state (npz)
    a = ap.parse_args()
    params = a.params or str(Path(a.restart).parent / "params.yaml")
    if a.worker:
        worker(a.worker, a.tree, a.restart, params, a.years, a.out)
        return
    if a.skip != "profile":
        profile(a.restart, params, a.profile_years)
    if a.skip != "compare":
        compare(a.restart, params, a.years, a.baseline, a.repeat)


if __name__ == "__main__":
    main()
