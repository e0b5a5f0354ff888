"""The state the step loop carries between steps. The global step's reusable arrays
(sphcore/workspace.py): the step with the workspace gives bitwise the results of the allocating
code path, and allocates nothing after its first step. The last evaluation's per-particle
values stay aligned with the particles when particles are removed."""
import numpy as np
import pytest

from sphcore.config import validate
from sphcore.integrators.common import particle_limits
from sphcore.physics.eos import isothermal
from sphcore.simulation import Simulation
from sphcore.sph.neighbours import hilbert_order, radix_argsort
from sphcore.workspace import NullWorkspace, Workspace

from test_restart import assert_same_state

QUIET = dict(log=lambda msg: None)


def _user(n=800, individual=False, **sph):
    # a fixed Jupiter at 5.2 AU in a 2-9 AU disc: particles are accreted and leave through the
    # open boundaries from the first steps on (without held annuli beyond them, which keep the
    # edges from expanding: the removal path is what these tests exercise)
    return {"name": "ws", "disc": {"n_particles": n, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 3,
                                   "buffer": 0.0},
            "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
            "sph": {"n_neighbours": 40, **sph}, "output": {"progress_every": 1.0e9},
            "integrator": {"individual": individual, "max_levels": 6}}


@pytest.mark.parametrize("individual, density, steps", [(False, "summation", 20), (False, "continuity", 20),
                                                      (True, "summation", 4), (True, "continuity", 4)])
def test_workspace_step_equals_allocating_step(individual, density, steps):
    """20 global steps (4 cycles of individual steps) with the workspace and with the null
    workspace (every array allocated afresh): the same particles, bitwise, and the same bodies,
    times and lost mass. Particles are removed along the way (compaction in place)."""
    runs = []
    for with_ws in (True, False):
        sim = Simulation.from_config(validate(_user(individual=individual, density=density)), **QUIET)
        if not with_ws:
            sim.ws = NullWorkspace()
        for _ in range(steps):
            sim.step()
        runs.append(sim)
    a, b = runs
    assert a.gas.n < 800   # the removal path ran
    assert a.t == b.t and a.dt_next == b.dt_next
    assert a.ledger == b.ledger
    assert_same_state(a, b)


@pytest.mark.parametrize("individual, steps", [(False, 15), (True, 4)])
def test_no_buffer_allocated_after_the_first_steps(individual, steps):
    """The workspace allocates its buffers in the first evaluations and steps (or cycles), up to
    the first Hilbert sort with every field set (global steps sort at every sph.sort_every-th
    evaluation); later steps reuse them (the particle count only falls)."""
    cfg = validate(_user(n=2000, individual=individual))
    sim = Simulation.from_config(cfg, **QUIET)
    for _ in range(2 if individual else 1 + cfg["sph"]["sort_every"]):
        sim.step()
    after_first = sim.ws.allocations
    n0 = sim.gas.n
    for _ in range(steps):
        sim.step()
    assert sim.gas.n < n0
    assert sim.ws.allocations == after_first


def test_workspace_buffers_grow_with_headroom_and_double_buffer():
    ws = Workspace()
    a = ws.array("u", 100)
    assert a.shape == (100,) and ws.allocations == 1
    assert ws.array("u", 80).base is a.base and ws.allocations == 1   # a smaller view, no allocation
    ws.array("u", 120)
    assert ws.allocations == 2 and ws.capacity("u") == 150            # 25 % headroom when grown
    x = np.arange(10.0)
    s1 = ws.spare("x", x)
    s2 = ws.spare("x", s1)
    assert not np.may_share_memory(s1, s2) and not np.may_share_memory(s1, x)
    assert np.may_share_memory(ws.spare("x", s2), s1)


def test_radix_argsort_is_the_stable_argsort():
    """With ties (a third of the keys repeated) and the full 32-bit key range."""
    rng = np.random.default_rng(11)
    for n in (0, 1, 17, 5000):
        keys = rng.integers(0, 2 ** 32, n)
        keys[: n // 3] = keys[n // 3: 2 * (n // 3)]
        scratch = [np.empty(n, dtype=np.int64) for _ in range(3)]
        order = radix_argsort(keys.copy(), *scratch, np.empty(2048, dtype=np.int64))
        assert np.array_equal(order, np.argsort(keys, kind="stable"))
    x, y = rng.random(3000), rng.random(3000)
    assert np.array_equal(hilbert_order(x, y, Workspace()), hilbert_order(x, y))


def test_removal_keeps_evaluation_values_aligned():
    """The next timestep uses c_s, div and v_sig of the last evaluation with p[h, ax, ay]; after
    particles are removed (here three inside the inner boundary, one near the start of the
    arrays) they must still belong to the same particles. c_s depends on the position only,
    so it is checked exactly against a recomputation for the particles that are left."""
    sim = Simulation.from_config(validate(_user(n=600)), **QUIET)
    sim.step()
    g, b, d = sim.gas, sim.bodies, sim.derivs
    n = g.n
    gone = [3, n // 2, n - 1]
    for i in gone:
        g.x[i], g.y[i] = 0.5 * sim.params.r_in, 0.0
    div_before = np.delete(d.div, gone)
    sim.remove_particles()
    g = sim.gas
    assert g.n == n - 3
    cs_now, _ = isothermal(g.x, g.y, b.x[0], b.y[0], sim.params.cs2_coeff, g.sigma)
    assert np.array_equal(d.cs, cs_now)
    assert np.array_equal(d.div, div_before)
    assert d.vsig.shape == d.n_nb.shape == (n - 3,)
    assert np.all(np.isfinite(particle_limits(sim)))
