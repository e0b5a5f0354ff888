"""The leaf structure of the production SPH passes (`passes.py`): which leaves, and which
particles of them, a particle's sums visit. No neighbour list is built:

  - the particles are sorted along the Hilbert curve (`neighbours.hilbert_order`) and grouped
    into tree leaves of LEAF consecutive particles (`build_tree`); one tree walk per leaf gives the leaves
    that can hold a neighbour of any of its particles (box distance < hmax_L + hmax_K),
    `leaf_candidates`;
  - each particle is tested once against each candidate leaf K of its leaf by `leaf_masks`,
    which keeps the answers as one byte per particle and candidate leaf: against each half of K
    (HALF particles, box distance < h_i + hmax of the half; bit s for half s), or against K
    whole (both bits); the passes that use the same h share them (`leaf_neighbours`), so the
    gradient and force passes test nothing. The halves cut the pairs of those two passes by a
    fifth (212.8 -> 167.1 per particle on the reference disc) for one more run per particle;
    the density pass, whose wider vector loop prefers long runs, takes whole leaves;
  - `leaf_runs` turns each particle's flags into its runs: the particle ranges [s0, s1) of
    flagged leaves (halves) that follow each other in memory, which the pair passes loop over
    (a contiguous, vectorised loop per run) without walking the flags again;
  - individual timesteps walk only the leaves near active particles (`active_leaves`,
    `walked_leaves`).

Determinism: row i is written by one thread only and its sums run over the buffer in a fixed
order, so the result does not depend on the number of threads; the sums are vectorised
(`fastmath` reassociation only: no approximate divides or square roots, NaN/inf kept), so
they differ from the scalar `reference.py` sums in the last bits but are bitwise reproducible with
the same compiled code (restarts reproduce uninterrupted runs exactly).
"""
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import config, get_thread_id, njit, prange, types
from numba.extending import intrinsic

from ..workspace import Workspace
from .neighbours import (BOTH_HALVES, CHUNK, HALF, LEAF, MAX_DEPTH, _leaf_candidates, build_tree, fill_levels, span_box,
                         tree_size)

FM = {"reassoc", "contract", "nsz"}   # vectorised reductions; no approximate maths
SLACK = 0.05                            # h growth per evaluation covered by one candidate walk
KEEP = 128                              # candidate leaves per leaf kept from the counting walk
RUN_WIDTH = 32                          # int32 per row of the run table (`leaf_runs`): a power of 2
RUN_MASK = RUN_WIDTH - 1
MAX_RUNS = (RUN_WIDTH - 2) // 2         # runs kept per row: the count, (s0, s1) per run, one spare
WORD_CANDIDATES = 31                    # candidates whose 2 half-leaf bits fit one int64 (bit 63 kept clear)
TINY = 1e-12                            # r floor [h_i + h_j]: grad W = dW/dr (r_i - r_j)/r is 0 at r = 0


@intrinsic
def f64_bits(typingctx, x):
    """The IEEE bits of a float64 as an int64 (a bitcast, no conversion). For x >= 0 (and +inf,
    NaN with the sign bit clear) the order of the bits is the order of the numbers, so the
    maximum of non-negative floats can be taken as an integer maximum, `bits_f64(max_k
    f64_bits(x_k))`, exactly. Why: LLVM vectorises integer max reductions but not float ones
    (numba 0.68: not even with fastmath), and one float max reduction keeps a whole pair loop
    scalar (the MFM passes). A NaN with its sign bit set (the x86 default NaN) orders below
    every non-negative float and drops out of such a maximum (the passes' sums still carry it
    to their outputs); -0.0 orders below +0.0."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def trailing_zeros(typingctx, k):
    """The number of trailing zero bits of a nonzero int64 k (LLVM cttz: one instruction)."""
    def codegen(context, builder, signature, args):
        return builder.cttz(args[0], ir.Constant(ir.IntType(1), 1))
    return types.int64(types.int64), codegen


@intrinsic
def popcount(typingctx, k):
    """The number of set bits of an int64 k (LLVM ctpop)."""
    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])
    return types.int64(types.int64), codegen


@intrinsic
def bits_f64(typingctx, k):
    """The float64 whose IEEE bits are the int64 k (the inverse of `f64_bits`)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


