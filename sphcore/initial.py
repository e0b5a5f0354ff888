"""Initial conditions (code units: G = 1, AU, Msun, yr/2pi).

Equal-mass gas particles on quasi-regular rings (docs/physics.md, "Initial conditions"), for the
power-law disc Sigma ~ r^-slope and for the Lynden-Bell & Pringle viscous ring, and a
Keplerian body.

Ring lattice (shared by both profiles).  For a target Sigma(r) on [r_lo, r_hi] with total
mass M and particle mass m = M / n, the local inter-particle spacing is
dl(r) = sqrt(m / Sigma(r)).  With the "ring count" coordinate

    s(r) = int_{r_lo}^{r} dr' / dl(r') = int sqrt(Sigma / m) dr'

the annulus edges are placed at equal steps in s, s_k = k s(r_hi) / K with
K = round(s(r_hi)), so each annulus has width ~ dl (stretched by < 1/(2K) to end exactly at
r_hi).  Annulus k gets N_k = round(M(<e_{k+1})/m) - round(M(<e_k)/m) particles (cumulative
rounding: the total is exactly n and the cumulative mass is never off by more than m/2);
N_k ~ 2 pi r dl Sigma / m = 2 pi r / dl, i.e. azimuthal spacing ~ radial spacing.  The ring
radius is the annulus' mass median; the ring gets a random azimuthal phase from a seeded
numpy Generator.  Finally the particle masses are set to M_total / N so the total is exact.
"""
from dataclasses import dataclass

import numpy as np

from .analytic import equilibrium_v_phi, viscous_ring_dlog_sigma, viscous_ring_sigma

__all__ = [
    "MassLaw",
    "mass_law",
    "power_law_sigma0",
    "power_law_sigma",
    "disc_particles",
    "ring_particles",
    "circular_body",
]

_N_GRID = 200_001   # quadrature grid of the lattice construction (cumulative trapezoid)


def power_law_sigma0(disc_mass, r_in, r_out, slope):
    """Sigma_0 (at r = 1 AU) of Sigma = Sigma_0 r^-slope holding disc_mass in [r_in, r_out]:
    M = 2 pi Sigma_0 (r_out^{2-s} - r_in^{2-s}) / (2 - s)   (s != 2), 2 pi Sigma_0 ln(r_out/r_in)
    (s = 2)."""
    if abs(2.0 - slope) < 1e-12:
        integral = np.log(r_out / r_in)
    else:
        integral = (r_out ** (2.0 - slope) - r_in ** (2.0 - slope)) / (2.0 - slope)
    return disc_mass / (2.0 * np.pi * integral)


def power_law_sigma(r, disc_mass, r_in, r_out, slope):
    """Sigma(r) = Sigma_0 r^-slope, normalised by `power_law_sigma0` (not truncated)."""
    return power_law_sigma0(disc_mass, r_in, r_out, slope) * np.asarray(r, dtype=np.float64) ** -slope


def _cumtrapz(f, x):
    out = np.empty_like(x)
    out[0] = 0.0
    np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(x), out=out[1:])
    return out


def _ring_lattice(sigma_func, r_lo, r_hi, n):
    """Ring radii and particle counts following sigma_func on [r_lo, r_hi] (module docstring).
    Returns (r_ring, n_ring, total_mass) with sum(n_ring) == n; empty rings dropped."""
    r_g = np.linspace(r_lo, r_hi, _N_GRID)
    sig_g = np.asarray(sigma_func(r_g), dtype=np.float64)
    m_cum = _cumtrapz(2.0 * np.pi * r_g * sig_g, r_g)
    total = m_cum[-1]
    m_part = total / n
    s_g = _cumtrapz(np.sqrt(np.maximum(sig_g, 0.0) / m_part), r_g)
    n_rings = max(1, int(round(s_g[-1])))
    r_edges = np.interp(np.linspace(0.0, s_g[-1], n_rings + 1), s_g, r_g)
    r_edges[0], r_edges[-1] = r_lo, r_hi
    m_edges = np.interp(r_edges, r_g, m_cum)
    n_cum = np.rint(m_edges / m_part).astype(np.int64)
    n_cum[0], n_cum[-1] = 0, n
    n_ring = np.diff(n_cum)
    r_ring = np.interp(0.5 * (m_edges[1:] + m_edges[:-1]), m_cum, r_g)
    keep = n_ring > 0
    return r_ring[keep], n_ring[keep], total


