"""SPH hydrodynamics of the 2D disc: the gradient pass and the force pass (gather form).

Notation (docs/physics.md): W_ij = W(r_ij, h_ij), h_ij = (h_i + h_j)/2, grad_i W_ij =
dW/dr(r_ij, h_ij) (r_i - r_j)/r_ij. Every loop runs over particles i with `prange` and sums
over i's neighbours only, writing nothing but row i: no races, and the result does not depend
on the number of threads. Terms switched off are not computed (their flags are compile-time
branches hoisted out of the pair loop by passing them as arguments).

These list-based passes are the reference implementation (tests, ring torque diagnostics);
the simulation evaluates the same sums with the faster leaf passes of `leafpass.py`.
"""
import math

import numpy as np
from numba import njit, prange

from .kernels import dw_kernel, w_kernel


def gradient_pass(x, y, vx, vy, m, sigma, h, start, nbr, want_gradient, want_xsph, kernel=0):
    """Density sum, continuity rate, velocity divergence and gradient, XSPH correction
    (kernel: 0 M4, 1 Wendland C4, `kernels.KERNEL_IDS`).

    Returns
      sigma_sum[i] = sum_j m_j W_ij + m_i W(0, h_i)                 (summation density)
      dsigma[i]    = sum_j m_j (v_i - v_j) . grad_i W_ij             (continuity, docs/physics.md)
      div[i]       = (1/sigma_i) sum_j m_j (v_j - v_i) . grad_i W_ij  (eq. 21, standard sign)
      vgrad[i, a, b] = sum_j (m_j/sigma_j) (v_j^a - v_i^a) dW_ij/dx_i^b   (eq. 18), if want_gradient
      xsph[i]      = sum_j 2 m_j/(sigma_i + sigma_j) (v_j - v_i) W_ij   (eq. 22 without x), if want_xsph
      n_nb[i]      = number of neighbours inside 2 h_ij
    """
    return _gradient_pass(x, y, vx, vy, m, sigma, h, start, nbr, want_gradient, want_xsph, kernel)


@njit(parallel=True, cache=True)
def _gradient_pass(x, y, vx, vy, m, sigma, h, start, nbr, want_gradient, want_xsph, kernel):
    """The compiled `gradient_pass` (kernel always given: one specialisation, `leafpass.every_row`)."""
    n = x.size
    sigma_sum = np.empty(n)
    dsigma = np.empty(n)
    div = np.empty(n)
    vgrad = np.zeros((n, 2, 2)) if want_gradient else np.zeros((1, 2, 2))
    xsph = np.zeros((n, 2)) if want_xsph else np.zeros((1, 2))
    n_nb = np.empty(n, dtype=np.int32)
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        hi = h[i]
        si = sigma[i]
        rho_sum = m[i] * w_kernel(kernel, 0.0, hi)
        drate = 0.0
        gxx = 0.0
        gxy = 0.0
        gyx = 0.0
        gyy = 0.0
        cx = 0.0
        cy = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = xi - x[j]
            dy = yi - y[j]
            r = math.sqrt(dx * dx + dy * dy)
            hij = 0.5 * (hi + h[j])
            mj = m[j]
            rho_sum += mj * w_kernel(kernel, r, hij)
            fac = dw_kernel(kernel, r, hij) / r if r > 0.0 else 0.0
            gwx = fac * dx
            gwy = fac * dy
            dvx = vx[j] - vxi
            dvy = vy[j] - vyi
            drate -= mj * (dvx * gwx + dvy * gwy)
            if want_gradient:
                vj = mj / sigma[j]
                gxx += vj * dvx * gwx
                gxy += vj * dvx * gwy
                gyx += vj * dvy * gwx
                gyy += vj * dvy * gwy
            if want_xsph:
                wx = 2.0 * mj / (si + sigma[j]) * w_kernel(kernel, r, hij)
                cx += wx * dvx
                cy += wx * dvy
        sigma_sum[i] = rho_sum
        dsigma[i] = drate
        div[i] = -drate / si
        n_nb[i] = start[i + 1] - start[i]
        if want_gradient:
            vgrad[i, 0, 0] = gxx
            vgrad[i, 0, 1] = gxy
            vgrad[i, 1, 0] = gyx
            vgrad[i, 1, 1] = gyy
        if want_xsph:
            xsph[i, 0] = cx
            xsph[i, 1] = cy
    return sigma_sum, dsigma, div, vgrad, xsph, n_nb


