"""The per-particle work of one substep of individual steps (`hierarchical.Hierarchical`), one
parallel pass per phase instead of a numpy expression per quantity.

A substep of the figures gap run updates a few hundred particles of 18,000 and its numpy
expressions (drift, predictions, kicks, step ends, rungs) each made a pass over all of them;
these kernels make one pass per phase, and the kicks touch only the active particles' rows.
Each is bitwise the numpy expressions it replaced (the same IEEE operations in the same order;
numba without fastmath neither reassociates nor fuses a multiply and an add; NaN and inf kept)
but for one thing: an inactive particle's velocity is left as it is, where the numpy kick
added 0 * a to it (the same value unless v = -0 or a is not finite, which the evaluation that
gave a would have stopped). Integer times are ticks (`timestep.TICK_BITS`).
"""
import numpy as np
from numba import njit, prange

from .timestep import TICK_BITS, rung_of


@njit(parallel=True, cache=True)
def drift_and_predict(tnow, tick, dt_sub, t0, t1, x, y, vx, vy, xsph_x, xsph_y, ax, ay, vx_pred, vy_pred, tau,
                      active):
    """Drift every particle over dt_sub and predict its velocity at tick tnow (in place):

        x += dt_sub (v_x + XSPH_x),  y likewise;
        tau = (tnow - (t0 + t1) / 2) tick   (the offset from the middle of the particle's step);
        v_pred = v + tau a;   active = (t1 == tnow).

    tau is kept for the continuity prediction (`common.advance_sigma`). Returns the number of
    active particles."""
    tnow_f = np.float64(tnow)
    n_active = 0
    for i in prange(x.size):
        x[i] = x[i] + dt_sub * (vx[i] + xsph_x[i])
        y[i] = y[i] + dt_sub * (vy[i] + xsph_y[i])
        offset = (tnow_f - 0.5 * np.float64(t0[i] + t1[i])) * tick
        tau[i] = offset
        vx_pred[i] = vx[i] + offset * ax[i]
        vy_pred[i] = vy[i] + offset * ay[i]
        on = t1[i] == tnow
        active[i] = on
        n_active += 1 if on else 0
    return n_active


@njit(parallel=True, cache=True)
def closing_kicks(tick, t0, t1, active, vx, vy, ax, ay, half):
    """The closing half kick of the active particles, v += half a with half = tick (t1 - t0) / 2
    (0 for the others); half is kept for the continuity update."""
    for i in prange(vx.size):
        dt_half = 0.0
        if active[i]:
            dt_half = (0.5 * tick) * np.float64(t1[i] - t0[i])
            vx[i] = vx[i] + dt_half * ax[i]
            vy[i] = vy[i] + dt_half * ay[i]
        half[i] = dt_half


@njit(parallel=True, cache=True)
def active_rungs(dt, dt_max, k_sync, active, rung, out):
    """out = rung, with the active particles' rungs max(k(dt_i), k_sync): k the rung of the
    limit dt_i in a cycle of dt_max (`timestep.rungs_for`), k_sync the slowest rung with a step
    starting now."""
    for i in prange(dt.size):
        out[i] = max(rung_of(dt[i], dt_max), k_sync) if active[i] else rung[i]
    return out


@njit(parallel=True, cache=True)
def opening_steps(tnow, tick, floor, leaf_size, active, rung, t0, t1, vx, vy, ax, ay, half):
    """The new steps of the active particles: rung = max(rung, min(floor, TICK_BITS)) (the
    neighbour floor of the particle's leaf, floor[i // leaf_size]: `timestep.leaf_rung_floor`),
    the step [tnow, tnow + 2^(TICK_BITS -
    rung)] and its opening half kick v += half a, half = tick length / 2 (0 for the others); half
    is kept for the continuity update."""
    for i in prange(vx.size):
        dt_half = 0.0
        if active[i]:
            k = max(rung[i], min(floor[i // leaf_size], TICK_BITS))
            rung[i] = k
            length = np.int64(1) << (TICK_BITS - k)
            t0[i] = tnow
            t1[i] = length + tnow
            dt_half = (0.5 * tick) * np.float64(length)
            vx[i] = vx[i] + dt_half * ax[i]
            vy[i] = vy[i] + dt_half * ay[i]
        half[i] = dt_half


@njit(parallel=True, cache=True)
def wake_mask(floor, leaf_size, rung, active, wake):
    """wake = the inactive particles whose leaf's neighbour floor (floor[i // leaf_size], per
    leaf, already at most TICK_BITS) is faster than their rung; returns how many."""
    count = 0
    for i in prange(rung.size):
        w = (floor[i // leaf_size] > rung[i]) and not active[i]
        wake[i] = w
        count += 1 if w else 0
    return count
