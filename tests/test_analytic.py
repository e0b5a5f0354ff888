"""Analytic reference solutions (sphcore.analytic): ring, Roche lobe, type II, Kanagawa, Kepler."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import iv

from sphcore import units
from sphcore.analytic import (alpha_from_nu, eggleton_roche_radius, kanagawa_gap_depth,
                              kepler_orbit, ring_tau, solve_kepler, type2_migration_rate,
                              viscous_ring_dlog_sigma, viscous_ring_sigma)

Q_JUP = 9.55e-4


# ----------------------------------------------------------------------------- viscous ring
def _ring_moment(tau, power, mass=2.5, r0=3.0):
    """int 2 pi R Sigma (R/R0)^power dR by adaptive quadrature, broken at the peak +- k w,
    w = sqrt(tau) R0 the ring width, so the narrow peak is resolved for small tau."""
    f = lambda r: 2.0 * np.pi * r * (r / r0) ** power * viscous_ring_sigma(r / r0, tau, mass, r0)
    w = np.sqrt(tau) * r0
    edges = [0.0] + [r0 + k * w for k in (-8, -2, 0, 2, 8) if r0 + k * w > 0.0] + [60.0 * r0]
    return sum(quad(f, lo, hi, limit=400)[0] for lo, hi in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("tau", [1e-4, 2e-3, 0.02, 0.05])
def test_ring_integrates_to_mass(tau):
    # int 2 pi R Sigma dR = M while the ring has not reached the origin.  Measured
    # |1 - M(tau)/M| < 1e-13 for tau <= 0.02 and 6e-11 at tau = 0.05 -> bound 1e-9.
    assert _ring_moment(tau, 0.0) == pytest.approx(2.5, rel=1e-9)


def test_ring_accretes_at_late_times_but_conserves_angular_momentum():
    # The I_{1/4} solution drains mass into the origin: measured 1 - M/M0 = 2.1e-6 at tau = 0.1
    # and 0.0173 at tau = 0.5.  The angular momentum int 2 pi R Sigma sqrt(G M R) dR stays
    # M sqrt(G M R0) (the origin carries none): measured to 1e-11 -> bound 1e-9.
    assert 1.0 - _ring_moment(0.5, 0.0) / 2.5 == pytest.approx(0.0173, abs=2e-4)
    for tau in (0.02, 0.1, 0.5):
        assert _ring_moment(tau, 0.5) == pytest.approx(2.5, rel=1e-9)


def test_ring_matches_unscaled_formula():
    # where exp(-(1+x^2)/tau) I_1/4(2x/tau) does not under/overflow (tau = 0.2), the stable
    # ive form must equal the textbook formula to round-off (measured 3e-15).
    x, tau = np.linspace(0.05, 3.0, 200), 0.2
    direct = 1.0 / (np.pi * tau) * x ** -0.25 * np.exp(-(1 + x ** 2) / tau) * iv(0.25, 2 * x / tau)
    np.testing.assert_allclose(viscous_ring_sigma(x, tau), direct, rtol=1e-12)


def test_ring_small_tau_is_finite():
    # tau = 1e-5: the unscaled form would give 0 * inf; the scaled one is finite, >= 0.
    s = viscous_ring_sigma(np.linspace(0.0, 3.0, 1001), 1e-5)
    assert np.all(np.isfinite(s)) and np.all(s >= 0.0) and s.max() > 10.0


def test_ring_peak_at_tau_0p02():
    # the paper: Fig. A.1 peaks "near 0.6 M/R0^2" at t = 0, i.e. tau0 ~ 0.02.  Measured
    # peak 0.63734 M/R0^2 at x = 0.9924 (grid step 1e-5, so +-5e-4 covers the sampling).
    x = np.linspace(0.9, 1.1, 20001)
    s = viscous_ring_sigma(x, 0.02)
    assert s.max() == pytest.approx(0.6373, abs=5e-4)
    assert x[s.argmax()] == pytest.approx(0.9924, abs=1e-3)
    assert s.max() == pytest.approx(0.6, rel=0.07)     # the paper's "about 0.6"


def test_ring_dlog_sigma_matches_finite_difference():
    # analytic d ln Sigma / d ln x vs a central difference in ln x (step 1e-6, truncation
    # ~1e-10 relative, plus round-off ~1e-9 on the large |slope| in the wings)
    x, tau = np.linspace(0.5, 1.6, 50), 0.02
    eps = 1e-6
    fd = (np.log(viscous_ring_sigma(x * np.exp(eps), tau))
          - np.log(viscous_ring_sigma(x * np.exp(-eps), tau))) / (2 * eps)
    np.testing.assert_allclose(viscous_ring_dlog_sigma(x, tau), fd, rtol=1e-6, atol=1e-6)


def test_ring_tau():
    # tau = 12 nu t / R0^2: nu = 1, t = 1, R0 = 2 -> 3
    assert ring_tau(1.0, 1.0, 2.0) == pytest.approx(3.0)


# ----------------------------------------------------------------------------- planets
def test_eggleton_jupiter():
    # Eggleton (1983) for Jupiter, q = 9.55e-4: 0.0476 r_p = 0.248 AU at 5.2 AU (measured 0.047641, 0.24773)
    assert round(float(eggleton_roche_radius(Q_JUP, 1.0)), 4) == 0.0476
    assert round(float(eggleton_roche_radius(Q_JUP, 5.2)), 3) == 0.248


def test_eggleton_limits():
    # small q: ln(1 + q^1/3) ~ q^1/3 dominates the denominator, so r_R -> 0.49 q^1/3, i.e.
    # 0.49 * 3^1/3 = 0.707 Hill radii (q/3)^1/3; corrections O(q^1/3) = 1e-3 at q = 1e-9.
    q = 1e-9
    assert eggleton_roche_radius(q, 1.0) / (q / 3) ** (1 / 3) == pytest.approx(0.49 * 3 ** (1 / 3), rel=2e-3)
    # equal masses: Eggleton's value 0.3789
    assert eggleton_roche_radius(1.0, 1.0) == pytest.approx(0.3789, abs=1e-4)


def test_type2_rate_reference():
    # the paper (docs/physics.md, "Headline numbers"): 3 nu / (2 r) = 4.1e-5 AU/yr at 5.2 AU
    # for nu = 1e15 cm^2/s.
    # Measured 4.068e-5 AU/yr, i.e. 0.8% below the paper's rounded 4.1e-5.
    nu = units.nu_cgs_to_code(1e15)
    rate_au_per_yr = type2_migration_rate(nu, 5.2) * units.YR_CODE
    assert rate_au_per_yr == pytest.approx(4.068e-5, rel=1e-3)
    assert rate_au_per_yr == pytest.approx(4.1e-5, rel=0.01)


def test_alpha_and_kanagawa_reference():
    # the paper: alpha ~ 4e-3 at 5.2 AU (measured 3.936e-3) and Kanagawa depth ~0.03
    # (measured 0.0327) for q = 9.55e-4, H/r = 0.05.
    alpha = alpha_from_nu(units.nu_cgs_to_code(1e15), 0.05, 5.2)
    assert alpha == pytest.approx(3.936e-3, rel=1e-3)
    depth = kanagawa_gap_depth(Q_JUP, 0.05, alpha)
    assert depth == pytest.approx(0.0327, rel=3e-3)
    # nu ~ 1e-5 in units of r_p^2 Omega_p (the paper): nu / (r^2 Omega) = alpha (H/r)^2
    nu_p = units.nu_cgs_to_code(1e15) / (5.2 ** 2 * np.sqrt(1.0 / 5.2 ** 3))
    assert nu_p == pytest.approx(alpha * 0.05 ** 2, rel=1e-12)
    assert 0.5e-5 < nu_p < 2e-5


# ----------------------------------------------------------------------------- Kepler
def test_solve_kepler_residual():
    # Newton to |dE| < 1e-15: the residual of E - e sin E = M is round-off (< 1e-13 rad)
    m_anom = np.linspace(0.0, 2 * np.pi, 1001)
    for e in (0.0, 0.1, 0.5, 0.9, 0.99):
        ecc = solve_kepler(m_anom, e)
        resid = np.angle(np.exp(1j * (ecc - e * np.sin(ecc) - m_anom)))
        assert np.max(np.abs(resid)) < 1e-13


@pytest.mark.parametrize("e", [0.0, 0.3, 0.8])
def test_kepler_orbit_periodic_and_conserving(e):
    a, mu = 5.2, 1.0 + Q_JUP
    period = units.orbital_period(a, mu)
    x0, y0, vx0, vy0 = kepler_orbit(a, e, mu, 0.0, pomega=0.4)
    x1, y1, vx1, vy1 = kepler_orbit(a, e, mu, period, pomega=0.4)
    # returns to the start after one period: round-off only (measured < 1e-14 AU)
    assert np.allclose([x1, y1, vx1, vy1], [x0, y0, vx0, vy0], rtol=0, atol=1e-12)
    # at t = 0 at pericentre a (1 - e) along pomega
    assert np.hypot(x0, y0) == pytest.approx(a * (1 - e), rel=1e-14)
    assert np.arctan2(y0, x0) == pytest.approx(0.4, abs=1e-14)
    # energy -mu/(2a) and angular momentum sqrt(mu a (1-e^2)) along the orbit (round-off)
    t = np.linspace(0.0, period, 97)
    x, y, vx, vy = kepler_orbit(a, e, mu, t, pomega=0.4)
    energy = 0.5 * (vx ** 2 + vy ** 2) - mu / np.hypot(x, y)
    np.testing.assert_allclose(energy, -mu / (2 * a), rtol=1e-12)
    np.testing.assert_allclose(x * vy - y * vx, np.sqrt(mu * a * (1 - e ** 2)), rtol=1e-12)
    # half a period: apocentre
    xh, yh, _, _ = kepler_orbit(a, e, mu, 0.5 * period, pomega=0.4)
    assert np.hypot(xh, yh) == pytest.approx(a * (1 + e), rel=1e-12)
