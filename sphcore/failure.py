"""Failure diagnosis: the per-step checks and the error messages that say what went wrong.

Every evaluation is followed by `check_finite`: a non-finite state (x, y, v, Sigma, h) is
reported first, so the particle named is where the bad value entered, not a neighbour it spread
to; a non-finite derivative is traced to the term that produced it (`term_report`: each force
term re-evaluated alone for that particle). After each step `check_energy` stops a run whose
particles have been flung out (v^2 r / (G M_star) above MAX_ENERGY_RATIO). `check_dt_floor`
stops a run whose timestep collapsed. All raise `SimulationError`; the run loop then keeps the
last good restart file.
"""
import math

import numpy as np

from .checks import count_nonfinite, count_unsound, first_nonfinite, first_nonpositive, max_energy_ratio
from .physics.gravity import gas_accel_from_bodies
from .physics.viscosity import FORCE_TERMS, only
from .sph.leafpass import every_row, leaf_candidates, leaf_neighbours
from .derivs import force_options
from .sph.passes import leaf_force

# a step that leaves a particle with v^2 r / (G M_star) above this (relative to the star: 1 on
# a Kepler circle, 2 at escape speed) has blown the energy up; measured maxima in normal runs
# and the margin: docs/stability.md
MAX_ENERGY_RATIO = 100.0

STATE_FIELDS = ("x", "y", "vx", "vy", "sigma", "h")
DERIVATIVE_FIELDS = ("dsigma", "ax", "ay", "xsph_x", "xsph_y")


class SimulationError(RuntimeError):
    """The run cannot continue (non-finite values, no particles, timestep below the floor)."""


def _when(sim):
    return f"step {sim.step_count}, t = {sim.t / sim.params.output.time_unit:.6g} {sim.params.output.time_unit_name}"


def check_finite(sim, active=None):
    """Stop on a non-finite state or derivative (module docstring). active: only the rows of
    these particles have new derivatives (individual steps); the state is checked for all."""
    gas = sim.gas
    rows = every_row(None if active is None else active.view(np.uint8), gas.n, sim.ws)
    bad = count_unsound(*(getattr(gas, name) for name in STATE_FIELDS + DERIVATIVE_FIELDS), rows)
    b = sim.bodies
    if not bad and all(np.all(np.isfinite(getattr(b, k))) for k in ("ax", "ay", "x", "y")):
        return
    for name in STATE_FIELDS + DERIVATIVE_FIELDS:
        a = getattr(gas, name)
        if count_nonfinite(a):
            i = first_nonfinite(a)
            raise SimulationError(
                f"non-finite {name} at {_when(sim)}, particle id {int(gas.pid[i])} at "
                f"r = {math.hypot(gas.x[i], gas.y[i]):.4g} AU" + describe_terms(sim, i))
    i = first_nonpositive(gas.sigma)
    if i >= 0:
        raise SimulationError(f"non-positive sigma ({gas.sigma[i]:.3g}) at step {sim.step_count}, particle id "
                              f"{int(gas.pid[i])} (continuity equation; reduce integrator.safety)")
    for name in ("ax", "ay", "x", "y"):
        if not np.all(np.isfinite(getattr(b, name))):
            raise SimulationError(f"non-finite body {name} at step {sim.step_count}")


def energy_ratio(gas, bodies):
    """(max_i v_i^2 r_i / (G M_star), i): specific kinetic energy over the local Keplerian one,
    relative to the star (i: the first NaN, if any)."""
    b = bodies
    ratio, i = max_energy_ratio(gas.x, gas.y, gas.vx, gas.vy, b.x[0], b.y[0], b.vx[0], b.vy[0], b.m[0])
    return float(ratio), int(i)


