"""The conveyor edge (disc.inner_edge / outer_edge: conveyor; physics/buffers.py, `convey`,
`join`): a held annulus that moves with the disc's mean radial flow at the edge, which the gas
crossing the edge joins, dropped at the annulus's far side."""
import numpy as np
import pytest

from sphcore.physics import buffers
from test_restart import assert_resumes_bitwise


def _config(edge="conveyor", individual=True, **output):
    from sphcore.config import validate
    return validate({"name": "conveyor", "scheme": "mfm",
                     "disc": {"n_particles": 2500, "r_in": 1.0, "r_out": 4.0, "damping_in": 0.5, "damping_out": 0.5,
                              "inner_edge": edge, "outer_edge": edge},
                     "viscosity": {"nu": 3e16}, "planets": [], "sph": {"n_neighbours": 40},
                     "integrator": {"individual": individual},
                     "output": {"t_ref_radius": 2.0, "progress_every": 1e9, **output}})


def test_a_conveyor_run_keeps_its_budget_moves_its_annuli_and_restarts_exactly():
    """An MFM disc of 2,500 particles on 1-4 AU at 30 times the paper's nu (so that the edges'
    flow is fast enough to show in 80 steps: measured, by 2 orbits of 2 AU the inner annulus
    moves in at 0.006 AU per code time unit, clear of its 3-sigma gate, and 155 of its 278
    particles are gas that joined it): the held annuli move out of the disc only (b_vr <= 0
    inside, >= 0 outside), gas that
    crossed an edge is held (ids that were disc particles at the start are in the annuli), the
    annuli's particles past their far sides are gone, the disc's mass + what left through its
    edges is the initial mass to round-off, and a resumed run equals the uninterrupted one bit
    for bit (b_vr is in the restart file)."""
    from sphcore.simulation import Simulation
    a = Simulation.from_config(_config(), log=lambda m: None)
    held0 = set(a.gas.pid[a.gas.buffer != 0].tolist())
    edges = a.params.edges
    while a.t < 2.0 * a.params.output.time_unit:
        a.step()
    g = a.gas
    inner, outer = g.buffer == buffers.INNER, g.buffer == buffers.OUTER
    assert np.all(g.b_vr[inner] <= 0.0) and np.all(g.b_vr[outer] >= 0.0)
    assert a.edge_drift[0] < 0.0 and a.edge_drift[1] >= 0.0
    joined = [p for p in g.pid[g.buffer != 0].tolist() if p not in held0]
    assert len(joined) > 0.05 * np.count_nonzero(inner)
    assert np.all(g.b_r[inner] >= edges.far_in - 1e-12) and np.all(g.b_r[outer] <= edges.far_out + 1e-12)
    lost = a.ledger.lost_inner + a.ledger.lost_outer
    assert a.ledger.lost_inner > 0.0
    assert g.disc_mass() + lost == pytest.approx(a.mass_initial, rel=1e-13)
    assert_resumes_bitwise(a)


def test_a_still_annulus_is_where_its_orbit_is():
    """A held particle with b_vr = 0 sits on its circle at r = b_r with v = r Omega e_phi, and one
    with b_vr = v has the same position and v e_r added (`hold`)."""
    from sphcore.simulation import Simulation
    a = Simulation.from_config(_config(), log=lambda m: None)
    g, b = a.gas, a.bodies
    rows = np.flatnonzero(g.buffer == buffers.INNER)[:5]
    g.b_vr[rows[:2]] = -0.01
    buffers.hold(g, b, a.t)
    dx, dy = g.x[rows] - b.x[0], g.y[rows] - b.y[0]
    r = np.hypot(dx, dy)
    v_r = ((g.vx[rows] - b.vx[0]) * dx + (g.vy[rows] - b.vy[0]) * dy) / r
    v_phi = (dx * (g.vy[rows] - b.vy[0]) - dy * (g.vx[rows] - b.vx[0])) / r
    assert r == pytest.approx(g.b_r[rows], rel=1e-13)
    assert v_r == pytest.approx(g.b_vr[rows], abs=1e-13)
    assert v_phi == pytest.approx(g.b_r[rows] * g.b_omega[rows], rel=1e-13)


def test_conveyor_fields_are_checked():
    from sphcore.config import ConfigError, validate
    with pytest.raises(ConfigError, match="disc.inner_edge"):
        validate({"disc": {"inner_edge": "conveyor"}, "output": {"t_ref_radius": 5.2}})   # no held annuli
    with pytest.raises(ConfigError, match="disc.inner_edge.*lz_budget"):
        _config(individual=False, lz_budget=True)
