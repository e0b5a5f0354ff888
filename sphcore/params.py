"""The run's parameters in code units, derived once from the validated configuration.

`RunParams.from_config(cfg)` converts the physical-unit tree of `config.validate` (AU, yr, Msun,
Mjup, cm^2/s) to code units (G = 1, AU, Msun, yr/2pi; `units.py`) and freezes it. The step and
the physics read only this record, never the configuration tree; the configuration itself is
kept by the run for restart files (`io.config_to_attr`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import config as config_mod, units
from .initial import MassLaw, buffer_extent, mass_law, power_law_sigma0
from .mfm.hydro import MfmParams
from .physics.splitting import Split
from .physics.viscosity import ViscositySwitches, switches_from_config


@dataclass(frozen=True)
class PlanetParams:
    """One planet as configured (`config.PLANET_DEFAULTS`), mass in code units."""
    mass: float              # initial (and, for accretion 'fixed', constant) mass [Msun]
    a: float                 # initial semi-major axis [AU]
    e: float                 # initial eccentricity
    phase: float             # initial azimuth [rad]
    orbit: str               # 'fixed' (prescribed Kepler orbit) or 'free' (integrated)
    accretion: str           # 'fixed', 'growing' or 'none'
    accretion_radius: float  # accretion zone [Roche radii]


@dataclass(frozen=True)
class Integrator:
    """Timestep criteria and the choice of integrator (`config.DEFAULTS['integrator']`)."""
    courant: float
    force: float
    viscous: float
    safety: float
    body_steps_per_orbit: int
    dt_floor: float          # [code time]
    individual: bool
    max_levels: int


@dataclass(frozen=True)
class Damping:
    """Wave-damping zones inside the disc edges (`physics/damping.py`); None when off."""
    r_in: float              # inner disc edge [AU] (disc.r_in)
    w_in: float              # width of the inner zone [AU]; 0: none
    r_out: float             # outer disc edge [AU] (disc.r_out)
    w_out: float             # width of the outer zone [AU]; 0: none
    time: float              # damping timescale [local Kepler periods]
    mean: bool = False       # relax to the current azimuthal mean (disc.damping_target: mean), else to the start
    keplerian: bool = False  # interpolate the target's v_phi / v_K between bins (disc.damping_interpolation)


@dataclass(frozen=True)
class Edges:
    """The disc's boundary conditions where it has held annuli (`physics/buffers.py`;
    disc.inner_edge, outer_edge); None without annuli."""
    inner: str               # the mode of each edge (config.EDGE_MODES); 'free': no annulus there
    outer: str
    torque_in: bool          # the annulus passes the viscous stress to the disc (held, follow)
    torque_out: bool
    follow_in: bool          # the annulus's Sigma follows the disc's edge annulus (follow, outflow)
    follow_out: bool
    conveyor_in: bool        # the annulus moves with the edge's mean radial flow, gas crossing the edge joins it
    conveyor_out: bool
    r_in: float              # the disc's edges [AU] (disc.r_in, r_out)
    r_out: float
    window_in: float         # width [AU] of the disc's edge annulus that the held Sigma follows: the held
    window_out: float        # annulus's own width, `disc.buffer` initial smoothing lengths at the edge
    law: MassLaw             # the held particles' mass law(b_r) and Sigma_0 r^-slope their Sigma at a scale of 1
    sigma0: float
    slope: float

    @property
    def any_follow(self):
        return self.follow_in or self.follow_out

    @property
    def any_conveyor(self):
        return self.conveyor_in or self.conveyor_out

    @property
    def far_in(self):
        """The inner annulus's far side [AU] (where a conveyor drops its particles)."""
        return self.r_in - self.window_in

    @property
    def far_out(self):
        return self.r_out + self.window_out

    @property
    def stress_mask(self):
        """Some held particles pass no viscous stress (a zero_torque or outflow edge)."""
        return (self.inner != "free" and not self.torque_in) or (self.outer != "free" and not self.torque_out)


def law_from_config(c: dict) -> MassLaw:
    """The disc particles' `initial.MassLaw` (disc.max_h_over_H; 0: equal masses)."""
    d = c["disc"]
    return mass_law(d["n_particles"], d["r_in"], d["r_out"], d["mass"], d["sigma_slope"], c["sph"]["n_neighbours"],
                    c["eos"]["h_over_r"], d["max_h_over_H"])


def edges_from_config(c: dict) -> Edges | None:
    """The `Edges` of a disc run with held annuli (disc.buffer > 0), else None."""
    d = c["disc"]
    if c["setup"] != "disc" or d["buffer"] <= 0.0 or (d["inner_edge"] == "free" and d["outer_edge"] == "free"):
        return None
    n, nnb = d["n_particles"], c["sph"]["n_neighbours"]
    law = law_from_config(c)
    lo, hi = buffer_extent(n, d["r_in"], d["r_out"], d["mass"], d["sigma_slope"], nnb, d["buffer"], law=law)
    return Edges(inner=d["inner_edge"], outer=d["outer_edge"],
                 torque_in=d["inner_edge"] in ("held", "follow"), torque_out=d["outer_edge"] in ("held", "follow"),
                 follow_in=d["inner_edge"] in ("follow", "outflow"), follow_out=d["outer_edge"] in ("follow", "outflow"),
                 conveyor_in=d["inner_edge"] == "conveyor", conveyor_out=d["outer_edge"] == "conveyor",
                 r_in=d["r_in"], r_out=d["r_out"], window_in=d["r_in"] - lo, window_out=hi - d["r_out"],
                 law=law, sigma0=power_law_sigma0(d["mass"], d["r_in"], d["r_out"], d["sigma_slope"]),
                 slope=d["sigma_slope"])


