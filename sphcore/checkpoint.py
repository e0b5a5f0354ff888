"""Restart files of a run: the whole state, its records and its parameters (`io.py` writes them
atomically with a checksum).

- `to_dataset(sim)`: the particles, bodies, prescribed orbits, records, accretion events,
  profiles, maps and bookkeeping as one xarray Dataset;
- `restore(sim, ds)`: continue exactly (bitwise) from such a Dataset; the parameters may differ
  only in output settings (`Simulation.from_dataset`);
- `init_from(sim, ds)`: start a new run (time 0, empty records) from another run's final state,
  with the planet modes of the new parameters (the release after a relaxation).
"""
import math

import numpy as np
import xarray as xr

from . import io
from .integrators.global_kdk import kick_torques
from .physics import buffers
from .state import BODY_FIELDS, BUFFER_FIELDS, GAS_FIELDS, Bodies, Gas

# counters stored as attributes of the same name
_COUNTERS = ("updates", "woken", "evaluations", "gradient_rows", "sort_phase", "split")
# the run loop's CPU and wall seconds, summed over every attempt of the run (driver.run)
_TIMES = ("cpu_seconds", "wall_seconds")


def to_dataset(sim) -> xr.Dataset:
    gas, b, rec, params = sim.gas, sim.bodies, sim.recorder, sim.params
    data = {f"gas_{k}": ("particle", getattr(gas, k)) for k in GAS_FIELDS}
    if gas.rung is not None:   # individual steps: the rungs of the next cycle (written at synchronisation points only)
        data["gas_rung"] = ("particle", gas.rung)
    for k in BUFFER_FIELDS:   # the held annuli, if any
        if getattr(gas, k) is not None:
            data[f"gas_{k}"] = ("particle", getattr(gas, k))
    for k in BODY_FIELDS:
        data[f"body_{k}"] = ("body", getattr(b, k))
    npl = params.n_planets
    orbit = np.full((npl, 5), np.nan)
    for k, orb in enumerate(b.fixed_orbit):
        if orb is not None:
            orbit[k] = orb
    data["fixed_orbit"] = (("planet", "orbit_element"), orbit)   # a, e, mu, pomega, t_peri
    r = rec.records
    nrec = len(r["time"])
    data["rec_time"] = ("record", np.asarray(r["time"], dtype=np.float64))
    for k in ("x", "y", "vx", "vy", "m", "a", "e", "accreted"):
        data[f"rec_{k}"] = (("record", "planet"), np.asarray(r[k], dtype=np.float64).reshape(nrec, npl))
    for k in ("disc_mass", "lost_inner", "lost_outer", "lz", "dt", "star_x", "star_y"):
        data[f"rec_{k}"] = ("record", np.asarray(r[k], dtype=np.float64))
    data["rec_n"] = ("record", np.asarray(r["n"], dtype=np.int64))
    ev = sim.ledger.events
    data["acc_time"] = ("event", np.asarray(ev["time"], dtype=np.float64))
    data["acc_planet"] = ("event", np.asarray(ev["planet"], dtype=np.int64))
    data["acc_mass"] = ("event", np.asarray(ev["mass"], dtype=np.float64))
    out = params.output
    nbin = out.r_edges.size - 1
    data["r_edges"] = ("r_edge", out.r_edges)
    data["prof_time"] = ("profile", np.asarray(rec.profiles["time"], dtype=np.float64))
    for key in ("sigma", "sigma_sph"):
        data[f"prof_{key}"] = (("profile", "r_bin"), np.asarray(rec.profiles[key], dtype=np.float64).reshape(-1, nbin))
    npix = out.map_pixels
    data["map_time"] = ("map", np.asarray(rec.maps["time"], dtype=np.float64))
    data["map_sigma"] = (("map", "map_y", "map_x"),
                         np.asarray(rec.maps["sigma"], dtype=np.float64).reshape(-1, npix, npix))
    if sim.damping_table is not None:   # the wave-damping zones' target v_phi(r)
        data["damping_r"] = ("damping_bin", sim.damping_table[0])
        data["damping_vphi"] = ("damping_bin", sim.damping_table[1])
    c = sim.counters
    torques = kick_torques(sim.derivs, sim.gas, sim.bodies, params.feels_gas) if sim.lz_ledger is not None else None
    extra = {} if torques is None else {"lz_kick_scheme": torques[0], "lz_kick_gravity": torques[1]}
    if sim.edge_reference is not None:
        extra.update(edge_reference_in=sim.edge_reference[0], edge_reference_out=sim.edge_reference[1])
    attrs = {**extra,
        "t": sim.t, "t_offset": sim.t_offset, "step": sim.step_count, "dt_next": sim.dt_next,
        "lost_inner": sim.ledger.lost_inner, "lost_outer": sim.ledger.lost_outer,
        "lz_held": sim.ledger.lz_held, "lz_damping": sim.ledger.lz_damping,
        "lz_scheme": sim.ledger.lz_scheme, "lz_xsph": sim.ledger.lz_xsph,
        "lz_gravity": sim.ledger.lz_gravity, "mass_initial": sim.mass_initial,
        "next_pid": sim.next_pid, "next_record": rec.next_record, "next_profile": rec.next_profile,
        "next_checkpoint": sim.next_checkpoint, "map_index": rec.map_index,
        "body_rung": getattr(sim.integrator, "body_rung", 0),
        **{name: getattr(c, name) for name in _COUNTERS + _TIMES},
        "time_unit_code": out.time_unit, "time_unit": out.time_unit_name,
        "map_extent": list(out.map_extent), "config": io.config_to_attr(sim.cfg),
        "sphcore_version": io.project_version(), "units": "code: G=1, AU, Msun, yr/2pi",
    }
    return xr.Dataset(data, attrs=attrs)


