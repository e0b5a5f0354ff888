"""Individual (hierarchical power-of-two) timesteps: `integrator.individual` (integrators/hierarchical.py).

Physical facts checked with individual steps, each against global stepping on the same setup:
Kepler orbits of (nearly) pressureless test particles keep energy and angular momentum, the mass
budget closes exactly with accretion and open boundaries, the neighbours of a particle whose step
shrinks are woken in time, the viscous ring follows the analytic solution as closely as with
global steps, and a restart equals an uninterrupted run bit for bit. The default (global)
stepping is unchanged, and with max_levels = 0 the individual scheme reduces to it exactly.
"""
import copy

import numpy as np
import pytest

from sphcore import io, ringtest
from sphcore.config import validate
from sphcore.integrators.timestep import (TICK_BITS, WAKE_LEVELS, choose_dt_max, leaf_rung_floor, neighbour_rung_floor,
                                         particle_timesteps, rungs_for)
from sphcore.simulation import Simulation
from sphcore.sph.neighbours import LEAF

from test_restart import USER, USER_FREE, T, T_FREE, assert_same_run, run_to

QUIET = dict(log=lambda msg: None)


def with_integrator(user, **integrator):
    user = copy.deepcopy(user)
    user.setdefault("integrator", {}).update(integrator)
    return user


def by_pid(sim, key):
    return getattr(sim.gas, key)[np.argsort(sim.gas.pid)]


# ---------------------------------------------------------------------------------- rung helpers
def test_infinite_limits_do_not_stretch_the_cycle():
    # the held annuli set no limit (dt = inf): the cycle still fits the finite limits
    rng = np.random.default_rng(2)
    dt = 10.0 ** rng.uniform(-3, -1, 1000)
    with_held = np.concatenate([dt, np.full(300, np.inf)])
    assert choose_dt_max(with_held, 8) <= dt.max()


def test_rungs_fit_the_limits():
    rng = np.random.default_rng(1)
    dt = 10.0 ** rng.uniform(-3, 0, 1000)
    dt_max = choose_dt_max(dt, 8)
    k = rungs_for(dt, dt_max)
    step = np.ldexp(dt_max, -k)
    # every particle's step is within its limit and more than half of it (unless on rung 0)
    assert np.all(step <= dt)
    assert np.all((step > 0.5 * dt) | (k == 0))
    # at most max_levels rungs are needed at a synchronisation point
    assert k.max() <= 8 and dt_max <= np.ldexp(dt.min(), 8)
    # the chosen dt_max is no worse than the plain choice dt_max = max dt
    assert np.sum(np.ldexp(1.0, k)) / dt_max <= np.sum(np.ldexp(1.0, rungs_for(dt, dt.max()))) / dt.max()


def test_rungs_are_exact_at_powers_of_two_and_at_the_edges():
    """dt_max / 2^k <= dt with the smallest such k, also where dt is a power of two times dt_max
    or one float away (where a rounded dt_max / dt or log2 could move k by one); TICK_BITS for
    dt that is NaN, 0, negative or below dt_max / 2^TICK_BITS, rung 0 for dt >= dt_max."""
    dt_max = 0.37
    p2 = np.ldexp(dt_max, -np.arange(TICK_BITS))
    dt = np.concatenate([p2, np.nextafter(p2, 0.0), np.nextafter(p2, 1.0)])
    k = rungs_for(dt, dt_max)
    assert np.all(np.ldexp(dt_max, -k) <= dt)
    assert np.all((np.ldexp(dt_max, 1 - k) > dt) | (k == 0))
    assert np.array_equal(k[:TICK_BITS], np.arange(TICK_BITS))
    edges = rungs_for(np.array([np.nan, 0.0, -1.0, np.ldexp(dt_max, -TICK_BITS - 1), np.inf, 2.0 * dt_max]), dt_max)
    assert edges.tolist() == [TICK_BITS] * 4 + [0, 0]


