"""Wave-damping zones at the disc edges (de Val-Borro et al. 2006, MNRAS 370, 529, sect. 3.2).

Inside a ramp of width w_in next to the inner disc edge r_in and w_out next to the outer edge
r_out,
    R(r) = ((r_in + w_in - r) / w_in)^2     for r < r_in + w_in
         = ((r - (r_out - w_out)) / w_out)^2 for r > r_out - w_out      (capped at 1)
the velocity relaxes towards the initial equilibrium, v_r -> 0 and v_phi -> v_phi,0(r)
(disc.damping_target: initial), or towards the current azimuthal means of v_r and v_phi in
narrow radial bins (mean: the waves are damped, the mean flow is not),
    dv/dt = -(v - v_0) R(r) / tau,   tau = damping_time * 2 pi / Omega_K(r),
applied after each step (each cycle of individual steps) as v_0 + (v - v_0) exp(-dt R / tau)
(`damp_zones`). Between the bins the target is linear in v_phi (disc.damping_interpolation:
linear) or in v_phi / v_K (keplerian). The chord of the convex v_K ~ r^-1/2 between bin centres
dr apart lies above it on the mean by (3/32)(dr/r)^2 v_K (7e-5 v_K at 1.5 AU in the 0.04 AU
bins of 56,000 particles), so the linear target spins a Keplerian zone's gas up (with
damping_time 0.1 a torque of order the viscous couple 3 pi nu Sigma r^2 Omega, which holds back
the disc's inflow; where pressure bends the mean profile the sign follows its curvature); the
keplerian target is exact for a Keplerian profile. The target v_phi,0(r) is the azimuthal mean of the state the run starts from, in
narrow radial bins (`target_table`), kept in the restart files. Linear momentum is not conserved
inside the zones (they are where the disc meets the outside world, as in a grid code's damping
boundary).
"""
import math

import numpy as np
from numba import njit, prange


@njit(inline="always", cache=True)
def table_value(r, tab_r, tab_v):
    """Linear interpolation of the table at tab_r[0] <= r <= tab_r[-1], the same arithmetic as
    numpy's `np.interp` (which, called with a scalar in compiled code, allocates three arrays
    per call): bisection for the last tab_r[k] <= r, then the slope of [k, k + 1]."""
    lo = 0
    hi = tab_r.size - 1
    if r >= tab_r[hi]:
        return tab_v[hi]
    while hi - lo > 1:   # tab_r[lo] <= r < tab_r[hi]
        mid = (lo + hi) // 2
        if tab_r[mid] <= r:
            lo = mid
        else:
            hi = mid
    if tab_r[lo] == r:
        return tab_v[lo]
    slope = (tab_v[lo + 1] - tab_v[lo]) / (tab_r[lo + 1] - tab_r[lo])
    return slope * (r - tab_r[lo]) + tab_v[lo]


@njit(parallel=True, cache=True)
def damp_zones(x, y, vx, vy, x0, y0, m_star, r_in, w_in, r_out, w_out, tab_r, tab_v, dt, damping_time, tab_vr,
               keplerian):
    """Wave-damping zones (module docstring), in place on vx, vy. tab_r, tab_v: the target
    v_phi,0(r) as a table (increasing tab_r; linear interpolation, beyond its ends the end value
    scaled as Kepler, v ~ r^-1/2: a constant would be super-Keplerian outside and fling particles out);
    tab_vr: the target v_r on the same radii (beyond its ends the end value), or empty: v_r -> 0.
    keplerian: tab_v holds v_phi / v_K, interpolated linearly and beyond its ends its end value,
    times v_K(r) = sqrt(m_star / r).
    Star at (x0, y0). w_in or w_out = 0 switches that zone off. Returns the number of particles
    inside a zone."""
    n = x.size
    count = 0
    for i in prange(n):
        dx = x[i] - x0
        dy = y[i] - y0
        r = math.sqrt(dx * dx + dy * dy)
        ramp = 0.0
        if w_in > 0.0 and r < r_in + w_in:
            u = (r_in + w_in - r) / w_in
            ramp = u * u
        if w_out > 0.0 and r > r_out - w_out:
            u = (r - (r_out - w_out)) / w_out
            ramp = u * u
        if ramp <= 0.0:
            continue
        count += 1
        ramp = min(ramp, 1.0)
        omega = math.sqrt(m_star / (r * r * r))
        tau = damping_time * 2.0 * math.pi / omega
        f = math.exp(-dt * ramp / tau)
        vr = (vx[i] * dx + vy[i] * dy) / r
        vp = (dx * vy[i] - dy * vx[i]) / r
        if r < tab_r[0]:     # beyond the table: its end value, scaled as Kepler
            vp0 = tab_v[0] * (math.sqrt(m_star / r) if keplerian else math.sqrt(tab_r[0] / r))
        elif r > tab_r[-1]:
            vp0 = tab_v[-1] * (math.sqrt(m_star / r) if keplerian else math.sqrt(tab_r[-1] / r))
        else:
            vp0 = table_value(r, tab_r, tab_v) * (math.sqrt(m_star / r) if keplerian else 1.0)
        vr0 = 0.0
        if tab_vr.size:
            if r < tab_r[0]:
                vr0 = tab_vr[0]
            elif r > tab_r[-1]:
                vr0 = tab_vr[-1]
            else:
                vr0 = table_value(r, tab_r, tab_vr)
        vr = vr0 + (vr - vr0) * f
        vp = vp0 + (vp - vp0) * f
        vx[i] = (vr * dx - vp * dy) / r
        vy[i] = (vr * dy + vp * dx) / r
    return count


