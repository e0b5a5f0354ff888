"""The viscous ring's effective viscosity: one nu fitted to the ring's whole profile history
against the 1D solution of the same problem.

The reference (`Reference`) is `viscous1d`'s finite-volume disc of the ring's parameters
(`viscous1d.problem_from_config`: the analytic ring at tau0 cut to [x_min, x_max] R0, zero-torque
edges at the open boundaries ring.r_in, ring.r_out), its cell masses evolved exactly in time: with
constant nu the semi-discrete system dM/dt = L M has L = -K C (K symmetric tridiagonal, C the
diagonal nu r^1/2 / A), so C^1/2 L C^-1/2 is symmetric and M(t) = C^-1/2 Q exp(-lambda s) Q^T
C^1/2 M(0) with s = (nu / nu0) t: one eigen-decomposition at nu0 gives the solution at any nu
and time (`tests/test_ringfit.py` compares it with `viscous1d.solve`). For s < 0 (a ring that
spreads less than not at all) it is continued linearly, M(0) + s L M(0). The 1D Sigma is
averaged over each profile bin as the run's profile is (`recorder.Recorder.profile`,
`diagnostics.azimuthal_profile`: the particle mass in each annulus over its area): the bin's
mass, by Gauss quadrature of the 1D Sigma interpolated linearly between the cell centres.

The fit (`fit_profiles`): the factor f = nu_eff / nu0 minimising

    chi^2(f) = sum over the profile times t > 0 of r_t^T C_t^-1 r_t,   r_t = M_t - M_t^1D(f t),

M_t the particle mass in the bins at time t (mass-weighted: residuals in bin masses, not in
Sigma). The profile at t = 0 is not fitted: both start from the same analytic ring. The noise of a
bin's mass has two parts (`_Noise`):
  - Poisson: m_p max(M^1D, m_p) (m_p the particle mass), independent between bins;
  - the ring lattice (`initial.ring_particles`: whole rings of particles, each of mass m_ring =
    2 pi r (m_p Sigma)^1/2, at one radius): the cumulative mass at a bin edge misses its smooth
    value by up to half a ring, a uniform error of variance m_ring(e)^2 / 12 at each edge,
    independent between edges, so C_lattice = D diag(m_ring^2 / 12) D^T with D the difference of
    the edges (adjacent bins anticorrelated: a ring falls into one or the other). A bin's lattice
    variance is pi r / (3 dr) times its Poisson one at any particle number (56 at R0 in the
    figures ring's bins of 0.019 R0), for as long as the lattice lasts.
C_t = Poisson + a_t lattice, a_t >= 0 fitted to each profile's residuals (chi^2_t = the number of
bins with mass: about 1 for an intact lattice, falling as it melts; larger if the profile's shape
is not the 1D one), in three passes (f at nu0, a_t, f, a_t, f). Uncertainties:
  - `err_curv`: the curvature of chi^2 with these C_t, 1 / (sum_t J_t^T C_t^-1 J_t)^1/2, J = dM^1D/df;
  - `err_boot`: a block bootstrap of the linearised fit over the bins: the whitened residuals
    L_t^-1 r_t (C_t = L_t L_t^T) of blocks of `block` adjacent bins drawn again, the same bins at
    every time (so the residuals' correlation in time, e.g. a misfit of the profile's shape that
    persists, is kept);
  - `err`, the stated uncertainty: the larger of the two.
On synthetic rings of known nu (`synthetic_profiles`: the run's lattice moved with the 1D flow)
the rms of (nu_fit - nu) / err is 1.0 at 20,000 particles, 1.6 at 3,000; most of it is a bias of
the lattice itself, -0.013 at 20,000 and -0.06 at 3,000 particles (a ring of particles at one
radius is narrower than the annulus of mass it stands for), not corrected. Between lattice realisations
of the same ring (ring.seed: other ring phases; N within 5 %: other ring radii) nu_eff scatters by
0.003, far less than err: at 20,000 particles err is the misfit of the profile's shape, not noise
(studies/ring_fit.py, tables realisations and synthetic).

A ring with pressure spreads more slowly than Lynden-Bell & Pringle's (its rotation l(r) follows
Sigma); `pressure_ring_profiles` is the 1D ring with it, and `pressure_nu` what this fit reads
from it at exactly nu0 (0.894 for the figures ring, H/r = 0.05, tau0 = 0.02).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh_tridiagonal, solve_banded
from scipy.optimize import minimize_scalar

from . import units, viscous1d

NU0_CGS = 1.0e15
_GX, _GW = np.polynomial.legendre.leggauss(6)


class Reference:
    """The 1D solution of the ring of `cfg` (validated parameters, setup ring) at nu0 in exact
    time, averaged over the profile bins r_edges [AU] (`bin_masses`)."""

    def __init__(self, cfg, r_edges, n_cells=800, nu0_cgs=NU0_CGS):
        from .config import validate
        self.nu0 = units.nu_cgs_to_code(nu0_cgs)
        cfg = validate(cfg)    # a stored run's parameters with the fields added since filled in
        problem = dataclasses.replace(viscous1d.problem_from_config(cfg), nu=self.nu0)
        self.problem = problem
        edges, r = viscous1d.log_grid(problem.r_in, problem.r_out, n_cells)
        area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
        m0 = viscous1d.cell_masses(problem.sigma0, edges, *problem.sigma0_range)
        a, b = viscous1d.face_coefficients(edges, r, problem.nu, problem.inner, problem.outer)
        c = problem.nu * np.sqrt(r) / area                     # g_i = c_i M_i
        d = np.zeros(n_cells + 1)                              # Mdot_f = d_f (g_{f-1} - g_f)
        d[1:] = a[1:] / c
        d[0] = b[0] / c[0]
        sc = np.sqrt(c)
        lam, q = eigh_tridiagonal(c * (d[:-1] + d[1:]), -sc[:-1] * sc[1:] * d[1:-1])
        self.lam = np.maximum(lam, 0.0)
        self.r_edges = np.asarray(r_edges, dtype=np.float64)
        self.mass0 = float(m0.sum())
        proj = self.bin_operator(edges, r, area, self.r_edges)             # bin masses from cell masses
        self._modes = (proj @ (q / sc[:, None])) * (q.T @ (sc * m0))[None, :]   # (bins, modes)
        self._rate0 = proj @ self._lm(m0, c, d)

    @staticmethod
    def _lm(m, c, d):
        """L M = Mdot_{i-1/2} - Mdot_{i+1/2}, Mdot_f = d_f (g_{f-1} - g_f), g = c M, g = 0 beyond."""
        g = np.concatenate(([0.0], c * m, [0.0]))
        flux = d * (g[:-1] - g[1:])
        return flux[:-1] - flux[1:]

    @staticmethod
    def bin_operator(edges, r, area, r_bins):
        """(bins, cells): the mass of each bin from the cell masses (Sigma linear between the
        cell centres, constant beyond the outermost ones; 6-point Gauss per bin)."""
        lo, hi = r_bins[:-1], r_bins[1:]
        rg = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * _GX[None, :]
        wg = 0.5 * (hi - lo)[:, None] * _GW[None, :] * 2.0 * np.pi * rg
        k = np.clip(np.searchsorted(r, rg) - 1, 0, r.size - 2)
        u = np.clip((rg - r[k]) / (r[k + 1] - r[k]), 0.0, 1.0)
        inside = (rg >= edges[0]) & (rg <= edges[-1])
        op = np.zeros((r_bins.size - 1, r.size))
        rows = np.repeat(np.arange(r_bins.size - 1), rg.shape[1])
        np.add.at(op, (rows, k.ravel()), (wg * (1.0 - u) * inside).ravel() / area[k.ravel()])
        np.add.at(op, (rows, k.ravel() + 1), (wg * u * inside).ravel() / area[k.ravel() + 1])
        return op

    def bin_masses(self, s):
        """Bin masses (len(s), bins) at the nu0-times s = (nu / nu0) t [code]."""
        s = np.atleast_1d(np.asarray(s, dtype=np.float64))
        pos = np.maximum(s, 0.0)
        out = np.exp(-np.outer(pos, self.lam)) @ self._modes.T
        neg = s < 0.0
        if np.any(neg):
            out[neg] = self._modes.sum(axis=1)[None, :] + s[neg, None] * self._rate0[None, :]
        return out

    def bin_mass_rate(self, s):
        """d(bin masses)/ds at the nu0-times s (len(s), bins)."""
        s = np.atleast_1d(np.asarray(s, dtype=np.float64))
        out = (np.exp(-np.outer(np.maximum(s, 0.0), self.lam)) * -self.lam[None, :]) @ self._modes.T
        out[s < 0.0] = self._rate0
        return out


@dataclass
class NuFit:
    """nu_eff / nu0 of a ring's profiles and its uncertainties (module docstring)."""
    nu: float               # best-fitting nu / nu0
    err: float              # the stated uncertainty: max(err_curv, err_boot)
    err_curv: float         # curvature of chi^2 with the fitted noise amplitudes
    err_boot: float         # block bootstrap of the whitened residuals over the bins
    err_poisson: float      # curvature of chi^2 with Poisson noise alone (no lattice term)
    chi2: float             # chi^2 at the best fit (with the fitted amplitudes)
    dof: int                # bins with particles or model mass (over the fitted times) - 1
    times: np.ndarray       # the fitted profile times [code]
    lattice: np.ndarray     # the lattice amplitude a_t fitted to each time's residuals
    nu_per_time: np.ndarray  # the fit to each profile time alone (mean nu over [0, t]) / nu0
    err_per_time: np.ndarray  # its curvature uncertainty
    l1_fit: np.ndarray      # sum |M - M^1D(nu)| / sum M^1D(nu) per fitted time
    l1_nu0: np.ndarray      # the same against the 1D solution at nu0

    def __str__(self):
        return f"{self.nu:.3f} +- {self.err:.3f}"


