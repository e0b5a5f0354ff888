"""The disc's mass budget with every boundary condition of its edges (`disc.inner_edge`,
`outer_edge`; `physics/buffers.py`, `physics/sinks.py`):

    disc (its own particles between the boundaries) + beyond_in + beyond_out (its particles past
    a boundary, on their way through a held annulus) + accreted + lost_inner + lost_outer
    = mass_initial (the disc's own initial mass),

with the held annuli's particles in none of the terms: they are no part of the disc, and at a
follow or outflow edge their masses change with the disc's edge annulus.

One run per mode (module-scoped fixture), each a 3-5 AU disc of 1,200 particles, 40 neighbours,
individual steps, a viscosity of 1e17-3e17 cm^2/s that spreads it through both boundaries
within the run (checked: mass is removed at both; measured 1.5-33 % of the disc through each).
The planet-free free, held, zero_torque and outflow discs lose mass at their edges; a follow
edge passes the disc's flow, which without a planet stayed inside the annuli's far sides for
800 steps (measured), so its disc has a 5 Mjup planet on a fixed orbit at 4 AU that pushes gas
out through both annuli and accretes (accreted > 0). The held edge's annulus is 1 smoothing
length wide (with the default 2.5 nothing left in 400 steps, measured). The file takes 7-10 s
of CPU with a warm numba cache (measured).

Tolerance of the budget: 1e-12 relative. Its terms are sums of the remaining ~1e3 particle
masses and the ledger's running sums over a few hundred removals; each addition rounds by at
most 2^-53 = 1.1e-16 of the running total, so the round-off is below ~1.5e3 * 1.1e-16 = 2e-13
(measured: at most 1.9e-15), while one particle booked in the wrong place (1/1200 of the disc)
would change it by 8e-4 and the held annuli's mass (0.41-0.87 of the disc's here) by far more.
"""
import numpy as np
import pytest

from sphcore.config import validate
from sphcore.simulation import Simulation

TOLERANCE = 1e-12
# the quiet scheme's zone widths (0.2 and 1.0 AU) on this 2 AU wide disc for both schemes
DISC = {"n_particles": 1200, "r_in": 3.0, "r_out": 5.0, "mass": 0.01, "damping_in": 0.2, "damping_out": 1.0}
PLANET = {"mass": 5.0, "a": 4.0, "orbit": "fixed", "accretion": "fixed"}


def edges(mode, **more):
    return {"inner_edge": mode, "outer_edge": mode, **more}


# mode: (scheme, disc settings, nu [cm^2/s], planets, steps)
MODES = {
    "free": ("quiet", {"buffer": 0.0}, 1e17, [], 100),
    "held": ("quiet", edges("held", buffer=1.0, damping_target="mean"), 3e17, [], 400),
    "zero_torque": ("mfm", edges("zero_torque", damping_target="mean"), 1e17, [], 100),
    "follow": ("mfm", edges("follow", damping_target="mean"), 1e17, [PLANET], 300),
    "outflow": ("mfm", edges("outflow", damping_target="mean"), 1e17, [], 100),
}


class Removals:
    """The mass that left the run per channel, summed from the removal codes
    (sim.hooks.on_removal: 1 inner boundary, 2 outer, 2 + k accreted by planet k), and whether
    a held particle was ever among them."""

    def __init__(self, sim):
        self.inner = self.outer = self.accreted = 0.0
        self.held_removed = False
        sim.hooks.on_removal.append(self)

    def __call__(self, sim, code):
        m = sim.gas.m
        self.inner += float(m[code == 1].sum())
        self.outer += float(m[code == 2].sum())
        self.accreted += float(m[code > 2].sum())
        if sim.gas.buffer is not None and np.any(code[sim.gas.buffer != 0]):
            self.held_removed = True


def held(sim):
    """(pid, m) of the held particles in the order of their ids (empty without annuli)."""
    g = sim.gas
    if g.buffer is None:
        return np.empty(0, dtype=g.pid.dtype), np.empty(0)
    rows = np.flatnonzero(g.buffer != 0)
    rows = rows[np.argsort(g.pid[rows])]
    return g.pid[rows], g.m[rows]


@pytest.fixture(scope="module", params=list(MODES))
def run(request):
    mode = request.param
    scheme, disc, nu, planets, steps = MODES[mode]
    user = {"name": f"budget_{mode}", "scheme": scheme, "disc": {**DISC, **disc}, "sph": {"n_neighbours": 40},
            "viscosity": {"nu": nu}, "planets": planets, "integrator": {"individual": True},
            "output": {"t_ref_radius": 4.0, "progress_every": 1e9, "record_every": 1e9, "profile_every": 1e9,
                       "checkpoint_every": 1e9}}
    sim = Simulation.from_config(validate(user), log=lambda m: None)
    n_disc_start = sim.gas.n_disc
    pids_start, _ = held(sim)
    held_mass = [float(held(sim)[1].sum())]   # summed in id order: unchanged masses, the same sum
    removals = Removals(sim)
    for _ in range(steps):
        sim.step()
        held_mass.append(float(held(sim)[1].sum()))
    return dict(mode=mode, sim=sim, removals=removals, held_mass=np.array(held_mass), n_disc_start=n_disc_start,
                held_pids_kept=np.array_equal(held(sim)[0], pids_start), planets=bool(planets))