def _place_rings(r_ring, n_ring, rng):
    phases = rng.uniform(0.0, 2.0 * np.pi, size=r_ring.size)
    r = np.repeat(r_ring, n_ring)
    ring_id = np.repeat(np.arange(r_ring.size), n_ring)
    start = np.concatenate(([0], np.cumsum(n_ring)[:-1]))
    k = np.arange(r.size) - np.repeat(start, n_ring)
    phi = phases[ring_id] + 2.0 * np.pi * k / np.repeat(n_ring, n_ring)
    return r, phi


def _assemble(r, phi, m_each, sigma, v_phi, n_neighbours):
    cos_p, sin_p = np.cos(phi), np.sin(phi)
    n = r.size
    return {
        "x": r * cos_p,
        "y": r * sin_p,
        "vx": -v_phi * sin_p,
        "vy": v_phi * cos_p,
        "m": np.array(np.broadcast_to(m_each, (n,)), dtype=np.float64),
        "sigma": sigma,
        # initial guess: N_nb particles inside the support radius 2h, pi (2h)^2 Sigma = N_nb m
        "h": 0.5 * np.sqrt(n_neighbours * m_each / (np.pi * sigma)),
    }


@dataclass(frozen=True)
class MassLaw:
    """The particle mass of the power-law disc against radius (`mass_law`):

        m(r) = m_out min(1, r / r_b)^(2 - slope),

    equal masses m_out beyond r_b, and inside r_b lighter particles whose initial h/H stays at
    its value at r_b (h ~ sqrt(m / Sigma), H ~ r: h/H constant needs m ~ Sigma r^2 ~ r^(2-slope)).
    r_b = 0: equal masses everywhere."""
    m_out: float
    r_b: float = 0.0
    exponent: float = 0.0

    def mass(self, r):
        r = np.asarray(r, dtype=np.float64)
        if self.r_b <= 0.0:
            return np.full(r.shape, self.m_out)
        return self.m_out * np.minimum(1.0, r / self.r_b) ** self.exponent


def mass_law(n, r_in, r_out, disc_mass, slope, n_neighbours, h_over_r=0.05, max_h_over_H=0.0):
    """The `MassLaw` of n particles holding disc_mass on [r_in, r_out]: equal masses disc_mass / n
    (max_h_over_H = 0, the paper's), or the law whose initial h/H (h of `initial_h`, H = (H/r) r)
    is nowhere above max_h_over_H, with n particles in all: equal masses m_out where their h/H is
    below it, and inside r_b, where equal masses m_out would reach it, m ~ r^(2 - slope). m_out
    from n = int 2 pi r Sigma / m(r) dr (bisection in log m_out: the count falls as m_out, and with
    it r_b, grows, to its least value, h/H = max_h_over_H everywhere, at r_b = r_out; ValueError
    if n is fewer)."""
    if max_h_over_H <= 0.0:
        return MassLaw(disc_mass / n)
    sigma0 = power_law_sigma0(disc_mass, r_in, r_out, slope)
    coeff = 0.5 * np.sqrt(n_neighbours / (np.pi * sigma0)) / h_over_r   # h/H = coeff sqrt(m) r^(slope/2 - 1)
    r_g = np.geomspace(r_in, r_out, 4001)

    def law(m_out):
        r_b = (max_h_over_H / (coeff * np.sqrt(m_out))) ** (1.0 / (0.5 * slope - 1.0))
        return MassLaw(m_out, r_b if r_b > r_in else 0.0, 2.0 - slope)

    def count(m_out):
        f = 2.0 * np.pi * r_g * sigma0 * r_g ** -slope / law(m_out).mass(r_g)
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(r_g)))

    # with r_b beyond r_out (h/H = max_h_over_H everywhere) the count no longer depends on m_out:
    # the fewest particles that meet the cap
    m_all = (max_h_over_H / coeff) ** 2 * r_out ** (2.0 - slope)   # m_out whose r_b is r_out
    fewest = count(m_all)
    if fewest > n:
        raise ValueError(f"max_h_over_H: {n} particles cannot keep h/H <= {max_h_over_H:g} (that needs at least "
                         f"{fewest:.0f}; {n} give h/H {max_h_over_H * np.sqrt(fewest / n):.3g} everywhere)")
    lo, hi = min(np.log(m_all), np.log(disc_mass / n)) - 1.0, np.log(m_all)
    while count(np.exp(lo)) < n:
        lo -= 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if count(np.exp(mid)) > n else (lo, mid)
    return law(np.exp(0.5 * (lo + hi)))


