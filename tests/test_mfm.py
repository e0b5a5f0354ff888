"""The meshless finite-mass scheme (sphcore/mfm): gradients, faces, Riemann solvers, conservation,
the ring, the switch.

Why: the MFM fluxes must be the formulas of Hopkins (2015) as docs/physics.md states them:
linearly exact gradients, antisymmetric faces (linear momentum to round-off), a Riemann solver
that returns the state for equal data, a viscous flux that spreads the ring with the study's nu;
and `scheme: mfm` must select them without changing the other presets.
"""
import math

import numpy as np
import pytest

from sphcore.config import ConfigError, SCHEMES, validate
from sphcore.mfm.passes import mfm_force, mfm_gradient
from sphcore.mfm.riemann import hllc_star, isothermal_star
from sphcore.sph import leafpass, passes

from test_quiet_terms import OFF, _lattice   # a unit square of n_side^2 particles, 96 neighbours


def _inner(x, y, margin=0.2):
    return (x > margin) & (x < 1 - margin) & (y > margin) & (y < 1 - margin)


def _mfm(x, y, m, h, sigma, vx, vy, cs, nu=0.0, exact=None, central=None):
    """The two MFM passes on a particle set; returns (ax, ay, vsig, grad, alpha, sph_sigma)."""
    from sphcore.mfm.hydro import stress
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    omega, binv, grad, alpha, div, n_nb = mfm_gradient(x, y, vx, vy, sigma, h, nb.runs, 1.0)
    tau = stress(grad, nu, sigma, np.empty((x.size, 3))) if nu > 0 else np.zeros((1, 3))
    ax, ay, vsig = mfm_force(x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, nb.runs, 0.5, nu > 0,
                             exact=exact, central=central)
    return ax, ay, vsig, grad, alpha, passes.leaf_density(x, y, m, h, nb.runs)


def test_gradients_exact_for_linear_fields_and_unlimited():
    x, y, m, h = _lattice(n_side=40, jitter=0.2)
    sigma = 1.0 + 0.4 * x - 0.3 * y
    vx, vy = 0.3 * x - 1.1 * y, 0.7 * x - 0.2 * y
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    omega, binv, grad, alpha, div, n_nb = mfm_gradient(x, y, vx, vy, sigma, h, nb.runs, 1.0)
    inner = _inner(x, y, 0.15)
    want = np.array([0.4, -0.3, 0.3, -1.1, 0.7, -0.2])
    assert np.max(np.abs(grad[:, inner].T - want)) < 1e-11
    assert np.all(alpha[:, inner] == 1.0)   # a linear field is not limited
    assert np.max(np.abs(div[inner] - 0.1)) < 1e-11
    # the constant field's gradient is exactly 0 (the matrix gradient of a difference)
    _, _, g0, _, _, _ = mfm_gradient(x, y, 0 * x + 0.5, 0 * x, 0 * x + 2.0, h, nb.runs, 1.0)
    assert np.max(np.abs(g0)) == 0.0
    # omega is the number density: Sigma = m omega for equal masses
    assert np.allclose(m * omega, passes.leaf_density(x, y, m, h, nb.runs), rtol=1e-12)


def test_slope_limiter_at_an_extremum():
    """A particle at a maximum of Sigma: its gradient estimate is limited to 0 (dmax = 0)."""
    x, y, m, h = _lattice(n_side=30)
    sigma = 1.0 - ((x - 0.5) ** 2 + (y - 0.5) ** 2)
    k = np.argmin((x - 0.5) ** 2 + (y - 0.5) ** 2 + 0.0 * x)
    sigma[k] += 0.01   # a strict maximum
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    _, _, grad, alpha, _, _ = mfm_gradient(x, y, 0 * x, 0 * x, sigma, h, nb.runs, 1.0)
    assert alpha[0, k] == 0.0 or np.hypot(grad[0, k], grad[1, k]) == 0.0


@pytest.mark.parametrize("jitter", [0.05, 0.1])
def test_constant_state_force_against_sph(jitter):
    """The force of a uniform pressure on a jittered lattice (exactly 0 in the continuum), as
    rms |a| Sigma h / p over the particles farther than 4.5 h from the edges (whose neighbours'
    own neighbourhoods are full), MFM faces against the SPH kernel gradient. Measured (50^2
    particles, 96 neighbours, seed 1; the same to 1 % at 70^2 and with seed 2): jitter 0.05:
    MFM 0.0308, SPH 0.0179; 0.1: MFM 0.0621, SPH 0.0360; 0.2: 0.124, 0.071; on the perfect
    lattice both are round-off (2e-15). The MFM's zeroth-order error is NOT smaller than the
    kernel gradient's: it is 1.72x larger at every jitter, N and seed tried. sum_j A_ij = 0
    holds only as well as the quadrature of the partition of unity (Hopkins 2015, sect. 2.4); the
    faces are nearly those of IAD0 (tests/test_quiet_terms.py), which is 1.45x the kernel
    gradient. What is exact is the gradient (test above). Asserted: the measured levels and
    ratio (ratio within 1.6-1.85)."""
    x, y, m, h = _lattice(n_side=50, jitter=jitter)
    n = x.size
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs)
    z, one = np.zeros(n), np.ones(n)
    ax, ay, _ = passes.leaf_force(x, y, z, z, m, sig, h, one, z, np.zeros((1, 3)), one, nb.runs, OFF)
    s0 = float(np.median(sig))
    bx, by, _, _, _, _ = _mfm(x, y, m, h, np.full(n, s0), z, z, one)   # p = c^2 Sigma = s0
    inner = _inner(x, y, 4.5 * h[0])
    sph = math.sqrt(np.mean((ax ** 2 + ay ** 2)[inner])) * s0 * h[0]
    mfm = math.sqrt(np.mean((bx ** 2 + by ** 2)[inner])) * s0 * h[0] / s0
    assert 0.55 * jitter < mfm < 0.67 * jitter and 0.32 * jitter < sph < 0.39 * jitter
    assert 1.6 < mfm / sph < 1.85


