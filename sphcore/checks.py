"""Per-step sanity checks as single-pass kernels (no temporaries): the fast path of
`Simulation._check_finite` and `Simulation._energy_ratio`; the messages stay in simulation.py."""
import math

from numba import njit, prange


@njit(parallel=True, cache=True)
def count_nonfinite(a):
    """Number of NaN or inf values in the 1-D array a (a parallel pass: the common case is 0)."""
    bad = 0
    for i in prange(a.size):
        bad += 0 if math.isfinite(a[i]) else 1
    return bad


@njit(parallel=True, cache=True)
def count_unsound(x, y, vx, vy, sigma, h, dsigma, ax, ay, xsph_x, xsph_y, rows):
    """Number of particles with a non-finite state (x, y, vx, vy, sigma, h), a non-positive
    sigma, or, where rows[i] != 0, a non-finite derivative (dsigma, ax, ay, xsph_x, xsph_y):
    the checks of `failure.check_finite` in one pass (the common case is 0)."""
    bad = 0
    for i in prange(x.size):
        # & and |, not `and` / `or`: no branch, so the loop vectorises
        state = (math.isfinite(x[i]) & math.isfinite(y[i]) & math.isfinite(vx[i]) & math.isfinite(vy[i])
                 & math.isfinite(sigma[i]) & math.isfinite(h[i]) & (sigma[i] > 0.0))
        deriv = (rows[i] == 0) | (math.isfinite(dsigma[i]) & math.isfinite(ax[i]) & math.isfinite(ay[i])
                                  & math.isfinite(xsph_x[i]) & math.isfinite(xsph_y[i]))
        bad += 0 if state & deriv else 1
    return bad


@njit(cache=True)
def first_nonfinite(a):
    """Index of the first NaN or inf in the 1-D array a, or -1 (as np.argmax(~np.isfinite(a)))."""
    for i in range(a.size):
        if not math.isfinite(a[i]):
            return i
    return -1


@njit(cache=True)
def first_nonpositive(a):
    """Index of the smallest value of a if it is <= 0 (as np.argmin where (a <= 0).any()), else -1."""
    best = -1
    for i in range(a.size):
        if a[i] <= 0.0 and (best < 0 or a[i] < a[best]):
            best = i
    return best


@njit(cache=True)
def max_energy_ratio(x, y, vx, vy, x0, y0, vx0, vy0, m_star):
    """(max_i |v_i - v_0|^2 |r_i - r_0| / (G M_star), i) with the first NaN winning, as
    np.argmax on the same expression (numpy's order of operations, so bitwise the same value);
    (0.0, -1) without particles."""
    best = 0.0
    arg = -1
    for i in range(x.size):
        rx = x[i] - x0
        ry = y[i] - y0
        dvx = vx[i] - vx0
        dvy = vy[i] - vy0
        ratio = (dvx * dvx + dvy * dvy) * math.sqrt(rx * rx + ry * ry) / m_star
        if math.isnan(ratio):
            return ratio, i
        if arg < 0 or ratio > best:
            best = ratio
            arg = i
    return best, arg
