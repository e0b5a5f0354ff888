"""Gap profile after 20 orbits: L1 difference to the highest-resolution run versus wall time.

Docs: docs/performance.md, "Gap profile against resolution" (table, docs/img/gap_convergence.png):
`python studies/gap_convergence.py --scheme paper`; docs/stability.md, "A quiet disc", "Time to
equal error" (table, docs/img/gap_convergence_pareto.png): the command below.
Command: python studies/gap_convergence.py --scheme paper --n 2000 4000 8000 --ref-n 16000 --safeties 1.0
    --individual-n --jobs 1, the same with --scheme quiet, then python studies/gap_convergence.py --pareto

    python studies/gap_convergence.py [--n 2000 4000 8000 16000] [--ref-n 32000]
                                         [--safeties 1.0 0.5] [--safety-max-n 8000]
                                         [--orbits 20] [--jobs 2] [--ref-budget 900]
                                         [--individual-n 2000 4000 8000 16000]
                                         [--scheme quiet|paper]
    python studies/gap_convergence.py --pareto    # both schemes' CSVs on one plot

Setup of tests/test_gap.py (paper Sect. 4.1.1): disc 3.5-7.5 AU, Sigma ~ r^-3/4, 0.005 Msun,
open boundaries at 2 and 10 AU, Jupiter on a fixed circular orbit at 5.2 AU accreting without
growing, 50 neighbours, reference physics (the schema defaults: H/r = 0.05, nu0, bulk
viscosity, XSPH), global timesteps, the method of --scheme (default: the code's default,
quiet; its damping zones lie inside the disc edges, 3.5-3.7 and 6.5-7.5 AU). With a scheme
given the outputs are gap_convergence_<scheme>.csv/.png; --pareto plots L1 (each scheme against
its own reference) against wall time for both. Each run goes to 20 orbits of the planet; N = 2000-16000
at `integrator.safety` 1.0, N <= 8000 also at safety 0.5, the --individual-n runs with
individual timesteps (`integrator.individual`, safety 1.0), and a reference run at N = 32000
(global, safety 1.0). If a few probe steps of the reference predict more than --ref-budget seconds for
the 20 orbits, the reference is dropped and the largest N of the series (16000) serves as
reference instead.

Profile: azimuthal mean particle Sigma (`sim.recorder.profiles["sigma_sph"]`) in 32 bins over
3.5-7.5 AU at the first output time >= 20 orbits. All runs use the same bins, so
L1 = sum_bins |S_N - S_ref| / sum_bins S_ref needs no interpolation. Gap depth: Sigma in the
bin holding 5.2 AU at 20 orbits over its value at t = 0 (same run; where the initial ring
lattice leaves that bin empty at t = 0, Sigma_0 is interpolated log-linearly from the filled
bins). L1 is summed over the bins filled in both runs (their number is in the CSV). Convergence order p from
a least-squares fit of log L1 = -p log dx + c with dx ~ N^-1/2, per safety factor (the runs
other than the reference). Note that the difference to a finite-resolution reference
overestimates p for the N closest to it.

Every run is its own process with NUMBA_NUM_THREADS=1; --jobs of them run at once (default 2,
the machine's cores; it may be shared, so every row records the 1-minute load average at the
start and end of the run). Wall and CPU time cover the 20 orbits only (numba compilation /
cache loading is done beforehand on a small disc in the same process).

Writes results/studies/gap_convergence.csv and gap_convergence.png, prints a Markdown table.
"""
import argparse
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))   # the shared _util
import _util  # noqa: E402

R_IN, R_OUT, A_PLANET, BINS = 3.5, 7.5, 5.2, 32


SCHEME = None   # --scheme (None: the code's default)


def gap_config(n, safety, orbits, individual=False):
    from sphcore.config import validate
    return validate({
        "name": "gap_convergence", **({"scheme": SCHEME} if SCHEME else {}),
        "disc": {"n_particles": n, "r_in": R_IN, "r_out": R_OUT, "mass": 0.005,
                 "boundary_in": 2.0, "boundary_out": 10.0},
        "sph": {"n_neighbours": 50},
        "planets": [{"mass": 1.0, "a": A_PLANET, "orbit": "fixed", "accretion": "fixed"}],
        "integrator": {"safety": safety, "individual": bool(individual)},
        "output": {"t_ref_radius": A_PLANET, "profile_every": orbits, "profile_bins": BINS,
                   "profile_r_min": R_IN, "profile_r_max": R_OUT, "checkpoint_every": 1e9,
                   "progress_every": 1e9, "record_every": 1e9},
    })


