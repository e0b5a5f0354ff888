"""The production SPH passes: density, gradient and force sums over the leaves that
`leafpass.leaf_neighbours` flags (gather form, branch-free, vectorised).

Same equations as `reference.py` (docs/physics.md; the docstrings of `reference.gradient_pass`,
`reference.force_pass` and `reference.density_sum` state them). Every particle i sums over the
particles of its flagged candidate leaves, where flagged leaves that follow each other in memory
form one contiguous run, with a branch-free M4 kernel,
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

from .kernels import SIGMA_2D
from .leafpass import FM, TINY
from .neighbours import LEAF


@njit(parallel=True, fastmath=FM, cache=True)
def leaf_density(x, y, m, h, cstart, cleaf, flags, active=None, out=None):
    """Summation density Sigma_i = m_i W(0, h_i) + sum_j m_j W(r_ij, h_ij) (the self term is
    the j = i candidate); into out if given."""
    n = x.size
    n_leaf = cstart.size - 1
    sigma = np.empty(n) if out is None else out
    for leaf in prange(n_leaf):
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if active is not None and active[i] == 0:
                continue   # individual timesteps: row not evaluated (left unwritten)
            xi = x[i]
            yi = y[i]
            hi = h[i]
            s = 0.0
            # accepted candidate leaves that follow each other in memory form one run [run0, run1)
            run0 = 0
            run1 = 0
            c0 = cstart[leaf]
            c_end = cstart[leaf + 1]
            row = LEAF * c0 + (i - leaf * LEAF) * (c_end - c0) - c0   # flags of i (`leaf_masks`)
            for c in range(c0, c_end + 1):
                other = 0
                if c < c_end:
                    other = cleaf[c]
                    if flags[row + c] == 0:
                        continue
                    if other * LEAF == run1 and run1 > run0:
                        run1 = min(n, run1 + LEAF)
                        continue
                j0 = max(run0, 0)   # provably >= 0: contiguous SIMD loads, not gathers
                nj = max(run1 - j0, 0)
                for jj in range(nj):
                    j = j0 + jj
                    dx = xi - x[j]
                    dy = yi - y[j]
                    r = math.sqrt(dx * dx + dy * dy)
                    inv = 2.0 / (hi + h[j])
                    q = r * inv
                    a = max(2.0 - q, 0.0)
                    b = max(1.0 - q, 0.0)
                    s += m[j] * inv * inv * (0.25 * a * a * a - b * b * b)
                run0 = other * LEAF
                run1 = min(n, run0 + LEAF) if c < c_end else run0
            sigma[i] = SIGMA_2D * s
    return sigma


@njit(parallel=True, fastmath=FM, cache=True)
def leaf_gradient(x, y, vx, vy, m, sigma, h, cstart, cleaf, flags, want_gradient, want_xsph, active=None,
                  out=None):
    """Continuity rate, divergence, velocity gradient, XSPH sum and neighbour count.

    The quantities of `reference.gradient_pass` (without its density sum): dsigma, div,
    vgrad (n, 2, 2) (if want_gradient), xsph (n, 2) (if want_xsph), n_nb. out = (dsigma, div,
    vgrad, xsph, n_nb, vol): arrays of those shapes (vgrad (1, 2, 2), xsph (1, 2) when not
    wanted) and vol (n) scratch, used instead of new ones.
    """
    n = x.size
    n_leaf = cstart.size - 1
    if out is None:
        dsigma = np.empty(n)
        div = np.empty(n)
        vgrad = np.zeros((n, 2, 2)) if want_gradient else np.zeros((1, 2, 2))
        xsph = np.zeros((n, 2)) if want_xsph else np.zeros((1, 2))
        n_nb = np.empty(n, dtype=np.int32)
        vol = np.empty(n)
    else:
        dsigma, div, vgrad, xsph, n_nb, vol = out
        if active is not None or not want_gradient:
            vgrad[:] = 0.0   # rows not evaluated are 0, as in new arrays
        if active is not None or not want_xsph:
            xsph[:] = 0.0
    for i in prange(n):
        vol[i] = m[i] / sigma[i]
    for leaf in prange(n_leaf):
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if active is not None and active[i] == 0:
                continue   # individual timesteps: row not evaluated (left unwritten)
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
            # accepted candidate leaves that follow each other in memory form one run [run0, run1)
            run0 = 0
            run1 = 0
            c0 = cstart[leaf]
            c_end = cstart[leaf + 1]
            row = LEAF * c0 + (i - leaf * LEAF) * (c_end - c0) - c0   # flags of i (`leaf_masks`)
            for c in range(c0, c_end + 1):
                other = 0
                if c < c_end:
                    other = cleaf[c]
                    if flags[row + c] == 0:
                        continue
                    if other * LEAF == run1 and run1 > run0:
                        run1 = min(n, run1 + LEAF)
                        continue
                j0 = max(run0, 0)   # provably >= 0: contiguous SIMD loads, not gathers
                nj = max(run1 - j0, 0)
                for jj in range(nj):
                    j = j0 + jj
                    dx = xi - x[j]
                    dy = yi - y[j]
                    r2 = dx * dx + dy * dy
                    r = math.sqrt(r2)
                    sh = hi + h[j]
                    # one division gives 1/h_ij, 1/r and 1/(S_i + S_j); from r^2, beside the sqrt
                    rr = max(r, TINY * sh)
                    r2c = max(r2, (TINY * sh) * (TINY * sh))
                    ss = si + sigma[j]
                    d = 1.0 / (sh * r2c * ss)
                    inv = 2.0 * r2c * ss * d
                    q = r * inv
                    a = max(2.0 - q, 0.0)
                    b = max(1.0 - q, 0.0)
                    fac = SIGMA_2D * inv * inv * inv * (3.0 * b * b - 0.75 * a * a) * (sh * ss * d * rr)
                    dvx = vx[j] - vxi
                    dvy = vy[j] - vyi
                    mj = m[j]
                    drate -= (mj * fac) * (dvx * dx + dvy * dy)
                    cnt += 1 if r2 < sh * sh else 0
                    if want_gradient:
                        vj = vol[j] * fac
                        gxx += vj * dvx * dx
                        gxy += vj * dvx * dy
                        gyx += vj * dvy * dx
                        gyy += vj * dvy * dy
                    if want_xsph:
                        wx = 2.0 * mj * (sh * r2c * d) * (SIGMA_2D * inv * inv * (0.25 * a * a * a - b * b * b))
                        cx += wx * dvx
                        cy += wx * dvy
                run0 = other * LEAF
                run1 = min(n, run0 + LEAF) if c < c_end else run0
            dsigma[i] = drate
            div[i] = -drate / si
            n_nb[i] = cnt - 1
            if want_gradient:
                vgrad[i, 0, 0] = gxx
                vgrad[i, 0, 1] = gxy
                vgrad[i, 1, 0] = gyx
                vgrad[i, 1, 1] = gyy
            if want_xsph:
                xsph[i, 0] = cx
                xsph[i, 1] = cy
    return dsigma, div, vgrad, xsph, n_nb


@njit(parallel=True, fastmath=FM, cache=True)
def leaf_force(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, cstart, cleaf, flags, visc, active=None, out=None):
    """Hydrodynamic acceleration (pressure, Flebbe shear stress, bulk viscosity,
    Monaghan-Gingold) and the signal-velocity term: the equations of `reference.force_pass`.
    visc: the `physics.viscosity.ViscositySwitches` record. out = (ax, ay, vsig, scratch): the
    outputs (n each) and a (5, n) scratch, used instead of new arrays."""
    want_shear = visc.shear
    want_bulk = visc.bulk
    bulk_f = visc.bulk_f
    want_mg = visc.mg
    mg_alpha = visc.mg_alpha
    mg_beta = visc.mg_beta
    n = x.size
    n_leaf = cstart.size - 1
    if out is None:
        ax = np.empty(n)
        ay = np.empty(n)
        vsig = np.zeros(n)
        scratch = np.empty((5, n))
    else:
        ax, ay, vsig, scratch = out
        if active is not None:
            vsig[:] = 0.0   # rows not evaluated are 0, as in a new array
    # per particle: p / Sigma^2, 1 / Sigma and the stress components (contiguous)
    ps2 = scratch[0]
    inv_s = scratch[1]
    t0 = scratch[2]
    t1 = scratch[3]
    t2 = scratch[4]
    for i in prange(n):
        ps2[i] = pressure[i] / (sigma[i] * sigma[i])
        inv_s[i] = 1.0 / sigma[i]
        t0[i] = tau[i, 0] if want_shear else 0.0
        t1[i] = tau[i, 1] if want_shear else 0.0
        t2[i] = tau[i, 2] if want_shear else 0.0
    bulk16 = -bulk_f / 16.0
    for leaf in prange(n_leaf):
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if active is not None and active[i] == 0:
                continue   # individual timesteps: row not evaluated (left unwritten)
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
            axi = 0.0
            ayi = 0.0
            vmax = 0.0
            # accepted candidate leaves that follow each other in memory form one run [run0, run1)
            run0 = 0
            run1 = 0
            c0 = cstart[leaf]
            c_end = cstart[leaf + 1]
            row = LEAF * c0 + (i - leaf * LEAF) * (c_end - c0) - c0   # flags of i (`leaf_masks`)
            for c in range(c0, c_end + 1):
                other = 0
                if c < c_end:
                    other = cleaf[c]
                    if flags[row + c] == 0:
                        continue
                    if other * LEAF == run1 and run1 > run0:
                        run1 = min(n, run1 + LEAF)
                        continue
                j0 = max(run0, 0)   # provably >= 0: contiguous SIMD loads, not gathers
                nj = max(run1 - j0, 0)
                if want_mg:
                    for jj in range(nj):
                        j = j0 + jj
                        dx = xi - x[j]
                        dy = yi - y[j]
                        r2 = dx * dx + dy * dy
                        r = math.sqrt(r2)
                        sh = hi + h[j]
                        inv = 2.0 / sh
                        q = r * inv
                        a = max(2.0 - q, 0.0)
                        b = max(1.0 - q, 0.0)
                        fac = SIGMA_2D * inv * inv * inv * (3.0 * b * b - 0.75 * a * a) / max(r, TINY * sh)
                        vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
                        hij = 0.5 * sh
                        mu = hij * vdotr / (r2 + 0.01 * hij * hij)
                        c_ij = 0.5 * (csi + cs[j])
                        pi_ij = (-mg_alpha * c_ij * mu + mg_beta * mu * mu) / (0.5 * (si + sigma[j]))
                        approach = (vdotr < 0.0) & (r2 < sh * sh)
                        pi_ij = pi_ij if approach else 0.0
                        vmax = max(vmax, -mu if approach else 0.0)
                        g = m[j] * pi_ij * fac
                        axi -= g * dx
                        ayi -= g * dy
                for jj in range(nj):
                    j = j0 + jj
                    dx = xi - x[j]
                    dy = yi - y[j]
                    r2 = dx * dx + dy * dy
                    r = math.sqrt(r2)
                    sh = hi + h[j]
                    rr = max(r, TINY * sh)
                    r2c = max(r2, (TINY * sh) * (TINY * sh))
                    d = 1.0 / (sh * r2c)            # one division: 1/h_ij and 1/r, beside the sqrt
                    inv = 2.0 * r2c * d
                    q = r * inv
                    a = max(2.0 - q, 0.0)
                    b = max(1.0 - q, 0.0)
                    # m_j (1/r) dW/dr: grad_i W_ij = (x_i - x_j) (1/r) dW/dr
                    g = m[j] * SIGMA_2D * inv * inv * inv * (3.0 * b * b - 0.75 * a * a) * (sh * d * rr)
                    coef = -(pi_s2 + ps2[j])
                    if want_bulk:
                        # zeta_ij (div_i + div_j) / (S_i S_j), zeta_ij = f h_ij^2 (S_i + S_j)/2 (-div_ij),
                        # div_ij = (div_i + div_j)/2: = -f/16 (h_i + h_j)^2 (div_i + div_j)^2 (1/S_i + 1/S_j)
                        vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
                        sdiv = divi + div[j]
                        dc = bulk16 * (sh * sdiv) * (sh * sdiv) * (inv_si + inv_s[j])
                        coef += dc if (vdotr < 0.0) & (sdiv < 0.0) else 0.0
                    ex = coef * dx
                    ey = coef * dy
                    if want_shear:
                        cc = inv_si * inv_s[j]
                        txx = ti0 + t0[j]
                        txy = ti1 + t1[j]
                        tyy = ti2 + t2[j]
                        ex += cc * (txx * dx + txy * dy)
                        ey += cc * (txy * dx + tyy * dy)
                    axi += g * ex
                    ayi += g * ey
                run0 = other * LEAF
                run1 = min(n, run0 + LEAF) if c < c_end else run0
            ax[i] = axi
            ay[i] = ayi
            vsig[i] = vmax
    return ax, ay, vsig
