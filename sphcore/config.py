"""Run parameters: defaults declared once, validation that names the field, conversion to code units.

A run is described by a YAML file in physical units (AU, yr, Msun, Mjup, cm^2/s). `load_config`
merges it over DEFAULTS, refuses unknown keys, wrong types and unphysical values with a
`ConfigError` naming the field (e.g. ``planets[0].a``), before any work starts.
"""
from __future__ import annotations

import copy
import math
import numbers
import re

import yaml


class ConfigError(ValueError):
    """A parameter file or value that cannot describe a run; the message names the field."""


# The boundary conditions of a disc edge (`physics/buffers.py`), the first the default.
EDGE_MODES = ("held", "free", "zero_torque", "follow", "outflow", "conveyor")

# Each leaf: (default, type, comment). Types: float, int, bool, str, or a tuple of allowed strings.
DEFAULTS = {
    "name": ("run", str, "run name, used for output files"),
    "scheme": (("quiet", "paper", "mfm"), str, "preset of the method switches (SCHEMES) under the file's own "
                                               "values: quiet (the default), paper (the paper's exact scheme) or mfm "
                                               "(the meshless finite-mass hydrodynamics with open outflow edges and "
                                               "mean-target damping zones 1 AU wide)"),
    "setup": (("disc", "ring"), str, "initial condition: protoplanetary disc or viscous ring"),
    "star_mass": (1.0, float, "central star mass [Msun]"),
    "disc": {
        "r_in": (1.0, float, "inner (open) boundary and inner edge of the initial disc [AU]"),
        "r_out": (10.0, float, "outer (open) boundary and outer edge of the initial disc [AU]"),
        "mass": (0.01, float, "initial disc mass [Msun]"),
        "boundary_in": (0.0, float, "inner open boundary [AU]; 0: r_in (the paper's choice)"),
        "boundary_out": (0.0, float, "outer open boundary [AU]; 0: r_out (the paper's choice)"),
        "sigma_slope": (0.75, float, "p in Sigma ~ r^-p"),
        "n_particles": (300000, int, "number of SPH particles at t = 0"),
        "pressure_corrected": (False, bool, "v_phi with the pressure gradient instead of v_kep"),
        "seed": (1, int, "seed of the ring phases of the initial lattice"),
        "equilibrium_start": (("none", "particle", "binned"), str,
                              "v_phi^2 = -r a_r from an SPH evaluation at t = 0 (per particle or in radial bins); "
                              "none: the analytic v_phi"),
        "damping_in": (0.0, float, "width [AU] of the wave-damping zone inside the inner disc edge; 0: none"),
        "damping_out": (0.0, float, "width [AU] of the wave-damping zone inside the outer disc edge; 0: none"),
        "damping_time": (0.1, float, "damping timescale of the zones [local Kepler periods]"),
        "buffer": (0.0, float, "width of held annuli beyond both open boundaries (the disc continued on circular "
                               "orbits, so the boundaries are no free edges), in initial smoothing lengths at the "
                               "edge (the kernel's support is 2); 0: none"),
        "max_h_over_H": (0.0, float, "largest initial h/H (h the smoothing length, H the scale height): inside the "
                                     "radius where equal-mass particles would exceed it the particles are lighter, "
                                     "m ~ r^(2 - sigma_slope), so h/H stays at it (initial.mass_law); 0: equal "
                                     "masses (the paper's)"),
        "inner_edge": (EDGE_MODES, str, "the inner boundary's condition (docs/physics.md, \"Boundaries\"): held annuli "
                                        "at Sigma_0 that pass the viscous torque (held), none (free, the paper's), "
                                        "held annuli at Sigma_0 that pass no viscous stress (zero_torque), held annuli "
                                        "whose Sigma follows the disc's edge annulus (follow), or both (outflow: the "
                                        "zero-torque open edge), or held annuli that pass no viscous stress and move with the disc's "
                                        "mean radial flow at the edge, which the gas crossing the edge joins (conveyor); all "
                                        "but free need disc.buffer > 0 (0: both edges free)"),
        "outer_edge": (EDGE_MODES, str, "the outer boundary's condition (as disc.inner_edge)"),
        "damping_target": (("initial", "mean"), str, "what the damping zones relax the velocity to: the starting "
                                                      "state's v_phi,0(r) and v_r = 0 (initial), or the current azimuthal "
                                                      "mean of v_r and v_phi in each radial bin (mean: damps the waves "
                                                      "and passes the mean flow)"),
        "split_h_over_H": (0.0, float, "particle splitting (physics/splitting.py): after each step a disc particle "
                                       "whose h/H exceeds this is split into two of half its mass, side by side "
                                       "along its orbit (the drained inner disc keeps its resolution); 0: never"),
        "split_mass_min": (0.125, float, "the lightest half a split may make, in units of the initial mean particle "
                                         "mass disc.mass / disc.n_particles (at most 1/this as many particles per "
                                         "unit mass)"),
        "damping_interpolation": (("linear", "keplerian"), str,
                                  "how the zones' target v_phi is interpolated between its radial bins: linear in "
                                  "v_phi (the chord lies above the convex v_K ~ r^-1/2 by ~(3/32)(dr/r)^2 v_K "
                                  "between bin centres dr apart, which spins the zone up: with damping_time 0.1 a "
                                  "torque of order the viscous couple) or linear in v_phi/v_K (exact for a "
                                  "Keplerian profile)"),
    },
    "ring": {
        "r0": (0.04, float, "radius of the initial ring peak R0 [AU]"),
        "tau0": (0.02, float, "dimensionless time 12 nu t0 / R0^2 of the initial profile"),
        "x_min": (0.3, float, "inner edge of the initial particle distribution [R0]"),
        "x_max": (1.8, float, "outer edge of the initial particle distribution [R0]"),
        "r_in": (0.05, float, "inner open boundary [R0]"),
        "r_out": (4.0, float, "outer open boundary [R0]"),
        "mass": (1.0e-6, float, "ring mass [Msun] (no self-gravity: sets the Sigma scale only)"),
        "n_particles": (20000, int, "number of SPH particles at t = 0"),
        "seed": (1, int, "seed of the ring phases of the initial lattice"),
    },
    "eos": {
        "h_over_r": (0.05, float, "disc aspect ratio H/r = 1/Mach; cs = (H/r) v_kep(r)"),
    },
    "viscosity": {
        "nu": (1.0e15, float, "constant kinematic shear viscosity [cm^2/s]; 0 skips the stress pass"),
        "bulk": (True, bool, "artificial bulk viscosity (paper eqs. 19-21)"),
        "bulk_f": (0.5, float, "f of the bulk viscosity coefficient zeta_ij (eq. 20)"),
        "xsph": (True, bool, "XSPH velocity smoothing for the drift (eq. 22)"),
        "xsph_x": (0.5, float, "x of XSPH (eq. 22)"),
        "mg": (False, bool, "Monaghan-Gingold artificial viscosity (comparison runs only)"),
        "mg_alpha": (0.0, float, "alpha of the Monaghan-Gingold viscosity"),
        "mg_beta": (1.0, float, "beta of the Monaghan-Gingold viscosity"),
        "shear_form": (("flebbe", "pairwise"), str, "physical shear viscosity: Flebbe's stress tensor (the paper's) "
                                                  "or a central pairwise form with the same nu (Monaghan 2005)"),
        "rav": (False, bool, "artificial viscosity on reconstructed (limited, linearly exact) velocity jumps "
                             "(Rosswog 2015)"),
        "rav_alpha": (1.0, float, "alpha of the reconstructed-jump viscosity"),
        "rav_beta": (2.0, float, "beta of the reconstructed-jump viscosity"),
        "rav_limiter": (("vanleer", "minmod", "none"), str, "slope limiter of the velocity reconstruction"),
        "rav_eta_crit": (0.0, float, "r_ij/h_ij below which the reconstruction fades out (Rosswog 2015); 0: off"),
    },
    "sph": {
        "n_neighbours": (100, int, "target number of neighbours inside 2h"),
        "density": (("summation", "continuity"), str, "Sigma = sum_j m_j W_ij, or integrate dSigma/dt (docs/physics.md)"),
        "h_max": (1.0, float, "cap on the smoothing length [AU] (isolated particles)"),
        "kernel": (("m4", "wendland_c4"), str, "SPH kernel, support 2h: cubic B-spline (the paper's) or Wendland C4 "
                                               "(C4 at 1.49 N_nb has M4's resolution at N_nb)"),
        "gradient": (("standard", "iad0"), str, "pressure gradient: the standard kernel gradient (the paper's) or the "
                                                "conservative integral approach IAD0 (Garcia-Senz et al. 2012)"),
        "sort_every": (4, int, "global steps: sort the particles along the Hilbert curve at every this many "
                               "evaluations (1: every one; the leaves barely spread in between); changes the "
                               "results at round-off only. Individual steps sort at every cycle start"),
        "pair_precision": (("float32", "float64"), str, "arithmetic of the SPH pair sums: float32 operands (positions "
                                                        "split in two floats) with per-run float32 sums and float64 row "
                                                        "sums, 1.4x faster per step, the same accuracy as float64 "
                                                        "(docs/performance.md); the state stays float64. With "
                                                        "mfm.enabled: float64 (the density pass; the MFM passes "
                                                        "have mfm.pair_precision)"),
    },
    "mfm": {
        "enabled": (False, bool, "meshless finite-mass Godunov hydrodynamics (Hopkins 2015; sphcore/mfm) in place of "
                                 "the SPH pressure and viscosity terms: an isothermal Riemann solver (mfm.riemann) at the "
                                 "effective faces, Navier-Stokes shear stress with viscosity.nu through the same faces; "
                                 "needs viscosity.bulk, xsph, mg, rav off, shear_form flebbe, sph.gradient standard"),
        "slope_beta": (1.0, float, "beta of the per-particle slope limiter of the reconstruction (>= 1 keeps the face "
                                   "values within the neighbours' range; larger limits more)"),
        "pair_overshoot": (0.5, float, "pairwise limiter: a face value may leave the range of its pair's two values by "
                                       "this fraction of their difference"),
        "faces": (("effective", "central"), str, "face vectors: the effective faces A_ij of Hopkins (2015; linearly "
                                                 "consistent, not central) or their projection (A_ij . e_ij) e_ij on "
                                                 "the pair's separation (central: angular momentum conserved pairwise)"),
        "riemann": (("hllc", "exact"), str, "Riemann solver at the faces: isothermal HLLC (vectorised) or the exact "
                                            "isothermal solver (Newton iteration in ln Sigma*)"),
        "edge_faces": (("effective", "central"), str, "the faces between the disc and the held annulus of a zero-torque "
                                                      "edge (disc.inner_edge zero_torque, outflow): projected on the "
                                                      "pair's separation (central: their pressure exerts no torque "
                                                      "across the edge either) or as mfm.faces"),
        "pair_precision": (("float32", "float64"), str, "arithmetic of the MFM pair sums: float32 operands (positions "
                                                        "split in two floats, the velocity jump and HLLC in a "
                                                        "Galilean-invariant form) with per-run float32 sums and float64 "
                                                        "row sums, as sph.pair_precision (the gap against the grid the "
                                                        "same in two seeds at 0.90 of the CPU: docs/performance.md), "
                                                        "or float64; the per-particle work and the state stay float64"),
    },
    "planets": [],  # list of planet dicts, see PLANET_DEFAULTS
    "gravity": {
        "gas_softening": (0.1, float, "softening of the planet potential felt by gas [Roche radii]"),
        "delta": (0.01, float, "softening delta of the gas force on a free planet (eq. 23) [AU]"),
        "indirect": (False, bool, "with the star at the origin (fixed-orbit planets only): add to the gas the indirect "
                                  "term, minus the star's acceleration by the planets and the gas, as grid codes in "
                                  "the star's frame do; no effect once a planet is free (the star is integrated)"),
    },
    "integrator": {
        "courant": (0.3, float, "Courant factor: dt <= C h / (cs + |v_sig|)"),
        "force": (0.25, float, "force factor: dt <= C sqrt(h / |a|)"),
        "viscous": (0.25, float, "viscous factor: dt <= C h^2 / nu"),
        "safety": (1.0, float, "safety factor multiplying all three limits"),
        "body_steps_per_orbit": (500, int, "minimum steps per orbit of the innermost free body"),
        "dt_floor": (1.0e-9, float, "a timestep below this [yr] stops the run"),
        "individual": (False, bool, "individual power-of-two timesteps (docs/performance.md); false: one global step"),
        "max_levels": (8, int, "individual steps: rungs below the longest step at a synchronisation point"),
    },
    "output": {
        "time_unit": (("orbits", "yr", "s"), str, "unit of every time below and of --until"),
        "t_ref_radius": (0.0, float, "radius [AU] whose Kepler period is one 'orbit'; 0: first planet's a (ring: R0)"),
        "checkpoint_every": (10.0, float, "restart file interval [time_unit]"),
        "record_every": (0.05, float, "interval of scalar records (planets, disc mass) [time_unit]"),
        "profile_every": (1.0, float, "interval of azimuthal Sigma(r) profiles [time_unit]"),
        "profile_bins": (200, int, "number of radial bins of the profiles"),
        "profile_r_min": (0.0, float, "inner edge of the profile bins [AU]; 0: r_in of the boundary"),
        "profile_r_max": (0.0, float, "outer edge of the profile bins [AU]; 0: r_out of the boundary"),
        "map_times": ([], list, "times of Sigma maps (and particle snapshots) [time_unit]"),
        "map_pixels": (256, int, "pixels per side of the Sigma maps"),
        "progress_every": (10.0, float, "seconds of wall time between progress lines"),
        "lz_budget": (False, bool, "book where the angular momentum goes that the method does not conserve: the held "
                                   "annuli's resets, the damping zones, the non-central pair torques, the XSPH drift, "
                                   "the gas-planet gravity (state.Ledger; the held rows' forces are evaluated too, "
                                   "the run is unchanged); global steps only"),
    },
}

