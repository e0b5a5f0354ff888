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
"""
import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def to_single(a, out):
    """out[k] = float32(a[k]) (1-D, the same size)."""
    for k in prange(a.size):
        out[k] = np.float32(a[k])
    return out


@njit(parallel=True, cache=True)
def split_positions(x, y, hi_x, hi_y, lo):
    """hi_x = float32(x), lo[0] = float32(x - hi_x), and the same for y into hi_y and lo[1]."""
    for k in prange(x.size):
        hx = np.float32(x[k])
        hy = np.float32(y[k])
        hi_x[k] = hx
        hi_y[k] = hy
        lo[0, k] = np.float32(x[k] - np.float64(hx))
        lo[1, k] = np.float32(y[k] - np.float64(hy))


def single(ws, key, a):
    """A float32 copy of the C-contiguous float64 array a, in the workspace buffer "f32_" + key
    (valid until the next call with that key)."""
    out = ws.array("f32_" + key, a.size, dtype=np.float32)
    return to_single(a.reshape(-1), out).reshape(a.shape)


def positions(ws, x, y):
    """(hi_x, hi_y, lo): the float32 split of the positions (module docstring), lo (2, n)."""
    n = x.size
    hi_x = ws.array("f32_x", n, dtype=np.float32)
    hi_y = ws.array("f32_y", n, dtype=np.float32)
    lo = ws.array("f32_lo", 2 * n, dtype=np.float32).reshape(2, n)
    split_positions(x, y, hi_x, hi_y, lo)
    return hi_x, hi_y, lo