def _warm():
    """Compile / load the numba cache on a small disc (excluded from the timing)."""
    from sphcore.simulation import Simulation
    sim = Simulation.from_config(gap_config(500, 1.0, 1.0), log=lambda m: None)
    sim.step()
    sim.recorder.due(sim)


def worker_run(n, safety, orbits, individual=False):
    import numpy as np
    from sphcore.simulation import Simulation
    _warm()
    load0 = _util.load_average()
    w0, c0 = time.perf_counter(), time.process_time()
    sim = Simulation.from_config(gap_config(n, safety, orbits, individual), log=lambda m: None)
    sim.recorder.due(sim)                     # profile at t = 0
    unit, edges = sim.params.output.time_unit, sim.params.output.r_edges
    t_end = orbits * unit
    while sim.t < t_end:
        sim.step()
        sim.recorder.due(sim)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    prof = sim.recorder.profiles
    assert len(prof["time"]) >= 2 and prof["time"][0] == 0.0
    s0, s1 = np.asarray(prof["sigma_sph"][0]), np.asarray(prof["sigma_sph"][-1])
    k = int(np.searchsorted(edges, A_PLANET) - 1)
    rc = 0.5 * (edges[1:] + edges[:-1])
    # the initial ring lattice leaves bins empty where the ring spacing exceeds the bin width
    # (N <~ 8000): Sigma_0 at the planet's bin from log-linear interpolation between the filled bins
    ok0 = np.isfinite(s0)
    sig0_k = float(s0[k]) if ok0[k] else float(np.exp(np.interp(rc[k], rc[ok0], np.log(s0[ok0]))))
    return {"n": n, "safety": safety, "integrator": "individual" if individual else "global",
            "updates": sim.counters.updates, "wall_s": wall, "cpu_s": cpu, "steps": sim.step_count,
            "t_orbits": prof["time"][-1] / unit, "n_final": int(sim.gas.n),
            "gap_depth": float(s1[k] / sig0_k),
            "empty_bins": int(np.sum(~np.isfinite(s1))), "empty_bins_t0": int(np.sum(~ok0)), "gap_bin_r": float(0.5 * (edges[k] + edges[k + 1])),
            "load_start": load0, "load": _util.load_average(),
            "sigma_sph": [float(v) for v in s1], "sigma_sph_0": [float(v) for v in s0]}


def worker_probe(n, safety, orbits, steps):
    """Predicted wall time of `orbits` orbits at N = n from a few steps after t = 0."""
    from sphcore.simulation import Simulation
    _warm()
    sim = Simulation.from_config(gap_config(n, safety, orbits), log=lambda m: None)
    sim.step()
    w0, t0 = time.perf_counter(), sim.t
    for _ in range(steps):
        sim.step()
    s_per_step = (time.perf_counter() - w0) / steps
    steps_per_orbit = sim.params.output.time_unit / ((sim.t - t0) / steps)
    return {"n": n, "s_per_step": s_per_step, "steps_per_orbit": steps_per_orbit,
            "predicted_s": s_per_step * steps_per_orbit * orbits, "load": _util.load_average()}


