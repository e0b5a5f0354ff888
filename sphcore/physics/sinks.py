"""Where particles leave the run: accretion onto the planets and the open boundaries.

- Roche radius (Eggleton 1983, paper eq. 24) of each planet with the current separation from
  the star; with a fixed orbit and the 'fixed' accretion model the planet's Roche lobe stays
  as at the start (its initial mass), as in the paper.
- Accretion: a particle closer than accretion_radius * r_Roche to planet k is removed; in the
  'growing' model its mass and momentum go to the planet, in 'fixed' the planet's mass stays;
  every accreted mass is recorded with its time (`Ledger.events`).
- Open boundaries: particles inside r_in or outside r_out (distance to the star) are removed,
  their mass recorded per boundary, so that disc + accreted + lost = initial to round-off.
  With held annuli beyond the boundaries (`buffers.py`) a particle is removed at their far
  side, but its mass counts as lost once it has crossed the boundary on the disc's side
  (`mass_split`): the records' disc mass is what lies between the disc's boundaries. At a
  conveyor edge a crossing particle leaves the disc (its mass counted as lost) but stays as a
  held particle of the moving annulus until it passes the annulus's far side (`buffers.join`).
"""
import math

import numpy as np

from ..analytic import eggleton_roche_radius
from ..pointwise import boundary_codes, indices_of, mark_within
from . import buffers

HELD = 255      # removal code of a held particle while the accretion zones are marked (never removed)
DROPPED = 254   # removal code of a conveyor annulus's held particle past its far side (`buffers.convey`)


def roche_radii(params, bodies):
    """Eggleton Roche radius of each body (0 for the star), with the current separation."""
    out = np.zeros(1 + params.n_planets)
    for k, pl in enumerate(params.planets, start=1):
        m_p = bodies.m[k]
        if pl.accretion == "fixed" and pl.orbit == "fixed":
            m_p = pl.mass   # the Roche lobe stays as at the start
        sep = math.hypot(bodies.x[k] - bodies.x[0], bodies.y[k] - bodies.y[0])
        out[k] = eggleton_roche_radius(m_p / bodies.m[0], sep)
    return out


def mass_split(params, gas, bodies):
    """(disc, beyond_in, beyond_out): the mass of the integrated particles between the disc's
    boundaries params.edge_in and edge_out (distance to the star), and inside / outside them
    (the particles on their way through the held annuli, not yet removed; 0 without annuli)."""
    d = gas.disc()
    if d is None:
        return gas.disc_mass(), 0.0, 0.0
    r2 = (gas.x - bodies.x[0]) ** 2 + (gas.y - bodies.y[0]) ** 2
    m = np.where(d, gas.m, 0.0)
    beyond_in = float(m[r2 < params.edge_in ** 2].sum())
    beyond_out = float(m[r2 > params.edge_out ** 2].sum())
    return float(m.sum()) - beyond_in - beyond_out, beyond_in, beyond_out


def remove_particles(params, gas, bodies, derivs, ledger, t, ws, vel=None, on_removal=()):
    """Accrete and apply the open boundaries (module docstring); returns the number removed.

    vel: the gas velocities (vx, vy) at time t if gas.vx, gas.vy are not (individual steps:
    the half-kicked velocities of particles in the middle of their step). derivs: the last
    evaluation's results, whose per-particle arrays are compacted with the particles (the next
    timestep reads them with gas.h, gas.ax, gas.ay). on_removal: callables f(code), called
    with the removal code of every particle (0 kept, 1 inner boundary, 2 outer, 2 + k accreted
    by planet k, DROPPED a conveyor's held particle past its far side) before anything is
    removed (the crossers of a conveyor edge have joined its annulus by then: code 0, held)."""
    n = gas.n
    vx_now, vy_now = vel if vel is not None else (gas.vx, gas.vy)
    code = ws.array("removal_code", n, dtype=np.uint8)
    index = ws.array("removal_index", n, dtype=np.int64)
    removed = boundary_codes(gas.x, gas.y, bodies.x[0], bodies.y[0], params.r_in ** 2, params.r_out ** 2, code)
    held = None
    if gas.buffer is not None:   # the held annuli lie beyond the boundaries and stay (`buffers.py`):
        held = gas.buffer != 0   # marked as taken while the accretion zones are marked, then kept
        code[held] = HELD
        removed = int(np.count_nonzero(code)) - int(np.count_nonzero(held))
    roche = roche_radii(params, bodies)
    zones = []
    for k, pl in enumerate(params.planets, start=1):
        if pl.accretion == "none":
            continue
        ra = pl.accretion_radius * roche[k]
        if mark_within(gas.x, gas.y, bodies.x[k], bodies.y[k], ra * ra, code, 2 + k):
            zones.append((k, pl))
    removed += len(zones)
    if held is not None:
        code[held] = 0
    edges = params.edges
    if edges is not None and edges.any_conveyor:   # the crossers join the annulus; its far side drops it
        m_in, m_out = buffers.join(gas, bodies, edges, code, t, params.m_star, params.h_over_r)
        ledger.lost_inner += m_in
        ledger.lost_outer += m_out
        code[buffers.past_far_side(gas, edges)] = DROPPED
        removed = int(np.count_nonzero(code))
    if not removed:
        return 0
    for hook in on_removal:
        hook(code)
    ledger.lost_inner += float(gas.m[indices_of(code, 1, index)].sum())
    ledger.lost_outer += float(gas.m[indices_of(code, 2, index)].sum())
    for k, pl in zones:
        hit = indices_of(code, 2 + k, index)
        dm = float(gas.m[hit].sum())
        if pl.accretion == "growing":
            mom_x = bodies.m[k] * bodies.vx[k] + float(np.sum(gas.m[hit] * vx_now[hit]))
            mom_y = bodies.m[k] * bodies.vy[k] + float(np.sum(gas.m[hit] * vy_now[hit]))
            bodies.m[k] += dm
            bodies.vx[k], bodies.vy[k] = mom_x / bodies.m[k], mom_y / bodies.m[k]
        bodies.accreted[k] += dm
        ledger.events["time"].append(t)
        ledger.events["planet"].append(k - 1)
        ledger.events["mass"].append(dm)
    # in place (stable), the last evaluation's per-particle values with the particles
    if derivs is not None:
        derivs.compact(code, n)
    gas.compact(code)
    return removed
