"""The disc's edge conditions (`disc.inner_edge`, `outer_edge`; `physics/buffers.py`).

Facts checked, each at the smallest disc that shows it:
- a zero-torque edge (zero_torque, outflow) passes no viscous stress: no viscous flux reaches
  its held particles, while held annuli take the continued disc's viscous couple;
- a follow / outflow annulus takes the scale of the disc's edge annulus: thinning that annulus to
  a fraction f of its particles scales the held particles' mass and Sigma by f;
- an outflow edge removes a particle where it crosses the edge, a held edge at the far side of
  its annulus;
- the damping zones with `damping_target: mean` relax the velocities to their azimuthal mean
  (the mean flow passes), with `initial` to v_r = 0;
- a run with outflow edges restarts bitwise, its annuli's scale included;
- restart files written before the edge conditions existed continue with held annuli;
- bad combinations are refused naming the field.
"""
import copy
import math

import numpy as np
import pytest
import yaml

from sphcore import io
from sphcore.config import ConfigError, validate
from sphcore.derivs import evaluate
from sphcore.params import Damping
from sphcore.physics import buffers, damping
from sphcore.simulation import Simulation
from sphcore.state import Bodies, Gas
from sphcore.workspace import Workspace

QUIET = dict(log=lambda msg: None)

# a planet-free MFM disc, 2-6 AU, with held annuli of 2.5 h at both edges and no damping zones
DISC = {"scheme": "mfm", "name": "edges", "planets": [],
        "disc": {"n_particles": 1500, "r_in": 2.0, "r_out": 6.0, "mass": 0.01, "seed": 2,
                 "damping_in": 0.0, "damping_out": 0.0, "equilibrium_start": "none", "pressure_corrected": True},
        "viscosity": {"nu": 1.0e16},
        "sph": {"n_neighbours": 40},
        "output": {"t_ref_radius": 4.0, "checkpoint_every": 0.5, "record_every": 0.1, "profile_every": 0.5,
                   "profile_bins": 10, "map_pixels": 8, "progress_every": 1.0e9}}


def disc(edge, **changes):
    user = copy.deepcopy(DISC)
    user["disc"].update(inner_edge=edge, outer_edge=edge)
    for key, value in changes.items():
        user[key] = {**user.get(key, {}), **value}
    return validate(user)


def viscous_forces(edge):
    """m a of the viscous fluxes alone on every particle (the held ones' rows too), and the
    mask of the disc's own particles and the run: the evaluation with nu minus the one without
    (the pressure fluxes do not depend on nu), at the same state."""
    sim = Simulation.from_config(disc(edge), **QUIET)
    inviscid = Simulation.from_config(disc(edge, viscosity={"nu": 0.0}), **QUIET)
    forces = []
    for s in (sim, inviscid):
        g = Gas(**{name: a.copy() for name, a in sim.gas.arrays()})
        b = Bodies(**{name: getattr(sim.bodies, name).copy() for name in Bodies.FIELDS})
        evaluate(s.params, g, b, g.vx, g.vy, g.sigma, Workspace(), sort=False, held_forces=True)
        forces.append(np.stack([g.m * g.ax, g.m * g.ay]))
    return forces[0] - forces[1], sim.gas.buffer == 0, sim


def couple(sim, r):
    """The viscous couple 3 pi nu Sigma_0(r) r^2 Omega(r) of the initial power-law disc at r:
    the torque its inner part exerts on its outer part through the circle r (Keplerian shear)."""
    e = sim.params.edges
    return 3 * math.pi * sim.params.nu * e.sigma0 * r ** -e.slope * r * r * math.sqrt(sim.params.m_star / r ** 3)


@pytest.mark.parametrize("edge", ["zero_torque", "outflow"])
def test_zero_torque_edge_passes_no_viscous_stress(edge):
    """No viscous flux reaches a held particle of a zero-torque edge, from the disc or from its
    own annulus: its viscous force is 0 to the round-off of the pressure sums it is the
    difference of (fastmath: the two compiled variants may round differently; measured 1e-10 of
    the disc particles' viscous forces), while the disc's own particles feel theirs."""
    f_visc, own, _ = viscous_forces(edge)
    scale = np.abs(f_visc[:, own]).max()
    assert scale > 0.0
    assert np.abs(f_visc[:, ~own]).max() < 1e-7 * scale


@pytest.mark.parametrize("weight", [0.0, 1.0])
def test_edge_faces_are_central_across_a_zero_torque_edge(weight):
    """mfm.edge_faces central projects exactly the faces of the pairs with w_i w_j = 0: with every
    weight 0 the forces are those of mfm.faces central without viscous flux, with every weight 1
    those of the effective faces with it (to round-off: the compiled variants may contract the
    arithmetic differently under fastmath; measured 8e-16 of the largest force)."""
    sim = Simulation.from_config(disc("outflow"), **QUIET)
    g, d = sim.gas, sim.derivs
    from sphcore.mfm.hydro import MfmParams
    from sphcore.mfm.passes import mfm_force, mfm_gradient
    from sphcore.mfm.hydro import stress as mfm_stress
    n = g.n
    grads = mfm_gradient(g.x, g.y, g.vx, g.vy, g.sigma, g.h, d.nb.runs, 1.0)
    tau = mfm_stress(grads[2], sim.params.nu, g.sigma, np.zeros((n, 3)))
    args = (g.x, g.y, g.vx, g.vy, g.m, g.sigma, g.h, d.cs, grads[1], grads[2], grads[3], tau, d.nb.runs, 0.5)
    w = np.full(n, weight)
    got = mfm_force(*args, True, stress_w=w, edge_central=True)
    want = mfm_force(*args, weight == 1.0, central=None if weight == 1.0 else True)
    for a, b in zip(got[:3], want[:3]):
        assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max()


