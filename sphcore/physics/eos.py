"""Equation of state: the locally isothermal disc (paper Sect. 2).

    c_s(r) = (H/r) v_kep(r) = sqrt((H/r)^2 G M_star / r),    p = c_s^2 Sigma,

with r the distance to the star; H/r (the inverse Mach number) is `eos.h_over_r`.
"""
import math

import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def isothermal(x, y, x0, y0, c2, sigma, out=None):
    """Locally isothermal c_s = sqrt(c2 / r) and p = c_s^2 Sigma, r the distance to (x0, y0),
    c2 = (H/r)^2 G M_star; returns (cs, p) (into out = (cs, p) if given)."""
    if out is None:
        cs = np.empty_like(sigma)
        pressure = np.empty_like(sigma)
    else:
        cs, pressure = out
    for i in prange(sigma.size):
        rx = x[i] - x0
        ry = y[i] - y0
        cs2 = c2 / math.sqrt(rx * rx + ry * ry)
        cs[i] = math.sqrt(cs2)
        pressure[i] = cs2 * sigma[i]
    return cs, pressure
