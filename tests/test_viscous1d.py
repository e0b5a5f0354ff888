"""The 1D viscous disc (sphcore.viscous1d) against the analytic spreading ring and the similarity
solution, its convergence order, its mass budget, its edges and its input checks."""
import dataclasses

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import quad

from sphcore import config, units, viscous1d
from sphcore.analytic import viscous_ring_sigma
from sphcore.initial import power_law_sigma
from sphcore.viscous1d import Problem, l1_error, similarity_sigma, solve

NU = 1.0 / 12.0          # tau = 12 nu t / R0^2 = t + tau0 with R0 = 1; t_s = r1^2 / (12 nu) = 1 with r1 = 1
TAU0, TAUS = 0.02, (0.05, 0.1, 0.2)
RING = Problem(r_in=1e-4, r_out=4.0, nu=NU, sigma0=lambda r: viscous_ring_sigma(r, TAU0), sigma0_range=(0.0, np.inf))
SIMILAR = Problem(r_in=1e-6, r_out=10.0, nu=NU, sigma0=lambda r: similarity_sigma(r, 0.0, NU, 1.0, 1.0),
                  sigma0_range=(0.0, np.inf))
NU0 = units.nu_cgs_to_code(1e15)
DISC = Problem(r_in=1.0, r_out=10.0, nu=4.0 * NU0, sigma0=lambda r: power_law_sigma(r, 0.01, 1.0, 10.0, 0.75),
               sigma0_range=(1.0, 10.0))
DISC_TIMES = np.linspace(500.0, 7500.0, 15)     # to 100 orbits at 5.2 AU (7447 code units)


def _ring_errors(n_cells):
    sol = solve(RING, [tau - TAU0 for tau in TAUS], n_cells)
    return np.array([l1_error(sol, lambda r, tau=tau: viscous_ring_sigma(r, tau), k) for k, tau in enumerate(TAUS)])


def _budget(sol):
    return np.max(np.abs(sol.mass + sol.mass_in + sol.mass_out - sol.mass0)) / sol.mass0


def test_ring_against_lynden_bell_pringle():
    """The Lynden-Bell & Pringle ring from tau0 = 0.02 (zero torque at r_in = 1e-4 R0, standing for
    the origin; r_out = 4 R0, where Sigma < e^-45 of the peak) matches the analytic profile at
    tau = 0.05, 0.1, 0.2 in the mass-weighted L1 norm of the cell averages. 400 cells: measured
    2.07e-3, 1.42e-3, 8.5e-4; bound 1 % (the accuracy asked of the tool, 5x the measured error)."""
    errors = _ring_errors(400)
    assert np.all(errors < 1e-2), errors


def test_similarity_solution_solves_the_viscous_pde():
    """`similarity_sigma` (LBP 1974, gamma = 0) satisfies dSigma/dt = (3/r) d/dr[r^1/2 d/dr(nu Sigma
    r^1/2)] (centred differences, step 1e-4: measured relative residual 1e-6, the differences'
    own error; bound 1e-5) and holds the mass c r1^2 T^-1/4 / (3 nu) (quadrature: 1e-16; bound 1e-10)."""
    nu, r1, c, t, h = 0.3, 2.0, 1.0, 0.7, 1e-4
    r = np.linspace(0.2, 6.0, 50)
    dsigma_dt = (similarity_sigma(r, t + h, nu, r1, c) - similarity_sigma(r, t - h, nu, r1, c)) / (2.0 * h)
    g = lambda x: nu * similarity_sigma(x, t, nu, r1, c) * np.sqrt(x)                 # noqa: E731
    f = lambda x: np.sqrt(x) * (g(x + h) - g(x - h)) / (2.0 * h)                        # noqa: E731
    rhs = 3.0 / r * (f(r + h) - f(r - h)) / (2.0 * h)
    assert np.max(np.abs(dsigma_dt - rhs)) < 1e-5 * np.max(np.abs(dsigma_dt))
    big_t = 1.0 + 12.0 * nu * t / r1 ** 2
    mass = quad(lambda x: 2.0 * np.pi * x * similarity_sigma(x, t, nu, r1, c), 0.0, 20.0 * r1)[0]
    assert mass == pytest.approx(c * r1 ** 2 * big_t ** -0.25 / (3.0 * nu), rel=1e-10)


