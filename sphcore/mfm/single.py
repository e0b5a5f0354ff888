"""The MFM pair passes with float32 operands (`mfm.pair_precision: float32`).

The same sums as `passes.mfm_gradient` and `passes.mfm_force` (their docstrings and the module
docstring of `passes.py` state the equations), with the per-neighbour operands float32 copies
(`sph/single.py`: positions split as x = hi + lo, so that dx keeps float32's precision of r_ij),
each pair in float32, each run's sums float32 and the row's sums of its runs float64, as in the
SPH passes. The per-row work (the moment matrix and its inverse, the gradients, the slope
limiters, the division by m_i) is float64 from the float64 row sums, and every output is
float64: only the pair loops see float32.

Floating point as in `passes.py`: no fastmath, IEEE operations but for the running sums
(`sum_add`, `sum_fma` with `reassoc` alone) and the multiply-adds (`fmadd`), so that the passes
give the same bits compiled or loaded from the cache (tests/test_cache_bits.py).

Where the float32 code differs from the float64 code in form (the same values in exact
arithmetic):
  - the face's velocities enter the Riemann problem only through the jump of the normal
    velocity, du = u_R - u_L, formed from v_j - v_i and the two limited reconstructions, not
    from u_L and u_R themselves: a velocity of the disc (|v| ~ 20 c_s) would otherwise cancel in
    HLLC's Sigma_R u_R - Sigma_L u_L with float32's 6e-8 of |v|. The pairwise limiter of a
    component q (`passes.pair_limit`) is written relative to q_i: q_L - q_i = clamp(r_L, R),
    q_R - q_i = dq - clamp(r_R, R), R = [min(0, dq) - e, max(0, dq) + e], e = overshoot |dq|,
    dq = q_j - q_i, r_L = g_i . d / 2 and r_R = g_j . d / 2 (g the limited gradients; the face
    is at +d/2 from i and -d/2 from j), so that du = (dv - (clamp(r_L) + clamp(r_R))) . n; the
    exact solver (`mfm.riemann: exact`) runs in float64 on these float32 face states;
  - HLLC with the Davis speeds is then (`hllc_jump`)
        Sigma* = (Sigma_L + Sigma_R) (c + max(0, -du)) / (2 c + |du|),
    which `riemann.hllc_star` equals in exact arithmetic (S_L = min(u_L, u_R) - c,
    S_R = max(u_L, u_R) + c; it is Galilean invariant);
  - the face normal n is taken from (B_i + B_j) d before the kernel factor W_ij, whose square
    (W ~ (2 - q)^3 near the support's edge) would leave float32's range;
  - each run of a row is summed over whole 16-wide vectors, and a run that ends at most
    MERGE_GAP particles before the next one's start is merged with it (`vector_span`); the
    particles added lie outside the kernel's support and add exactly 0. VECTOR = 16 is the
    float32 width of AVX-512 (the host this was measured on); on an AVX2 host (8 lanes) the
    padding only adds zero pairs, and 8 would be the width to set.
Each pair's flux stays bitwise antisymmetric (d, dv and the reconstructions change sign
exactly, clamp(-z, -R) = -clamp(z, R), du and Sigma* are symmetric), so the pair fluxes cancel;
the row sums of float32 runs conserve linear momentum to float32's round-off of each run's sum
(tests/test_mfm_single.py).
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from ..sph.kernels import SIGMA_2D, SIGMA_WC4, w_c4_shape
from ..sph.leafpass import every_leaf, every_row, run_span
from ..sph.neighbours import LEAF
from .passes import N_GRAD, N_LIM, finish_gradient_row, fmadd, sum_add, sum_fma
from .riemann import isothermal_star

# rows of the float32 force pass's per-particle scratch: half the limited gradients (N_GRAD),
# minus half the stress (3), half c_s^2, B_i (3), the viscous-flux weight
N_SCRATCH32 = N_GRAD + 8
TINY32 = 1e-30   # the floors of |n| and r (float32: 1e-300 would be 0)
VECTOR = 16      # float32 lanes of an AVX-512 register: the pair loops' vector width (`vector_span`)
MERGE_GAP = 16   # particles beyond a padded run within which the next run is merged (`vector_span`)


@intrinsic
def f32_bits(typingctx, x):
    """The IEEE bits of a float32 as an int32 (`leafpass.f64_bits`'s float32 twin: for x >= 0
    the order of the bits is that of the numbers, and the integer maximum vectorises)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))
    return types.int32(types.float32), codegen


