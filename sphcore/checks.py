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
def count_nonfinite_where(a, cond):
    """Number of NaN or inf values of a where cond (as np.sum(~np.isfinite(a[cond])))."""
    bad = 0
    for i in prange(a.size):
        bad += 1 if cond[i] and not math.isfinite(a[i]) else 0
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
