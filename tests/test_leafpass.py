"""The production (leaf-buffered, vectorised) SPH passes against the list-based reference passes.

Why: `leafpass.py` evaluates the same sums as `reference.py` without a neighbour list, with a
branch-free kernel and reassociated (vectorised) sums. With one h for the list and the kernel
the pair sets are identical, so every field must agree to rounding; and a row is written by one
thread in a fixed order, so the results must be bitwise independent of the number of threads.
"""
import numba
import numpy as np
import pytest

from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
from sphcore.sph import leafpass, passes, reference
from sphcore.sph.neighbours import HALF, LEAF, hilbert_order, morton_order, neighbour_list


def _particles(n=3000, seed=3):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(0.3, 1.0, n))
    phi = rng.uniform(0, 2 * np.pi, n)
    x, y = r * np.cos(phi), r * np.sin(phi)
    order = morton_order(x, y)
    x, y = x[order], y[order]
    m = np.full(n, 1.0 / n)
    h = 0.03 * (1 + 0.8 * rng.random(n)) * r ** 0.5     # h varying by ~2x between neighbours
    vx, vy = -y / r ** 1.5 + 0.01 * rng.standard_normal(n), x / r ** 1.5 + 0.01 * rng.standard_normal(n)
    return x, y, vx, vy, m, h


def switches(mg):
    """Shear, bulk (f = 0.5) and, if mg, Monaghan-Gingold (alpha 0.3, beta 1)."""
    return ViscositySwitches(shear=True, bulk=True, bulk_f=0.5, xsph=True, xsph_x=0.5, mg=mg, mg_alpha=0.3, mg_beta=1.0)


def _all_leaf(x, y, vx, vy, m, h, mg):
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sigma = passes.leaf_density(x, y, m, h, nb.runs)
    ds, div, vgrad, xsph, n_nb = passes.leaf_gradient(x, y, vx, vy, m, sigma, h, nb.runs, True, True)
    tau = shear_tensor(vgrad, 1e-5, sigma)
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    ax, ay, vsig = passes.leaf_force(x, y, vx, vy, m, sigma, h, cs * cs * sigma, div, tau, cs, nb.runs, switches(mg))
    return dict(sigma=sigma, ds=ds, div=div, vgrad=vgrad, xsph=xsph, n_nb=n_nb, ax=ax, ay=ay, vsig=vsig)


def _all_list(x, y, vx, vy, m, h, mg):
    start, nbr = neighbour_list(x, y, h)
    sigma = reference.density_sum(x, y, m, h, start, nbr)
    _, ds, div, vgrad, xsph, n_nb = reference.gradient_pass(x, y, vx, vy, m, sigma, h, start, nbr, True, True)
    tau = shear_tensor(vgrad, 1e-5, sigma)
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    ax, ay, vsig = reference.force_pass(x, y, vx, vy, m, sigma, h, cs * cs * sigma, div, tau, cs, start, nbr, switches(mg))
    return dict(sigma=sigma, ds=ds, div=div, vgrad=vgrad, xsph=xsph, n_nb=n_nb, ax=ax, ay=ay, vsig=vsig)


@pytest.mark.parametrize("mg", [False, True])
def test_leaf_passes_match_list_passes(mg):
    parts = _particles()
    a, b = _all_leaf(*parts, mg), _all_list(*parts, mg)
    assert np.array_equal(a["n_nb"], b["n_nb"])
    for key in ("sigma", "ds", "div", "vgrad", "xsph", "ax", "ay", "vsig"):
        scale = np.max(np.abs(b[key])) or 1.0
        assert np.max(np.abs(a[key] - b[key])) <= 1e-11 * scale, key


def test_switched_off_terms_add_nothing():
    """The production pair loops test no switch: a term that is off is added with a zero factor
    (stress, bulk) or summed and not stored (velocity gradient, XSPH). The force without shear
    and bulk equals the list pass's with the same switches, and the gradient pass's continuity
    rate and divergence do not depend on whether the gradient and XSPH are wanted."""
    x, y, vx, vy, m, h = _particles()
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sigma = passes.leaf_density(x, y, m, h, nb.runs)
    wanted = passes.leaf_gradient(x, y, vx, vy, m, sigma, h, nb.runs, True, True)
    bare = passes.leaf_gradient(x, y, vx, vy, m, sigma, h, nb.runs, False, False)
    assert np.array_equal(wanted[0], bare[0]) and np.array_equal(wanted[1], bare[1])
    assert not bare[2].any() and not bare[3].any()        # nothing stored for what is not wanted
    div = wanted[1]
    tau = shear_tensor(wanted[2], 1e-5, sigma)            # a stress that must not enter with shear off
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    off = switches(False)._replace(shear=False, bulk=False)
    ax, ay, _ = passes.leaf_force(x, y, vx, vy, m, sigma, h, cs * cs * sigma, div, tau, cs, nb.runs, off)
    start, nbr = neighbour_list(x, y, h)
    rx, ry, _ = reference.force_pass(x, y, vx, vy, m, sigma, h, cs * cs * sigma, div, tau, cs, start, nbr, off)
    on_x = passes.leaf_force(x, y, vx, vy, m, sigma, h, cs * cs * sigma, div, tau, cs, nb.runs, switches(False))[0]
    assert np.max(np.abs(on_x - ax)) > 1e-6 * np.max(np.abs(rx))   # the switches do change the force here
    for a, b in ((ax, rx), (ay, ry)):
        assert np.max(np.abs(a - b)) <= 1e-11 * np.max(np.abs(b))