def test_against_the_similarity_solution():
    """The constant-nu similarity solution from T = 1 (r1 = 1, t_s = 1; zero torque at r_in = 1e-6
    r1) at T = 2 and 4: L1 measured 4.6e-4, 5.0e-4 at 400 cells; bound 1 %. The mass through r_in
    is the analytic inflow c r1^2 (1 - T^-1/4) / (3 nu): measured 1.2e-3, 0.9e-3 high, the torque
    at r_in instead of the origin (nu Sigma off by (r_in/r)^1/2 = 1e-3 at r1); bound 2e-3."""
    sol = solve(SIMILAR, [1.0, 3.0], 400)
    for k, t in enumerate((1.0, 3.0)):
        assert l1_error(sol, lambda r: similarity_sigma(r, t, NU, 1.0, 1.0), k) < 1e-2
        big_t = 1.0 + t
        assert sol.mass_in[k] == pytest.approx((1.0 - big_t ** -0.25) / (3.0 * NU), rel=2e-3)


def test_second_order_in_the_cell_number():
    """The ring's L1 error falls as n_cells^-2 (centred fluxes on the log grid, Crank-Nicolson
    with n_steps = 4 n_cells): the observed orders log2(e(N/2)/e(N)) for N = 400, 800 at the three
    tau measured 1.92-2.01; bound |order - 2| < 0.15."""
    e200, e400, e800 = (_ring_errors(n) for n in (200, 400, 800))
    orders = np.log2(np.concatenate([e200 / e400, e400 / e800]))
    assert np.all(np.abs(orders - 2.0) < 0.15), orders


def test_mass_budget_closes():
    """disc mass + mass through r_in + mass through r_out = initial mass (the interior fluxes
    cancel in pairs): the reference power-law disc at 4 nu0 to 100 orbits (12 % lost inwards, 21 %
    outwards) and the ring to tau = 0.5: measured 1.2e-14 and 2.2e-14 of M0, the sum of one solve's
    round-off per step (1600 steps); bound 1e-12. The edge masses are outflows (>= 0, growing)."""
    for problem, times in ((DISC, DISC_TIMES), (RING, np.linspace(0.01, 0.48, 48))):
        sol = solve(problem, times, 400)
        assert _budget(sol) < 1e-12
        assert np.all(np.diff(sol.mass_in) >= 0.0) and np.all(np.diff(sol.mass_out) >= 0.0)
        assert sol.mass_in[0] >= 0.0 and sol.mass_out[0] >= 0.0
    assert sol.mass_in[-1] / sol.mass0 == pytest.approx(0.0173, abs=5e-4)   # the analytic ring's 1 - M(0.5)/M


def test_closed_edges_pass_no_mass():
    """A closed edge has Mdot = 0 on its face: exactly no mass through it, and the budget still
    closes (measured 4e-14; bound 1e-12); with both edges closed the disc keeps its mass."""
    for inner, outer in (("closed", "zero_torque"), ("zero_torque", "closed"), ("closed", "closed")):
        sol = solve(dataclasses.replace(DISC, inner=inner, outer=outer), DISC_TIMES, 400)
        assert np.all(sol.mass_in == 0.0) == (inner == "closed")
        assert np.all(sol.mass_out == 0.0) == (outer == "closed")
        assert _budget(sol) < 1e-12
    assert sol.mass[-1] == pytest.approx(sol.mass0, rel=1e-12)


def test_output_times_are_hit_and_zero_is_the_initial_state():
    """The solution is at the requested times exactly; t = 0 returns the initial cell averages
    (the power law's mass to quadrature accuracy: measured exact; bound 1e-12); nu = 0 changes nothing."""
    sol = solve(dataclasses.replace(DISC, nu=0.0), [0.0, 100.0, 250.0], 100)
    assert sol.t.tolist() == [0.0, 100.0, 250.0]
    assert sol.mass0 == pytest.approx(0.01, rel=1e-12)
    assert np.array_equal(sol.sigma[0], sol.sigma[2]) and np.all(sol.mass_in == 0.0) and np.all(sol.mass_out == 0.0)


def test_problem_from_the_parameter_files():
    """The reference disc: domain the open boundaries 1-10 AU, nu0 in code units, M0 = 0.01 Msun,
    one orbit the 11.86 yr Kepler period at 5.2 AU (`params.RunParams`). The ring: domain [r_in,
    r_out] R0, the analytic ring on [x_min, x_max] R0 holding its mass (measured 9e-13 short: the
    tails outside are exp(-0.49/0.02) small; bound 1e-9)."""
    cfg = config.load_config("params/reference.yaml")
    disc = viscous1d.problem_from_config(cfg, outer="closed", nu_factor=2.0)
    assert (disc.r_in, disc.r_out, disc.inner, disc.outer) == (1.0, 10.0, "zero_torque", "closed")
    assert disc.nu == pytest.approx(2.0 * NU0, rel=1e-14)
    assert units.code_to_years(viscous1d.code_times(cfg, [1.0])[0]) == pytest.approx(11.86, abs=0.01)
    assert solve(disc, [0.0], 200).mass0 == pytest.approx(0.01, rel=1e-12)
    ring_cfg = config.validate({"setup": "ring", "scheme": "paper"})
    ring = viscous1d.problem_from_config(ring_cfg)
    r0 = ring_cfg["ring"]["r0"]
    assert (ring.r_in, ring.r_out) == pytest.approx((0.05 * r0, 4.0 * r0))
    assert ring.sigma0_range == pytest.approx((0.3 * r0, 1.8 * r0))
    assert solve(ring, [0.0], 400).mass0 == pytest.approx(ring_cfg["ring"]["mass"], rel=1e-9)


