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
import numpy as np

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


def hold_sigma(gas, sigma):
    """The held particles' Sigma back to their initial values, in sigma (an array of the gas)."""
    np.copyto(sigma, gas.b_sigma, where=gas.buffer != 0)


def hold(gas, bodies, t, vel=()):
    """Put the held particles where their orbits are at time t (positions and velocities: gas.vx,
    gas.vy and the arrays in vel, e.g. the step's predicted velocities)."""
    held = gas.buffer != 0
    r0, om, ph = gas.b_r[held], gas.b_omega[held], gas.b_phase[held]
    ang = ph + om * t
    c, s = np.cos(ang), np.sin(ang)
    gas.x[held] = bodies.x[0] + r0 * c
    gas.y[held] = bodies.y[0] + r0 * s
    vx, vy = bodies.vx[0] - r0 * om * s, bodies.vy[0] + r0 * om * c
    gas.vx[held] = vx
    gas.vy[held] = vy
    gas.sigma[held] = gas.b_sigma[held]
    for ux, uy in vel:
        ux[held] = vx
        uy[held] = vy
