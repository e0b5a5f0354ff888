"""Analytic reference solutions and estimates (all in code units: G = 1, AU, Msun, yr/2pi).

These are the independent checks listed in docs/physics.md: the Lynden-Bell & Pringle (1974)
viscous ring, the Eggleton (1983) Roche-lobe radius, the type II migration rate
3 nu / (2 r), the Kanagawa et al. (2015) gap depth, and an exact two-body Kepler orbit and
its inverse (the osculating elements), and the pressure-corrected circular velocity of a
power-law disc.
"""
from collections import namedtuple

import numpy as np
from scipy.special import ive

__all__ = [
    "viscous_ring_sigma",
    "viscous_ring_dlog_sigma",
    "ring_tau",
    "eggleton_roche_radius",
    "type2_migration_rate",
    "kanagawa_gap_depth",
    "alpha_from_nu",
    "solve_kepler",
    "kepler_orbit",
    "OrbitalElements",
    "orbital_elements",
    "equilibrium_v_phi",
]


# ----------------------------------------------------------------------------- viscous ring
def viscous_ring_sigma(x, tau, mass=1.0, r0=1.0):
    """Lynden-Bell & Pringle (1974) spreading ring (docs/physics.md, "Viscous ring analytic solution").

        Sigma(x, tau) = M / (pi R0^2) * tau^-1 * x^-1/4 * exp(-(1 + x^2)/tau) * I_{1/4}(2x/tau)

    with x = R/R0 and tau = 12 nu t / R0^2 (see `ring_tau`).  For small tau the two factors
    exp(-(1+x^2)/tau) and I_{1/4}(2x/tau) under/overflow separately, so the exponentially
    scaled Bessel function ive(nu, z) = I_nu(z) exp(-z) is used and the exponents combined:
    exp(-(1+x^2)/tau + 2x/tau) = exp(-(1-x)^2/tau).  Stable down to tau ~ 1e-6 and below.

    It conserves angular momentum; mass int 2 pi R Sigma dR = M to < 1e-10 for tau <= 0.05,
    while at later times mass drains into the origin (1 - M(tau)/M = 2e-6 at tau = 0.1,
    0.017 at tau = 0.5).  At tau = 0.02 it peaks at
    x = 0.992 with Sigma = 0.637 M/R0^2 (the paper's Fig. A.1 "about 0.6").

    Parameters: x (array, R/R0 >= 0), tau (> 0), mass M, r0 R0.  Returns Sigma (code units).
    x = 0 returns 0 (the limit, since I_{1/4}(z) ~ z^{1/4}).
    """
    x = np.asarray(x, dtype=np.float64)
    tau = float(tau)
    if tau <= 0.0:
        raise ValueError("tau must be > 0 (start from the solution at a small tau0)")
    z = 2.0 * x / tau
    with np.errstate(divide="ignore", invalid="ignore"):
        sig = (mass / (np.pi * r0 ** 2) / tau * x ** -0.25
               * np.exp(-(1.0 - x) ** 2 / tau) * ive(0.25, z))
    return np.where(x > 0.0, sig, 0.0)


def viscous_ring_dlog_sigma(x, tau):
    """Logarithmic slope d ln Sigma / d ln x of `viscous_ring_sigma` (analytic).

    From ln Sigma = -ln(x)/4 - (1-x)^2/tau + ln ive(1/4, z), z = 2x/tau, and
    I'_nu/I_nu = I_{nu+1}/I_nu + nu/z, the -1/(4x) term cancels:

        d ln Sigma / dx = 2 (1 - x)/tau + (2/tau) (ive(5/4, z)/ive(1/4, z) - 1)

    Used for the pressure-corrected rotation of the ring initial condition.
    """
    x = np.asarray(x, dtype=np.float64)
    z = 2.0 * x / tau
    dlns_dx = 2.0 * (1.0 - x) / tau + 2.0 / tau * (ive(1.25, z) / ive(0.25, z) - 1.0)
    return x * dlns_dx


def ring_tau(t, nu, r0):
    """Dimensionless ring time tau = 12 nu t / R0^2 (code units in, dimensionless out)."""
    return 12.0 * nu * np.asarray(t, dtype=np.float64) / r0 ** 2