def test_pressure_gradient_and_momentum_to_round_off():
    """Linear Sigma (p = c^2 Sigma): -grad p / Sigma in the median; a random state with shear
    stress: the pair fluxes cancel, sum m a is round-off, for HLLC and the exact solver."""
    x, y, m, h = _lattice(n_side=40)
    n = x.size
    sigma = 1.0 + 0.5 * x
    z, one = np.zeros(n), np.ones(n)
    ax, ay, _, _, _, sig_sph = _mfm(x, y, m, h, sigma, z, z, one)
    inner = _inner(x, y, 4.5 * h[0])
    # a = -(V_i / m_i) grad p = -grad p / (m omega), m omega = the summation density
    ratio = -ax[inner] * sig_sph[inner] / 0.5
    assert np.max(np.abs(ratio - 1.0)) < 1e-3
    assert np.max(np.abs(ay[inner])) < 1e-12
    x, y, m, h = _lattice(n_side=30, jitter=0.2, seed=3)
    rng = np.random.default_rng(7)
    sigma = 1.0 + 0.3 * rng.random(x.size)
    vx, vy = 0.4 * y + 0.2 * rng.standard_normal(x.size), 0.2 * rng.standard_normal(x.size)
    cs = 1.0 + 0.2 * x
    for exact in (None, True):
        ax, ay, _, _, _, _ = _mfm(x, y, m, h, sigma, vx, vy, cs, nu=1e-3, exact=exact)
        scale = np.sum(m * np.hypot(ax, ay))
        assert abs(np.sum(m * ax)) < 1e-14 * scale and abs(np.sum(m * ay)) < 1e-14 * scale


def test_central_faces_conserve_angular_momentum():
    """`mfm.faces: central`: on a disordered lattice with a random state (no shear stress) the
    torque of the pressure fluxes, sum m (x a_y - y a_x), is round-off (< 1e-14 of sum m |r x a|)
    with central faces (measured 3.6e-17), and far from it with the effective faces (measured
    1.5e-4; asserted 1e-5 to 1e-2); the pressure gradient of a linear Sigma is still found to 2 %, in the median
    (measured 0.4 %: the projection costs the faces their exactness, not the estimate's mean)."""
    x, y, m, h = _lattice(n_side=30, jitter=0.2, seed=3)
    rng = np.random.default_rng(7)
    sigma = 1.0 + 0.3 * rng.random(x.size)
    vx, vy = 0.4 * y + 0.2 * rng.standard_normal(x.size), 0.2 * rng.standard_normal(x.size)
    cs = 1.0 + 0.2 * x
    torque = {}
    for central in (None, True):
        ax, ay, _, _, _, _ = _mfm(x, y, m, h, sigma, vx, vy, cs, central=central)
        torque[central] = abs(np.sum(m * (x * ay - y * ax))) / np.sum(m * np.abs(x * ay - y * ax))
        assert abs(np.sum(m * ax)) < 1e-14 * np.sum(m * np.hypot(ax, ay))
    assert torque[True] < 1e-14, torque
    assert 1e-5 < torque[None] < 1e-2, torque
    x, y, m, h = _lattice(n_side=40)
    n = x.size
    z, one = np.zeros(n), np.ones(n)
    ax, ay, _, _, _, sig_sph = _mfm(x, y, m, h, 1.0 + 0.5 * x, z, z, one, central=True)
    inner = _inner(x, y, 4.5 * h[0])
    assert abs(np.median(-ax[inner] * sig_sph[inner] / 0.5) - 1.0) < 0.02


