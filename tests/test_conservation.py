"""Internal (hydrodynamic) forces of sphcore.sph.reference conserve linear momentum to round-off, and
angular momentum exactly for the central pair forces (pressure, bulk viscosity, Monaghan-Gingold)
and closely for the Flebbe shear stress (not a central force: its spurious net torque is a
discretisation error that falls with resolution; measured below).

Why: every pair term of force_pass is m_j C_ij grad_i W_ij with C_ij symmetric in i, j (p_i/S_i^2
+ p_j/S_j^2 for any p; zeta_ij (div_i + div_j)/(S_i S_j); Pi_ij; (tau_i + tau_j)/(S_i S_j)) and
grad_i W_ij = -grad_j W_ji (h_ij symmetric), so m_i a_i + m_j a_j cancels pair by pair. For the
scalar C_ij the pair force is along r_ij and the torque cancels too; the stress form contracts the
tensor with grad W and is not along r_ij.
"""
import functools

import numpy as np
import pytest

from sphcore import units
from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
from sphcore.sph.reference import density_sum, force_pass, gradient_pass
from sphcore.initial import disc_particles
from sphcore.sph.neighbours import morton_order, neighbour_list

H_OVER_R = 0.05
NU = units.nu_cgs_to_code(1.0e15)       # nu0 of the paper in code units (2.2e-5)


@functools.lru_cache(maxsize=None)
def disc_state(n, nnb, seed=42, kepler_only=False):
    """A ring-lattice disc (1-10 AU, 0.01 Msun) with positions jittered by 0.2 h and Keplerian
    velocities plus a random 0.3 c_s (seeded), so that half the particles are compressing (the
    bulk and Monaghan-Gingold terms act) and the velocity field is not a symmetric lattice one."""
    rng = np.random.default_rng(seed)
    d = disc_particles(n, 1.0, 10.0, 0.01, 0.75, 1.0, H_OVER_R, seed=7, n_neighbours=nnb)
    x, y, m, h = d["x"], d["y"], d["m"], d["h"]
    x = x + 0.2 * h * rng.standard_normal(n)
    y = y + 0.2 * h * rng.standard_normal(n)
    order = morton_order(x, y)
    x, y, m, h = (np.ascontiguousarray(a[order]) for a in (x, y, m, h))
    r = np.hypot(x, y)
    v_kep = np.sqrt(1.0 / r)
    cs = H_OVER_R * v_kep
    noise = 0.0 if kepler_only else 0.3
    vx = -v_kep * y / r + noise * cs * rng.standard_normal(n)
    vy = v_kep * x / r + noise * cs * rng.standard_normal(n)
    # smoothing lengths as the Simulation sets them: h = sqrt(N_nb m / (4 pi Sigma)), summation density
    for _ in range(2):
        start, nbr = neighbour_list(x, y, h)
        sigma = density_sum(x, y, m, h, start, nbr)
        h = np.sqrt(nnb * m / (4.0 * np.pi * sigma))
    start, nbr = neighbour_list(x, y, h)
    sigma = density_sum(x, y, m, h, start, nbr)
    _, _, div, vgrad, _, _ = gradient_pass(x, y, vx, vy, m, sigma, h, start, nbr, True, False)
    tau = shear_tensor(vgrad, NU, sigma)
    return dict(x=x, y=y, vx=vx, vy=vy, m=m, sigma=sigma, h=h, start=start, nbr=nbr, div=div,
                tau=tau, cs=cs, n_nb=np.diff(start))


def hydro_accel(s, pressure="none", shear=False, bulk=False, mg=False, alpha=1.0, beta=2.0):
    n = s["x"].size
    if pressure == "constant":       # spatially constant c_s (its value at 5.2 AU)
        cs = np.full(n, H_OVER_R * np.sqrt(1.0 / 5.2))
    else:                            # locally isothermal c_s = (H/r) v_kep(r)
        cs = s["cs"]
    p = cs ** 2 * s["sigma"] if pressure != "none" else np.zeros(n)
    tau = s["tau"] if shear else np.zeros((1, 3))
    ax, ay, _ = force_pass(s["x"], s["y"], s["vx"], s["vy"], s["m"], s["sigma"], s["h"], p, s["div"], tau, cs,
                           s["start"], s["nbr"], ViscositySwitches(shear=shear, bulk=bulk, bulk_f=0.5, xsph=False,
                                                                   xsph_x=0.0, mg=mg, mg_alpha=alpha, mg_beta=beta))
    return ax, ay


def momentum_ratio(s, ax, ay):
    """|sum_i m_i a_i| / sum_i m_i |a_i|."""
    m = s["m"]
    return np.hypot(np.sum(m * ax), np.sum(m * ay)) / np.sum(m * np.hypot(ax, ay))