# ----------------------------------------------------------------------------- planets
def eggleton_roche_radius(q, separation):
    """Eggleton (1983) Roche-lobe radius (docs/physics.md, "Roche lobe"):

        r_R = 0.49 q^{2/3} / (0.6 q^{2/3} + ln(1 + q^{1/3})) * |r_p - r_star|

    q = m_p / M_star.  q = 9.55e-4 gives 0.0476 * separation (0.248 AU at 5.2 AU).
    """
    q = np.asarray(q, dtype=np.float64)
    q13 = np.cbrt(q)
    q23 = q13 * q13
    return 0.49 * q23 / (0.6 * q23 + np.log1p(q13)) * separation


def type2_migration_rate(nu, r):
    """Type II (viscous) migration speed |dr/dt| = 3 nu / (2 r) (docs/physics.md headline numbers).

    Code units in and out (nu in AU^2 per code time, r in AU -> AU per code time).
    nu = 1e15 cm^2/s at 5.2 AU gives 4.1e-5 AU/yr.
    """
    return 1.5 * nu / np.asarray(r, dtype=np.float64)


def alpha_from_nu(nu, h_over_r, r, m_star=1.0):
    """Shakura-Sunyaev alpha = nu / (cs H) with cs = (H/r) v_kep, v_kep = sqrt(G M_star / r),
    H = (H/r) r, i.e. alpha = nu / ((H/r)^2 sqrt(G M_star r)).  nu0 = 1e15 cm^2/s, H/r = 0.05
    at 5.2 AU gives alpha = 3.9e-3 (docs/physics.md: "alpha ~ 4e-3")."""
    r = np.asarray(r, dtype=np.float64)
    v_kep = np.sqrt(m_star / r)
    cs = h_over_r * v_kep
    scale_height = h_over_r * r
    return nu / (cs * scale_height)


def kanagawa_gap_depth(q, h_over_r, alpha):
    """Kanagawa et al. (2015) steady gap depth Sigma_min / Sigma_0 = 1 / (1 + 0.04 K),
    K = q^2 (H/r)^-5 / alpha.  About 0.033 for the reference model (q = 9.55e-4, H/r = 0.05,
    alpha = 3.9e-3)."""
    k = np.asarray(q, dtype=np.float64) ** 2 * np.asarray(h_over_r, dtype=np.float64) ** -5 / alpha
    return 1.0 / (1.0 + 0.04 * k)


# ----------------------------------------------------------------------------- two-body
def solve_kepler(mean_anomaly, e, tol=1e-15, max_iter=100):
    """Eccentric anomaly E solving Kepler's equation E - e sin E = M (0 <= e < 1), by Newton's
    method, vectorised over M.  Starts from E = M (e < 0.8) or E = pi (e >= 0.8), which
    converges for all M; |E_{k+1} - E_k| < tol (radians) on exit."""
    if not 0.0 <= e < 1.0:
        raise ValueError("solve_kepler needs 0 <= e < 1")
    m_anom = np.mod(np.asarray(mean_anomaly, dtype=np.float64), 2.0 * np.pi)
    ecc_anom = m_anom.copy() if e < 0.8 else np.full_like(m_anom, np.pi)
    for _ in range(max_iter):
        delta = (ecc_anom - e * np.sin(ecc_anom) - m_anom) / (1.0 - e * np.cos(ecc_anom))
        ecc_anom = ecc_anom - delta
        if np.all(np.abs(delta) < tol):
            break
    return ecc_anom