def radial_table(r, v, m, r_lo, r_hi, n_bins):
    """Mass-weighted mean of v in n_bins equal radial bins on [r_lo, r_hi]: (bin centres, means),
    empty bins dropped."""
    edges = np.linspace(r_lo, r_hi, n_bins + 1)
    k = np.clip(np.searchsorted(edges, r, side="right") - 1, 0, n_bins - 1)
    mass = np.bincount(k, weights=m, minlength=n_bins)
    mv = np.bincount(k, weights=m * v, minlength=n_bins)
    mr = np.bincount(k, weights=m * r, minlength=n_bins)
    ok = mass > 0
    return mr[ok] / mass[ok], mv[ok] / mass[ok]


def target_table(gas, bodies, damping):
    """The zones' target v_phi,0(r): the mass-weighted mean v_phi of the particles in radial bins
    of a quarter of the median h over the disc (r_in, r_out)."""
    return _mean_tables(gas, bodies, damping)[:2]


def _mean_tables(gas, bodies, damping, m_star=None):
    """`bin_means` of the disc's own particles (not the held annuli of `buffers.py`) about the star."""
    x, y, vx, vy, m, h = gas.own("x", "y", "vx", "vy", "m", "h")
    return bin_means(x - bodies.x[0], y - bodies.y[0], vx, vy, m, h, damping, m_star)


def bin_means(dx, dy, vx, vy, m, h, damping, m_star=None):
    """(bin radii, mean v_phi, mean v_r) of the mean target: mass-weighted means of the particles
    at (dx, dy) from the star in radial bins of a quarter of their median h over (r_in, r_out);
    with m_star, the mean of v_phi / v_K in place of v_phi (disc.damping_interpolation: keplerian)."""
    r = np.hypot(dx, dy)
    vphi = (dx * vy - dy * vx) / r
    if m_star is not None:
        vphi = vphi * np.sqrt(r / m_star)
    vr = (dx * vx + dy * vy) / r
    n_bins = max(20, int((damping.r_out - damping.r_in) / (0.25 * float(np.median(h)))))
    tab_r, tab_vphi = radial_table(r, vphi, m, damping.r_in, damping.r_out, n_bins)
    return tab_r, tab_vphi, radial_table(r, vr, m, damping.r_in, damping.r_out, n_bins)[1]


_NO_TABLE = np.empty(0)


def apply(gas, bodies, m_star, damping, table, dt, ledger=None):
    """The damping zones over dt, in place on gas.vx, gas.vy; returns the number of particles in a zone.
    damping.mean (disc.damping_target: mean): the target is the azimuthal mean of v_phi and v_r
    now, in the bins of `target_table` (the waves are damped, the disc's mean flow, its viscous
    inflow included, passes); else the table given (the start's v_phi) and v_r = 0. Between bins
    the target is linear in v_phi, or with damping.keplerian in v_phi / v_K (the start's table
    converted at its bin radii). ledger
    (output.lz_budget): the L_z the zones take from the gas, into ledger.lz_damping."""
    if damping.mean:
        if gas.n_disc == 0:
            return 0
        tab_r, tab_v, tab_vr = _mean_tables(gas, bodies, damping, m_star if damping.keplerian else None)
    else:
        (tab_r, tab_v), tab_vr = table, _NO_TABLE
        if damping.keplerian:
            tab_v = tab_v * np.sqrt(tab_r / m_star)
    if ledger is not None:
        vx0, vy0 = gas.vx.copy(), gas.vy.copy()
    count = damp_zones(gas.x, gas.y, gas.vx, gas.vy, float(bodies.x[0]), float(bodies.y[0]), m_star,
                       damping.r_in, damping.w_in, damping.r_out, damping.w_out, tab_r, tab_v, dt, damping.time,
                       tab_vr, damping.keplerian)
    if ledger is not None:   # sum m (x (vy0 - vy) - y (vx0 - vx)): the zones' particles only differ
        ledger.lz_damping += float(np.sum(gas.m * (gas.x * (vy0 - gas.vy) - gas.y * (vx0 - gas.vx))))
    return count
