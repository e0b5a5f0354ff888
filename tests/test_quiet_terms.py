"""The terms for a quiet disc (sph/kernels.py Wendland C4, sph/corrections.rav_pair /
corrected_gradient, the pairwise shear form, physics/damping.py): each checked against its formula.

Why: the Wendland C4 leaf passes must evaluate the same sums as the list-based reference
(`sph/reference.py` with kernel=1), the corrected gradient must be exact for a linear velocity field,
and the reconstructed-jump viscosity must vanish for a linear (smooth) flow while damping a
particle-scale one, conserving momentum and angular momentum pairwise.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphcore.physics import damping
from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
from sphcore.sph import corrections, kernels, leafpass, passes, reference
from sphcore.sph.neighbours import morton_order, neighbour_list

from test_leafpass import _particles   # a Keplerian disc of 3000 particles with h varying 2x
from test_restart import assert_resumes_bitwise

OFF = ViscositySwitches(shear=False, bulk=False, bulk_f=0.5, xsph=False, xsph_x=0.0, mg=False, mg_alpha=0.0,
                        mg_beta=0.0, pairwise=False, rav=False, rav_alpha=1.0, rav_beta=2.0, rav_limiter=1,
                        rav_eta_crit=0.0)
REFERENCE = OFF._replace(shear=True, bulk=True, mg=True, mg_alpha=0.3, mg_beta=1.0)


def test_wendland_c4_normalised_and_derivative():
    h = 0.7
    total, _ = quad(lambda r: kernels.w_wc4(r, h) * 2 * math.pi * r, 0, 2 * h)
    assert abs(total - 1.0) < 1e-12
    for r in (0.05, 0.3, 0.9, 1.3):
        eps = 1e-6
        fd = (kernels.w_wc4(r + eps, h) - kernels.w_wc4(r - eps, h)) / (2 * eps)
        assert abs(kernels.dw_wc4(r, h) - fd) < 1e-7 * kernels.w_wc4(0.0, h) / h
        q = r / h
        assert abs(kernels.SIGMA_WC4 / h ** 2 * kernels.w_c4_shape(q, np.float64) - kernels.w_wc4(r, h)) < 1e-14
        assert abs(kernels.SIGMA_WC4 / h ** 3 * kernels.dw_c4_shape(q, np.float64) - kernels.dw_wc4(r, h)) < 1e-13
    assert kernels.w_c4_shape(2.0, np.float64) == 0.0 and kernels.dw_c4_shape(2.5, np.float64) == 0.0
    # standard deviations per dimension (kernels docstring): 31/98 and 7/33 h^2
    assert abs(kernels.sigma_per_h("m4") ** 2 - 31 / 98) < 1e-10
    assert abs(kernels.sigma_per_h("wendland_c4") ** 2 - 7 / 33) < 1e-10


def test_wendland_leaf_passes_match_list_passes():
    x, y, vx, vy, m, h = _particles()
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs, wendland=True)
    ds, div, vgrad, xsph, _ = passes.leaf_gradient(x, y, vx, vy, m, sig, h, nb.runs, True, True, wendland=True)
    tau = shear_tensor(vgrad, 1e-5, sig)
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    ax, ay, _ = passes.leaf_force(x, y, vx, vy, m, sig, h, cs * cs * sig, div, tau, cs, nb.runs, REFERENCE,
                                  wendland=True)
    start, nbr = neighbour_list(x, y, h)
    sig2 = reference.density_sum(x, y, m, h, start, nbr, 1)
    _, ds2, div2, vgrad2, xsph2, _ = reference.gradient_pass(x, y, vx, vy, m, sig2, h, start, nbr, True, True, 1)
    tau2 = shear_tensor(vgrad2, 1e-5, sig2)
    ax2, ay2, _ = reference.force_pass(x, y, vx, vy, m, sig2, h, cs * cs * sig2, div2, tau2, cs, start, nbr,
                                       REFERENCE, 1)
    for a, b in ((sig, sig2), (ds, ds2), (div, div2), (vgrad, vgrad2), (xsph, xsph2), (ax, ax2), (ay, ay2)):
        assert np.max(np.abs(a - b)) <= 1e-11 * np.max(np.abs(b))
    # and it differs from M4 (the switch does something)
    assert np.max(np.abs(sig - passes.leaf_density(x, y, m, h, nb.runs))) > 1e-3 * np.max(sig)


def _lattice(n_side=40, jitter=0.0, seed=1):
    rng = np.random.default_rng(seed)
    g = (np.arange(n_side) + 0.5) / n_side
    x, y = np.meshgrid(g, g)
    x, y = x.ravel() + jitter / n_side * rng.standard_normal(n_side ** 2), y.ravel() + jitter / n_side * rng.standard_normal(n_side ** 2)
    order = morton_order(x, y)
    x, y = x[order], y[order]
    m = np.full(x.size, 1.0 / x.size)
    h = np.full(x.size, 2.8 / n_side)
    return x, y, m, h


def _rav_accel(x, y, vx, vy, m, h, limiter=1):
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs)
    cmat = np.zeros((x.size, 3))
    _, div, vgrad, _, _ = passes.leaf_gradient(x, y, vx, vy, m, sig, h, nb.runs, True, False, cmat=cmat)
    gradv = corrections.corrected_gradient(vgrad, cmat)
    cs = np.full(x.size, 1.0)
    zero = np.zeros(x.size)
    tau = np.zeros((1, 3))
    ax, ay, vsig = passes.leaf_force(x, y, vx, vy, m, sig, h, zero, div, tau, cs, nb.runs,
                                     OFF._replace(rav=True, rav_limiter=limiter), gradv=gradv)
    return ax, ay, gradv, sig


@pytest.mark.parametrize("limiter", [0, 1, 2])
def test_rav_zero_for_linear_flow_and_exact_gradient(limiter):
    x, y, m, h = _lattice(jitter=0.2)
    assert limiter in (0, 1, 2)
    A = np.array([[0.3, -1.1], [0.7, -0.2]])
    vx, vy = A[0, 0] * x + A[0, 1] * y, A[1, 0] * x + A[1, 1] * y
    ax, ay, gradv, _ = _rav_accel(x, y, vx, vy, m, h, limiter)
    inner = (x > 0.15) & (x < 0.85) & (y > 0.15) & (y < 0.85)   # full neighbourhoods
    assert np.max(np.abs(gradv[:, inner].T - A.ravel())) < 1e-10
    assert np.max(np.hypot(ax, ay)[inner]) < 1e-8
    # the standard MG viscosity is not zero for the same flow (it sees the shear)
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs)
    z = np.zeros(x.size)
    axm, aym, _ = passes.leaf_force(x, y, vx, vy, m, sig, h, z, z, np.zeros((1, 3)), np.ones(x.size), nb.runs,
                                    OFF._replace(mg=True, mg_alpha=1.0, mg_beta=2.0))
    assert np.max(np.hypot(axm, aym)[inner]) > 1e-2


def test_rav_damps_noise_and_conserves():
    x, y, m, h = _lattice(jitter=0.1)
    rng = np.random.default_rng(5)
    vx, vy = 0.5 * y + 0.05 * rng.standard_normal(x.size), 0.05 * rng.standard_normal(x.size)
    ax, ay, _, _ = _rav_accel(x, y, vx, vy, m, h)
    # dissipative: the kinetic energy of the noise decreases, momentum and angular momentum kept
    assert np.sum(m * (vx * ax + vy * ay)) < 0.0
    scale = np.sum(m * np.hypot(ax, ay))
    assert abs(np.sum(m * ax)) < 1e-12 * scale and abs(np.sum(m * ay)) < 1e-12 * scale
    assert abs(np.sum(m * (x * ay - y * ax))) < 1e-12 * scale


def test_damping_zones_relax_to_target():
    r = np.array([1.05, 3.0, 9.95])
    x, y = r.copy(), np.zeros(3)
    vx = np.array([0.3, 0.3, 0.3])          # v_r
    vy = np.array([2.0, 2.0, 2.0])          # v_phi
    tab_r, tab_v = np.array([1.0, 10.0]), np.array([1.0, 1.0])
    n = damping.damp_zones(x, y, vx, vy, 0.0, 0.0, 1.0, 1.0, 0.2, 10.0, 1.0, tab_r, tab_v, 1e3, 0.1, np.empty(0), False)
    assert n == 2
    assert abs(vx[0]) < 1e-12 and abs(vy[0] - 1.0) < 1e-12 and abs(vx[2]) < 1e-12
    assert abs(vy[2] - 1.0) < 1e-12
    assert vx[1] == 0.3 and vy[1] == 2.0


def test_keplerian_target_keeps_a_keplerian_disc():
    """A Keplerian disc (v_phi = v_K, v_r = 0) relaxed fully to its own binned mean is a fixed
    point with the keplerian interpolation (to round-off), while the linear one spins the gas up
    by the chord of the convex v_K between bins: its mean excess is (1/16 + 1/32)(dr/r)^2 v_K
    (the chord's mean bump and the bin mean's Jensen offset) to the particles' sampling of the bins."""
    rng = np.random.default_rng(3)
    n, dr = 20000, 0.1
    r = 1.0 + 2.0 * rng.random(n)
    phi = 2 * np.pi * rng.random(n)
    m = np.full(n, 1.0 / n)
    v_k = np.sqrt(1.0 / r)
    n_bins = int(round(2.0 / dr))
    x, y = r * np.cos(phi), r * np.sin(phi)
    inside = (r > 1.0 + dr / 2) & (r < 2.9)        # within the table, ramp > 0.0025: relaxed fully
    excess = {}
    for keplerian in (False, True):
        tab_r, tab_v = damping.radial_table(r, v_k * (np.sqrt(r) if keplerian else 1.0), m, 1.0, 3.0, n_bins)
        vx, vy = -v_k * np.sin(phi), v_k * np.cos(phi)
        damping.damp_zones(x, y, vx, vy, 0.0, 0.0, 1.0, 1.0, 2.0, 10.0, 0.0, tab_r, tab_v, 1e9, 1e-3,
                           np.empty(0), keplerian)
        excess[keplerian] = ((x * vy - y * vx) / r / v_k - 1.0)[inside]
    assert np.max(np.abs(excess[True])) < 1e-14
    expected = (3.0 / 32.0) * np.mean((dr / r[inside]) ** 2)
    assert 0.9 * expected < np.mean(excess[False]) < 1.1 * expected     # seeds 1-5: 0.99-1.01


