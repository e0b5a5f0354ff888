"""The MFM leaf passes: matrix gradients with slope limiters, and the face fluxes.

Same leaf structure, neighbour flags, run table and determinism as the SPH passes
(`sph/passes.py`, `sph/leafpass.py`): row i sums over the particles of its runs (its flagged
candidate half leaves, `leafpass.leaf_runs`) in a fixed order, written by one thread. The kernel of a pair is the SPH passes' symmetrised one,
W_ij = W(|x_i - x_j|, h_ij), h_ij = (h_i + h_j)/2 (M4, or Wendland C4 with wendland=True), so
the neighbour sets {j : r_ij < h_i + h_j} are those of the SPH passes. (Hopkins 2015 evaluates
psi_j(x_i) with h_i; with the symmetric kernel the faces keep every property below.)

Definitions (Hopkins 2015, MNRAS 450, 53, sect. 2.1-2.4, eqs. 7-19, with the symmetric W_ij):

    omega_i  = sum_j W_ij                                (number density, j = i included)
    psi_j(x_i) = W_ij / omega_i,   V_i = 1 / omega_i     (partition of unity, effective volume)
    E_i      = sum_j (x_j - x_i) (x_j - x_i)^T psi_j(x_i)            (eq. 11; = S_i / omega_i)
    S_i      = sum_j (x_j - x_i) (x_j - x_i)^T W_ij
    (grad q)_i = E_i^{-1} sum_j (x_j - x_i) (q_j - q_i) psi_j(x_i)
               = S_i^{-1} sum_j (x_j - x_i) (q_j - q_i) W_ij           (eq. 12; exact for linear q)
    A_ij     = V_i E_i^{-1} (x_j - x_i) psi_j(x_i) + V_j E_j^{-1} (x_j - x_i) psi_i(x_j)
             = W_ij (B_i + B_j) (x_j - x_i),   B_i = S_i^{-1} / omega_i  (eqs. 18-19)

A_ji = -A_ij exactly (bitwise: W_ij and B_i + B_j are symmetric, x_j - x_i changes sign), so the
pair fluxes conserve linear momentum to round-off. A_ij is not along x_j - x_i: angular momentum
is conserved to the accuracy of the gradients, as in Hopkins 2015 (sect. 2.5). Where S_i is
nearly singular (det S_i <= 1e-3 (tr S_i)^2 / 4: neighbours on a line) S_i^{-1} is replaced by
the isotropic 2 / tr S_i.

Floating point: the two passes are compiled without numba's fastmath, so that they give the
same bits whether a process compiled them or loaded them from the cache. Every operation is the
IEEE one written, except
  - the running sums of the pair loops (`sum_add`, `sum_fma`): LLVM's `reassoc` flag without
    `nsz`, which lets the loop vectoriser split a sum into partial sums (the loops vectorise as
    they did with fastmath) and no other pass regroup it (LLVM reassociates an operation only
    when it has both flags);
  - the multiply-adds written as `fmadd` or `sum_fma` (llvm.fmuladd): one rounding where the CPU
    has FMA, decided by the code generator alone, not by how the code around them was optimised.
Why: numba compiles the body of a parallel loop as a library of its own. A process that compiles
a pass runs that library's code, optimised once; the cached code that later processes load is
the copy linked into the caller's library and optimised again. With fastmath's reassoc, contract
and nsz the second optimisation regrouped sums (s_j - (a + b) became (s_j - a) - b) and fused
other products than the first, so the forces of a process that compiled the passes and of one
that loaded them differed in the last bits (docs/performance.md). Optimisation keeps IEEE
operations as they are however often it runs (tests/test_cache_bits.py). Where the fastmath code
took fewer operations the passes do the same by exact rewrites: the factors 1/2 of the midpoint
reconstruction, the mean stress and the face c^2 are applied once per particle, and the force
is summed with its sign reversed (a scaling by 1/2 and a change of sign round exactly).
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..sph.kernels import SIGMA_2D, SIGMA_WC4, w_c4_shape
from ..sph.leafpass import bits_f64, every_row, f64_bits, run_span
from .riemann import hllc_star, isothermal_star

N_GRAD = 6      # gradient rows: dSigma/dx, dSigma/dy, dvx/dx, dvx/dy, dvy/dx, dvy/dy
N_LIM = 3       # limiter rows: Sigma, vx, vy
N_SCRATCH = N_GRAD + 4   # rows of the force pass's per-particle scratch (`mfm_force`)


_FLOATS = {types.float64: ir.DoubleType(), types.float32: ir.FloatType()}   # the pair precisions


@intrinsic
def sum_add(typingctx, s, x):
    """s + x (float64, or float32 in the float32 passes of `single.py`) as a term of a running
    sum, s = sum_add(s, x): an fadd with LLVM's `reassoc` flag alone (module docstring), which
    the loop vectoriser may split into partial sums and no other pass may regroup."""
    if s == x and s in _FLOATS:
        def codegen(context, builder, signature, args):
            return builder.fadd(args[0], args[1], flags=("reassoc",))
        return s(s, x), codegen
    return None


def _fmuladd(flags, ty):
    """The code of llvm.fmuladd(a, b, c) = a * b + c of the numba float type ty with the
    fast-math `flags`."""
    d = _FLOATS[ty]
    name = "llvm.fmuladd.f64" if ty == types.float64 else "llvm.fmuladd.f32"

    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, (d, d, d)), name)
        return builder.call(fn, list(args), fastmath=flags)
    return codegen


@intrinsic
def fmadd(typingctx, a, b, c):
    """a * b + c (float64, or float32) in one rounding where the CPU has FMA, two elsewhere
    (llvm.fmuladd: the code generator decides, per CPU, not the optimisation of the code around
    it)."""
    if a == b == c and a in _FLOATS:
        return a(a, b, c), _fmuladd((), a)
    return None


@intrinsic
def sum_fma(typingctx, a, b, s):
    """s + a * b (float64, or float32) as a term of a running sum, s = sum_fma(a, b, s): `fmadd`
    with the `reassoc` flag alone (`sum_add`), which the loop vectoriser may split into partial
    sums."""
    if a == b == s and a in _FLOATS:
        return a(a, b, s), _fmuladd(("reassoc",), a)
    return None


@njit(inline="always", cache=True)
def pair_kernel(r, sh, wendland):
    """W(r, h_ij), h_ij = sh / 2 (sh = h_i + h_j), M4 or (wendland not None) Wendland C4;
    exactly 0 for r >= sh."""
    inv = 2.0 / sh
    q = r * inv
    if wendland is None:
        a = max(2.0 - q, 0.0)
        b = max(1.0 - q, 0.0)
        return SIGMA_2D * inv * inv * fmadd(-(b * b), b, 0.25 * a * a * a)
    return SIGMA_WC4 * inv * inv * w_c4_shape(q, np.float64)


@njit(inline="always", cache=True)
def slope_limit(grad_norm, dmax, dmin, r_face, beta):
    """The per-particle slope limiter (Hopkins 2015, appendix B, eq. B3; GIZMO): the factor
    alpha = min(1, min(dmax, -dmin) / (beta |grad q| r_face)) of the gradient, dmax = max_j
    (q_j - q_i) >= 0 and dmin = min_j (q_j - q_i) <= 0 over the kernel's neighbours, r_face
    = max_j r_ij / 2 the farthest face: with beta >= 1 no value reconstructed to a face
    leaves the range of the neighbours' values. 1 where grad q = 0."""
    change = beta * grad_norm * r_face
    lim = min(dmax, -dmin)
    if change <= lim:
        return 1.0
    return max(lim, 0.0) / change


