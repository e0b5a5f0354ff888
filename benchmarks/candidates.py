"""Wasted candidate pairs of the reference-disc step and what removing them would pay.

    NUMBA_NUM_THREADS=1 python benchmarks/candidates.py [--n 100000] [--repeat 6]

After two steps of the reference disc (params/reference.yaml, N = --n), from the flags of the
gradient and force passes (`Derivs.nb`):
  - candidate pairs per particle (the particles of its flagged half leaves), neighbours, runs
    (flagged halves consecutive in memory, summed as one vectorised loop) and the empty runs and
    halves (no particle j inside h_i + h_j);
  - the gradient and force passes on these flags and on flags with every empty half cleared (an
    exact per-particle test of the leaf's particles), alternated in one process: the time the
    pruning saves, the time its test costs, and whether the sums stay bitwise the same (they do
    not: a cleared leaf inside a run splits the run, and the vectorised sums are reassociated).
Prints one line per measure and the 1-minute load average.
"""
import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--repeat", type=int, default=6)
    a = ap.parse_args()
    import numpy as np
    import yaml
    from numba import njit, prange

    from sphcore.config import validate
    from sphcore.simulation import Simulation
    from sphcore.derivs import force_options   # noqa: I001  (after the simulation: the package's import order)
    from sphcore.sph import passes
    from sphcore.sph.leafpass import RUN_WIDTH, leaf_runs
    from sphcore.sph.neighbours import HALF, LEAF

    @njit(cache=False)
    def run_stats(x, y, h, cstart, cleaf, flags):
        """Per particle: candidate pairs, runs, empty runs, pairs in empty runs, empty halves
        (the flags' bit s: half s of a candidate leaf, `leafpass.leaf_masks`)."""
        n = x.size
        tot = runs = dead_runs = dead_pairs = dead_halves = 0
        for leaf in range(cstart.size - 1):
            c0 = cstart[leaf]
            n_c = cstart[leaf + 1] - c0
            for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                row = LEAF * c0 + (i - leaf * LEAF) * n_c
                end = -2
                live = True
                pairs = 0
                for k in range(n_c + 1):
                    for half in range(2):
                        if k < n_c and (flags[row + k] >> half) & 1 == 0:
                            continue
                        j0 = cleaf[c0 + k] * LEAF + half * HALF if k < n_c else -1
                        if k == n_c or j0 != end:   # the run so far ends
                            if end >= 0:
                                runs += 1
                                if not live:
                                    dead_runs += 1
                                    dead_pairs += pairs
                            live = False
                            pairs = 0
                        if k == n_c:
                            break
                        j1 = min(n, j0 + HALF)
                        lv = False
                        for j in range(j0, j1):
                            s = h[i] + h[j]
                            if (x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 < s * s:
                                lv = True
                        dead_halves += 0 if lv else 1
                        live = live or lv
                        pairs += j1 - j0
                        tot += j1 - j0
                        end = j1
        return tot / n, runs / n, dead_runs / n, dead_pairs / n, dead_halves / n

    @njit(parallel=True, cache=False)
    def prune(x, y, h, cstart, cleaf, flags, out):
        """flags with every flagged half cleared that holds no j within 1.000001 (h_i + h_j) of i."""
        n = x.size
        for leaf in prange(cstart.size - 1):
            c0 = cstart[leaf]
            n_c = cstart[leaf + 1] - c0
            for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                row = LEAF * c0 + (i - leaf * LEAF) * n_c
                for k in range(n_c):
                    f = flags[row + k]
                    kept = 0
                    for half in range(2):
                        if (f >> half) & 1:
                            j0 = cleaf[c0 + k] * LEAF + half * HALF
                            live = 0
                            for j in range(j0, min(n, j0 + HALF)):
                                s = 1.000001 * (h[i] + h[j])
                                live |= 0 if (x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 >= s * s else 1
                            kept |= live << half
                    out[row + k] = kept
        return out

    @njit(cache=False)
    def halves_flagged(flags):
        """The number of flagged halves."""
        c = 0
        for f in flags:
            c += (f & 1) + ((f >> 1) & 1)
        return c

    cfg = yaml.safe_load(open(_util.ROOT / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = a.n
    sim = Simulation.from_config(validate(cfg), log=lambda m: None)
    sim.step()
    sim.step()
    g, d, p = sim.gas, sim.derivs, sim.params
    cstart, cleaf, flags, runs_own = d.nb
    tot, runs, dead_runs, dead_pairs, dead_leaves = run_stats(g.x, g.y, g.h, cstart, cleaf, flags)
    print(f"N = {g.n}: {tot:.1f} candidate pairs per particle for {np.mean(d.n_nb):.1f} neighbours; "
          f"{runs:.2f} runs, {dead_runs:.2f} of them empty ({dead_pairs:.1f} pairs); "
          f"{halves_flagged(flags) / g.n:.2f} flagged half leaves, {dead_leaves:.2f} of them empty")
    pf = np.empty_like(flags)
    vx, vy, sigma, n = d.vx, d.vy, d.sigma, g.n
    runs_pruned = np.empty((n, RUN_WIDTH), np.int32)

    def pruned_runs(fl):
        """The test and the run table of the pruned flags (both are its cost)."""
        prune(g.x, g.y, g.h, cstart, cleaf, fl, pf)
        return leaf_runs(cstart, cleaf, pf, runs_pruned)
    pruned_runs(flags)

    def grad(runs):
        return passes.leaf_gradient(g.x, g.y, vx, vy, g.m, sigma, g.h, runs, True, p.visc.xsph, None,
                                    cmat=np.zeros((n, 3)))

    def force(runs):
        return passes.leaf_force(g.x, g.y, vx, vy, g.m, sigma, g.h, d.pressure, d.div, d.tau, d.cs, runs,
                                 p.visc, None, **force_options(p, d.gradv, d.tinv))
    t = {k: [] for k in ("prune", "gradient", "gradient pruned", "force", "force pruned")}
    grad(runs_own), grad(runs_pruned), force(runs_own), force(runs_pruned)
    for _ in range(a.repeat):
        for name, f, arg in (("prune", pruned_runs, flags),
                             ("gradient", grad, runs_own), ("gradient pruned", grad, runs_pruned),
                             ("force", force, runs_own), ("force pruned", force, runs_pruned)):
            t0 = time.perf_counter()
            f(arg)
            t[name].append(time.perf_counter() - t0)
    med = {k: 1e3 * float(np.median(v)) for k, v in t.items()}
    same = np.array_equal(force(runs_own)[0], force(runs_pruned)[0])
    print(f"pruned: {halves_flagged(pf) / g.n:.2f} flagged half leaves per particle; median ms: " +
          ", ".join(f"{k} {v:.1f}" for k, v in med.items()) +
          f"; saved {med['gradient'] + med['force'] - med['gradient pruned'] - med['force pruned']:.1f} ms "
          f"for {med['prune']:.1f} ms of test; force bitwise the same: {same}; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
