"""Per-particle array kernels of the step, one parallel pass each (no temporaries).

Each is bitwise the numpy expression it replaces: the same IEEE operations in the same order
(numba without fastmath neither reassociates nor fuses a multiply and an add), NaN kept. They
take the serial numpy passes of the integrator out of the two-thread step.
"""
import math

import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def axpy(a, factor, b):
    """a + factor * b (a kick: v + dt/2 a)."""
    out = np.empty_like(a)
    for i in prange(a.size):
        out[i] = a[i] + factor * b[i]
    return out


@njit(parallel=True, cache=True)
def drift(x, dt, v, w):
    """x + dt * (v + w) (a drift with the XSPH correction w)."""
    out = np.empty_like(x)
    for i in prange(x.size):
        out[i] = x[i] + dt * (v[i] + w[i])
    return out


@njit(parallel=True, cache=True)
def smoothing_length(m, sigma, n_neighbours, h_max):
    """min(sqrt(N_nb m / (4 pi Sigma)), h_max): N_nb neighbours inside 2h (NaN kept)."""
    four_pi = 4.0 * math.pi
    out = np.empty_like(sigma)
    for i in prange(sigma.size):
        h = math.sqrt(n_neighbours * m[i] / (four_pi * sigma[i]))
        out[i] = h_max if h > h_max else h
    return out


@njit(parallel=True, cache=True)
def isothermal(x, y, x0, y0, c2, sigma):
    """Locally isothermal c_s = sqrt(c2 / r) and p = c_s^2 Sigma, r the distance to (x0, y0),
    c2 = (H/r)^2 G M_star; returns (cs, p)."""
    cs = np.empty_like(sigma)
    pressure = np.empty_like(sigma)
    for i in prange(sigma.size):
        rx = x[i] - x0
        ry = y[i] - y0
        cs2 = c2 / math.sqrt(rx * rx + ry * ry)
        cs[i] = math.sqrt(cs2)
        pressure[i] = cs2 * sigma[i]
    return cs, pressure


@njit(parallel=True, cache=True)
def gathered(a, order):
    """a[order] for a 1-D array (the Hilbert reordering)."""
    out = np.empty(order.size, dtype=a.dtype)
    for i in prange(order.size):
        out[i] = a[order[i]]
    return out