@intrinsic
def bits_f32(typingctx, k):
    """The float32 whose IEEE bits are the int32 k (the inverse of `f32_bits`)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.FloatType())
    return types.float32(types.int32), codegen


@njit(inline="always", cache=True)
def pair_kernel32(r, sh, wendland):
    """`passes.pair_kernel` in float32: W(r, h_ij), h_ij = sh / 2; exactly 0 for r >= sh."""
    t = np.float32
    inv = t(2.0) / sh
    q = r * inv
    if wendland is None:
        a = max(t(2.0) - q, t(0.0))
        b = max(t(1.0) - q, t(0.0))
        return t(SIGMA_2D) * inv * inv * fmadd(-(b * b), b, t(0.25) * a * a * a)
    return t(SIGMA_WC4) * inv * inv * w_c4_shape(q, t)


@njit(inline="always", cache=True)
def vector_span(runs, i, k, n):
    """(j0, nj, k_next): the span of particles the float32 pair loop of row i sums from run k
    on: run k extended to a whole number of VECTOR particles (at most n - j0), merged with the
    runs after it that start at most MERGE_GAP particles beyond that end (and extended again).
    The particles added lie in halves that no flag of row i holds, outside the kernel's support
    (W = 0: they add exactly 0 to every sum and maximum): the runs of a row ascend, are whole
    half leaves of 8 (but at the end of the arrays) and are separated by at least one unflagged
    half (`leafpass.row_runs`), so the padding of 0 or 8 stays in that gap; a run that does not
    start beyond the span is not merged (a guard: the table has none). Why: a run's sums are
    reduced across the vector's lanes at its end, 17 reductions of 16 lanes in the gradient
    pass, and a run of 8 (mod 16) particles would leave 8 pairs to scalar code."""
    j0, s1 = run_span(runs, i, k)
    end = j0 + s1
    k += 1
    while k < runs[i, 0]:
        a, b = run_span(runs, i, k)
        if a < end or a > j0 + ((end - j0 + VECTOR - 1) & -VECTOR) + MERGE_GAP:
            break
        end = a + b
        k += 1
    return j0, min((end - j0 + VECTOR - 1) & -VECTOR, n - j0), k


@njit(inline="always", cache=True)
def clamp(z, lo, hi):
    """min(max(z, lo), hi) (lo <= hi): clamp(-z, -hi, -lo) = -clamp(z, lo, hi) exactly."""
    return min(max(z, lo), hi)


@njit(inline="always", cache=True)
def hllc_jump(s_sum, du, c):
    """Sigma* of the isothermal HLLC solver with the Davis speeds (`riemann.hllc_star`) from
    Sigma_L + Sigma_R = s_sum and du = u_R - u_L (module docstring)."""
    return s_sum * (c + max(-du, np.float32(0.0))) / (np.float32(2.0) * c + abs(du))


@njit(parallel=True, cache=True)
def copy_operands(x, y, vx, vy, sigma, h, leaves, hx, hy, lo, fvx, fvy, fsig, fh):
    """The float32 operands of both passes in one kernel, for the leaves marked in leaves (uint8
    per leaf of LEAF particles, `sph.single.read_leaves`; every leaf: `leafpass.every_leaf`):
    hx, hy, lo the split positions (`sph.single.split_positions`), fvx, fvy, fsig, fh the
    float32 copies of vx, vy, sigma, h (`sph.single.to_single`): the same values as those
    kernels', in one pass instead of five."""
    n = x.size
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for k in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            ax = np.float32(x[k])
            ay = np.float32(y[k])
            hx[k] = ax
            hy[k] = ay
            lo[0, k] = np.float32(x[k] - np.float64(ax))
            lo[1, k] = np.float32(y[k] - np.float64(ay))
            fvx[k] = np.float32(vx[k])
            fvy[k] = np.float32(vy[k])
            fsig[k] = np.float32(sigma[k])
            fh[k] = np.float32(h[k])


def operands(ws, read, x, y, vx, vy, sigma, h):
    """(x, y, lo, vx, vy, sigma, h) for the float32 passes, in the workspace ws, for the leaves
    read (None: every leaf; `copy_operands`)."""
    n = x.size
    f32 = [ws.array("mfm32_" + key, n, dtype=np.float32) for key in ("x", "y", "vx", "vy", "sigma", "h")]
    lo = ws.array("mfm32_lo", 2 * n, dtype=np.float32).reshape(2, n)
    copy_operands(x, y, vx, vy, sigma, h, every_leaf(read, n, ws, "mfm32_every"), f32[0], f32[1], lo, *f32[2:])
    return f32[0], f32[1], lo, f32[2], f32[3], f32[4], f32[5]