def force_pass(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, start, nbr, visc, kernel=0):
    """Hydrodynamic acceleration of every particle (kernel: 0 M4, 1 Wendland C4).

    pressure (docs/physics.md):  dv_i/dt = - sum_j m_j (p_i/S_i^2 + p_j/S_j^2) grad_i W_ij
    shear (eq. 16):         dv_i^a/dt = sum_j m_j (tau_i^{ab} + tau_j^{ab}) / (S_i S_j) dW_ij/dx_i^b,
                            tau = nu Sigma s (see `shear_tensor`)
    bulk (eqs. 19, 20):     dv_i/dt = sum_j m_j zeta_ij (div_i + div_j) / (S_i S_j) grad_i W_ij,
                            zeta_ij = f h_ij^2 S_ij max(0, -div_ij) if (v_i - v_j).(r_i - r_j) < 0
    Monaghan-Gingold:       dv_i/dt = - sum_j m_j Pi_ij grad_i W_ij,
                            Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / S_ij,
                            mu_ij = h_ij v_ij.r_ij / (r_ij^2 + 0.01 h_ij^2) for v_ij.r_ij < 0
    Also returns the signal-velocity term max_j(|mu_ij|) used by the Courant limit.
    """
    return _force_pass(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, start, nbr, visc, kernel)


@njit(parallel=True, cache=True)
def _force_pass(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, start, nbr, visc, kernel):
    """The compiled `force_pass` (kernel always given: one specialisation, `leafpass.every_row`)."""
    want_shear = visc.shear
    want_bulk = visc.bulk
    bulk_f = visc.bulk_f
    want_mg = visc.mg
    mg_alpha = visc.mg_alpha
    mg_beta = visc.mg_beta
    n = x.size
    ax = np.empty(n)
    ay = np.empty(n)
    vsig = np.zeros(n)
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        hi = h[i]
        si = sigma[i]
        pi_s2 = pressure[i] / (si * si)
        axi = 0.0
        ayi = 0.0
        vmax = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = xi - x[j]
            dy = yi - y[j]
            r2 = dx * dx + dy * dy
            r = math.sqrt(r2)
            hij = 0.5 * (hi + h[j])
            fac = dw_kernel(kernel, r, hij) / r if r > 0.0 else 0.0
            gwx = fac * dx
            gwy = fac * dy
            mj = m[j]
            sj = sigma[j]
            coef = -(pi_s2 + pressure[j] / (sj * sj))
            vdotr = (vxi - vx[j]) * dx + (vyi - vy[j]) * dy
            if want_bulk and vdotr < 0.0:
                div_ij = 0.5 * (div[i] + div[j])
                if div_ij < 0.0:
                    zeta = bulk_f * hij * hij * 0.5 * (si + sj) * (-div_ij)
                    coef += zeta * (div[i] + div[j]) / (si * sj)
            if want_mg and vdotr < 0.0:
                mu = hij * vdotr / (r2 + 0.01 * hij * hij)
                c_ij = 0.5 * (cs[i] + cs[j])
                coef -= (-mg_alpha * c_ij * mu + mg_beta * mu * mu) / (0.5 * (si + sj))
                if -mu > vmax:
                    vmax = -mu
            axi += mj * coef * gwx
            ayi += mj * coef * gwy
            if want_shear:
                inv = mj / (si * sj)
                txx = tau[i, 0] + tau[j, 0]
                txy = tau[i, 1] + tau[j, 1]
                tyy = tau[i, 2] + tau[j, 2]
                axi += inv * (txx * gwx + txy * gwy)
                ayi += inv * (txy * gwx + tyy * gwy)
        ax[i] = axi
        ay[i] = ayi
        vsig[i] = vmax
    return ax, ay, vsig


def density_sum(x, y, m, h, start, nbr, kernel=0):
    """Summation density Sigma_i = m_i W(0, h_i) + sum_j m_j W(r_ij, h_ij) (kernel: 0 M4, 1 C4)."""
    return _density_sum(x, y, m, h, start, nbr, kernel)


@njit(parallel=True, cache=True)
def _density_sum(x, y, m, h, start, nbr, kernel):
    """The compiled `density_sum` (kernel always given: one specialisation, `leafpass.every_row`)."""
    n = x.size
    sigma = np.empty(n)
    for i in prange(n):
        s = m[i] * w_kernel(kernel, 0.0, h[i])
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            s += m[j] * w_kernel(kernel, math.sqrt(dx * dx + dy * dy), 0.5 * (h[i] + h[j]))
        sigma[i] = s
    return sigma
