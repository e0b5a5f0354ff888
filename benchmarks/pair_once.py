"""Each pair once, on the density pass: a prototype against the gather pass `leaf_density`.

    NUMBA_NUM_THREADS=1 python benchmarks/pair_once.py [--n 100000] [--repeat 10]

The gather passes evaluate every pair twice, once from each side. Summation density is
symmetric (W_ij with h_ij = (h_i + h_j)/2), so each pair could be evaluated once: leaf L takes
the pairs with its own leaf (gather, as now) and with its candidate leaves K > L, adding
m_j W_ij to its own row and m_i W_ij to a slot of K's particles (one slot of LEAF values per
candidate entry); a second sweep adds, to every particle, the slots that the leaves K < L of
its candidate list wrote for it, in ascending K. Both sweeps run in a fixed order, so the sums
do not depend on the thread count. The candidate lists are symmetric and ascending, which gives
the slot of (K, L) by bisection.

On the reference disc of params/reference.yaml after two steps (N = --n, every row flagged, as
without held annuli), alternated call by call in one process, the script prints the pairs
visited per particle by each form, the largest relative difference of the densities, and the
median time of:
  gather          `leaf_density` (the production pass);
  once, staged    pair once, the kernel values of a run staged in a per-thread buffer and
                  added to the slots in a second loop over the run;
  once, inline    pair once, the slots updated inside the pair loop;
  visits only     the pair-once loop without the slot updates (not a density: what the
                  halved visits would cost alone);
  gather, all     `leaf_density` with every candidate leaf of a leaf flagged for each of its
                  particles (more pairs, the same density: pairs beyond the support add 0),
                  which separates the cost per pair from the cost per row and run.
With the pairs and runs of each flag set, the two gather timings bound the cost per pair.
Recorded in docs/performance.md ("Step speed-ups", lever 4).
"""
import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--repeat", type=int, default=10)
    a = ap.parse_args()
    import numpy as np
    import yaml
    from numba import config, get_thread_id, njit, prange

    from sphcore.config import validate
    from sphcore.sph.rows import candidate_position
    from sphcore.simulation import Simulation
    from sphcore.sph.kernels import SIGMA_2D
    from sphcore.sph.leafpass import FM, RUN_WIDTH, leaf_candidates, leaf_neighbours, leaf_runs
    from sphcore.sph.neighbours import BOTH_HALVES, LEAF
    from sphcore.sph.passes import leaf_density

    @njit(cache=False)
    def reverse_entries(cstart, cleaf):
        """rev[c] for the entry c = (L, K) of L's list: the entry of L in K's list (-1: none)."""
        rev = np.empty(cstart[-1], np.int64)
        for leaf in range(cstart.size - 1):
            for c in range(cstart[leaf], cstart[leaf + 1]):
                other = cleaf[c]
                rev[c] = candidate_position(cleaf, cstart[other], cstart[other + 1], leaf)
        return rev

    def density_once_pass(mode):
        """The pair-once density pass with `mode` a compile-time constant (a runtime branch in the
        pair loop keeps it from being vectorised)."""
        @njit(parallel=True, fastmath=FM, cache=False)
        def density_once(x, y, m, h, cstart, cleaf, flags, rev, slots, stage, out):
            """Summation density with each pair once. mode 0: staged slot updates, 1: inline, 2: none."""
            n = x.size
            n_leaf = cstart.size - 1
            for leaf in prange(n_leaf):
                c0 = cstart[leaf]
                c_end = cstart[leaf + 1]
                w_run = stage[get_thread_id()]
                for c in range(c0, c_end):
                    if cleaf[c] > leaf:
                        for t in range(LEAF):
                            slots[LEAF * c + t] = 0.0
                for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                    xi = x[i]
                    yi = y[i]
                    hi = h[i]
                    mi = m[i]
                    s = 0.0
                    row = LEAF * c0 + (i - leaf * LEAF) * (c_end - c0) - c0
                    run0 = 0
                    run1 = 0
                    off = 0    # slot index of particle j of the run: off + j
                    for c in range(c0, c_end + 1):
                        other = 0
                        if c < c_end:
                            other = cleaf[c]
                            if other < leaf or flags[row + c] == 0:
                                continue
                            if other == leaf:   # own leaf: gather, no slots
                                for j in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                                    dx = xi - x[j]
                                    dy = yi - y[j]
                                    inv = 2.0 / (hi + h[j])
                                    q = math.sqrt(dx * dx + dy * dy) * inv
                                    wa = max(2.0 - q, 0.0)
                                    wb = max(1.0 - q, 0.0)
                                    s += m[j] * inv * inv * (0.25 * wa * wa * wa - wb * wb * wb)
                                continue
                            if other * LEAF == run1 and run1 > run0:
                                run1 = min(n, run1 + LEAF)
                                continue
                        j0 = max(run0, 0)
                        nj = max(run1 - j0, 0)
                        for jj in range(nj):
                            j = j0 + jj
                            dx = xi - x[j]
                            dy = yi - y[j]
                            r = math.sqrt(dx * dx + dy * dy)
                            inv = 2.0 / (hi + h[j])
                            q = r * inv
                            wa = max(2.0 - q, 0.0)
                            wb = max(1.0 - q, 0.0)
                            w = inv * inv * (0.25 * wa * wa * wa - wb * wb * wb)
                            s += m[j] * w
                            if mode == 0:
                                w_run[jj] = w
                            elif mode == 1:
                                slots[off + j] += mi * w
                        if mode == 0:
                            b0 = off + j0
                            for jj in range(nj):
                                slots[b0 + jj] += mi * w_run[jj]
                        if c < c_end:
                            run0 = other * LEAF
                            run1 = min(n, run0 + LEAF)
                            off = LEAF * c - run0
                    out[i] = s
            for leaf in prange(n_leaf):
                for c in range(cstart[leaf], cstart[leaf + 1]):
                    if cleaf[c] < leaf:
                        base = LEAF * rev[c] - leaf * LEAF
                        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                            out[i] += slots[base + i]
                for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                    out[i] *= SIGMA_2D
            return out
        return density_once

    cfg = yaml.safe_load(open(Path(__file__).resolve().parents[1] / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = a.n
    sim = Simulation.from_config(validate(cfg), log=lambda m: None)
    sim.step()
    sim.step()
    g = sim.gas
    x, y, m, h = g.x, g.y, g.m, g.h
    cstart, cleaf, flags, runs = leaf_neighbours(x, y, h, leaf_candidates(x, y, h), halves=False)   # as the density pass
    cleaf = cleaf[:cstart[-1]]
    rev = reverse_entries(cstart, cleaf)
    if (rev < 0).any():
        raise SystemExit(f"{int((rev < 0).sum())} candidate entries without their reverse: the lists are not symmetric")
    n = x.size
    max_run = LEAF * int(np.max(np.diff(cstart)))
    slots = np.zeros(LEAF * cleaf.size)
    stage = np.zeros((config.NUMBA_NUM_THREADS, max_run))
    every = np.full_like(flags, BOTH_HALVES)
    runs_every = leaf_runs(cstart, cleaf, every, np.empty((x.size, RUN_WIDTH), np.int32))

    def pairs_and_runs(fl, once=False):
        """Pairs visited and runs of consecutive flagged leaves, per particle."""
        visits = runs = 0
        for leaf in range(cstart.size - 1):
            c0, c1 = cstart[leaf], cstart[leaf + 1]
            rows = fl[LEAF * c0:LEAF * c1].reshape(LEAF, c1 - c0)[:min(LEAF, n - LEAF * leaf)]
            keep = cleaf[c0:c1] >= leaf if once else np.ones(c1 - c0, bool)
            sizes = (np.minimum(n, (cleaf[c0:c1] + 1) * LEAF) - cleaf[c0:c1] * LEAF)[keep]
            visits += int(((rows[:, keep] != 0) * sizes).sum())
            for r in rows[:, keep]:
                k = cleaf[c0:c1][keep][r != 0]
                runs += 1 + int(np.sum(np.diff(k) != 1)) if k.size else 0
        return visits / n, runs / n
    ref = leaf_density(x, y, m, h, runs)
    outs = {name: np.empty(n) for name in ("once, staged", "once, inline", "visits only")}
    modes = {"once, staged": 0, "once, inline": 1, "visits only": 2}
    calls = {"gather": lambda: leaf_density(x, y, m, h, runs),
             "gather, all": lambda: leaf_density(x, y, m, h, runs_every)}
    for name, mode in modes.items():
        calls[name] = (lambda f=density_once_pass(mode), out=outs[name]:
                       f(x, y, m, h, cstart, cleaf, flags, rev, slots, stage, out))
    for f in calls.values():
        f()
    diff = {name: float(np.max(np.abs(outs[name] - ref) / ref)) for name in ("once, staged", "once, inline")}
    diff["gather, all"] = float(np.max(np.abs(calls["gather, all"]() - ref) / ref))
    times = {name: [] for name in calls}
    for _ in range(a.repeat):
        for name, f in calls.items():
            t0 = time.perf_counter()
            f()
            times[name].append(time.perf_counter() - t0)
    med = {name: 1e3 * float(np.median(t)) for name, t in times.items()}
    (p_g, r_g), (p_o, r_o), (p_a, r_a) = pairs_and_runs(flags), pairs_and_runs(flags, True), pairs_and_runs(every)
    print(f"N = {n}, per particle: gather {p_g:.1f} pairs in {r_g:.2f} runs; each pair once {p_o:.1f} pairs in "
          f"{r_o:.2f} runs (+ its own leaf); gather, all {p_a:.1f} pairs in {r_a:.2f} runs")
    print("largest relative difference of Sigma from the gather pass's: " +
          ", ".join(f"{k} {v:.1e}" for k, v in diff.items()))
    for name, t in med.items():
        print(f"{name}: {t:.1f} ms median, speed {med['gather'] / t:.2f}x the gather pass's")
    per_pair = (med["gather, all"] - med["gather"]) / (p_a - p_g)
    print(f"cost per pair, from the two gather timings: at most {per_pair:.3f} ms per pair per particle (the extra "
          f"pairs come with {r_a - r_g:.2f} more runs), so the pairs are at most {per_pair * p_g / med['gather']:.0%} "
          f"of the gather pass; the rest is the rows' walk over their candidate leaves and the runs' loop set-up")
    print(f"1-minute load average {os.getloadavg()[0]:.2f}, {config.NUMBA_NUM_THREADS} thread(s)")


if __name__ == "__main__":
    main()
