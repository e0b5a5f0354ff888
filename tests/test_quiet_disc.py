"""A quiet disc: the default scheme keeps a planet-free Keplerian annulus still where the
paper's scheme fills it with particle noise.

The annulus of `studies/quiet_disc.py` (4-6.5 AU, 2.8e-3 Msun, Sigma ~ r^-3/4, H/r = 0.05,
open boundaries far away at 2 and 12 AU, pressure-corrected start, 100 neighbours) at 4,000
particles (h/H ~ 1.5) for 3 orbits of 5.2 AU. Measured, max over the five 0.5 AU bands of
rms v_r / c_s at 3 orbits, seeds 1 / 2 / 3: default (quiet) scheme 0.193 / 0.186 / 0.209, paper
scheme 0.800 / 0.738 / 0.754 (`python studies/quiet_disc.py --setup annulus --n 4000
--orbits 3 --variant '{"scheme": "quiet"}'`). The bound 0.35 is 1.7x the largest quiet value
and half the smallest paper value: the test fails on the paper's scheme (checked below).
"""
import pytest

from sphcore.config import validate
from sphcore.diagnostics import radial_velocity_noise
from sphcore.simulation import Simulation

BANDS = [(4.0 + 0.5 * k, 4.5 + 0.5 * k) for k in range(5)]
BOUND = 0.35


def noise_after(scheme, orbits=3.0, n=4000):
    cfg = validate({"name": "quiet_test", "scheme": scheme,
                    "disc": {"n_particles": n, "r_in": 4.0, "r_out": 6.5, "mass": 2.8e-3, "boundary_in": 2.0,
                             "boundary_out": 12.0, "pressure_corrected": True},
                    "sph": {"n_neighbours": 100},
                    "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9}})
    sim = Simulation.from_config(cfg, log=lambda m: None)
    while sim.t < orbits * sim.params.output.time_unit:
        sim.step()
    g, b = sim.gas, sim.bodies
    return radial_velocity_noise(g.x, g.y, g.vx, g.vy, b.x[0], b.y[0], sim.params.m_star, sim.params.h_over_r, BANDS)


@pytest.mark.slow
def test_default_scheme_keeps_the_annulus_quiet_and_the_paper_scheme_does_not():
    quiet = noise_after("quiet")
    assert quiet.max() < BOUND, quiet
    paper = noise_after("paper")
    assert paper.max() > BOUND, paper   # the test has teeth: today's paper scheme fails it
