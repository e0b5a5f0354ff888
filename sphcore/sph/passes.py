"""The production SPH passes: density, gradient and force sums over the runs of particles
that `leafpass.leaf_neighbours` finds (gather form, branch-free, vectorised).

Same equations as `reference.py` (docs/physics.md; the docstrings of `reference.gradient_pass`,
`reference.force_pass` and `reference.density_sum` state them). Every particle i sums over the
particles of its flagged candidate leaves (the gradient and force passes: of their flagged
halves, `leafpass.leaf_masks`), where flagged ones that follow each other in memory form one
contiguous run (the run table `runs`, `leafpass.leaf_runs`), with a branch-free M4 kernel,
    w(q) = 1/4 (2 - q)_+^3 - (1 - q)_+^3,   dw/dq = 3 (1 - q)_+^2 - 3/4 (2 - q)_+^2,
which is exactly zero for q >= 2: pairs outside the support (and i itself, where r = 0 makes
grad W = 0) add nothing, so no distance test or list is needed and the loop vectorises (SIMD
over the run, contiguous loads). The neighbour set is {j : r_ij < h_i + h_j} with the h used
in the kernel. Row i is written by one thread only and its sums run in a fixed order: the
result does not depend on the number of threads (`leafpass.py`, "Determinism").
"""
import math

import numpy as np
from numba import njit, prange

from .corrections import rav_pair
from .kernels import SIGMA_2D, SIGMA_WC4, dw_c4_shape, w_c4_shape
from .leafpass import FM, TINY, every_leaf, every_row, run_span
from .neighbours import LEAF

U_SCALE = 64.0   # the signal term's mu / c_i is summed as (64 mu / c_i)^8 (exact scaling: a power of 2)


@njit(inline="always", cache=True)
def pair_offset(x, y, lo, i, j, xi, yi):
    """r_i - r_j = (dx, dy) of pair (i, j), xi = x[i], yi = y[i]: with lo None the plain
    difference; with lo (2, n) (float32: the positions are x + lo[0], y + lo[1], `single.py`)
    (x_i - x_j) + (lo_i - lo_j): x_i - x_j is exact where x_j / 2 <= x_i <= 2 x_j (Sterbenz),
    and near the axis x itself is small, so dx keeps float32's precision relative to dx (to
    r_ij), not relative to x."""
    if lo is None:
        return xi - x[j], yi - y[j]
    return (xi - x[j]) + (lo[0, i] - lo[0, j]), (yi - y[j]) + (lo[1, i] - lo[1, j])


def leaf_density(x, y, m, h, runs, active=None, out=None, wendland=None, lo=None):
    """Summation density Sigma_i = m_i W(0, h_i) + sum_j m_j W(r_ij, h_ij) (the self term is
    the j = i candidate); into out if given. wendland: None the M4 kernel, True Wendland C4
    (a compile-time choice: `wendland is None` is resolved by the argument's type, so the M4
    code is the same as without the option). runs: the run table (`leafpass.leaf_runs`) of
    `leaf_neighbours(..., halves=False)`, whose flagged candidate leaves are summed whole: the
    longest runs, which this pass's wider vector loop prefers.

    Precision: the pair arithmetic is in the dtype of h (float64, or float32 with the operands
    of `single.Operands`, whose positions are x + lo[0], y + lo[1]: `single.py`); each
    run's sum is in that dtype, the row's sum of its runs in float64."""
    n = x.size
    return _leaf_density(x, y, m, h, runs, every_row(active, n), np.empty(n) if out is None else out, wendland, lo)


@njit(parallel=True, fastmath=FM, cache=True)
def _leaf_density(x, y, m, h, runs, active, sigma, wendland, lo):
    """The compiled work of `leaf_density`, every argument given (`leafpass.every_row`)."""
    t = h.dtype.type   # the precision of the pair arithmetic
    zero, one, two, quarter = t(0.0), t(1.0), t(2.0), t(0.25)
    n = x.size
    for i in prange(n):
        if active[i] == 0:
            continue   # individual timesteps: row not evaluated (left unwritten)
        xi = x[i]
        yi = y[i]
        hi = h[i]
        s = 0.0
        for k in range(runs[i, 0]):   # the runs of i (`leafpass.leaf_runs`)
            j0, nj = run_span(runs, i, k)
            s_run = zero
            for jj in range(nj):
                j = j0 + jj
                dx, dy = pair_offset(x, y, lo, i, j, xi, yi)
                r = math.sqrt(dx * dx + dy * dy)
                inv = two / (hi + h[j])
                q = r * inv
                if wendland is None:
                    a = max(two - q, zero)
                    b = max(one - q, zero)
                    s_run += m[j] * inv * inv * (quarter * a * a * a - b * b * b)
                else:
                    s_run += m[j] * inv * inv * w_c4_shape(q, t)
            s += s_run
        if wendland is None:
            sigma[i] = SIGMA_2D * s
        else:
            sigma[i] = SIGMA_WC4 * s
    return sigma