def initial_h(r, n, r_in, r_out, disc_mass, slope, n_neighbours, law=None):
    """The initial smoothing length of the power-law disc at radius r (`_assemble`): n_neighbours
    particles of mass m(r) inside 2h, h = sqrt(N_nb m / (pi Sigma(r))) / 2, m = disc_mass / n or
    the `MassLaw` law's."""
    sigma = power_law_sigma0(disc_mass, r_in, r_out, slope) * r ** -slope
    m = disc_mass / n if law is None else law.mass(r)
    return 0.5 * np.sqrt(n_neighbours * m / (np.pi * sigma))


def buffer_extent(n, r_in, r_out, disc_mass, slope, n_neighbours, buffer, buffer_out=None, law=None):
    """(r_lo, r_hi): the disc [r_in, r_out] with `buffer` initial smoothing lengths of the power
    law added beyond the inner edge and `buffer_out` (None: `buffer`) beyond the outer one (the
    held annuli of `disc_particles`; the inner one at most to r_in / 2); 0: none at that edge.
    law: the particles' `MassLaw` (None: equal masses)."""
    buffer_out = buffer if buffer_out is None else buffer_out
    h_in, h_out = (initial_h(r, n, r_in, r_out, disc_mass, slope, n_neighbours, law) for r in (r_in, r_out))
    lo = max(r_in - buffer * h_in, 0.5 * r_in) if buffer > 0.0 else r_in
    hi = r_out + buffer_out * h_out if buffer_out > 0.0 else r_out
    return lo, hi


def disc_particles(n, r_in, r_out, disc_mass, slope, m_star, h_over_r, seed=0,
                   pressure_corrected=False, n_neighbours=100, buffer=0.0, buffer_out=None, law=None):
    """Equal-mass particles for Sigma = Sigma_0 r^-slope on [r_in, r_out] (docs/physics.md, initial
    conditions; reference slope 3/4), star at the origin, quasi-regular ring lattice (module
    docstring).  Exactly n particles (the ring construction rounds cumulatively), each of
    mass disc_mass / n, so the total is disc_mass to round-off. law: a `MassLaw` with r_b > 0
    (`disc.max_h_over_H`): the lattice of the number density Sigma / m(r) instead, each particle
    of mass m(r) at its ring's radius (the disc then holds disc_mass to the lattice's rounding,
    ~1e-4).

    Velocities: v_r = 0, v_phi = sqrt(G m_star / r) or, with pressure_corrected=True,
    v_phi^2 = v_kep^2 (1 - (H/r)^2 (slope + 1)).

    Returns a dict of float64 arrays x, y, vx, vy, m, sigma (analytic Sigma at the particle),
    h (initial smoothing length with n_neighbours inside 2h: h = sqrt(N_nb m/(pi Sigma))/2).

    buffer > 0: the lattice continues the same Sigma for `buffer` initial smoothing lengths
    (h of the power law at the edge) beyond r_in and for `buffer_out` (None: `buffer`) beyond
    r_out with particles of the same mass (the inner annulus at most to r_in / 2), and the dict
    has "buffer" (uint8: 1 inside r_in, 2 outside r_out, 0 in the disc: the held annuli of
    `physics/buffers.py`). The disc proper then holds n particles and
    disc_mass up to the rings that straddle its edges (+0.2 % at n = 36,000 and 100 neighbours,
    +4.6 % at 1,000 and 40).
    """
    rng = np.random.default_rng(seed)
    sigma0 = power_law_sigma0(disc_mass, r_in, r_out, slope)

    def sig(r):
        return sigma0 * r ** -slope

    m_each = disc_mass / n
    buffer_out = buffer if buffer_out is None else buffer_out
    graded = law is not None and law.r_b > 0.0
    lo, hi = buffer_extent(n, r_in, r_out, disc_mass, slope, n_neighbours, buffer, buffer_out, law if graded else None)
    if graded:   # the lattice of the number density, masses from the law
        def density(r):
            return sig(r) / law.mass(r)

        def count(a, b):
            r_g = np.linspace(a, b, _N_GRID)
            return _cumtrapz(2.0 * np.pi * r_g * density(r_g), r_g)[-1]

        n_all = int(n) if lo == r_in and hi == r_out else int(round(n * count(lo, hi) / count(r_in, r_out)))
        r_ring, n_ring, _ = _ring_lattice(density, lo, hi, n_all)
    else:
        n_all = int(n) if lo == r_in and hi == r_out else \
            int(round(n * power_law_sigma0(disc_mass, r_in, r_out, slope) / power_law_sigma0(disc_mass, lo, hi, slope)))
        r_ring, n_ring, _ = _ring_lattice(sig, lo, hi, n_all)
    r, phi = _place_rings(r_ring, n_ring, rng)
    v_phi = equilibrium_v_phi(r, m_star, h_over_r, -float(slope), pressure_corrected)
    if graded:
        m_each = law.mass(r)
    out = _assemble(r, phi, m_each, sig(r), v_phi, n_neighbours)
    if lo < r_in or hi > r_out:
        out["buffer"] = ((r < r_in).astype(np.uint8) + 2 * (r > r_out).astype(np.uint8)).astype(np.uint8)
    return out


