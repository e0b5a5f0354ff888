"""The disc's boundaries: held annuli of particles beyond them (`disc.buffer`), and the
conditions they set at each edge (`disc.inner_edge`, `disc.outer_edge`; `edge_masses`, `follow`,
`stress_weights` below).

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

INNER, OUTER = 1, 2   # gas.buffer of a held particle beyond the inner and the outer edge (0: the disc's own)
SCALE_FLOOR = 1e-3    # least scale of a following annulus (an emptied edge window: Sigma 1e-3 Sigma_0, not 0)
GATE_SIGMAS = 3.0     # a conveyor annulus moves where its edge's mean flow out of the disc exceeds this many
                      # standard errors of the mean (`edge_flow`): 0.13 % of the samples of noise alone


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
    gas.b_vr = np.zeros(gas.n)


@njit(parallel=True, cache=True)
def _held_sigma(buffer, b_sigma, sigma):
    for i in prange(buffer.size):
        if buffer[i] != 0:
            sigma[i] = b_sigma[i]


def hold_sigma(gas, sigma):
    """The held particles' Sigma back to their initial values, in sigma (an array of the gas)."""
    _held_sigma(gas.buffer, gas.b_sigma, sigma)


@njit(parallel=True, cache=True)
def _held_orbits(buffer, r0, om, ph, vr, x0, y0, vx0, vy0, t, x, y, vx, vy, ux, uy):
    """Positions and velocities of the held particles on their orbits at time t (`hold`), into
    x, y, vx, vy and, if ux.size, ux, uy (the same expressions as numpy's, in the same order:
    bitwise numpy's); vr: a conveyor annulus's radial velocity (`convey`), added where not 0."""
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
        if vr[i] != 0.0:
            vx[i] += vr[i] * c
            vy[i] += vr[i] * s
        if ux.size:
            ux[i] = vx[i]
            uy[i] = vy[i]


def held_lz(gas):
    """L_z about the origin of the held particles, sum m (x v_y - y v_x) over gas.buffer != 0
    (0 without held annuli)."""
    if gas.buffer is None:
        return 0.0
    held = gas.buffer != 0
    m, x, y, vx, vy = gas.m[held], gas.x[held], gas.y[held], gas.vx[held], gas.vy[held]
    return float(np.sum(m * (x * vy - y * vx)))


def hold(gas, bodies, t, vel=(), ledger=None):
    """Put the held particles where their orbits are at time t (positions and velocities: gas.vx,
    gas.vy and the arrays in vel, e.g. the step's predicted velocities), and their Sigma back to
    the held value. ledger (output.lz_budget): adds to ledger.lz_held the L_z the reset takes
    from the held particles (what the forces on them since the last reset gave them: the disc's
    pressure and stress, the bodies' gravity), so that L_z(disc) + L_z(held) + lz_held is what
    free annuli would have kept."""
    if ledger is not None:
        before = held_lz(gas)
    none = np.empty(0)
    pairs = list(vel) or [(none, none)]
    for ux, uy in pairs:
        _held_orbits(gas.buffer, gas.b_r, gas.b_omega, gas.b_phase, gas.b_vr, float(bodies.x[0]), float(bodies.y[0]),
                     float(bodies.vx[0]), float(bodies.vy[0]), float(t), gas.x, gas.y, gas.vx, gas.vy, ux, uy)
    hold_sigma(gas, gas.sigma)
    if ledger is not None:
        ledger.lz_held += before - held_lz(gas)


# ---------------------------------------------------------------- the conditions at each edge
# (`params.Edges`; docs/physics.md, "Boundaries"):
#   held         the annulus keeps Sigma_0 and passes the viscous stress: the power-law disc continued
#                (its viscous couple included), particles removed at the annulus's far side;
#   zero_torque  the annulus keeps Sigma_0 (pressure) and passes no viscous stress: no torque acts
#                through the edge, nu Sigma -> 0 there as at a zero-torque boundary; removed at the edge;
#   follow       the annulus's Sigma (and its particles' masses) follows the disc's own edge annulus,
#                Sigma_held(r, t) = s(t) Sigma_0(r), s(t) = M_w(t) / M_w(0) (`edge_masses`), like the
#                zero-gradient ghost cells of a grid code's outflow boundary; torque passed; removed at
#                the far side;
#   outflow      follow and zero_torque: the zero-torque open edge; removed at the edge;
#   conveyor     no viscous stress through the edge, and the annulus moves with the disc's mean radial
#                flow at the edge (`convey`); a disc particle crossing the edge leaves the disc and
#                joins the annulus with its mass, Sigma and h (`join`); dropped at the far side.


