"""The angular-momentum ledger of output.lz_budget (`state.Ledger`): with every edge condition the
disc's L_z, the bodies', the held annuli's and the booked channels add up to the start's.

The identity (global steps): the disc and its held annuli, kicked and drifted as one system, change
their L_z only by the torques of the hydrodynamic pairs (not central: lz_scheme), by the XSPH
share of the drift (lz_xsph), by the gas-body gravity where it is not mutual (a fixed planet, or a
free one that feels only the gas outside its Roche lobe: lz_gravity), by the damping zones
(lz_damping) and by the resets of the held particles to their orbits and masses (lz_held):

    L_disc + L_bodies + L_held(t) - L_held(0) + lz_held + lz_damping - lz_scheme - lz_xsph - lz_gravity = L(0)

Facts checked at the smallest disc that shows them (700 particles, 12 steps, no particle removed
in that time: the boundary and accretion channels are the stress study's):
- the identity holds to round-off (measured <= 5e-15 of L(0) at 1,500 particles over 40 steps;
  asserted 1e-12) for the quiet scheme's held annuli (XSPH, shear stress, reconstructed-jump AV)
  and the MFM's held, zero_torque, follow and outflow edges, each with damping zones and a fixed
  planet, while without the booked channels it misses by 1e-5 or more;
- booking changes nothing of the run: the state is bitwise that of the same run without it;
- the channels continue across a restart file;
- individual steps are refused naming the field.
"""
import copy

import numpy as np
import pytest

from sphcore import diagnostics
from sphcore.config import ConfigError, validate
from sphcore.physics import buffers
from sphcore.simulation import Simulation

QUIET = dict(log=lambda msg: None)
STEPS = 12
TOLERANCE = 1e-12   # of L(0): round-off of the sums (measured <= 5e-15)

DISC = {"name": "lz", "planets": [{"mass": 1.0, "a": 4.0, "orbit": "fixed", "accretion": "none"}],
        "disc": {"n_particles": 700, "r_in": 2.0, "r_out": 6.0, "mass": 0.01, "seed": 3,
                 "damping_in": 0.3, "damping_out": 0.5},
        "viscosity": {"nu": 1.0e16},
        "sph": {"n_neighbours": 30},
        "output": {"checkpoint_every": 1.0e9, "record_every": 1.0e9, "profile_every": 1.0e9,
                   "profile_bins": 10, "map_pixels": 8, "progress_every": 1.0e9, "lz_budget": True}}

CASES = [("quiet", None), ("mfm", "held"), ("mfm", "zero_torque"), ("mfm", "follow"), ("mfm", "outflow")]


def config(scheme, edge, **output):
    user = copy.deepcopy(DISC)
    user["scheme"] = scheme
    if edge is not None:
        user["disc"].update(inner_edge=edge, outer_edge=edge)
    user["output"].update(output)
    return validate(user)


def disc_and_bodies_lz(sim):
    g, b = sim.gas, sim.bodies
    own = g.buffer == 0
    return diagnostics.angular_momentum(g.x[own], g.y[own], g.vx[own], g.vy[own], g.m[own], b.x, b.y, b.vx, b.vy, b.m)


def booked(sim, held0):
    """The left side of the identity minus L_disc + L_bodies."""
    return buffers.held_lz(sim.gas) - held0 + sim.ledger.lz_booked()


@pytest.mark.parametrize("scheme,edge", CASES)
def test_angular_momentum_budget_closes(scheme, edge):
    sim = Simulation.from_config(config(scheme, edge), **QUIET)
    l0, held0 = disc_and_bodies_lz(sim), buffers.held_lz(sim.gas)
    n0 = sim.gas.n
    for _ in range(STEPS):
        sim.step()
    assert sim.gas.n == n0, "a particle was removed: the boundary channels are not booked here"
    lz = disc_and_bodies_lz(sim)
    residual = (lz + booked(sim, held0) - l0) / l0
    unbooked = (lz - l0) / l0
    assert abs(residual) < TOLERANCE, (residual, unbooked)
    assert abs(unbooked) > 1e-6, unbooked   # the channels carry something: the check can fail
    assert sim.ledger.lz_damping != 0.0 and sim.ledger.lz_gravity != 0.0 and sim.ledger.lz_held != 0.0


@pytest.mark.parametrize("scheme,edge", [("quiet", None), ("mfm", "outflow")])
def test_booking_leaves_the_run_unchanged(scheme, edge):
    runs = []
    for book in (True, False):
        sim = Simulation.from_config(config(scheme, edge, lz_budget=book), **QUIET)
        for _ in range(STEPS):
            sim.step()
        runs.append(sim)
    a, b = runs
    for key in ("x", "y", "vx", "vy", "sigma", "h", "m"):
        assert np.array_equal(getattr(a.gas, key), getattr(b.gas, key)), key
    assert np.array_equal(a.bodies.x, b.bodies.x) and a.t == b.t
    assert b.ledger.lz_scheme == 0.0 and a.ledger.lz_scheme != 0.0


def test_ledger_continues_across_a_restart():
    sim = Simulation.from_config(config("mfm", "outflow"), **QUIET)
    for _ in range(STEPS // 2):
        sim.step()
    resumed = Simulation.from_dataset(sim.to_dataset(), **QUIET)
    for s in (sim, resumed):
        for _ in range(STEPS // 2):
            s.step()
    for name in ("lz_held", "lz_damping", "lz_scheme", "lz_xsph", "lz_gravity"):
        assert getattr(resumed.ledger, name) == getattr(sim.ledger, name), name


def test_individual_steps_refused():
    user = copy.deepcopy(DISC)
    user["integrator"] = {"individual": True}
    with pytest.raises(ConfigError, match="output.lz_budget"):
        validate(user)