@njit(inline="always", cache=True)
def finish_gradient_row(i, om, sxx, sxy, syy, gs0, gs1, gx0, gx1, gy0, gy1, smax, smin, uxmax, uxmin,
                        uymax, uymin, r2max, cnt, beta, omega, binv, grad, alpha, div, n_nb):
    """Finish row i of the gradient pass from its sums (module docstring): B_i = S_i^{-1} / omega_i
    (the isotropic 2 / tr S_i where S_i is nearly singular), the gradients of Sigma, v_x, v_y
    (eq. 12), their limiters `slope_limit` from the signed neighbour extremes of q_j - q_i within
    the pass (smax >= 0 >= smin, ...) and the face radius sqrt(r2max) / 2, div v = tr grad v and the
    neighbour count. Shared by the float64 and the float32 passes; both hand it float64 values."""
    det = sxx * syy - sxy * sxy
    tr = sxx + syy
    if det > 0.25e-3 * tr * tr:
        ixx = syy / det
        ixy = -sxy / det
        iyy = sxx / det
    else:
        ixx = 2.0 / tr if tr > 0.0 else 0.0
        ixy = 0.0
        iyy = ixx
    omega[i] = om
    binv[0, i] = ixx / om
    binv[1, i] = ixy / om
    binv[2, i] = iyy / om
    g0 = ixx * gs0 + ixy * gs1
    g1 = ixy * gs0 + iyy * gs1
    g2 = ixx * gx0 + ixy * gx1
    g3 = ixy * gx0 + iyy * gx1
    g4 = ixx * gy0 + ixy * gy1
    g5 = ixy * gy0 + iyy * gy1
    grad[0, i] = g0
    grad[1, i] = g1
    grad[2, i] = g2
    grad[3, i] = g3
    grad[4, i] = g4
    grad[5, i] = g5
    r_face = 0.5 * math.sqrt(r2max)
    alpha[0, i] = slope_limit(math.sqrt(g0 * g0 + g1 * g1), smax, smin, r_face, beta)
    alpha[1, i] = slope_limit(math.sqrt(g2 * g2 + g3 * g3), uxmax, uxmin, r_face, beta)
    alpha[2, i] = slope_limit(math.sqrt(g4 * g4 + g5 * g5), uymax, uymin, r_face, beta)
    div[i] = g2 + g5
    n_nb[i] = cnt - 1


