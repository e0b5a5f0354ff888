"""A thin disc with constant kinematic viscosity in one dimension: the reference for the particle
disc's open boundaries.

The surface density obeys (Lynden-Bell & Pringle 1974; Pringle 1981, eq. 3.8)

    dSigma/dt = (3/r) d/dr [ r^1/2 d/dr (nu Sigma r^1/2) ],

in conservative form with the outward mass flux Mdot(r) = -6 pi r^1/2 dg/dr, g = nu Sigma r^1/2:

    dSigma/dt = -(1 / (2 pi r)) dMdot/dr.

Finite volumes on a logarithmic grid over [r_in, r_out]: the conserved variables are the cell
masses M_i = Sigma_i A_i, A_i = pi (r_{i+1/2}^2 - r_{i-1/2}^2), and dM_i/dt = Mdot_{i-1/2} -
Mdot_{i+1/2}. The flux through an interior face comes from the centred difference of g between
the two cell centres; an edge is either 'zero_torque' (g = 0 on the edge itself, half a cell from
the last centre: gas leaves freely, e.g. onto the star) or 'closed' (Mdot = 0). Crank-Nicolson in
time with a Rannacher start (the first two steps as four backward-Euler half steps, so that a
discontinuous initial edge does not ring), each step a tridiagonal solve; the steps divide each
output interval evenly, so the output times are hit exactly. The interior fluxes cancel in pairs,
so disc mass + the cumulative masses through the two edges stay the initial mass to round-off.

Code units throughout (G = 1, AU, Msun, yr/2pi; `units.py`). `problem_from_config` builds the
problem of a run's parameter file, `code_times` converts times in the run's output unit; the
command line (`python -m sphcore.viscous1d PARAMS.yaml --times 20,50,100`) prints the fractions of
the initial mass lost through each edge.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.linalg import solve_banded

from . import units

EDGES = ("zero_torque", "closed")
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class Problem:
    """The 1D disc: domain [r_in, r_out] [AU], nu [code] (a constant, or a callable nu(r) >= 0 of
    the radius: the equation is then the same with nu inside the derivative, g = nu(r) Sigma r^1/2),
    the initial Sigma(r) [code] nonzero on sigma0_range = (r_lo, r_hi) only, and the edge types (EDGES)."""
    r_in: float
    r_out: float
    nu: float | Callable
    sigma0: Callable
    sigma0_range: tuple
    inner: str = "zero_torque"
    outer: str = "zero_torque"

    def __post_init__(self):
        if not self.r_in > 0.0:
            raise ValueError(f"r_in: must be > 0, got {self.r_in!r}")
        if not self.r_in < self.r_out < np.inf:
            raise ValueError(f"r_in: must be < r_out (finite), got r_in = {self.r_in!r}, r_out = {self.r_out!r}")
        if not callable(self.nu) and not self.nu >= 0.0:
            raise ValueError(f"nu: must be >= 0, got {self.nu!r}")
        for name in ("inner", "outer"):
            if getattr(self, name) not in EDGES:
                raise ValueError(f"{name}: edge type must be one of {list(EDGES)}, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class Solution:
    """Sigma at the output times and the cumulative masses through the edges (code units)."""
    r: np.ndarray          # cell centres [AU], (n_cells,)
    r_edges: np.ndarray    # cell edges [AU], (n_cells + 1,)
    t: np.ndarray          # output times [code], (n_t,)
    sigma: np.ndarray      # Sigma [Msun/AU^2], (n_t, n_cells)
    mass_in: np.ndarray    # cumulative mass out through r_in [Msun] (>= 0 for outflow), (n_t,)
    mass_out: np.ndarray   # cumulative mass out through r_out [Msun], (n_t,)
    mass: np.ndarray       # disc mass [Msun], (n_t,)
    mass0: float           # initial disc mass [Msun]


def log_grid(r_in, r_out, n_cells):
    """Cell edges r_{i-1/2} = r_in (r_out/r_in)^(i/n), i = 0..n, and centres r_i = (r_{i-1/2}
    r_{i+1/2})^1/2 (the middle in ln r)."""
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 2):
        raise ValueError(f"n_cells: must be an integer >= 2, got {n_cells!r}")
    edges = r_in * (r_out / r_in) ** (np.arange(n_cells + 1) / n_cells)
    edges[0], edges[-1] = r_in, r_out
    return edges, np.sqrt(edges[:-1] * edges[1:])


def cell_masses(sigma, edges, r_lo=0.0, r_hi=np.inf):
    """M_i = int 2 pi r Sigma(r) dr over each cell intersected with [r_lo, r_hi] (8-point
    Gauss-Legendre per cell: exact for a smooth Sigma to far below the scheme's error, and a
    sharp edge of Sigma at r_lo or r_hi is placed exactly)."""
    lo = np.clip(edges[:-1], r_lo, r_hi)
    hi = np.clip(edges[1:], r_lo, r_hi)
    half, mid = 0.5 * (hi - lo), 0.5 * (hi + lo)
    r = mid[:, None] + half[:, None] * _GAUSS_X[None, :]
    return half * np.sum(_GAUSS_W * 2.0 * np.pi * r * sigma(r), axis=1)


def face_coefficients(edges, r, nu, inner="zero_torque", outer="zero_torque"):
    """(a, b) with the face fluxes Mdot_f = a_f M_{f-1} - b_f M_f (cells left and right of face f):
    Mdot_f = -6 pi r_f^1/2 (g_f - g_{f-1}) / (r_f - r_{f-1}), g_i = nu r_i^1/2 M_i / A_i; at a
    zero-torque edge g = 0 on the edge (distance |r_edge - r_centre|), at a closed edge a = b = 0."""
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    c = nu * np.sqrt(r) / area                    # g_i = c_i M_i
    n = r.size
    d = np.zeros(n + 1)
    d[1:n] = 6.0 * np.pi * np.sqrt(edges[1:n]) / (r[1:] - r[:-1])
    if inner == "zero_torque":
        d[0] = 6.0 * np.pi * np.sqrt(edges[0]) / (r[0] - edges[0])
    if outer == "zero_torque":
        d[n] = 6.0 * np.pi * np.sqrt(edges[n]) / (edges[n] - r[-1])
    a, b = np.zeros(n + 1), np.zeros(n + 1)
    a[1:] = d[1:] * c
    b[:-1] = d[:-1] * c
    return a, b


def _fluxes(a, b, m):
    """Mdot_f = a_f M_{f-1} - b_f M_f for f = 0..n (no cell beyond the edges)."""
    flux = np.zeros(m.size + 1)
    flux[1:] += a[1:] * m
    flux[:-1] -= b[:-1] * m
    return flux


def _step(m, dt, theta, a, b):
    """One theta step of dM/dt = L M, (L M)_i = Mdot_{i-1/2} - Mdot_{i+1/2} (theta = 1/2
    Crank-Nicolson, 1 backward Euler): solve (1 - theta dt L) M' = (1 + (1 - theta) dt L) M.
    Returns M' and the masses dt (theta Mdot(M') + (1 - theta) Mdot(M)) through the two edges.
    sum(M') = sum(M) + those two to the solve's round-off. (M' = M + dt (F_{i-1/2} - F_{i+1/2})
    from the solved fluxes would close the sum exactly, but puts a relative error eps dt nu/dr^2
    into small cells at a small r_in, which Crank-Nicolson does not damp: it diverged at 1e-8.)"""
    flux_old = _fluxes(a, b, m)
    rhs = m + (1.0 - theta) * dt * (flux_old[:-1] - flux_old[1:])
    band = np.zeros((3, m.size))
    band[0, 1:] = -theta * dt * b[1:-1]                    # coefficient of M_{i+1} in row i
    band[1] = 1.0 + theta * dt * (b[:-1] + a[1:])
    band[2, :-1] = -theta * dt * a[1:-1]                   # coefficient of M_{i-1} in row i
    m_new = solve_banded((1, 1), band, rhs, check_finite=False)
    flux_new = _fluxes(a, b, m_new)
    return m_new, dt * (theta * flux_new[0] + (1.0 - theta) * flux_old[0]), \
        dt * (theta * flux_new[-1] + (1.0 - theta) * flux_old[-1])


def solve(problem: Problem, times, n_cells=800, n_steps=None) -> Solution:
    """Sigma(r, t) of `problem` at the output times (code units, ascending, >= 0) on n_cells
    logarithmic cells. n_steps (default 4 n_cells) Crank-Nicolson steps over [0, max(times)],
    each output interval divided evenly (at least one step); the first two steps of the run are
    four backward-Euler half steps (Rannacher start)."""
    times = np.atleast_1d(np.asarray(times, dtype=np.float64))
    if times.size == 0 or not np.all(np.isfinite(times)) or times[0] < 0.0 or np.any(np.diff(times) < 0.0):
        raise ValueError(f"times: must be finite, >= 0 and ascending, got {times.tolist()!r}")
    edges, r = log_grid(problem.r_in, problem.r_out, n_cells)
    n_steps = 4 * n_cells if n_steps is None else n_steps
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise ValueError(f"n_steps: must be an integer >= 1, got {n_steps!r}")
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    nu = problem.nu
    if callable(nu):   # nu(r) at the cell centres, where g = nu Sigma r^1/2 is taken
        nu = np.asarray(nu(r), dtype=np.float64)
        if nu.shape != r.shape or not np.all(nu >= 0.0):
            raise ValueError("nu: the callable must give nu(r) >= 0 at every cell centre")
    a, b = face_coefficients(edges, r, nu, problem.inner, problem.outer)
    m = cell_masses(problem.sigma0, edges, *problem.sigma0_range)
    mass0 = float(m.sum())
    dt_target = times[-1] / n_steps if times[-1] > 0.0 else 1.0
    sigma, mass_in, mass_out, mass = [], [], [], []
    t, lost_in, lost_out, started = 0.0, 0.0, 0.0, False
    for t_next in times:
        n = int(math.ceil((t_next - t) / dt_target - 1e-9)) if t_next > t else 0
        if n > 0:
            h = (t_next - t) / n
            plan = [(h, 0.5)] * n
            if not started:
                k = min(n, 2)
                plan = [(0.5 * h, 1.0)] * (2 * k) + plan[k:]
                started = True
            for dt, theta in plan:
                m, f_in, f_out = _step(m, dt, theta, a, b)
                lost_in, lost_out = lost_in - f_in, lost_out + f_out
            t = t_next
        sigma.append(m / area)
        mass_in.append(lost_in)
        mass_out.append(lost_out)
        mass.append(m.sum())
    return Solution(r=r, r_edges=edges, t=times, sigma=np.array(sigma), mass_in=np.array(mass_in),
                    mass_out=np.array(mass_out), mass=np.array(mass), mass0=mass0)


def l1_error(solution: Solution, sigma_exact, k):
    """sum_i |M_i - M_i^exact| / sum_i M_i^exact at output k, M_i^exact = `cell_masses` of
    sigma_exact(r) (the mass-weighted L1 error of the cell averages)."""
    edges = solution.r_edges
    exact = cell_masses(sigma_exact, edges)
    return float(np.sum(np.abs(solution.sigma[k] * np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) - exact)) / np.sum(exact))


def similarity_sigma(r, t, nu, r1, c):
    """The constant-nu similarity solution (Lynden-Bell & Pringle 1974, nu ~ r^gamma, gamma = 0):

        Sigma = c / (3 pi nu) T^-5/4 exp(-(r/r1)^2 / T),   T = 1 + t/t_s,   t_s = r1^2 / (12 nu),

    with Mdot = c T^-5/4 exp(-x) (4x - 1), x = (r/r1)^2 / T: the inflow at the origin is c T^-5/4
    and the disc mass c r1^2 T^-1/4 / (3 nu)."""
    big_t = 1.0 + 12.0 * nu * t / r1 ** 2
    return c / (3.0 * np.pi * nu) * big_t ** -1.25 * np.exp(-(np.asarray(r) / r1) ** 2 / big_t)


def problem_from_config(cfg, inner="zero_torque", outer="zero_torque", nu_factor=1.0) -> Problem:
    """The 1D problem of a validated parameter tree (`config.validate`, `config.load_config`), in
    code units; nu = nu_factor viscosity.nu.
    setup disc: Sigma0 = `initial.power_law_sigma`(disc.mass, disc.r_in, disc.r_out,
    disc.sigma_slope) on [disc.r_in, disc.r_out], the domain the disc's open boundaries
    (disc.boundary_in/out, else r_in/r_out).
    setup ring: Sigma0 = `analytic.viscous_ring_sigma`(R/R0, ring.tau0, ring.mass, R0) on
    [ring.x_min, ring.x_max] R0, the domain [ring.r_in, ring.r_out] R0, R0 = ring.r0."""
    from .analytic import viscous_ring_sigma
    from .initial import power_law_sigma
    from .params import RunParams
    if not nu_factor >= 0.0:
        raise ValueError(f"nu_factor: must be >= 0, got {nu_factor!r}")
    par = RunParams.from_config(cfg)
    if cfg["setup"] == "disc":
        d = cfg["disc"]
        sigma0 = lambda r: power_law_sigma(r, d["mass"], d["r_in"], d["r_out"], d["sigma_slope"])  # noqa: E731
        support = (d["r_in"], d["r_out"])
    else:
        rg = cfg["ring"]
        r0 = rg["r0"]
        sigma0 = lambda r: viscous_ring_sigma(r / r0, rg["tau0"], rg["mass"], r0)  # noqa: E731
        support = (rg["x_min"] * r0, rg["x_max"] * r0)
    return Problem(r_in=par.edge_in, r_out=par.edge_out, nu=nu_factor * par.nu, sigma0=sigma0,
                   sigma0_range=support, inner=inner, outer=outer)


def code_times(cfg, times):
    """Times in the run's output.time_unit (orbits, yr or s; `params.RunParams` computes the
    orbit) converted to code time."""
    from .params import RunParams
    return np.asarray(times, dtype=np.float64) * RunParams.from_config(cfg).output.time_unit


def to_dataset(solution: Solution, time_unit=None, attrs=None):
    """xarray Dataset in physical units: sigma(t, r) [g/cm^2], r, r_edge [AU], t [yr], the disc mass
    and the cumulative masses through the edges [Msun]; time_unit = (name, code time of one unit)
    adds t in the run's unit."""
    import xarray as xr
    s = solution
    coords = {"t": ("t", units.code_to_years(s.t), {"units": "yr"}), "r": ("r", s.r, {"units": "AU"}),
              **({"t_run": ("t", s.t / time_unit[1], {"units": time_unit[0]})} if time_unit else {})}
    data = {"sigma": (("t", "r"), units.sigma_code_to_cgs(s.sigma), {"units": "g/cm^2"}),
            "r_edge": ("r_edge", s.r_edges, {"units": "AU"}), "mass": ("t", s.mass, {"units": "Msun"}),
            "mass_in": ("t", s.mass_in, {"units": "Msun", "long_name": "cumulative mass out through r_in"}),
            "mass_out": ("t", s.mass_out, {"units": "Msun", "long_name": "cumulative mass out through r_out"})}
    return xr.Dataset(data, coords=coords, attrs={"mass0_msun": s.mass0, **(attrs or {})})


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m sphcore.viscous1d", description=__doc__.split("\n\n")[0])
    p.add_argument("params", help="the run's parameter file (YAML)")
    p.add_argument("--times", required=True, help="output times in the run's output.time_unit, e.g. 20,50,100")
    p.add_argument("--cells", type=int, default=800, help="number of logarithmic cells (default 800)")
    p.add_argument("--steps", type=int, default=None, help="time steps to the last time (default 4 x cells)")
    p.add_argument("--inner", default="zero_torque", choices=EDGES, help="inner edge type (default zero_torque)")
    p.add_argument("--outer", default="zero_torque", choices=EDGES, help="outer edge type (default zero_torque)")
    p.add_argument("--nu-factor", type=float, default=1.0, help="nu = this times viscosity.nu (default 1)")
    p.add_argument("--out", default=None, help="write Sigma(r, t) and the edge masses to this netCDF file")
    args = p.parse_args(argv)
    from .config import load_config
    try:
        times = [float(s) for s in args.times.split(",") if s.strip()]
    except ValueError:
        p.error(f"--times: comma-separated numbers expected, got {args.times!r}")
    if args.cells < 2:
        p.error(f"--cells: must be >= 2, got {args.cells}")
    try:
        cfg = load_config(args.params)
        problem = problem_from_config(cfg, inner=args.inner, outer=args.outer, nu_factor=args.nu_factor)
        t = code_times(cfg, times)
        sol = solve(problem, t, n_cells=args.cells, n_steps=args.steps)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    unit = cfg["output"]["time_unit"]
    print(f"{args.params}: r = {problem.r_in:g}-{problem.r_out:g} AU, nu = {units.nu_code_to_cgs(problem.nu):.4g} "
          f"cm^2/s, edges {problem.inner}/{problem.outer}, {args.cells} cells, M0 = {sol.mass0:.6g} Msun")
    print(f"{'t [' + unit + ']':>12} {'t [yr]':>10} {'lost in':>10} {'lost out':>10} {'disc':>10}  (of M0)")
    for k, tk in enumerate(times):
        print(f"{tk:12g} {units.code_to_years(t[k]):10.4g} {sol.mass_in[k] / sol.mass0:10.6f} "
              f"{sol.mass_out[k] / sol.mass0:10.6f} {sol.mass[k] / sol.mass0:10.6f}")
    if args.out:
        to_dataset(sol, (unit, float(code_times(cfg, 1.0))),
                   {"params": str(args.params), "nu_cgs": units.nu_code_to_cgs(problem.nu), "inner": problem.inner,
                    "outer": problem.outer, "cells": args.cells}).to_netcdf(args.out)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
