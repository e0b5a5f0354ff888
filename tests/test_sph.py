"""SPH core against analytic facts: kernel, lattice density, neighbour search."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphcore.sph.kernels import dw_m4, w_m4
from sphcore.sph.neighbours import brute_force_counts, morton_order, neighbour_list
from sphcore.sph.reference import density_sum, gradient_pass


@pytest.mark.parametrize("h", [0.1, 1.0, 3.7])
def test_kernel_normalisation(h):
    # int W 2 pi r dr = 1 exactly for M4 in 2D; quad reaches ~1e-13
    total, _ = quad(lambda r: w_m4(r, h) * 2 * math.pi * r, 0, 2 * h, points=[h])
    assert abs(total - 1.0) < 1e-10


@pytest.mark.parametrize("h", [0.3, 2.0])
def test_kernel_gradient(h):
    # dW/dr against a central difference (error O(eps^2) ~ 1e-10 relative)
    eps = 1e-5 * h
    for r in np.linspace(0.05, 1.95, 39) * h:
        fd = (w_m4(r + eps, h) - w_m4(r - eps, h)) / (2 * eps)
        assert abs(dw_m4(r, h) - fd) < 1e-7 * abs(w_m4(0.0, h) / h)
    # divergence theorem in 2D: int (2 W + r dW/dr) dA = 0, i.e. int r dW/dr dA = -2
    moment, _ = quad(lambda r: r * dw_m4(r, h) * 2 * math.pi * r, 0, 2 * h, points=[h])
    assert abs(moment + 2.0) < 1e-10
    assert w_m4(2 * h, h) == 0.0 and dw_m4(2 * h, h) == 0.0


def _lattice(n_side, jitter=0.0, seed=3):
    rng = np.random.default_rng(seed)
    dx = 1.0 / n_side
    g = (np.arange(n_side) + 0.5) * dx
    x, y = np.meshgrid(g, g)
    x = x.ravel() + jitter * dx * rng.uniform(-1, 1, x.size)
    y = y.ravel() + jitter * dx * rng.uniform(-1, 1, y.size)
    return x, y, dx


def test_uniform_lattice_density_within_one_percent():
    # Sigma0 = 1 on a square lattice; h for N_nb = 100 (h = dx sqrt(100/(4 pi)) = 2.82 dx)
    x, y, dx = _lattice(80)
    m = np.full(x.size, dx * dx)
    h = np.full(x.size, dx * math.sqrt(100 / (4 * math.pi)))
    order = morton_order(x, y)
    x, y, m, h = x[order], y[order], m[order], h[order]
    start, nbr = neighbour_list(x, y, h)
    sigma = density_sum(x, y, m, h, start, nbr)
    interior = (np.minimum.reduce([x, y, 1 - x, 1 - y]) > 2.5 * h)
    # measured: max |Sigma - 1| = 2.8e-5 in the interior (M4 on a lattice with h = 2.82 dx)
    assert np.max(np.abs(sigma[interior] - 1.0)) < 0.01
    # neighbour counts in the interior near the target 100 (measured: 96 everywhere, the lattice
    # points strictly inside the radius 2h = 5.64 dx)
    counts = np.diff(start)[interior]
    assert 90 <= counts.min() and counts.max() <= 110
    # the same density through the gradient pass, and zero velocity divergence for v = 0
    zeros = np.zeros_like(x)
    sig2, dsig, div, _, _, _ = gradient_pass(x, y, zeros, zeros, m, sigma, h, start, nbr, True, True)
    assert np.allclose(sig2, sigma, rtol=1e-13, atol=0)
    assert np.all(dsig == 0) and np.all(div == 0)


def test_velocity_divergence_of_linear_field():
    # v = (a x, b y): div = a + b, exact for SPH in the interior of a lattice to O(h^2 grad^2 v) = 0
    x, y, dx = _lattice(60, jitter=0.0)
    a, b = 0.3, -0.7
    m = np.full(x.size, dx * dx)
    h = np.full(x.size, 2.0 * dx)
    order = morton_order(x, y)
    x, y, m, h = x[order], y[order], m[order], h[order]
    start, nbr = neighbour_list(x, y, h)
    sigma = density_sum(x, y, m, h, start, nbr)
    _, _, div, vgrad, _, _ = gradient_pass(x, y, a * x, b * y, m, sigma, h, start, nbr, True, False)
    interior = (np.minimum.reduce([x, y, 1 - x, 1 - y]) > 2.5 * h)
    # measured: |div - (a+b)| = 3.4e-4, |V_xx - a| = 2.6e-4, |V_xy| = 3e-17 in the interior
    assert np.max(np.abs(div[interior] - (a + b))) < 0.01 * abs(a + b) + 0.01 * abs(a)
    assert np.max(np.abs(vgrad[interior, 0, 0] - a)) < 0.01
    assert np.max(np.abs(vgrad[interior, 1, 1] - b)) < 0.01
    assert np.max(np.abs(vgrad[interior, 0, 1])) < 1e-3


def test_neighbour_list_matches_brute_force_with_varying_h():
    # random positions and smoothing lengths varying by a factor 20 (a gap next to a dense disc)
    rng = np.random.default_rng(11)
    n = 3000
    x, y = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    h = 0.01 * np.exp(rng.uniform(0, math.log(20), n))
    order = morton_order(x, y)
    x, y, h = x[order], y[order], h[order]
    start, nbr = neighbour_list(x, y, h)
    assert np.array_equal(np.diff(start), brute_force_counts(x, y, h))
    for i in rng.choice(n, 50, replace=False):
        js = nbr[start[i]:start[i + 1]]
        d = np.hypot(x[js] - x[i], y[js] - y[i])
        assert np.all(d < h[i] + h[js]) and i not in js
        assert len(set(js.tolist())) == js.size
