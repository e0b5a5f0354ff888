"""Single-precision operands of the pair passes (`sph.pair_precision: float32`).

The pair passes (`passes.py`) compute in the dtype of the h they are given. With float32
operands a vector register holds twice the pairs (8 on AVX2, 16 on AVX-512), and the square
roots and divisions are cheaper; each run's sums are float32, the row's sums of its runs
float64, and every output is float64. The state, the integrators and every per-particle
quantity stay float64: only the copies the pair loops read are float32.

Positions are split, x = hi + lo with hi = float32(x) and lo = float32(x - hi), because a float32
x alone keeps only 6e-8 of |x| (at 25 AU, 1.5e-6 AU: 3e-5 of an h of 0.05 AU), while a pair
needs 6e-8 of r_ij. `passes.pair_offset` forms (hi_i - hi_j) + (lo_i - lo_j), exact in its first
difference for neighbours, so dx carries float32's relative precision of r_ij.

An evaluation of a few active particles (individual timesteps) reads the particles of a few
leaves only: `read_leaves` marks them (every candidate leaf of the walked leaves), and the
copies are made for those leaves alone (the other entries keep stale values that no pair reads).
"""
import numpy as np
from numba import njit, prange

from .leafpass import every_leaf
from .neighbours import LEAF


@njit(cache=True)
def read_leaves(cstart, cleaf, out):
    """uint8 per leaf (into out, n_leaf): the leaves some leaf's candidate list holds, i.e. every
    leaf whose particles the pair passes can read with these candidates (`leafpass.leaf_candidates`:
    a leaf that was not walked has no list, so its rows read nothing)."""
    out[:] = 0
    for c in range(cstart[cstart.size - 1]):
        out[cleaf[c]] = 1
    return out


@njit(parallel=True, cache=True)
def to_single(a, out, leaves):
    """out[c, k] = float32(a[c, k]) for the rows (c, n) of a and the k of the leaves marked in
    leaves (uint8 per leaf of LEAF particles; every leaf: `leafpass.every_row`)."""
    rows, n = a.shape
    n_leaf = (n + LEAF - 1) // LEAF
    for leaf in prange(n_leaf):
        if leaves[leaf] == 0:
            continue
        for c in range(rows):
            for k in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                out[c, k] = np.float32(a[c, k])
    return out


@njit(parallel=True, cache=True)
def split_positions(x, y, hi_x, hi_y, lo, leaves):
    """hi_x = float32(x), lo[0] = float32(x - hi_x), and the same for y into hi_y and lo[1],
    for the leaves marked in leaves (as in `to_single`)."""
    n = x.size
    n_leaf = (n + LEAF - 1) // LEAF
    for leaf in prange(n_leaf):
        if leaves[leaf] == 0:
            continue
        for k in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            hx = np.float32(x[k])
            hy = np.float32(y[k])
            hi_x[k] = hx
            hi_y[k] = hy
            lo[0, k] = np.float32(x[k] - np.float64(hx))
            lo[1, k] = np.float32(y[k] - np.float64(hy))


def single(ws, key, a, leaves=None):
    """A float32 copy of the C-contiguous float64 array a (n) or (c, n) (the particle index last),
    in the workspace buffer "f32_" + key (valid until the next call with that key); leaves: only
    those leaves' entries (`to_single`; None: every leaf)."""
    a2 = a.reshape(-1, a.shape[-1])
    out = ws.array("f32_" + key, a.size, dtype=np.float32).reshape(a2.shape)
    return to_single(a2, out, _leaf_mask(leaves, a2.shape[1], ws)).reshape(a.shape)


def positions(ws, x, y, leaves=None):
    """(hi_x, hi_y, lo): the float32 split of the positions (module docstring), lo (2, n); leaves:
    only those leaves' entries."""
    n = x.size
    hi_x = ws.array("f32_x", n, dtype=np.float32)
    hi_y = ws.array("f32_y", n, dtype=np.float32)
    lo = ws.array("f32_lo", 2 * n, dtype=np.float32).reshape(2, n)
    split_positions(x, y, hi_x, hi_y, lo, _leaf_mask(leaves, n, ws))
    return hi_x, hi_y, lo


def _leaf_mask(leaves, n, ws):
    """leaves, or every leaf of n particles marked (`leafpass.every_leaf`: one compiled copy kernel
    for full and partial evaluations)."""
    return every_leaf(leaves, n, ws, "f32_every")


class Operands:
    """The arrays the pair passes read per neighbour, in the passes' precision: with on False the
    float64 arrays themselves; with on True their float32 copies in the workspace ws, for the
    leaves `leaves` (uint8 per leaf, `read_leaves`; None: every leaf)."""

    def __init__(self, on, ws, leaves=None):
        self.on, self.ws, self.leaves = on, ws, leaves

    def __call__(self, key, a):
        """a, or its float32 copy (`single`, buffer key)."""
        return single(self.ws, key, a, self.leaves) if self.on else a

    def positions(self, x, y):
        """(x, y, lo) for the passes: (x, y, None), or the float32 split (`positions`)."""
        return positions(self.ws, x, y, self.leaves) if self.on else (x, y, None)