def test_command_line(tmp_path, capsys):
    """The command line prints the lost fractions at each time and writes the netCDF file in
    physical units (Sigma in g/cm^2, t in yr and in orbits)."""
    out = tmp_path / "disc1d.nc"
    assert viscous1d.main(["params/reference.yaml", "--times", "20,100", "--cells", "200", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "lost in" in text and "lost out" in text
    with xr.open_dataset(out) as ds:
        assert ds.t_run.values.tolist() == pytest.approx([20.0, 100.0])
        assert ds.t.values.tolist() == pytest.approx([237.2, 1186.0], rel=1e-3)
        assert ds.sigma.attrs["units"] == "g/cm^2" and ds.sigma.shape == (2, 200)
        assert float(ds.mass_in[-1] + ds.mass_out[-1] + ds.mass[-1]) == pytest.approx(0.01, rel=1e-12)


@pytest.mark.parametrize("kwargs, field", [({"r_in": 2.0, "r_out": 1.0}, "r_in"), ({"r_in": 0.0}, "r_in"),
                                           ({"inner": "open"}, "inner"), ({"outer": "free"}, "outer"),
                                           ({"nu": -1.0}, "nu")])
def test_bad_problem_names_the_field(kwargs, field):
    """A domain with r_in >= r_out or r_in <= 0, an unknown edge type or a negative nu is refused
    with the field named."""
    with pytest.raises(ValueError, match=f"^{field}:"):
        dataclasses.replace(DISC, **kwargs)


def test_bad_solver_and_command_line_input(capsys):
    """Cells < 2, descending or negative times, no steps, a negative nu factor: errors naming the field;
    on the command line an exit with status 2 and the option named."""
    with pytest.raises(ValueError, match="^n_cells:"):
        solve(DISC, [1.0], -5)
    with pytest.raises(ValueError, match="^times:"):
        solve(DISC, [2.0, 1.0], 100)
    with pytest.raises(ValueError, match="^times:"):
        solve(DISC, [-1.0], 100)
    with pytest.raises(ValueError, match="^n_steps:"):
        solve(DISC, [1.0], 100, n_steps=0)
    with pytest.raises(ValueError, match="^nu_factor:"):
        viscous1d.problem_from_config(config.load_config("params/reference.yaml"), nu_factor=-1.0)
    for args, option in ((["--cells", "-3"], "--cells"), (["--inner", "open"], "--inner"),
                         (["--times", "20,x"], "--times")):
        with pytest.raises(SystemExit) as exc:
            viscous1d.main(["params/reference.yaml", "--times", "20", *args])
        assert exc.value.code == 2 and option in capsys.readouterr().err


def test_radial_nu_profile():
    """nu may be a callable nu(r): a constant one gives the constant-nu solution bit for bit, and
    a disc whose nu doubles inside 2 AU loses more through its inner edge than the constant-nu
    disc and less than one with 2 nu everywhere."""
    from sphcore import viscous1d as v1
    cfg = config.validate({"name": "nu_r", "disc": {"n_particles": 1000}, "planets": [], "output": {"t_ref_radius": 5.2}})
    base = v1.problem_from_config(cfg)
    times = v1.code_times(cfg, [20.0])
    ref = v1.solve(base, times, n_cells=200)
    same = v1.solve(dataclasses.replace(base, nu=lambda r: np.full(r.shape, base.nu)), times, n_cells=200)
    assert np.array_equal(ref.sigma, same.sigma) and ref.mass_in[0] == same.mass_in[0]
    inner2 = v1.solve(dataclasses.replace(base, nu=lambda r: base.nu * np.where(r < 2.0, 2.0, 1.0)), times, n_cells=200)
    double = v1.solve(dataclasses.replace(base, nu=2.0 * base.nu), times, n_cells=200)
    assert ref.mass_in[0] < inner2.mass_in[0] < double.mass_in[0]
    with pytest.raises(ValueError, match="nu:"):
        v1.solve(dataclasses.replace(base, nu=lambda r: -np.ones(r.shape)), times, n_cells=20)