def test_leaf_passes_independent_of_thread_count():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 threads")
    parts = _particles(n=5000, seed=5)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _all_leaf(*parts, False)
        numba.set_num_threads(2)
        two = _all_leaf(*parts, False)
    finally:
        numba.set_num_threads(old)
    for key in one:
        assert np.array_equal(one[key], two[key]), key


def test_hilbert_order_is_a_permutation_of_adjacent_cells():
    from sphcore.sph.neighbours import hilbert_keys
    side = 64
    gx, gy = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    x, y = gx.ravel() / (side - 1.0), gy.ravel() / (side - 1.0)
    order = hilbert_order(x, y)
    assert np.array_equal(np.sort(order), np.arange(x.size))
    assert np.unique(hilbert_keys(x, y)).size == x.size
    # consecutive particles along the curve are lattice neighbours (the Z curve jumps)
    step = np.abs(np.diff(x[order])) + np.abs(np.diff(y[order]))
    assert np.allclose(step, 1.0 / (side - 1.0))


def test_reused_candidates_give_bitwise_the_same_sums():
    x, y, vx, vy, m, h = _particles(n=4000, seed=7)
    h_new = h * (1 + 0.04 * np.random.default_rng(1).random(h.size))
    exact = leafpass.leaf_candidates(x, y, h_new)
    reused = leafpass.reuse_candidates(leafpass.leaf_candidates(x, y, h, 0.05), x, y, h, h_new, 0.05)
    assert reused[1].size > exact[1].size       # a superset of candidate leaves ...
    exact = leafpass.leaf_neighbours(x, y, h_new, exact)
    reused = leafpass.leaf_neighbours(x, y, h_new, reused)
    sigma = passes.leaf_density(x, y, m, h_new, exact.runs)
    a = passes.leaf_gradient(x, y, vx, vy, m, sigma, h_new, exact.runs, True, True)
    b = passes.leaf_gradient(x, y, vx, vy, m, sigma, h_new, reused.runs, True, True)
    for u, v in zip(a, b):                      # ... but the same pairs in the same order
        assert np.array_equal(u, v)


def test_refreshed_tree_is_the_built_one():
    """`refresh_tree` brings a tree to new h by rebuilding only the leaves whose h changed: the
    boxes are bitwise those `build_tree` gives for the new h (here h changes in a few leaves, as
    after the density pass of a partial evaluation, and in none)."""
    from sphcore.sph.neighbours import build_tree
    x, y, vx, vy, m, h = _particles(n=1000, seed=5)
    h_new = h.copy()
    h_new[[3, 40, 41, 500, 999]] = 1.5 * h.max()   # leaves 0, 2, 31 and the last, partial one: their h max
    for target in (h_new, h):
        box, p2 = build_tree(x, y, h)
        refreshed = leafpass.refresh_tree(x, y, h, target, box.copy(), p2)
        assert np.array_equal(refreshed, build_tree(x, y, target)[0])
    assert not np.array_equal(build_tree(x, y, h_new)[0], build_tree(x, y, h)[0])   # the change is seen


