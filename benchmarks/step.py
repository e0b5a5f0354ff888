"""Full production step of the reference disc (params/reference.yaml) at N = 1e5.

    python benchmarks/step.py [--n 100000] [--steps 6]

Writes results/benchmarks/step_vs_baseline.csv (the full step of the current code and of the
baseline revision --baseline, default 6dba2ba = neighbour list + list passes, alternated in one
process: the before/after ratio), step.csv (per thread count: ms per step and per pass, wall
and CPU, particle-steps/s; also the list-based passes of sphcore/sph/reference.py on the same state), memory.csv (peak RSS per particle from two sizes),
compile.csv (time to the first step with a cold and with a warm numba cache), and step.png.
"""
import time as _time

T_START = _time.perf_counter()   # before numba is imported: time to first step

import argparse  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402

PASSES = ("reorder", "leaf_candidates", "needed_rows_box", "leaf_neighbours", "neighbour_rows", "leaf_density",
          "leaf_gradient", "shear_tensor", "leaf_force", "gas_accel_from_bodies", "particle_timesteps")
LIST_PASSES = ("neighbour_list", "density_sum", "gradient_pass", "shear_tensor", "force_pass")


def _reference_sim(n, package="sphcore"):
    import importlib

    import yaml
    config = importlib.import_module(f"{package}.config")
    simulation = importlib.import_module(f"{package}.simulation")
    cfg = yaml.safe_load(open(_util.ROOT / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = n
    return simulation.Simulation.from_config(config.validate(cfg), log=lambda m: None)


def baseline_package(rev):
    """The sphcore package of git revision `rev`, extracted as package `sphcore_baseline` in a
    temporary directory (its relative imports make the rename work); returns the directory."""
    import subprocess
    import tarfile
    import tempfile
    d = Path(tempfile.mkdtemp(prefix="sphcore_baseline_"))
    tar = d / "src.tar"
    with open(tar, "wb") as f:
        subprocess.run(["git", "archive", rev, "sphcore"], cwd=_util.ROOT, stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(d)
    (d / "sphcore").rename(d / "sphcore_baseline")
    return d


def particle_fields(sim):
    """The particle arrays of a run by name (`Simulation.gas`; trees before the state split: `sim.p`)."""
    gas = getattr(sim, "gas", None)
    return dict(gas.arrays()) if gas is not None else dict(sim.p)


def worker_baseline(n, steps, path):
    """Full step of the current code and of the baseline revision, alternated in one process
    (the baseline package predates the current API: only its from_config and step are used)."""
    sys.path.insert(0, path)
    new = _reference_sim(n)
    old = _reference_sim(n, "sphcore_baseline")
    for _ in range(2):
        new.step()
        old.step()
    t = _util.Timer()
    for _ in range(steps):
        t.time("now", new.step)
        t.time("baseline", old.step)
    return {"n": n, "load": _util.load_average(),
            **{f"{k}_ms_step_{lab}": 1e3 * v / steps for k, d in (("wall", t.wall), ("cpu", t.cpu))
               for lab, v in d.items()}}


def worker_step(n, steps):
    import numpy as np
    from sphcore.physics.viscosity import shear_tensor
    from sphcore.sph import neighbours, reference
    sim = _reference_sim(n)
    for _ in range(2):
        sim.step()
    timer = _util.Timer()

    def timed(name, f, *a, **k):   # the run's per-pass timer (Simulation.timer): the passes of PASSES
        return timer.time(name, f, *a, **k) if name in PASSES else f(*a, **k)
    untimed, sim.timer = sim.timer, timed
    try:
        for _ in range(steps):
            timer.time("step", sim.step)
    finally:
        sim.timer = untimed
    # the list-based passes (the code before the leaf passes) on the same state, same process
    p = particle_fields(sim)
    x, y, vx, vy, m, sigma, h = (p[k] for k in ("x", "y", "vx", "vy", "m", "sigma", "h"))
    lt = _util.Timer()
    par = sim.params
    cs = sim.derivs.cs
    for _ in range(steps):
        start, nbr = lt.time("neighbour_list", neighbours.neighbour_list, x, y, h)
        s2 = lt.time("density_sum", reference.density_sum, x, y, m, h, start, nbr)
        g = lt.time("gradient_pass", reference.gradient_pass, x, y, vx, vy, m, s2, h, start, nbr,
                    par.visc.shear, par.visc.xsph)
        tau = lt.time("shear_tensor", shear_tensor, g[3], par.nu, s2)
        lt.time("force_pass", reference.force_pass, x, y, vx, vy, m, s2, h, cs * cs * s2, g[2], tau, cs, start, nbr,
                par.visc)
    out = {"n": int(p["x"].size), "mean_neighbours": float(np.mean(sim.derivs.n_nb)), "load": _util.load_average()}
    for kind, t in (("wall", timer.wall), ("cpu", timer.cpu)):
        for k, v in t.items():
            out[f"{kind}_ms_{k}"] = 1e3 * v / steps
    for kind, t in (("wall", lt.wall), ("cpu", lt.cpu)):
        for k, v in t.items():
            out[f"list_{kind}_ms_{k}"] = 1e3 * v / steps
    return out


def worker_mem(n, steps):
    sim = _reference_sim(n)
    for _ in range(steps):
        sim.step()
    return {"n": n, "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
            "state_bytes": int(sum(a.nbytes for a in particle_fields(sim).values()))}


def worker_first(n):
    t0 = _time.perf_counter()
    import sphcore.simulation  # noqa: F401  (imports numba, loads or compiles nothing yet)
    t1 = _time.perf_counter()
    sim = _reference_sim(n)
    t2 = _time.perf_counter()
    sim.step()
    t3 = _time.perf_counter()
    return {"import_s": t1 - T_START, "setup_s": t2 - t1, "first_step_s": t3 - t2,
            "time_to_first_step_s": t3 - T_START, "script_start_to_import_s": t0 - T_START}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", action="store_true")
    ap.add_argument("--mode", default="step")
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--baseline", default="6dba2ba",
                    help="git revision of the 'before' code (neighbour list + list passes); '' to skip")
    ap.add_argument("--baseline-path", default="")
    ap.add_argument("--plot-only", action="store_true", help="redraw step.png from the CSV")
    a = ap.parse_args()
    if a.plot_only:
        _plot()
        return
    if a.worker:
        fn = {"step": lambda: worker_step(a.n, a.steps), "mem": lambda: worker_mem(a.n, a.steps),
              "first": lambda: worker_first(a.n),
              "baseline": lambda: worker_baseline(a.n, a.steps, a.baseline_path)}[a.mode]
        _util.emit(fn())
        return

    if a.baseline:
        path = baseline_package(a.baseline)
        brows = []
        for rep in range(a.repeat):
            for t in a.threads:
                r = _util.run_worker("step.py", ["--mode", "baseline", "--n", str(a.n), "--steps", str(a.steps),
                                                 "--baseline-path", str(path)], t)
                r.update(threads=t, repeat=rep, baseline=a.baseline)
                for k in ("wall", "cpu"):
                    r[f"{k}_speedup"] = r[f"{k}_ms_step_baseline"] / r[f"{k}_ms_step_now"]
                    r[f"{k}_particle_steps_per_s_now"] = a.n / (1e-3 * r[f"{k}_ms_step_now"])
                    r[f"{k}_particle_steps_per_s_baseline"] = a.n / (1e-3 * r[f"{k}_ms_step_baseline"])
                brows.append(r)
                print(f"threads {t}: now {r['wall_ms_step_now']:.1f} ms, baseline {a.baseline} "
                      f"{r['wall_ms_step_baseline']:.1f} ms (wall), speed-up {r['wall_speedup']:.2f}x wall, "
                      f"{r['cpu_speedup']:.2f}x CPU, load {r['load']:.2f}", flush=True)
        _util.write_csv("step_vs_baseline.csv", brows)
        _util.print_table(brows, ["threads", "repeat", "load", "wall_ms_step_now", "wall_ms_step_baseline",
                                  "wall_speedup", "cpu_ms_step_now", "cpu_ms_step_baseline", "cpu_speedup"])

    rows = []
    for rep in range(a.repeat):
        for t in a.threads:
            r = _util.run_worker("step.py", ["--mode", "step", "--n", str(a.n), "--steps", str(a.steps)], t)
            r.update(threads=t, repeat=rep)
            for kind in ("wall", "cpu"):
                step = r[f"{kind}_ms_step"]
                hydro_new = sum(r.get(f"{kind}_ms_{k}", 0.0) for k in
                                ("leaf_candidates", "leaf_neighbours", "leaf_density", "leaf_gradient", "shear_tensor",
                                 "leaf_force"))
                hydro_old = sum(r[f"list_{kind}_ms_{k}"] for k in LIST_PASSES)
                r[f"{kind}_ms_step_before"] = step - hydro_new + hydro_old   # same step with the list passes
                r[f"{kind}_particle_steps_per_s"] = r["n"] / (1e-3 * step)
                r[f"{kind}_particle_steps_per_s_before"] = r["n"] / (1e-3 * r[f"{kind}_ms_step_before"])
                r[f"{kind}_speedup"] = r[f"{kind}_ms_step_before"] / step
            r["cpu_particle_steps_per_s_per_core"] = r["n"] / (1e-3 * r["cpu_ms_step"] / 1.0)
            rows.append(r)
            print(f"threads {t}: {r['wall_ms_step']:.1f} ms/step wall ({r['wall_particle_steps_per_s']:.3g} "
                  f"particle-steps/s), CPU {r['cpu_ms_step']:.1f} ms, before {r['wall_ms_step_before']:.1f} ms, "
                  f"load {r['load']:.2f}", flush=True)
    by_t = {t: [r for r in rows if r["threads"] == t] for t in a.threads}
    if 1 in by_t and 2 in by_t:
        best1 = min(r["wall_ms_step"] for r in by_t[1])
        best2 = min(r["wall_ms_step"] for r in by_t[2])
        print(f"2-thread speed-up (best of {a.repeat}): {best1 / best2:.2f}x")
        for r in rows:
            r["two_thread_speedup_best"] = best1 / best2
    _util.write_csv("step.csv", rows)
    _util.print_table(rows, ["threads", "repeat", "load", "wall_ms_step", "cpu_ms_step", "wall_ms_step_before",
                             "wall_speedup", "wall_particle_steps_per_s", "cpu_particle_steps_per_s_per_core"])
    _util.print_table(rows, ["threads"] + [f"wall_ms_{k}" for k in PASSES] + [f"list_wall_ms_{k}" for k in LIST_PASSES])

    # memory per particle: peak RSS difference between two sizes (everything a step allocates;
    # 6 steps: past the first Hilbert sort with every field set, at the 4th evaluation)
    mem = [_util.run_worker("step.py", ["--mode", "mem", "--n", str(n), "--steps", "6"], 1) for n in (a.n // 2, a.n)]
    per = 1024 * (mem[1]["maxrss_kb"] - mem[0]["maxrss_kb"]) / (mem[1]["n"] - mem[0]["n"])
    mrows = [dict(m, bytes_per_particle_peak_rss=per, state_bytes_per_particle=m["state_bytes"] / m["n"]) for m in mem]
    _util.write_csv("memory.csv", mrows)
    print(f"memory: {per:.0f} B/particle (peak RSS slope), state {mrows[1]['state_bytes_per_particle']:.0f} B/particle")

    # numba compile cost: cold cache, then a second process with the cache it left
    crow = []
    with tempfile.TemporaryDirectory() as cache:
        for label in ("cold", "cached", "cached"):
            r = _util.run_worker("step.py", ["--mode", "first", "--n", "20000"], 1, cache_dir=cache)
            r["cache"] = label
            crow.append(r)
            print(f"{label}: time to first step {r['time_to_first_step_s']:.2f} s "
                  f"(import {r['import_s']:.2f}, setup {r['setup_s']:.2f}, step {r['first_step_s']:.2f})")
    _util.write_csv("compile.csv", crow)
    _plot(rows)


def _plot(rows=None):
    """Best-of-repeats particle-steps/s of the baseline revision and of the current code
    (step_vs_baseline.csv, same process), wall and CPU, per thread count."""
    import csv

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    path = _util.OUT / "step_vs_baseline.csv"
    if not path.exists():
        return
    b = list(csv.DictReader(open(path)))
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
    for ax, kind in zip(axes, ("wall", "cpu")):
        labels, before, after = [], [], []
        for t in sorted({int(r["threads"]) for r in b}):
            sel = [r for r in b if int(r["threads"]) == t]
            labels.append(f"{t} thread{'s' if t > 1 else ''}")
            before.append(max(float(r[f"{kind}_particle_steps_per_s_baseline"]) for r in sel))
            after.append(max(float(r[f"{kind}_particle_steps_per_s_now"]) for r in sel))
        xs = np.arange(len(labels))
        ax.bar(xs - 0.2, before, 0.4, label=f"baseline {b[0]['baseline']} (neighbour list)")
        ax.bar(xs + 0.2, after, 0.4, label="now (leaf passes)")
        ax.axhline(5e5, color="k", ls="--", lw=0.8, label="target per core")
        ax.set_xticks(xs, labels)
        ax.set_title(f"{kind} time (load {min(float(r['load']) for r in b):.1f}-{max(float(r['load']) for r in b):.1f})")
    axes[0].set_ylabel("particle-steps / s (CPU panel: per core of CPU time)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"reference disc, N = {b[0]['n']}, full step, best of repeats")
    fig.tight_layout()
    fig.savefig(_util.OUT / "step.png", dpi=120)
    print(f"wrote {(_util.OUT / 'step.png').relative_to(_util.ROOT)}")


if __name__ == "__main__":
    main()
