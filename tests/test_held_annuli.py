"""The held annuli's rows in an evaluation (`derivs.evaluate`, `physics/buffers.py`).

Why: a held particle's density row is never needed (its Sigma is reset to the held value), and
its gradient row (divergence, velocity gradient, stress) only where a disc particle whose force
is evaluated can reach it. `evaluate` skips the others; late in a migration run (a few hundred
disc particles, ~1,700 held ones) the held rows were most of the cost of a step. Skipping them
must leave every disc particle's derivatives and its Sigma and h as they were, for full
evaluations and for the partial ones of individual steps.

The reference is the same evaluation with every row of the gradient pass evaluated
(`needed_rows_box` and `neighbour_rows` of the gradient rows replaced by all rows, as the code before the change did
in a full evaluation; in a partial one it evaluated the neighbours of every active row,
held or not, a subset of all rows). The held density rows are overwritten by `hold_sigma`
before any use, so skipping them is exact by construction. A disc row sees the same
neighbours, flags and values in the same order either way: the results are bitwise equal.
"""
import numpy as np
import pytest

from sphcore.config import validate
from sphcore.simulation import Simulation
from sphcore import derivs   # noqa: I001  (after the simulation: the package's import order)

FIELDS = ("sigma", "h", "ax", "ay", "dsigma", "xsph_x", "xsph_y")


def _every_gradient_row(monkeypatch):
    """Every row flagged and evaluated in the gradient pass: `needed_rows_box` (its reach-1
    call: the flags' rows) and `neighbour_rows` (the gradient rows) give all rows."""
    real = derivs.needed_rows_box

    def box_rows(active, x, y, h, cstart, cleaf, box, p2, leaf_size, reach, out=None):
        out = real(active, x, y, h, cstart, cleaf, box, p2, leaf_size, reach, out)
        if reach == 1.0:
            out[:] = 1
        return out

    def every_row(rows, x, y, h, cstart, cleaf, flags, leaf_size, out=None):
        out[:] = 1
        return out
    monkeypatch.setattr(derivs, "needed_rows_box", box_rows)
    monkeypatch.setattr(derivs, "neighbour_rows", every_row)


@pytest.fixture(scope="module")
def thinned():
    """A quiet-scheme disc (3-8 AU, 800 particles, held annuli of 2.5 h, individual steps, a
    Jupiter at 3.5 AU that makes the disc particles near it and the inner annulus fast) of
    which only the disc particles in a wedge |phi| < 0.5 are kept, as a planet that has accreted
    most of the disc leaves it (127 disc and 572 held particles): most of the held particles
    have no disc particle near them."""
    user = {"name": "held", "disc": {"n_particles": 800, "r_in": 3.0, "r_out": 8.0, "buffer": 2.5, "seed": 3},
            "sph": {"n_neighbours": 30}, "integrator": {"individual": True, "max_levels": 8},
            "planets": [{"mass": 1.0, "a": 3.5, "phase": 0.0, "orbit": "fixed", "accretion": "none"}],
            "output": {"t_ref_radius": 5.2, "progress_every": 1e9, "checkpoint_every": 1e9}}
    sim = Simulation.from_config(validate(user), log=lambda m: None)
    g, b = sim.gas, sim.bodies
    phi = np.arctan2(g.y - b.y[0], g.x - b.x[0])
    g.compact(((g.buffer == 0) & (np.abs(phi) > 0.5)).astype(np.int64))
    sim.evaluate(g.vx, g.vy, g.sigma)
    sim.integrator.start(sim)
    return sim


def _by_pid(g):
    """The disc particles' fields (FIELDS) in pid order."""
    own = g.buffer == 0
    order = np.argsort(g.pid[own])
    return {k: getattr(g, k)[own][order].copy() for k in FIELDS}


def _assert_same(new, ref):
    for k in FIELDS:
        assert np.array_equal(new[k], ref[k]), (k, np.max(np.abs(new[k] - ref[k])))


def test_state_has_held_particles_without_disc_neighbours(thinned):
    """The set-up: most held particles are beyond the reach of every disc particle, and they
    are evaluated in no pass."""
    g = thinned.gas
    held = g.buffer != 0
    assert held.sum() > 4 * (~held).sum() and (~held).sum() > 100
    d = thinned.evaluate(g.vx, g.vy, g.sigma)
    assert d.rows < 0.5 * g.n   # gradient rows: the disc and the held particles next to it (310 of 699)


def test_full_evaluation_unchanged_on_the_disc(thinned, monkeypatch):
    """Two full evaluations from the same state (the input Sigma sets the first h), the
    particles already in Hilbert order (the reordering keeps it)."""
    g = thinned.gas
    pid, sigma = g.pid.copy(), g.sigma.copy()
    thinned.evaluate(g.vx, g.vy, sigma.copy())
    new = _by_pid(g)
    with monkeypatch.context() as mp:
        _every_gradient_row(mp)
        thinned.evaluate(g.vx, g.vy, sigma.copy())
    assert np.array_equal(g.pid, pid)
    _assert_same(new, _by_pid(g))
    held = g.buffer != 0   # the held rows: no hydrodynamic derivatives
    assert not g.dsigma[held].any() and np.isfinite(g.xsph_x).all()


def test_partial_evaluations_unchanged_on_the_disc(thinned, monkeypatch):
    """Every evaluation of two cycles of individual steps made twice, the reference first, from
    the same state (the fields an evaluation changes are restored in place in between)."""
    sim = thinned
    plain = sim.evaluate
    seen = {"partial": 0, "held_active": 0, "disc_active": 0}

    def both(vx, vy, sigma, active=None):
        if active is None or active.all():
            return plain(vx, vy, sigma, active)
        g = sim.gas
        before = {k: getattr(g, k).copy() for k in FIELDS}
        sig_in, vx_in, vy_in = sigma.copy(), vx.copy(), vy.copy()
        with monkeypatch.context() as mp:
            _every_gradient_row(mp)
            plain(vx, vy, sigma, active)
        own = g.buffer == 0
        ref = {k: getattr(g, k)[own].copy() for k in FIELDS}
        for k in FIELDS:
            getattr(g, k)[:] = before[k]
        sigma[:], vx[:], vy[:] = sig_in, vx_in, vy_in
        d = plain(vx, vy, sigma, active)
        _assert_same({k: getattr(g, k)[own] for k in FIELDS}, ref)
        seen["partial"] += 1
        seen["held_active"] += int(np.count_nonzero(active & ~own))
        seen["disc_active"] += int(np.count_nonzero(active & own))
        return d
    sim.evaluate = both
    try:
        for _ in range(2):
            sim.step()
    finally:
        del sim.evaluate
    assert seen["partial"] >= 3 and seen["held_active"] > 0 and seen["disc_active"] > 0, seen
