"""A/B timing of the full step of two or more source trees, alternated step by step in one process.

    NUMBA_NUM_THREADS=1 python benchmarks/ab_step.py TREE_A TREE_B [TREE_A ...] [--n 100000]
                                                     [--steps 30] [--individual] [--passes]
                                                     [--input benchmarks/inputs/gap16k.yaml]
                                                     [--variant '{"scheme": "mfm"}']
                                                     [--tree-variants '[{}, {"sph": {...}}]']

Each TREE is a checkout of this repository (e.g. `git worktree add --detach ../base HEAD~1`);
its `sphcore/` is copied to a temporary package `sphcore_<k>` and imported side by side (numba
compiles each copy once, into the temporary directory). Every tree gets the reference disc of
params/reference.yaml (of the first tree) at N = --n (default 100,000), or the run input --input
(e.g. the figures gap run, benchmarks/inputs/gap16k.yaml, with its own N unless --n is given;
with individual steps a step is a cycle), two untimed steps, then --steps timed
steps, the trees taking turns step by step so that they see the same machine load. Naming a
tree twice (A B A) shows the drift of the machine within the run. Prints the wall ms per step
of each, its ratio to the first, and whether its particle state (in particle-id order) is bitwise the first's, and the
1-minute load average; a state that is not bitwise the first's gets its largest position and
velocity difference (over the rms). --variant (JSON) changes the configuration, section by section, as
the studies' variants do (e.g. the MFM scheme family); --tree-variants (a JSON list, one per tree)
changes it for each tree after that, so that one tree can be compared with itself under another
setting (`. . --tree-variants '[{}, {"sph": {"pair_precision": "float32"}}]'`). With --passes also the wall ms per step of every pass that the tree's
`derivs.evaluate` calls through its timer (`Simulation.timer`), as a table; what a tree does
not time falls into "rest of the step".
"""
import argparse
import importlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def particle_fields(sim):
    """The particle arrays of a run by name (`Simulation.gas`; trees before the state split: `sim.p`),
    in the order of the particle ids: trees that sort along the Hilbert curve at different
    steps hold the same particles in different orders."""
    gas = getattr(sim, "gas", None)
    fields = dict(gas.arrays()) if gas is not None else dict(sim.p)
    if "pid" in fields:
        order = np.argsort(fields["pid"], kind="stable")
        fields = {k: v[order] for k, v in fields.items()}
    return fields


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trees", nargs="+", help="checkouts of the repository to compare")
    ap.add_argument("--n", type=int, default=None, help="particles (default 100,000; with --input its own)")
    ap.add_argument("--input", default=None, help="a run input (YAML) instead of params/reference.yaml")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--individual", action="store_true", help="individual timesteps (one cycle per step)")
    ap.add_argument("--passes", action="store_true", help="also the wall time of every timed pass")
    ap.add_argument("--variant", default="{}", help="JSON changes to the configuration, section by section")
    ap.add_argument("--tree-variants", default=None, help="JSON list: one more change per tree")
    a = ap.parse_args()
    import json

    import yaml
    from _util import merge
    for tree in a.trees:
        if not (Path(tree) / "sphcore" / "simulation.py").is_file():
            ap.error(f"{tree}: no sphcore/simulation.py there")
    tmp = Path(tempfile.mkdtemp(prefix="ab_step_"))
    sys.path.insert(0, str(tmp))
    cfg = yaml.safe_load(open(a.input or Path(a.trees[0]) / "params" / "reference.yaml"))
    merge(cfg, json.loads(a.variant))
    if a.n is not None or a.input is None:
        cfg["disc"]["n_particles"] = a.n or 100000
    if a.individual:
        cfg.setdefault("integrator", {}).update(individual=True, max_levels=8)
    per_tree = [{}] * len(a.trees) if a.tree_variants is None else json.loads(a.tree_variants)
    if len(per_tree) != len(a.trees):
        ap.error(f"--tree-variants: {len(per_tree)} entries for {len(a.trees)} trees")
    sims = []
    for k, tree in enumerate(a.trees):
        shutil.copytree(Path(tree) / "sphcore", tmp / f"sphcore_{k}", ignore=shutil.ignore_patterns("__pycache__"))
        config = importlib.import_module(f"sphcore_{k}.config")
        simulation = importlib.import_module(f"sphcore_{k}.simulation")
        tree_cfg = json.loads(json.dumps(cfg))
        merge(tree_cfg, per_tree[k])
        sim = simulation.Simulation.from_config(config.validate(tree_cfg), log=lambda m: None)
        sim.step()
        sim.step()
        sims.append(sim)
    passes = [{} for _ in sims]

    def timer_into(acc):
        def timed(name, f, *args, **kwargs):
            t0 = time.perf_counter()
            out = f(*args, **kwargs)
            acc[name] = acc.get(name, 0.0) + time.perf_counter() - t0
            return out
        return timed
    if a.passes:
        for sim, acc in zip(sims, passes):
            sim.timer = timer_into(acc)
    wall = [0.0] * len(sims)
    loads = []
    for _ in range(a.steps):
        loads.append(os.getloadavg()[0])
        for k, sim in enumerate(sims):
            t0 = time.perf_counter()
            sim.step()
            wall[k] += time.perf_counter() - t0
    ref = particle_fields(sims[0])
    for k, tree in enumerate(a.trees):
        fields = particle_fields(sims[k])
        same = set(fields) == set(ref) and all(np.array_equal(fields[q], ref[q]) for q in ref)
        apart = ""
        if not same and all(q in fields and fields[q].shape == ref[q].shape for q in ("x", "y", "vx", "vy")):
            # how far apart: the largest position (velocity) difference over the rms position (velocity)
            dr = np.hypot(fields["x"] - ref["x"], fields["y"] - ref["y"]).max() / np.sqrt(np.mean(ref["x"] ** 2 + ref["y"] ** 2))
            dv = np.hypot(fields["vx"] - ref["vx"], fields["vy"] - ref["vy"]).max() / np.sqrt(
                np.mean(ref["vx"] ** 2 + ref["vy"] ** 2))
            apart = f" (max |dr| / rms r {dr:.1e}, max |dv| / rms v {dv:.1e})"
        print(f"{tree}: {1e3 * wall[k] / a.steps:.1f} ms/step wall, ratio to the first {wall[k] / wall[0]:.3f}, "
              f"state bitwise the first's: {same}{apart}")
    print(f"1-minute load average {min(loads):.2f}-{max(loads):.2f}")
    if a.passes:
        names = list(dict.fromkeys(k for acc in passes for k in acc))
        print("| pass | " + " | ".join(f"{k}: {t}" for k, t in enumerate(a.trees)) + " |")
        print("|---|" + "---|" * len(a.trees))
        for name in names + ["rest of the step", "step"]:
            cells = []
            for k in range(len(a.trees)):
                v = {"step": wall[k], "rest of the step": wall[k] - sum(passes[k].values())}.get(name, passes[k].get(name))
                cells.append("" if v is None else f"{1e3 * v / a.steps:.1f}")
            print(f"| {name} | " + " | ".join(cells) + " |")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
