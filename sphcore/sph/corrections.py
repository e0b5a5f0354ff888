"""The linearly exact corrections of the SPH passes: the reconstructed-jump viscosity's pair term
(`rav_pair`, used by `passes.leaf_force`), the corrected velocity gradient G_i = V_i C_i^-1
(`corrected_gradient`) and the inverse moment matrices of the IAD0 pressure gradient
(`inverse_moments`); docs/physics.md, "Methods for a quiet disc" and "Tried, not in the default".
"""
import math

import numpy as np
from numba import njit, prange

from .leafpass import every_leaf
from .neighbours import LEAF


@njit(inline="always", cache=True)
def rav_pair(dx, dy, r2, q, sh, dvx, dvy, gi00, gi01, gi10, gi11, gj00, gj01, gj10, gj11, c_ij, inv_s_ij,
             alpha, beta, limiter, eta_crit, t):
    """Artificial viscosity on reconstructed velocity jumps for one pair (Rosswog 2015, MNRAS
    448, 3628, eqs. 19-23; Rosswog 2020 MAGMA2; Frontiere, Raskin & Owen 2017 CRKSPH).

    The velocities of i and j are linearly reconstructed to the pair midpoint with their
    (linearly exact) gradients G (G^{ab} = dv^a/dx^b), r_ij = r_i - r_j = (dx, dy):
        v_i^R = v_i - 1/2 phi_ij G_i r_ij,   v_j^R = v_j + 1/2 phi_ij G_j r_ij,
        v_ij^R = v_ij - 1/2 phi_ij (G_i + G_j) r_ij        (dv = v_i - v_j)
    with a symmetric slope limiter of A_ij = (r_ij . G_i r_ij) / (r_ij . G_j r_ij):
        limiter 1, van Leer:  phi = max(0, min(1, 4 A / (1 + A)^2))
        limiter 2, minmod:    phi = max(0, min(A, 1/A))
        limiter 0:            phi = 1
    and, if eta_crit is not None (a compile-time choice), phi *= exp(-((eta - eta_crit)/0.2)^2) for
    eta = r_ij/h_ij < eta_crit (Rosswog 2015: close pairs see the full jump). Then the
    Monaghan-Gingold form
        mu_ij = h_ij v_ij^R . r_ij / (r_ij^2 + 0.01 h_ij^2)  if v_ij^R . r_ij < 0 (and r < 2 h_ij), else 0
        Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) <1/Sigma>_ij,   dv_i/dt = -sum_j m_j Pi_ij grad_i W_ij,
    with c_ij = (c_i + c_j)/2 and <1/Sigma>_ij = (1/Sigma_i + 1/Sigma_j)/2 = inv_s_ij (the MG of
    `hydro.force_pass` has 1/((Sigma_i + Sigma_j)/2); the mean of the inverses saves a division).
    A smooth (linear) flow, e.g. the Keplerian shear over h, has v_ij^R ~ 0: no dissipation;
    a particle-scale velocity jump is not reconstructed and is damped as by the standard AV.
    Pi_ij is symmetric in i, j (A -> 1/A leaves phi unchanged): momentum and angular momentum
    are conserved as by MG. Written with selects only (no branches), so the pair loop stays
    vectorised. t: the scalar type of the pair arithmetic (`leaf_density`), that of the
    arguments (alpha and beta included). Returns (Pi_ij, mu_ij) (mu <= 0)."""
    zero, one, half = t(0.0), t(1.0), t(0.5)
    gix = gi00 * dx + gi01 * dy
    giy = gi10 * dx + gi11 * dy
    gjx = gj00 * dx + gj01 * dy
    gjy = gj10 * dx + gj11 * dy
    ai = dx * gix + dy * giy
    aj = dx * gjx + dy * gjy
    prod = ai * aj
    ssum = ai + aj
    # one division for either limiter: van Leer 4 A/(1+A)^2 = 4 a_i a_j / (a_i + a_j)^2,
    # minmod min(A, 1/A) = min(|a_i|, |a_j|) / max(|a_i|, |a_j|)
    num = t(4.0) * prod if limiter == 1 else min(abs(ai), abs(aj))
    den = ssum * ssum if limiter == 1 else max(abs(ai), abs(aj))
    phi = num / max(den, t(1e-300))   # float32: a floor of 0, where prod > 0 keeps den > 0
    phi = phi if prod > zero else zero
    phi = min(phi, one) if limiter != 0 else one
    if eta_crit is not None:
        e = (min(q, t(eta_crit)) - t(eta_crit)) / t(0.2)
        phi *= math.exp(-e * e)
    vrx = dvx - half * phi * (gix + gjx)
    vry = dvy - half * phi * (giy + gjy)
    vdotr = vrx * dx + vry * dy
    hij = half * sh
    mu = hij * vdotr / (r2 + t(0.01) * hij * hij)
    approach = (vdotr < zero) & (r2 < sh * sh)
    mu = mu if approach else zero
    return (-alpha * c_ij * mu + beta * mu * mu) * inv_s_ij, mu


