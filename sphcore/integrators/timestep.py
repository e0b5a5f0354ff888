"""Timestep criteria (docs/physics.md "integrator"): Courant, force and viscous limits per particle.

    dt_cour,i  = C_cour h_i / (c_i + h_i |div_i| + v_sig,i)   (v_sig: Monaghan-Gingold signal term;
                                                                h |div| bounds the bulk viscosity's
                                                                diffusion time 1/(f |div|) for f <= 1)
    dt_force,i = C_force sqrt(h_i / |a_i|)
    dt_visc,i  = C_visc h_i^2 / nu                             (skipped for nu = 0)
"""
import math

import numpy as np
from numba import njit, prange

from ..sph.leafpass import bits_f64, every_row, f64_bits


@njit(parallel=True, cache=True)
def _timesteps(h, ax, ay, cs, div, vsig, c_cour, c_force, c_visc, nu, held, rows, factor, out):
    """factor * min(dt_cour, dt_force, dt_visc) (module docstring) into out for the rows with
    rows[i] != 0 (the others are not written); inf for the particles with held[i] != 0 (held
    annuli; held of size 0: none)."""
    any_held = held.size > 0
    for i in prange(h.size):
        if rows[i] == 0:
            continue
        hi = h[i]
        t_c = c_cour * hi / (cs[i] + hi * abs(div[i]) + vsig[i])
        acc = math.sqrt(ax[i] * ax[i] + ay[i] * ay[i])
        t_f = c_force * math.sqrt(hi / acc) if acc > 0.0 else np.inf
        t_v = c_visc * hi * hi / nu if nu > 0.0 else np.inf
        d = min(t_c, t_f, t_v)
        if any_held and held[i] != 0:
            d = np.inf
        out[i] = factor * d
    return out


NO_HELD = np.zeros(0, dtype=np.uint8)   # `_timesteps` without held annuli


def particle_timesteps(h, ax, ay, cs, div, vsig, c_cour, c_force, c_visc, nu, out=None, held=None, rows=None,
                       factor=1.0):
    """factor * min(dt_cour, dt_force, dt_visc) per particle (module docstring), into out if
    given: inf for the particles with held[i] != 0 (uint8, the held annuli), and with rows
    (uint8) only those rows (the others are left as they were)."""
    n = h.size
    return _timesteps(h, ax, ay, cs, div, vsig, float(c_cour), float(c_force), float(c_visc), float(nu),
                      NO_HELD if held is None else held, every_row(rows, n), float(factor),
                      np.empty(n) if out is None else out)


# ---------------------------------------------------------------------------------------------
# Individual (hierarchical power-of-two) timesteps: helpers of `Simulation._step_block`.
# Rung k has the step dt_max / 2^k; times inside a cycle of length dt_max are integers
# ("ticks", 2^TICK_BITS per cycle), so synchronisation tests are exact.

TICK_BITS = 48        # deepest possible rung (a particle may go below max_levels inside a cycle)
TICK_RATIO = 2.0 ** TICK_BITS   # dt_max / dt at and beyond which a particle sits on rung TICK_BITS
WAKE_LEVELS = 2       # a particle's rung may be at most this many levels slower than its neighbours'
SUBSTEP_COST = 0.05   # the fixed work of one substep (O(N) predictions, kicks, rungs, the whole-disc parts
                      # of an evaluation) in particle updates per particle, for `choose_dt_max`: an
                      # evaluation of 5 active particles of the figures gap run costs 0.06 N updates
                      # (`benchmarks/small_evaluation.py`); 0.05, 0.1 and 0.15 choose the same cycles
                      # over the run's first 3 orbits (docs/performance.md, lever 31)


@njit(inline="always", cache=True)
def rung_of(d, dt_max):
    """The rung of one limit d in a cycle of dt_max (`rungs_for`): k from the binary exponent of
    the rounded dt_max / d (no log2), then made exact against dt_max / 2^k (a power-of-two
    scaling, exact): the rounding of one division moves k by at most one. Selects only
    (vectorised)."""
    ratio = dt_max / d
    bits = f64_bits(ratio)
    e = ((bits >> 52) & 0x7FF) - 1022                 # ratio = f 2^e, f in [0.5, 1) (0 for a subnormal)
    k = e - 1 if bits & 0xFFFFFFFFFFFFF == 0 else e   # ceil(log2 ratio) of the rounded ratio
    k = max(0, min(TICK_BITS, k))
    step = dt_max * bits_f64((1023 - k) << 52)        # dt_max / 2^k
    up = (step > d) & (k < TICK_BITS)                 # the smallest k whose step fits
    k = k + 1 if up else k
    step = 0.5 * step if up else step
    k = k - 1 if (2.0 * step <= d) & (k > 0) else k
    ok = (d > 0.0) & (ratio < TICK_RATIO)             # else NaN, 0, negative, or below dt_max / 2^TICK_BITS
    return k if ok else TICK_BITS


@njit(parallel=True, cache=True)
def _rungs(dt, dt_max, out):
    """The work of `rungs_for`, into out (int64, dt.size): `rung_of` per limit."""
    for i in prange(dt.size):
        out[i] = rung_of(dt[i], dt_max)
    return out


def rungs_for(dt, dt_max, ws=None):
    """Smallest k in 0 ... TICK_BITS with dt_max / 2^k <= dt, elementwise and exact in floating
    point (dt_max / 2^k is compared with dt, not rounded through log2); TICK_BITS where dt is not
    positive (NaN, 0) or below dt_max / 2^TICK_BITS, 0 where dt >= dt_max (+inf included). With a
    Workspace ws the result is its buffer "rungs" (valid until the next call with ws)."""
    out = np.empty(dt.size, dtype=np.int64) if ws is None else ws.array("rungs", dt.size, dtype=np.int64)
    return _rungs(dt, float(dt_max), out)