def test_riemann_solvers():
    c = 0.7
    for sl, ul, sr, ur in ((1.0, 0.0, 1.0, 0.0), (1.0, 0.3, 0.5, -0.4), (2.0, -1.0, 1.0, 1.5), (1.0, 2.0, 1.2, -2.0)):
        s, u = isothermal_star(sl, ul, sr, ur, c)
        # the star state lies on both wave curves: u* = u_L - f_L = u_R + f_R
        def f(sk):
            return c * math.log(s / sk) if s <= sk else c * (s - sk) / math.sqrt(s * sk)
        assert abs((ul - f(sl)) - (ur + f(sr))) < 1e-12 * (1 + abs(ul) + abs(ur))
        assert abs(u - (ul - f(sl))) < 1e-12 * (1 + abs(ul))
        # symmetric under the exchange of the sides with the normal reversed
        assert isothermal_star(sr, -ur, sl, -ul, c)[0] == pytest.approx(s, rel=1e-14)
        assert hllc_star(sr, -ur, sl, -ul, c) == pytest.approx(hllc_star(sl, ul, sr, ur, c), rel=1e-14)
    assert isothermal_star(1.3, 0.2, 1.3, 0.2, c)[0] == pytest.approx(1.3, rel=1e-14)
    assert hllc_star(1.3, 0.2, 1.3, 0.2, c) == pytest.approx(1.3, rel=1e-14)
    # weak waves: HLLC and exact agree to second order in the jumps
    for eps in (1e-2, 1e-3):
        sl, ul, sr, ur = 1.0, 0.0, 1.0 + eps, -eps * c
        d = abs(hllc_star(sl, ul, sr, ur, c) - isothermal_star(sl, ul, sr, ur, c)[0])
        assert d < 2 * eps ** 2


def test_scheme_switch():
    cfg = validate({"scheme": "mfm", "output": {"t_ref_radius": 5.2}})
    assert cfg["mfm"]["enabled"] and not cfg["viscosity"]["bulk"] and not cfg["viscosity"]["xsph"]
    assert cfg["disc"]["buffer"] == 2.5 and cfg["disc"]["equilibrium_start"] == "binned"
    ref = {"output": {"t_ref_radius": 5.2}}
    assert not validate(ref)["mfm"]["enabled"] and not validate({"scheme": "paper", **ref})["mfm"]["enabled"]
    assert SCHEMES["paper"] == {} and "mfm" not in SCHEMES["quiet"]
    with pytest.raises(ConfigError, match="viscosity.bulk"):
        validate({"scheme": "paper", "mfm": {"enabled": True}, **ref})
    with pytest.raises(ConfigError, match="viscosity.rav"):
        validate({"scheme": "mfm", "viscosity": {"rav": True}, **ref})
    with pytest.raises(ConfigError, match="mfm.slope_beta"):
        validate({"scheme": "mfm", "mfm": {"slope_beta": 0.5}, **ref})
    with pytest.raises(ConfigError, match="sph.pair_precision"):   # float32 pair sums: SPH passes only
        validate({"scheme": "mfm", "sph": {"pair_precision": "float32"}, **ref})


def test_viscous_flux_is_nu_laplacian():
    """The stress flux alone (the run with nu minus the run without) for v_x = a (y - 1/2)^2 on
    the perfect lattice: dv_x/dt = nu lap v_x = 2 a nu (div v = 0), a_y = 0, in the interior."""
    x, y, m, h = _lattice(n_side=60)
    n = x.size
    a, nu = 0.7, 1e-3
    vx, vy = a * (y - 0.5) ** 2, np.zeros(n)
    s0 = np.ones(n)
    ax1, ay1, _, _, _, sig = _mfm(x, y, m, h, s0, vx, vy, np.ones(n), nu=nu)
    ax0, ay0, _, _, _, _ = _mfm(x, y, m, h, s0, vx, vy, np.ones(n))
    inner = _inner(x, y, 4.5 * h[0])
    # m_i dv/dt = V_i div tau with tau = nu Sigma grad v, Sigma = 1: a = nu lap v / (m omega)
    got = (ax1 - ax0)[inner] * sig[inner] / (2 * a * nu)
    assert np.max(np.abs(got - 1.0)) < 1e-3
    assert np.max(np.abs((ay1 - ay0)[inner])) < 1e-10 * 2 * a * nu


def test_viscous_ring_spreads_with_nu():
    """The appendix ring (sphcore.ringtest) with `scheme: mfm`, 3,000 particles, 50 neighbours,
    to 6e5 s (~320 steps, ~8 s): the spreading fitted to the Lynden-Bell & Pringle profile gives
    nu_eff = 0.805 nu0 (0.806 at 10,000 particles: the deficit does not change with N; the SPH
    schemes give 0.82-0.92 at 10,000, docs/stability.md), L1 <= 0.095 (bound 0.13); with nu = 0 the faces'
    Riemann solver alone spreads it by -0.038 nu0 (-0.009 at 10,000). Bounds: nu_eff in 0.70-1.0
    (the SPH schemes' range with a margin of 0.1 for the particle noise at this N; nu = 0 or
    2 nu0 fail it) and |nu_eff| < 0.1 without nu (so the scheme adds no shear viscosity of order nu0)."""
    from sphcore import ringtest
    res = ringtest.run_ring("nu", n_particles=3000, scheme="mfm")
    assert res["cfg"]["mfm"]["enabled"] and res["time_s"][-1] >= 6e5
    assert 0.70 < ringtest.effective_nu_from_spreading(res) < 1.0
    assert max(res["l1"]) < 0.13
    none = ringtest.run_ring("none", n_particles=3000, scheme="mfm")
    assert abs(ringtest.effective_nu_from_spreading(none)) < 0.1