def test_pairwise_viscosity_is_nu_laplacian():
    """dv/dt = nu lap v for v_x = a y^2 (lap v_x = 2 a), and central: momentum, L conserved."""
    x, y, m, h = _lattice(n_side=60)
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs)
    a, nu = 0.7, 1e-3
    vx, vy = a * (y - 0.5) ** 2, np.zeros(x.size)
    z = np.zeros(x.size)
    ax, ay, _ = passes.leaf_force(x, y, vx, vy, m, sig, h, z, z, np.zeros((1, 3)), np.ones(x.size), nb.runs,
                                  OFF._replace(pairwise=True), pair_nu=nu)
    inner = (x > 0.2) & (x < 0.8) & (y > 0.2) & (y < 0.8)
    assert abs(np.median(ax[inner]) / (2 * a * nu) - 1.0) < 0.03
    assert np.max(np.abs(ay[inner])) < 0.03 * 2 * a * nu
    scale = np.sum(m * np.hypot(ax, ay))
    assert abs(np.sum(m * ax)) < 1e-12 * scale and abs(np.sum(m * (x * ay - y * ax))) < 1e-12 * scale


@pytest.mark.parametrize("individual", [False, True])
def test_quiet_scheme_restarts_exactly(individual):
    """A run with every new switch on (Wendland C4, the reconstructed-jump viscosity, damping
    zones, equilibrium start) continued from its restart dataset equals the uninterrupted run bit
    for bit (the damping target is stored in the restart file)."""
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    user = {"name": "quiet", "disc": {"n_particles": 1200, "r_in": 2.0, "r_out": 9.0, "mass": 0.01,
                                      "damping_in": 0.3, "damping_out": 1.0, "equilibrium_start": "binned"},
            "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}], "viscosity": {"rav": True},
            "sph": {"n_neighbours": 50, "kernel": "wendland_c4"}, "integrator": {"individual": individual},
            "output": {"progress_every": 1e9}}
    a = Simulation.from_config(validate(user), log=lambda m: None)
    for _ in range(2):
        a.step()
    b = assert_resumes_bitwise(a)
    assert np.array_equal(a.damping_table[1], b.damping_table[1])