def budget(sim):
    """(disc + beyond_in + beyond_out + accreted + lost_inner + lost_outer) / mass_initial - 1."""
    disc, beyond_in, beyond_out = sim.mass_split()
    led = sim.ledger
    accounted = disc + beyond_in + beyond_out + float(sim.bodies.accreted[1:].sum()) + led.lost_inner + led.lost_outer
    return accounted / sim.mass_initial - 1.0


def test_mass_budget_closes(run):
    """disc + beyond_in + beyond_out + accreted + lost_inner + lost_outer = mass_initial to 1e-12
    relative (module docstring), after mass has left through both boundaries (and, in the run
    with a planet, into it); the records' form, with what is beyond a boundary counted as lost
    (`Recorder.record`), closes likewise."""
    sim = run["sim"]
    led = sim.ledger
    assert led.lost_inner > 0.0 and led.lost_outer > 0.0, (run["mode"], led.lost_inner, led.lost_outer)
    if run["planets"]:
        assert sim.bodies.accreted[1] > 0.0
    assert abs(budget(sim)) < TOLERANCE, (run["mode"], budget(sim))
    sim.recorder.record(sim)
    rec = sim.recorder.records
    recorded = rec["disc_mass"][-1] + rec["lost_inner"][-1] + rec["lost_outer"][-1] + float(np.sum(rec["accreted"][-1]))
    assert abs(recorded / sim.mass_initial - 1.0) < TOLERANCE


def test_initial_mass_is_the_discs_own(run):
    """mass_initial is the mass of the disc's own particles at the start, n_disc disc.mass /
    n_particles (equal masses; to 1e-12), without the held annuli's: disc.mass itself at a free
    edge; with annuli the lattice's rings that straddle the edges shift the disc's own count
    (1,131 and 1,223 particles of 1,200 with annuli of 1 and 2.5 smoothing lengths, measured)."""
    sim = run["sim"]
    m_each = DISC["mass"] / DISC["n_particles"]
    assert abs(sim.mass_initial / (run["n_disc_start"] * m_each) - 1.0) < TOLERANCE
    if run["mode"] == "free":
        assert run["n_disc_start"] == DISC["n_particles"]
    else:
        assert run["held_mass"][0] > 0.1 * sim.mass_initial
        assert abs(run["n_disc_start"] / DISC["n_particles"] - 1.0) < 0.1


def test_held_particles_are_not_counted(run):
    """The budget's masses are the disc's own particles' (disc + beyond_in + beyond_out = the
    mass of the particles with gas.buffer == 0, to 1e-12); the held particles stay (none is ever
    removed, the same ones at the end) and a budget over every particle's mass would be off by
    their mass, a tenth of the disc's or more. At a follow or outflow edge that mass changes
    with the disc's edge (by more than 1 % over the run), at a held or zero_torque edge not at
    all."""
    sim = run["sim"]
    g = sim.gas
    disc, beyond_in, beyond_out = sim.mass_split()
    own = float(g.m.sum()) if g.buffer is None else float(g.m[g.buffer == 0].sum())
    assert abs((disc + beyond_in + beyond_out) / own - 1.0) < TOLERANCE
    assert not run["removals"].held_removed
    assert run["held_pids_kept"]
    held_mass = run["held_mass"]   # after each step
    if run["mode"] == "free":
        assert g.buffer is None or not np.any(g.buffer)
        return
    assert held_mass[-1] > 0.1 * sim.mass_initial
    budget_over_every_particle = budget(sim) + held_mass[-1] / sim.mass_initial
    assert abs(budget_over_every_particle) > 0.1
    if run["mode"] in ("follow", "outflow"):
        assert np.ptp(held_mass) > 0.01 * held_mass[0], (run["mode"], held_mass.min(), held_mass.max())
    else:   # held, zero_torque: the annuli keep their masses
        assert np.all(held_mass == held_mass[0])


def test_ledger_holds_what_left(run):
    """lost_inner, lost_outer and the planets' accreted mass equal the masses of the particles
    removed with each code (summed from the removal hook), to 1e-12 of the initial mass."""
    sim, rem = run["sim"], run["removals"]
    m0 = sim.mass_initial
    assert abs(sim.ledger.lost_inner - rem.inner) < TOLERANCE * m0
    assert abs(sim.ledger.lost_outer - rem.outer) < TOLERANCE * m0
    assert abs(float(sim.bodies.accreted[1:].sum()) - rem.accreted) < TOLERANCE * m0