def edge_buffers(d: dict) -> tuple:
    """(inner, outer): the width of the held annulus beyond each edge [initial smoothing lengths]:
    disc.buffer, or 0 at a free edge."""
    return tuple(0.0 if d[edge] == "free" else d["buffer"] for edge in ("inner_edge", "outer_edge"))


def removal_radius(mode: str, edge: float, far_side: float) -> float:
    """Where a disc particle leaves the run at an edge: at the far side of a held annulus that
    passes the viscous stress (held, follow: the disc continues into it), else at the edge
    itself (free; zero_torque, outflow and conveyor, whose annulus only stands in for the gas beyond)."""
    return far_side if mode in ("held", "follow") else edge


@dataclass(frozen=True)
class Output:
    """Output cadence, all times in code units."""
    time_unit: float         # one output time unit [code time]
    time_unit_name: str      # 'orbits', 'yr' or 's'
    record_every: float
    profile_every: float
    checkpoint_every: float
    progress_every: float    # [s of wall time]
    map_times: tuple         # [code time], ascending
    map_pixels: int
    map_extent: tuple        # (x0, x1, y0, y1) [AU]
    r_edges: np.ndarray      # radial bin edges of the profiles [AU] (read-only)


@dataclass(frozen=True)
class RunParams:
    """Everything the step needs, in code units (module docstring)."""
    setup: str
    m_star: float
    h_over_r: float
    visc: ViscositySwitches  # the viscous terms and their coefficients (physics/viscosity.py)
    nu: float                # kinematic shear viscosity [code]
    summation: bool          # summation density (else the continuity equation)
    wendland: bool           # the Wendland C4 kernel (else M4)
    iad: bool                # the IAD0 pressure gradient (else the kernel gradient)
    n_neighbours: float
    h_max: float
    sort_every: int          # global steps: evaluations per Hilbert sort (individual steps: every cycle)
    single: bool             # float32 pair arithmetic in the SPH passes (sph/single.py)
    gas_softening: float     # planet potential softening felt by gas [Roche radii]
    delta: float             # softening of the gas force on a free planet [AU]
    planets: tuple           # PlanetParams, one per planet
    feels_gas: np.ndarray    # per body (star first): integrated, feels the gas (read-only)
    r_in: float              # open boundaries [AU]: where particles are removed
    r_out: float
    edge_in: float           # where the disc's mass counts as lost [AU]: r_in, r_out, or with held
    edge_out: float          # annuli (disc.buffer) the boundaries on their disc side
    integrator: Integrator
    output: Output
    damping: Damping | None  # wave-damping zones (disc only)
    equilibrium_start: str   # 'none', 'particle' or 'binned' (disc.equilibrium_start)
    mfm: MfmParams | None = None  # the MFM scheme family (mfm.enabled) in place of the SPH force terms
    indirect: bool = False   # the indirect term of the star-centred frame (gravity.indirect; fixed planets only)
    edges: Edges | None = None   # the disc's boundary conditions where it has held annuli
    split: Split | None = None   # particle splitting (disc.split_h_over_H > 0; physics/splitting.py)

    @property
    def n_planets(self):
        return len(self.planets)

    @property
    def star_free(self):
        return bool(self.feels_gas[0])

    @property
    def cs2_coeff(self):
        """(H/r)^2 G M_star: c_s^2 = cs2_coeff / r for the locally isothermal disc."""
        return self.h_over_r ** 2 * self.m_star

    @classmethod
    def from_config(cls, c: dict) -> "RunParams":
        vis = c["viscosity"]
        nu = units.nu_cgs_to_code(vis["nu"])
        switches = switches_from_config(vis, nu)
        planets = tuple(PlanetParams(mass=p["mass"] * units.MJUP_MSUN, a=p["a"], e=p["e"], phase=p["phase"],
                                     orbit=p["orbit"], accretion=p["accretion"],
                                     accretion_radius=p["accretion_radius"]) for p in c["planets"])
        star_free = any(p.orbit == "free" for p in planets)
        feels_gas = np.array([star_free] + [p.orbit == "free" for p in planets])
        feels_gas.flags.writeable = False
        if c["setup"] == "disc":
            d = c["disc"]
            r_in, r_out = d["boundary_in"] or d["r_in"], d["boundary_out"] or d["r_out"]
            edge_in, edge_out = r_in, r_out
            output = _output(c, r_in, r_out)   # profiles, maps: the disc's own range
            if d["buffer"] > 0.0:   # where particles leave at each edge (`removal_radius`, `physics/buffers.py`)
                lo, hi = buffer_extent(d["n_particles"], d["r_in"], d["r_out"], d["mass"], d["sigma_slope"],
                                       c["sph"]["n_neighbours"], *edge_buffers(d), law=law_from_config(c))
                r_in, r_out = removal_radius(d["inner_edge"], r_in, lo), removal_radius(d["outer_edge"], r_out, hi)
        else:
            r0 = c["ring"]["r0"]
            r_in, r_out = c["ring"]["r_in"] * r0, c["ring"]["r_out"] * r0
            edge_in, edge_out = r_in, r_out
            output = _output(c, r_in, r_out)
        it = c["integrator"]
        integ = Integrator(courant=it["courant"], force=it["force"], viscous=it["viscous"], safety=it["safety"],
                           body_steps_per_orbit=it["body_steps_per_orbit"],
                           dt_floor=units.years_to_code(it["dt_floor"]), individual=it["individual"],
                           max_levels=it["max_levels"])
        damping = None
        if c["setup"] == "disc" and (c["disc"]["damping_in"] > 0.0 or c["disc"]["damping_out"] > 0.0):
            d = c["disc"]
            damping = Damping(r_in=d["r_in"], w_in=d["damping_in"], r_out=d["r_out"], w_out=d["damping_out"],
                              time=d["damping_time"], mean=d["damping_target"] == "mean",
                              keplerian=d["damping_interpolation"] == "keplerian")
        return cls(setup=c["setup"], m_star=c["star_mass"], h_over_r=c["eos"]["h_over_r"], visc=switches, nu=nu,
                   summation=c["sph"]["density"] == "summation", wendland=c["sph"]["kernel"] == "wendland_c4",
                   iad=c["sph"]["gradient"] == "iad0",
                   n_neighbours=float(c["sph"]["n_neighbours"]),
                   h_max=float(c["sph"]["h_max"]), sort_every=int(c["sph"]["sort_every"]),
                   single=c["sph"]["pair_precision"] == "float32", gas_softening=c["gravity"]["gas_softening"],
                   delta=c["gravity"]["delta"], planets=planets, feels_gas=feels_gas, r_in=r_in, r_out=r_out,
                   edge_in=edge_in, edge_out=edge_out, integrator=integ, output=output, damping=damping,
                   equilibrium_start=c["disc"]["equilibrium_start"] if c["setup"] == "disc" else "none",
                   mfm=MfmParams(slope_beta=c["mfm"]["slope_beta"], pair_overshoot=c["mfm"]["pair_overshoot"],
                                 exact=c["mfm"]["riemann"] == "exact", central=c["mfm"]["faces"] == "central",
                                 edge_central=c["mfm"]["edge_faces"] == "central",
                                 single=c["mfm"]["pair_precision"] == "float32")
                   if c["mfm"]["enabled"] else None,
                   indirect=c["gravity"]["indirect"], edges=edges_from_config(c), split=_split(c))


