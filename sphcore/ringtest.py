"""The viscous ring test (paper appendix A): run variants, errors and effective viscosities.

Shared by the tests, the benchmarks and the figures, so a number quoted anywhere is computed
one way. Times in seconds, radii in R0, Sigma in M/R0^2 where stated; code units otherwise.

Effective shear viscosity of a term, two ways:
  - from the spreading (`effective_nu_fit`): the one nu with which the 1D solution of the same
    ring (its initial profile and open boundaries, `viscous1d`) matches the particle ring's
    mass-binned profiles at every time after t = 0 (`ringfit.fit_profiles`), with its
    uncertainty. The earlier measure, `effective_nu_from_spreading`, is the change of the
    L1-fitted Lynden-Bell & Pringle tau (`fit_tau`) of the mean particle Sigma between the first
    and the last profile: the L1 cost is flat in tau and the kernel-smoothed profile keeps a
    higher peak, 0.84 nu0 for the figures ring where the fit gives 0.96 (studies/ring_fit.py);
  - from the torque: the z torque that the term exerts on all gas inside R0, divided by the
    torque of the physical shear term with nu0 on the same particles (the viscous angular
    momentum flux through R0 is proportional to nu), nu_eff / nu0 at one instant.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from . import analytic, units
from .config import validate
from .physics.viscosity import ViscositySwitches, shear_tensor
from .sph.neighbours import neighbour_list
from .sph.reference import force_pass, gradient_pass

#: the variants of Figs. A.1, A.2, A.3, A.5 and the scheme with no viscosity at all
VARIANTS = {
    "nu": {"nu": 1.0e15, "bulk": False, "xsph": False, "mg": False},
    "nu_bulk_xsph": {"nu": 1.0e15, "bulk": True, "xsph": True, "mg": False},
    "bulk": {"nu": 0.0, "bulk": True, "xsph": False, "mg": False},
    "mg_beta1": {"nu": 0.0, "bulk": False, "xsph": False, "mg": True, "mg_alpha": 0.0, "mg_beta": 1.0},
    "none": {"nu": 0.0, "bulk": False, "xsph": False, "mg": False},
}

NU0_CGS = 1.0e15


def ring_config(variant: str, n_particles: int = 10000, n_neighbours: int = 50, t_end_s: float = 6e5,
                density: str = "summation", scheme: str = "paper", viscosity: dict | None = None,
                mfm: dict | None = None, sph: dict | None = None, eos: dict | None = None, **ring_overrides) -> dict:
    """Validated parameters of one ring variant (profiles every t_end/2, 30 bins over 0.5-2 R0).
    scheme: the method preset under the variant's viscosity terms (the appendix figures: paper);
    viscosity: further changes of the viscosity section; mfm: of the mfm section; sph: of the sph
    section beyond n_neighbours and density (e.g. the kernel); eos: of the eos section (h_over_r:
    the ring's pressure, which slows its spreading, `ringfit.pressure_nu`)."""
    ring = {"n_particles": n_particles, "x_min": 0.5, "x_max": 1.5}
    ring.update(ring_overrides)
    cfg = {
        "name": f"ring_{variant}", "scheme": scheme, "setup": "ring", "ring": ring,
        "viscosity": {**VARIANTS[variant], **(viscosity or {})},
        "sph": {"n_neighbours": n_neighbours, "density": density, **(sph or {})},
        "output": {"time_unit": "s", "checkpoint_every": t_end_s, "record_every": t_end_s / 4,
                   "profile_every": t_end_s / 2, "profile_bins": 30, "progress_every": 1e9},
    }
    if mfm:
        cfg["mfm"] = dict(mfm)
    if eos:
        cfg["eos"] = dict(eos)
    cfg = validate(cfg)
    r0 = cfg["ring"]["r0"]
    cfg["output"]["profile_r_min"], cfg["output"]["profile_r_max"] = 0.5 * r0, 2.0 * r0
    return validate(cfg)


def analytic_tau(cfg: dict, t_code: float, nu_cgs: float = NU0_CGS) -> float:
    """tau = tau0 + 12 nu t / R0^2 for the configured ring."""
    return cfg["ring"]["tau0"] + analytic.ring_tau(t_code, units.nu_cgs_to_code(nu_cgs), cfg["ring"]["r0"])


def profile_model(cfg: dict, r_centres: np.ndarray, tau: float) -> np.ndarray:
    r0 = cfg["ring"]["r0"]
    return analytic.viscous_ring_sigma(r_centres / r0, tau, cfg["ring"]["mass"], r0)


def l1_error(cfg: dict, r_centres: np.ndarray, sigma: np.ndarray, tau: float) -> float:
    """sum |Sigma_sph - Sigma_analytic| / sum Sigma_analytic over the bins (empty bins count as 0)."""
    ana = profile_model(cfg, r_centres, tau)
    return float(np.sum(np.abs(np.nan_to_num(sigma) - ana)) / np.sum(ana))


def fit_tau(cfg: dict, r_centres: np.ndarray, sigma: np.ndarray) -> float:
    """tau of the analytic profile closest (L1) to the simulated one."""
    sig = np.nan_to_num(sigma)

    def cost(tau):
        return float(np.sum(np.abs(sig - profile_model(cfg, r_centres, tau))))

    res = minimize_scalar(cost, bounds=(0.2 * cfg["ring"]["tau0"], 10 * cfg["ring"]["tau0"]),
                          method="bounded", options={"xatol": 1e-6})
    return float(res.x)


def torque_ratios(sim) -> dict:
    """Torque on the gas inside R0 by each dissipative term, over that of nu0 shear (same state)."""
    g, par = sim.gas, sim.params
    x, y, vx, vy, m, sig, h = g.x, g.y, g.vx, g.vy, g.m, g.sigma, g.h
    start, nbr = neighbour_list(x, y, h)
    _, _, div, vgrad, _, _ = gradient_pass(x, y, vx, vy, m, sig, h, start, nbr, True, False)
    r2 = (x - sim.bodies.x[0]) ** 2 + (y - sim.bodies.y[0]) ** 2
    cs = np.sqrt(par.cs2_coeff / np.sqrt(r2))
    tau = shear_tensor(vgrad, units.nu_cgs_to_code(NU0_CGS), sig)
    no_pressure = np.zeros_like(x)
    inner = r2 < sim.cfg["ring"]["r0"] ** 2
    off = ViscositySwitches(shear=False, bulk=False, bulk_f=par.visc.bulk_f, xsph=False, xsph_x=0.0, mg=False,
                            mg_alpha=0.0, mg_beta=1.0)
    terms = {"nu0": off._replace(shear=True), "bulk": off._replace(bulk=True), "mg_beta1": off._replace(mg=True)}
    torque = {}
    for name, switches in terms.items():
        ax, ay, _ = force_pass(x, y, vx, vy, m, sig, h, no_pressure, div, tau, cs, start, nbr, switches)
        torque[name] = float(np.sum((m * (x * ay - y * ax))[inner]))
    return {name: value / torque["nu0"] for name, value in torque.items()}


def run_ring(variant: str, n_particles: int = 10000, t_end_s: float = 6e5, sample_torque=False, **kw):
    """Run one variant to t_end_s; returns a dict with times [s], profiles (sigma: the mean particle
    Sigma per annulus, sigma_mass: the mass in each annulus over its area; code units), the bin
    edges r_edges [AU], the fitted taus and the L1 errors of sigma."""
    from .simulation import Simulation

    cfg = ring_config(variant, n_particles=n_particles, t_end_s=t_end_s, **kw)
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    t_end = t_end_s * sim.params.output.time_unit
    torques = []
    while sim.t < t_end:
        sim.step()
        sim.recorder.due(sim)
        if sample_torque and sim.step_count % 50 == 0:
            torques.append(torque_ratios(sim))
    edges = sim.params.output.r_edges
    rc = 0.5 * (edges[1:] + edges[:-1])
    nu_cgs = cfg["viscosity"]["nu"]
    out = {"cfg": cfg, "r": rc, "r_edges": np.array(edges), "time_s": [], "sigma": [], "tau_analytic": [],
           "tau_fit": [], "l1": [], "steps": sim.step_count, "torques": torques,
           "sigma_mass": np.array(sim.recorder.profiles["sigma"])}
    for t, sig in zip(sim.recorder.profiles["time"], sim.recorder.profiles["sigma_sph"]):
        tau_a = analytic_tau(cfg, t, nu_cgs)
        out["time_s"].append(units.code_to_seconds(t))
        out["sigma"].append(sig)
        out["tau_analytic"].append(tau_a)
        out["tau_fit"].append(fit_tau(cfg, rc, sig))
        out["l1"].append(l1_error(cfg, rc, sig, tau_a))
    return out


def effective_nu_fit(result: dict, **kw):
    """nu_eff / nu0 of a `run_ring` result with its uncertainty: the 1D fit to all its mass-binned
    profiles after t = 0 (`ringfit.fit_run`; a `ringfit.NuFit`, .nu and .err)."""
    from . import ringfit
    return ringfit.fit_run(result, **kw)


def effective_nu_from_spreading(result: dict) -> float:
    """The earlier measure: nu_eff / nu0 from the L1-fitted tau (`fit_tau`) of the mean particle
    Sigma between the first and the last profile (flat in tau and read off the kernel-smoothed
    profile: the module docstring; `effective_nu_fit` is the measure the summary reports)."""
    cfg = result["cfg"]
    dt = (result["time_s"][-1] - result["time_s"][0])
    tau_nu0 = analytic_tau(cfg, units.seconds_to_code(dt)) - cfg["ring"]["tau0"]
    return (result["tau_fit"][-1] - result["tau_fit"][0]) / tau_nu0
