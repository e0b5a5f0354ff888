"""Individual (hierarchical power-of-two) timesteps versus global stepping, reference disc.

    python benchmarks/individual_steps.py [--n 10000] [--orbits 20] [--max-levels 8]
                                          [--control-safety 0.8 0.5] [--individual-safety 0.5]
                                          [--bins 45] [--average-orbits 1] [--average-samples 10]
                                          [--processes 1] [--tag ""] [--progress-every 0.5]

Setup: params/reference.yaml (disc 1-10 AU, 0.01 Msun, Sigma ~ r^-3/4, H/r = 0.05, nu0,
bulk viscosity, XSPH, 100 neighbours, Jupiter on a fixed circular orbit at 5.2 AU accreting
without growing) at N = --n particles, run for --orbits orbits of the planet five times:

  - global: one global timestep (the default integrator);
  - individual: `integrator.individual: true` with `integrator.max_levels`;
  - control_<s>: global stepping with `integrator.safety` = s for each --control-safety, to
    show how much the gap profile changes with the timestep alone; L1 is also given against
    the one with the smallest s ("finest global");
  - individual_s: individual steps at `integrator.safety` = --individual-safety.

The runs share one process (NUMBA_NUM_THREADS=1, set by this script in the worker) and are
advanced in lockstep (always the one that is behind in simulated time), so they see the same
machine load and their wall / CPU time ratios are meaningful on a shared machine. With
--processes 2, global and individual share one such process and the other runs a second one
(both cores busy; the ratios between the two processes are then less exact). Numba
compilation / cache loading is done beforehand on a small disc. Times cover the time stepping
only (not the initial evaluation or outputs).

Reported per run: steps (global steps or individual cycles), force evaluations (passes),
particle updates (force evaluations of single particles = closing kicks) per orbit, woken
particles, wall and CPU time; and the L1 difference of the azimuthally averaged SPH Sigma(r)
profile (`sim.recorder.profiles["sigma_sph"]`, --bins bins over 1-10 AU) after --orbits orbits to the
global run, L1 = sum_bins |S - S_global| / sum_bins S_global over the bins filled in both.
The same L1 of the profiles averaged over the last --average-orbits orbits (--average-samples
profiles per that interval, and the last one; a bin counts if it is filled in every sample)
is given as mean_l1_*: the particle noise of a single snapshot is partly averaged out there.
All runs end at the first step end at or after --orbits orbits (an individual cycle can end
up to dt_max later than a global step: the end times are in the CSV).

Writes results/benchmarks/individual_steps<tag>.csv (and the profiles, last and averaged, in
individual_steps<tag>_profiles.csv) and prints a Markdown table.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
GAP = (3.5, 7.5)   # AU: the gap region (the disc of studies/gap_convergence.py)


def config(n, orbits, bins, individual=False, max_levels=8, safety=1.0, profile_every=None):
    from sphcore.config import load_config, validate
    cfg = load_config(ROOT / "params" / "reference.yaml")
    cfg["name"] = "individual_steps"
    cfg["disc"]["n_particles"] = n
    cfg["integrator"].update({"individual": individual, "max_levels": max_levels, "safety": safety})
    cfg["output"].update({"profile_every": profile_every or orbits, "profile_bins": bins,
                          "checkpoint_every": 1e9, "progress_every": 1e9, "record_every": 1e9})
    return validate(cfg)


def _warm():
    from sphcore.simulation import Simulation
    for ind in (False, True):
        sim = Simulation.from_config(config(600, 1.0, 8, individual=ind), log=lambda m: None)
        sim.step()
        sim.recorder.due(sim)


def run_configs(a):
    """{run name: config} of every run asked for (module docstring), in lockstep order."""
    every = a.average_orbits / a.average_samples if a.average_orbits > 0 else None
    runs = {"global": config(a.n, a.orbits, a.bins, profile_every=every),
            "individual": config(a.n, a.orbits, a.bins, individual=True, max_levels=a.max_levels,
                                 profile_every=every)}
    for s in a.control_safety:
        if s > 0:
            runs[f"control_{s:g}"] = config(a.n, a.orbits, a.bins, safety=s, profile_every=every)
    if a.individual_safety > 0:
        runs["individual_s"] = config(a.n, a.orbits, a.bins, individual=True, max_levels=a.max_levels,
                                      safety=a.individual_safety, profile_every=every)
    return runs


def worker(a):
    """Advance the runs named in --runs (all by default) in lockstep; their raw results."""
    import numpy as np
    from sphcore.simulation import Simulation
    _warm()
    runs = {k: c for k, c in run_configs(a).items() if not a.runs or k in a.runs}
    sims = {k: Simulation.from_config(c, log=lambda m: None) for k, c in runs.items()}
    for s in sims.values():
        s.recorder.due(s)
    wall = dict.fromkeys(sims, 0.0)
    # potential of individual steps at each synchronisation point of the individual run:
    # global rate N / dt_min over the rate sum_i 1/dt_i (exact per-particle limits) and over
    # sum_i 2^k_i / dt_max (the rungs actually assigned)
    ideal, rungs = [], []

    def potential(s):
        dt, _ = s.integrator.dt_limits(s)
        ideal.append(dt.size / dt.min() / np.sum(1.0 / dt))
        rungs.append(dt.size / dt.min() / (np.sum(np.ldexp(1.0, s.gas.rung)) / s.dt_next))
    if "individual" in sims:
        potential(sims["individual"])
    cpu = dict.fromkeys(sims, 0.0)
    load0 = _util.load_average()
    unit = next(iter(sims.values())).params.output.time_unit
    t_end = a.orbits * unit
    t_report, w_start = 0.0, time.perf_counter()
    label = f"[individual_steps n={a.n} {'+'.join(sims)}]"
    while True:
        behind = [k for k, s in sims.items() if s.t < t_end]
        if not behind:
            break
        k = min(behind, key=lambda k: sims[k].t)
        s = sims[k]
        w0, c0 = time.perf_counter(), time.process_time()
        s.step()
        wall[k] += time.perf_counter() - w0
        cpu[k] += time.process_time() - c0
        s.recorder.due(s)
        if k == "individual" and s.t < t_end:
            potential(s)
        t_min = min(s.t for s in sims.values()) / unit
        if t_min >= t_report + a.progress_every:   # progress line: the slowest run's time
            t_report = t_min
            elapsed = time.perf_counter() - w_start
            eta = elapsed * (a.orbits - t_min) / t_min
            print(f"{label} {t_min:.2f}/{a.orbits:g} orbits, "
                  + ", ".join(f"{k} {w:.0f} s" for k, w in wall.items())
                  + f", elapsed {elapsed / 60:.1f} min, ETA {eta / 60:.1f} min", file=sys.stderr, flush=True)
    out = {}
    for k, s in sims.items():
        profiles = s.recorder.profiles
        if profiles["time"][-1] < s.t:   # the sampling grid may end just short of the last step
            s.recorder.profile(s)
        times = np.asarray(profiles["time"]) / unit
        window = times >= s.t / unit - a.average_orbits - 1e-9
        prof = np.asarray(profiles["sigma_sph"])
        orbits = s.t / unit
        edges, individual, c = s.params.output.r_edges, s.params.integrator.individual, s.counters
        gas = s.gas
        between, beyond_in, beyond_out = s.mass_split()   # the disc's own particles (no held annuli)
        out[k] = {
            "profile": prof[-1].tolist(),
            "profile_mean": np.mean(prof[window], axis=0).tolist(),
            "samples": int(window.sum()),
            "r_centres": (0.5 * (edges[1:] + edges[:-1])).tolist(),
            "row": {
                "run": k, "n": a.n, "max_levels": a.max_levels if individual else "",
                "safety": s.cfg["integrator"]["safety"], "t_end_orbits": orbits,
                "steps": s.step_count, "evaluations": c.evaluations, "updates": c.updates,
                "updates_per_orbit": c.updates / orbits, "woken": c.woken,
                "gradient_rows_per_orbit": (c.gradient_rows if individual else c.updates) / orbits,
                "wall_s": wall[k], "cpu_s": cpu[k], "n_final": int(gas.n_disc),
                "disc_mass_final": between,
                "mass_budget_error": float((between + beyond_in + beyond_out + s.ledger.lost_inner + s.ledger.lost_outer
                                            + s.bodies.accreted[1:].sum() - s.mass_initial) / s.mass_initial),
                "potential_exact_mean": float(np.mean(ideal)) if k == "individual" else "",
                "potential_rungs_mean": float(np.mean(rungs)) if k == "individual" else "",
                "load_start": load0, "load_end": _util.load_average(),
            }}
    return out


def l1(prof, ref, mask):
    """sum_bins |S - S_ref| / sum_bins S_ref over the bins of mask filled in both."""
    import numpy as np
    ok = mask & np.isfinite(prof) & np.isfinite(ref)
    return float(np.sum(np.abs(prof[ok] - ref[ok])) / np.sum(ref[ok])), int(ok.sum())


def compare(res, average_orbits):
    """The table rows: each run's counts and times, its update / time ratios to the global run and
    the L1 differences of its last and of its orbit-averaged profile to the global run's and to
    the finest global run's."""
    import numpy as np
    g = res["global"]["row"]
    controls = [k for k in res if k.startswith("control_")]
    finest = min(controls, key=lambda k: res[k]["row"]["safety"]) if controls else None
    rows = []
    for v in res.values():
        row = dict(v["row"])
        rc = np.asarray(v["r_centres"])
        everywhere = np.ones(rc.size, dtype=bool)
        gap = (rc > GAP[0]) & (rc < GAP[1])
        for what, key in (("", "profile"), ("mean_", "profile_mean")):
            if what and average_orbits <= 0:
                continue
            mine = np.asarray(v[key])
            refs = [("global", "vs_global")] + ([(finest, "vs_finest_global")] if finest else [])
            for ref, name in refs:
                other = np.asarray(res[ref][key])
                row[f"{what}l1_{name}"], bins = l1(mine, other, everywhere)
                row[f"{what}l1_gap_{name}"], bins_gap = l1(mine, other, gap)
                if not what and ref == "global":
                    row["bins_compared"], row["bins_gap"] = bins, bins_gap
        if average_orbits > 0:
            row["average_orbits"], row["average_samples"] = average_orbits, v["samples"]
        row["finest_global"] = finest or ""
        row["updates_ratio_global_over"] = g["updates_per_orbit"] / row["updates_per_orbit"]
        row["wall_ratio_global_over"] = g["wall_s"] / row["wall_s"]
        row["cpu_ratio_global_over"] = g["cpu_s"] / row["cpu_s"]
        rows.append(row)
    profiles = [{"r": r, **{k: v["profile"][i] for k, v in res.items()},
                 **({f"{k}_mean": v["profile_mean"][i] for k, v in res.items()} if average_orbits > 0 else {})}
                for i, r in enumerate(res["global"]["r_centres"])]
    return rows, profiles


