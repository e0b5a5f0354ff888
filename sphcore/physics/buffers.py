"""Open boundaries that make no edge: held annuli of particles beyond them (`disc.buffer`).

With the open boundaries at the disc's edges (the paper's set-up) every edge is a free surface:
it expands into the vacuum at about the sound speed and whatever crosses the boundary is
removed. A grid code's outflow boundary copies Sigma into ghost cells instead. Here the initial
lattice continues for `disc.buffer` smoothing lengths beyond r_in and r_out with the same
Sigma and particle mass, and those particles are held on circular orbits about the star,

    r = r_0,  phi = phi_0 + Omega t,  v = r_0 Omega e_phi,  Omega = v_phi(r_0) / r_0,

v_phi the pressure-corrected equilibrium of the power-law disc, and with their initial
(power-law) Sigma and h, like the ghost cells of a grid code (a density sum would feel the
annuli's own outer edges). They enter the SPH sums of the disc particles (density, pressure,
viscosity) like any neighbour, so the disc sees a continued disc at its boundaries, but they are not integrated, never removed, and not part of the disc's
mass, records or maps. A disc particle is removed where it leaves the held annuli (the open
boundaries move to their far sides: r_lo and r_hi of `initial.buffer_extent`). Both
integrators hold them at every (sub)step. Not conservative: the held particles exchange momentum with the disc without moving (as
the ghost cells of a grid code do).
"""
import math

import numpy as np
from numba import njit, prange

from ..analytic import equilibrium_v_phi


def set_orbits(gas, bodies, t, m_star, h_over_r, slope):
    """The held particles' circular orbits from their current positions (time t)."""
    held = gas.buffer != 0
    dx, dy = gas.x - bodies.x[0], gas.y - bodies.y[0]
    r0 = np.hypot(dx, dy)
    omega = equilibrium_v_phi(r0, m_star, h_over_r, -float(slope), True) / r0
    gas.b_r = np.where(held, r0, 0.0)
    gas.b_omega = np.where(held, omega, 0.0)
    gas.b_phase = np.where(held, np.arctan2(dy, dx) - omega * t, 0.0)
    gas.b_sigma = np.where(held, gas.sigma, 0.0)


@njit(parallel=True, cache=True)
def _held_sigma(buffer, b_sigma, sigma):
    for i in prange(buffer.size):
        if buffer[i] != 0:
            sigma[i] = b_sigma[i]


def hold_sigma(gas, sigma):
    """The held particles' Sigma back to their initial values, in sigma (an array of the gas)."""
    _held_sigma(gas.buffer, gas.b_sigma, sigma)


@njit(parallel=True, cache=True)
def _held_orbits(buffer, r0, om, ph, x0, y0, vx0, vy0, t, x, y, vx, vy, ux, uy):
    """Positions and velocities of the held particles on their orbits at time t (`hold`), into
    x, y, vx, vy and, if ux.size, ux, uy (the same expressions as numpy's, in the same order:
    bitwise numpy's)."""
    for i in prange(buffer.size):
        if buffer[i] == 0:
            continue
        ang = ph[i] + om[i] * t
        c = math.cos(ang)
        s = math.sin(ang)
        x[i] = x0 + r0[i] * c
        y[i] = y0 + r0[i] * s
        vx[i] = vx0 - r0[i] * om[i] * s
        vy[i] = vy0 + r0[i] * om[i] * c
        if ux.size:
            ux[i] = vx[i]
            uy[i] = vy[i]


def hold(gas, bodies, t, vel=()):
    """Put the held particles where their orbits are at time t (positions and velocities: gas.vx,
    gas.vy and the arrays in vel, e.g. the step's predicted velocities), and their Sigma back to
    the held value."""
    none = np.empty(0)
    pairs = list(vel) or [(none, none)]
    for ux, uy in pairs:
        _held_orbits(gas.buffer, gas.b_r, gas.b_omega, gas.b_phase, float(bodies.x[0]), float(bodies.y[0]),
                     float(bodies.vx[0]), float(bodies.vy[0]), float(t), gas.x, gas.y, gas.vx, gas.vy, ux, uy)
    hold_sigma(gas, gas.sigma)
