"""The production SPH passes: leaf-buffered, branch-free, vectorised pair sums (gather form).

Same equations as `reference.py` (docs/physics.md; the docstrings of `reference.gradient_pass`,
`reference.force_pass` and `reference.density_sum` state them), evaluated without a neighbour list:

  - the particles are sorted along the Hilbert curve (`neighbours.hilbert_order`) and grouped
    into tree leaves of LEAF consecutive particles (`build_tree`); one tree walk per leaf gives the leaves
    that can hold a neighbour of any of its particles (box distance < hmax_L + hmax_K);
  - each particle is tested once against each candidate leaf K of its leaf (box distance
    < h_i + hmax_K) by `leaf_masks`, which keeps the answers as one byte per particle and
    candidate leaf; the passes that use the same h share them (`leaf_neighbours`), so the
    gradient and force passes test nothing (7 % of a reference-disc step, bitwise the same sums);
  - every particle i sums over the particles of its flagged leaves, where flagged leaves that
    follow each other in memory form one contiguous run, with a branch-free M4 kernel,
        w(q) = 1/4 (2 - q)_+^3 - (1 - q)_+^3,   dw/dq = 3 (1 - q)_+^2 - 3/4 (2 - q)_+^2,
    which is exactly zero for q >= 2: pairs outside the support (and i itself, where r = 0
    makes grad W = 0) add nothing, so no distance test or list is needed and the loop
    vectorises (SIMD over the run, contiguous loads);
  - the neighbour set is therefore {j : r_ij < h_i + h_j} with the h used in the kernel
    (the list-based passes truncate the kernel at the support of the h the list was built
    with, which differs when summation density updates h).

Determinism: row i is written by one thread only and its sums run over the buffer in a fixed
order, so the result does not depend on the number of threads; the sums are vectorised
(`fastmath` reassociation only: no approximate divides or square roots, NaN/inf kept), so
they differ from the scalar `reference.py` sums in the last bits but are bitwise reproducible with
the same compiled code (restarts reproduce uninterrupted runs exactly).
"""
import math

import numpy as np
from numba import config, get_thread_id, njit, prange

from ..workspace import Workspace
from .kernels import SIGMA_2D
from .neighbours import LEAF, MAX_DEPTH, _leaf_candidates, build_tree, tree_size

FM = {"reassoc", "contract", "nsz"}   # vectorised reductions; no approximate maths
CHUNK = 4                               # leaves per parallel work item
SLACK = 0.05                            # h growth per evaluation covered by one candidate walk
KEEP = 128                              # candidate leaves per leaf kept from the counting walk
TINY = 1e-12                            # r floor [h_i + h_j]: grad W = dW/dr (r_i - r_j)/r is 0 at r = 0


