"""2D SPH kernels with support 2h: the cubic B-spline M4 (the paper's) and Wendland C4.

M4 (Monaghan & Lattanzio 1985; docs/physics.md "Kernel"), q = r / h:
    W(r, h) = 10 / (7 pi h^2) * w(q),
    w(q) = 1 - 3/2 q^2 + 3/4 q^3        for 0 <= q < 1
         = 1/4 (2 - q)^3                for 1 <= q < 2
         = 0                            for q >= 2

Wendland C4 (Wendland 1995; Dehnen & Aly 2012, MNRAS 425, 1068, table 1, nu = 2), written with
the same support 2h as M4 so that `sph.n_neighbours` (neighbours inside 2h) keeps its meaning;
s = r / (2h) = q / 2:
    W(r, h) = 9 / (pi (2h)^2) * (1 - s)_+^6 (1 + 6 s + 35/3 s^2)
    dW/dr   = 9 / (pi (2h)^2) / (2h) * (-56/3) s (1 + 5 s) (1 - s)_+^5
It has no pairing instability at any neighbour number (Dehnen & Aly 2012, sect. 3.3).

Resolution (Dehnen & Aly 2012, sect. 2.1): the kernel's standard deviation sigma, here per
dimension, sigma^2 = (1/2) int r^2 W d^2r (2D). With support 2h (exact fractions, checked by
quadrature in `sigma_per_h`):
    M4: sigma^2 = 31/98 h^2, sigma = 0.5624 h
    C4: sigma^2 =  7/33 h^2, sigma = 0.4606 h
so C4 at the same h (same support, same neighbour number) resolves 1.22x finer, and C4 has the
resolution of M4 with N_nb neighbours at (31/98)/(7/33) N_nb = 1.491 N_nb neighbours (h ~
sqrt(N_nb)). The noise studies quote h_eff = h * sigma_per_h(kernel) / sigma_per_h("m4"): the
M4-equivalent smoothing length, i.e. h/H at equal kernel standard deviation.

The functions are scalar `@njit(inline)` helpers for the pair loops of `reference.py`; the leaf
passes (`passes.py`) evaluate the same formulas in branch-free form (`w_c4_shape`,
`dw_c4_shape`), selected at compile time by the argument wendland (None: M4).
"""
import math

from numba import njit

SIGMA_2D = 10.0 / (7.0 * math.pi)   # 2D normalisation constant of M4
SIGMA_WC4 = 9.0 / (4.0 * math.pi)   # 2D normalisation of Wendland C4 with support 2h: 9/(pi (2h)^2) h^2
KERNEL_IDS = {"m4": 0, "wendland_c4": 1}


@njit(inline="always", fastmath=False, cache=True)
def w_m4(r, h):
    """Kernel value W(r, h) [1/length^2]."""
    q = r / h
    norm = SIGMA_2D / (h * h)
    if q < 1.0:
        return norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return norm * 0.25 * t * t * t
    return 0.0


@njit(inline="always", fastmath=False, cache=True)
def dw_m4(r, h):
    """Radial derivative dW/dr (r, h) [1/length^3]; <= 0 everywhere, 0 at r = 0."""
    q = r / h
    norm = SIGMA_2D / (h * h * h)
    if q < 1.0:
        return norm * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -norm * 0.75 * t * t
    return 0.0


@njit(inline="always", fastmath=False, cache=True)
def w_wc4(r, h):
    """Wendland C4 value W(r, h) [1/length^2], support 2h (module docstring)."""
    s = 0.5 * r / h
    if s >= 1.0:
        return 0.0
    t = 1.0 - s
    t2 = t * t
    return SIGMA_WC4 / (h * h) * t2 * t2 * t2 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s)


@njit(inline="always", fastmath=False, cache=True)
def dw_wc4(r, h):
    """Wendland C4 dW/dr (r, h) [1/length^3]; <= 0, 0 at r = 0."""
    s = 0.5 * r / h
    if s >= 1.0:
        return 0.0
    t = 1.0 - s
    t2 = t * t
    return -SIGMA_WC4 / (h * h * h) * 0.5 * (56.0 / 3.0) * s * (1.0 + 5.0 * s) * t2 * t2 * t


@njit(inline="always", fastmath=False, cache=True)
def w_kernel(kernel, r, h):
    """W(r, h) of kernel id `kernel` (0: M4, 1: Wendland C4)."""
    if kernel == 1:
        return w_wc4(r, h)
    return w_m4(r, h)


@njit(inline="always", fastmath=False, cache=True)
def dw_kernel(kernel, r, h):
    """dW/dr (r, h) of kernel id `kernel` (0: M4, 1: Wendland C4)."""
    if kernel == 1:
        return dw_wc4(r, h)
    return dw_m4(r, h)


@njit(inline="always", cache=True)
def w_c4_shape(q, t):
    """The leaf passes' branch-free Wendland C4 shape (exactly 0 for q >= 2), q = r / h_ij:
    W(r, h_ij) = SIGMA_WC4 / h_ij^2 * (1 - q/2)_+^6 (1 + 3 q + 35/12 q^2), in the scalar type t
    of q (np.float64 or np.float32, the passes' pair precision). (The M4 shape,
    1/4 (2 - q)_+^3 - (1 - q)_+^3 with SIGMA_2D, is written inline in the passes.)"""
    s = max(t(1.0) - t(0.5) * q, t(0.0))
    s2 = s * s
    return s2 * s2 * s2 * (t(1.0) + q * (t(3.0) + t(35.0 / 12.0) * q))


@njit(inline="always", cache=True)
def dw_c4_shape(q, t):
    """d w_c4_shape / dq (0 for q >= 2): dW/dr (r, h_ij) = SIGMA_WC4 / h_ij^3 * dw_c4_shape
    = -(14/3) q (1 + 5/2 q) (1 - q/2)_+^5 (M4: 3 (1 - q)_+^2 - 3/4 (2 - q)_+^2 with SIGMA_2D),
    in the scalar type t of q (`w_c4_shape`)."""
    s = max(t(1.0) - t(0.5) * q, t(0.0))
    s2 = s * s
    return -t(14.0 / 3.0) * q * (t(1.0) + t(2.5) * q) * s2 * s2 * s


def sigma_per_h(kernel):
    """Standard deviation per dimension of the 2D kernel, in units of h (support 2h):
    sigma^2 = (1/2) int_0^{2h} r^2 W(r, h) 2 pi r dr (numerical quadrature)."""
    from scipy.integrate import quad
    w = {"m4": w_m4, "wendland_c4": w_wc4}[kernel]
    m2, _ = quad(lambda r: r * r * w.py_func(r, 1.0) * 2 * math.pi * r, 0.0, 2.0, points=[1.0])
    return math.sqrt(0.5 * m2)


@njit(cache=True)
def w_array(r, h):
    out = r.copy()
    for k in range(r.size):
        out[k] = w_m4(r[k], h)
    return out


@njit(cache=True)
def dw_array(r, h):
    out = r.copy()
    for k in range(r.size):
        out[k] = dw_m4(r[k], h)
    return out