def mfm_gradient(x, y, vx, vy, sigma, h, runs, beta, active=None, out=None, wendland=None):
    """Per row i: omega_i, B_i = S_i^{-1} / omega_i, the least-squares gradients of Sigma, v_x,
    v_y (module docstring), their slope limiters (`slope_limit` with beta), the divergence
    tr grad v and the neighbour count (pairs with r_ij < h_i + h_j, i excluded).

    out = (omega (n), binv (3, n) rows xx, xy, yy, grad (6, n) rows `N_GRAD`, alpha (3, n) rows
    `N_LIM`, div (n), n_nb (n) int32), used instead of new arrays; with `active` (uint8) only
    its rows are evaluated, the others are 0 (binv, grad, alpha) or left as they were."""
    n = x.size
    if out is None:
        out = (np.zeros(n), np.zeros((3, n)), np.zeros((N_GRAD, n)), np.zeros((N_LIM, n)), np.zeros(n),
               np.zeros(n, dtype=np.int32))
    return _mfm_gradient(x, y, vx, vy, sigma, h, runs, beta, every_row(active, n), out, wendland)


@njit(parallel=True, cache=True)
def _mfm_gradient(x, y, vx, vy, sigma, h, runs, beta, active, out, wendland):
    """The compiled work of `mfm_gradient`, every argument given (`leafpass.every_row`); IEEE
    arithmetic but for the running sums (module docstring)."""
    n = x.size
    omega, binv, grad, alpha, div, n_nb = out
    for i in prange(n):
        if active[i] == 0:   # not evaluated: binv, grad, alpha 0
            for k in range(3):
                binv[k, i] = 0.0
            for k in range(N_GRAD):
                grad[k, i] = 0.0
            for k in range(N_LIM):
                alpha[k, i] = 0.0
            continue
        xi = x[i]
        yi = y[i]
        hi = h[i]
        si = sigma[i]
        vxi = vx[i]
        vyi = vy[i]
        om = 0.0
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        gs0 = 0.0
        gs1 = 0.0
        gx0 = 0.0
        gx1 = 0.0
        gy0 = 0.0
        gy1 = 0.0
        # the neighbours' ranges as maxima of non-negative floats, kept as integer bits
        # (`leafpass.f64_bits`: exact, and the loop vectorises): max(0, q_j - q_i) and
        # max(0, q_i - q_j) over the kernel's neighbours
        smax = 0
        smin = 0
        uxmax = 0
        uxmin = 0
        uymax = 0
        uymin = 0
        r2max = 0
        cnt = 0
        for k in range(runs[i, 0]):   # the runs of i (`leafpass.leaf_runs`)
            j0, nj = run_span(runs, i, k)
            for jj in range(nj):
                j = j0 + jj
                dx = x[j] - xi
                dy = y[j] - yi
                r2 = dx * dx + dy * dy
                sh = hi + h[j]
                w = pair_kernel(math.sqrt(r2), sh, wendland)
                inside = r2 < sh * sh
                wdx = w * dx
                wdy = w * dy
                om = sum_add(om, w)
                sxx = sum_fma(wdx, dx, sxx)
                sxy = sum_fma(wdx, dy, sxy)
                syy = sum_fma(wdy, dy, syy)
                ds = sigma[j] - si
                dux = vx[j] - vxi
                duy = vy[j] - vyi
                gs0 = sum_fma(wdx, ds, gs0)
                gs1 = sum_fma(wdy, ds, gs1)
                gx0 = sum_fma(wdx, dux, gx0)
                gx1 = sum_fma(wdy, dux, gx1)
                gy0 = sum_fma(wdx, duy, gy0)
                gy1 = sum_fma(wdy, duy, gy1)
                smax = max(smax, f64_bits(max(ds, 0.0) if inside else 0.0))
                smin = max(smin, f64_bits(max(-ds, 0.0) if inside else 0.0))
                uxmax = max(uxmax, f64_bits(max(dux, 0.0) if inside else 0.0))
                uxmin = max(uxmin, f64_bits(max(-dux, 0.0) if inside else 0.0))
                uymax = max(uymax, f64_bits(max(duy, 0.0) if inside else 0.0))
                uymin = max(uymin, f64_bits(max(-duy, 0.0) if inside else 0.0))
                r2max = max(r2max, f64_bits(r2 if inside else 0.0))
                cnt += 1 if inside else 0
        finish_gradient_row(i, om, sxx, sxy, syy, gs0, gs1, gx0, gx1, gy0, gy1,
                            bits_f64(smax), -bits_f64(smin), bits_f64(uxmax), -bits_f64(uxmin),
                            bits_f64(uymax), -bits_f64(uymin), bits_f64(r2max), cnt, beta,
                            omega, binv, grad, alpha, div, n_nb)
    return omega, binv, grad, alpha, div, n_nb


