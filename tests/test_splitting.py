"""Particle splitting (disc.split_h_over_H, sphcore/physics/splitting.py): what a split keeps
exactly, which particles it takes, and a run that splits: its mass budget and its restart."""
import math

import numpy as np
import pytest

from sphcore.physics import splitting
from sphcore.state import Gas
from test_restart import assert_resumes_bitwise


def _ring_gas(n=4000, seed=3):
    """A Keplerian annulus 1-3 AU around a star at (0.3, -0.2) with 5 % velocity noise, h and
    Sigma of a power law, and held particles (buffer != 0) beyond r = 2.8."""
    rng = np.random.default_rng(seed)
    x0, y0 = 0.3, -0.2
    r = rng.uniform(1.0, 3.0, n)
    phi = rng.uniform(0.0, 2 * math.pi, n)
    vk = r ** -0.5 * (1.0 + 0.05 * rng.standard_normal(n))
    vr = 0.05 * r ** -0.5 * rng.standard_normal(n)
    x, y = x0 + r * np.cos(phi), y0 + r * np.sin(phi)
    vx = vr * np.cos(phi) - vk * np.sin(phi)
    vy = vr * np.sin(phi) + vk * np.cos(phi)
    m = 1e-6 * rng.uniform(0.5, 1.5, n)
    sigma = 1e-4 * r ** -0.75
    h = 0.07 * r ** 0.4 * rng.uniform(0.8, 1.2, n)
    zeros = np.zeros(n)
    gas = Gas(x=x, y=y, vx=vx, vy=vy, m=m, sigma=sigma, h=h, ax=zeros.copy(), ay=zeros.copy(), dsigma=zeros.copy(),
              xsph_x=zeros.copy(), xsph_y=zeros.copy(), pid=np.arange(n), buffer=(r > 2.8).astype(np.uint8))
    return gas, x0, y0


def test_split_keeps_mass_angular_momentum_energy_and_radius():
    """Each marked particle becomes two halves at its radius and speed, s = sqrt(m / (2 Sigma))
    apart along its orbit: the total mass, the angular momentum about the star and the kinetic
    energy to round-off (measured 1e-16 relative), every half's r, v_r and v_phi its parent's; the
    linear momentum changes by (cos delta - 1) m v (second order, delta = s / 2r). Only disc
    particles with h/H above the cap and halves no lighter than m_min split; new ids are unique."""
    gas, x0, y0 = _ring_gas()
    n = gas.n
    par = splitting.Split(h_over_H=1.0, m_min=0.3e-6, h_over_r=0.05)
    r = np.hypot(gas.x - x0, gas.y - y0)
    expect = (gas.buffer == 0) & (gas.h > par.h_over_H * par.h_over_r * r) & (0.5 * gas.m >= par.m_min)
    assert 0.2 * n < expect.sum() < 0.8 * n and (expect & (gas.m < 0.6e-6)).sum() == 0
    before = {k: v.copy() for k, v in gas.arrays()}

    def totals(g):
        dx, dy = g.x - x0, g.y - y0
        return (g.m.sum(), np.sum(g.m * (dx * g.vy - dy * g.vx)), np.sum(0.5 * g.m * (g.vx ** 2 + g.vy ** 2)),
                np.sum(g.m * g.vx), np.sum(g.m * g.vy))

    m0, lz0, ek0, px0, py0 = totals(gas)
    k, next_pid = splitting.split(gas, x0, y0, par, n)
    assert k == expect.sum() and gas.n == n + k and next_pid == n + k
    m1, lz1, ek1, px1, py1 = totals(gas)
    assert m1 == pytest.approx(m0, rel=1e-14)
    assert lz1 == pytest.approx(lz0, rel=1e-14)
    assert ek1 == pytest.approx(ek0, rel=1e-14)
    assert np.unique(gas.pid).size == gas.n
    parents = np.flatnonzero(expect)
    kept = np.flatnonzero(~expect)
    for name, value in before.items():   # the particles not split are untouched
        assert np.array_equal(getattr(gas, name)[kept], value[kept]), name
    for rows in (parents, np.arange(n, n + k)):   # each half: the parent's radius, v_r, v_phi and half its mass
        dx, dy = gas.x[rows] - x0, gas.y[rows] - y0
        rr = np.hypot(dx, dy)
        dx0, dy0 = before["x"][parents] - x0, before["y"][parents] - y0
        r0 = np.hypot(dx0, dy0)
        assert np.max(np.abs(rr - r0) / r0) < 1e-14
        vr = (dx * gas.vx[rows] + dy * gas.vy[rows]) / rr
        vr0 = (dx0 * before["vx"][parents] + dy0 * before["vy"][parents]) / r0
        vphi = (dx * gas.vy[rows] - dy * gas.vx[rows]) / rr
        vphi0 = (dx0 * before["vy"][parents] - dy0 * before["vx"][parents]) / r0
        assert np.max(np.abs(vr - vr0)) < 1e-14 and np.max(np.abs(vphi - vphi0)) < 1e-14
        assert np.array_equal(gas.m[rows], 0.5 * before["m"][parents])
    s = np.sqrt(0.5 * before["m"][parents] / before["sigma"][parents])
    apart = np.hypot(gas.x[parents] - gas.x[n:], gas.y[parents] - gas.y[n:])
    assert np.max(np.abs(apart / s - 1.0)) < 1e-3   # the chord 2 r sin(s / 2r) of the arc s
    delta = s / (2.0 * np.hypot(before["x"][parents] - x0, before["y"][parents] - y0))
    dpx = np.sum(before["m"][parents] * before["vx"][parents] * (np.cos(delta) - 1.0))
    assert px1 - px0 == pytest.approx(dpx, rel=1e-6, abs=1e-20)
    # a second pass splits the halves that are still above the cap and heavy enough, no others
    gas2 = Gas(**{k2: v.copy() for k2, v in gas.arrays()})
    k2, _ = splitting.split(gas2, x0, y0, par, next_pid)
    r2 = np.hypot(gas.x - x0, gas.y - y0)
    again = (gas.buffer == 0) & (gas.h > 0.05 * r2) & (0.5 * gas.m >= par.m_min)
    assert k2 == np.count_nonzero(again) and 0 < k2 < k