def every_row(active, n, ws=None, name="every_row"):
    """The `active` mask a compiled pass gets: active (uint8), or for an evaluation of every row
    a mask of n ones (the workspace's buffer `name`, else a new array).

    Why: numba compiles a function once for each combination of its argument types, an omitted
    argument and None being types of their own, and the pair passes and `leaf_masks` take
    several seconds each to compile (their parallel loops). Their public wrappers therefore hand
    the compiled work every argument, None or not, and always a mask: the evaluations of every
    row and of a few, the tests and the benchmarks all run one specialisation per option set
    (the suite's compile time, every first run's too). Cost: one byte read per row."""
    if active is not None:
        return active
    every = np.empty(n, dtype=np.uint8) if ws is None else ws.array(name, n, dtype=np.uint8)
    every[:] = 1
    return every


def every_leaf(leaves, n, ws=None, name="every_leaf"):
    """The leaf mask a compiled per-particle kernel gets (`every_row` for the LEAF-particle leaves
    of n particles): leaves (uint8 per leaf), or every leaf marked. A partial evaluation's
    per-particle work (the pair operands, the equation of state, the stress) is done only for
    the leaves its pair sums read (`single.read_leaves`)."""
    return every_row(leaves, (n + LEAF - 1) // LEAF, ws, name)


@njit(parallel=True, cache=True)
def _candidates(x, y, h, slack, leaves, built, box_buf, walk_buf, cstart, keep, cleaf_buf, scratch, stacks):
    """The work of `leaf_candidates` in the buffers given (box_buf, walk_buf: >= 2 p2 rows; cstart:
    n_leaf + 1; keep: (n_leaf, KEEP); scratch: (threads, p2) and stacks: (threads, MAX_DEPTH),
    one row per thread). built: box_buf (and walk_buf, with slack) already hold the tree of these
    x, y, h and slack (a second walk with the same h). Returns (full, box, p2): cleaf is
    full[:cstart[n_leaf]], where full is cleaf_buf if it is large enough, else a new array with
    25 % headroom."""
    n = x.size
    if built:
        p2 = tree_size(n)[1]
        box = box_buf[:2 * p2]
    else:
        box, p2 = build_tree(x, y, h, box_buf)
    walk = box
    if slack > 0.0:
        walk = walk_buf[:box.shape[0]]
        if not built:
            for k in prange(box.shape[0]):
                for f in range(4):
                    walk[k, f] = box[k, f]
                walk[k, 4] = box[k, 4] * (1.0 + slack)
    n_leaf = tree_size(n)[0]
    n_chunk = (n_leaf + CHUNK - 1) // CHUNK
    cstart[:] = 0
    # one walk per leaf, in ascending leaf order (runs in memory, no sort); the candidates are kept
    # from the counting walk when there are at most KEEP of them, else the leaf is walked again
    for chunk in prange(n_chunk):
        t = get_thread_id()
        buf = scratch[t]
        stack = stacks[t]
        for leaf in range(chunk * CHUNK, min(n_leaf, (chunk + 1) * CHUNK)):
            if leaves[leaf] == 0:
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
        for leaf in range(chunk * CHUNK, min(n_leaf, (chunk + 1) * CHUNK)):
            c = cstart[leaf + 1] - cstart[leaf]
            if c > KEEP:
                _leaf_candidates(leaf, walk, p2, buf, stack, True)
                cleaf[cstart[leaf]:cstart[leaf] + c] = buf[:c]
            else:
                cleaf[cstart[leaf]:cstart[leaf] + c] = keep[leaf, :c]
    return full, box, p2


def leaf_candidates(x, y, h, slack=0.0, leaves=None, ws=None, built=False):
    """Candidate leaves of every leaf as CSR (cstart[n_leaf + 1], cleaf), the node boxes of the
    tree (`build_tree`, with h) and the number of leaves at the bottom level p2.

    With slack > 0 the walk uses (1 + slack) h, so the same candidates serve any h' <= (1 + slack) h
    (`reuse_candidates`); the per-particle test in the passes uses the exact boxes, so the pairs
    and the order of the sums are the same as with an exact walk. With `leaves` (uint8 per leaf)
    only the leaves with leaves[L] != 0 are walked (the others get no candidates): their lists
    are those of the full walk (individual timesteps, `walked_leaves`). With a `Workspace` ws
    the arrays are its buffers (valid until the next call with the same ws), else new ones;
    built: ws holds the tree of its last call, made with the same x, y, h and slack (a second
    walk of other leaves: the tree is not built again; a `NullWorkspace` builds it)."""
    if ws is None:
        ws = Workspace()
    n_leaf, p2 = tree_size(x.size)
    threads = config.NUMBA_NUM_THREADS
    cleaf_buf = ws.buffer("cand_cleaf")
    if cleaf_buf is None:
        cleaf_buf = ws.array("cand_cleaf", 40 * n_leaf, dtype=np.int64, headroom=0.25)
    cstart = ws.array("cand_cstart", n_leaf + 1, dtype=np.int64)
    built = built and ws.buffer("cand_box") is not None   # a workspace that keeps nothing: build it again
    full, box, p2 = _candidates(x, y, h, slack, every_row(leaves, n_leaf, ws, "cand_every"), bool(built),
                                 ws.array("cand_box", 2 * p2, (5,)),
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


@njit(parallel=True, cache=True)
def refresh_tree(x, y, h_old, h_new, box, p2):
    """The tree boxes `build_tree` gives for h_new, in place in box, the tree of the same x, y
    and h_old: the boxes of the leaves where some h changed, then every level above
    (`neighbours.fill_levels`, as `build_tree`), so the result is bitwise `build_tree(x, y,
    h_new)`. Cost: a comparison per particle and the changed leaves' boxes (an evaluation of a
    few rows changes a few)."""
    n = x.size
    for leaf in prange(p2):
        j0 = leaf * LEAF
        j1 = min(n, j0 + LEAF)
        changed = False
        for j in range(j0, j1):
            changed |= h_old[j] != h_new[j]
        if changed:
            span_box(x, y, h_new, j0, j1, box, p2 + leaf)
    return fill_levels(box, p2)


def reuse_candidates(cand, x, y, h_old, h_new, slack, ws=None):
    """Candidates for h_new from those built for h_old with `slack` (one tree walk per step with
    summation density): valid when h_new <= (1 + slack) h_old everywhere, else a new walk.
    The tree's boxes (cand[2], those of h_old) are brought to h_new in place (`refresh_tree`).
    ws: the Workspace of `leaf_candidates` (a new walk's arrays go into its buffers)."""
    if _within_slack(h_old, h_new, slack):
        return cand[0], cand[1], refresh_tree(x, y, h_old, h_new, cand[2], cand[3]), cand[3]
    return leaf_candidates(x, y, h_new, ws=ws)


@njit(cache=True)
def max_candidates(cstart):
    """The largest number of candidate leaves of one leaf (at least 1)."""
    max_c = 1
    for leaf in range(cstart.size - 1):
        max_c = max(max_c, cstart[leaf + 1] - cstart[leaf])
    return max_c


@njit(inline="always", cache=True)
def flagged_span(other, flag, n):
    """The particles [s0, s1) of candidate leaf `other` that a nonzero flag of `leaf_masks` gives
    (bit s: half s; both bits: the whole leaf): the spans of `_folded_runs` (`row_runs` writes
    the same arithmetic without branches)."""
    s0 = other * LEAF + (0 if flag & 1 else HALF)
    s1 = min(n, other * LEAF + (LEAF if flag & 2 else HALF))
    return s0, s1


@njit(inline="always", cache=True)
def run_span(runs, i, k):
    """Run k of row i of a run table (`leaf_runs`) as (j0, nj): its first particle and its
    length, both provably >= 0, so that the passes' loop over j0 ... j0 + nj - 1 makes contiguous
    SIMD loads, not gathers."""
    j0 = max(runs[i, 1 + 2 * k], 0)
    return j0, max(runs[i, 2 + 2 * k] - j0, 0)


@njit(cache=True)
def _folded_runs(flags, cands, out, n):
    """The runs of one row (flags and candidate leaves of its leaf) into out, with the spans
    beyond MAX_RUNS runs folded into the last run (`leaf_runs`; candidates ascend)."""
    count = 0
    end = -1
    for k in range(flags.size):
        f = np.int64(flags[k])
        if f == 0:
            continue
        s0, s1 = flagged_span(cands[k], f, n)
        if s0 != end and count < MAX_RUNS:
            out[1 + 2 * count] = s0
            count += 1
        end = s1   # a continued run, a new one, or (beyond MAX_RUNS) the last one extended
        out[2 * count] = end
    out[0] = count


@njit(inline="always", cache=True)
def _row_runs_walk(fl, cands, out, n):
    """`row_runs` for any number of candidates: a walk over them without branches (the slots are
    written modulo RUN_WIDTH, and a row that overflows is rebuilt by `_folded_runs`); the spans
    as in `flagged_span`, with the last leaf's end clipped to n once."""
    count = 0
    end = -1   # end of the current run
    for k in range(fl.size):
        f = np.int64(fl[k])
        s0 = cands[k] * LEAF + (1 - (f & 1)) * HALF
        s1 = cands[k] * LEAF + HALF + (f >> 1) * HALF
        on = f != 0
        out[(1 + 2 * count) & RUN_MASK] = s0   # kept only if a run starts here
        count += 1 if on & (s0 != end) else 0
        end = s1 if on else end
        out[(2 * count) & RUN_MASK] = end   # count 0: slot 0, overwritten by the count below
    if count > MAX_RUNS:
        _folded_runs(fl, cands, out, n)
    else:
        out[2 * count] = min(end, n)
        out[0] = count


@njit(inline="always", cache=True)
def row_runs(fl, cands, out, n):
    """The runs of one row into out (a row of the run table, `leaf_runs`) from its flags fl and
    its leaf's candidate leaves. A row of at most WORD_CANDIDATES candidates is built from bit
    masks over its half leaves (units u = 2 k + s; a whole-leaf flag sets both bits):
        F: unit u flagged,  A: unit u follows unit u - 1 in memory (s = 1 always; s = 0 when
        candidate k is the leaf after candidate k - 1),
        starts = F & ~((F << 1) & A),  ends = F & ~((F >> 1) & (A >> 1)),
    both built in one vectorised loop over the candidates; then one step per run (the trailing
    zeros of the masks), not one per candidate. Longer rows take the walk (`_row_runs_walk`),
    rows of more than MAX_RUNS runs are folded (`_folded_runs`): the same runs either way."""
    n_c = fl.size
    if n_c > WORD_CANDIDATES:
        _row_runs_walk(fl, cands, out, n)
        return
    flagged = np.int64(0)
    follows = np.int64(0)
    for k in range(n_c):
        prev = cands[k - 1] if k > 0 else -2
        adjacent = np.int64(1) if cands[k] == prev + 1 else np.int64(0)
        flagged |= np.int64(fl[k]) << (2 * k)
        follows |= (adjacent | np.int64(2)) << (2 * k)
    starts = flagged & ~((flagged << 1) & follows)
    ends = flagged & ~((flagged >> 1) & (follows >> 1))
    count = popcount(starts)
    if count > MAX_RUNS:
        _folded_runs(fl, cands, out, n)
        return
    out[0] = count
    r = 0
    while starts != 0:
        u = trailing_zeros(starts)
        out[1 + 2 * r] = cands[u >> 1] * LEAF + (u & 1) * HALF
        starts &= starts - 1
        r += 1
    r = 0
    while ends != 0:
        u = trailing_zeros(ends)
        out[2 + 2 * r] = min(n, cands[u >> 1] * LEAF + (u & 1) * HALF + HALF)
        ends &= ends - 1
        r += 1


@njit(parallel=True, cache=True)
def leaf_runs(cstart, cleaf, flags, runs, active=None):
    """The run table of flags (`leaf_masks` builds it with the flags; this builds it for any
    flags, e.g. those of a benchmark): each row's flagged candidate leaves (halves) that follow
    each other in memory merged into runs of particles, in candidate order,
        runs[i, 0] = r (the number of runs),  runs[i, 1 + 2 k], runs[i, 2 + 2 k] = [s0, s1) of run k.
    The pair passes loop over these ranges instead of walking the flags: the walk's
    unpredictable branches, once per row in every pass, cost a fifth of the force pass. runs:
    int32 (n, RUN_WIDTH). A row of more than MAX_RUNS runs has its further spans folded into its
    last run (which then ends where the last flagged span ends): the candidates ascend in memory
    (`leaf_candidates`), and the particles in between lie outside the support, where they add
    exactly 0 to the branch-free sums. Rows with active[i] == 0 get r = 0."""
    n = runs.shape[0]
    n_leaf = cstart.size - 1
    for leaf in prange(n_leaf):
        c0 = cstart[leaf]
        n_c = cstart[leaf + 1] - c0
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            if active is not None and active[i] == 0:
                runs[i, 0] = 0
                continue
            row = LEAF * c0 + (i - leaf * LEAF) * n_c   # flags of i (`leaf_masks`)
            row_runs(flags[row:row + n_c], cleaf[c0:c0 + n_c], runs[i], n)
    return runs


@njit(inline="always", cache=True)
def box_reached(cbox, f0, k, xi, yi, hi):
    """Does the box in rows f0 ... f0 + 4 of column k of cbox (x min, x max, y min, y max,
    h max) lie within h_i + h max of (xi, yi)? (box distance)"""
    dx = max(cbox[f0, k] - xi, 0.0, xi - cbox[f0 + 1, k])
    dy = max(cbox[f0 + 2, k] - yi, 0.0, yi - cbox[f0 + 3, k])
    r = hi + cbox[f0 + 4, k]
    return dx * dx + dy * dy < r * r


@njit(parallel=True, cache=True)
def half_boxes(x, y, h, out, leaves):
    """The boxes of the leaves' halves: out[2 L + s] = (x min, x max, y min, y max, h max) of
    particles LEAF L + HALF s ... LEAF L + HALF (s + 1) - 1 (out: (2 n_leaf, 5)), for the leaves
    L with leaves[L] != 0 (uint8 per leaf; the others are not written); an empty half (the last
    leaf's) gets an empty box, which no particle reaches (`neighbours.span_box`)."""
    n = x.size
    for b in prange(out.shape[0]):
        if leaves[b // 2] != 0:
            span_box(x, y, h, b * HALF, min(n, (b + 1) * HALF), out, b)
    return out


@njit(parallel=True, cache=True)
def leaf_masks(x, y, h, cstart, cleaf, box, p2, hbox, flags, runs, scratch, active):
    """Which candidate leaves, or halves of them, each particle reaches. For particle i of leaf L
    (n_L candidates) and its candidate k, leaf K = cleaf[cstart[L] + k], the byte
    flags[LEAF cstart[L] + (i - LEAF L) n_L + k] has bit s (s = 0, 1) set when the particles
    LEAF K + HALF s ... LEAF K + HALF (s + 1) - 1 may hold a neighbour of i:
      hbox None: both bits when K's box lies within h_i + hmax_K of i (the tree's leaf boxes
                 `box`, node p2 + K), else 0;
      hbox given: bit s when the box of half s (`half_boxes`) lies within h_i + hmax of that half.
    Box distance with exact boxes and h. The test is made once per particle and candidate
    (vectorised over the leaf's candidates, whose boxes are copied together first) and shared by
    the passes that use the same h (`leaf_neighbours`). Rows with active[i] == 0 are not
    written, flags or runs (the passes skip those rows, and so does `neighbour_rows`: an
    evaluation of a few rows costs no pass over every row's flags). Size: LEAF bytes per
    candidate entry. With each row's flags its runs (`row_runs`, the table of `leaf_runs`:
    int32 (n, RUN_WIDTH)), from the flags while they are in cache. Written into flags (uint8, LEAF cstart[n_leaf]) and runs, with the
    per-thread box scratch (numba.config.NUMBA_NUM_THREADS, 10, >= `max_candidates`): the thread
    count is read by the caller, at run time (inside compiled and cached code it would be the one
    of the compilation)."""
    n = x.size
    n_leaf = cstart.size - 1
    n_chunk = (n_leaf + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunk):
        cbox = scratch[get_thread_id()]   # the candidates' boxes, one row per box field
        for leaf in range(chunk * CHUNK, min(n_leaf, (chunk + 1) * CHUNK)):
            c0 = cstart[leaf]
            n_c = cstart[leaf + 1] - c0
            if not leaf_holds_active(active, leaf, LEAF):   # no row of this leaf: nothing written
                continue
            for k in range(n_c):
                if hbox is None:
                    node = p2 + cleaf[c0 + k]
                    for f in range(5):
                        cbox[f, k] = box[node, f]
                else:
                    b = 2 * cleaf[c0 + k]
                    for f in range(5):
                        cbox[f, k] = hbox[b, f]
                        cbox[5 + f, k] = hbox[b + 1, f]
            for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
                if active[i] == 0:
                    continue
                row = LEAF * c0 + (i - leaf * LEAF) * n_c
                xi = x[i]
                yi = y[i]
                hi = h[i]
                if hbox is None:
                    for k in range(n_c):
                        flags[row + k] = BOTH_HALVES if box_reached(cbox, 0, k, xi, yi, hi) else 0
                else:
                    for k in range(n_c):
                        flags[row + k] = ((1 if box_reached(cbox, 0, k, xi, yi, hi) else 0)
                                          | (2 if box_reached(cbox, 5, k, xi, yi, hi) else 0))
                row_runs(flags[row:row + n_c], cleaf[c0:c0 + n_c], runs[i], n)
    return flags, runs


class Neighbours(NamedTuple):
    """What `leaf_neighbours` finds for one set of smoothing lengths."""
    cstart: np.ndarray   # CSR start of each leaf's candidate leaves in cleaf (n_leaf + 1)
    cleaf: np.ndarray    # the candidate leaves (`leaf_candidates`)
    flags: np.ndarray    # per particle and candidate: which halves it reaches (`leaf_masks`)
    runs: np.ndarray     # per particle: the particle ranges its pair sums visit (`leaf_runs`)


def leaf_neighbours(x, y, h, cand, active=None, ws=None, halves=True, read=None):
    """`Neighbours` (cstart, cleaf, flags, runs) for smoothing lengths h, from the candidates
    `cand` = (cstart, cleaf, box, p2) of `leaf_candidates` built for these h (or
    `reuse_candidates`); active: only those rows (uint8), as in the passes; read (uint8 per
    leaf): the leaves among the active rows' candidates (`single.read_leaves`, None: every
    leaf), the only ones whose half boxes the flags need. halves: flags per
    half leaf (`leaf_masks`; fewer pairs in more runs, which pays in the gradient and force
    passes), else per leaf (the density pass, whose longer vector loop prefers longer runs).
    The pair passes take `runs`. With a Workspace ws the flags and runs are its buffers (valid
    until its next `leaf_neighbours`)."""
    cstart, cleaf, box, p2 = cand
    if ws is None:
        ws = Workspace()
    threads = config.NUMBA_NUM_THREADS
    width = max(max_candidates(cstart), ws.capacity("flags_box") // (10 * threads))
    flags = ws.array("flags", LEAF * int(cstart[-1]), dtype=np.uint8)
    # headroom: the most candidates of a leaf grows as the leaves spread between Hilbert sorts
    scratch = ws.array("flags_box", threads * 10 * width, headroom=0.25).reshape(threads, 10, width)
    hbox = None
    if halves:
        hbox = half_boxes(x, y, h, ws.array("half_box", 2 * (cstart.size - 1), (5,)), every_leaf(read, x.size, ws))
    runs = ws.array("runs", x.size, (RUN_WIDTH,), dtype=np.int32)
    return Neighbours(cstart, cleaf, *leaf_masks(x, y, h, cstart, cleaf, box, p2, hbox, flags, runs, scratch,
                                                 every_row(active, x.size, ws)))
