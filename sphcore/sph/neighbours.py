"""Neighbour search: Morton (Z-order) or Hilbert sort, a bounding-box tree over the sorted particles,
and a compressed neighbour list built in gather form.

A pair (i, j) interacts when r_ij < 2 h_ij = h_i + h_j (symmetric: both see each other), so a
query for particle i descends every tree node whose box lies closer than h_i + max(h in node).
This handles smoothing lengths that vary by orders of magnitude (a gap, a spreading ring)
without searching a radius set by the largest h. Cost O(N log N) for the build and O(N N_nb)
for the list; never O(N^2).

The simulation reorders its particle arrays by `hilbert_order` before each evaluation, so
neighbours are close in memory. The production step does not build this list: it uses the
leaf passes of `leafpass.py` (same tree idea, no list, vectorised); `neighbour_list` and the
list-based passes of `sph/reference.py` remain the reference implementation (tests, ring torques). The tree is implicit: leaves hold LEAF consecutive sorted
particles, node k has children 2k and 2k+1, the root is node 1.
"""
import numpy as np
from numba import njit, prange

LEAF = 16          # particles per tree leaf (also the SIMD inner loop length of leafpass.py)
HALF = LEAF // 2   # particles per half leaf: the granularity of the flags (`leafpass.leaf_masks`)
BOTH_HALVES = 3    # the flag of a whole leaf (bit s: half s)
MAX_DEPTH = 64     # traversal stack size (the tree depth is log2(N / LEAF) + 1)
CHUNK = 64         # leaves per parallel work item of the candidate search and the flags (`leafpass`)


@njit(cache=True)
def _spread_bits(v):
    v = v & 0x0000FFFF
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    v = (v | (v << 1)) & 0x55555555
    return v


@njit(parallel=True, cache=True)
def _quantised(x, y, out=None):
    """Positions as 16-bit integers per axis over their common bounding square (for curve keys);
    into out = (ix, iy) if given."""
    xmin, ymin = x.min(), y.min()
    span = max(x.max() - xmin, y.max() - ymin)
    scale = 65535.0 / span if span > 0 else 0.0
    if out is None:
        ix = np.empty(x.size, dtype=np.int64)
        iy = np.empty(x.size, dtype=np.int64)
    else:
        ix, iy = out
    for i in prange(x.size):
        ix[i] = np.int64((x[i] - xmin) * scale)
        iy[i] = np.int64((y[i] - ymin) * scale)
    return ix, iy


@njit(cache=True)
def morton_keys(x, y):
    """32-bit Z-order keys of positions quantised to 16 bits per axis over their bounding box."""
    n = x.size
    keys = np.empty(n, dtype=np.int64)
    if n == 0:
        return keys
    qx, qy = _quantised(x, y)
    for i in range(n):
        keys[i] = (_spread_bits(qx[i]) | (_spread_bits(qy[i]) << 1))
    return keys


def morton_order(x, y):
    """Permutation that sorts particles along the Z-order curve (stable, deterministic)."""
    return np.argsort(morton_keys(x, y), kind="stable")