@njit(inline="always", cache=True)
def pair_limit(q_face, qi, qj, overshoot):
    """The pairwise limiter (a simplified form of Hopkins 2015, eq. B2): the face value is
    kept within [min(q_i, q_j) - d, max(q_i, q_j) + d], d = overshoot |q_i - q_j|. A linear
    field, whose face values lie between q_i and q_j, is not changed."""
    lo = min(qi, qj)
    hi = max(qi, qj)
    d = overshoot * (hi - lo)
    return min(max(q_face, lo - d), hi + d)


def mfm_force(x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot,
              want_shear, active=None, out=None, wendland=None, exact=None, central=None, stress_w=None,
              edge_central=None):
    """Hydrodynamic acceleration of the MFM faces and the signal velocity.

    For every pair with W_ij > 0 (module docstring for A_ij): the face at the midpoint
    x_ij = (x_i + x_j)/2 (Hopkins 2015 eq. 20 with the symmetric kernel), the states
    reconstructed to it with the limited gradients (eq. 21),
        q_L = q_i + alpha_i^q (grad q)_i . (x_ij - x_i),   q_R = q_j + alpha_j^q (grad q)_j . (x_ij - x_j),
    for q = Sigma, v_x, v_y, each then passed through `pair_limit` (Sigma also kept >= half the
    smaller of Sigma_i, Sigma_j), u_L,R = v_L,R . n, n = A_ij / |A_ij|; c_ij^2 = (c_i^2 + c_j^2)/2
    (c_s^2 at the face to second order); the isothermal Riemann problem gives P* = c_ij^2 Sigma*
    at the contact, in whose frame there is no mass flux (MFM, sect. 2.4): HLLC
    (`riemann.hllc_star`), or with exact=True (compile-time) the exact solver
    (`riemann.isothermal_star`). The momentum equation (eq. 17, with the viscous flux):
        m_i dv_i/dt = -sum_j (P*_ij A_ij - tau_ij . A_ij),   tau_ij = (tau_i + tau_j)/2,
    tau the Navier-Stokes shear stress nu Sigma (G + G^T - 2/3 tr G) of the unlimited matrix
    gradients G (`hydro.stress`; want_shear False: no viscous flux, tau not read). Each pair's
    flux is antisymmetric to round-off (the faces are, and Sigma* is symmetric under the exchange
    of L and R with n -> -n): linear momentum is conserved to round-off.

    vsig_i = max_j (c_ij + max(0, -(v_j - v_i) . (x_j - x_i) / r_ij)) over the neighbours: with
    c_i added by the Courant criterion it is the MFM signal speed c_i + c_j - min(0, v_ij .
    r_ij / r_ij) of Hopkins 2015 (sect. 2.9). out = (ax, ay, vsig, lgrad): arrays of n and a
    (N_SCRATCH, n) scratch (per particle: half the limited gradients alpha^q grad q, minus half
    tau, half c_s^2); with `active` (uint8) only its rows are written (vsig 0 elsewhere).
    Branch-free pair loop with HLLC (pairs outside the support and i itself have A_ij = 0 and add
    nothing), so it vectorises as the SPH passes do.

    central=True (compile-time; `mfm.faces: central`): every face vector is replaced by its
    projection on the pair's separation, A_ij -> (A_ij . e_ij) e_ij, e_ij = (x_j - x_i)/r_ij,
    antisymmetric as A_ij is: each pair's pressure flux is then central and conserves angular
    momentum as well as linear momentum (the viscous flux tau_ij . A_ij is not central, as
    Flebbe's stress is not), at the price of the faces' linear consistency (the reconstruction
    keeps its matrix gradients).

    stress_w (None: all 1): a weight per particle, 1 or 0; the viscous flux of pair ij is
    multiplied by w_i w_j, so a particle of weight 0 exchanges no viscous stress (the held annuli
    of a zero-torque edge, `physics.buffers.stress_weights`). edge_central=True (compile-time,
    with stress_w): the face of a pair with w_i w_j = 0 is also projected on the separation, as
    with central=True, so that its pressure flux exerts no torque either:
        A_ij -> w_i w_j A_ij + (1 - w_i w_j) (A_ij . e_ij) e_ij."""
    n = x.size
    if out is None:
        out = (np.zeros(n), np.zeros(n), np.zeros(n), np.empty((N_SCRATCH, n)))
    return _mfm_force(x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot, want_shear,
                      every_row(active, n), out, wendland, exact, central, stress_w, edge_central)