def mfm_gradient32(x, y, lo, vx, vy, sigma, h, runs, beta, active=None, out=None, wendland=None):
    """`passes.mfm_gradient` on float32 operands x, y (the positions' hi part), lo (2, n) (their
    lo parts), vx, vy, sigma, h (`sph/single.py`); the outputs float64, as there."""
    n = x.size
    if out is None:
        out = (np.zeros(n), np.zeros((3, n)), np.zeros((N_GRAD, n)), np.zeros((N_LIM, n)), np.zeros(n),
               np.zeros(n, dtype=np.int32))
    return _mfm_gradient32(x, y, lo, vx, vy, sigma, h, runs, beta, every_row(active, n), out, wendland)


@njit(parallel=True, cache=True)
def _mfm_gradient32(x, y, lo, vx, vy, sigma, h, runs, beta, active, out, wendland):
    """The compiled work of `mfm_gradient32`, every argument given; IEEE arithmetic but for the
    running sums."""
    t = np.float32
    zero = t(0.0)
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
        lxi = lo[0, i]
        lyi = lo[1, i]
        hi = h[i]
        si = sigma[i]
        vxi = vx[i]
        vyi = vy[i]
        om = 0.0   # the row's sums (float64) of its runs' float32 sums
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        gs0 = 0.0
        gs1 = 0.0
        gx0 = 0.0
        gx1 = 0.0
        gy0 = 0.0
        gy1 = 0.0
        # the neighbours' ranges as integer maxima of the bits of non-negative float32s (`f32_bits`)
        smax = np.int32(0)
        smin = np.int32(0)
        uxmax = np.int32(0)
        uxmin = np.int32(0)
        uymax = np.int32(0)
        uymin = np.int32(0)
        r2max = np.int32(0)
        cnt = 0
        k = 0
        while k < runs[i, 0]:   # the runs of i (`leafpass.leaf_runs`), padded and merged (`vector_span`)
            j0, nj, k = vector_span(runs, i, k, n)
            r_om = zero
            r_sxx = zero
            r_sxy = zero
            r_syy = zero
            r_gs0 = zero
            r_gs1 = zero
            r_gx0 = zero
            r_gx1 = zero
            r_gy0 = zero
            r_gy1 = zero
            for jj in range(nj):
                j = j0 + jj
                dx = (x[j] - xi) + (lo[0, j] - lxi)
                dy = (y[j] - yi) + (lo[1, j] - lyi)
                r2 = dx * dx + dy * dy
                sh = hi + h[j]
                w = pair_kernel32(math.sqrt(r2), sh, wendland)
                inside = r2 < sh * sh
                wdx = w * dx
                wdy = w * dy
                r_om = sum_add(r_om, w)
                r_sxx = sum_fma(wdx, dx, r_sxx)
                r_sxy = sum_fma(wdx, dy, r_sxy)
                r_syy = sum_fma(wdy, dy, r_syy)
                ds = sigma[j] - si
                dux = vx[j] - vxi
                duy = vy[j] - vyi
                r_gs0 = sum_fma(wdx, ds, r_gs0)
                r_gs1 = sum_fma(wdy, ds, r_gs1)
                r_gx0 = sum_fma(wdx, dux, r_gx0)
                r_gx1 = sum_fma(wdy, dux, r_gx1)
                r_gy0 = sum_fma(wdx, duy, r_gy0)
                r_gy1 = sum_fma(wdy, duy, r_gy1)
                smax = max(smax, f32_bits(max(ds, zero) if inside else zero))
                smin = max(smin, f32_bits(max(-ds, zero) if inside else zero))
                uxmax = max(uxmax, f32_bits(max(dux, zero) if inside else zero))
                uxmin = max(uxmin, f32_bits(max(-dux, zero) if inside else zero))
                uymax = max(uymax, f32_bits(max(duy, zero) if inside else zero))
                uymin = max(uymin, f32_bits(max(-duy, zero) if inside else zero))
                r2max = max(r2max, f32_bits(r2 if inside else zero))
                cnt += 1 if inside else 0
            om += r_om
            sxx += r_sxx
            sxy += r_sxy
            syy += r_syy
            gs0 += r_gs0
            gs1 += r_gs1
            gx0 += r_gx0
            gx1 += r_gx1
            gy0 += r_gy0
            gy1 += r_gy1
        finish_gradient_row(i, om, sxx, sxy, syy, gs0, gs1, gx0, gx1, gy0, gy1,
                            np.float64(bits_f32(smax)), -np.float64(bits_f32(smin)),
                            np.float64(bits_f32(uxmax)), -np.float64(bits_f32(uxmin)),
                            np.float64(bits_f32(uymax)), -np.float64(bits_f32(uymin)),
                            np.float64(bits_f32(r2max)), cnt, beta, omega, binv, grad, alpha, div, n_nb)
    return omega, binv, grad, alpha, div, n_nb


