"""The float32 MFM pair passes (`mfm.pair_precision: float32`, `sphcore/mfm/single.py`) against
the float64 ones.

Why: the float32 passes must give the float64 sums to float32's precision, with the velocity
jump and HLLC in their Galilean-invariant form (a disc's |v| ~ 20 c_s would otherwise cancel in
float32), and keep each pair's flux antisymmetric, so that linear momentum is conserved to the
round-off of the float32 run sums; a run must follow the float64 run to that precision.
"""
import json

import numpy as np
import pytest

from sphcore.config import ConfigError, validate
from sphcore.mfm.hydro import stress
from sphcore.mfm.passes import mfm_force, mfm_gradient
from sphcore.mfm.riemann import hllc_star
from sphcore.mfm.single import hllc_jump, mfm_force32, mfm_gradient32, operands
from sphcore.params import RunParams
from sphcore.simulation import Simulation
from sphcore.sph import leafpass, passes, single
from sphcore.workspace import Workspace

from test_leafpass import _particles   # a Keplerian disc of 3000 particles with h varying 2x, |v| ~ 20 c_s

NU = 1e-5


def test_switch_default_float32():
    """`mfm.pair_precision` is float32 unless chosen (RunParams.mfm.single), float64 selects the
    double-precision passes, anything else is refused naming the field."""
    ref = {"scheme": "mfm", "output": {"t_ref_radius": 5.2}}
    assert validate(ref)["mfm"]["pair_precision"] == "float32"
    assert RunParams.from_config(validate(ref)).mfm.single
    assert not RunParams.from_config(validate({**ref, "mfm": {"pair_precision": "float64"}})).mfm.single
    with pytest.raises(ConfigError, match="mfm.pair_precision"):
        validate({**ref, "mfm": {"pair_precision": "float16"}})


def _passes(x, y, vx, vy, m, h, f32, **options):
    """The gradient and force passes (shear stress on) in float64, or with f32 on the float32
    copies of `sph.single`."""
    n = x.size
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sigma = passes.leaf_density(x, y, m, h, nb.runs)
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    if f32:
        ws = Workspace()
        px, py, lo = single.positions(ws, x, y)
        pvx, pvy, psig, ph = (single.single(ws, k, a) for k, a in (("vx", vx), ("vy", vy), ("s", sigma), ("h", h)))
        omega, binv, grad, alpha, div, n_nb = mfm_gradient32(px, py, lo, pvx, pvy, psig, ph, nb.runs, 1.0)
        tau = stress(grad, NU, sigma, np.empty((n, 3)))
        ax, ay, vsig = mfm_force32(px, py, lo, pvx, pvy, m, psig, ph, cs, binv, grad, alpha, tau, nb.runs, 0.5, True,
                                   **options)
    else:
        omega, binv, grad, alpha, div, n_nb = mfm_gradient(x, y, vx, vy, sigma, h, nb.runs, 1.0)
        tau = stress(grad, NU, sigma, np.empty((n, 3)))
        ax, ay, vsig = mfm_force(x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, nb.runs, 0.5, True, **options)
    return dict(omega=omega, binv=binv, grad=grad, div=div, n_nb=n_nb, ax=ax, ay=ay, vsig=vsig)


def _err(a, b):
    """Largest difference over the rms of the float64 field."""
    return np.max(np.abs(a - b)) / np.sqrt(np.mean(a ** 2))