def test_held_edge_passes_the_disc_couple():
    """The check above can fail: held annuli pass the viscous couple of the continued disc. The
    faster inner annulus spins the disc's edge up (the disc's torque on it is minus the couple
    at r_in), the disc's outer edge spins the outer annulus up (plus the couple at r_out),
    within 5 % at 1,500 particles (measured -1.1 % and -0.2 %)."""
    f_visc, own, sim = viscous_forces("held")
    g = sim.gas
    torque = g.x * f_visc[1] - g.y * f_visc[0]
    t_in = torque[g.buffer == buffers.INNER].sum()
    t_out = torque[g.buffer == buffers.OUTER].sum()
    e = sim.params.edges
    assert -t_in / couple(sim, e.r_in) == pytest.approx(1.0, abs=0.05)
    assert t_out / couple(sim, e.r_out) == pytest.approx(1.0, abs=0.05)


def test_follow_takes_the_scale_of_the_edge_annulus():
    """Every other disc particle of the inner edge window removed (mass f = 1/2 of it left, by the
    ramp weights): the inner annulus's particles get mass and Sigma at the scale s_in = M_w /
    M_w(0), which is 1/2 to the window's discreteness, and the outer annulus stays at 1."""
    sim = Simulation.from_config(disc("outflow"), **QUIET)
    g, e = sim.gas, sim.params.edges
    r = np.hypot(g.x, g.y)
    in_window = (g.buffer == 0) & (r < e.r_in + e.window_in)
    drop = np.flatnonzero(in_window)[::2]
    code = np.zeros(g.n, dtype=np.int64)
    code[drop] = 1
    weights = np.clip(1 - (r - e.r_in) / e.window_in, 0, 1) * in_window
    kept = 1.0 - weights[drop].sum() / weights.sum()
    g.compact(code)
    s_in, s_out = buffers.follow(g, sim.bodies, e, sim.edge_reference)
    assert s_in == pytest.approx(kept, rel=1e-12) and abs(kept - 0.5) < 0.05
    assert s_out == pytest.approx(1.0, rel=1e-12)
    inner = g.buffer == buffers.INNER
    np.testing.assert_allclose(g.m[inner], s_in * e.law.mass(g.b_r[inner]), rtol=1e-14)
    np.testing.assert_allclose(g.b_sigma[inner], s_in * e.sigma0 * g.b_r[inner] ** -e.slope, rtol=1e-14)


@pytest.mark.parametrize("edge, removed", [("outflow", True), ("zero_torque", True), ("held", False),
                                            ("follow", False)])
def test_where_a_particle_leaves(edge, removed):
    """A disc particle moved just inside r_in: an outflow or zero-torque edge removes it at once
    and books it as lost through the inner boundary; held and follow annuli keep it until it
    leaves their far side."""
    sim = Simulation.from_config(disc(edge), **QUIET)
    g = sim.gas
    i = int(np.flatnonzero(g.buffer == 0)[0])
    r = math.hypot(g.x[i], g.y[i])
    g.x[i] *= 0.999 * 2.0 / r
    g.y[i] *= 0.999 * 2.0 / r
    pid, m = g.pid[i], g.m[i]
    n = g.n
    sim.remove_particles()
    assert (pid not in sim.gas.pid) == removed
    assert sim.gas.n == n - removed
    assert sim.ledger.lost_inner == (m if removed else 0.0)


R = 1.0625


def zone_state(vr_mean):
    """Particles on a ring at R = 1.0625 AU (inside an inner zone 1.0-1.2 AU, at the centre of a
    bin of the mean: h/4 = 0.025 AU wide from 1 AU), v_phi Keplerian, v_r = vr_mean + a wave
    cos(3 phi)."""
    phi = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
    r = np.full_like(phi, R)
    vr = vr_mean + 0.01 * np.cos(3 * phi)
    vp = np.sqrt(1.0 / r)
    x, y = r * np.cos(phi), r * np.sin(phi)
    g = Gas(x=x, y=y, vx=vr * np.cos(phi) - vp * np.sin(phi), vy=vr * np.sin(phi) + vp * np.cos(phi),
            m=np.full_like(phi, 1e-8), h=np.full_like(phi, 0.1), sigma=np.ones_like(phi))
    return g, Bodies.zeros(1)