@njit(parallel=True, cache=True)
def _candidates(x, y, h, slack, leaves, box_buf, walk_buf, cstart, keep, cleaf_buf, scratch, stacks):
    """The work of `leaf_candidates` in the buffers given (box_buf, walk_buf: >= 2 p2 rows; cstart:
    n_leaf + 1; keep: (n_leaf, KEEP); scratch: (threads, p2) and stacks: (threads, MAX_DEPTH),
    one row per thread). Returns (full, box, p2): cleaf is full[:cstart[n_leaf]], where full is
    cleaf_buf if it is large enough, else a new array with 25 % headroom."""
    n = x.size
    box, p2 = build_tree(x, y, h, box_buf)
    walk = box
    if slack > 0.0:
        walk = walk_buf[:box.shape[0]]
        for k in range(box.shape[0]):
            for f in range(4):
                walk[k, f] = box[k, f]
            walk[k, 4] = box[k, 4] * (1.0 + slack)
    n_leaf = tree_size(n)[0]
    n_chunk = (n_leaf + 63) // 64
    cstart[:] = 0
    # one walk per leaf, in ascending leaf order (runs in memory, no sort); the candidates are kept
    # from the counting walk when there are at most KEEP of them, else the leaf is walked again
    for chunk in prange(n_chunk):
        t = get_thread_id()
        buf = scratch[t]
        stack = stacks[t]
        for leaf in range(chunk * 64, min(n_leaf, (chunk + 1) * 64)):
            if leaves is not None and leaves[leaf] == 0:
                continue   # cstart[leaf + 1] stays 0: no candidates
            c = _leaf_candidates(leaf, walk, p2, buf, stack, True)
            cstart[leaf + 1] = c
            if c <= KEEP:
                keep[leaf, :c] = buf[:c]
    for leaf in range(n_leaf):
        cstart[leaf + 1] += cstart[leaf]
    full = cleaf_buf
    if cleaf_buf.size < cstart[n_leaf]:
        full = np.empty(cstart[n_leaf] + cstart[n_leaf] // 4, dtype=np.int64)
    cleaf = full[:cstart[n_leaf]]
    for chunk in prange(n_chunk):
        t = get_thread_id()
        buf = scratch[t]
        stack = stacks[t]
        for leaf in range(chunk * 64, min(n_leaf, (chunk + 1) * 64)):
            c = cstart[leaf + 1] - cstart[leaf]
            if c > KEEP:
                _leaf_candidates(leaf, walk, p2, buf, stack, True)
                cleaf[cstart[leaf]:cstart[leaf] + c] = buf[:c]
            else:
                cleaf[cstart[leaf]:cstart[leaf] + c] = keep[leaf, :c]
    return full, box, p2


def leaf_candidates(x, y, h, slack=0.0, leaves=None, ws=None):
    """Candidate leaves of every leaf as CSR (cstart[n_leaf + 1], cleaf), the node boxes of the
    tree (`build_tree`, with h) and the number of leaves at the bottom level p2.

    With slack > 0 the walk uses (1 + slack) h, so the same candidates serve any h' <= (1 + slack) h
    (`reuse_candidates`); the per-particle test in the passes uses the exact boxes, so the pairs
    and the order of the sums are the same as with an exact walk. With `leaves` (uint8 per leaf)
    only the leaves with leaves[L] != 0 are walked (the others get no candidates): their lists
    are those of the full walk (individual timesteps, `walked_leaves`). With a `Workspace` ws
    the arrays are its buffers (valid until the next call with the same ws), else new ones."""
    if ws is None:
        ws = Workspace()
    n_leaf, p2 = tree_size(x.size)
    threads = config.NUMBA_NUM_THREADS
    cleaf_buf = ws.buffer("cand_cleaf")
    if cleaf_buf is None:
        cleaf_buf = ws.array("cand_cleaf", 40 * n_leaf, dtype=np.int64, headroom=0.25)
    cstart = ws.array("cand_cstart", n_leaf + 1, dtype=np.int64)
    full, box, p2 = _candidates(x, y, h, slack, leaves, ws.array("cand_box", 2 * p2, (5,)),
                                 ws.array("cand_walk", 2 * p2, (5,)) if slack > 0.0 else ws.array("cand_walk", 1, (5,)),
                                 cstart, ws.array("cand_keep", n_leaf, (KEEP,), dtype=np.int64), cleaf_buf,
                                 ws.array("cand_scratch", threads, (p2,), dtype=np.int64),
                                 ws.array("cand_stack", threads, (MAX_DEPTH,), dtype=np.int64))
    if not np.may_share_memory(full, cleaf_buf):
        ws.adopt("cand_cleaf", full)   # outgrown: the kernel made a larger one
    return cstart, full[:cstart[n_leaf]], box, p2


@njit(cache=True)
def zeroed_mask(out, n):
    """A uint8 array of n zeros: out (n) cleared, or a new one if out is None."""
    if out is None:
        return np.zeros(n, dtype=np.uint8)
    out[:] = 0
    return out


@njit(cache=True)
def leaf_holds_active(active, leaf, leaf_size):
    """Does leaf `leaf` (particles leaf_size leaf ... leaf_size (leaf + 1) - 1) hold an active particle?"""
    for i in range(leaf * leaf_size, min(active.size, (leaf + 1) * leaf_size)):
        if active[i]:
            return True
    return False


@njit(cache=True)
def walked_leaves(active, cstart, cleaf, leaf_size, out=None):
    """uint8 per leaf: the leaves that are candidates of a leaf holding an active particle (from
    a walk of those leaves, `leaf_candidates(..., leaves=)`): every particle that an active
    particle's sums can reach lies in one of them, so a second walk of these leaves gives the
    candidates of every row the passes evaluate for the active particles. out: a uint8 buffer
    (n_leaf) to use instead of a new array."""
    n_leaf = cstart.size - 1
    out = zeroed_mask(out, n_leaf)
    for leaf in range(n_leaf):
        if leaf_holds_active(active, leaf, leaf_size):
            for c in range(cstart[leaf], cstart[leaf + 1]):
                out[cleaf[c]] = 1
    return out


@njit(cache=True)
def active_leaves(active, leaf_size, out=None):
    """uint8 per leaf: does the leaf hold an active particle? (into out, n_leaf, if given)"""
    n_leaf = max(1, (active.size + leaf_size - 1) // leaf_size)
    if out is None:
        out = np.empty(n_leaf, dtype=np.uint8)
    for leaf in range(n_leaf):
        out[leaf] = 1 if leaf_holds_active(active, leaf, leaf_size) else 0
    return out


@njit(cache=True)
def _within_slack(h_old, h_new, slack):
    """Is h_new <= (1 + slack) h_old everywhere (as np.all of the same comparison)?"""
    grow = 1.0 + slack
    for i in range(h_old.size):
        if not h_new[i] <= grow * h_old[i]:
            return False
    return True


def reuse_candidates(cand, x, y, h_old, h_new, slack, ws=None):
    """Candidates for h_new from those built for h_old with `slack` (one tree walk per step with
    summation density): valid when h_new <= (1 + slack) h_old everywhere, else a new walk.
    ws: the Workspace of `leaf_candidates` (the boxes go into its buffer)."""
    if _within_slack(h_old, h_new, slack):
        box, p2 = build_tree(x, y, h_new, None if ws is None else ws.array("cand_box", cand[2].shape[0], (5,)))
        return cand[0], cand[1], box, p2
    return leaf_candidates(x, y, h_new, ws=ws)


@njit(cache=True)
def max_candidates(cstart):
    """The largest number of candidate leaves of one leaf (at least 1)."""
    max_c = 1
    for leaf in range(cstart.size - 1):
        max_c = max(max_c, cstart[leaf + 1] - cstart[leaf])
    return max_c


@njit(parallel=True, cache=True)
def leaf_masks(x, y, h, cstart, cleaf, box, p2, flags, scratch, active=None):
    """Which candidate leaves each particle reaches: flags[LEAF cstart[L] + (i - LEAF L) n_L + k]
    = 1 when candidate k of i's leaf L (n_L candidates), leaf K = cleaf[cstart[L] + k], lies within
    h_i + hmax_K of particle i (box distance, exact boxes and h), else 0. The test is made
    once per particle and candidate leaf (vectorised over the leaf's candidates, whose boxes are
    copied together first) and shared by the passes that use the same h (`leaf_neighbours`);
    rows with active[i] == 0 are 0. Size: LEAF bytes per candidate entry. Written into flags
    (uint8, LEAF cstart[n_leaf]), with the per-thread box scratch (numba.config.NUMBA_NUM_THREADS,
    5, >= `max_candidates`): the thread count is read by the caller, at run time (inside
    compiled and cached code it would be the one of the compilation)."""
    n = x.size
    n_leaf = cstart.size - 1
    if active is not None:
        flags[:] = 0
    n_chunk = (n_leaf + 63) // 64
    for chunk in prange(n_chunk):
        cbox = scratch[get_thread_id()]   # the candidates' boxes, one row per box field
        for leaf in range(chunk * 64, min(n_leaf, (chunk + 1) * 64)):
            c0 = cstart[leaf]
            n_c = cstart[leaf + 1] - c0
            for k in range(n_c):
                node = p2 + cleaf[c0 + k]
                for f in range(5):
                    cbox[f, k] = box[node, f]
            for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                if active is not None and active[i] == 0:
                    continue
                xi = x[i]
                yi = y[i]
                hi = h[i]
                row = LEAF * c0 + (i - leaf * LEAF) * n_c
                for k in range(n_c):
                    dx = max(cbox[0, k] - xi, 0.0, xi - cbox[1, k])
                    dy = max(cbox[2, k] - yi, 0.0, yi - cbox[3, k])
                    r = hi + cbox[4, k]
                    flags[row + k] = 1 if dx * dx + dy * dy < r * r else 0
    return flags


def leaf_neighbours(x, y, h, cand, active=None, ws=None):
    """(cstart, cleaf, flags): the arguments of the passes for smoothing lengths h, from the
    candidates `cand` = (cstart, cleaf, box, p2) of `leaf_candidates` built for these h (or
    `reuse_candidates`); active: only those rows (uint8), as in the passes. With a Workspace
    ws the flags are its buffer (valid until its next `leaf_neighbours`)."""
    cstart, cleaf, box, p2 = cand
    rows = () if active is None else (active,)
    if ws is None:
        ws = Workspace()
    threads = config.NUMBA_NUM_THREADS
    width = max(max_candidates(cstart), ws.capacity("flags_box") // (5 * threads))
    flags = ws.array("flags", LEAF * int(cstart[-1]), dtype=np.uint8)
    scratch = ws.array("flags_box", threads * 5 * width).reshape(threads, 5, width)
    return cstart, cleaf, leaf_masks(x, y, h, cstart, cleaf, box, p2, flags, scratch, *rows)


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