def assign_edges(gas, bodies, r_in, r_out):
    """gas.buffer as INNER / OUTER by each held particle's distance to the star (files written
    before the two codes had 1 for both)."""
    if gas.buffer is None:
        return
    r = np.hypot(gas.x - bodies.x[0], gas.y - bodies.y[0])
    held = gas.buffer != 0
    gas.buffer = np.where(held, np.where(r > 0.5 * (r_in + r_out), OUTER, INNER), 0).astype(np.uint8)


def edge_masses(gas, bodies, edges):
    """(M_in, M_out): the mass of the disc's own particles in its edge annuli, weighted by a ramp
    that falls from 1 at the edge to 0 at the window's far side,

        M_in = sum_i m_i max(0, 1 - (r_i - r_in) / w_in)   over r_i >= r_in,

    (M_out likewise from r_out inwards), w the held annulus's width (`params.Edges.window_in`):
    the mass the held annulus's neighbours carry. The ramp makes a particle's weight change
    smoothly as it moves, so a lattice ring crossing the window's far side adds no jump."""
    own, _, _, _, w_in, w_out = edge_windows(gas, bodies, edges)
    m = gas.m[own]
    return float(np.dot(m, w_in)), float(np.dot(m, w_out))


def edge_windows(gas, bodies, edges):
    """(own, dx, dy, r, w_in, w_out): the mask of the disc's own particles, their offsets and
    distance from the star, and each one's ramp weight in the inner and the outer edge window
    (`edge_masses`)."""
    own = gas.buffer == 0
    dx, dy = gas.x[own] - bodies.x[0], gas.y[own] - bodies.y[0]
    r = np.hypot(dx, dy)
    w_in = np.clip(1.0 - (r - edges.r_in) / edges.window_in, 0.0, 1.0) * (r >= edges.r_in)
    w_out = np.clip(1.0 - (edges.r_out - r) / edges.window_out, 0.0, 1.0) * (r <= edges.r_out)
    return own, dx, dy, r, w_in, w_out


def follow(gas, bodies, edges, reference, ledger=None):
    """The held annuli of the follow and outflow edges at the scale s = M_w / M_w(0) of their disc
    edge annulus (`edge_masses`; reference = (M_in(0), M_out(0))): mass s m_0(b_r) (the disc's
    `initial.MassLaw`) and Sigma
    s Sigma_0 b_r^-slope (b_sigma, which `hold_sigma` writes into every evaluation); s at least
    SCALE_FLOOR (a window the disc has left: the annulus stays a particle distribution with a
    finite Sigma and the same h). Returns (s_in, s_out), NaN at an edge that does not follow.
    ledger (output.lz_budget): the L_z the mass change takes from the held particles, into
    ledger.lz_held (as `hold`)."""
    if ledger is not None:
        before = held_lz(gas)
    m_in, m_out = edge_masses(gas, bodies, edges)
    scales = []
    for code, on, mass, ref in ((INNER, edges.follow_in, m_in, reference[0]), (OUTER, edges.follow_out, m_out,
                                                                                reference[1])):
        if not on:
            scales.append(math.nan)
            continue
        s = max(mass / ref if ref > 0.0 else 0.0, SCALE_FLOOR)
        rows = np.flatnonzero(gas.buffer == code)
        gas.m[rows] = s * edges.law.mass(gas.b_r[rows])
        gas.b_sigma[rows] = s * edges.sigma0 * gas.b_r[rows] ** -edges.slope
        scales.append(s)
    if ledger is not None:
        ledger.lz_held += before - held_lz(gas)
    return tuple(scales)


def stress_weights(gas, edges, out):
    """Per particle 1, or 0 for a held particle at an edge that passes no viscous stress
    (zero_torque, outflow): the MFM force pass multiplies each pair's viscous flux by the two
    weights, so no stress acts between the disc and such an annulus (`mfm.passes.mfm_force`)."""
    out[:] = 1.0
    if not edges.torque_in:
        out[gas.buffer == INNER] = 0.0
    if not edges.torque_out:
        out[gas.buffer == OUTER] = 0.0
    return out


