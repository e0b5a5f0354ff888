"""The 2D cubic B-spline (M4) kernel, support 2h.

W(r, h) = 10 / (7 pi h^2) * w(q), q = r / h, with
    w(q) = 1 - 3/2 q^2 + 3/4 q^3        for 0 <= q < 1
         = 1/4 (2 - q)^3                for 1 <= q < 2
         = 0                            for q >= 2
(Monaghan & Lattanzio 1985; docs/physics.md "Kernel"). The functions are branch-light scalar
`@njit(inline)` helpers meant to be called inside the pair loops of `sph/reference.py`.
"""
import math

from numba import njit

SIGMA_2D = 10.0 / (7.0 * math.pi)   # 2D normalisation constant of M4


@njit(inline="always", fastmath=False, cache=True)
def w_m4(r, h):
    """Kernel value W(r, h) [1/length^2]."""
    q = r / h
    norm = SIGMA_2D / (h * h)
    if q < 1.0:
        return norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return norm * 0.25 * t * t * t
    return 0.0


@njit(inline="always", fastmath=False, cache=True)
def dw_m4(r, h):
    """Radial derivative dW/dr (r, h) [1/length^3]; <= 0 everywhere, 0 at r = 0."""
    q = r / h
    norm = SIGMA_2D / (h * h * h)
    if q < 1.0:
        return norm * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -norm * 0.75 * t * t
    return 0.0


@njit(cache=True)
def w_array(r, h):
    out = r.copy()
    for k in range(r.size):
        out[k] = w_m4(r[k], h)
    return out


@njit(cache=True)
def dw_array(r, h):
    out = r.copy()
    for k in range(r.size):
        out[k] = dw_m4(r[k], h)
    return out