def test_neighbour_floor_is_the_fastest_candidate_rung_minus_the_lag():
    # 4 leaves; leaf 0 sees leaves 0 and 1, leaf 1 sees 0-2, leaf 2 sees 1 and 2, leaf 3 was not
    # walked (no candidates: a partial evaluation's far leaf); leaf 3 holds the fastest rung
    n = 4 * LEAF - 5
    rung = np.zeros(n, dtype=np.int64)
    rung[2 * LEAF + 3] = 7
    rung[3 * LEAF + 1] = 9
    cstart = np.array([0, 2, 5, 7, 7])
    cleaf = np.array([0, 1, 0, 1, 2, 1, 2])
    floor = neighbour_rung_floor(rung, cstart, cleaf, LEAF, 2)
    assert np.all(floor[:LEAF] == -2) and np.all(floor[LEAF:3 * LEAF] == 5) and np.all(floor[3 * LEAF:] == -3)
    per_leaf = leaf_rung_floor(rung, cstart, cleaf, LEAF, 2, np.empty(4, dtype=np.int64), np.empty(4, dtype=np.int64))
    assert per_leaf.tolist() == [-2, 5, 5, -3]


def test_limits_of_some_rows_are_the_numpy_expression():
    """particle_timesteps(rows=, held=, factor=): factor * min(Courant, force, viscous) on the rows
    given, inf on the held ones among them, the other rows untouched."""
    rng = np.random.default_rng(4)
    n = 50
    h, cs, vsig = rng.uniform(0.01, 0.1, n), rng.uniform(0.5, 1.0, n), rng.uniform(0.0, 0.3, n)
    ax, ay, div = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)
    ax[7] = ay[7] = 0.0                                  # no force limit
    held = (rng.random(n) < 0.2).astype(np.uint8)
    rows = (rng.random(n) < 0.5).astype(np.uint8)
    acc = np.hypot(ax, ay)
    ratio = np.divide(h, acc, out=np.ones(n), where=acc > 0)
    force = np.where(acc > 0, 0.25 * np.sqrt(ratio), np.inf)
    want = np.minimum(np.minimum(0.3 * h / (cs + h * np.abs(div) + vsig), force), 0.2 * h * h / 1e-4)
    assert np.array_equal(particle_timesteps(h, ax, ay, cs, div, vsig, 0.3, 0.25, 0.2, 1e-4), want)   # every row
    out = np.full(n, -1.0)
    particle_timesteps(h, ax, ay, cs, div, vsig, 0.3, 0.25, 0.2, 1e-4, out, held, rows, 0.5)
    want = 0.5 * np.where(held != 0, np.inf, want)
    assert np.array_equal(out[rows != 0], want[rows != 0]) and np.all(out[rows == 0] == -1.0)
    assert np.isinf(out[(rows != 0) & (held != 0)]).all() and ((rows != 0) & (held != 0)).any()


# ---------------------------------------------------------------------------------- global mode
def test_global_stepping_is_the_default_and_unchanged():
    cfg = validate(USER)
    assert cfg["integrator"]["individual"] is False
    sim = Simulation.from_config(cfg, **QUIET)
    n_initial = sim.gas.n   # the disc's particles and the held annuli's (the default scheme has them)
    for _ in range(5):
        sim.step()
    assert sim.gas.rung is None and "gas_rung" not in sim.to_dataset()
    # one update per particle and step: between 5 x the final and 5 x the initial count
    assert 5 * sim.gas.n <= sim.counters.updates <= 5 * n_initial and sim.counters.evaluations == 5


def test_single_level_equals_global_stepping_bitwise():
    # max_levels = 0: every particle on rung 0, one substep per cycle = the global KDK step
    # (same operations in the same order, with a Hilbert sort at every evaluation as the cycles
    # have it: sph.sort_every 1), so the states agree bit for bit
    g = Simulation.from_config(validate({**USER, "sph": {**USER.get("sph", {}), "sort_every": 1}}), **QUIET)
    s = Simulation.from_config(validate(with_integrator(USER, individual=True, max_levels=0)), **QUIET)
    for _ in range(20):
        g.step()
        s.step()
    assert s.t == g.t and s.counters.updates == g.counters.updates
    for key in ("x", "y", "vx", "vy", "sigma", "h", "ax", "ay"):
        assert np.array_equal(by_pid(g, key), by_pid(s, key)), key


