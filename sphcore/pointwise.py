"""Per-particle array kernels of the step, one parallel pass each (no temporaries).

Each is bitwise the numpy expression it replaces: the same IEEE operations in the same order
(numba without fastmath neither reassociates nor fuses a multiply and an add), NaN kept. They
take the serial numpy passes of the integrator out of the two-thread step. Each writes into
`out` when given (a buffer of the step's `Workspace`, or the input itself: every element is
read before it is written, so in place is safe except for `gathered`), else into a new array.
"""
import math

import numpy as np
from numba import njit, prange

from .sph.leafpass import every_leaf
from .sph.neighbours import LEAF


@njit(parallel=True, cache=True)
def axpy(a, factor, b, out=None):
    """a + factor * b (a kick: v + dt/2 a)."""
    if out is None:
        out = np.empty_like(a)
    for i in prange(a.size):
        out[i] = a[i] + factor * b[i]
    return out


@njit(parallel=True, cache=True)
def drift(x, dt, v, w, out=None):
    """x + dt * (v + w) (a drift with the XSPH correction w)."""
    if out is None:
        out = np.empty_like(x)
    for i in prange(x.size):
        out[i] = x[i] + dt * (v[i] + w[i])
    return out


@njit(parallel=True, cache=True)
def smoothing_length(m, sigma, n_neighbours, h_max, out=None):
    """min(sqrt(N_nb m / (4 pi Sigma)), h_max): N_nb neighbours inside 2h (NaN kept)."""
    four_pi = 4.0 * math.pi
    if out is None:
        out = np.empty_like(sigma)
    for i in prange(sigma.size):
        h = math.sqrt(n_neighbours * m[i] / (four_pi * sigma[i]))
        out[i] = h_max if h > h_max else h
    return out


@njit(parallel=True, cache=True)
def gathered(a, order, out=None):
    """a[order] for a 1-D array (the Hilbert reordering; out must not overlap a)."""
    if out is None:
        out = np.empty(order.size, dtype=a.dtype)
    for i in prange(order.size):
        out[i] = a[order[i]]
    return out


@njit(cache=True)
def compact(a, code):
    """Move the elements of a with code[i] == 0 to its front in order (in place, a stable
    compaction: a[:k] is then the old a[code == 0]); returns a[:k]."""
    k = 0
    for i in range(a.size):
        if code[i] == 0:
            a[k] = a[i]
            k += 1
    return a[:k]


@njit(cache=True)
def scale_column(a, column, factor, out):
    """out = factor * a[:, column] (the XSPH drift correction from the gradient pass's sums)."""
    for i in range(out.size):
        out[i] = factor * a[i, column]
    return out


@njit(parallel=True, cache=True)
def boundary_codes(x, y, x0, y0, r_in2, r_out2, code):
    """code[i] = 1 inside r_in, 2 outside r_out of (x0, y0) (r^2 against r_in2, r_out2), else 0;
    returns the number of nonzero codes."""
    removed = 0
    for i in prange(x.size):
        rx = x[i] - x0
        ry = y[i] - y0
        r2 = rx * rx + ry * ry
        c = 1 if r2 < r_in2 else (2 if r2 > r_out2 else 0)
        code[i] = c
        removed += 1 if c else 0
    return removed


@njit(parallel=True, cache=True)
def mark_within(x, y, xk, yk, ra2, code, mark):
    """code[i] = mark where code[i] == 0 and particle i is within sqrt(ra2) of (xk, yk) (an
    accretion zone); returns the number marked."""
    hits = 0
    for i in prange(x.size):
        dx = x[i] - xk
        dy = y[i] - yk
        if code[i] == 0 and dx * dx + dy * dy < ra2:
            code[i] = mark
            hits += 1
    return hits


@njit(cache=True)
def indices_of(code, value, out):
    """The indices i (ascending) with code[i] == value, into out; returns out[:count]."""
    k = 0
    for i in range(code.size):
        if code[i] == value:
            out[k] = i
            k += 1
    return out[:k]


def zero_unless(cond, a, leaves=None):
    """a[i] = 0 where not cond[i], in place (np.where(cond, a, 0.0) into a); leaves (uint8 per
    leaf of LEAF particles): only those leaves' entries (`leafpass.every_leaf`)."""
    return _zero_unless(cond, a, every_leaf(leaves, a.size))


@njit(parallel=True, cache=True)
def _zero_unless(cond, a, leaves):
    """The work of `zero_unless`, the leaf mask given."""
    n = a.size
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if not cond[i]:
                a[i] = 0.0
    return a


def merge_rows(dst, src, rows, leaves=None):
    """dst[i] = src[i] where rows[i] (np.copyto(dst, src, where=rows)), in place; leaves (uint8
    per leaf of LEAF particles, holding every row): only those leaves are visited."""
    return _merge_rows(dst, src, rows, every_leaf(leaves, dst.size))


@njit(parallel=True, cache=True)
def _merge_rows(dst, src, rows, leaves):
    """The work of `merge_rows`, the leaf mask given."""
    n = dst.size
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if rows[i]:
                dst[i] = src[i]
    return dst


@njit(cache=True)
def masked_min(a, cond):
    """min of a over cond (NaN if one of them is NaN, as np.min of a[cond]; inf if none)."""
    best = np.inf
    for i in range(a.size):
        if cond[i]:
            v = a[i]
            if v != v:
                return v
            if v < best:
                best = v
    return best