def check_energy(sim):
    ratio, i = energy_ratio(sim.gas, sim.bodies)
    if not ratio <= MAX_ENERGY_RATIO:
        gas = sim.gas
        what = "non-finite velocity" if not math.isfinite(ratio) else \
            f"energy blow-up: v^2 r / (G M_star) = {ratio:.3g} > {MAX_ENERGY_RATIO:g}"
        raise SimulationError(
            f"{what} at {_when(sim)}, particle id {int(gas.pid[i])} at "
            f"r = {math.hypot(gas.x[i], gas.y[i]):.4g} AU (reduce integrator.safety)"
            + describe_terms(sim, i, blow_up=True))


def check_dt_floor(sim, dt):
    floor = sim.params.integrator.dt_floor
    if not dt >= floor:
        raise SimulationError(f"timestep {dt:.3g} below the floor {floor:.3g} (integrator.dt_floor) at "
                              f"step {sim.step_count}, t = {sim.t / sim.params.output.time_unit:.6g}")


def check_particles_left(sim):
    if sim.gas.n == 0:
        raise SimulationError(f"no particles left at step {sim.step_count} (all accreted or lost)")


def term_report(sim, i):
    """Acceleration (ax, ay) of particle i (current order) from each term alone, at the last
    evaluation: pressure, each viscous term of the switch record and gravity, re-evaluated
    one at a time (only on a failure; one force pass per term), and the gradient-pass values
    of i."""
    gas, d, visc = sim.gas, sim.derivs, sim.params.visc
    x, y, m, h = gas.x, gas.y, gas.m, gas.h
    # every leaf walked and every row flagged (an individual-step evaluation has them only
    # near its active particles)
    nb = leaf_neighbours(x, y, h, leaf_candidates(x, y, h))
    none = np.zeros_like(d.pressure)

    options = force_options(sim.params, d.gradv, d.tinv)

    def alone(pressure, switches):
        ax, ay, _ = leaf_force(x, y, d.vx, d.vy, m, d.sigma, h, pressure, d.div, d.tau, d.cs, nb.runs, switches,
                               **{**options, "gradv": options["gradv"] if switches.rav else None,
                                  "pair_nu": options["pair_nu"] if switches.pairwise else None})
        return float(ax[i]), float(ay[i])

    terms = {"pressure": alone(d.pressure, only(visc, None))}
    for flag, label in FORCE_TERMS.items():
        if getattr(visc, flag):
            terms[label] = alone(none, only(visc, flag))
    gx, gy = np.zeros(1), np.zeros(1)
    b = sim.bodies
    gas_accel_from_bodies(x[i:i + 1], y[i:i + 1], b.x, b.y, b.m, d.eps2, gx, gy)
    terms["gravity"] = (float(gx[0]), float(gy[0]))
    gradient = {"continuity": float(gas.dsigma[i]), "divergence": float(d.div[i])}
    if visc.xsph:
        gradient["XSPH"] = float(d.xsph[i, 0] + d.xsph[i, 1])
    return terms, gradient


def describe_terms(sim, i, blow_up=False):
    """'; failing term: ...' (or the largest term for a blow-up) for an error message."""
    try:
        terms, gradient = term_report(sim, i)
    except Exception as exc:   # the diagnosis must never hide the failure itself
        return f"; term diagnosis failed ({type(exc).__name__}: {exc})"
    mag = {k: math.hypot(*v) for k, v in terms.items()}
    listing = ", ".join(f"{k} |a| = {v:.3g}" for k, v in mag.items())
    bad_grad = [k for k, v in gradient.items() if not math.isfinite(v)]
    bad = [k for k, v in mag.items() if not math.isfinite(v)]
    if blow_up:
        finite = {k: v for k, v in mag.items() if math.isfinite(v)}
        head = f"largest term: {max(finite, key=finite.get)}" if finite else "all terms non-finite"
    elif bad_grad:
        head = f"failing term: {', '.join(bad_grad)} (gradient pass)"
    elif bad:
        head = f"failing term: {', '.join(bad)}"
    else:
        head = "failing term: none alone (their sum or the update overflowed)"
    return f"; {head} ({listing})"