# The method presets: what `scheme` sets before the parameter file's own values (which win).
# paper: the paper's scheme exactly (M4, Flebbe shear stress, bulk viscosity + XSPH, open edges,
# v_phi as given). quiet: the same plus the artificial viscosity on reconstructed velocity jumps,
# wave-damping zones inside the disc edges, an equilibrium start and held annuli of 2.5 h beyond
# the open boundaries (docs/stability.md, "A quiet disc": the variant that came closest to a
# quiet disc, at 1.3x the cost per particle-step).
# mfm: the meshless finite-mass hydrodynamics (docs/stability.md, "A linearly consistent scheme:
# MFM"), the SPH dissipation terms off (the Riemann solver's upwinding takes their place), an
# equilibrium start, and open edges that pass the disc's viscous flow (docs/stability.md, "Open
# boundaries"): outflow annuli (held particles whose Sigma follows the disc's edge, no viscous
# stress across the edge, particles removed where they cross it) and damping zones that relax
# the velocities to their azimuthal mean, 1 AU wide inside each edge (the inner one over the
# disc's least resolved, noisiest AU).
SCHEMES = {
    "paper": {},
    "quiet": {"viscosity": {"rav": True},
              "disc": {"damping_in": 0.2, "damping_out": 1.0, "equilibrium_start": "binned", "buffer": 2.5}},
    "mfm": {"mfm": {"enabled": True}, "viscosity": {"bulk": False, "xsph": False}, "sph": {"pair_precision": "float64"},
            "disc": {"damping_in": 1.0, "damping_out": 1.0, "damping_target": "mean", "equilibrium_start": "binned",
                     "buffer": 2.5, "inner_edge": "outflow", "outer_edge": "outflow"}},
}

