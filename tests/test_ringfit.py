"""The viscous ring's nu_eff fit (sphcore.ringfit): the exact-time 1D reference, the fit's recovery
of a known nu from noisy and from lattice profiles within its stated uncertainty, a small particle
ring, and the pressure-supported ring it is read against."""
import copy
import dataclasses

import numpy as np
import pytest

from sphcore import ringfit, ringtest, units, viscous1d

T_END_S = 6e5


@pytest.fixture(scope="module")
def ring():
    """The figures ring's set-up (particles over 0.3-1.8 R0, 80 bins over 0.5-2 R0, profiles
    every 1e5 s) and its reference."""
    cfg = ringtest.ring_config("nu", n_particles=20000, n_neighbours=60, x_min=0.3, x_max=1.8)
    edges = np.linspace(0.5, 2.0, 81) * cfg["ring"]["r0"]
    times = units.seconds_to_code(np.linspace(0.0, T_END_S, 7))
    return cfg, edges, times, ringfit.Reference(cfg, edges)


def test_reference_is_the_1d_solution_in_exact_time(ring):
    cfg, edges, times, ref = ring
    problem = ref.problem
    sol = viscous1d.solve(problem, times, n_cells=800, n_steps=6400)
    e1, r1 = viscous1d.log_grid(problem.r_in, problem.r_out, 800)
    area = np.pi * (e1[1:] ** 2 - e1[:-1] ** 2)
    binned = (ref.bin_operator(e1, r1, area, edges) @ (sol.sigma * area).T).T
    assert np.max(np.abs(binned - ref.bin_masses(times))) < 1e-6 * binned.max()
    # the bins hold the 1D mass (the ring lies in 0.7-1.3 R0 at t = 0), to the interpolation of
    # Sigma between the cell centres (measured 1.3e-5)
    assert ref.bin_masses(0.0).sum() == pytest.approx(ref.mass0, rel=5e-5)
    # nu enters as nu t only, and s < 0 continues the solution linearly
    rate = ref.bin_mass_rate(np.array([0.0, -1e-3]))
    assert np.allclose(rate[0], rate[1])
    assert np.allclose(ref.bin_masses(-1e-3)[0], ref.bin_masses(0.0)[0] - 1e-3 * rate[0])


@pytest.mark.parametrize("nu_true", [0.8, 1.0, 1.25])
def test_fit_recovers_nu_from_poisson_noise(ring, nu_true):
    cfg, edges, times, ref = ring
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    problem = dataclasses.replace(ref.problem, nu=nu_true * ref.nu0)
    sol = viscous1d.solve(problem, times, n_cells=600)          # another grid and the time steps
    e1, r1 = viscous1d.log_grid(problem.r_in, problem.r_out, 600)
    a1 = np.pi * (e1[1:] ** 2 - e1[:-1] ** 2)
    mass = (ref.bin_operator(e1, r1, a1, edges) @ (sol.sigma * a1).T).T
    mp = ref.mass0 / 20000
    counts = np.random.default_rng(int(100 * nu_true)).poisson(np.maximum(mass, 0.0) / mp)
    fit = ringfit.fit_profiles(cfg, times, edges, counts * mp / area, reference=ref, bootstrap=200)
    assert 0.0 < fit.err < 0.02
    assert abs(fit.nu - nu_true) < 3.0 * fit.err
    assert np.all(fit.lattice < 0.2)              # Poisson noise: no lattice term needed
    assert fit.chi2 / fit.dof == pytest.approx(1.0, abs=0.25)


def test_fit_recovers_nu_from_a_ring_lattice(ring):
    # the run's own lattice moved with the 1D flow: noise of whole rings of particles in the bins
    cfg, edges, times, ref = ring
    pulls = []
    for k, nu_true in enumerate((0.85, 1.0, 1.15)):
        n = 20000 + 311 * k
        prof = ringfit.synthetic_profiles(cfg, times, edges, nu=nu_true, n_particles=n, jitter=0.3, seed=k)
        fit = ringfit.fit_profiles(cfg, times, edges, prof, n_particles=n, reference=ref)
        assert 0.0 < fit.err < 0.05
        assert fit.lattice[0] > 0.2              # the lattice term carries the early profiles' noise
        pulls.append((fit.nu - nu_true) / fit.err)
    # measured pulls -0.79, -0.96, -0.83: the lattice's own bias (-0.012 at 20,000 particles; a
    # ring of particles on one radius is narrower than the annulus of mass it stands for), within
    # the stated uncertainty
    assert np.all(np.abs(pulls) < 2.0)
    # the Poisson-only weights would claim a much smaller error than the lattice has
    fit_p = ringfit.fit_profiles(cfg, times, edges, prof, n_particles=n, reference=ref, lattice=False, bootstrap=0)
    assert fit_p.chi2 / fit_p.dof > 3.0


def test_fit_of_a_small_particle_ring():
    res = ringtest.run_ring("nu", n_particles=2000, n_neighbours=30)
    fit = ringtest.effective_nu_fit(res)
    assert np.isfinite(fit.nu) and np.isfinite(fit.err) and 0.0 < fit.err < 0.5
    assert fit.times.size == 2                   # the profiles at 3e5 and 6e5 s (not the one after step 1)
    assert 0.3 < fit.nu < 2.0
    assert np.isfinite(ringtest.effective_nu_from_spreading(res))     # the earlier measure still works


def test_pressure_slows_the_narrow_ring(ring):
    cfg, edges, times, _ = ring
    # H/r -> 0: the 1D reference
    thin = copy.deepcopy(cfg)
    thin["eos"]["h_over_r"] = 1e-3
    assert ringfit.pressure_nu(thin, times, edges, dx=0.008) == pytest.approx(1.0, abs=3e-3)
    # H/r = 0.05 on a ring of width sqrt(tau0 / 2) R0 = 2 H: 0.894 (the local estimate
    # (1 + a/3) / (1 + a), a = (H/r)^2 / (tau / 2), gives 0.87 at tau0 and 0.93 at the end)
    assert ringfit.pressure_nu(cfg, times, edges, dx=0.008) == pytest.approx(0.894, abs=0.005)
    narrow = copy.deepcopy(cfg)
    narrow["ring"]["tau0"] = 0.005                # as wide as its scale height: no such solution
    assert np.isnan(ringfit.pressure_nu(narrow, times, edges))