def leaf_gradient(x, y, vx, vy, m, sigma, h, runs, want_gradient, want_xsph, active=None,
                  out=None, wendland=None, cmat=None, tmat=None, lo=None, read=None):
    """Continuity rate, divergence, velocity gradient, XSPH sum and neighbour count.

    runs: the run table of the half-leaf flags (`leafpass.leaf_runs`), shared with `leaf_force`.
    The quantities of `reference.gradient_pass` (without its density sum): dsigma, div,
    vgrad (n, 2, 2) (if want_gradient), xsph (n, 2) (if want_xsph), n_nb. out = (dsigma, div,
    vgrad, xsph, n_nb, vol): arrays of those shapes (vgrad (1, 2, 2), xsph (1, 2) when not
    wanted) and vol (n) scratch, used instead of new ones. wendland: None M4, True Wendland C4
    (compile-time, as in `leaf_density`).

    cmat (n, 3), if given (with want_gradient): the gradient-correction matrix of the linearly
    exact gradient (Rosswog 2015, MNRAS 448, 3628, eqs. 13-15; `corrected_gradient`),
        C_i^{ab} = sum_j V_j (r_j - r_i)^a dW_ij/dx_i^b,  V_j = m_j / Sigma_j,
    which is symmetric (grad W is along r_ij): stored as xx, xy, yy. With it
    (grad v)_i = vgrad_i C_i^{-1} is exact for a linear velocity field.

    tmat (n, 3), if given: the matrix of the integral approach to gradients (Garcia-Senz,
    Cabezon & Escartin 2012, A&A 538, A9, eq. 8; `inverse_moments`),
        T_i^{ab} = sum_j V_j (r_j - r_i)^a (r_j - r_i)^b W_ij,
    stored as xx, xy, yy (the IAD0 pressure force of `leaf_force`).

    Precision: as in `leaf_density` (the dtype of h; vol of that dtype too); the outputs are
    float64.

    read (uint8 per leaf of LEAF particles, `single.read_leaves`): the leaves the rows' sums
    read; vol, and the zeros of the rows not evaluated, only there (None: every leaf).
    """
    n = x.size
    if out is None:
        out = (np.empty(n), np.empty(n), np.empty((n if want_gradient else 1, 2, 2)),
               np.empty((n if want_xsph else 1, 2)), np.empty(n, dtype=np.int32), np.empty(n, dtype=h.dtype))
    if not want_gradient:
        out[2][:] = 0.0
    if not want_xsph:
        out[3][:] = 0.0
    return _leaf_gradient(x, y, vx, vy, m, sigma, h, runs, want_gradient, want_xsph, every_row(active, n), out,
                          wendland, cmat, tmat, lo, every_leaf(read, n))