def _iad_accel(x, y, m, h, pressure, iad):
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    sig = passes.leaf_density(x, y, m, h, nb.runs)
    tmat = np.zeros((x.size, 3))
    z = np.zeros(x.size)
    _, div, _, _, _ = passes.leaf_gradient(x, y, z, z, m, sig, h, nb.runs, False, False, tmat=tmat)
    p = pressure(x, y) * np.ones(x.size)
    tinv = corrections.inverse_moments(tmat) if iad else None
    ax, ay, _ = passes.leaf_force(x, y, z, z, m, sig, h, p, div, np.zeros((1, 3)), np.ones(x.size), nb.runs, OFF,
                                  tinv=tinv)
    return ax, ay, sig


def test_iad0_pressure_force_conserves_momentum_and_is_a_gradient():
    """The IAD0 pressure force on a lattice (Sigma ~ 1): antisymmetric pair forces (the total is
    round-off), and a linear pressure p = 1 + 0.5 x gives -grad p / Sigma: on the perfect lattice
    to 1e-3 (measured 1.0000; the kernel gradient gives 0.9986), with 10 % jitter in the median to
    6 % (measured 0.952; kernel gradient 0.977). Measured too, and the reason it is not the
    default: on the jittered lattice its zeroth-order error (the force of a uniform pressure,
    exactly 0 in the continuum) is larger than the kernel gradient's (rms 0.91 against 0.63 at
    10 % jitter; 0.45 against 0.31 at 5 %)."""
    for jitter, tol in ((0.0, 1e-3), (0.1, 0.06)):
        x, y, m, h = _lattice(n_side=50, jitter=jitter)
        inner = (x > 0.2) & (x < 0.8) & (y > 0.2) & (y < 0.8)
        ax, ay, sig = _iad_accel(x, y, m, h, lambda x, y: 1.0 + 0.5 * x, True)
        scale = np.sum(m * np.hypot(ax, ay))
        assert abs(np.sum(m * ax)) < 1e-12 * scale and abs(np.sum(m * ay)) < 1e-12 * scale
        rel = ax[inner] * sig[inner] / -0.5
        assert abs(np.median(rel) - 1.0) < tol, (jitter, np.median(rel))