# ---------------------------------------------------------------------------------- Kepler
def kepler_config(individual):
    """Nearly pressureless test particles (H/r = 1e-3, no viscosity) on circular Kepler orbits
    between 1 and 8 AU: the force limit sqrt(h/a) spreads the steps over four rungs."""
    return validate({
        "name": "kepler", "scheme": "paper", "disc": {"n_particles": 800, "r_in": 1.0, "r_out": 8.0, "mass": 1e-6,
                                   "boundary_in": 0.5, "boundary_out": 20.0},
        "eos": {"h_over_r": 0.001}, "viscosity": {"nu": 0.0, "bulk": False, "xsph": False},
        "sph": {"n_neighbours": 30}, "integrator": {"individual": individual},
        "output": {"t_ref_radius": 1.0, "progress_every": 1e9, "checkpoint_every": 1e9}})


def kepler_invariants(sim):
    x, y, vx, vy = (by_pid(sim, k) for k in ("x", "y", "vx", "vy"))
    return 0.5 * (vx * vx + vy * vy) - sim.params.m_star / np.hypot(x, y), x * vy - y * vx


@pytest.fixture(scope="module")
def kepler_runs():
    out = {}
    for individual in (False, True):
        sim = Simulation.from_config(kepler_config(individual), **QUIET)
        e0, l0 = kepler_invariants(sim)
        while sim.t < sim.params.output.time_unit:   # one orbit at 1 AU
            sim.step()
        e1, l1 = kepler_invariants(sim)
        out[individual] = (sim, np.max(np.abs(e1 / e0 - 1)), np.max(np.abs(l1 / l0 - 1)))
    return out


def test_kepler_orbits_keep_energy_and_angular_momentum(kepler_runs):
    sim, d_e, d_l = kepler_runs[True]
    g, d_e_g, d_l_g = kepler_runs[False]
    assert sim.gas.n == g.gas.n == 800   # nobody left the disc
    assert np.bincount(sim.gas.rung).size >= 3       # several rungs in use
    # measured: max |dE/E| 4.6e-5 (global 8.0e-5: its steps are all the smallest one, but the
    # weak pressure forces differ); bound 3e-4, and at most 3x the global error
    assert d_e < 3e-4 and d_e < 3 * d_e_g
    # a leapfrog step in a central field keeps r x v exactly, also a step cut short by a wake-up
    # (its drift is corrected): measured 1.2e-8 (global 9e-9, from the pressure forces); bound 1e-7
    assert d_l < 1e-7
    # fewer particle updates: measured 9374 vs 23200
    assert sim.counters.updates < 0.6 * g.counters.updates


# ---------------------------------------------------------------------------------- wake-up, mass
WAKE_USER = {
    "name": "wake", "scheme": "paper", "disc": {"n_particles": 1500, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 3},
    "planets": [{"mass": 3.0, "a": 5.2, "e": 0.5, "orbit": "fixed", "accretion": "fixed"}],
    "sph": {"n_neighbours": 40}, "integrator": {"individual": True},
    "output": {"progress_every": 1e9, "checkpoint_every": 1e9}}


