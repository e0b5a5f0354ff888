"""Which rows a partial evaluation computes (individual timesteps, `derivs.evaluate`): the
neighbours of its active particles whose Sigma, divergence, stress and pressure their sums
read. Both masks are built in gather form over the candidate leaves of `leafpass`: a leaf
marks only its own particles, from the leaves among its candidates (the candidate test is
symmetric), so each particle is written by one thread and the result does not depend on the
number of threads.
"""
import numpy as np
from numba import njit, prange

from .leafpass import flagged_span, leaf_holds_active


@njit(inline="always", cache=True)
def candidate_position(cleaf, c0, c1, leaf):
    """The index c in [c0, c1) with cleaf[c] == leaf (a leaf's candidates are ascending), or -1."""
    lo = c0
    hi = c1
    while lo < hi:
        mid = (lo + hi) // 2
        if cleaf[mid] < leaf:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < c1 and cleaf[lo] == leaf else -1


@njit(cache=True)
def leaves_holding(active, n_leaf, leaf_size):
    """uint8 per leaf (a new array): does the leaf hold a particle with active[i] != 0? The leaf
    tests of `needed_rows_box` and `neighbour_rows` read it once per candidate instead of
    scanning the leaf's particles each time."""
    holds = np.empty(n_leaf, dtype=np.uint8)
    for leaf in range(n_leaf):
        holds[leaf] = 1 if leaf_holds_active(active, leaf, leaf_size) else 0
    return holds


@njit(parallel=True, cache=True)
def needed_rows_box(active, x, y, h, cstart, cleaf, box, p2, leaf_size, reach, out=None):
    """uint8 mask of the particles j within reach (hmax_L + h_j) of the box of a leaf L that
    holds an active particle (box, hmax from `leafpass.leaf_candidates`; p2 leaves at the bottom
    level): a superset of the neighbours of the active particles (r_ij < h_i + h_j), whose
    Sigma, divergence, stress and pressure the force on an active particle needs; reach > 1
    covers a growth of h after the density pass. One box-point test per candidate particle.
    out: a uint8 buffer (n) to use instead of a new array.

    Gather form: leaf K tests its own particles against the boxes of the leaves L among its
    candidates that hold an active particle, which are the leaves that have K among theirs (the
    candidate test of `neighbours._leaf_candidates` is symmetric in L and K, and every leaf in the
    list of a walked leaf was walked too, `derivs.candidates`). So the particles of K are
    written by one thread only, and the mask, a union, is the one of the candidate lists of the
    active leaves; a leaf stops at the first L that leaves all of its particles marked."""
    n = active.size
    n_leaf = cstart.size - 1
    if out is None:
        out = np.empty(n, dtype=np.uint8)
    holds = leaves_holding(active, n_leaf, leaf_size)
    for other in prange(n_leaf):
        j0 = other * leaf_size
        j1 = min(n, j0 + leaf_size)
        for j in range(j0, j1):
            out[j] = 0
        for c in range(cstart[other], cstart[other + 1]):
            leaf = cleaf[c]
            if not holds[leaf]:
                continue
            bl = p2 + leaf
            bx0 = box[bl, 0]
            bx1 = box[bl, 1]
            by0 = box[bl, 2]
            by1 = box[bl, 3]
            bh = box[bl, 4]
            every = 1
            for j in range(j0, j1):   # branch-free: marking twice is marking once
                dx = max(bx0 - x[j], 0.0, x[j] - bx1)
                dy = max(by0 - y[j], 0.0, y[j] - by1)
                s = reach * (bh + h[j])
                out[j] |= np.uint8(dx * dx + dy * dy < s * s)
                every &= out[j]
            if every:
                break
    return out


NEIGHBOUR_MARGIN = 1e-6   # relative margin of `neighbour_rows` over the kernel support h_i + h_j


@njit(parallel=True, cache=True)
def neighbour_rows(rows, x, y, h, cstart, cleaf, flags, leaf_size, out=None):
    """uint8 mask of the rows i with rows[i] != 0 and of their neighbours j, r_ij < (h_i + h_j)
    (1 + NEIGHBOUR_MARGIN), among the particles of i's flagged candidate leaves (`leafpass.leaf_masks`,
    whose flags must have been computed for these rows): the rows whose divergence, stress and
    velocity gradient the force pass reads for the rows i (its sums run over the same flagged
    halves of leaves, and the kernel gradient is exactly 0 beyond h_i + h_j; a half not flagged
    for i is not visited, so its particles are not tested). Exact where `needed_rows_box`
    is a superset from leaf boxes (a leaf of sparse disc particles and held ones spans far more
    than their supports). out: a uint8 buffer (n) to use instead of a new array.

    Gather form, as `needed_rows_box`: a leaf K with a particle that is not a row tests those
    against the rows i of the leaves L among its candidates (the leaves that have K among
    theirs) whose flag for K is set; its particles are written by one thread only. With held
    annuli the rows are nearly every particle, and only the leaves that hold held particles
    test pairs."""
    n = rows.size
    n_leaf = cstart.size - 1
    if out is None:
        out = np.empty(n, dtype=np.uint8)
    grow = 1.0 + NEIGHBOUR_MARGIN
    holds = leaves_holding(rows, n_leaf, leaf_size)
    for other in prange(n_leaf):
        j0 = other * leaf_size
        j1 = min(n, j0 + leaf_size)
        every = 1
        for j in range(j0, j1):
            out[j] = 1 if rows[j] != 0 else 0
            every &= out[j]
        if every:
            continue
        for c in range(cstart[other], cstart[other + 1]):
            leaf = cleaf[c]
            if not holds[leaf]:   # no row in leaf: nothing to test
                continue
            c0 = cstart[leaf]
            n_c = cstart[leaf + 1] - c0
            k = candidate_position(cleaf, c0, c0 + n_c, other) - c0
            if k < 0:
                continue
            for i in range(leaf * leaf_size, min(n, (leaf + 1) * leaf_size)):
                flag = np.int64(flags[leaf_size * c0 + (i - leaf * leaf_size) * n_c + k])
                if rows[i] == 0 or flag == 0:
                    continue
                xi = x[i]
                yi = y[i]
                hi = h[i]
                s0, s1 = flagged_span(other, flag, n)   # the halves of K that i's sums visit
                for j in range(s0, s1):   # branch-free: marking twice is marking once
                    dx = xi - x[j]
                    dy = yi - y[j]
                    s = grow * (hi + h[j])
                    out[j] |= np.uint8(dx * dx + dy * dy < s * s)
            every = 1
            for j in range(j0, j1):
                every &= out[j]
            if every:   # all of K marked
                break
    return out