def _n_c(cstart, i):
    """The number of candidate leaves of particle i's leaf."""
    return cstart[i // LEAF + 1] - cstart[i // LEAF]


def _row(cstart, i):
    """Where particle i's flags start (`leafpass.leaf_masks`)."""
    leaf = i // LEAF
    return LEAF * cstart[leaf] + (i - leaf * LEAF) * _n_c(cstart, i)


def _reached(flags, cstart, cleaf, n):
    """(n, n) bool: the pairs (i, j) that the flags give row i (bit s of a candidate leaf's
    flag: its half s, `leafpass.leaf_masks`)."""
    reached = np.zeros((n, n), dtype=bool)
    for i in range(n):
        n_c, row = _n_c(cstart, i), _row(cstart, i)
        for k in np.flatnonzero(flags[row:row + n_c]):
            other = cleaf[cstart[i // LEAF] + k]
            for half in range(2):
                if flags[row + k] & (1 << half):
                    reached[i, other * LEAF + half * HALF:other * LEAF + (half + 1) * HALF] = True
    return reached


def test_leaf_flags_cover_every_neighbour_and_follow_the_active_rows():
    """Every pair inside the support (r_ij < h_i + h_j) lies in a candidate half leaf flagged for
    i, in the half-leaf flags and in the whole-leaf ones, and flags and runs built for some rows
    only equal the full ones there (the other rows are not written: the passes skip them)."""
    x, y, vx, vy, m, h = _particles(n=3000, seed=11)
    cand = leafpass.leaf_candidates(x, y, h)
    cstart, cleaf, flags, runs = leafpass.leaf_neighbours(x, y, h, cand)
    n = x.size
    reached = _reached(flags, cstart, cleaf, n)
    whole = _reached(leafpass.leaf_neighbours(x, y, h, cand, halves=False)[2].copy(), cstart, cleaf, n)
    inside = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :]) < h[:, None] + h[None, :]
    assert inside.sum() > 10 * n                 # not a vacuous test: ~23 neighbours each
    assert not (inside & ~reached).any()
    assert not (inside & ~whole).any()
    assert not (reached & ~whole).any()          # a half's box lies inside its leaf's
    # the flags select: fewer pairs than all candidate leaves of the particle's leaf hold, and
    # the halves fewer than the whole leaves
    candidates = sum(np.minimum(n, (cleaf[cstart[i // LEAF]:cstart[i // LEAF + 1]] + 1) * LEAF).sum()
                     - (cleaf[cstart[i // LEAF]:cstart[i // LEAF + 1]] * LEAF).sum() for i in range(n))
    assert whole.sum() < 0.6 * candidates        # measured 0.45 on this set (seed 11)
    assert reached.sum() < 0.8 * whole.sum()     # measured 0.65 on this set
    active = (np.random.default_rng(3).random(n) < 0.3).astype(np.uint8)
    part = leafpass.leaf_neighbours(x, y, h, cand, active)
    for i in np.flatnonzero(active):
        n_c, row = _n_c(cstart, i), _row(cstart, i)
        assert np.array_equal(part.flags[row:row + n_c], flags[row:row + n_c])
        assert np.array_equal(part.runs[i, :1 + 2 * runs[i, 0]], runs[i, :1 + 2 * runs[i, 0]])


def _run_cover(runs, n):
    """(n, n) bool: the pairs (i, j) of row i's runs (`leafpass.leaf_runs`)."""
    cover = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for k in range(runs[i, 0]):
            cover[i, runs[i, 1 + 2 * k]:runs[i, 2 + 2 * k]] = True
    return cover


def test_run_table_holds_the_flagged_halves_and_folds_long_rows():
    """The runs of a row are its flagged halves merged where they follow each other in memory:
    the same particles, in ascending disjoint ranges, and no two ranges that touch. A row with
    more runs than a row of the table holds gets the rest folded into its last run, which then
    ends where the row's last flagged span ends (the particles in between add exactly 0), and
    rows outside `active` get none."""
    x, y, vx, vy, m, h = _particles(n=3000, seed=11)
    cand = leafpass.leaf_candidates(x, y, h)
    cstart, cleaf, flags, runs = leafpass.leaf_neighbours(x, y, h, cand)
    n = x.size
    assert np.array_equal(_run_cover(runs, n), _reached(flags, cstart, cleaf, n))
    for i in range(n):
        edges = runs[i, 1:1 + 2 * runs[i, 0]]
        assert (np.diff(edges[0::2]) > 0).all() and (edges[1::2] > edges[0::2]).all()
        assert (edges[2::2] > edges[1:-1:2]).all()   # a gap between consecutive runs
    assert 3 < runs[:, 0].mean() < leafpass.MAX_RUNS
    # the first half of every other candidate leaf, for 3 h (~9 times the candidates): a run
    # each, more than a row holds
    cstart3, cleaf3, flags3, _ = leafpass.leaf_neighbours(x, y, 3 * h, leafpass.leaf_candidates(x, y, 3 * h))
    alternate = np.zeros_like(flags3)
    for i in range(n):
        alternate[_row(cstart3, i):_row(cstart3, i) + _n_c(cstart3, i):2] = 1
    folded = leafpass.leaf_runs(cstart3, cleaf3, alternate, np.zeros_like(runs))
    spans = _reached(alternate, cstart3, cleaf3, n)
    long_rows = [i for i in range(n) if (_n_c(cstart3, i) + 1) // 2 > leafpass.MAX_RUNS]
    assert len(long_rows) > n // 2
    cover = _run_cover(folded, n)
    for i in range(n):
        assert not (spans[i] & ~cover[i]).any()
        if i in long_rows:
            assert folded[i, 0] == leafpass.MAX_RUNS
            assert folded[i, 2 * leafpass.MAX_RUNS] == np.flatnonzero(spans[i]).max() + 1
        else:
            assert np.array_equal(cover[i], spans[i])
    # random half flags on the real candidates (mostly at most leafpass.WORD_CANDIDATES of them,
    # whose rows are built from bit masks; the others walk): the runs are the maximal stretches of
    # flagged particles, and rows with more of them than a row holds are folded as above
    assert 0.5 < np.mean(np.diff(cstart) <= leafpass.WORD_CANDIDATES) < 1.0
    noisy = np.random.default_rng(7).integers(0, 4, flags.size).astype(np.uint8)
    last = (n - 1) // LEAF
    if n - last * LEAF <= HALF:   # the last leaf's second half is empty: never flagged (its box is empty)
        for i in range(n):
            c0 = cstart[i // LEAF]
            row = noisy[_row(cstart, i):_row(cstart, i) + _n_c(cstart, i)]
            row[cleaf[c0:c0 + row.size] == last] &= 1
    table = leafpass.leaf_runs(cstart, cleaf, noisy, np.zeros_like(runs))
    spans, cover = _reached(noisy, cstart, cleaf, n), _run_cover(table, n)
    stretches = np.sum(spans & ~np.pad(spans, ((0, 0), (1, 0)))[:, :-1], axis=1)
    assert (stretches > leafpass.MAX_RUNS).any() and (stretches <= leafpass.MAX_RUNS).any()
    for i in range(n):
        if stretches[i] > leafpass.MAX_RUNS:
            assert table[i, 0] == leafpass.MAX_RUNS and not (spans[i] & ~cover[i]).any()
            assert table[i, 2 * leafpass.MAX_RUNS] == np.flatnonzero(spans[i]).max() + 1
        else:
            assert table[i, 0] == stretches[i] and np.array_equal(cover[i], spans[i])
    active = (np.random.default_rng(3).random(n) < 0.3).astype(np.uint8)
    part = leafpass.leaf_runs(cstart, cleaf, flags, np.full_like(runs, -1), active)
    assert (part[active == 0, 0] == 0).all()
    assert all(np.array_equal(part[i, :1 + 2 * runs[i, 0]], runs[i, :1 + 2 * runs[i, 0]]) for i in np.flatnonzero(active))


def test_partial_walk_gives_the_full_walks_lists_for_the_walked_leaves():
    """leaf_candidates(..., leaves=) (individual timesteps) walks only the chosen leaves, and
    their candidate lists are exactly those of the full walk; walked_leaves covers every leaf
    that holds a particle within reach of an active one."""
    x, y, vx, vy, m, h = _particles(n=3000, seed=5)
    full = leafpass.leaf_candidates(x, y, h, 0.05)
    active = np.zeros(x.size, dtype=np.uint8)   # a clump: the 40 particles nearest to particle 0
    active[np.argsort(np.hypot(x - x[0], y - y[0]))[:40]] = 1
    first = leafpass.leaf_candidates(x, y, h, 0.05, leafpass.active_leaves(active, LEAF))
    leaves = leafpass.walked_leaves(active, first[0], first[1], LEAF)
    part = leafpass.leaf_candidates(x, y, h, 0.05, leaves)
    assert 0 < leaves.sum() < leaves.size // 2          # a real subset is walked
    for leaf in range(leaves.size):
        got = part[1][part[0][leaf]:part[0][leaf + 1]]
        want = full[1][full[0][leaf]:full[0][leaf + 1]] if leaves[leaf] else []
        assert np.array_equal(got, want)
    # every neighbour (r < h_i + h_j) of an active particle lies in a walked leaf
    act = np.flatnonzero(active)
    d = np.hypot(x[act, None] - x[None, :], y[act, None] - y[None, :])
    near = np.flatnonzero((d < h[act, None] + h[None, :]).any(axis=0))
    assert leaves[near // LEAF].all()


@numba.njit(cache=True)
def _max_by_bits(values):
    best = 0
    for k in range(values.size):
        best = max(best, leafpass.f64_bits(values[k]))
    return leafpass.bits_f64(best)


def test_maximum_over_ieee_bits_is_the_float_maximum():
    """`leafpass.f64_bits`: the integer maximum of the bits of non-negative floats is their float
    maximum, bitwise, over magnitudes from subnormal to inf (seeded); the MFM passes take their
    neighbour ranges and signal speed this way."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        v = np.abs(rng.standard_normal(257)) * 10.0 ** rng.integers(-310, 300, 257)
        assert _max_by_bits(v) == v.max()
    v = np.array([0.0, 5e-324, 1e-300, 2.5, np.inf, 3.0])
    assert _max_by_bits(v) == np.inf
    assert _max_by_bits(np.zeros(5)) == 0.0
    assert _roundtrip(-1.25) == -1.25   # a bitcast both ways


@numba.njit(cache=True)
def _roundtrip(x):
    return leafpass.bits_f64(leafpass.f64_bits(x))