PLANET_DEFAULTS = {
    "mass": (1.0, float, "planet mass [Mjup]"),
    "a": (5.2, float, "initial semi-major axis [AU]"),
    "e": (0.0, float, "initial eccentricity (started at pericentre)"),
    "phase": (0.0, float, "initial azimuth [rad]"),
    "orbit": (("fixed", "free"), str, "fixed: prescribed Kepler orbit, no gas force; free: integrated"),
    "accretion": (("fixed", "growing", "none"), str, "fixed: remove, mass kept; growing: add mass and momentum; none"),
    "accretion_radius": (0.5, float, "particles closer than this many Roche radii are accreted"),
}

# Fields that change only outputs: a restart may change them, not the physics ones.
OUTPUT_ONLY_SECTIONS = ("output", "name")

MIN_PARTICLES = 100


def _default_of(spec):
    default = spec[0]
    return default[0] if isinstance(default, tuple) else copy.deepcopy(default)


def _defaults_tree(schema):
    out = {}
    for key, spec in schema.items():
        if isinstance(spec, dict):
            out[key] = _defaults_tree(spec)
        elif isinstance(spec, list):
            out[key] = []
        else:
            out[key] = _default_of(spec)
    return out


def _check_leaf(path, value, spec):
    default, typ, _ = spec
    if isinstance(default, tuple):
        if not isinstance(value, str) or value not in default:
            raise ConfigError(f"{path}: must be one of {list(default)}, got {value!r}")
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: must be true or false, got {value!r}")
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{path}: must be an integer, got {value!r}")
        return int(value)
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(f"{path}: must be a number, got {value!r}")
        try:
            value = float(value)
        except OverflowError:
            raise ConfigError(f"{path}: must be finite, got an integer beyond the float range") from None
        if not math.isfinite(value):
            raise ConfigError(f"{path}: must be finite, got {value!r}")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: must be a string, got {value!r}")
        return value
    if typ is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: must be a list, got {value!r}")
        return [_check_leaf(f"{path}[{i}]", v, (0.0, float, "")) for i, v in enumerate(value)]
    raise AssertionError(typ)