def write(sim, out_dir, keep=3):
    """Write the restart file of the current step into out_dir, keep the newest `keep`."""
    path = io.checkpoint_path(out_dir, sim.step_count)
    io.write_atomic(to_dataset(sim), path)
    io.prune_checkpoints(out_dir, keep)
    return path


def load_state(sim, ds):
    """The particles and bodies of a restart file (the rungs too with individual steps)."""
    gas = Gas(**{k: ds[f"gas_{k}"].values.copy() for k in GAS_FIELDS})
    if "gas_rung" in ds and sim.params.integrator.individual:
        gas.rung = ds["gas_rung"].values.astype(np.int64)
    for k in BUFFER_FIELDS:
        if f"gas_{k}" in ds:
            setattr(gas, k, ds[f"gas_{k}"].values.copy())
    b = Bodies(**{k: ds[f"body_{k}"].values.copy() for k in BODY_FIELDS})
    if b.x.size != 1 + sim.params.n_planets:
        raise io.CheckpointError(f"restart file has {b.x.size - 1} planets, parameters have {sim.params.n_planets}")
    b.fix_orbits(sim.params.planets, sim.t)
    sim.gas, sim.bodies = gas, b
    if gas.buffer is not None:   # inner / outer codes (files before them had 1 for both)
        buffers.assign_edges(gas, b, sim.params.edge_in, sim.params.edge_out)
    if "edge_reference_in" in ds.attrs:   # the edge annuli's start (`buffers.follow`)
        sim.edge_reference = (float(ds.attrs["edge_reference_in"]), float(ds.attrs["edge_reference_out"]))


