"""What a pair costs in each pair pass, against what a row and a run cost.

    NUMBA_NUM_THREADS=1 python benchmarks/pass_cost.py [--n 100000] [--repeat 8]

On the reference disc of params/reference.yaml (default scheme, held annuli) after two steps,
the density, gradient and force passes are called again with the arguments of the second
step's evaluation, each twice in alternation: with its flags (the candidate leaves each
particle reaches) and with every candidate leaf of a particle's leaf flagged. The second adds
pairs beyond the support, which add exactly 0 (the same sums up to the rounding of the longer
vectorised runs), so the extra time is the cost of the extra pairs alone; with the pairs and
runs per particle of both run tables (`leafpass.leaf_runs`: what the pass visits) it splits each pass into a part per pair and a part per
row and run. Prints, per pass, the two median times, the pairs and runs, the cost per pair and
the share of the pass that the pairs take (the gradient and force passes sum over flagged half
leaves, the density pass over whole leaves; `leafpass.leaf_masks`). Recorded in docs/performance.md ("Why the pair
passes did not get faster").
"""
import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--repeat", type=int, default=8)
    a = ap.parse_args()
    import numpy as np
    import yaml
    from numba import config, njit

    import sphcore.simulation  # noqa: F401  (imports derivs in its order)
    from sphcore import derivs
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    from sphcore.sph.leafpass import RUN_WIDTH, leaf_runs
    from sphcore.sph.neighbours import BOTH_HALVES

    runs_arg = {"leaf_density": 4, "leaf_gradient": 7, "leaf_force": 11}   # position of `runs`
    calls = {}
    found = {}   # halves: a copy of the last `leaf_neighbours` (its buffers are reused)

    def spy(name, fn):
        def call(*args, **kw):
            out = fn(*args, **kw)
            if name == "leaf_neighbours":
                halves = args[6] if len(args) > 6 else kw.get("halves", True)
                found[halves] = tuple(a.copy() for a in out)
            else:
                calls[name] = (fn, args, kw, found[name != "leaf_density"])
            return out
        return call

    originals = {name: getattr(derivs, name) for name in list(runs_arg) + ["leaf_neighbours"]}
    for name, fn in originals.items():
        setattr(derivs, name, spy(name, fn))
    cfg = yaml.safe_load(open(Path(__file__).resolve().parents[1] / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = a.n
    sim = Simulation.from_config(validate(cfg), log=lambda m: None)
    sim.step()
    sim.step()
    for name, fn in originals.items():
        setattr(derivs, name, fn)

    @njit(cache=False)
    def pairs_and_runs(runs, rows):
        """Pairs and runs per evaluated row, from a run table (`leafpass.leaf_runs`): what the pass visits."""
        pairs = n_runs = count = 0
        for i in range(runs.shape[0]):
            if rows.size and rows[i] == 0:
                continue
            count += 1
            n_runs += runs[i, 0]
            for k in range(runs[i, 0]):
                pairs += runs[i, 2 + 2 * k] - runs[i, 1 + 2 * k]
        return pairs / max(count, 1), n_runs / max(count, 1)

    print(f"N = {sim.gas.x.size}, {config.NUMBA_NUM_THREADS} thread(s)")
    print("| pass | flags: ms | all candidates: ms | pairs per row (flags / all) | runs per row | ns per pair "
          "| share of the pass in pairs |\n|---|---|---|---|---|---|---|")
    for name, pos in runs_arg.items():
        fn, args, kw, (cstart, cleaf, flags, runs) = calls[name]
        kw = {k: v for k, v in kw.items() if k != "out"}   # new outputs: the state's arrays stay as they are
        x = args[0]
        with_own = list(args)
        with_own[pos] = runs
        args = with_own
        every = np.full_like(flags, BOTH_HALVES)   # every candidate leaf, whole
        with_all = list(args)
        with_all[pos] = leaf_runs(cstart, cleaf, every, np.empty((x.size, RUN_WIDTH), np.int32))
        rows = args[pos + (1 if name == "leaf_density" else 3 if name == "leaf_gradient" else 2)]
        rows = np.zeros(0, np.uint8) if rows is None else rows
        p_f, r_f = pairs_and_runs(runs, rows)
        p_a, r_a = pairs_and_runs(with_all[pos], rows)
        fn(*args, **kw)
        fn(*with_all, **kw)
        t_f, t_a = [], []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            fn(*args, **kw)
            t_f.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            fn(*with_all, **kw)
            t_a.append(time.perf_counter() - t0)
        m_f, m_a = 1e3 * float(np.median(t_f)), 1e3 * float(np.median(t_a))
        n_rows = x.size if rows.size == 0 else int(rows.sum())
        per_pair = (m_a - m_f) / ((p_a - p_f) * n_rows) * 1e6   # ns
        share = per_pair * p_f * n_rows / 1e6 / m_f
        print(f"| {name} | {m_f:.1f} | {m_a:.1f} | {p_f:.1f} / {p_a:.1f} | {r_f:.2f} / {r_a:.2f} | {per_pair:.2f} | {share:.0%} |")
    print(f"1-minute load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
