"""A fixed Jupiter opens a gap (paper Sect. 4.1.1, Fig. 2) in a low-resolution disc.

Disc 3.5-7.5 AU (Sigma ~ r^-3/4), 6,000 particles, 50 neighbours, reference physics (H/r = 0.05,
nu0, bulk viscosity, XSPH), Jupiter on a fixed circular orbit at 5.2 AU accreting without
growing. The open boundaries sit at 2 and 10 AU, away from the disc's edges: at this resolution
(h ~ 0.25 AU) an edge that is also an open boundary loses a layer of ~H^2/h per orbit to the
boundary, which would swamp the comparison. Every azimuthal average is compared with the same
disc evolved without the planet (same particles, same edge spreading), so the ratio isolates the
planet's effect. 12 orbits of the planet, ~2,000 steps per run.
"""
import numpy as np
import pytest

from sphcore.config import validate
from sphcore.simulation import Simulation

ORBITS = 12


def _run(with_planet):
    cfg = validate({
        "name": "gap_test",
        "disc": {"n_particles": 6000, "r_in": 3.5, "r_out": 7.5, "mass": 0.005,
                 "boundary_in": 2.0, "boundary_out": 10.0},
        "sph": {"n_neighbours": 50},
        "planets": [{"mass": 1.0, "a": 5.2, "orbit": "fixed", "accretion": "fixed"}] if with_planet else [],
        "output": {"t_ref_radius": 5.2, "profile_every": ORBITS, "profile_bins": 16,
                   "profile_r_min": 2.0, "profile_r_max": 10.0, "checkpoint_every": 1e9,
                   "progress_every": 1e9},
    })
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    while sim.t < ORBITS * sim.params.output.time_unit:
        sim.step()
        sim.recorder.due(sim)
    edges = sim.params.output.r_edges
    r = 0.5 * (edges[1:] + edges[:-1])
    return r, np.array(sim.recorder.profiles["sigma_sph"]), sim


@pytest.fixture(scope="module")
def gap_runs():
    return _run(True), _run(False)


def test_fixed_jupiter_opens_a_gap(gap_runs):
    (r, with_planet, sim), (_, without, _) = gap_runs
    ratio = with_planet[-1] / without[-1]
    near = np.abs(r - 5.2) < 0.5
    far = (np.abs(r - 5.2) > 1.4) & (r > 3.5) & (r < 7.5)
    # measured after 12 orbits: the three bins within 0.5 AU at 0.58, 0.53, 0.59 (mean 0.57) of
    # the planet-free disc
    assert np.mean(ratio[near]) < 0.7
    # far from the planet the disc stays close to its planet-free twin (measured 0.88, 0.91, 1.08)
    assert np.all(np.abs(ratio[far] - 1.0) < 0.3)
    # the planet accreted, and the mass budget closes to round-off
    accreted = sim.bodies.accreted[1]
    assert accreted > 0
    budget = sim.gas.m.sum() + accreted + sim.ledger.lost_inner + sim.ledger.lost_outer
    assert abs(budget - sim.mass_initial) < 1e-13 * sim.mass_initial
