"""Viscous ring (paper appendix A) against the Lynden-Bell & Pringle solution.

Setup (sphcore.ringtest): R0 = 0.04 AU around 1 Msun, nu0 = 1e15 cm^2/s, tau0 = 0.02, so tau =
0.02, 0.030, 0.040 at t = 0, 3e5, 6e5 s (the ring's peak halves); 10,000 particles, 50
neighbours, summation density, H/r = 0.05. Profiles are the azimuthal mean of the particles'
Sigma in 30 bins over 0.5-2 R0. Each variant runs ~400 steps (~10 s on 2 cores).
"""
import numpy as np
import pytest

from sphcore import ringtest

N_RING = 10000


@pytest.fixture(scope="module")
def rings():
    out = {}
    for variant in ("nu", "nu_bulk_xsph", "bulk", "none", "mg_beta1"):
        out[variant] = ringtest.run_ring(variant, n_particles=N_RING,
                                         sample_torque=variant in ("bulk", "mg_beta1"))
    return out


def test_physical_viscosity_follows_analytic_solution(rings):
    res = rings["nu"]
    assert res["time_s"][-1] >= 6e5 and len(res["l1"]) == 3
    # measured L1: 0.034, 0.025, 0.067 at t = 0, 3e5, 6e5 s (Fig. A.1); bound 0.10
    assert max(res["l1"]) < 0.10
    # the spreading rate: fitted tau grows like 12 nu0 t / R0^2 (measured 0.96 of it)
    assert abs(ringtest.effective_nu_from_spreading(res) - 1.0) < 0.10


def test_bulk_viscosity_and_xsph_leave_the_ring_unchanged(rings):
    res, ref = rings["nu_bulk_xsph"], rings["nu"]
    # measured L1: 0.034, 0.031, 0.075 (Fig. A.2); bound 0.10
    assert max(res["l1"]) < 0.10
    # the effective viscosity with bulk + XSPH differs from nu0 alone by < 10 % of nu0
    # (measured: 0.915 vs 0.96, i.e. 4.5 %)
    diff = ringtest.effective_nu_from_spreading(res) - ringtest.effective_nu_from_spreading(ref)
    assert abs(diff) < 0.10


def test_bulk_viscosity_alone_adds_little_shear(rings):
    # torque of the bulk term through R0 relative to nu0 shear on the same particles:
    # measured |ratio| < 3e-3 (the term acts only on approaching, converging pairs); bound 0.10
    ratios = [t["bulk"] for t in rings["bulk"]["torques"]]
    assert len(ratios) >= 5
    assert np.max(np.abs(ratios)) < 0.10
    # spreading (Fig. A.3): relative to the scheme with no viscosity at all, which spreads by
    # particle noise alone (measured 0.27 nu0 at 1e4 particles, 0.12 at 2e4), the bulk term
    # adds less than 10 % of nu0 (measured -0.095: it damps the noise). At 4e4 particles the
    # bulk-only ring's fitted spreading itself is 0.01 nu0 (studies/ring_effective_viscosity.py).
    added = (ringtest.effective_nu_from_spreading(rings["bulk"])
             - ringtest.effective_nu_from_spreading(rings["none"]))
    assert added < 0.10


def test_monaghan_gingold_beta_one_acts_as_shear_viscosity(rings):
    # Fig. A.5: the usual artificial viscosity with beta = 1 transports angular momentum like a
    # shear viscosity of order nu0 (measured torque ratio 0.24-0.28 at this resolution, ~ h^2)
    ratios = np.array([t["mg_beta1"] for t in rings["mg_beta1"]["torques"]])
    assert np.all(ratios > 0.1) and np.all(ratios < 10.0)
    # and it is at least 30x the bulk term's (measured ~100x)
    bulk = np.array([abs(t["bulk"]) for t in rings["bulk"]["torques"]])
    assert np.median(ratios) > 30 * np.median(bulk)