def _merge(path, user, schema):
    if not isinstance(user, dict):
        raise ConfigError(f"{path or 'parameters'}: must be a mapping, got {type(user).__name__}")
    out = _defaults_tree(schema)
    for key, value in user.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in schema:
            known = ", ".join(sorted(schema))
            raise ConfigError(f"{where}: unknown key (known here: {known})")
        spec = schema[key]
        if isinstance(spec, dict):
            out[key] = _merge(where, value if value is not None else {}, spec)
        elif isinstance(spec, list):
            if not isinstance(value, list):
                raise ConfigError(f"{where}: must be a list of planets")
            out[key] = [_merge(f"{where}[{i}]", p, PLANET_DEFAULTS) for i, p in enumerate(value)]
        else:
            out[key] = _check_leaf(where, value, spec)
    return out


def _positive(cfg, dotted, allow_zero=False):
    value = cfg
    for part in dotted.split("."):
        value = value[part]
    if value < 0 or (value == 0 and not allow_zero):
        rel = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{dotted}: must be {rel}, got {value!r}")


def _check_physics(cfg):
    for field in ("star_mass", "eos.h_over_r", "sph.h_max", "integrator.courant", "integrator.force",
                  "integrator.viscous", "integrator.safety", "integrator.dt_floor",
                  "output.checkpoint_every", "output.record_every", "output.profile_every",
                  "gravity.gas_softening", "disc.damping_time"):
        _positive(cfg, field)
    for field in ("viscosity.nu", "viscosity.bulk_f", "viscosity.xsph_x", "viscosity.mg_alpha",
                  "viscosity.mg_beta", "viscosity.rav_alpha", "viscosity.rav_beta", "viscosity.rav_eta_crit",
                  "disc.damping_in", "disc.damping_out", "disc.buffer", "disc.max_h_over_H", "disc.split_h_over_H",
                  "gravity.delta",
                  "output.t_ref_radius",
                  "output.profile_r_min", "output.profile_r_max"):
        _positive(cfg, field, allow_zero=True)
    if cfg["mfm"]["enabled"]:
        v = cfg["viscosity"]
        for field, on in (("viscosity.bulk", v["bulk"]), ("viscosity.xsph", v["xsph"]), ("viscosity.mg", v["mg"]),
                          ("viscosity.rav", v["rav"]), ("viscosity.shear_form", v["shear_form"] != "flebbe"),
                          ("sph.gradient", cfg["sph"]["gradient"] != "standard")):
            if on:
                raise ConfigError(f"{field}: an SPH term, not used with mfm.enabled (the MFM fluxes replace the SPH "
                                  f"force terms): turn it off")
        if cfg["sph"]["pair_precision"] != "float64":
            raise ConfigError("sph.pair_precision: the MFM scheme's density pass computes in float64; set it to "
                              "float64 with mfm.enabled (scheme: mfm does; the MFM passes' precision is "
                              "mfm.pair_precision)")
        if cfg["mfm"]["slope_beta"] < 1.0:
            raise ConfigError(f"mfm.slope_beta: must be >= 1, got {cfg['mfm']['slope_beta']}")
        _positive(cfg, "mfm.pair_overshoot", allow_zero=True)
    if cfg["viscosity"]["xsph_x"] > 1:
        raise ConfigError(f"viscosity.xsph_x: must be in [0, 1], got {cfg['viscosity']['xsph_x']}")
    if cfg["sph"]["sort_every"] < 1:
        raise ConfigError(f"sph.sort_every: must be >= 1, got {cfg['sph']['sort_every']}")
    if cfg["sph"]["n_neighbours"] < 8:
        raise ConfigError(f"sph.n_neighbours: must be >= 8, got {cfg['sph']['n_neighbours']}")
    if cfg["integrator"]["body_steps_per_orbit"] < 10:
        raise ConfigError("integrator.body_steps_per_orbit: must be >= 10")
    if not 0 <= cfg["integrator"]["max_levels"] <= 30:
        raise ConfigError(f"integrator.max_levels: must be in [0, 30], got {cfg['integrator']['max_levels']}")
    for field in ("output.profile_bins", "output.map_pixels"):
        sec, key = field.split(".")
        if cfg[sec][key] < 2:
            raise ConfigError(f"{field}: must be >= 2, got {cfg[sec][key]}")
    if any(t < 0 for t in cfg["output"]["map_times"]):
        raise ConfigError("output.map_times: times must be >= 0")

    out = cfg["output"]
    if out["profile_r_max"] and out["profile_r_min"] >= out["profile_r_max"]:
        raise ConfigError(f"output.profile_r_min: must be < output.profile_r_max, got "
                          f"{out['profile_r_min']} >= {out['profile_r_max']}")
    if (out["time_unit"] == "orbits" and out["t_ref_radius"] == 0 and cfg["setup"] == "disc"
            and not cfg["planets"]):
        raise ConfigError("output.t_ref_radius: needed (> 0) for time_unit 'orbits' in a disc without planets")
    if out["lz_budget"] and cfg["integrator"]["individual"]:
        raise ConfigError("output.lz_budget: books the held annuli's exchange at the global step's resets; "
                          "set integrator.individual: false")
    for section in ("disc", "ring"):
        if cfg[section]["seed"] < 0:
            raise ConfigError(f"{section}.seed: must be >= 0, got {cfg[section]['seed']}")

    if cfg["setup"] == "disc":
        d = cfg["disc"]
        for field in ("disc.r_in", "disc.r_out", "disc.mass"):
            _positive(cfg, field)
        if d["r_in"] >= d["r_out"]:
            raise ConfigError(f"disc.r_in: must be < disc.r_out, got r_in={d['r_in']} >= r_out={d['r_out']}")
        if d["n_particles"] < MIN_PARTICLES:
            raise ConfigError(f"disc.n_particles: must be >= {MIN_PARTICLES}, got {d['n_particles']}")
        for field in ("disc.boundary_in", "disc.boundary_out"):
            _positive(cfg, field, allow_zero=True)
        if d["boundary_in"] and d["boundary_in"] > d["r_in"]:
            raise ConfigError(f"disc.boundary_in: must be <= disc.r_in, got {d['boundary_in']} > {d['r_in']}")
        if d["damping_in"] + d["damping_out"] >= d["r_out"] - d["r_in"]:
            raise ConfigError(f"disc.damping_in: the damping zones ({d['damping_in']} + {d['damping_out']} AU) must be "
                              f"narrower than the disc ({d['r_out'] - d['r_in']:g} AU)")
        if d["buffer"]:
            if d["buffer"] > 10.0:
                raise ConfigError(f"disc.buffer: must be <= 10 smoothing lengths, got {d['buffer']}")
            if d["boundary_in"] or d["boundary_out"]:
                raise ConfigError("disc.buffer: the held annuli continue the disc beyond its edges, which must be "
                                  "the open boundaries (disc.boundary_in/out = 0)")
        if d["max_h_over_H"] and d["sigma_slope"] >= 2.0:
            raise ConfigError(f"disc.max_h_over_H: needs disc.sigma_slope < 2 (h/H falls outwards only then), got "
                              f"{d['sigma_slope']}")
        if d["max_h_over_H"]:
            from .initial import mass_law
            try:
                mass_law(d["n_particles"], d["r_in"], d["r_out"], d["mass"], d["sigma_slope"], cfg["sph"]["n_neighbours"],
                         cfg["eos"]["h_over_r"], d["max_h_over_H"])
            except ValueError as exc:
                raise ConfigError(f"disc.{exc}") from None
        if not 0.0 < d["split_mass_min"] <= 0.5:
            raise ConfigError(f"disc.split_mass_min: must be in (0, 0.5] (a half of an initial particle is 0.5), got "
                              f"{d['split_mass_min']!r}")
        for edge in ("inner_edge", "outer_edge"):
            mode = d[edge]
            if mode in ("held", "free"):
                continue
            if not d["buffer"]:
                raise ConfigError(f"disc.{edge}: {mode!r} needs held annuli beyond the edge: set disc.buffer > 0 "
                                  "(initial smoothing lengths; the mfm preset has 2.5)")
            if mode in ("zero_torque", "outflow", "conveyor") and not cfg["mfm"]["enabled"]:
                raise ConfigError(f"disc.{edge}: {mode!r} (no viscous stress through the edge) is implemented in the "
                                  "MFM passes only: use scheme mfm (mfm.enabled: true)")
            if mode in ("follow", "outflow", "conveyor") and d["damping_target"] == "initial" and \
                    d["damping_in" if edge == "inner_edge" else "damping_out"] > 0.0:
                raise ConfigError(f"disc.{edge}: {mode!r} passes the disc's flow, which a damping zone relaxing to the "
                                  "initial state stops: set disc.damping_target: mean, or the zone's width to 0")
            if mode == "conveyor" and cfg["output"]["lz_budget"]:
                raise ConfigError(f"disc.{edge}: 'conveyor' moves its annulus and drops it at the far side, which "
                                  "output.lz_budget does not book: set output.lz_budget: false, or another edge")
        if d["boundary_out"] and d["boundary_out"] < d["r_out"]:
            raise ConfigError(f"disc.boundary_out: must be >= disc.r_out, got {d['boundary_out']} < {d['r_out']}")
        r_in, r_out = d["r_in"], d["r_out"]
    else:
        rg = cfg["ring"]
        for field in ("ring.r0", "ring.tau0", "ring.x_min", "ring.x_max", "ring.r_in", "ring.r_out", "ring.mass"):
            _positive(cfg, field)
        if rg["x_min"] >= rg["x_max"]:
            raise ConfigError(f"ring.x_min: must be < ring.x_max, got {rg['x_min']} >= {rg['x_max']}")
        if not rg["r_in"] < rg["x_min"] or not rg["x_max"] < rg["r_out"]:
            raise ConfigError("ring.r_in: the open boundaries must enclose the initial ring "
                              f"(need r_in < x_min < x_max < r_out, got {rg['r_in']}, {rg['x_min']}, "
                              f"{rg['x_max']}, {rg['r_out']})")
        if rg["n_particles"] < MIN_PARTICLES:
            raise ConfigError(f"ring.n_particles: must be >= {MIN_PARTICLES}, got {rg['n_particles']}")
        r_in, r_out = rg["r_in"] * rg["r0"], rg["r_out"] * rg["r0"]
        if cfg["planets"]:
            raise ConfigError("planets: the viscous ring setup takes no planets")

    for i, p in enumerate(cfg["planets"]):
        where = f"planets[{i}]"
        if p["mass"] <= 0:
            raise ConfigError(f"{where}.mass: must be > 0, got {p['mass']}")
        if not 0 <= p["e"] < 1:
            raise ConfigError(f"{where}.e: must be in [0, 1), got {p['e']}")
        if p["accretion_radius"] < 0:
            raise ConfigError(f"{where}.accretion_radius: must be >= 0, got {p['accretion_radius']}")
        peri, apo = p["a"] * (1 - p["e"]), p["a"] * (1 + p["e"])
        if not (r_in < peri and apo < r_out):
            raise ConfigError(f"{where}.a: the planet's orbit ({peri:g}-{apo:g} AU) must lie inside the disc "
                              f"boundaries ({r_in:g}-{r_out:g} AU)")
    return cfg


