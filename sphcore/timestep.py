"""Timestep criteria (PHYSICS.md "integrator"): Courant, force and viscous limits per particle.

    dt_cour,i  = C_cour h_i / (c_i + h_i |div_i| + v_sig,i)   (v_sig: Monaghan-Gingold signal term;
                                                                h |div| bounds the bulk viscosity's
                                                                diffusion time 1/(f |div|) for f <= 1)
    dt_force,i = C_force sqrt(h_i / |a_i|)
    dt_visc,i  = C_visc h_i^2 / nu                             (skipped for nu = 0)
"""
import math

import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def particle_timesteps(h, ax, ay, cs, div, vsig, c_cour, c_force, c_visc, nu):
    n = h.size
    dt = np.empty(n)
    for i in prange(n):
        hi = h[i]
        t_c = c_cour * hi / (cs[i] + hi * abs(div[i]) + vsig[i])
        acc = math.sqrt(ax[i] * ax[i] + ay[i] * ay[i])
        t_f = c_force * math.sqrt(hi / acc) if acc > 0.0 else np.inf
        t_v = c_visc * hi * hi / nu if nu > 0.0 else np.inf
        dt[i] = min(t_c, t_f, t_v)
    return dt