@njit(parallel=True, fastmath=FM, cache=True)
def _leaf_gradient(x, y, vx, vy, m, sigma, h, runs, want_gradient, want_xsph, active, out, wendland, cmat, tmat, lo,
                   read):
    """The compiled work of `leaf_gradient`, every argument given (`leafpass.every_row`); the rows not
    evaluated get vgrad and xsph 0 (as in new arrays) in the leaves read."""
    n = x.size
    dsigma, div, vgrad, xsph, n_nb, vol = out
    t = h.dtype.type   # the precision of the pair arithmetic (as in `leaf_density`)
    zero, one, two, three, quarter, q34 = t(0.0), t(1.0), t(2.0), t(3.0), t(0.25), t(0.75)
    tiny, sig_m4, sig_c4 = t(TINY), t(SIGMA_2D), t(SIGMA_WC4)
    for leaf in prange(read.size):
        if read[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            vol[i] = m[i] / sigma[i]
    for i in prange(n):
        if active[i] == 0:   # individual timesteps: row not evaluated (left unwritten, vgrad and xsph 0)
            if read[i // LEAF] == 0:
                continue
            if want_gradient:
                vgrad[i, 0, 0] = 0.0
                vgrad[i, 0, 1] = 0.0
                vgrad[i, 1, 0] = 0.0
                vgrad[i, 1, 1] = 0.0
            if want_xsph:
                xsph[i, 0] = 0.0
                xsph[i, 1] = 0.0
            continue
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        hi = h[i]
        si = sigma[i]
        drate = 0.0
        gxx = 0.0
        gxy = 0.0
        gyx = 0.0
        gyy = 0.0
        cx = 0.0
        cy = 0.0
        cnt = 0
        kxx = 0.0
        kxy = 0.0
        kyy = 0.0
        txx = 0.0
        txy = 0.0
        tyy = 0.0
        for k in range(runs[i, 0]):   # the runs of i (`leafpass.leaf_runs`)
            j0, nj = run_span(runs, i, k)
            # the run's sums in the pair precision (added to the row's float64 sums after the run)
            r_drate = zero
            r_gxx = zero
            r_gxy = zero
            r_gyx = zero
            r_gyy = zero
            r_cx = zero
            r_cy = zero
            r_kxx = zero
            r_kxy = zero
            r_kyy = zero
            r_txx = zero
            r_txy = zero
            r_tyy = zero
            for jj in range(nj):
                j = j0 + jj
                dx, dy = pair_offset(x, y, lo, i, j, xi, yi)
                r2 = dx * dx + dy * dy
                r = math.sqrt(r2)
                sh = hi + h[j]
                # one division gives 1/h_ij, 1/r and 1/(S_i + S_j); from r^2, beside the sqrt
                rr = max(r, tiny * sh)
                r2c = max(r2, (tiny * sh) * (tiny * sh))
                ss = si + sigma[j]
                d = one / (sh * r2c * ss)
                inv = two * r2c * ss * d
                q = r * inv
                if wendland is None:
                    a = max(two - q, zero)
                    b = max(one - q, zero)
                    fac = sig_m4 * inv * inv * inv * (three * b * b - q34 * a * a) * (sh * ss * d * rr)
                else:
                    fac = sig_c4 * inv * inv * inv * dw_c4_shape(q, t) * (sh * ss * d * rr)
                dvx = vx[j] - vxi
                dvy = vy[j] - vyi
                mj = m[j]
                r_drate -= (mj * fac) * (dvx * dx + dvy * dy)
                cnt += 1 if r2 < sh * sh else 0
                # the velocity gradient and the XSPH sums whether wanted or not (stored only when
                # wanted): a run-time test inside the pair loop costs more than the sums
                vj = vol[j] * fac
                r_gxx += vj * dvx * dx
                r_gxy += vj * dvx * dy
                r_gyx += vj * dvy * dx
                r_gyy += vj * dvy * dy
                if cmat is not None:
                    r_kxx -= vj * dx * dx
                    r_kxy -= vj * dx * dy
                    r_kyy -= vj * dy * dy
                if wendland is None:
                    w = sig_m4 * inv * inv * (quarter * a * a * a - b * b * b)
                else:
                    w = sig_c4 * inv * inv * w_c4_shape(q, t)
                wx = two * mj * (sh * r2c * d) * w
                r_cx += wx * dvx
                r_cy += wx * dvy
                if tmat is not None:
                    wv = vol[j] * w
                    r_txx += wv * dx * dx
                    r_txy += wv * dx * dy
                    r_tyy += wv * dy * dy
            drate += r_drate
            gxx += r_gxx
            gxy += r_gxy
            gyx += r_gyx
            gyy += r_gyy
            cx += r_cx
            cy += r_cy
            kxx += r_kxx
            kxy += r_kxy
            kyy += r_kyy
            txx += r_txx
            txy += r_txy
            tyy += r_tyy
        dsigma[i] = drate
        div[i] = -drate / si
        n_nb[i] = cnt - 1
        if want_gradient:
            vgrad[i, 0, 0] = gxx
            vgrad[i, 0, 1] = gxy
            vgrad[i, 1, 0] = gyx
            vgrad[i, 1, 1] = gyy
            if cmat is not None:
                cmat[i, 0] = kxx
                cmat[i, 1] = kxy
                cmat[i, 2] = kyy
        if want_xsph:
            xsph[i, 0] = cx
            xsph[i, 1] = cy
        if tmat is not None:
            tmat[i, 0] = txx
            tmat[i, 1] = txy
            tmat[i, 2] = tyy
    return dsigma, div, vgrad, xsph, n_nb


def leaf_force(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, runs, visc, active=None, out=None,
               wendland=None, gradv=None, pair_nu=None, tinv=None, rav_eta_crit=None, lo=None, read=None):
    """Hydrodynamic acceleration (pressure, Flebbe shear stress, bulk viscosity,
    Monaghan-Gingold) and the signal-velocity term: the equations of `reference.force_pass`.
    runs: the run table of the half-leaf flags (`leafpass.leaf_runs`), as in `leaf_gradient`.
    visc: the `physics.viscosity.ViscositySwitches` record. out = (ax, ay, vsig, scratch): the
    outputs (n each) and a (5, n) scratch, used instead of new arrays. wendland: None M4, True
    Wendland C4 (compile-time, as in `leaf_density`).

    gradv (4, n), if given: adds the artificial viscosity on reconstructed velocity jumps
    (`rav_pair`; Rosswog 2015 MNRAS 448, 3628, sect. 2.3; Frontiere, Raskin & Owen 2017) to the
    pair coefficient of the main loop (no second loop), gradv = the linearly exact velocity
    gradient (`corrected_gradient`), with visc.rav_alpha, rav_beta, rav_limiter (0 none, 1 van
    Leer, 2 minmod) and rav_eta_crit (None: off; visc.rav_eta_crit > 0 passed here, so that the
    fade is a compile-time choice and the loop stays vectorised without it).

    pair_nu, if given (a float nu): a central pairwise shear viscosity in place of Flebbe's
    stress (Monaghan 2005, Rep. Prog. Phys. 68, 1703, sect. 5.2; Espanol & Revenga 2003;
    Meglicki, Wickramasinghe & Bicknell 1993), for every pair (not only approaching ones):
        dv_i/dt = sum_j m_j 8 nu / Sigma_ij (v_ij . r_ij) / (r_ij^2 + 0.01 h_ij^2) grad_i W_ij,
    Sigma_ij = (Sigma_i + Sigma_j)/2; 2 (d + 2) = 8 in 2D makes its continuum shear viscosity
    nu (the MG alpha term with alpha c h -> 8 nu); it conserves angular momentum pairwise and
    acts on every pair separation, so it sees particle-scale modes.

    tinv (3, n), if given: the pressure force in the conservative integral approach IAD0
    (Garcia-Senz, Cabezon & Escartin 2012, A&A 538, A9, eqs. 11-13) in place of grad W:
        dv_i/dt = sum_j m_j W_ij (p_i/Sigma_i^2 T_i^{-1} + p_j/Sigma_j^2 T_j^{-1}) (r_i - r_j),
    T_i^{-1} from `inverse_moments`; antisymmetric in i, j (linear momentum to round-off), not
    central (angular momentum to the accuracy of the gradient). For an isotropic neighbourhood
    T^{-1} = I / sigma_W^2 and it is the standard force; in a disordered one its error for a
    constant pressure is far smaller. The viscous terms keep grad W.

    Precision: as in `leaf_density`, the dtype of h, which the per-neighbour operands (x, y, vx,
    vy, m, sigma, h, div, cs, gradv, tinv) and the scratch share (pressure and tau are read
    only per particle, into the scratch); the outputs are float64.

    read (uint8 per leaf of LEAF particles, `single.read_leaves`): the leaves the rows' sums
    read; the scratch is filled only there (None: every leaf)."""
    n = x.size
    if out is None:
        out = (np.empty(n), np.empty(n), np.empty(n), np.empty((5, n), dtype=h.dtype))
    return _leaf_force(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, runs, visc, every_row(active, n), out,
                       wendland, gradv, pair_nu, tinv, rav_eta_crit, lo, every_leaf(read, n))


@njit(parallel=True, fastmath=FM, cache=True)
def _leaf_force(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, runs, visc, active, out, wendland, gradv, pair_nu,
                tinv, rav_eta_crit, lo, read):
    """The compiled work of `leaf_force`, every argument given (`leafpass.every_row`); the rows not
    evaluated get vsig 0 (ax, ay left unwritten)."""
    t = h.dtype.type   # the precision of the pair arithmetic (as in `leaf_density`)
    zero, one, two, three, half, q34 = t(0.0), t(1.0), t(2.0), t(3.0), t(0.5), t(0.75)
    tiny, sig_m4, sig_c4, soft = t(TINY), t(SIGMA_2D), t(SIGMA_WC4), t(0.01)
    want_shear = visc.shear
    want_bulk = visc.bulk
    want_mg = visc.mg
    mg_alpha = t(visc.mg_alpha)
    mg_beta = t(visc.mg_beta)
    rav_alpha = t(visc.rav_alpha)
    rav_beta = t(visc.rav_beta)
    rav_limiter = visc.rav_limiter
    n = x.size
    ax, ay, vsig, scratch = out
    # per particle: p / Sigma^2, 1 / Sigma and the stress components (contiguous, in the pair
    # precision: scratch's dtype is h's)
    ps2 = scratch[0]
    inv_s = scratch[1]
    t0 = scratch[2]
    t1 = scratch[3]
    t2 = scratch[4]
    for leaf in prange(read.size):
        if read[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            ps2[i] = pressure[i] / (sigma[i] * sigma[i])
            inv_s[i] = 1.0 / sigma[i]
            t0[i] = tau[i, 0] if want_shear else 0.0
            t1[i] = tau[i, 1] if want_shear else 0.0
            t2[i] = tau[i, 2] if want_shear else 0.0
    # 0: the bulk term adds exactly 0 (no branch in the pair loop)
    bulk16 = t(-visc.bulk_f / 16.0) if want_bulk else zero
    pair_nu16 = zero
    if pair_nu is not None:
        pair_nu16 = t(16.0 * pair_nu)
    for i in prange(n):
        if active[i] == 0:   # individual timesteps: row not evaluated (ax, ay left unwritten)
            vsig[i] = 0.0
            continue
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        hi = h[i]
        si = sigma[i]
        inv_si = inv_s[i]
        pi_s2 = ps2[i]
        divi = div[i]
        ti0 = t0[i]
        ti1 = t1[i]
        ti2 = t2[i]
        csi = cs[i]
        gi00 = zero
        gi01 = zero
        gi10 = zero
        gi11 = zero
        if gradv is not None:
            gi00 = gradv[0, i]
            gi01 = gradv[1, i]
            gi10 = gradv[2, i]
            gi11 = gradv[3, i]
        tix = zero
        tixy = zero
        tiy = zero
        if tinv is not None:
            tix = tinv[0, i]
            tixy = tinv[1, i]
            tiy = tinv[2, i]
        axi = 0.0
        ayi = 0.0
        vmax = 0.0
        s8 = 0.0
        inv_csi = t(U_SCALE) / csi   # u = 64 mu / c_i: u^8 stays normal in float32 down to mu ~ 3e-7 c_i
        for k in range(runs[i, 0]):   # the runs of i (`leafpass.leaf_runs`)
            j0, nj = run_span(runs, i, k)
            # the run's sums in the pair precision (added to the row's float64 sums after the run)
            r_ax = zero
            r_ay = zero
            r_vmax = zero
            r_s8 = zero
            if want_mg:
                for jj in range(nj):
                    j = j0 + jj
                    dx, dy = pair_offset(x, y, lo, i, j, xi, yi)
                    r2 = dx * dx + dy * dy
                    r = math.sqrt(r2)
                    sh = hi + h[j]
                    inv = two / sh
                    q = r * inv
                    if wendland is None:
                        a = max(two - q, zero)
                        b = max(one - q, zero)
                        fac = sig_m4 * inv * inv * inv * (three * b * b - q34 * a * a) / max(r, tiny * sh)
                    else:
                        fac = sig_c4 * inv * inv * inv * dw_c4_shape(q, t) / max(r, tiny * sh)
                    vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
                    hij = half * sh
                    mu = hij * vdotr / (r2 + soft * hij * hij)
                    c_ij = half * (csi + cs[j])
                    pi_ij = (-mg_alpha * c_ij * mu + mg_beta * mu * mu) / (half * (si + sigma[j]))
                    approach = (vdotr < zero) & (r2 < sh * sh)
                    pi_ij = pi_ij if approach else zero
                    r_vmax = max(r_vmax, -mu if approach else zero)
                    g = m[j] * pi_ij * fac
                    r_ax -= g * dx
                    r_ay -= g * dy
            if pair_nu is not None:
                for jj in range(nj):
                    j = j0 + jj
                    dx, dy = pair_offset(x, y, lo, i, j, xi, yi)
                    r2 = dx * dx + dy * dy
                    r = math.sqrt(r2)
                    sh = hi + h[j]
                    inv = two / sh
                    q = r * inv
                    if wendland is None:
                        a = max(two - q, zero)
                        b = max(one - q, zero)
                        fac = sig_m4 * inv * inv * inv * (three * b * b - q34 * a * a) / max(r, tiny * sh)
                    else:
                        fac = sig_c4 * inv * inv * inv * dw_c4_shape(q, t) / max(r, tiny * sh)
                    vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
                    hij = half * sh
                    g = m[j] * (pair_nu16 / (si + sigma[j])) * vdotr / (r2 + soft * hij * hij) * fac
                    r_ax += g * dx
                    r_ay += g * dy
            for jj in range(nj):
                j = j0 + jj
                dx, dy = pair_offset(x, y, lo, i, j, xi, yi)
                r2 = dx * dx + dy * dy
                r = math.sqrt(r2)
                sh = hi + h[j]
                rr = max(r, tiny * sh)
                r2c = max(r2, (tiny * sh) * (tiny * sh))
                d = one / (sh * r2c)            # one division: 1/h_ij and 1/r, beside the sqrt
                inv = two * r2c * d
                q = r * inv
                # m_j (1/r) dW/dr: grad_i W_ij = (x_i - x_j) (1/r) dW/dr
                if wendland is None:
                    a = max(two - q, zero)
                    b = max(one - q, zero)
                    g = m[j] * sig_m4 * inv * inv * inv * (three * b * b - q34 * a * a) * (sh * d * rr)
                else:
                    g = m[j] * sig_c4 * inv * inv * inv * dw_c4_shape(q, t) * (sh * d * rr)
                if tinv is None:
                    coef = -(pi_s2 + ps2[j])
                else:   # IAD0 pressure: m_j W_ij (p_i/S_i^2 T_i^-1 + p_j/S_j^2 T_j^-1) r_ij
                    coef = zero
                    if wendland is None:
                        w_ij = m[j] * sig_m4 * inv * inv * (t(0.25) * a * a * a - b * b * b)
                    else:
                        w_ij = m[j] * sig_c4 * inv * inv * w_c4_shape(q, t)
                    pj_s2 = ps2[j]
                    r_ax += w_ij * (pi_s2 * (tix * dx + tixy * dy) + pj_s2 * (tinv[0, j] * dx + tinv[1, j] * dy))
                    r_ay += w_ij * (pi_s2 * (tixy * dx + tiy * dy) + pj_s2 * (tinv[1, j] * dx + tinv[2, j] * dy))
                # zeta_ij (div_i + div_j) / (S_i S_j), zeta_ij = f h_ij^2 (S_i + S_j)/2 (-div_ij),
                # div_ij = (div_i + div_j)/2: = -f/16 (h_i + h_j)^2 (div_i + div_j)^2 (1/S_i + 1/S_j)
                vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
                sdiv = divi + div[j]
                dc = bulk16 * (sh * sdiv) * (sh * sdiv) * (inv_si + inv_s[j])
                coef += dc if (vdotr < zero) & (sdiv < zero) else zero
                if gradv is not None:
                    pi_ij, mu = rav_pair(dx, dy, r2, q, sh, vxi - vx[j], vyi - vy[j], gi00, gi01, gi10, gi11,
                                         gradv[0, j], gradv[1, j], gradv[2, j], gradv[3, j],
                                         half * (csi + cs[j]), half * (inv_si + inv_s[j]), rav_alpha, rav_beta,
                                         rav_limiter, rav_eta_crit, t)
                    coef -= pi_ij
                    # signal term: (sum_j (mu_ij / c_i)^8)^(1/8) c_i, between max_j |mu_ij| and
                    # N_nb^(1/8) = 1.8 times it; a sum (not a max) keeps the loop vectorised
                    u = mu * inv_csi
                    u2 = u * u
                    u4 = u2 * u2
                    r_s8 += u4 * u4
                ex = coef * dx
                ey = coef * dy
                # the Flebbe stress (t0-t2 are 0 without shear: it adds exactly 0, with no test in the loop)
                cc = inv_si * inv_s[j]
                txx = ti0 + t0[j]
                txy = ti1 + t1[j]
                tyy = ti2 + t2[j]
                ex += cc * (txx * dx + txy * dy)
                ey += cc * (txy * dx + tyy * dy)
                r_ax += g * ex
                r_ay += g * ey
            axi += r_ax
            ayi += r_ay
            vmax = max(vmax, r_vmax)
            s8 += r_s8
        ax[i] = axi
        ay[i] = ayi
        if gradv is not None:
            vmax = max(vmax, csi * math.sqrt(math.sqrt(math.sqrt(s8))) / U_SCALE)   # exact: a power of 2
        vsig[i] = vmax
    return ax, ay, vsig