class _Noise:
    """The covariance of one profile's bin masses: Poisson counts plus the ring lattice,
    C = diag(m_p max(M^1D, m_p)) + a D diag(m_ring(e)^2 / 12) D^T (module docstring)."""

    def __init__(self, model, area, r_edges, mp):
        n = model.size
        self.poisson = np.diag(mp * np.maximum(model, mp))
        sig = np.maximum(model, 0.0) / area
        sig_e = np.concatenate(([sig[0]], 0.5 * (sig[1:] + sig[:-1]), [sig[-1]]))
        v_e = (2.0 * np.pi * r_edges * np.sqrt(mp * sig_e)) ** 2 / 12.0
        dmat = np.zeros((n, n + 1))
        dmat[np.arange(n), np.arange(n)] = -1.0
        dmat[np.arange(n), np.arange(n) + 1] = 1.0
        self.lattice = (dmat * v_e[None, :]) @ dmat.T

    def cov(self, a):
        return self.poisson + a * self.lattice

    def amplitude(self, resid, n_used):
        """a >= 0 with resid^T C(a)^-1 resid = n_used (0 if the Poisson part alone explains it)."""
        def chi2(a):
            return float(resid @ np.linalg.solve(self.cov(a), resid))
        if chi2(0.0) <= n_used:
            return 0.0
        lo, hi = 0.0, 1.0
        while chi2(hi) > n_used and hi < 1e8:
            lo, hi = hi, 4.0 * hi
        for _ in range(60):
            mid = 0.5 * (lo + hi) if lo == 0.0 else np.sqrt(lo * hi)
            lo, hi = (mid, hi) if chi2(mid) > n_used else (lo, mid)
        return hi