@pytest.mark.parametrize("individual", [False, True])
def test_held_annuli_keep_the_edges_and_the_mass_budget(individual):
    """disc.buffer: the held annuli stay on their circles (radius to round-off), are never
    removed, and the disc's mass budget (disc + lost = initial) closes exactly, with global and
    with individual steps. A 3-8 AU disc of 4,000 particles over 2 orbits with the paper's scheme
    loses 21 % of its mass through boundaries at its edges; with annuli of 2, 2.5 or 3 smoothing
    lengths 0.990-1.000 of it stays between the edges (the rest is beyond them, in the annuli,
    and counts as lost in the records; measured, both integrators; bound 0.95)."""
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    user = {"name": "held", "scheme": "paper",
            "disc": {"n_particles": 4000, "r_in": 3.0, "r_out": 8.0, "buffer": 3.0},
            "sph": {"n_neighbours": 60}, "integrator": {"individual": individual},
            "output": {"t_ref_radius": 5.2, "progress_every": 1e9}}
    sim = Simulation.from_config(validate(user), log=lambda m: None)
    held = sim.gas.buffer != 0
    r0 = np.sort(np.hypot(sim.gas.x[held], sim.gas.y[held]))
    while sim.t < 2 * sim.params.output.time_unit:
        sim.step()
    g = sim.gas
    held = g.buffer != 0
    assert held.sum() == r0.size
    assert np.max(np.abs(np.sort(np.hypot(g.x[held], g.y[held])) - r0)) < 1e-12
    m = g.disc_mass()
    assert m + sim.ledger.lost_inner + sim.ledger.lost_outer == pytest.approx(sim.mass_initial, rel=1e-13)
    between, beyond_in, beyond_out = sim.mass_split()
    assert between + beyond_in + beyond_out == pytest.approx(m, rel=1e-13)
    assert between > 0.95 * sim.mass_initial
    sim.recorder.record(sim)
    rec = sim.recorder.records   # the records count what is beyond the edges as lost
    assert rec["disc_mass"][-1] + rec["lost_inner"][-1] + rec["lost_outer"][-1] == pytest.approx(sim.mass_initial,
                                                                                                 rel=1e-13)


def test_held_particles_feel_only_gravity():
    """The held annuli's own force rows are not evaluated (they follow their orbits): their
    acceleration is the star's and the planet's gravity alone, while the disc particles next to
    them feel the disc continued across its edges: their hydrodynamic force is that of an
    interior particle, a median 0.5 % of gravity (measured; 5.7 % at a free edge, without the
    annuli; bound 2 %)."""
    from sphcore.config import validate
    from sphcore.physics.gravity import gas_accel_from_bodies
    from sphcore.simulation import Simulation
    user = {"name": "held", "disc": {"n_particles": 3000, "r_in": 3.0, "r_out": 8.0, "buffer": 2.5},
            "sph": {"n_neighbours": 50}, "output": {"t_ref_radius": 5.2, "progress_every": 1e9}}
    sim = Simulation.from_config(validate(user), log=lambda m: None)
    g, b, d = sim.gas, sim.bodies, sim.derivs
    gx, gy = np.zeros(g.n), np.zeros(g.n)
    gas_accel_from_bodies(g.x, g.y, b.x, b.y, b.m, d.eps2, gx, gy)
    held = g.buffer != 0
    assert np.array_equal(g.ax[held], gx[held]) and np.array_equal(g.ay[held], gy[held])
    r = np.hypot(g.x - b.x[0], g.y - b.y[0])
    edge = ~held & ((r < 3.0 + 0.1) | (r > 8.0 - 0.2))
    hydro = np.hypot(g.ax[edge] - gx[edge], g.ay[edge] - gy[edge])
    assert edge.sum() > 50 and np.median(hydro / np.hypot(gx[edge], gy[edge])) < 0.02