@njit(parallel=True, cache=True)
def _mfm_force(x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot, want_shear, active, out,
               wendland, exact, central, stress_w, edge_central):
    """The compiled work of `mfm_force`, every argument given (`leafpass.every_row`); the rows
    not evaluated get vsig 0. IEEE arithmetic but for the running sums (module docstring)."""
    n = x.size
    ax, ay, vsig, lgrad = out
    tx = lgrad[N_GRAD]
    txy = lgrad[N_GRAD + 1]
    ty = lgrad[N_GRAD + 2]
    hc2 = lgrad[N_GRAD + 3]
    # per particle, so that both rows of a pair use the same numbers: half the limited gradients
    # (the midpoint is d / 2 away), minus half the stress, half c_s^2 (exact: each pair's terms
    # have the bits of the docstring's formulas)
    for i in prange(n):
        for k in range(N_GRAD):
            lgrad[k, i] = 0.5 * (alpha[k // 2, i] * grad[k, i])
        tx[i] = -0.5 * tau[i, 0] if want_shear else 0.0
        txy[i] = -0.5 * tau[i, 1] if want_shear else 0.0
        ty[i] = -0.5 * tau[i, 2] if want_shear else 0.0
        hc2[i] = 0.5 * (cs[i] * cs[i])
    for i in prange(n):
        if active[i] == 0:
            vsig[i] = 0.0
            continue
        xi = x[i]
        yi = y[i]
        hi = h[i]
        si = sigma[i]
        vxi = vx[i]
        vyi = vy[i]
        hc2i = hc2[i]
        bi0 = binv[0, i]
        bi1 = binv[1, i]
        bi2 = binv[2, i]
        gi0 = lgrad[0, i]
        gi1 = lgrad[1, i]
        gi2 = lgrad[2, i]
        gi3 = lgrad[3, i]
        gi4 = lgrad[4, i]
        gi5 = lgrad[5, i]
        ti0 = tx[i]
        ti1 = txy[i]
        ti2 = ty[i]
        fxn = 0.0   # minus the force: sum_j (P*_ij A_ij - tau_ij . A_ij)
        fyn = 0.0
        vmax = 0   # the bits of a maximum of non-negative floats (`leafpass.f64_bits`)
        for k in range(runs[i, 0]):   # the runs of i (`leafpass.leaf_runs`)
            j0, nj = run_span(runs, i, k)
            for jj in range(nj):
                j = j0 + jj
                dx = x[j] - xi
                dy = y[j] - yi
                r2 = fmadd(dx, dx, dy * dy)
                r = math.sqrt(r2)
                sh = hi + h[j]
                w = pair_kernel(r, sh, wendland)
                inside = (r2 < sh * sh) & (r2 > 0.0)
                a_x = w * fmadd(bi0 + binv[0, j], dx, (bi1 + binv[1, j]) * dy)
                a_y = w * fmadd(bi1 + binv[1, j], dx, (bi2 + binv[2, j]) * dy)
                if central is not None:   # (A . e) e = (A . d) d / r^2
                    proj = (a_x * dx + a_y * dy) / max(r2, 1e-300)
                    a_x = proj * dx
                    a_y = proj * dy
                wij = 1.0
                if stress_w is not None:
                    wij = stress_w[i] * stress_w[j]
                    if edge_central is not None:   # a face across a zero-torque edge: central
                        proj = (1.0 - wij) * (a_x * dx + a_y * dy) / max(r2, 1e-300)
                        a_x = wij * a_x + proj * dx
                        a_y = wij * a_y + proj * dy
                a_n = max(math.sqrt(fmadd(a_x, a_x, a_y * a_y)), 1e-300)
                nx = a_x / a_n
                ny = a_y / a_n
                # reconstruction to the midpoint, x_ij - x_i = d / 2, x_ij - x_j = -d / 2 (gi, lgrad:
                # half the limited gradients)
                sj = sigma[j]
                vxj = vx[j]
                vyj = vy[j]
                s_floor = 0.5 * min(si, sj)
                s_l = max(pair_limit(si + fmadd(gi0, dx, gi1 * dy), si, sj, overshoot), s_floor)
                s_r = max(pair_limit(sj - fmadd(lgrad[0, j], dx, lgrad[1, j] * dy), sj, si, overshoot), s_floor)
                vx_l = pair_limit(vxi + fmadd(gi2, dx, gi3 * dy), vxi, vxj, overshoot)
                vy_l = pair_limit(vyi + fmadd(gi4, dx, gi5 * dy), vyi, vyj, overshoot)
                vx_r = pair_limit(vxj - fmadd(lgrad[2, j], dx, lgrad[3, j] * dy), vxj, vxi, overshoot)
                vy_r = pair_limit(vyj - fmadd(lgrad[4, j], dx, lgrad[5, j] * dy), vyj, vyi, overshoot)
                u_l = fmadd(vx_l, nx, vy_l * ny)
                u_r = fmadd(vx_r, nx, vy_r * ny)
                c2 = hc2i + hc2[j]   # (c_i^2 + c_j^2) / 2
                c_f = math.sqrt(c2)
                if exact is None:
                    s_star = hllc_star(s_l, u_l, s_r, u_r, c_f)
                else:
                    s_star = isothermal_star(s_l, u_l, s_r, u_r, c_f)[0] if inside else 0.0
                p_star = c2 * s_star
                fxn = sum_fma(p_star, a_x, fxn)
                fyn = sum_fma(p_star, a_y, fyn)
                if want_shear:
                    t0 = ti0 + tx[j]   # -tau_ij
                    t1 = ti1 + txy[j]
                    t2 = ti2 + ty[j]
                    if stress_w is not None:   # no viscous flux to or from a particle of weight 0
                        t0 *= wij
                        t1 *= wij
                        t2 *= wij
                    fxn = sum_fma(t1, a_y, sum_fma(t0, a_x, fxn))
                    fyn = sum_fma(t2, a_y, sum_fma(t1, a_x, fyn))
                approach = fmadd(vxi - vxj, dx, (vyi - vyj) * dy) / max(r, 1e-300)   # -(v_j - v_i) . d / r
                vmax = max(vmax, f64_bits(c_f + max(approach, 0.0) if inside else 0.0))
        ax[i] = -fxn / m[i]
        ay[i] = -fyn / m[i]
        vsig[i] = bits_f64(vmax)
    return ax, ay, vsig