# ---------------------------------------------------------------- the conveyor edge
def edge_flow(gas, bodies, edges):
    """(v_in, v_out): the mass-weighted mean radial velocity of the disc's own particles in each
    edge annulus, with the ramp weights of `edge_masses`, where it points out of the disc by more
    than GATE_SIGMAS standard errors of that mean (sum w^2 (v - mean)^2 / (sum w)^2), else 0: the
    speed at which a conveyor annulus moves. The gate keeps the particle noise from moving it: a
    clipped mean of noise alone is not 0 but about 0.4 of its standard error (a nu = 0 disc's
    annulus crept in by 0.012 AU in 10 orbits, and the edge's gas followed it out of the disc)."""
    own, dx, dy, r, ramp_in, ramp_out = edge_windows(gas, bodies, edges)
    v_r = ((gas.vx[own] - bodies.vx[0]) * dx + (gas.vy[own] - bodies.vy[0]) * dy) / r
    m = gas.m[own]
    flows = []
    for w, sign in ((m * ramp_in, -1.0), (m * ramp_out, 1.0)):
        total = w.sum()
        if total <= 0.0:
            flows.append(0.0)
            continue
        mean = float(np.dot(w, v_r) / total)
        error = math.sqrt(float(np.dot(w * w, (v_r - mean) ** 2))) / total
        flows.append(mean if sign * mean > GATE_SIGMAS * error else 0.0)
    return tuple(flows)


def convey(gas, bodies, edges, t, dt, m_star, h_over_r):
    """Move each conveyor annulus over dt with its edge's mean flow (`edge_flow`), the way a grid
    code's zero-gradient ghost cells copy the last cell's velocity: a held particle's radius
    b_r += v dt, its angular velocity the pressure-corrected equilibrium at the new radius (its
    angle at t kept), b_vr = v (the radial velocity `hold` gives it, so the faces between the
    disc and the annulus see no jump of v_r). Without it the annulus stands still, and the gas
    that the viscous torque drives in has to push into a wall of particles that do not move.
    Returns (v_in, v_out), NaN at an edge that is no conveyor."""
    flows = edge_flow(gas, bodies, edges)
    out = []
    for code, on, v in ((INNER, edges.conveyor_in, flows[0]), (OUTER, edges.conveyor_out, flows[1])):
        if not on:
            out.append(math.nan)
            continue
        rows = np.flatnonzero(gas.buffer == code)
        angle = gas.b_phase[rows] + gas.b_omega[rows] * t
        r0 = gas.b_r[rows] + v * dt
        omega = equilibrium_v_phi(r0, m_star, h_over_r, -float(edges.slope), True) / r0
        gas.b_r[rows] = r0
        gas.b_omega[rows] = omega
        gas.b_phase[rows] = angle - omega * t
        gas.b_vr[rows] = v
        out.append(v)
    return tuple(out)


def join(gas, bodies, edges, code, t, m_star, h_over_r):
    """The disc particles that crossed a conveyor edge (removal code 1 inner, 2 outer) join its
    annulus instead of leaving the run: held from now on at their radius, angle, Sigma and h,
    with the pressure-corrected equilibrium rotation and their own radial velocity (clipped out
    of the disc) until the next `convey` sets the annulus's. Their code is cleared (they stay);
    returns the mass that joined each annulus (m_in, m_out), which has left the disc."""
    masses = []
    for value, on, sign in ((1, edges.conveyor_in, -1.0), (2, edges.conveyor_out, 1.0)):
        rows = np.flatnonzero(code == value) if on else np.empty(0, dtype=np.int64)
        if rows.size == 0:
            masses.append(0.0)
            continue
        dx, dy = gas.x[rows] - bodies.x[0], gas.y[rows] - bodies.y[0]   # the crossers only (every substep)
        r0 = np.hypot(dx, dy)
        v_r = ((gas.vx[rows] - bodies.vx[0]) * dx + (gas.vy[rows] - bodies.vy[0]) * dy) / r0
        omega = equilibrium_v_phi(r0, m_star, h_over_r, -float(edges.slope), True) / r0
        gas.buffer[rows] = INNER if value == 1 else OUTER
        gas.b_r[rows] = r0
        gas.b_omega[rows] = omega
        gas.b_phase[rows] = np.arctan2(dy, dx) - omega * t
        gas.b_sigma[rows] = gas.sigma[rows]
        gas.b_vr[rows] = np.maximum(sign * v_r, 0.0) * sign
        code[rows] = 0
        masses.append(float(gas.m[rows].sum()))
    return tuple(masses)


def past_far_side(gas, edges):
    """Held particles of a conveyor annulus that have passed its far side (b_r < r_in - window_in,
    or > r_out + window_out): a boolean mask."""
    inner = edges.conveyor_in & (gas.buffer == INNER) & (gas.b_r < edges.far_in)
    outer = edges.conveyor_out & (gas.buffer == OUTER) & (gas.b_r > edges.far_out)
    return inner | outer
