"""Point-mass gravity: star and planets on the gas, gas on free bodies, body-body forces.

Bodies are arrays bx, by, bvx, bvy, bm with index 0 the star (code units, G = 1).

gas from body k:   a_i = - m_k (r_i - r_k) / (|r_i - r_k|^2 + eps_k^2)^{3/2}
                   (eps_k: softening of planet k's potential felt by gas, 0 for the star)
body p from gas:   a_p = sum_j m_j (r_j - r_p) / (|r_p - r_j|^2 + delta^2)^{3/2}   (eq. 23)
                   over gas outside p's Roche lobe (all gas for the star, delta = 0 there)
body-body:         Newtonian, unsoftened.
indirect term:     a_i += -a_star = -(sum_k m_k r_k / |r_k|^3 + sum_j m_j r_j / |r_j|^3)   (star at the
                   origin, fixed-orbit planets only: the frame of the star is accelerated; unsoftened)
The gas-on-body sums are reduced over fixed-size blocks in a fixed order, so the result does
not depend on the number of threads (restarts reproduce uninterrupted runs exactly).
"""
import math

import numpy as np
from numba import njit, prange

from ..sph.leafpass import every_row

BLOCK = 4096   # particles per partial sum of the gas-on-body reduction


def gas_accel_from_bodies(x, y, bx, by, bm, eps2, ax, ay, rows=None):
    """Add the acceleration of every body on every gas particle to (ax, ay) in place; with rows
    (uint8) only on the rows with rows[i] != 0 (an evaluation of a few active particles keeps
    only theirs), the others unchanged."""
    _gas_accel_from_bodies(x, y, bx, by, bm, eps2, ax, ay, every_row(rows, x.size))


@njit(parallel=True, cache=True)
def _gas_accel_from_bodies(x, y, bx, by, bm, eps2, ax, ay, rows):
    """The compiled `gas_accel_from_bodies` (a row mask always given, `leafpass.every_row`)."""
    n = x.size
    nb = bx.size
    for i in prange(n):
        if rows[i] == 0:
            continue
        axi = 0.0
        ayi = 0.0
        for k in range(nb):
            dx = x[i] - bx[k]
            dy = y[i] - by[k]
            d2 = dx * dx + dy * dy + eps2[k]
            inv3 = bm[k] / (d2 * math.sqrt(d2))
            axi -= inv3 * dx
            ayi -= inv3 * dy
        ax[i] += axi
        ay[i] += ayi


@njit(parallel=True, cache=True)
def body_accel_from_gas(x, y, m, bx, by, feels_gas, roche, delta2):
    """Acceleration of each body that feels the gas (eq. 23), excluding gas inside its Roche lobe."""
    n = x.size
    nb = bx.size
    n_block = (n + BLOCK - 1) // BLOCK
    partial = np.zeros((n_block, nb, 2))
    for blk in prange(n_block):
        for k in range(nb):
            if not feels_gas[k]:
                continue
            rk2 = roche[k] * roche[k]
            sx = 0.0
            sy = 0.0
            for j in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
                dx = x[j] - bx[k]
                dy = y[j] - by[k]
                r2 = dx * dx + dy * dy
                if r2 < rk2:
                    continue
                d2 = r2 + delta2[k]
                inv3 = m[j] / (d2 * math.sqrt(d2))
                sx += inv3 * dx
                sy += inv3 * dy
            partial[blk, k, 0] = sx
            partial[blk, k, 1] = sy
    acc = np.zeros((nb, 2))
    for blk in range(n_block):
        for k in range(nb):
            acc[k, 0] += partial[blk, k, 0]
            acc[k, 1] += partial[blk, k, 1]
    return acc


@njit(cache=True)
def body_accel_mutual(bx, by, bm):
    """Newtonian accelerations of the bodies on each other, (nb, 2)."""
    nb = bx.size
    acc = np.zeros((nb, 2))
    for a in range(nb):
        for b in range(a + 1, nb):
            dx = bx[b] - bx[a]
            dy = by[b] - by[a]
            d2 = dx * dx + dy * dy
            inv3 = 1.0 / (d2 * math.sqrt(d2))
            acc[a, 0] += bm[b] * inv3 * dx
            acc[a, 1] += bm[b] * inv3 * dy
            acc[b, 0] -= bm[a] * inv3 * dx
            acc[b, 1] -= bm[a] * inv3 * dy
    return acc


@njit(cache=True)
def nbody_leapfrog(bx, by, bvx, bvy, bm, dt, n_steps):
    """Kick-drift-kick leapfrog of the bodies alone (no gas), in place. Second order, symplectic."""
    acc = body_accel_mutual(bx, by, bm)
    for _ in range(n_steps):
        for k in range(bx.size):
            bvx[k] += 0.5 * dt * acc[k, 0]
            bvy[k] += 0.5 * dt * acc[k, 1]
            bx[k] += dt * bvx[k]
            by[k] += dt * bvy[k]
        acc = body_accel_mutual(bx, by, bm)
        for k in range(bx.size):
            bvx[k] += 0.5 * dt * acc[k, 0]
            bvy[k] += 0.5 * dt * acc[k, 1]


def nbody_energy(bx, by, bvx, bvy, bm):
    """Total energy of the bodies (kinetic + mutual potential)."""
    kin = 0.5 * np.sum(bm * (bvx ** 2 + bvy ** 2))
    pot = 0.0
    for a in range(bx.size):
        for b in range(a + 1, bx.size):
            pot -= bm[a] * bm[b] / math.hypot(bx[a] - bx[b], by[a] - by[b])
    return kin + pot


def body_accelerations(bodies, feels_gas, delta, x, y, m, roche):
    """bodies.ax, bodies.ay: the bodies' mutual gravity and, for those that feel it, the gas
    outside their Roche lobe softened by delta (eq. 23; none for the star)."""
    bacc = body_accel_mutual(bodies.x, bodies.y, bodies.m)
    if feels_gas.any():
        delta2 = np.where(np.arange(bodies.x.size) == 0, 0.0, delta ** 2)
        bacc += body_accel_from_gas(x, y, m, bodies.x, bodies.y, feels_gas, roche, delta2)
    bodies.ax, bodies.ay = bacc[:, 0], bacc[:, 1]


def star_acceleration(bodies, x, y, m):
    """The acceleration of the star (body 0, at the origin) by the planets and all gas, unsoftened:
    a_star = sum_k m_k r_k / |r_k|^3 + sum_j m_j r_j / |r_j|^3 (the gas sum in fixed blocks, as
    `body_accel_from_gas`, so it does not depend on the thread count). Returns (ax, ay)."""
    bacc = body_accel_mutual(bodies.x, bodies.y, bodies.m)
    nb = bodies.x.size
    star_only = np.arange(nb) == 0
    gas = body_accel_from_gas(x, y, m, bodies.x, bodies.y, star_only, np.zeros(nb), np.zeros(nb))
    return bacc[0, 0] + gas[0, 0], bacc[0, 1] + gas[0, 1]
