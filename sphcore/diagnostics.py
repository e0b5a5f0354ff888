"""Diagnostics of particle snapshots (code units: G = 1, AU, Msun, yr/2pi).

Gas: float64 arrays x, y, vx, vy, m (and sigma, h).  Bodies: arrays bx, by, bvx, bvy, bm of
length 1 + n_planets, index 0 the star.
"""
import math

import numpy as np
from numba import njit

from .analytic import OrbitalElements, orbital_elements  # noqa: F401  (the Kepler relation lives in analytic)
from .sph.kernels import w_m4

__all__ = [
    "azimuthal_profile",
    "azimuthal_profile_sph",
    "azimuthal_profile_kernel",
    "bin_centres",
    "sigma_map",
    "OrbitalElements",
    "orbital_elements",
    "disc_mass",
    "angular_momentum",
    "linear_momentum",
    "mass_budget",
]


# ----------------------------------------------------------------------------- profiles
def _radii(x, y, centre):
    return np.hypot(np.asarray(x, dtype=np.float64) - centre[0],
                    np.asarray(y, dtype=np.float64) - centre[1])


def bin_centres(r_edges):
    """Arithmetic bin centres (r_k + r_{k+1}) / 2 of a set of radial bin edges."""
    r_edges = np.asarray(r_edges, dtype=np.float64)
    return 0.5 * (r_edges[1:] + r_edges[:-1])


def azimuthal_profile(x, y, m, r_edges, centre=(0.0, 0.0)):
    """Mass-binned azimuthally averaged surface density

        Sigma_k = (sum of m_j with r_k <= |r_j - centre| < r_{k+1}) / (pi (r_{k+1}^2 - r_k^2))

    Exactly mass conserving: sum_k Sigma_k * area_k equals the particle mass inside
    [r_edges[0], r_edges[-1]] (the last edge is inclusive, as np.histogram).  Noise is
    Poisson-like in the particle count per bin.  `centre` is the star position (use the
    star's instantaneous position in an inertial frame).  Returns Sigma, length len(r_edges)-1.
    """
    r_edges = np.asarray(r_edges, dtype=np.float64)
    mass, _ = np.histogram(_radii(x, y, centre), bins=r_edges,
                           weights=np.asarray(m, dtype=np.float64))
    return mass / (np.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2))


def azimuthal_profile_sph(x, y, sigma, r_edges, centre=(0.0, 0.0)):
    """Mean SPH surface density per radial bin: <sigma_j> over particles j in the bin
    (unweighted arithmetic mean; NaN for empty bins).  Smoother than `azimuthal_profile`
    inside a gap but not mass conserving (it averages over particles, not area)."""
    r_edges = np.asarray(r_edges, dtype=np.float64)
    r = _radii(x, y, centre)
    total, _ = np.histogram(r, bins=r_edges, weights=np.asarray(sigma, dtype=np.float64))
    count, _ = np.histogram(r, bins=r_edges)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


@njit(cache=True)
def _ring_mean_scatter(rho, m, h, r_eval, n_phi):
    out = np.zeros(r_eval.shape[0])
    for j in range(rho.shape[0]):
        rj, hj = rho[j], h[j]
        for k in range(r_eval.shape[0]):
            r = r_eval[k]
            if abs(r - rj) >= 2.0 * hj:
                continue
            # the arc of the circle of radius r inside the particle's support: |phi| < phi_max
            c = (r * r + rj * rj - 4.0 * hj * hj) / (2.0 * r * rj) if r * rj > 0.0 else -1.0
            phi_max = np.pi if c <= -1.0 else np.arccos(min(c, 1.0))
            dphi = phi_max / n_phi
            acc = 0.0
            for i in range(n_phi):            # midpoint rule over [0, phi_max], both sides by symmetry
                phi = (i + 0.5) * dphi
                acc += w_m4(math.sqrt(max(r * r + rj * rj - 2.0 * r * rj * math.cos(phi), 0.0)), hj)
            out[k] += m[j] * acc * dphi / np.pi
    return out


def azimuthal_profile_kernel(x, y, m, h, r_eval, centre=(0.0, 0.0), n_phi=32):
    """The azimuthal mean of the SPH surface density field at the radii r_eval,

        <Sigma>(r) = 1/(2 pi) int dphi sum_j m_j W(|r e(phi) - r_j|, h_j)
                   = sum_j m_j (1/pi) int_0^phi_max W(sqrt(r^2 + rho_j^2 - 2 r rho_j cos phi), h_j) dphi,

    rho_j = |r_j - centre|, phi_max the half-arc of the circle inside the support 2 h_j (M4
    kernel, midpoint rule with n_phi points on the arc). Unlike the mass in annuli it does not
    alias the initial ring lattice against the bins (each particle's mass is spread over its
    kernel, as in the SPH sums), and it conserves mass: int 2 pi r <Sigma> dr = sum_j m_j when
    the r_eval span every particle's support (to the quadrature's accuracy)."""
    rho = _radii(x, y, centre)
    return _ring_mean_scatter(rho, np.asarray(m, dtype=np.float64), np.asarray(h, dtype=np.float64),
                              np.asarray(r_eval, dtype=np.float64), int(n_phi))


