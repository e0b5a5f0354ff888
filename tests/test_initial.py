"""Initial conditions (sphcore.initial): ring-lattice disc and viscous ring, Kepler body."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphcore import units
from sphcore.analytic import kepler_orbit, viscous_ring_dlog_sigma, viscous_ring_sigma
from sphcore.diagnostics import azimuthal_profile, orbital_elements
from sphcore.initial import (circular_body, disc_particles, initial_h, power_law_sigma,
                             power_law_sigma0, ring_particles)

DISC = dict(r_in=1.0, r_out=10.0, disc_mass=0.01, slope=0.75, m_star=1.0, h_over_r=0.05)
KEYS = ("x", "y", "vx", "vy", "m", "sigma", "h")


def _polar(d):
    r = np.hypot(d["x"], d["y"])
    v_r = (d["x"] * d["vx"] + d["y"] * d["vy"]) / r
    v_phi = (d["x"] * d["vy"] - d["y"] * d["vx"]) / r
    return r, v_r, v_phi


@pytest.mark.parametrize("n, slope", [(1_000, 0.75), (30_000, 0.75), (300_000, 0.75),
                                      (20_000, 0.0), (20_000, 2.0)])
def test_disc_count_mass_and_range(n, slope):
    d = disc_particles(n, **{**DISC, "slope": slope}, seed=1)
    assert set(KEYS) <= set(d) and all(d[k].dtype == np.float64 for k in KEYS)
    # cumulative rounding of the ring counts gives exactly n (required: within 1 %)
    assert d["x"].size == n
    # equal masses summing to disc_mass to round-off (measured 2e-16 relative)
    assert np.all(d["m"] == d["m"][0])
    assert d["m"].sum() == pytest.approx(DISC["disc_mass"], rel=1e-12)
    r = np.hypot(d["x"], d["y"])
    assert r.min() >= DISC["r_in"] and r.max() <= DISC["r_out"]
    np.testing.assert_allclose(d["sigma"], power_law_sigma(r, 0.01, 1.0, 10.0, slope), rtol=1e-14)


def test_power_law_sigma0_normalisation():
    # int 2 pi r Sigma_0 r^-s dr over [1, 10] = M (trapezoid on 2e5 points: 1e-9 accurate)
    r = np.linspace(1.0, 10.0, 200_001)
    for s in (0.0, 0.75, 1.5, 2.0):
        mass = np.trapezoid(2 * np.pi * r * power_law_sigma(r, 0.01, 1.0, 10.0, s), r)
        assert mass == pytest.approx(0.01, rel=1e-8)
    # reference disc (0.01 Msun, 1-10 AU, r^-3/4): Sigma_0 = 0.01 / (2 pi (10^1.25 - 1)/1.25)
    # = 1.1854e-4 Msun/AU^2 = 1053 g/cm^2 at 1 AU (306 g/cm^2 at 5.2 AU)
    assert power_law_sigma0(0.01, 1.0, 10.0, 0.75) == pytest.approx(1.1854e-4, rel=1e-4)
    assert units.sigma_code_to_cgs(power_law_sigma(5.2, 0.01, 1.0, 10.0, 0.75)) == \
        pytest.approx(306.0, rel=2e-3)


def test_disc_velocities_keplerian():
    d = disc_particles(20_000, **DISC, seed=2)
    r, v_r, v_phi = _polar(d)
    # v_r = 0 and v_phi = sqrt(G M / r): round-off only (measured 4e-16, 2e-16)
    assert np.max(np.abs(v_r / v_phi)) < 1e-12
    np.testing.assert_allclose(v_phi, np.sqrt(1.0 / r), rtol=1e-12)
    # pressure correction v_phi^2 = v_kep^2 (1 - (H/r)^2 (slope + 1)): 0.22 % below Kepler
    d = disc_particles(20_000, **DISC, seed=2, pressure_corrected=True)
    r, v_r, v_phi = _polar(d)
    np.testing.assert_allclose(v_phi ** 2, (1.0 / r) * (1 - 0.05 ** 2 * 1.75), rtol=1e-12)


def test_disc_pressure_correction_balances_forces():
    # radial force balance with a finite-difference pressure gradient of p = cs^2 Sigma:
    # v_phi^2 / r = G M / r^2 + (1/Sigma) dp/dr (relative residual < 1e-8: FD step 1e-5)
    d = disc_particles(5_000, **DISC, seed=2, pressure_corrected=True)
    r, _, v_phi = _polar(d)
    p = lambda rr: 0.05 ** 2 / rr * power_law_sigma(rr, 0.01, 1.0, 10.0, 0.75)
    eps = 1e-5 * r
    dpdr = (p(r + eps) - p(r - eps)) / (2 * eps)
    np.testing.assert_allclose(v_phi ** 2 / r, 1 / r ** 2 + dpdr / d["sigma"], rtol=1e-8)


def test_disc_lattice_is_quasi_regular():
    # nearest-neighbour distance vs the local spacing sqrt(m / Sigma): ~1 on the ring lattice
    # (square cells; a Poisson sample gives a broad distribution with median 0.47).
    # Measured for 30k particles: min 0.991, 5-95 % range 0.996 - 1.002, max 1.003.
    d = disc_particles(30_000, **DISC, seed=4)
    pts = np.column_stack([d["x"], d["y"]])
    tree = cKDTree(pts)
    dist, _ = tree.query(pts, k=2)
    ratio = dist[:, 1] / np.sqrt(d["m"] / d["sigma"])
    lo, hi = np.percentile(ratio, [5, 95])
    assert 0.95 < lo and hi < 1.05
    # initial h: about N_nb = 100 particles within 2h (measured median 100, 5-95 %: 98-102,
    # away from the edges, r in [2, 9])
    r = np.hypot(d["x"], d["y"])
    inner = np.where((r > 2.0) & (r < 9.0))[0][::50]
    counts = tree.query_ball_point(pts[inner], 2 * d["h"][inner], return_length=True)
    assert 95 < np.median(counts) < 105


def test_disc_cumulative_mass():
    # particle mass inside r vs analytic M(<r): off by at most one ring (where r cuts a ring
    # of N_k particles) plus m/2 from rounding; the largest ring (at 10 AU, 446 of 30k
    # particles) holds 1.5 % of the mass; measured max |dM| = 0.56 of its mass.
    d = disc_particles(30_000, **DISC, seed=5)
    r = np.sort(np.hypot(d["x"], d["y"]))
    m = d["m"][0]
    m_in = m * np.arange(1, r.size + 1)
    s0 = power_law_sigma0(0.01, 1.0, 10.0, 0.75)
    m_ref = 2 * np.pi * s0 * (r ** 1.25 - 1.0) / 1.25
    _, counts = np.unique(r, return_counts=True)
    # compare just after each particle (m_in) and just before (m_in - m): both bracket m_ref
    err = np.maximum(np.abs(m_in - m_ref), np.abs(m_in - m - m_ref))
    assert err.max() < counts.max() * m + m


def test_disc_seeded_and_phases_random():
    a = disc_particles(5_000, **DISC, seed=7)
    b = disc_particles(5_000, **DISC, seed=7)
    c = disc_particles(5_000, **DISC, seed=8)
    for k in KEYS:
        np.testing.assert_array_equal(a[k], b[k])
    # same ring radii, different azimuthal phases
    np.testing.assert_allclose(np.hypot(a["x"], a["y"]), np.hypot(c["x"], c["y"]), rtol=1e-14)
    assert not np.allclose(a["x"], c["x"])


# ----------------------------------------------------------------------------- viscous ring
RING = dict(tau0=0.02, r_min=0.5, r_max=1.5, ring_mass=1.0, r0=1.0, m_star=1.0, h_over_r=0.05)


def test_ring_particles_profile_and_mass():
    d = ring_particles(20_000, **RING, seed=1)
    assert d["x"].size == 20_000
    # the analytic mass inside [0.5, 1.5] R0 at tau = 0.02: 1 - 5.6e-7 (Gaussian tails);
    # measured 1 - 5.58e-7
    assert d["m"].sum() == pytest.approx(1.0, abs=1e-6)
    r = np.hypot(d["x"], d["y"])
    np.testing.assert_allclose(d["sigma"], viscous_ring_sigma(r, 0.02), rtol=1e-14)
    # mass-binned profile in 0.1 R0 bins across the ring core 0.8-1.2 R0 (~25 rings per
    # bin; at most about one ring misplaced across an edge): measured max 3.8 % -> 5 %
    edges = np.linspace(0.8, 1.2, 5)
    s = azimuthal_profile(d["x"], d["y"], d["m"], edges)
    xg = [np.linspace(a, b, 2001) for a, b in zip(edges[:-1], edges[1:])]
    ref = np.array([np.trapezoid(2 * np.pi * x * viscous_ring_sigma(x, 0.02), x) for x in xg])
    ref /= np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    assert np.max(np.abs(s / ref - 1)) < 0.05


def test_ring_particles_scaled_and_velocities():
    # R0 = 3 AU, M = 1e-4: radii scale with R0, Sigma with M / R0^2
    d = ring_particles(5_000, **{**RING, "r0": 3.0, "ring_mass": 1e-4}, seed=2)
    r, v_r, v_phi = _polar(d)
    assert 0.5 * 3.0 <= r.min() and r.max() <= 1.5 * 3.0
    np.testing.assert_allclose(d["sigma"], viscous_ring_sigma(r / 3.0, 0.02, 1e-4, 3.0), rtol=1e-14)
    assert np.max(np.abs(v_r / v_phi)) < 1e-12
    np.testing.assert_allclose(v_phi, np.sqrt(1.0 / r), rtol=1e-12)
    d = ring_particles(5_000, **{**RING, "r0": 3.0, "ring_mass": 1e-4}, seed=2,
                       pressure_corrected=True)
    r, _, v_phi = _polar(d)
    expected = (1.0 / r) * (1 + 0.05 ** 2 * (viscous_ring_dlog_sigma(r / 3.0, 0.02) - 1))
    np.testing.assert_allclose(v_phi ** 2, expected, rtol=1e-12)
    # sub-Keplerian outside the peak (pressure pushes outwards), super-Keplerian inside
    assert np.all(v_phi[r > 3.1] < np.sqrt(1.0 / r[r > 3.1]))
    assert np.all(v_phi[r < 2.9] > np.sqrt(1.0 / r[r < 2.9]))


# ----------------------------------------------------------------------------- bodies
@pytest.mark.parametrize("e", [0.0, 0.1, 0.5])
def test_circular_body(e):
    m_p, a = 9.55e-4, 5.2
    x, y, vx, vy = circular_body(a, m_p, 1.0, e=e, phase=0.7)
    # same state as the exact Kepler orbit at t = 0 (pericentre along phase), round-off
    np.testing.assert_allclose([x, y, vx, vy], kepler_orbit(a, e, 1.0 + m_p, 0.0, pomega=0.7),
                               rtol=1e-13, atol=1e-15)
    el = orbital_elements(x, y, vx, vy, 1.0 + m_p)
    assert el.a == pytest.approx(a, rel=1e-13)
    assert el.e == pytest.approx(e, abs=1e-13)
    if e > 0:
        assert el.pomega == pytest.approx(0.7, abs=1e-12)
    assert np.hypot(vx, vy) == pytest.approx(np.sqrt((1 + m_p) * (1 + e) / (a * (1 - e))), rel=1e-14)


def test_initial_h_is_the_smoothing_length_the_density_sum_finds():
    # the summary's h/H at 5.2 AU comes from initial_h (the power law); the density sum's h of
    # the particles there agrees with it within 1.0 % at 4,000-16,000 particles (measured), 3 % allowed
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    n, nb = 4000, 60
    cfg = validate({"name": "h", "disc": {"n_particles": n, "r_in": 1.0, "r_out": 10.0, "mass": 0.01},
                    "planets": [], "output": {"t_ref_radius": 5.2}, "sph": {"n_neighbours": nb}})
    g = Simulation.from_config(cfg, log=lambda m: None).gas
    r = np.hypot(g.x, g.y)
    near = (np.abs(r - 5.2) < 0.3) & (g.buffer == 0)
    h_expected = initial_h(5.2, n, 1.0, 10.0, 0.01, 0.75, nb)
    assert np.median(g.h[near]) == pytest.approx(h_expected, rel=0.03)


def test_mass_law_caps_h_over_H():
    """disc.max_h_over_H = 2: at 20,000 particles and 60 neighbours equal masses would have h/H
    2.8 at 1 AU; with the law the initial h/H is 2 inside r_b (1.8 AU) and the equal-mass value
    outside, the count is n and the mass is the disc's. The masses fall as r^1.25 inside r_b."""
    from sphcore.initial import mass_law
    n, nb = 20_000, 60
    law = mass_law(n, 1.0, 10.0, 0.01, 0.75, nb, 0.05, 2.0)
    r = np.geomspace(1.0, 10.0, 50)
    h_over_H = initial_h(r, n, 1.0, 10.0, 0.01, 0.75, nb, law) / (0.05 * r)
    assert h_over_H.max() == pytest.approx(2.0, rel=1e-9)
    np.testing.assert_allclose(h_over_H[r <= law.r_b], 2.0, rtol=1e-9)
    assert 1.0 < law.r_b < 10.0
    d = disc_particles(n, **DISC, seed=1, n_neighbours=nb, law=law)
    assert d["x"].size == n
    # the lattice's rings carry the law's mass at their radius: 1e-4 of the disc (measured 3e-6)
    assert d["m"].sum() == pytest.approx(0.01, rel=1e-4)
    rr = np.hypot(d["x"], d["y"])
    inner = rr < 0.9 * law.r_b
    np.testing.assert_allclose(d["m"][inner], law.m_out * (rr[inner] / law.r_b) ** 1.25, rtol=1e-12)
    assert np.all(d["m"][rr > law.r_b] == law.m_out)