@njit(parallel=True, cache=True)
def hilbert_keys(x, y, out=None):
    """32-bit Hilbert-curve keys of positions quantised to 16 bits per axis over their bounding box.

    Consecutive Hilbert keys are always adjacent cells (the Z curve jumps), so LEAF consecutive
    particles form compact boxes: about 25% fewer candidate pairs in the leaf passes.
    out = (keys, ix, iy): the keys and the quantised positions' scratch (int64, n each)."""
    n = x.size
    if out is None:
        keys = np.empty(n, dtype=np.int64)
        scratch = (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
    else:
        keys = out[0]
        scratch = (out[1], out[2])
    if n == 0:
        return keys
    qx, qy = _quantised(x, y, scratch)
    for i in prange(n):
        ix = qx[i]
        iy = qy[i]
        d = 0
        s = 32768
        while s > 0:
            rx = 1 if (ix & s) > 0 else 0
            ry = 1 if (iy & s) > 0 else 0
            d += s * s * ((3 * rx) ^ ry)
            if ry == 0:
                if rx == 1:
                    ix = 65535 - ix
                    iy = 65535 - iy
                ix, iy = iy, ix
            s //= 2
        keys[i] = d
    return keys


def hilbert_order(x, y, ws=None):
    """Permutation that sorts particles along the Hilbert curve (stable, deterministic): the
    stable argsort of `hilbert_keys`, which is unique (ties in key order of index), so
    `radix_argsort` with the buffers of the Workspace ws gives the same permutation."""
    if ws is None:
        return np.argsort(hilbert_keys(x, y), kind="stable")
    n = x.size
    keys = hilbert_keys(x, y, (ws.array("hilbert_keys", n, dtype=np.int64),
                               ws.array("hilbert_ix", n, dtype=np.int64),
                               ws.array("hilbert_iy", n, dtype=np.int64)))
    return radix_argsort(keys, ws.array("hilbert_order", n, dtype=np.int64),
                         ws.array("hilbert_ix", n, dtype=np.int64), ws.array("hilbert_iy", n, dtype=np.int64),
                         ws.array("radix_count", RADIX_CHUNKS * RADIX, dtype=np.int64))


RADIX = 1 << 11   # digit values of `radix_argsort` (3 passes for the 32-bit Hilbert keys)
RADIX_CHUNKS = 8  # contiguous chunks of the keys, counted and scattered in parallel (any number gives the same order)


@njit(parallel=True, cache=True)
def _radix_pass(src_k, src_i, dst_k, dst_i, shift, count):
    """One stable counting pass on the digit (key >> shift) & (RADIX - 1), src -> dst. The keys
    are cut into count.size // RADIX contiguous chunks; chunk ch's elements of digit d go to
    dst[count[ch RADIX + d] ...] in their order, after those of digit d of the chunks before it
    (the offsets of a serial prefix over (digit, chunk)): the order of the serial pass."""
    n = src_k.size
    chunks = max(1, count.size // RADIX)
    size = (n + chunks - 1) // chunks
    for ch in prange(chunks):
        base = ch * RADIX
        for d in range(RADIX):
            count[base + d] = 0
        for i in range(ch * size, min(n, (ch + 1) * size)):
            count[base + ((src_k[i] >> shift) & (RADIX - 1))] += 1
    total = 0
    for d in range(RADIX):
        for ch in range(chunks):
            c = count[ch * RADIX + d]
            count[ch * RADIX + d] = total
            total += c
    for ch in prange(chunks):
        base = ch * RADIX
        for i in range(ch * size, min(n, (ch + 1) * size)):
            d = base + ((src_k[i] >> shift) & (RADIX - 1))
            pos = count[d]
            dst_i[pos] = src_i[i]
            dst_k[pos] = src_k[i]
            count[d] = pos + 1


@njit(parallel=True, cache=True)
def radix_argsort(keys, order, scratch_index, scratch_key, count):
    """Stable argsort of non-negative int64 keys < 2^33 (LSD radix sort, 11-bit digits) into
    order, with scratch arrays of the same size and count[k RADIX] (k chunks, `_radix_pass`): no allocation
    (keys is overwritten). Equal to np.argsort(keys, kind="stable"), the one stable order
    (`_radix_pass`: the chunks are counted and scattered in parallel)."""
    n = keys.size
    for i in prange(n):
        order[i] = i
    _radix_pass(keys, order, scratch_key, scratch_index, 0, count)
    _radix_pass(scratch_key, scratch_index, keys, order, 11, count)
    _radix_pass(keys, order, scratch_key, scratch_index, 22, count)
    # after an odd number of passes the result is in scratch_index
    for i in prange(n):
        order[i] = scratch_index[i]
    return order


@njit(cache=True)
def tree_size(n):
    """(n_leaf, p2): the leaves of n particles (LEAF each, at least one) and the leaves of the
    tree's bottom level, the power of two >= n_leaf (`build_tree`)."""
    n_leaf = max(1, (n + LEAF - 1) // LEAF)
    p2 = 1
    while p2 < n_leaf:
        p2 *= 2
    return n_leaf, p2


@njit(inline="always", cache=True)
def span_box(x, y, h, j0, j1, out, k):
    """out[k] = (x min, x max, y min, y max, h max) of particles j0 ... j1 - 1; an empty span
    gets an empty box (min +inf, max -inf, h -1), which no particle reaches."""
    x0 = np.inf
    x1 = -np.inf
    y0 = np.inf
    y1 = -np.inf
    hm = -1.0
    for j in range(j0, j1):
        x0 = min(x0, x[j])
        x1 = max(x1, x[j])
        y0 = min(y0, y[j])
        y1 = max(y1, y[j])
        hm = max(hm, h[j])
    out[k, 0] = x0
    out[k, 1] = x1
    out[k, 2] = y0
    out[k, 3] = y1
    out[k, 4] = hm


@njit(parallel=True, cache=True)
def build_tree(x, y, h, out=None):
    """Node boxes (xmin, xmax, ymin, ymax, hmax) of the implicit tree over sorted particles.

    Returns (box[n_nodes, 5], n_leaf_pow2). Empty nodes have an inverted box and hmax = -1.
    out: a (rows >= 2 p2, 5) buffer to use (its first 2 p2 rows), else a new array.
    The leaves in parallel (each from its particles in order), the levels above serially.
    """
    n = x.size
    n_leaf, p2 = tree_size(n)
    if out is not None and out.shape[0] >= 2 * p2:
        box = out[:2 * p2]
    else:
        box = np.empty((2 * p2, 5))
    for k in range(p2):
        box[k, 0] = np.inf
        box[k, 1] = -np.inf
        box[k, 2] = np.inf
        box[k, 3] = -np.inf
        box[k, 4] = -1.0
    for leaf in prange(p2):
        span_box(x, y, h, leaf * LEAF, min(n, (leaf + 1) * LEAF), box, p2 + leaf)
    fill_levels(box, p2)
    return box, p2


@njit(cache=True)
def fill_levels(box, p2):
    """The nodes above the p2 leaves of a tree (`build_tree`), each the union of its two
    children's boxes and the larger h max, bottom up (serial: a level reads the one below)."""
    for k in range(p2 - 1, 0, -1):
        a = 2 * k
        b = 2 * k + 1
        box[k, 0] = min(box[a, 0], box[b, 0])
        box[k, 1] = max(box[a, 1], box[b, 1])
        box[k, 2] = min(box[a, 2], box[b, 2])
        box[k, 3] = max(box[a, 3], box[b, 3])
        box[k, 4] = max(box[a, 4], box[b, 4])
    return box


@njit(cache=True)
def _leaf_candidates(leaf, box, p2, out, stack, ascending=False):
    """Leaves that may hold a neighbour of some particle of `leaf`; returns their count.

    A leaf L can interact with leaf K when the boxes lie closer than hmax_L + hmax_K.
    With `ascending` the left child is visited first, so the leaves come out in ascending order.
    stack: the caller's int64 scratch of MAX_DEPTH entries (one per thread's chunk of leaves)."""
    k_leaf = p2 + leaf
    reach_l = box[k_leaf, 4]
    stack[0] = 1
    top = 1
    count = 0
    while top > 0:
        top -= 1
        k = stack[top]
        if box[k, 4] < 0.0:
            continue
        dx = max(box[k, 0] - box[k_leaf, 1], 0.0, box[k_leaf, 0] - box[k, 1])
        dy = max(box[k, 2] - box[k_leaf, 3], 0.0, box[k_leaf, 2] - box[k, 3])
        reach = reach_l + box[k, 4]
        if dx * dx + dy * dy >= reach * reach:
            continue
        if k >= p2:
            out[count] = k - p2
            count += 1
        else:
            stack[top] = 2 * k + 1 if ascending else 2 * k
            stack[top + 1] = 2 * k if ascending else 2 * k + 1
            top += 2
    return count


@njit(cache=True)
def _leaf_pairs(leaf, cand, n_cand, x, y, h, start, out, write):
    """Count, or write from out[start[i]], the neighbours of every particle of `leaf`."""
    n = x.size
    for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
        xi = x[i]
        yi = y[i]
        hi = h[i]
        c = 0
        pos = start[i] if write else 0
        for q in range(n_cand):
            other = cand[q]
            for j in range(other * LEAF, min(n, (other + 1) * LEAF)):
                dx = xi - x[j]
                dy = yi - y[j]
                s = hi + h[j]
                if dx * dx + dy * dy < s * s and j != i:
                    if write:
                        out[pos + c] = j
                    c += 1
        if not write:
            start[i + 1] = c


@njit(parallel=True, cache=True)
def neighbour_list(x, y, h):
    """CSR neighbour list: neighbours of i are nbr[start[i]:start[i+1]] (j != i, r < h_i + h_j).

    Queries are made per leaf (LEAF particles share one tree walk), then every particle of the
    leaf is tested against the particles of the candidate leaves. Two sweeps: count, then fill.
    """
    n = x.size
    box, p2 = build_tree(x, y, h)
    n_leaf = max(1, (n + LEAF - 1) // LEAF)
    start = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    # candidate leaves of every leaf: count, then store (a walk per leaf is cheap)
    n_cand = np.zeros(n_leaf, dtype=np.int64)
    n_chunk = (n_leaf + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunk):
        buf = np.empty(p2, dtype=np.int64)        # one scratch buffer per chunk of leaves
        stack = np.empty(MAX_DEPTH, dtype=np.int64)
        for leaf in range(chunk * CHUNK, min(n_leaf, (chunk + 1) * CHUNK)):
            n_cand[leaf] = _leaf_candidates(leaf, box, p2, buf, stack)
    cand = np.empty((n_leaf, n_cand.max()), dtype=np.int64)
    for chunk in prange(n_chunk):
        buf = np.empty(p2, dtype=np.int64)
        stack = np.empty(MAX_DEPTH, dtype=np.int64)
        for leaf in range(chunk * CHUNK, min(n_leaf, (chunk + 1) * CHUNK)):
            c = _leaf_candidates(leaf, box, p2, buf, stack)
            cand[leaf, :c] = buf[:c]
    for leaf in prange(n_leaf):
        _leaf_pairs(leaf, cand[leaf], n_cand[leaf], x, y, h, start, dummy, False)
    for i in range(n):
        start[i + 1] += start[i]
    nbr = np.empty(start[n], dtype=np.int32)
    for leaf in prange(n_leaf):
        _leaf_pairs(leaf, cand[leaf], n_cand[leaf], x, y, h, start, nbr, True)
    return start, nbr


@njit(cache=True)
def brute_force_counts(x, y, h):
    """O(N^2) reference neighbour counts (tests only)."""
    n = x.size
    counts = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            if j != i:
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                s = h[i] + h[j]
                if dx * dx + dy * dy < s * s:
                    counts[i] += 1
    return counts
