"""Particle splitting: the disc's resolution kept where it drains (disc.split_h_over_H).

A disc of equal-mass particles loses resolution where it loses gas: h ~ sqrt(m / Sigma), so
where an open edge empties the inner disc, h/H grows, and with it the scheme's own transport
(docs/stability.md, "What a nu = 0 disc drains"). After each step (each cycle of individual
steps), every disc particle (not a held one) whose

    h / H > split_h_over_H,   H = (H/r) r,

and whose halves are no lighter than split_mass_min, is split into two particles of half its
mass, side by side along its orbit: at the same radius r, at azimuths phi +- delta with

    delta = s / (2 r),   s = sqrt(m / (2 Sigma)),

s the mean spacing of particles of mass m/2 at the parent's Sigma, and each with the parent's
velocity rotated by its own +-delta (the same v_r and v_phi). Mass is conserved exactly, and
so are each half's r, |v|, v_r and v_phi, hence the angular momentum m r v_phi and the kinetic
and potential energy of the pair; the linear momentum changes by (cos delta - 1) m v, second
order in delta (Kitsionas & Whitworth 2002 refine SPH particles by splitting them too; this is
the simplest split a thin Keplerian disc allows). A split half keeps the parent's Sigma, rung and
held-annulus fields, and gets a new particle id; the step then re-evaluates every particle,
since the halves enter the neighbour structure the next step reads (`Simulation.step`).

Particles only split, never merge: a drained inner disc holds more particles than it started
with, at most 1/split_mass_min times as many per unit mass.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..workspace import NullWorkspace


@dataclass(frozen=True)
class Split:
    """disc.split_h_over_H and disc.split_mass_min in code units; None when splitting is off."""
    h_over_H: float          # the largest h/H a disc particle keeps before it is split
    m_min: float             # the lightest half a split may make [code mass]
    h_over_r: float          # the disc's aspect ratio (H = h_over_r r)


@njit(parallel=True, cache=True)
def split_candidates(x, y, h, m, held, x0, y0, h_over_r, h_over_H, m_min, out):
    """out[i] = 1 where disc particle i (held[i] == 0) has h_i / (h_over_r r_i) > h_over_H and
    m_i / 2 >= m_min, else 0 (r_i from the star at (x0, y0)); returns the count."""
    n = x.size
    for i in prange(n):
        r = math.sqrt((x[i] - x0) ** 2 + (y[i] - y0) ** 2)
        out[i] = 1 if (held[i] == 0 and h[i] > h_over_H * h_over_r * r and 0.5 * m[i] >= m_min) else 0
    return out.sum()


def split(gas, x0, y0, split_params, next_pid, ws=None):
    """Split the particles that `split_candidates` marks (module docstring), in place of `gas`'s
    fields: each parent row becomes the half at phi + delta, and the other half is appended.
    ws: the run's `Workspace`, whose buffers hold the marks of this test made every step (None: new
    arrays). Returns (number split, next free particle id)."""
    n = gas.n
    ws = ws if ws is not None else NullWorkspace()
    held = gas.buffer
    if held is None:
        held = ws.array("split_held", n, dtype=np.uint8)
        held[:] = 0
    mark = ws.array("split_mark", n, dtype=np.uint8)
    k = int(split_candidates(gas.x, gas.y, gas.h, gas.m, held, x0, y0, split_params.h_over_r, split_params.h_over_H,
                             split_params.m_min, mark))
    if k == 0:
        return 0, next_pid
    parents = np.flatnonzero(mark)
    order = np.concatenate([np.arange(n), parents])
    for name, a in list(gas.arrays()):
        setattr(gas, name, np.ascontiguousarray(a[order]))
    gas.pid[n:] = np.arange(next_pid, next_pid + k, dtype=gas.pid.dtype)
    halves = np.concatenate([parents, np.arange(n, n + k)])
    sign = np.concatenate([np.ones(k), -np.ones(k)])
    m_half = 0.5 * gas.m[parents]
    dx, dy = gas.x[parents] - x0, gas.y[parents] - y0
    r = np.hypot(dx, dy)
    delta = np.sqrt(m_half / gas.sigma[parents]) / (2.0 * r)
    c, s = np.cos(delta), np.sin(delta)
    c, s = np.concatenate([c, c]), sign * np.concatenate([s, s])
    dx, dy = np.concatenate([dx, dx]), np.concatenate([dy, dy])
    vx, vy = gas.vx[halves], gas.vy[halves]
    gas.x[halves] = x0 + c * dx - s * dy
    gas.y[halves] = y0 + s * dx + c * dy
    gas.vx[halves] = c * vx - s * vy
    gas.vy[halves] = s * vx + c * vy
    gas.m[halves] = np.concatenate([m_half, m_half])
    gas.h[halves] /= math.sqrt(2.0)   # the first guess of h at half the mass and the same Sigma
    return k, next_pid + k
