"""The viscous ring with physical viscosity only: how fast it spreads, and whether the viscous
term transports the angular momentum it should.

Docs: docs/results.md, "The viscous ring (Figs. A.1-A.3, A.5)": the fitted spreading and the torque
ratios of the nu-only ring.
Command: NUMBA_NUM_THREADS=1 python studies/ring_spreading.py 20000:60 40000:60 10000:50

    NUMBA_NUM_THREADS=1 python studies/ring_spreading.py [N:NB ...]   (default 20000:60 40000:60)

For each particle number N and neighbour number NB: the ring of the workflow's ring runs (R0 =
0.04 AU, nu0 = 1e15 cm^2/s, tau0 = 0.02, particles over 0.3-1.8 R0, the paper's scheme, the
viscous stress only) to 6e5 s, with a profile every 1e5 s (30 bins over 0.5-2 R0, the particles'
mean SPH Sigma per annulus). It prints
- nu_eff/nu0 with its uncertainty from the 1D fit to the mass-binned profiles after t = 0 (the
  summary's measure, sphcore.ringfit), the mean nu over [0, t] fitted to each profile alone, and
  what the fit gives for this ring with its pressure and exactly nu0 (sphcore.ringfit.pressure_nu);
- the earlier measure beside it: the tau of the closest Lynden-Bell & Pringle profile to the mean
  particle Sigma at each time (sphcore.ringtest.fit_tau) beside the analytic tau, and nu_eff/nu0
  from it two ways: from the first and the last profile and from a least-squares line through all
  seven;
- at 0, 2, 4 and 6 x 1e5 s, through R = 0.9, 1.0 and 1.1 R0: the torque of the viscous term on
  the gas inside R (the SPH force, sphcore.sph.reference) over the analytic torque of a
  Keplerian ring, -3 pi nu Sigma R^2 Omega, and over 2 pi nu Sigma R^3 dOmega/dR with the shear
  measured on the particles (a fit of ln Omega against ln R within 0.05 R0), and that measured
  d ln Omega / d ln R (Keplerian: -1.5; the ring's pressure makes it steeper).
A torque over the measured-shear torque near 1 says that the viscous term is right; a different
spreading then comes from elsewhere (the profile's shape, the pressure, the ring's secular
instability).
"""
import sys

import numpy as np

from sphcore import ringfit, ringtest, units
from sphcore.config import validate
from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
from sphcore.simulation import Simulation
from sphcore.sph.neighbours import neighbour_list
from sphcore.sph.reference import force_pass, gradient_pass

T_END_S = 6e5
TORQUE_TIMES_S = (0.0, 2e5, 4e5, 6e5)
NU0 = ringtest.NU0_CGS


def torques(sim, r0):
    """[(R/R0, T/G_kepler, T/G_measured_shear, dlnOmega/dlnR)] for R = 0.9, 1.0, 1.1 R0."""
    g, par = sim.gas, sim.params
    x, y, vx, vy, m, sig, h = g.x, g.y, g.vx, g.vy, g.m, g.sigma, g.h
    start, nbr = neighbour_list(x, y, h)
    _, _, div, vgrad, _, _ = gradient_pass(x, y, vx, vy, m, sig, h, start, nbr, True, False)
    nu = units.nu_cgs_to_code(NU0)
    tau = shear_tensor(vgrad, nu, sig)
    xs, ys = x - sim.bodies.x[0], y - sim.bodies.y[0]
    r = np.hypot(xs, ys)
    shear_only = ViscositySwitches(shear=True, bulk=False, bulk_f=par.visc.bulk_f, xsph=False, xsph_x=0.0, mg=False,
                                   mg_alpha=0.0, mg_beta=1.0)
    ax, ay, _ = force_pass(x, y, vx, vy, m, sig, h, np.zeros_like(x), div, tau, np.sqrt(par.cs2_coeff / r),
                           start, nbr, shear_only)
    omega = (xs * vy - ys * vx) / r ** 2
    rows = []
    for f in (0.9, 1.0, 1.1):
        radius = f * r0
        torque = float(np.sum((m * (xs * ay - ys * ax))[r < radius]))
        sigma_r = float(np.mean(sig[np.abs(r - radius) < 0.01 * r0]))
        near = np.abs(r - radius) < 0.05 * r0
        slope, icept = np.polyfit(np.log(r[near]), np.log(omega[near]), 1)
        omega_r = np.exp(slope * np.log(radius) + icept)
        g_kepler = -3.0 * np.pi * nu * sigma_r * radius ** 2 * radius ** -1.5
        g_shear = 2.0 * np.pi * nu * sigma_r * radius ** 2 * slope * omega_r
        rows.append((f, torque / g_kepler, torque / g_shear, slope))
    return rows


def run(n, nb):
    cfg = ringtest.ring_config("nu", n_particles=n, n_neighbours=nb, x_min=0.3, x_max=1.8, t_end_s=T_END_S)
    cfg["output"]["profile_every"] = T_END_S / 6
    cfg = validate(cfg)
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    r0, unit = cfg["ring"]["r0"], sim.params.output.time_unit
    sim.recorder.due(sim)   # the profile at t = 0
    sim.step()              # the first step: every field evaluated
    sim.recorder.due(sim)
    at_r0 = np.abs(np.hypot(sim.gas.x, sim.gas.y) - r0) < 0.02 * r0
    print(f"N = {n}, {nb} neighbours, h/R0 at R0 = {np.median(sim.gas.h[at_r0]) / r0:.3f}", flush=True)
    for t_s in TORQUE_TIMES_S:
        while sim.t < t_s * unit:
            sim.step()
            sim.recorder.due(sim)
        text = "; ".join(f"R = {f:g} R0: T/G_kep {a:.3f}, T/G_shear {b:.3f}, dlnOmega/dlnR {k:.3f}"
                         for f, a, b, k in torques(sim, r0))
        print(f"  t = {units.code_to_seconds(sim.t):.3g} s: {text}", flush=True)
    edges = sim.params.output.r_edges
    centres = 0.5 * (edges[1:] + edges[:-1])
    t = np.array(sim.recorder.profiles["time"])
    fit = np.array([ringtest.fit_tau(cfg, centres, s) for s in sim.recorder.profiles["sigma_sph"]])
    exact = np.array([ringtest.analytic_tau(cfg, tc) for tc in t])
    two_point = (fit[-1] - fit[0]) / (exact[-1] - exact[0])
    least_squares = np.polyfit(t, fit, 1)[0] / np.polyfit(t, exact, 1)[0]
    nu_fit = ringfit.fit_profiles(cfg, t, edges, sim.recorder.profiles["sigma"])
    print(f"  nu_eff/nu0, 1D fit: {nu_fit} (curvature {nu_fit.err_curv:.3f}, bootstrap {nu_fit.err_boot:.3f}); per "
          "profile " + ", ".join(f"{v:.3f}" for v in nu_fit.nu_per_time) + "; a ring with exactly nu0 and this "
          f"pressure: {ringfit.pressure_nu(cfg, t, edges):.3f}", flush=True)
    print("  tau fitted / analytic: " + ", ".join(f"{a:.4f}/{b:.4f}" for a, b in zip(fit, exact)))
    print(f"  nu_eff/nu0 from tau: {two_point:.3f} (first and last profile), {least_squares:.3f} (least squares, "
          "all profiles)",
          flush=True)


def main(argv):
    for spec in argv or ["20000:60", "40000:60"]:
        n, nb = (int(v) for v in spec.split(":"))
        run(n, nb)


if __name__ == "__main__":
    main(sys.argv[1:])
