"""The single-pass step checks (sphcore/checks.py) agree with the numpy expressions they replace."""
import numpy as np

from sphcore.checks import first_nonfinite, first_nonpositive, max_energy_ratio


def test_first_nonfinite_and_nonpositive_match_numpy():
    rng = np.random.default_rng(4)
    a = rng.random(1000) + 0.5
    assert first_nonfinite(a) == -1 and first_nonpositive(a) == -1
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[[317, 802]] = bad
        assert first_nonfinite(b) == int(np.argmax(~np.isfinite(b))) == 317
    c = a.copy()
    c[[40, 600, 700]] = [0.0, -2.0, -2.0]
    assert first_nonpositive(c) == int(np.argmin(c)) == 600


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