def torque_ratio(s, ax, ay):
    """sum_i m_i (x_i a_y,i - y_i a_x,i) / sum_i m_i |r_i| |a_i| (signed)."""
    m, x, y = s["m"], s["x"], s["y"]
    return np.sum(m * (x * ay - y * ax)) / np.sum(m * np.hypot(x, y) * np.hypot(ax, ay))


TERMS = {
    "pressure, constant cs": dict(pressure="constant"),
    "pressure, locally isothermal": dict(pressure="isothermal"),
    "shear (Flebbe)": dict(shear=True),
    "bulk (f = 0.5)": dict(bulk=True),
    "Monaghan-Gingold (alpha 1, beta 2)": dict(mg=True),
    "Monaghan-Gingold beta = 1 alone": dict(mg=True, alpha=0.0, beta=1.0),
    "pressure + shear + bulk, constant cs": dict(pressure="constant", shear=True, bulk=True),
    "all, locally isothermal": dict(pressure="isothermal", shear=True, bulk=True, mg=True),
}


def test_state_exercises_every_term():
    s = disc_state(3000, 50)
    # ~47 neighbours on average (target 50 inside 2h, fewer at the two open edges)
    assert 40 < s["n_nb"].mean() < 55
    # the flow is compressing at about half the particles, so the approaching-pair terms act
    assert 0.3 < np.mean(s["div"] < 0) < 0.7
    for name, kw in TERMS.items():
        ax, ay = hydro_accel(s, **kw)
        assert np.all(np.isfinite(ax)) and np.sum(np.hypot(ax, ay) > 0) > 0.9 * ax.size, name


@pytest.mark.parametrize("name", list(TERMS))
def test_linear_momentum_round_off(name):
    # measured 1.2e-17 .. 3.0e-17 for every term and combination (N = 3000): a few units of
    # round-off of the sum (sqrt(N) eps ~ 1e-14 would be the pessimistic bound). Bound 1e-15.
    s = disc_state(3000, 50)
    ax, ay = hydro_accel(s, **TERMS[name])
    assert momentum_ratio(s, ax, ay) < 1e-15


@pytest.mark.parametrize("name", ["pressure, constant cs", "pressure, locally isothermal", "bulk (f = 0.5)",
                                  "Monaghan-Gingold (alpha 1, beta 2)", "Monaghan-Gingold beta = 1 alone"])
def test_central_forces_conserve_angular_momentum(name):
    # central pair forces: torque cancels pair by pair; measured |ratio| <= 1.8e-17
    s = disc_state(3000, 50)
    ax, ay = hydro_accel(s, **TERMS[name])
    assert abs(torque_ratio(s, ax, ay)) < 1e-15


@pytest.mark.parametrize("kepler_only", [False, True])
def test_shear_stress_angular_momentum_closely(kepler_only):
    # The Flebbe stress term is not central: pair torque r_ij x (T_ij grad W_ij) with
    # T = tau_i + tau_j, which averages to zero only over an isotropic neighbourhood.
    # Measured net torque / sum m |r| |a| (Keplerian + 0.3 cs noise; Keplerian only):
    #   N = 3000,  N_nb = 50:  -1.70e-2; -1.72e-2
    #   N = 12000, N_nb = 50:  -5.5e-3;  -5.6e-3    (h halves: 3.1x smaller, ~h^1.6)
    #   N = 3000,  N_nb = 100: -3.4e-2;  -3.4e-2    (h x 1.4: 2x larger)
    # so it is a discretisation error of the stress form that vanishes with resolution.
    coarse = disc_state(3000, 50, kepler_only=kepler_only)
    fine = disc_state(12000, 50, kepler_only=kepler_only)
    t_coarse = torque_ratio(coarse, *hydro_accel(coarse, shear=True))
    t_fine = torque_ratio(fine, *hydro_accel(fine, shear=True))
    assert abs(t_coarse) < 3e-2, t_coarse
    assert abs(t_fine) < 1e-2, t_fine
    assert abs(t_fine) < 0.5 * abs(t_coarse)
    # still round-off in linear momentum at both resolutions
    assert momentum_ratio(fine, *hydro_accel(fine, shear=True)) < 1e-15


def test_combined_torque_dominated_by_shear_part():
    # with every term on, the net torque is the shear part's alone (the others cancel exactly)
    s = disc_state(3000, 50)
    m, x, y = s["m"], s["x"], s["y"]
    ax, ay = hydro_accel(s, **TERMS["all, locally isothermal"])
    sx, sy = hydro_accel(s, shear=True)
    total = np.sum(m * (x * ay - y * ax))
    shear = np.sum(m * (x * sy - y * sx))
    scale = np.sum(m * np.hypot(x, y) * np.hypot(ax, ay))
    # the sum of terms is computed in one pass (different rounding), hence 1e-14 of the scale
    assert abs(total - shear) < 1e-14 * scale