def restore(sim, ds, stored_cfg):
    """Continue exactly from ds (module docstring); sim is new, with the parameters to use."""
    load_state(sim, ds)
    npl = sim.params.n_planets
    # the prescribed orbits as they were (re-deriving them from the state differs in the last bits)
    sim.bodies.fixed_orbit = [None if np.isnan(row[0]) else tuple(float(v) for v in row)
                              for row in ds["fixed_orbit"].values.reshape(npl, 5)]
    a = ds.attrs
    sim.t, sim.t_offset, sim.step_count, sim.dt_next = float(a["t"]), float(a["t_offset"]), int(a["step"]), float(a["dt_next"])
    sim.ledger.lost_inner, sim.ledger.lost_outer = float(a["lost_inner"]), float(a["lost_outer"])
    # the L_z booked by output.lz_budget (files written before it: 0)
    for name in ("lz_held", "lz_damping", "lz_scheme", "lz_xsph", "lz_gravity"):
        setattr(sim.ledger, name, float(a.get(name, 0.0)))
    if "lz_kick_scheme" in a:   # the torques of the stored state, for the first kick (`global_kdk.book_kick`)
        sim.ledger.kick_torques = (float(a["lz_kick_scheme"]), float(a["lz_kick_gravity"]))
    sim.mass_initial, sim.next_pid = float(a["mass_initial"]), int(a["next_pid"])
    for name in _COUNTERS:
        setattr(sim.counters, name, int(a.get(name, 0)))
    for name in _TIMES:   # files written before the times were kept start from 0
        setattr(sim.counters, name, float(a.get(name, 0.0)))
    if hasattr(sim.integrator, "body_rung"):
        sim.integrator.body_rung = int(a.get("body_rung", 0))
    if sim.params.integrator.individual and sim.gas.rung is None:
        raise io.CheckpointError("integrator.individual: the restart file has no rungs (written by global stepping)")
    rec, cfg = sim.recorder, sim.cfg
    sim.next_checkpoint = float(a["next_checkpoint"])
    if cfg["output"] == stored_cfg["output"]:
        rec.next_record, rec.next_profile = float(a["next_record"]), float(a["next_profile"])
        rec.map_index = int(a["map_index"])
    else:   # output settings changed: next outputs from now on
        out, u = cfg["output"], sim.params.output.time_unit
        rec.next_record = (math.floor(sim.t / (out["record_every"] * u)) + 1) * out["record_every"] * u
        rec.next_profile = (math.floor(sim.t / (out["profile_every"] * u)) + 1) * out["profile_every"] * u
        rec.map_index = sum(1 for tm in sim.params.output.map_times if tm <= sim.t)
        sim.next_checkpoint = sim.t
    r = rec.records
    r["time"] = list(ds["rec_time"].values)
    for k in ("x", "y", "vx", "vy", "m", "a", "e", "accreted"):
        r[k] = [row for row in ds[f"rec_{k}"].values]
    for k in ("disc_mass", "lost_inner", "lost_outer", "lz", "dt", "n", "star_x", "star_y"):
        r[k] = list(ds[f"rec_{k}"].values)
    sim.ledger.events = {"time": list(ds["acc_time"].values), "planet": list(ds["acc_planet"].values),
                         "mass": list(ds["acc_mass"].values)}
    edges = sim.params.output.r_edges
    if ds["r_edges"].size == edges.size and np.allclose(ds["r_edges"].values, edges):
        rec.profiles = {"time": list(ds["prof_time"].values),
                        "sigma": [row for row in ds["prof_sigma"].values],
                        "sigma_sph": [row for row in ds["prof_sigma_sph"].values]}
    if ds["map_sigma"].shape[1:] == (sim.params.output.map_pixels,) * 2:
        rec.maps = {"time": list(ds["map_time"].values), "sigma": [g for g in ds["map_sigma"].values]}
    if sim.params.damping is not None:
        if "damping_r" not in ds:
            raise io.CheckpointError("disc.damping_*: the restart file has no damping target (written without zones)")
        sim.damping_table = (ds["damping_r"].values.copy(), ds["damping_vphi"].values.copy())
    sim.derivs = None


def init_from(sim, ds):
    """A new run at time 0 from the state in ds, the planet modes from sim's parameters."""
    load_state(sim, ds)
    sim.t = 0.0
    sim.t_offset = float(ds.attrs["t"]) + float(ds.attrs["t_offset"])
    sim.next_pid = int(ds.attrs["next_pid"])
    b = sim.bodies
    for k, pl in enumerate(sim.params.planets, start=1):
        if pl.accretion != "growing":
            b.m[k] = pl.mass
    b.accreted[:] = 0.0
    b.fix_orbits(sim.params.planets, sim.t)
    if sim.gas.buffer is not None:   # the held annuli's orbits anew from t = 0 (`Simulation._start`)
        sim.gas.b_r = sim.gas.b_omega = sim.gas.b_phase = None