# ----------------------------------------------------------------------------- maps
@njit(cache=True)
def _sigma_map_scatter(x, y, m, h, x0, y0, dx, dy, nx, ny):
    out = np.zeros((ny, nx))
    for j in range(x.shape[0]):
        hj = h[j]
        supp = 2.0 * hj
        # pixel i has centre x0 + (i + 0.5) dx; touch only centres within 2 h_j
        i_lo = max(0, int(np.ceil((x[j] - supp - x0) / dx - 0.5)))
        i_hi = min(nx - 1, int(np.floor((x[j] + supp - x0) / dx - 0.5)))
        k_lo = max(0, int(np.ceil((y[j] - supp - y0) / dy - 0.5)))
        k_hi = min(ny - 1, int(np.floor((y[j] + supp - y0) / dy - 0.5)))
        for k in range(k_lo, k_hi + 1):
            yc = y0 + (k + 0.5) * dy
            for i in range(i_lo, i_hi + 1):
                xc = x0 + (i + 0.5) * dx
                r = np.sqrt((xc - x[j]) ** 2 + (yc - y[j]) ** 2)
                if r < supp:
                    out[k, i] += m[j] * w_m4(r, hj)
    return out


def sigma_map(x, y, m, h, extent, n_pix):
    """Surface density on a regular grid by SPH interpolation (docs/physics.md kernel):

        Sigma(r_pix) = sum_j m_j W(|r_pix - r_j|, h_j)

    with the 2D M4 kernel (`kernels.w_m4`, support 2 h_j), evaluated at pixel centres by a
    serial numba scatter loop over particles touching only pixels within 2 h_j.

    extent = (xmin, xmax, ymin, ymax); n_pix = int (square pixels count per side) or (nx, ny).
    Returns (sigma, xc, yc): sigma of shape (ny, nx) (row k = y index, for imshow with
    origin="lower"), xc, yc the pixel-centre coordinates.

    Point sampling: sum(sigma) * dx * dy reproduces the mass to < 1 % when h_j >~ pixel size
    (tested); particles with h_j << pixel size are undersampled (can fall between centres).
    """
    xmin, xmax, ymin, ymax = (float(v) for v in extent)
    if np.ndim(n_pix) == 0:
        nx = ny = int(n_pix)
    else:
        nx, ny = (int(v) for v in n_pix)
    dx = (xmax - xmin) / nx
    dy = (ymax - ymin) / ny
    arrs = [np.ascontiguousarray(a, dtype=np.float64) for a in (x, y, m, h)]
    sigma = _sigma_map_scatter(*arrs, xmin, ymin, dx, dy, nx, ny)
    xc = xmin + (np.arange(nx) + 0.5) * dx
    yc = ymin + (np.arange(ny) + 0.5) * dy
    return sigma, xc, yc


# ----------------------------------------------------------------------------- orbits
# ----------------------------------------------------------------------------- conserved
def disc_mass(m):
    """Total gas mass sum_j m_j."""
    return float(np.sum(m))


def angular_momentum(x, y, vx, vy, m, bx=None, by=None, bvx=None, bvy=None, bm=None):
    """Total z angular momentum about the origin, L_z = sum m (x v_y - y v_x), of the gas plus
    (if given) the bodies (star included, index 0).  Conserved in an inertial frame up to
    boundary losses/accretion bookkeeping."""
    lz = float(np.sum(np.asarray(m) * (np.asarray(x) * vy - np.asarray(y) * vx)))
    if bm is not None:
        lz += float(np.sum(np.asarray(bm) * (np.asarray(bx) * bvy - np.asarray(by) * bvx)))
    return lz


def linear_momentum(vx, vy, m, bvx=None, bvy=None, bm=None):
    """Total linear momentum (P_x, P_y) = sum m v of the gas plus (if given) the bodies."""
    px = float(np.sum(np.asarray(m) * vx))
    py = float(np.sum(np.asarray(m) * vy))
    if bm is not None:
        px += float(np.sum(np.asarray(bm) * bvx))
        py += float(np.sum(np.asarray(bm) * bvy))
    return px, py


def mass_budget(disc_mass, accreted_per_planet, lost_inner, lost_outer, initial_mass):
    """Disc mass budget (docs/physics.md, boundaries and accretion):

        initial_mass = disc_mass + sum_p accreted_p + lost_inner + lost_outer + residual

    Returns a dict with the inputs, 'accreted' (sum over planets), 'accounted'
    (disc + accreted + lost), 'residual' = initial - accounted and 'relative_residual'
    = residual / initial (should be round-off only, ~1e-15).
    """
    acc = np.atleast_1d(np.asarray(accreted_per_planet, dtype=np.float64))
    accreted = float(acc.sum())
    accounted = float(disc_mass) + accreted + float(lost_inner) + float(lost_outer)
    residual = float(initial_mass) - accounted
    return {
        "initial_mass": float(initial_mass),
        "disc_mass": float(disc_mass),
        "accreted_per_planet": acc.tolist(),
        "accreted": accreted,
        "lost_inner": float(lost_inner),
        "lost_outer": float(lost_outer),
        "accounted": accounted,
        "residual": residual,
        "relative_residual": residual / float(initial_mass) if initial_mass else np.nan,
    }


def radial_velocity_noise(x, y, vx, vy, x0, y0, m_star, h_over_r, bands):
    """rms of v_r / c_s of the particles in each radial band (r_lo, r_hi) about the star at
    (x0, y0), c_s = (H/r) v_kep(r): the particle noise of a disc that should be still (NaN for a
    band with 5 particles or fewer)."""
    dx, dy = x - x0, y - y0
    r = np.hypot(dx, dy)
    vr_over_cs = (vx * dx + vy * dy) / r / (h_over_r * np.sqrt(m_star / r))
    out = []
    for lo, hi in bands:
        sel = (r >= lo) & (r < hi)
        out.append(float(np.sqrt(np.mean(vr_over_cs[sel] ** 2))) if sel.sum() > 5 else float("nan"))
    return np.array(out)