def main():
    import numpy as np
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", choices=["run", "probe"])
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 4000, 8000, 16000])
    ap.add_argument("--ref-n", type=int, default=32000)
    ap.add_argument("--safeties", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--safety-max-n", type=int, default=8000,
                    help="safety factors other than 1.0 only for N up to this")
    ap.add_argument("--safety", type=float, default=1.0)
    ap.add_argument("--orbits", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--ref-budget", type=float, default=900.0,
                    help="drop the reference run if it is predicted to take longer [s]")
    ap.add_argument("--probe-steps", type=int, default=10)
    ap.add_argument("--individual-n", type=int, nargs="*", default=[2000, 4000, 8000, 16000],
                    help="N of the runs with individual timesteps (safety 1.0); none: omit them")
    ap.add_argument("--individual", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--scheme", choices=["quiet", "paper"], help="method preset (default: the code's default)")
    ap.add_argument("--pareto", action="store_true", help="plot gap_convergence_{paper,quiet}.csv together and exit")
    a = ap.parse_args()
    global SCHEME
    SCHEME = a.scheme
    if a.pareto:
        return _pareto()
    tag = f"_{a.scheme}" if a.scheme else ""
    if a.worker == "run":
        _util.emit(worker_run(a.n[0], a.safety, a.orbits, a.individual))
        return
    if a.worker == "probe":
        _util.emit(worker_probe(a.n[0], a.safety, a.orbits, a.probe_steps))
        return

    ref_n = a.ref_n
    if ref_n and ref_n not in a.n:
        pr = _util.run_worker(Path(__file__).resolve(), ["probe", "--n", str(ref_n), "--orbits", str(a.orbits),
                                                     "--probe-steps", str(a.probe_steps)]
                              + (["--scheme", a.scheme] if a.scheme else []), 1)
        print(f"probe N {ref_n}: {pr['s_per_step']:.3f} s/step, {pr['steps_per_orbit']:.0f} steps/orbit at t = 0, "
              f"predicted {pr['predicted_s']:.0f} s for {a.orbits:g} orbits (load {pr['load']:.2f})", flush=True)
        if pr["predicted_s"] > a.ref_budget:
            print(f"reference N {ref_n} dropped (> {a.ref_budget:.0f} s); reference = N {max(a.n)}", flush=True)
            ref_n = None
    jobs = [(n, 1.0, False) for n in a.n]
    jobs += [(n, s, False) for s in a.safeties if s != 1.0 for n in a.n if n <= a.safety_max_n]
    jobs += [(n, 1.0, True) for n in a.individual_n]
    if ref_n:
        jobs.append((ref_n, 1.0, False))
    else:
        ref_n = max(a.n)
    # longest first: two slots stay busy to the end
    jobs.sort(key=lambda j: -j[0] ** 1.3 / j[1])

    def one(job):
        n, s, individual = job
        return _util.run_worker(Path(__file__).resolve(), ["run", "--n", str(n), "--safety", str(s),
                                                       "--orbits", str(a.orbits)]
                                + (["--individual"] if individual else [])
                                + (["--scheme", a.scheme] if a.scheme else []), 1)

    rows = []
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(one, j): j for j in jobs}
        for f in as_completed(futs):
            r = f.result()
            rows.append(r)
            _util.write_csv("gap_convergence_partial.csv",
                            [{k: v for k, v in x.items() if not k.startswith("sigma")} for x in rows],
                            out=_util.STUDIES)
            print(f"N {r['n']} safety {r['safety']} {r['integrator']}: {r['steps']} steps, {r['wall_s']:.1f} s wall, "
                  f"{r['cpu_s']:.1f} s CPU, gap depth {r['gap_depth']:.3f} (load {r['load_start']:.2f}-"
                  f"{r['load']:.2f}; {time.perf_counter() - t0:.0f} s elapsed)", flush=True)

    ref = next(r for r in rows if r["n"] == ref_n and r["safety"] == 1.0 and r["integrator"] == "global")
    s_ref = np.asarray(ref["sigma_sph"])
    for r in rows:
        r["reference_n"] = ref_n
        s_n = np.asarray(r["sigma_sph"])
        ok = np.isfinite(s_n) & np.isfinite(s_ref)          # bins filled in both (all, once mixed)
        r["l1"] = float(np.sum(np.abs(s_n[ok] - s_ref[ok])) / np.sum(s_ref[ok]))
        r["l1_bins"] = int(ok.sum())
    rows.sort(key=lambda r: (r["integrator"], -r["safety"], r["n"]))
    series = [("global", s) for s in a.safeties] + ([("individual", 1.0)] if a.individual_n else [])
    orders = {}
    for integ, s in series:
        sel = [r for r in rows if r["safety"] == s and r["integrator"] == integ and r is not ref]
        if len(sel) >= 2:
            p = float(np.polyfit(0.5 * np.log([r["n"] for r in sel]), -np.log([r["l1"] for r in sel]), 1)[0])
            orders[(integ, s)] = p
            for r in sel:
                r["order_in_dx"] = p
            print(f"{integ}, safety {s}: L1 ~ dx^{p:.2f} (N = {', '.join(str(r['n']) for r in sel)}; "
                  f"reference N {ref_n})")
    keys = ["n", "integrator", "safety", "updates", "wall_s", "cpu_s", "steps", "l1", "gap_depth", "load", "load_start",
            "order_in_dx", "reference_n", "l1_bins", "empty_bins", "empty_bins_t0", "t_orbits", "n_final", "gap_bin_r"]
    flat = [{k: r.get(k, "") for k in keys} for r in rows]
    for r, fr in zip(rows, flat):
        for i, v in enumerate(r["sigma_sph"]):
            fr[f"sigma_sph_{i:02d}"] = v
    _util.write_csv(f"gap_convergence{tag}.csv", flat, out=_util.STUDIES)
    (_util.STUDIES / "gap_convergence_partial.csv").unlink(missing_ok=True)
    _util.print_table(rows, ["n", "integrator", "safety", "steps", "updates", "wall_s", "cpu_s", "l1", "gap_depth",
                             "load"])
    _plot(rows, ref, series, orders, tag)


def _pareto():
    """L1 against wall time of the global-step series of both schemes (each against its own
    reference), from gap_convergence_paper.csv and gap_convergence_quiet.csv."""
    import csv
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for scheme, mk in (("paper", "o"), ("quiet", "s")):
        path = _util.STUDIES / f"gap_convergence_{scheme}.csv"
        if not path.exists():
            print(f"{path} missing: run --scheme {scheme} first")
            continue
        rows = [r for r in csv.DictReader(open(path)) if r["integrator"] == "global" and float(r["safety"]) == 1.0
                and int(r["n"]) != int(r["reference_n"])]
        rows.sort(key=lambda r: int(r["n"]))
        ax.plot([float(r["wall_s"]) for r in rows], [float(r["l1"]) for r in rows], marker=mk,
                label=f"{scheme} (reference N = {rows[0]['reference_n']})")
        for r in rows:
            ax.annotate(r["n"], (float(r["wall_s"]), float(r["l1"])), fontsize=7, xytext=(3, 3), textcoords="offset points")
            print(f"{scheme}: N {r['n']}, wall {float(r['wall_s']):.1f} s, L1 {float(r['l1']):.3f}, "
                  f"gap depth {float(r['gap_depth']):.3f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time for 20 orbits [s] (1 thread)")
    ax.set_ylabel("L1 of Sigma_sph(r) vs the scheme's reference")
    ax.set_title("gap profile after 20 orbits: paper vs quiet scheme")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(_util.STUDIES / "gap_convergence_pareto.png", dpi=120)
    print("wrote results/studies/gap_convergence_pareto.png")


def _plot(rows, ref, series, orders, tag=""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for (integ, s), mk in zip(series, "os^v"):
        sel = [r for r in rows if r["safety"] == s and r["integrator"] == integ and r is not ref]
        if not sel:
            continue
        lab = f"{integ} dt, safety {s}" + (f", L1 ~ dx^{orders[(integ, s)]:.2f}" if (integ, s) in orders else "")
        ax.plot([r["wall_s"] for r in sel], [r["l1"] for r in sel], marker=mk, ls="--" if integ == "individual" else "-",
                label=lab)
        for r in sel:
            ax.annotate(f"{r['n']}", (r["wall_s"], r["l1"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.axvline(ref["wall_s"], color="k", lw=0.8, ls=":", label=f"reference N = {ref['n']} ({ref['wall_s']:.0f} s)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time for 20 orbits [s] (1 thread)")
    ax.set_ylabel("L1 of Sigma_sph(r) vs reference")
    ax.set_title("gap profile after 20 orbits (fixed Jupiter), labels: N")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(_util.STUDIES / f"gap_convergence{tag}.png", dpi=120)
    print(f"wrote results/studies/gap_convergence{tag}.png")


if __name__ == "__main__":
    main()