def test_graded_lattice_has_the_power_law_density():
    """Unequal masses sum to the disc's Sigma: the density sum of the graded lattice (the law of
    max_h_over_H = 2 at 8,000 particles) follows Sigma_0 r^-3/4 within 3 % (median over 0.5 AU
    rings inside the disc; measured within 0.8 %), and its h/H at 1.5 AU is the cap within 5 %. A
    cap that n particles cannot meet is refused, naming the field."""
    from sphcore.config import ConfigError, validate
    from sphcore.simulation import Simulation
    with pytest.raises(ConfigError, match=r"disc\.max_h_over_H: 8000 particles cannot keep h/H <= 1"):
        validate({"name": "graded", "disc": {"n_particles": 8000, "max_h_over_H": 1.0}, "planets": [],
                  "output": {"t_ref_radius": 5.2}, "sph": {"n_neighbours": 60}})
    cfg = validate({"name": "graded", "disc": {"n_particles": 8000, "max_h_over_H": 2.0},
                    "planets": [], "output": {"t_ref_radius": 5.2}, "sph": {"n_neighbours": 60}})
    g = Simulation.from_config(cfg, log=lambda m: None).gas
    r = np.hypot(g.x, g.y)
    own = g.buffer == 0
    for lo in np.arange(1.5, 9.0, 0.5):
        ring = own & (r >= lo) & (r < lo + 0.5)
        ratio = g.sigma[ring] / power_law_sigma(r[ring], 0.01, 1.0, 10.0, 0.75)
        assert np.median(ratio) == pytest.approx(1.0, abs=0.03), lo
    near = own & (np.abs(r - 1.5) < 0.1)
    assert np.median(g.h[near] / (0.05 * r[near])) == pytest.approx(2.0, rel=0.05)