def _split(c):
    """The `Split` of a disc run with disc.split_h_over_H > 0, else None."""
    d = c["disc"]
    if c["setup"] != "disc" or d["split_h_over_H"] <= 0.0:
        return None
    return Split(h_over_H=d["split_h_over_H"], m_min=d["split_mass_min"] * d["mass"] / d["n_particles"],
                 h_over_r=c["eos"]["h_over_r"])


def _time_unit(c):
    out = c["output"]
    unit = out["time_unit"]
    if unit == "yr":
        return units.YR_CODE
    if unit == "s":
        return units.seconds_to_code(1.0)
    m_star = c["star_mass"]
    if out["t_ref_radius"] > 0:
        r_ref, m_tot = out["t_ref_radius"], m_star
    elif c["setup"] == "ring":
        r_ref, m_tot = c["ring"]["r0"], m_star
    elif c["planets"]:
        r_ref = c["planets"][0]["a"]
        m_tot = m_star + c["planets"][0]["mass"] * units.MJUP_MSUN
    else:
        raise config_mod.ConfigError("output.t_ref_radius: needed for time_unit 'orbits' without planets")
    return units.orbital_period(r_ref, m_tot)


def _output(c, r_in, r_out):
    out = c["output"]
    u = _time_unit(c)
    r_lo = out["profile_r_min"] or r_in
    r_hi = out["profile_r_max"] or r_out
    r_edges = np.linspace(r_lo, r_hi, out["profile_bins"] + 1)
    r_edges.flags.writeable = False
    half = r_out if c["setup"] == "disc" else min(r_out, 2.5 * c["ring"]["r0"])
    return Output(time_unit=u, time_unit_name=out["time_unit"], record_every=out["record_every"] * u,
                  profile_every=out["profile_every"] * u, checkpoint_every=out["checkpoint_every"] * u,
                  progress_every=out["progress_every"], map_times=tuple(t * u for t in sorted(out["map_times"])),
                  map_pixels=out["map_pixels"], map_extent=(-half, half, -half, half), r_edges=r_edges)