def run_checking_wakeup(wake_levels):
    """0.3 orbits of a 3 Mjup planet on an eccentric orbit (e = 0.5) through the disc, with the
    integrator's wake-up lag set to wake_levels; after the rung update of every substep, count
    the particles whose step ends later than the next synchronisation point of (fastest
    candidate-neighbour rung - WAKE_LEVELS)."""
    late = [0, 0]

    def checked(sim, tnow):
        g = sim.gas
        cstart, cleaf = sim.derivs.nb[:2]
        floor = np.clip(neighbour_rung_floor(g.rung, cstart, cleaf, LEAF, WAKE_LEVELS), 0, TICK_BITS)
        flen = np.left_shift(np.int64(1), TICK_BITS - floor)
        late[0] += int(np.sum(g.t1 > (tnow // flen + 1) * flen))
        late[1] += g.t1.size

    sim = Simulation.from_config(validate(WAKE_USER), **QUIET)
    sim.integrator.wake_levels = wake_levels
    sim.integrator.start(sim)          # the first rungs with this lag too
    sim.hooks.on_substep.append(checked)
    while sim.t < 0.3 * sim.params.output.time_unit:
        sim.step()
    return sim, late


def test_neighbours_of_a_fast_particle_are_woken_in_time():
    sim, late = run_checking_wakeup(WAKE_LEVELS)
    assert late[1] > 10000 and late[0] == 0
    assert sim.counters.woken > 0             # measured 21 wake-ups in 15 cycles
    # the mass budget closes exactly with accretion and open boundaries at every substep
    # (measured: relative error 0.0; 1 % of the disc accreted)
    accreted = float(sim.bodies.accreted.sum())
    assert accreted > 0.001 * sim.mass_initial
    total = float(sim.gas.m.sum()) + sim.ledger.lost_inner + sim.ledger.lost_outer + accreted
    assert total == pytest.approx(sim.mass_initial, rel=1e-13)


def test_without_wakeup_neighbours_would_be_late():
    # the check above has teeth: with the wake-up off (lag 100), steps end too late
    _, late = run_checking_wakeup(100)
    assert late[0] > 0


# ---------------------------------------------------------------------------------- viscous ring
def test_viscous_ring_as_accurate_as_global_stepping():
    l1 = {}
    for individual in (False, True):
        cfg = ringtest.ring_config("nu", n_particles=4000)
        cfg["integrator"]["individual"] = individual
        sim = Simulation.from_config(validate(cfg), **QUIET)
        while sim.t < 6e5 * sim.params.output.time_unit:
            sim.step()
            sim.recorder.due(sim)
        edges = sim.params.output.r_edges
        rc = 0.5 * (edges[1:] + edges[:-1])
        prof = sim.recorder.profiles
        l1[individual] = [ringtest.l1_error(cfg, rc, s, ringtest.analytic_tau(cfg, t))
                          for t, s in zip(prof["time"], prof["sigma_sph"])]
    assert len(l1[True]) == len(l1[False]) == 3
    # measured L1 vs the analytic profile (4000 particles): global 0.077, 0.045, 0.107;
    # individual 0.078, 0.046, 0.108. Bound: within 0.01 of global at each time, < 0.15
    assert np.all(np.abs(np.subtract(l1[True], l1[False])) < 0.01)
    assert max(l1[True]) < 0.15


# ---------------------------------------------------------------------------------- restarts
def test_restart_is_bitwise_identical_with_individual_steps(tmp_path):
    user = with_integrator(USER, individual=True)
    sim_a, path_a = run_to(user, T, tmp_path / "a")
    _, half = run_to(user, T / 2, tmp_path / "b")
    ds_half = io.read_verified(half)
    assert "gas_rung" in ds_half and 0.5 * T <= ds_half.attrs["t"] / ds_half.attrs["time_unit_code"] < T
    sim_b = Simulation.from_dataset(ds_half, validate(user), **QUIET)
    path_b = sim_b.run(T, str(tmp_path / "b"))
    for key, value in sim_a.gas.arrays():
        assert np.array_equal(value, getattr(sim_b.gas, key)), key
    assert sim_a.counters == sim_b.counters
    assert_same_run(io.read_verified(path_a), io.read_verified(path_b))


def test_restart_free_planet_individual_steps(tmp_path):
    # free bodies step on the substeps (at most their own rung): star and planet integrated
    user = with_integrator(USER_FREE, individual=True)
    _, path_a = run_to(user, T_FREE, tmp_path / "a")
    _, half = run_to(user, T_FREE / 2, tmp_path / "b")
    sim_b = Simulation.from_dataset(io.read_verified(half), validate(user), **QUIET)
    path_b = sim_b.run(T_FREE, str(tmp_path / "b"))
    ds_a = io.read_verified(path_a)
    assert ds_a["body_accreted"].values[1] > 0.0
    assert_same_run(ds_a, io.read_verified(path_b))


def test_max_levels_is_checked():
    from sphcore.config import ConfigError
    with pytest.raises(ConfigError, match="integrator.max_levels"):
        validate(with_integrator(USER, individual=True, max_levels=31))