@pytest.mark.parametrize("target", ["mean", "initial"])
def test_damping_target(target):
    """Over one damping time at full ramp the wave decays by e (both targets); the mean inflow
    stays with `mean` and decays with it with `initial`."""
    vr_mean = -1e-3
    g, b = zone_state(vr_mean)
    zones = Damping(r_in=1.0, w_in=0.2, r_out=10.0, w_out=1.0, time=0.1, mean=target == "mean")
    tau = 0.1 * 2 * np.pi * R ** 1.5
    ramp = ((1.2 - R) / 0.2) ** 2
    table = (np.array([1.0, 10.0]), np.sqrt(1.0 / np.array([1.0, 10.0])))   # the start's v_phi (Kepler)
    damping.apply(g, b, 1.0, zones, table, tau / ramp)
    phi = np.arctan2(g.y, g.x)
    vr = g.vx * np.cos(phi) + g.vy * np.sin(phi)
    kept = vr_mean if target == "mean" else vr_mean / math.e
    assert vr.mean() == pytest.approx(kept, rel=1e-9)
    assert np.abs(vr - vr.mean()).max() == pytest.approx(0.01 / math.e, rel=1e-9)


@pytest.fixture(scope="module")
def outflow_run(tmp_path_factory):
    """An outflow-edge disc run to 1 orbit (at 4 AU) in one go: (sim, last restart file)."""
    sim = Simulation.from_config(disc("outflow", integrator={"individual": True}), **QUIET)
    path = sim.run(1.0, str(tmp_path_factory.mktemp("outflow")))
    return sim, path


def test_outflow_run_restarts_bitwise(outflow_run, tmp_path):
    sim_a, path_a = outflow_run
    cfg = disc("outflow", integrator={"individual": True})
    half = Simulation.from_config(cfg, **QUIET).run(0.5, str(tmp_path))
    sim_b = Simulation.from_dataset(io.read_verified(half), cfg, **QUIET)
    sim_b.run(1.0, str(tmp_path))
    ds = io.read_verified(path_a)
    # the annuli followed the disc: their masses are no longer the particle mass
    held = ds["gas_buffer"].values != 0
    assert not np.allclose(ds["gas_m"].values[held], sim_a.params.edges.law.m_out, rtol=1e-6)
    assert "edge_reference_in" in ds.attrs
    for key, value in sim_a.gas.arrays():
        assert np.array_equal(value, getattr(sim_b.gas, key)), key
    assert sim_a.edge_reference == sim_b.edge_reference


def test_restart_file_from_before_the_edge_conditions_keeps_held_annuli(outflow_run):
    """A stored configuration without disc.inner_edge (files written before the edge conditions)
    is read as held annuli at both edges, with damping zones relaxing to the start."""
    ds = io.read_verified(outflow_run[1])
    stored = yaml.safe_load(ds.attrs["config"])
    for key in ("inner_edge", "outer_edge", "damping_target"):
        del stored["disc"][key]
    cfg = io.config_from_attr(yaml.safe_dump(stored))
    assert (cfg["disc"]["inner_edge"], cfg["disc"]["outer_edge"], cfg["disc"]["damping_target"]) == \
        ("held", "held", "initial")


@pytest.mark.parametrize("change, field", [
    ({"disc": {"buffer": 0.0}}, "disc.inner_edge"),
    ({"scheme": "quiet"}, "disc.inner_edge"),
    ({"disc": {"damping_in": 0.2, "damping_target": "initial"}}, "disc.inner_edge"),
    ({"disc": {"outer_edge": "sideways"}}, "disc.outer_edge"),
])
def test_bad_edge_settings_are_refused(change, field):
    user = copy.deepcopy(DISC)
    user["disc"].update(inner_edge="outflow", outer_edge="outflow")
    for key, value in change.items():
        user[key] = {**user[key], **value} if isinstance(value, dict) else value
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        validate(user)


def test_an_accretion_zone_takes_no_held_particle():
    """A fixed accreting planet whose accretion zone reaches into the outer held annulus takes the
    disc's particles there and none of the annulus's, and every hook on removal is called."""
    user = copy.deepcopy(DISC)
    user["disc"].update(inner_edge="outflow", outer_edge="outflow")
    user["planets"] = [{"mass": 5.0, "a": 5.9, "orbit": "fixed", "accretion": "fixed", "accretion_radius": 1.0}]
    sim = Simulation.from_config(validate(user), **QUIET)
    held = sim.gas.pid[sim.gas.buffer != 0].copy()
    calls = []
    sim.hooks.on_removal.append(lambda s, code: calls.append("a"))
    sim.hooks.on_removal.append(lambda s, code: calls.append("b"))
    b, g = sim.bodies, sim.gas
    in_zone = np.hypot(g.x - b.x[1], g.y - b.y[1]) < sim.roche_radii()[1]
    assert (in_zone & (g.buffer != 0)).any() and (in_zone & (g.buffer == 0)).any()
    sim.remove_particles()
    assert sim.bodies.accreted[1] > 0.0
    assert np.array_equal(np.sort(sim.gas.pid[sim.gas.buffer != 0]), np.sort(held))
    assert calls == ["a", "b"]
