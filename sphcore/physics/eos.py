"""Equation of state: the locally isothermal disc (paper Sect. 2).

    c_s(r) = (H/r) v_kep(r) = sqrt((H/r)^2 G M_star / r),    p = c_s^2 Sigma,

with r the distance to the star; H/r (the inverse Mach number) is `eos.h_over_r`.
"""
import math

import numpy as np
from numba import njit, prange

from ..sph.leafpass import every_leaf
from ..sph.neighbours import LEAF


def isothermal(x, y, x0, y0, c2, sigma, out=None, leaves=None):
    """Locally isothermal c_s = sqrt(c2 / r) and p = c_s^2 Sigma, r the distance to (x0, y0),
    c2 = (H/r)^2 G M_star; returns (cs, p) (into out = (cs, p) if given). leaves (uint8 per
    leaf of LEAF particles): only those leaves' entries (`leafpass.every_leaf`)."""
    if out is None:
        out = (np.empty_like(sigma), np.empty_like(sigma))
    return _isothermal(x, y, float(x0), float(y0), float(c2), sigma, out[0], out[1], every_leaf(leaves, sigma.size))


@njit(parallel=True, cache=True)
def _isothermal(x, y, x0, y0, c2, sigma, cs, pressure, leaves):
    """The work of `isothermal`, every argument given."""
    n = sigma.size
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            rx = x[i] - x0
            ry = y[i] - y0
            cs2 = c2 / math.sqrt(rx * rx + ry * ry)
            cs[i] = math.sqrt(cs2)
            pressure[i] = cs2 * sigma[i]
    return cs, pressure