def _split_config(individual):
    from sphcore.config import validate
    return validate({"name": "split", "scheme": "mfm",
                     "disc": {"n_particles": 2500, "r_in": 1.0, "r_out": 4.0, "damping_in": 0.5, "damping_out": 0.5,
                              "split_h_over_H": 2.0, "split_mass_min": 0.5},
                     "planets": [], "sph": {"n_neighbours": 40}, "integrator": {"individual": individual},
                     "output": {"t_ref_radius": 2.0, "progress_every": 1e9}})


@pytest.mark.parametrize("individual", [False, True])
def test_a_splitting_run_closes_its_budget_and_restarts_exactly(individual):
    """An MFM disc of 2,500 equal-mass particles on 1-4 AU at 40 neighbours (h/H 1.5-3.3), with
    the cap h/H = 2 and halves of at least half the initial mass, splits its inner part once in
    its first step (measured: 1,067 splits, then none in 7 more steps, with both integrators):
    the disc's mass + what left through its edges stays the initial mass to round-off, nothing is
    lighter than m_min, the ids stay unique, and a run resumed from its restart dataset (the
    split particles, the next id) equals the uninterrupted one bit for bit."""
    from sphcore.simulation import Simulation
    cfg = _split_config(individual)
    a = Simulation.from_config(cfg, log=lambda m: None)
    n0 = a.gas.n
    for _ in range(3):
        a.step()
    assert a.counters.split > 0.2 * n0
    b = assert_resumes_bitwise(a)
    assert a.next_pid == b.next_pid
    g = a.gas
    lost = a.ledger.lost_inner + a.ledger.lost_outer
    assert g.disc_mass() + lost == pytest.approx(a.mass_initial, rel=1e-13)
    assert np.min(g.own("m")[0]) >= 0.25 * 0.01 / 2500 * (1 - 1e-12)
    assert np.unique(g.pid).size == g.n and a.next_pid == n0 + a.counters.split


def test_split_fields_are_checked():
    from sphcore.config import ConfigError, validate
    with pytest.raises(ConfigError, match="disc.split_mass_min"):
        validate({"disc": {"split_h_over_H": 1.0, "split_mass_min": 0.0}, "output": {"t_ref_radius": 5.2}})
    with pytest.raises(ConfigError, match="disc.split_h_over_H"):
        validate({"disc": {"split_h_over_H": -1.0}, "output": {"t_ref_radius": 5.2}})