def choose_dt_max(dt, max_levels, tries=8, ws=None, substep_cost=SUBSTEP_COST):
    """Cycle length dt_max for per-particle limits dt (> 0): the one of
    dt_top * 2^(-j/tries), j = 0..tries-1, with dt_top = min(max dt, 2^max_levels min dt), that
    minimises the cost per unit time
        (sum_i 2^k_i + substep_cost N 2^max_i k_i) / dt_max,
    the updates and the substeps of a cycle (so the rungs fit the actual spread of dt instead of
    a power of two of the largest one, and a fastest rung that holds a few particles is not
    opened when a slightly shorter cycle fits them one rung slower: it would double the
    substeps, each of which has a fixed cost of O(N) work; substep_cost 0 counts the updates
    only). dt_max <= 2^max_levels min dt: every particle fits in max_levels rungs at the start
    of the cycle. ws: a Workspace for the temporaries (`rungs_for`). Infinite limits (the held
    annuli's, `common.particle_limits`) do not count towards max dt: they would stretch the
    cycle to 2^max_levels min dt."""
    lo = float(dt.min())
    hi = float(np.max(dt, where=np.isfinite(dt), initial=lo))
    top = min(hi, math.ldexp(lo, max_levels))
    best, best_rate = top, np.inf
    per_substep = substep_cost * dt.size
    for j in range(tries):
        dm = top * 2.0 ** (-j / tries)
        k = rungs_for(dt, dm, ws)
        steps = np.ldexp(1.0, k) if ws is None else np.ldexp(1.0, k, out=ws.array("rungs_steps", k.size))
        rate = (float(np.sum(steps)) + per_substep * math.ldexp(1.0, int(k.max()))) / dm
        if rate < best_rate:
            best, best_rate = dm, rate
    return best


LMAX_UNKNOWN = -2   # `leaf_rung_floor`: a leaf's fastest rung not taken yet (an empty leaf's is -1)


@njit(cache=True)
def leaf_rung_floor(rung, cstart, cleaf, leaf_size, lag, lmax, out):
    """max(rung_j over the candidate leaves of leaf L) - lag for every leaf L, into out (int64,
    n_leaf): the slowest rung a particle of L may have (Saitoh & Makino 2009). The candidate
    leaves (`leafpass.leaf_candidates`) hold every neighbour of the leaf's particles, so this
    bound is conservative; a leaf without candidates (not walked: individual steps) gets
    -1 - lag. lmax (int64, >= n_leaf): scratch for each leaf's fastest rung, taken only for
    the leaves that are some leaf's candidates (a few leaves near the active particles of a
    substep, not every particle)."""
    n = rung.size
    n_leaf = cstart.size - 1
    lmax[:n_leaf] = LMAX_UNKNOWN
    for leaf in range(n_leaf):
        f = -1
        for c in range(cstart[leaf], cstart[leaf + 1]):
            other = cleaf[c]
            if lmax[other] == LMAX_UNKNOWN:
                top = -1
                for j in range(other * leaf_size, min(n, (other + 1) * leaf_size)):
                    top = max(top, rung[j])
                lmax[other] = top
            f = max(f, lmax[other])
        out[leaf] = f - lag
    return out


@njit(cache=True)
def neighbour_rung_floor(rung, cstart, cleaf, leaf_size, lag, out=None, lmax=None):
    """`leaf_rung_floor` for every particle i (its leaf's floor): the slowest rung i may have.
    out (n) and lmax (>= n_leaf, scratch): int64 buffers to use instead of new arrays."""
    n = rung.size
    n_leaf = cstart.size - 1
    if lmax is None:
        lmax = np.empty(n_leaf, dtype=np.int64)
    if out is None:
        out = np.empty(n, dtype=np.int64)
    per_leaf = leaf_rung_floor(rung, cstart, cleaf, leaf_size, lag, lmax, np.empty(n_leaf, dtype=np.int64))
    for i in range(n):
        out[i] = per_leaf[i // leaf_size]
    return out


@njit(cache=True)
def wake_up(wake, floor, leaf_size, rung, t0, t1, vx, vy, x, y, ax, ay, tnow, tick, cut):
    """The wake-up of `Simulation._new_rungs` in place, for the particles with wake[i]: the step
    [t0, t1] of particle i becomes [t0, t1_new], t1_new the next tick of its floor rung f
    (floor[i // leaf_size], per leaf: `leaf_rung_floor`) after tnow (if that is earlier than
    t1; else wake[i] is cleared); the half kick not earned, cut = tick (t1 - t1_new) / 2, is
    taken back from v, and since * cut a from x (since = tick (tnow - t0): the drift since t0
    with the shorter step's half kick). cut[i] is kept for the continuity correction; rung[i] =
    f. Returns the number woken."""
    woken = 0
    for i in range(wake.size):
        if not wake[i]:
            continue
        f = floor[i // leaf_size]
        flen = np.int64(1) << (TICK_BITS - f)
        t1_new = (tnow // flen + 1) * flen
        if not t1_new < t1[i]:
            wake[i] = False
            continue
        c = 0.5 * tick * (t1[i] - t1_new)
        since = tick * (tnow - t0[i])
        vx[i] -= c * ax[i]
        vy[i] -= c * ay[i]
        x[i] -= since * c * ax[i]
        y[i] -= since * c * ay[i]
        cut[i] = c
        t1[i] = t1_new
        rung[i] = f
        woken += 1
    return woken