def corrected_gradient(vgrad, cmat, out=None, leaves=None):
    """Linearly exact velocity gradient G_i = V_i C_i^{-1} (Rosswog 2015, MNRAS 448, 3628,
    eq. 15; Garcia-Senz et al. 2012 IAD): vgrad the standard SPH gradient V_i^{ab} = sum_j V_j
    (v_j - v_i)^a dW_ij/dx_i^b, cmat (n, 3) = C_i (xx, xy, yy) of `leaf_gradient`; then
    G^{ab} = V^{ac} (C^{-1})^{cb} = dv^a/dx^b exactly for v linear in x. Where det C is
    below 1e-3 of C's squared trace (a particle without neighbours on one side) the standard
    gradient is used. Returned as (4, n), rows G^xx, G^xy, G^yx, G^yy (contiguous per component,
    for the vectorised loads of `leaf_force`); into out (4, n) if given; leaves (uint8 per
    leaf of LEAF particles): only those leaves' rows (`leafpass.every_leaf`)."""
    n = cmat.shape[0]
    return _corrected_gradient(vgrad, cmat, np.empty((4, n)) if out is None else out, every_leaf(leaves, n))


@njit(parallel=True, cache=True)
def _corrected_gradient(vgrad, cmat, g, leaves):
    """The work of `corrected_gradient`, every argument given."""
    n = cmat.shape[0]
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            cxx = cmat[i, 0]
            cxy = cmat[i, 1]
            cyy = cmat[i, 2]
            det = cxx * cyy - cxy * cxy
            tr = cxx + cyy
            if abs(det) > 1e-3 * tr * tr:
                ixx = cyy / det
                ixy = -cxy / det
                iyy = cxx / det
                for a in range(2):
                    va0 = vgrad[i, a, 0]
                    va1 = vgrad[i, a, 1]
                    g[2 * a, i] = va0 * ixx + va1 * ixy
                    g[2 * a + 1, i] = va0 * ixy + va1 * iyy
            else:
                for a in range(2):
                    g[2 * a, i] = vgrad[i, a, 0]
                    g[2 * a + 1, i] = vgrad[i, a, 1]
    return g


@njit(parallel=True, cache=True)
def inverse_moments(tmat, out=None):
    """T_i^{-1} of the integral approach (`leaf_gradient(tmat=)`), (3, n): rows xx, xy, yy
    (symmetric), contiguous per component for the vectorised loads of `leaf_force`. Where
    det T is below 1e-3 of (tr T)^2 / 4 (neighbours on a line) the isotropic 2 / tr T is
    used. Rows with T = 0 (not evaluated) get 0. Into out (3, n) if given."""
    n = tmat.shape[0]
    t = np.empty((3, n)) if out is None else out
    for i in prange(n):
        txx = tmat[i, 0]
        txy = tmat[i, 1]
        tyy = tmat[i, 2]
        det = txx * tyy - txy * txy
        tr = txx + tyy
        if det > 0.25e-3 * tr * tr:
            t[0, i] = tyy / det
            t[1, i] = -txy / det
            t[2, i] = txx / det
        else:
            iso = 2.0 / tr if tr > 0.0 else 0.0
            t[0, i] = iso
            t[1, i] = 0.0
            t[2, i] = iso
    return t
