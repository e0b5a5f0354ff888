"""Diagnostics (sphcore.diagnostics): orbital elements, profiles, maps, conserved sums."""
import numpy as np
import pytest

from sphcore import units
from sphcore.analytic import kepler_orbit
from sphcore.diagnostics import (angular_momentum, azimuthal_profile, azimuthal_profile_kernel, azimuthal_profile_sph,
                                 bin_centres, disc_mass, linear_momentum,
                                 mass_budget, orbital_elements, sigma_map)
from sphcore.initial import disc_particles, power_law_sigma, power_law_sigma0

DISC = dict(r_in=1.0, r_out=10.0, disc_mass=0.01, slope=0.75, m_star=1.0, h_over_r=0.05)


def _annulus_mean_sigma(edges, disc_mass, r_in, r_out, slope):
    """Exact annulus average of Sigma_0 r^-slope: 2 pi Sigma_0 int r^{1-s} dr / area."""
    s0 = power_law_sigma0(disc_mass, r_in, r_out, slope)
    mass = 2 * np.pi * s0 * (edges[1:] ** (2 - slope) - edges[:-1] ** (2 - slope)) / (2 - slope)
    return mass / (np.pi * (edges[1:] ** 2 - edges[:-1] ** 2))


@pytest.fixture(scope="module")
def disc():
    return disc_particles(40_000, seed=3, **DISC)