def _gls(ref, t, data, inv, bounds):
    """The f minimising sum_t r_t^T inv_t r_t, r_t = data_t - M^1D(f t), and chi^2 there."""
    def chi2(f):
        r = data - ref.bin_masses(f * t)
        return float(sum(ri @ wi @ ri for ri, wi in zip(r, inv)))
    res = minimize_scalar(chi2, bounds=bounds, method="bounded", options={"xatol": 1e-7})
    return float(res.x), float(res.fun)


def fit_profiles(cfg, times, r_edges, sigma, n_particles=None, t_min=None, n_cells=800, bootstrap=1000, block=4,
                 seed=0, bounds=(-1.0, 4.0), nu0_cgs=NU0_CGS, lattice=True, reference=None) -> NuFit:
    """nu_eff / nu0 of the mass-binned profiles sigma[t, k] [code] at `times` [code] over the
    bins r_edges [AU] of the ring of `cfg` (module docstring), nu0 = nu0_cgs. Profiles at
    t <= t_min are left out (default 1 % of the last time: the profile at t = 0, or the one after
    a run's first step). n_particles: the ring's initial particle number (default
    ring.n_particles), which sets the particle mass m_p. lattice=False: Poisson noise alone, its
    err_curv scaled by the Birge ratio (chi^2 / dof)^1/2 if above 1. bootstrap, block, seed: the
    bootstrap's draws, block length [bins] and seed (bootstrap < 2: err_boot = 0); bounds: of
    nu / nu0; reference: a `Reference` of the same ring and bins (built if None)."""
    times = np.asarray(times, dtype=np.float64)
    r_edges = np.asarray(r_edges, dtype=np.float64)
    area = np.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)
    t_min = 0.01 * float(np.max(times)) if t_min is None else t_min
    keep = times > max(t_min, 0.0)
    if not np.any(keep):
        raise ValueError("fit_profiles: no profile after t = 0 (or t_min)")
    ref = reference if reference is not None else Reference(cfg, r_edges, n_cells, nu0_cgs)
    t = times[keep]
    data = np.nan_to_num(np.asarray(sigma, dtype=np.float64)[keep]) * area[None, :]
    mp = ref.mass0 / float(n_particles or cfg["ring"]["n_particles"])

    # three rounds of: the noise at the current f and amplitudes (first nu0 and a = 1), the fit,
    # each profile's amplitude a_t from its residuals; then the final fit with the last ones
    f = 1.0
    amp = np.ones(t.size) if lattice else np.zeros(t.size)
    for _ in range(3):
        model = ref.bin_masses(f * t)
        noise = [_Noise(mk, area, r_edges, mp) for mk in model]
        used = (data > 0.0) | (model > 0.5 * mp)
        inv = [np.linalg.inv(nz.cov(a)) for nz, a in zip(noise, amp)]
        f, chi2 = _gls(ref, t, data, inv, bounds)
        if not lattice:
            break
        resid = data - ref.bin_masses(f * t)
        amp = np.array([nz.amplitude(r, int(u.sum())) for nz, r, u in zip(noise, resid, used)])
    inv = [np.linalg.inv(nz.cov(a)) for nz, a in zip(noise, amp)]
    f, chi2 = _gls(ref, t, data, inv, bounds)
    dof = max(int(used.sum()) - 1, 1)
    jac = t[:, None] * ref.bin_mass_rate(f * t)                 # dM^1D/df, (times, bins)
    info_t = np.array([j @ w @ j for j, w in zip(jac, inv)])
    err_curv = float(1.0 / np.sqrt(info_t.sum()))
    if not lattice:
        err_curv *= float(np.sqrt(max(1.0, chi2 / dof)))
    inv_p = [np.linalg.inv(nz.cov(0.0)) for nz in noise]
    err_poisson = float(1.0 / np.sqrt(sum(j @ w @ j for j, w in zip(jac, inv_p))))
    resid = data - ref.bin_masses(f * t)
    err_boot = _block_bootstrap(resid, jac, [nz.cov(a) for nz, a in zip(noise, amp)], inv, used, bootstrap,
                                block, seed)
    per_time = np.array([_gls(ref, t[i:i + 1], data[i:i + 1], inv[i:i + 1], bounds)[0] for i in range(t.size)])
    m_fit, m_nu0 = ref.bin_masses(f * t), ref.bin_masses(t)
    return NuFit(nu=f, err=max(err_curv, err_boot), err_curv=err_curv, err_boot=err_boot, err_poisson=err_poisson,
                 chi2=chi2, dof=dof, times=t, lattice=amp, nu_per_time=per_time,
                 err_per_time=1.0 / np.sqrt(info_t),
                 l1_fit=np.sum(np.abs(data - m_fit), axis=1) / np.sum(m_fit, axis=1),
                 l1_nu0=np.sum(np.abs(data - m_nu0), axis=1) / np.sum(m_nu0, axis=1))


