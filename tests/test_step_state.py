"""The state the step loop carries between steps: the last evaluation's per-particle values stay
aligned with the particles when particles are removed."""
import numpy as np

from sphcore.config import validate
from sphcore.pointwise import isothermal
from sphcore.simulation import Simulation

QUIET = dict(log=lambda msg: None)

# 600 particles, 2-9 AU, a fixed Jupiter, all terms of the reference model on (~5 ms a step)
USER = {
    "name": "state",
    "disc": {"n_particles": 600, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 5},
    "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
    "sph": {"n_neighbours": 40},
    "output": {"progress_every": 1.0e9},
}


def test_removal_keeps_evaluation_values_aligned():
    """The next timestep uses c_s, div and v_sig of the last evaluation with p[h, ax, ay]; after
    particles are removed (here three inside the inner boundary, one near the start of the
    arrays) they must still belong to the same particles. c_s depends on the position only,
    so it is checked exactly against a recomputation for the particles that are left."""
    sim = Simulation.from_config(validate(USER), **QUIET)
    sim.step()
    p, b = sim.p, sim.b
    n = p["x"].size
    gone = [3, n // 2, n - 1]
    for i in gone:
        p["x"][i], p["y"][i] = 0.5 * sim.r_in, 0.0
    div_before = np.delete(sim._div, gone)
    sim._remove_particles()
    assert sim.p["x"].size == n - 3
    cs_now, _ = isothermal(sim.p["x"], sim.p["y"], b["x"][0], b["y"][0], sim.h_over_r ** 2 * sim.m_star, sim.p["sigma"])
    assert np.array_equal(sim._cs, cs_now)
    assert np.array_equal(sim._div, div_before)
    assert sim._vsig.shape == sim.n_nb.shape == (n - 3,)
    assert np.isfinite(sim._timestep())