def ring_particles(n, tau0, r_min, r_max, ring_mass, r0, m_star, h_over_r, seed=0,
                   pressure_corrected=False, n_neighbours=100):
    """Equal-mass particles following the viscous-ring solution `viscous_ring_sigma`(x, tau0)
    (total mass ring_mass, radius r0) between r_min * r0 and r_max * r0, on the same ring
    lattice as `disc_particles` (annuli of width = local spacing sqrt(m/Sigma), counts from the
    cumulative mass by quadrature).  The particles carry the analytic mass inside the range,
    ring_mass * int_{r_min}^{r_max} 2 pi x Sigma dx (a fraction 1 - O(exp(-dx^2/tau0))), so
    their Sigma matches the analytic Sigma with M = ring_mass; exactly n particles.

    Velocities Keplerian around m_star; pressure_corrected uses the analytic
    d ln Sigma / d ln r (`viscous_ring_dlog_sigma`).  Returns the same dict as disc_particles.
    """
    rng = np.random.default_rng(seed)

    def sig(r):
        return viscous_ring_sigma(r / r0, tau0, ring_mass, r0)

    r_ring, n_ring, total = _ring_lattice(sig, r_min * r0, r_max * r0, int(n))
    r, phi = _place_rings(r_ring, n_ring, rng)
    dlog = viscous_ring_dlog_sigma(r / r0, tau0) if pressure_corrected else 0.0
    v_phi = equilibrium_v_phi(r, m_star, h_over_r, dlog, pressure_corrected)
    return _assemble(r, phi, total / r.size, sig(r), v_phi, n_neighbours)


def circular_body(a, m_p, m_star, e=0.0, phase=0.0):
    """Body on a prograde Kepler orbit around the star, placed at pericentre.

    Position and velocity relative to the star, with mu = G (m_star + m_p) (the relative
    two-body orbit; the caller places star and planet about their barycentre if wanted):
        r_peri = a (1 - e),  v_peri = sqrt(mu (1 + e) / (a (1 - e)))  (e = 0: v = sqrt(mu / a)),
    pericentre at angle `phase` from the x axis, velocity perpendicular (counter-clockwise).
    Returns (x, y, vx, vy) floats; matches `analytic.kepler_orbit(a, e, mu, 0, pomega=phase)`.
    """
    mu = m_star + m_p
    r_p = a * (1.0 - e)
    v_p = np.sqrt(mu * (1.0 + e) / r_p)
    c, s = np.cos(phase), np.sin(phase)
    return float(r_p * c), float(r_p * s), float(-v_p * s), float(v_p * c)


def equilibrium_vphi(x, y, ax, ay, m, x0, y0, mode, r_lo, r_hi, n_bins):
    """v_phi with v_phi^2 / r = -a_r (a the total acceleration of one SPH evaluation of the initial
    state: pressure, viscosity, gravity; star at (x0, y0)), so that the SPH radial force balance,
    including the sharp edges and the lattice's own pressure-gradient error, holds at t = 0
    (`disc.equilibrium_start`): mode 'particle' per particle, 'binned' from the mass-weighted mean
    of -r a_r in n_bins radial bins on [r_lo, r_hi], interpolated to the particles. Clipped at 0."""
    from .physics.damping import radial_table

    dx, dy = x - x0, y - y0
    r = np.hypot(dx, dy)
    v2 = -(ax * dx + ay * dy)     # -r a_r
    if mode == "binned":
        rc, v2c = radial_table(r, v2, m, r_lo, r_hi, n_bins)
        v2 = np.interp(r, rc, v2c)
    return np.sqrt(np.maximum(v2, 0.0))