def _block_bootstrap(resid, jac, covs, inv, used, n_boot, block, seed):
    """Std of the linearised fit, f* - f = sum_t g_t . r*_t with g_t = inv_t jac_t / sum_t jac_t
    inv_t jac_t, over n_boot residual sets r*_t = L_t w*_t: w_t = L_t^-1 r_t the whitened residuals
    (C_t = L_t L_t^T), their bins drawn in moving blocks of `block` bins among the bins used, the same
    draw for every time (so the residuals' correlation in time is kept); 0 if n_boot < 2."""
    if n_boot < 2:
        return 0.0
    cols = np.flatnonzero(used.any(axis=0))
    chol = [np.linalg.cholesky(c[np.ix_(cols, cols)]) for c in covs]
    white = np.array([np.linalg.solve(lc, r[cols]) for lc, r in zip(chol, resid)])     # (times, used bins)
    info = sum(j @ w @ j for j, w in zip(jac, inv))
    # f* - f = sum_t (L_t^T g_t[cols]) . w*_t: the gradient in whitened space
    grad = np.array([lc.T @ (w @ j)[cols] / info for lc, w, j in zip(chol, inv, jac)])  # (times, used bins)
    n = cols.size
    block = max(1, min(block, n))
    rng = np.random.default_rng(seed)
    starts = rng.integers(0, n - block + 1, size=(n_boot, int(np.ceil(n / block))))
    idx = (starts[:, :, None] + np.arange(block)[None, None, :]).reshape(n_boot, -1)[:, :n]
    shifts = np.einsum("tk,btk->b", grad, white[:, idx].transpose(1, 0, 2))
    return float(np.std(shifts, ddof=1))


