"""The single-pass step checks (sphcore/checks.py) agree with the numpy expressions they replace."""
import numpy as np

from sphcore.checks import count_nonfinite, count_unsound, first_nonfinite, first_nonpositive, max_energy_ratio


def test_first_nonfinite_and_nonpositive_match_numpy():
    rng = np.random.default_rng(4)
    a = rng.random(1000) + 0.5
    assert first_nonfinite(a) == -1 and first_nonpositive(a) == -1 and count_nonfinite(a) == 0
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[[317, 802]] = bad
        assert first_nonfinite(b) == int(np.argmax(~np.isfinite(b))) == 317
        assert count_nonfinite(b) == 2
    c = a.copy()
    c[[40, 600, 700]] = [0.0, -2.0, -2.0]
    assert first_nonpositive(c) == int(np.argmin(c)) == 600


def test_unsound_count_is_the_numpy_expression():
    # 6 state fields (sigma the 5th), 5 derivative fields checked only where rows != 0
    rng = np.random.default_rng(5)
    n = 2000
    fields = [rng.random(n) + 0.5 for _ in range(11)]
    rows = (rng.random(n) < 0.3).astype(np.uint8)

    def expected(f):
        state = np.all([np.isfinite(a) for a in f[:6]], axis=0) & (f[4] > 0.0)
        deriv = (rows == 0) | np.all([np.isfinite(a) for a in f[6:]], axis=0)
        return int(np.count_nonzero(~(state & deriv)))

    assert count_unsound(*fields, rows) == expected(fields) == 0
    inactive, active = np.flatnonzero(rows == 0)[:3], np.flatnonzero(rows)[:3]
    for k, bad in ((0, np.nan), (5, np.inf), (4, 0.0), (4, -1.0), (7, np.nan), (10, -np.inf)):
        f = [a.copy() for a in fields]
        f[k][inactive] = bad
        f[k][active[:2]] = bad
        # a state field counts everywhere, a derivative only on the rows
        assert count_unsound(*f, rows) == expected(f) == (2 if k >= 6 else 5), (k, bad)


def test_energy_ratio_is_bitwise_the_numpy_expression():
    rng = np.random.default_rng(5)
    x, y, vx, vy = (rng.standard_normal(5000) for _ in range(4))
    x0, y0, vx0, vy0, m = 0.01, -0.02, 1e-3, 2e-3, 1.0
    ratio = ((vx - vx0) ** 2 + (vy - vy0) ** 2) * np.sqrt((x - x0) ** 2 + (y - y0) ** 2) / m
    r, i = max_energy_ratio(x, y, vx, vy, x0, y0, vx0, vy0, m)
    assert i == int(np.argmax(ratio)) and r == ratio[i]
    vx[[1234, 4000]] = np.nan                      # the first NaN wins, as with np.argmax
    r, i = max_energy_ratio(x, y, vx, vy, x0, y0, vx0, vy0, m)
    assert i == 1234 and np.isnan(r)
    e = np.empty(0)
    assert max_energy_ratio(e, e, e, e, x0, y0, vx0, vy0, m) == (0.0, -1)


def test_pointwise_kernels_are_bitwise_the_numpy_expressions():
    from sphcore.physics.eos import isothermal
    from sphcore.pointwise import axpy, drift, gathered, smoothing_length
    rng = np.random.default_rng(6)
    a, b, c = (rng.standard_normal(3001) for _ in range(3))
    assert np.array_equal(axpy(a, 0.37, b), a + 0.37 * b)
    assert np.array_equal(drift(a, 0.011, b, c), a + 0.011 * (b + c))
    m, sigma = rng.random(3001) + 0.1, rng.random(3001) + 1e-3
    sigma[5] = np.nan
    want = np.minimum(np.sqrt(100 * m / (4.0 * np.pi * sigma)), 0.9)
    assert np.array_equal(smoothing_length(m, sigma, 100.0, 0.9), want, equal_nan=True)
    assert np.isnan(smoothing_length(m, sigma, 100.0, 0.9)[5])          # NaN is not capped away
    x, y = 5 * a, 5 * b
    cs2 = 0.05 ** 2 * 1.0 / np.sqrt((x - 0.1) ** 2 + (y + 0.2) ** 2)
    cs, p = isothermal(x, y, 0.1, -0.2, 0.05 ** 2 * 1.0, sigma)
    assert np.array_equal(cs, np.sqrt(cs2)) and np.array_equal(p, cs2 * sigma, equal_nan=True)
    order = rng.permutation(3001)
    assert np.array_equal(gathered(a, order), a[order])
    assert np.array_equal(gathered(order, order), order[order])


def test_leaf_masked_kernels_touch_only_the_leaves_given():
    """The per-particle kernels of a partial evaluation (`leafpass.every_leaf` masks): on the
    leaves marked, the numpy expression (np.copyto with where=, np.where); elsewhere nothing
    written."""
    from sphcore.physics.eos import isothermal
    from sphcore.pointwise import merge_rows, zero_unless
    from sphcore.sph.neighbours import LEAF
    rng = np.random.default_rng(8)
    n = 5 * LEAF + 3                                   # a partial last leaf
    leaves = np.array([1, 0, 1, 0, 0, 1], dtype=np.uint8)
    inside = np.repeat(leaves, LEAF)[:n].astype(bool)
    src, dst, rows = rng.standard_normal(n), rng.standard_normal(n), rng.random(n) < 0.5
    want = dst.copy()
    np.copyto(want, src, where=rows & inside)
    assert np.array_equal(merge_rows(dst.copy(), src, rows, leaves), want)
    assert np.array_equal(merge_rows(dst.copy(), src, rows), np.where(rows, src, dst))   # every leaf
    want = np.where(rows | ~inside, dst, 0.0)
    assert np.array_equal(zero_unless(rows, dst.copy(), leaves), want)
    x, y, sigma = rng.standard_normal(n), rng.standard_normal(n), rng.random(n) + 0.1
    cs, p = np.full(n, -1.0), np.full(n, -1.0)
    isothermal(x, y, 0.1, -0.2, 0.0025, sigma, (cs, p), leaves)
    full_cs, full_p = isothermal(x, y, 0.1, -0.2, 0.0025, sigma)
    assert np.array_equal(cs[inside], full_cs[inside]) and np.all(cs[~inside] == -1.0)
    assert np.array_equal(p[inside], full_p[inside]) and np.all(p[~inside] == -1.0)