# ----------------------------------------------------------------------------- orbits
def _random_bound_states(n, seed):
    rng = np.random.default_rng(seed)
    m_p = 10.0 ** rng.uniform(-6, -2, n)
    r = rng.uniform(0.5, 20.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    # speed 0.3 ... 1.3 v_circ (< sqrt(2) v_circ: bound), random direction (some retrograde)
    v = rng.uniform(0.3, 1.3, n) * np.sqrt((1.0 + m_p) / r)
    psi = rng.uniform(0, 2 * np.pi, n)
    # arbitrary star state: elements are relative, so the star's own motion must not matter
    star = rng.normal(size=4) * 0.01
    return m_p, star, (star[0] + r * np.cos(phi), star[1] + r * np.sin(phi),
                       star[2] + v * np.cos(psi), star[3] + v * np.sin(psi))


def test_orbital_elements_match_rebound():
    rebound = pytest.importorskip("rebound")
    m_p, star, (x, y, vx, vy) = _random_bound_states(200, seed=42)
    el = orbital_elements(x - star[0], y - star[1], vx - star[2], vy - star[3], 1.0 + m_p)
    a_rb, e_rb, pomega_rb, f_rb, l_rb = (np.empty(200) for _ in range(5))
    for i in range(200):
        sim = rebound.Simulation()
        sim.G = 1.0
        sim.add(m=1.0, x=star[0], y=star[1], vx=star[2], vy=star[3])
        sim.add(m=m_p[i], x=x[i], y=y[i], vx=vx[i], vy=vy[i])
        o = sim.particles[1].orbit(primary=sim.particles[0])
        a_rb[i], e_rb[i], pomega_rb[i], f_rb[i], l_rb[i] = o.a, o.e, o.pomega, o.f, o.l
    # measured (e from 0.04 to 0.999999): max |da/a| = 8e-16, max |de| = 3e-16 (round-off)
    np.testing.assert_allclose(el.a, a_rb, rtol=1e-10, atol=0)
    np.testing.assert_allclose(el.e, e_rb, rtol=0, atol=1e-9)
    # angles (also the ~90 retrograde orbits, which REBOUND puts at inc = pi with the same
    # pomega, f, l as ours), for e > 1e-3 (pomega, f ill-conditioned as e -> 0): measured
    # 7e-14 rad for pomega and f, 4e-11 rad for l (at e = 0.999999, E from f is ill-conditioned).
    wrap = lambda d: np.abs(np.angle(np.exp(1j * d)))
    sel = e_rb > 1e-3
    assert sel.sum() > 190
    assert wrap(el.pomega[sel] - pomega_rb[sel]).max() < 1e-9
    assert wrap(el.f[sel] - f_rb[sel]).max() < 1e-9
    assert wrap(el.mean_longitude[sel] - l_rb[sel]).max() < 1e-9


def test_orbital_elements_along_kepler_orbit():
    # a, e, pomega constant and the mean longitude advancing at n = sqrt(mu/a^3) on the exact
    # two-body orbit (round-off: measured < 1e-13 relative / rad)
    a, e, mu, pomega = 5.2, 0.18, 1.0 + 9.55e-4, 1.1
    t = np.linspace(0.0, 0.99 * units.orbital_period(a, mu), 50)
    el = orbital_elements(*kepler_orbit(a, e, mu, t, pomega=pomega), mu)
    np.testing.assert_allclose(el.a, a, rtol=1e-12)
    np.testing.assert_allclose(el.e, e, rtol=1e-11)
    np.testing.assert_allclose(el.pomega, pomega, atol=1e-11)
    dl = el.mean_longitude - (pomega + np.sqrt(mu / a ** 3) * t)
    assert np.max(np.abs(np.angle(np.exp(1j * dl)))) < 1e-11


def test_orbital_elements_circular():
    # circular orbit: e = 0 to round-off, a = r
    r = np.array([1.0, 5.2, 10.4])
    el = orbital_elements(r, 0 * r, 0 * r, np.sqrt(1.0 / r), 1.0)
    np.testing.assert_allclose(el.a, r, rtol=1e-14)
    assert np.all(el.e < 1e-14)


# ----------------------------------------------------------------------------- profiles
def test_azimuthal_profile_conserves_mass(disc):
    # sum Sigma_k * area_k = total particle mass (exact up to round-off, 1e-15 relative),
    # also for an off-centre star and unequal bins
    edges = np.sort(np.concatenate(([0.0, 12.0], np.random.default_rng(0).uniform(0, 12, 30))))
    for centre in ((0.0, 0.0), (0.3, -0.2)):
        s = azimuthal_profile(disc["x"], disc["y"], disc["m"], edges, centre=centre)
        mass = np.sum(s * np.pi * (edges[1:] ** 2 - edges[:-1] ** 2))
        assert mass == pytest.approx(DISC["disc_mass"], rel=1e-13)


def test_azimuthal_profile_reproduces_power_law(disc):
    # 9 bins of 1 AU, 40k particles: the ring lattice has 9-21 rings per bin, and a bin's
    # mass is off by at most ~one ring where rings straddle the edges; measured max error
    # 4.3 % (independent of the seed: only the phases change) -> bound 5 %.
    edges = np.linspace(1.0, 10.0, 10)
    s = azimuthal_profile(disc["x"], disc["y"], disc["m"], edges)
    ref = _annulus_mean_sigma(edges, **{k: DISC[k] for k in ("disc_mass", "r_in", "r_out", "slope")})
    assert np.max(np.abs(s / ref - 1.0)[1:-1]) < 0.05
    # and the fitted power-law slope over all bins: measured 0.748
    slope = -np.polyfit(np.log(bin_centres(edges)), np.log(s), 1)[0]
    assert slope == pytest.approx(DISC["slope"], abs=0.03)


def test_azimuthal_profile_sph(disc):
    # mean particle sigma per bin: equals the analytic Sigma at the ring radii, so within the
    # variation of r^-0.75 across a bin (0.1 AU bins at r >= 1: < 8 %; measured < 0.3 %);
    # NaN for empty bins
    edges = np.array([0.2, 0.5, 1.0, 1.1, 5.0, 5.1, 9.9, 10.0, 11.0])
    s = azimuthal_profile_sph(disc["x"], disc["y"], disc["sigma"], edges)
    assert np.isnan(s[0]) and np.isnan(s[1]) and np.isnan(s[-1])
    mid = bin_centres(edges)
    s0 = power_law_sigma0(0.01, 1.0, 10.0, 0.75)
    for k in (2, 4, 6):
        assert s[k] == pytest.approx(s0 * mid[k] ** -0.75, rel=0.08)


# ----------------------------------------------------------------------------- maps
def test_sigma_map_integrates_to_disc_mass(disc):
    # map covering the whole disc (all kernels inside): sum * pixel area = disc mass.  Here the
    # pixel (0.055 AU) is 0.42 h_min; measured error 1.2e-7 (20k particles with a 0.11 AU
    # pixel = 0.6 h_min: 5e-7), so the 1 % bound is generous: the sampled M4 sum converges
    # fast for h >~ pixel.
    sig, xc, yc = sigma_map(disc["x"], disc["y"], disc["m"], disc["h"], (-11, 11, -11, 11), 400)
    assert sig.shape == (400, 400) and xc.size == 400 and yc.size == 400
    area = (xc[1] - xc[0]) * (yc[1] - yc[0])
    assert sig.sum() * area == pytest.approx(DISC["disc_mass"], rel=0.01)
    # away from the edges the map follows Sigma_0 r^-0.75: mean over the annulus 4-6 AU
    # within 1 % (measured 3e-5)
    xx, yy = np.meshgrid(xc, yc)
    rr = np.hypot(xx, yy)
    sel = (rr > 4.0) & (rr < 6.0)
    ref = power_law_sigma0(0.01, 1.0, 10.0, 0.75) * rr[sel] ** -0.75
    assert np.mean(sig[sel]) / np.mean(ref) == pytest.approx(1.0, rel=0.01)


def test_sigma_map_single_particle_and_orientation():
    # one particle at a pixel centre: peak m W(0, h); rows are y (shape (ny, nx))
    sig, xc, yc = sigma_map(np.array([0.25]), np.array([-0.75]), np.array([2.0]),
                            np.array([0.3]), (-1, 1, -2, 2), (40, 80))
    assert sig.shape == (80, 40)
    k, i = np.unravel_index(np.argmax(sig), sig.shape)
    assert xc[i] == pytest.approx(0.275) or xc[i] == pytest.approx(0.225)
    assert yc[k] == pytest.approx(-0.725) or yc[k] == pytest.approx(-0.775)
    assert sig.sum() * 0.05 * 0.05 == pytest.approx(2.0, rel=1e-3)


# ----------------------------------------------------------------------------- conserved
def test_angular_and_linear_momentum(disc):
    # Keplerian ring lattice: L_z = sum m r v_kep; analytic int 2 pi r Sigma sqrt(r) dr is
    # matched to 1e-4 (measured 4e-6: ring radii at the annulus mass medians).
    s0 = power_law_sigma0(0.01, 1.0, 10.0, 0.75)
    lz_ref = 2 * np.pi * s0 * (10.0 ** 1.75 - 1.0) / 1.75
    lz = angular_momentum(disc["x"], disc["y"], disc["vx"], disc["vy"], disc["m"])
    assert lz == pytest.approx(lz_ref, rel=1e-4)
    # equally spaced particles on each ring: sum m v = 0 to round-off (6e-18 of sum m|v|)
    px, py = linear_momentum(disc["vx"], disc["vy"], disc["m"])
    scale = np.sum(disc["m"] * np.hypot(disc["vx"], disc["vy"]))
    assert abs(px) < 1e-12 * scale and abs(py) < 1e-12 * scale
    # bodies: star at rest at the origin + a circular planet at 5.2 AU
    bx, by, bvx, bvy, bm = (np.array(v) for v in ([0, 5.2], [0, 0], [0, 0], [0, 0.44], [1, 1e-3]))
    lz_b = angular_momentum(disc["x"], disc["y"], disc["vx"], disc["vy"], disc["m"],
                            bx, by, bvx, bvy, bm)
    assert lz_b - lz == pytest.approx(1e-3 * 5.2 * 0.44, rel=1e-12)
    assert linear_momentum(disc["vx"], disc["vy"], disc["m"], bvx, bvy, bm)[1] == \
        pytest.approx(py + 0.44e-3, rel=1e-12)


def test_disc_mass_and_budget():
    m = np.full(1000, 1e-5)
    assert disc_mass(m) == pytest.approx(0.01, rel=1e-14)
    b = mass_budget(0.006, [1e-3, 5e-4], 2e-3, 5e-4, 0.01)
    assert b["accreted"] == pytest.approx(1.5e-3)
    assert abs(b["residual"]) < 1e-17 and abs(b["relative_residual"]) < 1e-14
    b = mass_budget(0.006, 1e-3, 2e-3, 5e-4, 0.01)      # a scalar for one planet
    assert b["residual"] == pytest.approx(5e-4, rel=1e-12)


def test_kernel_profile_keeps_mass_and_does_not_alias_the_ring_lattice():
    """The azimuthal mean of the SPH field on the initial ring lattice (3000 particles, 30
    neighbours: h/H ~ 2.4 at 5 AU) is the power law to 0.4 % in 3-8 AU (measured 0.0042; the
    quadrature and the lattice's own scatter), and int 2 pi r <Sigma> dr is the particles' mass
    to 3e-8 (measured; 1e-6 asserted). The mass in 40 annuli over the same radii, narrower than
    the ring spacing there, is off by up to 1.9x (the rings alias against the bins)."""
    g = disc_particles(3000, seed=1, n_neighbours=30, **DISC)
    r = np.linspace(0.1, 12.0, 400)
    s = azimuthal_profile_kernel(g["x"], g["y"], g["m"], g["h"], r)
    assert abs(np.trapezoid(2 * np.pi * r * s, r) / g["m"].sum() - 1.0) < 1e-6
    r_eval = np.linspace(3.0, 8.0, 41)
    f = azimuthal_profile_kernel(g["x"], g["y"], g["m"], g["h"], r_eval) / power_law_sigma(r_eval, 0.01, 1.0, 10.0, 0.75)
    assert np.abs(f - 1.0).max() < 0.01
    edges = np.linspace(3.0, 8.0, 41)
    f_bins = azimuthal_profile(g["x"], g["y"], g["m"], edges) / power_law_sigma(bin_centres(edges), 0.01, 1.0, 10.0, 0.75)
    assert np.abs(f_bins - 1.0).max() > 0.5
