"""CPU time of two source trees on one run input, run side by side: one process per tree, each
pinned to its own core, started together, repeated.

    python benchmarks/side_by_side.py TREE_A TREE_B [--input benchmarks/inputs/gap16k.yaml]
                                      [--input-b INPUT] [--cycles 150] [--repeats 3]

Each TREE is a checkout of this repository (e.g. `git worktree add --detach ../rev 6e564f8`).
Every repeat starts one worker per tree (`PYTHONPATH=TREE`, its own `NUMBA_CACHE_DIR`
TREE/.numba_cache, `NUMBA_NUM_THREADS=1`, pinned to core 0 and 1), which builds the run of
--input, makes one untimed step (the compilation), then --cycles timed steps (cycles with
individual steps) and reports its CPU seconds; --input-b gives TREE_B its own input (a setting
that TREE_A does not know, e.g. benchmarks/inputs/gap56k_mfm_f32.yaml against
gap56k_mfm.yaml). Prints each repeat's CPU seconds, the ratio
B / A and whether the particle states (in particle-id order) are bitwise the same, then the
median ratio. Equal cycles are equal work only for trees with the same timestep sequence (a
change that keeps the state bitwise); trees that choose other cycles (e.g. `fe1ceec`, before
the cycle length counted the substeps) are compared by whole runs (`sphcore run --until`). Why not one process (`ab_step.py`): runs of ~20,000 particles alternated in one
process evict each other's data from the shared cache, and the same tree measured twice there
differed by 8 %; two pinned processes see the same machine and a cache each of their own
working set. The first repeat may include compilation that a tree's cache lacked.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def worker(tree, input_path, cycles, out):
    """Run input_path for cycles steps after one untimed step; write the state and the CPU time."""
    import yaml
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    assert Path(sys.modules["sphcore"].__file__).resolve().is_relative_to(Path(tree).resolve()), "wrong sphcore"
    sim = Simulation.from_config(validate(yaml.safe_load(open(input_path))), log=lambda m: None)
    sim.step()
    t0 = time.process_time()
    for _ in range(cycles):
        sim.step()
    cpu = time.process_time() - t0
    from ab_step import particle_fields   # the fields in particle-id order (older trees too)
    fields = particle_fields(sim)
    n = len(fields["x"])
    np.savez(out, **{k: np.asarray(v) for k, v in fields.items() if np.ndim(v) >= 1 and np.shape(v)[0] == n})
    Path(str(out) + ".json").write_text(json.dumps({"cpu": cpu, "t": sim.t, "n": n}))


def same_state(a, b):
    """Are two saved states bitwise the same (every field, NaN equal to NaN)?"""
    x, y = np.load(a), np.load(b)
    return set(x.files) == set(y.files) and all(np.array_equal(x[k], y[k], equal_nan=x[k].dtype.kind == "f")
                                                for k in x.files)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trees", nargs=2, help="the two checkouts to compare")
    ap.add_argument("--input", default="benchmarks/inputs/gap16k.yaml", help="the run input (YAML)")
    ap.add_argument("--input-b", default=None, help="TREE_B's run input (default: --input)")
    ap.add_argument("--cycles", type=int, default=150, help="timed steps (cycles) per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--worker", nargs=2, metavar=("TREE", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    input_path = str(Path(a.input).resolve())
    if a.worker:
        worker(a.worker[0], input_path, a.cycles, a.worker[1])
        return
    inputs = [input_path, str(Path(a.input_b or a.input).resolve())]
    for tree in a.trees:
        if not (Path(tree) / "sphcore" / "simulation.py").is_file():
            ap.error(f"{tree}: no sphcore/simulation.py there")
    for path in inputs:
        if not Path(path).is_file():
            ap.error(f"no input file {path}")
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        ap.error("needs two cores")
    tmp = Path(tempfile.mkdtemp(prefix="side_by_side_"))
    ratios = []
    for r in range(a.repeats):
        procs, outs = [], []
        for k, tree in enumerate(a.trees):
            tree = str(Path(tree).resolve())
            out = tmp / f"state_{k}.npz"
            env = {**os.environ, "PYTHONPATH": tree, "NUMBA_CACHE_DIR": str(Path(tree) / ".numba_cache"),
                   "NUMBA_NUM_THREADS": "1"}
            cmd = [sys.executable, __file__, *a.trees, "--input", inputs[k], "--cycles", str(a.cycles),
                   "--worker", tree, str(out)]
            core = cores[k]
            procs.append(subprocess.Popen(cmd, env=env, cwd=tmp, preexec_fn=lambda c=core: os.sched_setaffinity(0, {c})))
            outs.append(out)
        for p in procs:
            if p.wait() != 0:
                sys.exit(f"a worker failed (exit {p.returncode})")
        cpu = [json.loads(Path(str(o) + ".json").read_text())["cpu"] for o in outs]
        ratios.append(cpu[1] / cpu[0])
        print(f"repeat {r + 1}: {a.trees[0]} {cpu[0]:.2f} CPU s, {a.trees[1]} {cpu[1]:.2f} CPU s, "
              f"ratio {ratios[-1]:.3f}, states bitwise the same: {same_state(*outs)}", flush=True)
    print(f"median ratio {statistics.median(ratios):.3f} over {a.repeats} repeats of {a.cycles} cycles "
          f"({' / '.join(dict.fromkeys(Path(p).name for p in inputs))}; 1-minute load {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