def fit_run(result, **kw) -> NuFit:
    """`fit_profiles` of a run's result: a dict with cfg, r_edges [AU] and either time [code] and
    sigma (the recorder's mass-binned profiles, code units: studies/ring_fit.py's runs) or time_s
    and sigma_mass (`ringtest.run_ring`)."""
    if "sigma_mass" in result:
        times = units.seconds_to_code(np.asarray(result["time_s"], dtype=np.float64))
        sigma = result["sigma_mass"]
    else:
        times, sigma = result["time"], result["sigma"]
    return fit_profiles(result["cfg"], times, result["r_edges"], sigma, **kw)


def pressure_ring_profiles(cfg, times, r_edges, nu=1.0, dx=0.004, cfl=0.1, nu0_cgs=NU0_CGS):
    """Mass-binned profiles [code] at `times` [code] of the ring of `cfg` with its isothermal
    pressure, which the 1D reference (`viscous1d`, Lynden-Bell & Pringle) leaves out: the specific
    angular momentum l = r v_phi of the pressure-supported rotation, v_phi^2 = (G M / r) (1 +
    (H/r)^2 (dlnSigma/dlnr - 1)) (`analytic.equilibrium_v_phi`, as `initial.ring_particles` sets
    it), follows Sigma, and the angular momentum equation Sigma v_r dl/dr + Sigma dl/dt =
    (1 / 2 pi r) dG/dr, G = 2 pi r^3 nu Sigma dOmega/dr, with the continuity equation gives the
    mass flux Mdot = 2 pi r Sigma v_r; since dl/dt is a second derivative of dSigma/dt / Sigma,
    Mdot solves a tridiagonal system at each step (compact differences on a uniform grid of dx R0,
    Heun steps of cfl dx^2 / (3 nu)), from the analytic ring at tau0 (uncut: a particle range
    [x_min, x_max] that cuts more than 1e-4 of its mass is a ValueError). The domain has closed
    edges where that Sigma is 2e-9 of its peak (|x - 1| = (20 tau0)^1/2, within the open
    boundaries) or, if nearer, 90 % of the way to
    where the initial ring's outer wing is Rayleigh-unstable (dl/dr < 0 for x (2x - 1) > tau0 /
    (2 (H/r)^2): 1.62 R0 at tau0 = 0.02, H/r = 0.05), so its Sigma beyond (1e-4 of the peak at 6e5 s
    there) is left out. A ring narrower than
    about its scale height (tau0 <~ 2 (H/r)^2: dl/dr <= 0 at the peak) has no such solution: a
    ValueError. Small H/r: the pressureless disc (the 1D reference to 1e-3 in nu)."""
    from .analytic import viscous_ring_sigma
    from .config import validate
    cfg = validate(cfg)
    rg = cfg["ring"]
    r0, tau0, h2 = rg["r0"], rg["tau0"], cfg["eos"]["h_over_r"] ** 2
    omega0 = np.sqrt(cfg["star_mass"] / r0 ** 3)
    nu_d = nu * units.nu_cgs_to_code(nu0_cgs) / (r0 ** 2 * omega0)      # [R0^2 Omega0]
    x_r = 0.25 * (1.0 + np.sqrt(1.0 + 4.0 * tau0 / h2)) if h2 > 0.0 else np.inf   # where dl/dr = 0 at t = 0
    if h2 >= 0.5 * tau0 or x_r <= 1.0:
        raise ValueError(f"pressure_ring_profiles: the ring at tau0 = {tau0:g} is not wider than its scale height "
                         f"(H/r = {np.sqrt(h2):g}): dl/dr <= 0 at its peak")
    wing = np.sqrt(20.0 * tau0)                   # Sigma_0 > 2e-9 of the peak (the rest is below 1e-9 of the mass)
    x_lo = max(rg["r_in"], 1.0 - wing)
    x_hi = min(rg["r_out"], 1.0 + wing, 1.0 + 0.9 * (x_r - 1.0))
    grid = np.linspace(0.0, 1.0 + 2.0 * wing, 4001)
    ring0 = lambda r: viscous_ring_sigma(r, tau0, 1.0, 1.0)   # noqa: E731
    inside = viscous1d.cell_masses(ring0, grid, rg["x_min"], rg["x_max"]).sum()
    cut = 1.0 - inside / viscous1d.cell_masses(ring0, grid).sum()
    if cut > 1e-4:
        raise ValueError(f"pressure_ring_profiles: the particles' range [{rg['x_min']:g}, {rg['x_max']:g}] R0 cuts "
                         f"{cut:.2g} of the ring at tau0 = {tau0:g} (not modelled)")
    n = max(int(round((x_hi - x_lo) / dx)), 8)
    xe = np.linspace(x_lo, x_hi, n + 1)
    x, d = 0.5 * (xe[1:] + xe[:-1]), xe[1] - xe[0]
    xf = xe[1:-1]
    area = np.pi * (xe[1:] ** 2 - xe[:-1] ** 2)
    sig = viscous_ring_sigma(x, tau0, 1.0, 1.0)

    def rate(s):
        sf = np.maximum(s, 1e-12 * s.max())
        ls = np.log(sf)
        dc = np.empty_like(ls)
        dc[1:-1] = x[1:-1] * (ls[2:] - ls[:-2]) / (2.0 * d)
        dc[0], dc[-1] = dc[1], dc[-2]
        ell = np.sqrt(x * (1.0 + np.clip(h2 * (dc - 1.0), -0.5, 0.5)))
        torque = 2.0 * np.pi * x ** 3 * nu_d * s * np.gradient(ell / x ** 2, d)
        dl = np.maximum((ell[1:] - ell[:-1]) / d, 0.025 / np.sqrt(xf))
        eps_f = h2 * (xf * (ls[1:] - ls[:-1]) / d - 1.0)
        lf = np.sqrt(xf * (1.0 + np.clip(eps_f, -0.5, 0.5)))
        # dl/dt at face f = c_f (u_{f+} - u_{f-}), u_i = dSigma_i/dt / Sigma_i = -(Mdot_{i+1/2} - Mdot_{i-1/2}) inv_i
        c = np.where(np.abs(eps_f) < 0.5, xf ** 2 * h2 / (2.0 * lf * d), 0.0)
        a = 2.0 * np.pi * xf * 0.5 * (s[1:] + s[:-1]) * c
        inv = 1.0 / (2.0 * np.pi * x * d * sf)
        band = np.zeros((3, n - 1))
        band[0, 1:] = -(a * inv[1:])[:-1]
        band[1] = dl + a * (inv[1:] + inv[:-1])
        band[2, :-1] = -(a * inv[:-1])[1:]
        mdot = solve_banded((1, 1), band, (torque[1:] - torque[:-1]) / d)
        flux = np.concatenate(([0.0], mdot, [0.0]))
        return -(flux[1:] - flux[:-1]) / (2.0 * np.pi * x * d)

    dt0 = cfl * d * d / (3.0 * max(nu_d, 1e-300))
    m_total = float(np.sum(sig * area))
    r_edges = np.asarray(r_edges, dtype=np.float64)
    out, t = [], 0.0
    for tk in np.asarray(times, dtype=np.float64) * omega0:
        steps = int(np.ceil((tk - t) / dt0 - 1e-9)) if tk > t and nu_d > 0.0 else 0
        for _ in range(steps):
            dt = (tk - t) / steps
            k1 = rate(sig)
            sig = sig + 0.5 * dt * (k1 + rate(sig + dt * k1))
        t = tk if steps else t
        if not (np.all(np.isfinite(sig)) and abs(np.sum(sig * area) / m_total - 1.0) < 1e-6):
            raise ValueError(f"pressure_ring_profiles: no stable solution at tau0 = {tau0:g}, H/r = {np.sqrt(h2):g} "
                             "(the outer wing turns Rayleigh-unstable)")
        cum = np.concatenate(([0.0], np.cumsum(sig * area))) * rg["mass"]
        out.append(np.diff(np.interp(r_edges / r0, xe, cum)) / (np.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)))
    return np.array(out)