def main():
    from concurrent.futures import ThreadPoolExecutor
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", action="store_true")
    ap.add_argument("--runs", nargs="*", default=[], help=argparse.SUPPRESS)   # worker: the runs it does
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--orbits", type=float, default=20.0)
    ap.add_argument("--max-levels", type=int, default=8)
    ap.add_argument("--control-safety", type=float, nargs="+", default=[0.8, 0.5],
                    help="global control runs at these safety factors; 0: none")
    ap.add_argument("--individual-safety", type=float, default=0.5,
                    help="a second individual run at this integrator.safety; 0: none")
    ap.add_argument("--bins", type=int, default=45)
    ap.add_argument("--average-orbits", type=float, default=1.0,
                    help="also compare the profiles averaged over the last this many orbits; 0: only the last")
    ap.add_argument("--average-samples", type=int, default=10,
                    help="profiles sampled per --average-orbits (every average_orbits / this orbits)")
    ap.add_argument("--processes", type=int, default=1, choices=(1, 2),
                    help="2: global + individual in one process, the other runs in a second (one thread each)")
    ap.add_argument("--tag", default="", help="suffix of the CSV names (individual_steps<tag>.csv)")
    ap.add_argument("--progress-every", type=float, default=0.5, help="orbits between progress lines on stderr")
    a = ap.parse_args()
    if a.average_orbits > a.orbits:
        ap.error(f"--average-orbits ({a.average_orbits:g}) exceeds --orbits ({a.orbits:g})")
    if a.average_samples < 1:
        ap.error("--average-samples must be at least 1")
    if a.worker:
        _util.emit(worker(a))
        return
    args = ["--n", str(a.n), "--orbits", str(a.orbits), "--max-levels", str(a.max_levels),
            "--control-safety", *map(str, a.control_safety), "--individual-safety", str(a.individual_safety),
            "--bins", str(a.bins), "--average-orbits", str(a.average_orbits),
            "--average-samples", str(a.average_samples), "--progress-every", str(a.progress_every)]
    names = list(run_configs(a))
    groups = [names] if a.processes == 1 or len(names) <= 2 else [names[:2], names[2:]]
    with ThreadPoolExecutor(len(groups)) as pool:
        parts = list(pool.map(lambda grp: _util.run_worker("individual_steps.py", args + ["--runs", *grp],
                                                           threads=1, stream_stderr=True), groups))
    res = {k: v for part in parts for k, v in part.items()}
    res = {k: res[k] for k in names}
    rows, profiles = compare(res, a.average_orbits)
    _util.write_csv(f"individual_steps{a.tag}.csv", rows)
    _util.write_csv(f"individual_steps{a.tag}_profiles.csv", profiles)
    mean = ["mean_l1_vs_global", "mean_l1_gap_vs_global"] if a.average_orbits > 0 else []
    _util.print_table(rows, ["run", "n", "safety", "t_end_orbits", "steps", "evaluations", "updates_per_orbit",
                             "updates_ratio_global_over", "gradient_rows_per_orbit", "woken", "wall_s", "cpu_s",
                             "wall_ratio_global_over", "cpu_ratio_global_over", "l1_vs_global", "l1_gap_vs_global",
                             *mean, "l1_vs_finest_global", "l1_gap_vs_finest_global", "n_final",
                             "potential_exact_mean", "potential_rungs_mean", "mass_budget_error", "load_end"])


if __name__ == "__main__":
    main()