def mfm_force32(x, y, lo, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot, want_shear,
                active=None, out=None, wendland=None, exact=None, central=None, stress_w=None, edge_central=None,
                read=None):
    """`passes.mfm_force` on float32 operands x, y, lo, vx, vy, sigma, h (as in `mfm_gradient32`);
    m, cs, binv, grad, alpha, tau and stress_w are the float64 arrays, read per particle into
    the float32 scratch. out = (ax, ay, vsig, scratch): float64 arrays of n and a float32
    (N_SCRATCH32, n) scratch. read (uint8 per leaf, `sph.single.read_leaves`): the leaves the
    rows' sums read, where the scratch is filled (None: every leaf)."""
    n = x.size
    if out is None:
        out = (np.zeros(n), np.zeros(n), np.zeros(n), np.empty((N_SCRATCH32, n), dtype=np.float32))
    return _mfm_force32(x, y, lo, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot, want_shear,
                        every_row(active, n), out, wendland, exact, central, stress_w, edge_central, every_leaf(read, n))


@njit(parallel=True, cache=True)
def _mfm_force32(x, y, lo, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, runs, overshoot, want_shear, active, out,
                 wendland, exact, central, stress_w, edge_central, read):
    """The compiled work of `mfm_force32`, every argument given; the rows not evaluated get vsig 0.
    IEEE arithmetic but for the running sums."""
    t = np.float32
    zero, one, tiny = t(0.0), t(1.0), t(TINY32)
    ov = t(overshoot)
    n = x.size
    ax, ay, vsig, scr = out
    lg = scr[:N_GRAD]
    tx = scr[N_GRAD]
    txy = scr[N_GRAD + 1]
    ty = scr[N_GRAD + 2]
    hc2 = scr[N_GRAD + 3]
    b0 = scr[N_GRAD + 4]
    b1 = scr[N_GRAD + 5]
    b2 = scr[N_GRAD + 6]
    sw = scr[N_GRAD + 7]
    # per particle (in float64, then rounded to float32 once, so that both rows of a pair use
    # the same numbers): half the limited gradients, minus half the stress, half c_s^2, B_i and
    # the weight of the viscous flux
    for leaf in prange(read.size):
        if read[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            for k in range(N_GRAD):
                lg[k, i] = t(0.5 * (alpha[k // 2, i] * grad[k, i]))
            tx[i] = t(-0.5 * tau[i, 0]) if want_shear else zero
            txy[i] = t(-0.5 * tau[i, 1]) if want_shear else zero
            ty[i] = t(-0.5 * tau[i, 2]) if want_shear else zero
            hc2[i] = t(0.5 * (cs[i] * cs[i]))
            b0[i] = t(binv[0, i])
            b1[i] = t(binv[1, i])
            b2[i] = t(binv[2, i])
            sw[i] = one
            if stress_w is not None:
                sw[i] = t(stress_w[i])
    for i in prange(n):
        if active[i] == 0:
            vsig[i] = 0.0
            continue
        xi = x[i]
        yi = y[i]
        lxi = lo[0, i]
        lyi = lo[1, i]
        hi = h[i]
        si = sigma[i]
        vxi = vx[i]
        vyi = vy[i]
        hc2i = hc2[i]
        bi0 = b0[i]
        bi1 = b1[i]
        bi2 = b2[i]
        gi0 = lg[0, i]
        gi1 = lg[1, i]
        gi2 = lg[2, i]
        gi3 = lg[3, i]
        gi4 = lg[4, i]
        gi5 = lg[5, i]
        ti0 = tx[i]
        ti1 = txy[i]
        ti2 = ty[i]
        swi = sw[i]
        fxn = 0.0   # minus the force (float64): the sum of the runs' float32 sums
        fyn = 0.0
        vmax = np.int32(0)   # the bits of a maximum of non-negative float32s (`f32_bits`)
        k = 0
        while k < runs[i, 0]:   # the runs of i (`leafpass.leaf_runs`), padded and merged (`vector_span`)
            j0, nj, k = vector_span(runs, i, k, n)
            r_fx = zero
            r_fy = zero
            for jj in range(nj):
                j = j0 + jj
                dx = (x[j] - xi) + (lo[0, j] - lxi)
                dy = (y[j] - yi) + (lo[1, j] - lyi)
                r2 = fmadd(dx, dx, dy * dy)
                r = math.sqrt(r2)
                sh = hi + h[j]
                w = pair_kernel32(r, sh, wendland)
                inside = (r2 < sh * sh) & (r2 > zero)
                # the face vector without W_ij (its direction is the normal's)
                f_x = fmadd(bi0 + b0[j], dx, (bi1 + b1[j]) * dy)
                f_y = fmadd(bi1 + b1[j], dx, (bi2 + b2[j]) * dy)
                if central is not None:   # (A . e) e = (A . d) d / r^2
                    proj = (f_x * dx + f_y * dy) / max(r2, tiny)
                    f_x = proj * dx
                    f_y = proj * dy
                wij = sw[j] * swi
                if stress_w is not None and edge_central is not None:   # a face across a zero-torque edge
                    proj = (one - wij) * (f_x * dx + f_y * dy) / max(r2, tiny)
                    f_x = wij * f_x + proj * dx
                    f_y = wij * f_y + proj * dy
                f_n = max(math.sqrt(fmadd(f_x, f_x, f_y * f_y)), tiny)
                nx = f_x / f_n
                ny = f_y / f_n
                a_x = w * f_x
                a_y = w * f_y
                # reconstruction to the midpoint (lg: half the limited gradients)
                sj = sigma[j]
                s_floor = t(0.5) * min(si, sj)
                s_lo = min(si, sj)
                s_hi = max(si, sj)
                s_d = ov * (s_hi - s_lo)
                s_l = max(clamp(si + fmadd(gi0, dx, gi1 * dy), s_lo - s_d, s_hi + s_d), s_floor)
                s_r = max(clamp(sj - fmadd(lg[0, j], dx, lg[1, j] * dy), s_lo - s_d, s_hi + s_d), s_floor)
                # the velocity jump v_R - v_L relative to v_i (module docstring)
                dvx = vx[j] - vxi
                dvy = vy[j] - vyi
                ex = ov * abs(dvx)
                ey = ov * abs(dvy)
                lox = min(dvx, zero) - ex
                hix = max(dvx, zero) + ex
                loy = min(dvy, zero) - ey
                hiy = max(dvy, zero) + ey
                jx = dvx - (clamp(fmadd(gi2, dx, gi3 * dy), lox, hix) + clamp(fmadd(lg[2, j], dx, lg[3, j] * dy), lox, hix))
                jy = dvy - (clamp(fmadd(gi4, dx, gi5 * dy), loy, hiy) + clamp(fmadd(lg[4, j], dx, lg[5, j] * dy), loy, hiy))
                du = fmadd(jx, nx, jy * ny)
                c2 = hc2i + hc2[j]   # (c_i^2 + c_j^2) / 2
                c_f = math.sqrt(c2)
                if exact is None:
                    s_star = hllc_jump(s_l + s_r, du, c_f)
                else:
                    s_star = t(isothermal_star(np.float64(s_l), 0.0, np.float64(s_r), np.float64(du),
                                               np.float64(c_f))[0]) if inside else zero
                p_star = c2 * s_star
                r_fx = sum_fma(p_star, a_x, r_fx)
                r_fy = sum_fma(p_star, a_y, r_fy)
                if want_shear:
                    t0 = ti0 + tx[j]   # -tau_ij
                    t1 = ti1 + txy[j]
                    t2 = ti2 + ty[j]
                    if stress_w is not None:   # no viscous flux to or from a particle of weight 0
                        t0 *= wij
                        t1 *= wij
                        t2 *= wij
                    r_fx = sum_fma(t1, a_y, sum_fma(t0, a_x, r_fx))
                    r_fy = sum_fma(t2, a_y, sum_fma(t1, a_x, r_fy))
                approach = fmadd(-dvx, dx, -dvy * dy) / max(r, tiny)   # -(v_j - v_i) . d / r
                vmax = max(vmax, f32_bits(c_f + max(approach, zero) if inside else zero))
            fxn += r_fx
            fyn += r_fy
        ax[i] = -fxn / m[i]
        ay[i] = -fyn / m[i]
        vsig[i] = np.float64(bits_f32(vmax))
    return ax, ay, vsig