def _with_scheme(user: dict) -> dict:
    """user over the preset of its `scheme` (SCHEMES): keys the file sets win."""
    scheme = user.get("scheme", _default_of(DEFAULTS["scheme"]))
    if not isinstance(scheme, str) or scheme not in SCHEMES:
        raise ConfigError(f"scheme: must be one of {list(SCHEMES)}, got {scheme!r}")
    out = copy.deepcopy(SCHEMES[scheme])
    for key, value in user.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **value}
        else:
            out[key] = value
    disc = user.get("disc")
    if isinstance(disc, dict) and (disc.get("boundary_in") or disc.get("boundary_out")) and "buffer" not in disc \
            and isinstance(out.get("disc"), dict):
        out["disc"].pop("buffer", None)   # held annuli continue the disc at its edges: not with boundaries elsewhere
    return out


def validate(user: dict) -> dict:
    """Merge `user` over its scheme's preset and the defaults and check it; returns the complete
    parameter tree."""
    if user is not None and not isinstance(user, dict):
        raise ConfigError(f"parameters: must be a mapping, got {type(user).__name__}")
    cfg = _merge("", _with_scheme(user or {}), DEFAULTS)
    return _check_physics(cfg)


class _Loader(yaml.SafeLoader):
    """YAML loader that reads 1e15 as a float (PyYAML's YAML 1.1 resolver needs a dot: 1.0e+15)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def load_config(path) -> dict:
    """Read and validate a YAML parameter file (physical units)."""
    try:
        with open(path) as fh:
            user = yaml.load(fh, Loader=_Loader)
    except FileNotFoundError:
        raise ConfigError(f"parameter file not found: {path}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    return validate(user)


def physics_part(cfg: dict) -> dict:
    """The parameters a restart must not change (everything but the output settings)."""
    return {k: v for k, v in cfg.items() if k not in OUTPUT_ONLY_SECTIONS}


def diff_physics(a: dict, b: dict, prefix=""):
    """Dotted names of the physics fields that differ between two parameter trees."""
    out = []
    keys = sorted(set(a) | set(b))
    for k in keys:
        if not prefix and k in OUTPUT_ONLY_SECTIONS:
            continue
        where = f"{prefix}.{k}" if prefix else k
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            out += diff_physics(va, vb, where)
        elif isinstance(va, list) and isinstance(vb, list) and va and isinstance(va[0], dict):
            if len(va) != len(vb):
                out.append(where)
            else:
                for i, (pa, pb) in enumerate(zip(va, vb)):
                    out += diff_physics(pa, pb, f"{where}[{i}]")
        elif va != vb:
            out.append(where)
    return out


def default_tree() -> dict:
    """The defaults of every field, before any scheme's preset (a fresh copy)."""
    return _defaults_tree(DEFAULTS)


def describe_defaults() -> str:
    """Markdown table of every field, its default and its comment (for the README)."""
    rows = ["| field | default | meaning |", "| --- | --- | --- |"]

    def walk(schema, prefix):
        for key, spec in schema.items():
            where = f"{prefix}.{key}" if prefix else key
            if isinstance(spec, dict):
                walk(spec, where)
            elif isinstance(spec, list):
                walk(PLANET_DEFAULTS, f"{where}[i]")
            else:
                default = spec[0]
                shown = "/".join(default) if isinstance(default, tuple) else repr(default)
                rows.append(f"| `{where}` | {shown} | {spec[2]} |")
    walk(DEFAULTS, "")
    return "\n".join(rows)