def test_hllc_jump_is_hllc():
    """`hllc_jump` (float32 passes) is `riemann.hllc_star` rewritten in du = u_R - u_L alone: in
    float64 they agree to round-off for any data (measured 3e-16 relative)."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        sl, sr = rng.uniform(0.1, 2.0, 2)
        ul, ur = rng.normal(0.0, 2.0, 2)
        c = rng.uniform(0.2, 2.0)
        s = hllc_star(sl, ul, sr, ur, c)
        assert abs(hllc_jump(sl + sr, ur - ul, c) - s) < 1e-14 * s


def test_float32_passes_match_float64_and_conserve_momentum():
    """Measured on this disc (the largest difference over the rms of the float64 field): omega
    3.0e-7, B 1.2e-5, the gradients 8.0e-6, div v 2.7e-6, the hydrodynamic acceleration
    1.4e-6 / 4.1e-6 (x / y; with the exact solver and central faces together 2.6e-6 / 2.3e-6),
    the signal speed 3.4e-7; the neighbour counts the same. The bounds are ~10x that: float32's
    6e-8 per operation, grown by the ~100-term sums, by the cancellation of the face fluxes and
    by the 2x2 inversion of the moment matrix. (The two option sets are two compilations of
    each float32 pass: the exact solver and the central faces share one.)

    Momentum: |sum_i m_i a_i| / sum_i m_i |a_i| is <= 1.1e-17 in float64 and 1.8e-10-1.3e-9 in
    float32 (each pair's flux is bitwise antisymmetric in both; what is left is the rounding of
    the row sums, float32 within each run): asserted < 1e-14 and < 2e-8 (a third of float32's
    epsilon)."""
    parts = _particles()
    m = parts[4]
    bounds = {"omega": 3e-6, "binv": 1e-4, "grad": 1e-4, "div": 3e-5, "ax": 5e-5, "ay": 5e-5, "vsig": 3e-6}
    for options in ({}, {"exact": True, "central": True}):
        a, b = _passes(*parts, f32=False, **options), _passes(*parts, f32=True, **options)
        errors = {k: _err(a[k], b[k]) for k in bounds}
        assert all(errors[k] < bounds[k] for k in bounds), (options, errors)
        assert np.array_equal(a["n_nb"], b["n_nb"])
        assert all(b[k].dtype == np.float64 for k in bounds)
        for r, bound in ((a, 1e-14), (b, 2e-8)):
            scale = np.sum(m * np.hypot(r["ax"], r["ay"]))
            assert abs(np.sum(m * r["ax"])) < bound * scale and abs(np.sum(m * r["ay"])) < bound * scale, options


def test_operands_are_the_sph_copies():
    """`single.operands` (one copy kernel for the MFM passes) gives the bits of `sph.single`'s
    split positions and float32 copies, for every leaf and for the leaves read only."""
    x, y, vx, vy, m, h = _particles()
    sigma = 1.0 + 0.1 * x
    ws = Workspace()
    mine = operands(ws, None, x, y, vx, vy, sigma, h)
    hx, hy, lo = single.positions(ws, x, y)
    theirs = (hx, hy, lo) + tuple(single.single(ws, k, a) for k, a in (("vx", vx), ("vy", vy), ("s", sigma), ("h", h)))
    assert all(a.dtype == np.float32 and np.array_equal(a, b) for a, b in zip(mine, theirs))
    read = np.zeros((x.size + 15) // 16, dtype=np.uint8)
    read[::3] = 1
    part = operands(Workspace(), read, x, y, vx, vy, sigma, h)
    rows = np.repeat(read, 16)[:x.size] == 1
    assert all(np.array_equal(a[..., rows], b[..., rows]) for a, b in zip(part, theirs))


def _run(precision, steps):
    """A small disc in the figures gap group's setting (scheme mfm, its damping zones, outflow
    edges and held annuli, a fixed accreting Jupiter) with global steps; the particle arrays in
    particle-id order after `steps` steps."""
    user = {"name": "mfm_f32", "scheme": "mfm", "disc": {"n_particles": 2000, "r_in": 2.0, "r_out": 9.0, "mass": 0.01,
                                                         "seed": 5},
            "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}], "sph": {"n_neighbours": 40},
            "viscosity": {"bulk": False, "xsph": False}, "mfm": {"pair_precision": precision}}
    sim = Simulation.from_config(validate(json.loads(json.dumps(user))), log=lambda msg: None)
    for _ in range(steps):
        sim.step()
    gas = dict(sim.gas.arrays())
    order = np.argsort(gas["pid"], kind="stable")
    return {k: v[order] for k, v in gas.items()}


def test_float32_run_follows_float64():
    """After 6 global steps (0.35 yr, 0.03 of the planet's orbit, at 2,000 particles, the viscous
    flux on) the float32 run's velocities differ from the float64 run's by at most 5.2e-9 of the
    rms velocity (rms 1.1e-9; 3.3e-9 after the first step, which includes the set-up's
    equilibrium velocities, computed with the same passes), the positions by 5.2e-10 of the rms
    radius, Sigma by 4.3e-9 of its rms (measured). That is the passes' few 1e-6 of the
    hydrodynamic acceleration, itself ~(H/r)^2 of gravity, over the steps: asserted 5e-8 of the
    rms velocity and 5e-9 of the rms radius (~10x). The gap against the grid code is
    docs/performance.md's (lever 39)."""
    a, b = _run("float64", 6), _run("float32", 6)
    assert a["x"].size == b["x"].size
    rms_v = np.sqrt(np.mean(a["vx"] ** 2 + a["vy"] ** 2))
    rms_r = np.sqrt(np.mean(a["x"] ** 2 + a["y"] ** 2))
    dv = np.hypot(a["vx"] - b["vx"], a["vy"] - b["vy"]).max() / rms_v
    dr = np.hypot(a["x"] - b["x"], a["y"] - b["y"]).max() / rms_r
    assert 0.0 < dv < 5e-8 and dr < 5e-9, (dv, dr)
    assert not np.array_equal(a["vx"], b["vx"])   # the switch does select the float32 passes