def kepler_orbit(a, e, m_total, t, pomega=0.0, t_peri=0.0):
    """Exact relative two-body orbit r = r_body - r_star at time(s) t (code units, G = 1).

    The orbit is prograde (counter-clockwise) in the x-y plane with pericentre at angle
    `pomega` from the x axis, passed at time `t_peri` (default: at pericentre at t = 0,
    the same starting point as `sphcore.initial.circular_body`).  With mu = G m_total,
    n = sqrt(mu / a^3), M = n (t - t_peri), E from `solve_kepler`:

        x' = a (cos E - e),             y' = a sqrt(1 - e^2) sin E
        vx' = -a n sin E / (1 - e cos E), vy' = a n sqrt(1 - e^2) cos E / (1 - e cos E)

    rotated by pomega.  Returns (x, y, vx, vy), arrays shaped like t.
    """
    n_mean = np.sqrt(m_total / a ** 3)
    ecc_anom = solve_kepler(n_mean * (np.asarray(t, dtype=np.float64) - t_peri), e)
    cos_e, sin_e = np.cos(ecc_anom), np.sin(ecc_anom)
    sq = np.sqrt(1.0 - e * e)
    xp = a * (cos_e - e)
    yp = a * sq * sin_e
    fac = a * n_mean / (1.0 - e * cos_e)
    vxp = -fac * sin_e
    vyp = fac * sq * cos_e
    c, s = np.cos(pomega), np.sin(pomega)
    return (c * xp - s * yp, s * xp + c * yp, c * vxp - s * vyp, s * vxp + c * vyp)


# ----------------------------------------------------------------------------- orbits and discs
OrbitalElements = namedtuple("OrbitalElements", ["a", "e", "pomega", "f", "mean_longitude"])


def orbital_elements(dx, dy, dvx, dvy, mu):
    """Osculating planar Kepler elements relative to the star (vectorised).

    dx, dy, dvx, dvy: body minus star; mu = G (M_star + m_p).  With r = |dr|, v = |dv|,
    h_z = dx dvy - dy dvx:
        a = 1 / (2/r - v^2/mu)                       (vis-viva; a < 0 if unbound)
        e_vec = ((v^2 - mu/r) dr - (dr . dv) dv) / mu, e = |e_vec|
        pomega = atan2(e_y, e_x)                     (longitude of pericentre; for a planar
                                                      prograde orbit = argument of pericentre
                                                      with Omega = 0)
        f = angle(dr) - pomega  (true anomaly; sense reversed for retrograde h_z < 0)
        mean longitude l = pomega + M, M = E - e sin E, E = 2 atan(sqrt((1-e)/(1+e)) tan(f/2))
                                                     (NaN when e >= 1)
    Angles in [0, 2 pi).  For e -> 0 pomega and f are ill-defined individually but l is not.
    Returns an OrbitalElements namedtuple (a, e, pomega, f, mean_longitude).
    """
    dx, dy, dvx, dvy = (np.asarray(v, dtype=np.float64) for v in (dx, dy, dvx, dvy))
    r = np.hypot(dx, dy)
    v2 = dvx * dvx + dvy * dvy
    rv = dx * dvx + dy * dvy
    a = 1.0 / (2.0 / r - v2 / mu)
    c1 = (v2 - mu / r) / mu
    ex = c1 * dx - rv * dvx / mu
    ey = c1 * dy - rv * dvy / mu
    e = np.hypot(ex, ey)
    pomega = np.mod(np.arctan2(ey, ex), 2.0 * np.pi)
    hz = dx * dvy - dy * dvx
    sense = np.where(hz >= 0.0, 1.0, -1.0)
    f = np.mod(sense * (np.arctan2(dy, dx) - pomega), 2.0 * np.pi)
    with np.errstate(invalid="ignore"):
        ecc_anom = 2.0 * np.arctan(np.sqrt((1.0 - e) / (1.0 + e)) * np.tan(0.5 * f))
        mean_anom = ecc_anom - e * np.sin(ecc_anom)
        lam = np.where(e < 1.0, np.mod(pomega + sense * mean_anom, 2.0 * np.pi), np.nan)
    return OrbitalElements(a, e, pomega, f, lam)


def equilibrium_v_phi(r, m_star, h_over_r, dlog_sigma, pressure_corrected):
    """v_phi^2 = v_kep^2 + (r/Sigma) dp/dr, p = cs^2 Sigma, cs = (H/r) v_kep, which for the
    locally isothermal cs^2 ~ 1/r gives v_phi^2 = v_kep^2 (1 + (H/r)^2 (dlnSigma/dlnr - 1))
    (clipped at 0).  Without correction v_phi = v_kep = sqrt(G m_star / r)."""
    v_kep2 = m_star / r
    if not pressure_corrected:
        return np.sqrt(v_kep2)
    return np.sqrt(np.maximum(v_kep2 * (1.0 + h_over_r ** 2 * (dlog_sigma - 1.0)), 0.0))