def pressure_nu(cfg, times, r_edges, **kw) -> float:
    """The nu / nu0 that `fit_profiles` reads from the pressure-supported ring at nu0
    (`pressure_ring_profiles`): what a particle ring whose viscosity is exactly nu0 gives by this
    fit (0.894 for the figures ring: H/r = 0.05, tau0 = 0.02, profiles every 1e5 s to 6e5 s); NaN
    where that ring has no pressure-supported solution (`pressure_ring_profiles`)."""
    try:
        prof = pressure_ring_profiles(cfg, times, r_edges, **kw)
    except ValueError:
        return float("nan")
    return fit_profiles(cfg, times, r_edges, prof, lattice=False, bootstrap=0).nu


def synthetic_profiles(cfg, times, r_edges, nu=1.0, n_particles=None, jitter=0.5, seed=0, n_cells=800,
                       nu0_cgs=NU0_CGS):
    """Mass-binned profiles [code] at `times` [code] of a particle ring that follows the 1D
    solution at nu (in nu0) exactly up to its discreteness: the initial ring lattice of the run
    (`initial.ring_particles`' radii and counts over [x_min, x_max] R0), each lattice ring moved to
    the radius where the 1D solution at time t holds the mass inside it that the lattice holds
    inside the ring's middle, each particle displaced from it by jitter (t / times[-1]) times the
    local lattice spacing times a normal deviate fixed per particle (the lattice melting in time).
    For tests of the fit: the answer is nu."""
    from .analytic import viscous_ring_sigma
    from .initial import _ring_lattice
    rg = cfg["ring"]
    r0, n = rg["r0"], int(n_particles or rg["n_particles"])
    r_ring, n_ring, total = _ring_lattice(lambda r: viscous_ring_sigma(r / r0, rg["tau0"], rg["mass"], r0),
                                          rg["x_min"] * r0, rg["x_max"] * r0, n)
    mp = total / n
    q = (np.cumsum(n_ring) - 0.5 * n_ring) * mp                       # mass inside each ring's middle
    spacing = np.gradient(r_ring) if r_ring.size > 1 else np.ones(1)
    owner = np.repeat(np.arange(r_ring.size), n_ring)
    z = np.random.default_rng(seed).standard_normal(owner.size)
    from .config import validate
    problem = dataclasses.replace(viscous1d.problem_from_config(validate(cfg)), nu=units.nu_cgs_to_code(nu * nu0_cgs))
    times = np.asarray(times, dtype=np.float64)
    edges_1d, _ = viscous1d.log_grid(problem.r_in, problem.r_out, n_cells)
    sol = viscous1d.solve(problem, np.maximum(times, 0.0), n_cells=n_cells)
    r_edges = np.asarray(r_edges, dtype=np.float64)
    area = np.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)
    out = []
    for k, tk in enumerate(times):
        cum = np.concatenate(([0.0], np.cumsum(sol.sigma[k] * np.pi * (edges_1d[1:] ** 2 - edges_1d[:-1] ** 2))))
        cum += sol.mass_in[k]                       # the mass through r_in left from the inside
        r_t = np.interp(q, cum, edges_1d)
        amp = jitter * (tk / times[-1] if times[-1] > 0 else 0.0)
        r = r_t[owner] + amp * spacing[owner] * z
        mass, _ = np.histogram(r, bins=r_edges, weights=np.full(r.size, mp))
        out.append(mass / area)
    return np.array(out)
