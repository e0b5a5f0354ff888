"""Collection: one run's final restart file -> one CF-style netCDF file in physical units.

    python -m sphcore.collect RESTART_FILE OUT.nc

The restart file (code units: G = 1, AU, Msun, time unit yr/2pi) holds the whole history of
the run's records, accretion events, azimuthal profiles and maps. `collect` keeps only those
(no particles) and converts them:

=====================  ==========================  =========================================
variable               dimensions                  units
=====================  ==========================  =========================================
time                   (time)                      yr since the start of this run
time_orbits            (time)                      orbits (output.time_unit 'orbits' period)
time_s                 (time)                      s
a, e                   (time, planet)              AU, 1 (osculating, relative to the star)
mass                   (time, planet)              Mjup
r_planet               (time, planet)              AU (distance to the star)
x_planet, y_planet     (time, planet)              AU (relative to the star)
star_x, star_y         (time)                      AU (the star in the inertial frame)
accreted_mass          (time, planet)              Mjup (cumulative, this run)
accretion_rate         (time, planet)              Mjup/yr (events binned on the record times)
disc_mass              (time)                      Msun
mass_lost_inner/outer  (time)                      Msun (cumulative, through r_in / r_out)
n_particles            (time)                      1
angular_momentum       (time)                      Msun AU^2 / yr
time_profile           (time_profile)              yr (+ time_profile_orbits, time_profile_s)
r                      (r)                         AU (bin centres; r_bounds (r, nv))
sigma                  (time_profile, r)           g/cm^2 (azimuthal average: mass / annulus area)
sigma_sph              (time_profile, r)           g/cm^2 (mean particle SPH Sigma per annulus; if recorded)
time_map               (time_map)                  yr (+ time_map_orbits, time_map_s)
x, y                   (x), (y)                    AU (pixel centres)
sigma_map              (time_map, y, x)            g/cm^2
=====================  ==========================  =========================================

Attributes: the run's parameters (`config`, YAML), `sphcore_version` (git commit of the code
that wrote the restart file), `collect_version` (git commit of this collection), the orbit
period, the time offset of a run started with --init-from, and the CF `Conventions`.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import xarray as xr
import yaml

from . import io, units

__all__ = ["collect", "collect_file", "main"]


def _var(dims, data, units_, long_name, **extra):
    attrs = {"units": units_, "long_name": long_name}
    attrs.update(extra)
    return (dims, np.asarray(data), attrs)


def _binned_rate(t_rec, ev_time, ev_planet, ev_mass, n_planets):
    """Accreted mass per record interval / interval length; rate[k] covers (t[k-1], t[k]]."""
    nrec = t_rec.size
    rate = np.zeros((nrec, n_planets))
    if nrec < 2:
        return rate
    dt = np.diff(t_rec)
    for k in range(n_planets):
        sel = ev_planet == k
        if not np.any(sel):
            continue
        # events at t in (t[i-1], t[i]] count for record i; right=True puts t == t[i] in bin i
        idx = np.searchsorted(t_rec, ev_time[sel], side="left")
        idx = np.clip(idx, 1, nrec - 1)
        dm = np.bincount(idx, weights=ev_mass[sel], minlength=nrec)
        rate[1:, k] = dm[1:] / np.where(dt > 0, dt, np.nan)
    return rate


def collect(ds: xr.Dataset, source: str = "") -> xr.Dataset:
    """The collected dataset (physical units) of a restart dataset `ds`."""
    cfg = io.config_from_attr(ds.attrs["config"])
    tu = float(ds.attrs["time_unit_code"])           # code time of one output time unit
    unit_name = str(ds.attrs.get("time_unit", cfg["output"]["time_unit"]))
    yr = units.YR_CODE
    if unit_name == "orbits":
        orbit_code = tu
    else:   # the Kepler period at the reference radius, for the *_orbits coordinates
        out = cfg["output"]
        if out["t_ref_radius"] > 0:
            r_ref = out["t_ref_radius"]
        elif cfg["setup"] == "ring":
            r_ref = cfg["ring"]["r0"]
        elif cfg["planets"]:
            r_ref = cfg["planets"][0]["a"]
        else:
            r_ref = 1.0
        m_tot = cfg["star_mass"] + (cfg["planets"][0]["mass"] * units.MJUP_MSUN if cfg["planets"] and cfg["setup"] == "disc" else 0.0)
        orbit_code = units.orbital_period(r_ref, m_tot)

    def times(name, t_code, what):
        t_code = np.asarray(t_code, dtype=np.float64)
        return {
            name: _var((name,), t_code / yr, "yr", f"time of the {what} since the start of this run",
                       standard_name="time", axis="T"),
            f"{name}_orbits": _var((name,), t_code / orbit_code, "1",
                                   f"time of the {what} in orbits (Kepler periods at the reference radius)"),
            f"{name}_s": _var((name,), units.code_to_seconds(t_code), "s", f"time of the {what} in seconds"),
        }

    n_planets = int(ds.sizes.get("planet", 0))
    t_rec = ds["rec_time"].values.astype(np.float64)
    coords = {}
    coords.update(times("time", t_rec, "records"))
    coords["planet"] = _var(("planet",), np.arange(n_planets, dtype=np.int32), "1",
                            "planet index (0 = innermost in the parameters)")
    data = {}
    mj = units.MJUP_MSUN
    if n_planets:
        # positions relative to the star: once a planet is free the star moves (momentum carried
        # off through the open boundaries), and the paper's "distance to the central object" is r_p - r_star
        x = ds["rec_x"].values - ds["rec_star_x"].values[:, None]
        y = ds["rec_y"].values - ds["rec_star_y"].values[:, None]
        data["a"] = _var(("time", "planet"), ds["rec_a"].values, "AU", "osculating semi-major axis relative to the star")
        data["e"] = _var(("time", "planet"), ds["rec_e"].values, "1", "osculating eccentricity relative to the star")
        data["mass"] = _var(("time", "planet"), ds["rec_m"].values / mj, "Mjup", "planet mass")
        data["r_planet"] = _var(("time", "planet"), np.hypot(x, y), "AU", "distance of the planet to the star")
        data["x_planet"] = _var(("time", "planet"), x, "AU", "planet x position relative to the star")
        data["y_planet"] = _var(("time", "planet"), y, "AU", "planet y position relative to the star")
        data["accreted_mass"] = _var(("time", "planet"), ds["rec_accreted"].values / mj, "Mjup",
                                     "gas mass accreted by the planet since the start of this run")
        rate = _binned_rate(t_rec, ds["acc_time"].values, ds["acc_planet"].values, ds["acc_mass"].values, n_planets)
        data["accretion_rate"] = _var(("time", "planet"), rate / mj * yr, "Mjup/yr",
                                      "accretion rate: accreted mass in the interval (time[k-1], time[k]] "
                                      "divided by its length (0 at the first record)")
    data["star_x"] = _var(("time",), ds["rec_star_x"].values, "AU", "star x position (inertial frame)")
    data["star_y"] = _var(("time",), ds["rec_star_y"].values, "AU", "star y position (inertial frame)")
    data["disc_mass"] = _var(("time",), ds["rec_disc_mass"].values, "Msun", "gas mass in the disc")
    data["mass_lost_inner"] = _var(("time",), ds["rec_lost_inner"].values, "Msun",
                                   "cumulative gas mass lost through the inner boundary (onto the star)")
    data["mass_lost_outer"] = _var(("time",), ds["rec_lost_outer"].values, "Msun",
                                   "cumulative gas mass lost through the outer boundary")
    data["n_particles"] = _var(("time",), ds["rec_n"].values, "1", "number of SPH particles")
    data["angular_momentum"] = _var(("time",), ds["rec_lz"].values * yr, "Msun AU2 yr-1",
                                    "total angular momentum (gas and bodies)")
    data["timestep"] = _var(("time",), ds["rec_dt"].values / yr, "yr", "timestep")

    # azimuthal profiles
    edges = ds["r_edges"].values.astype(np.float64)
    coords.update(times("time_profile", ds["prof_time"].values, "azimuthal profiles"))
    coords["r"] = _var(("r",), 0.5 * (edges[1:] + edges[:-1]), "AU", "radius (bin centre)", bounds="r_bounds", axis="X")
    data["r_bounds"] = (("r", "nv"), np.stack([edges[:-1], edges[1:]], axis=1), {"units": "AU", "long_name": "radial bin edges"})
    data["sigma"] = _var(("time_profile", "r"), units.sigma_code_to_cgs(ds["prof_sigma"].values), "g cm-2",
                         "azimuthally averaged surface density (mass per annulus / annulus area)",
                         standard_name="surface_density")
    if "prof_sigma_sph" in ds:
        data["sigma_sph"] = _var(("time_profile", "r"), units.sigma_code_to_cgs(ds["prof_sigma_sph"].values),
                                 "g cm-2", "mean SPH surface density of the particles in each annulus")

    # maps
    ext = np.asarray(ds.attrs["map_extent"], dtype=np.float64)
    nmy, nmx = int(ds.sizes.get("map_y", 0)), int(ds.sizes.get("map_x", 0))
    xe = np.linspace(ext[0], ext[1], nmx + 1)
    ye = np.linspace(ext[2], ext[3], nmy + 1)
    coords.update(times("time_map", ds["map_time"].values, "maps"))
    coords["x"] = _var(("x",), 0.5 * (xe[1:] + xe[:-1]), "AU", "x (pixel centre)", axis="X")
    coords["y"] = _var(("y",), 0.5 * (ye[1:] + ye[:-1]), "AU", "y (pixel centre)", axis="Y")
    data["sigma_map"] = _var(("time_map", "y", "x"), units.sigma_code_to_cgs(ds["map_sigma"].values), "g cm-2",
                             "surface density map (SPH kernel-interpolated)")

    out = xr.Dataset(data, coords=coords)
    t_off = float(ds.attrs.get("t_offset", 0.0))
    out.attrs = {
        "Conventions": "CF-1.8",
        "title": f"sphcore run {cfg['name']}",
        "run": cfg["name"],
        "setup": cfg["setup"],
        "source": f"sphcore restart file {os.path.basename(source)}" if source else "sphcore restart file",
        "sphcore_version": str(ds.attrs.get("sphcore_version", "unknown")),
        "collect_version": io.project_version(),
        "config": yaml.safe_dump(cfg, sort_keys=False),
        "time_unit_of_parameters": unit_name,
        "orbit_period_yr": orbit_code / yr,
        "time_offset_yr": t_off / yr,
        "time_offset_comment": "time of the state this run started from (--init-from), on the clock of that run",
        "final_time_yr": float(ds.attrs["t"]) / yr,
        "initial_disc_mass_Msun": float(ds.attrs.get("mass_initial", np.nan)),
        "map_extent_AU": ext.tolist(),
        "steps": int(ds.attrs.get("step", -1)),
        # the run loop's time, summed over its attempts (nan: written before the times were kept)
        "cpu_hours": float(ds.attrs.get("cpu_seconds", np.nan)) / 3600.0,
        "wall_hours": float(ds.attrs.get("wall_seconds", np.nan)) / 3600.0,
    }
    if cfg["setup"] == "ring":
        rg = cfg["ring"]
        out.attrs.update({"ring_r0_AU": rg["r0"], "ring_mass_Msun": rg["mass"], "ring_tau0": rg["tau0"],
                          "nu_cgs": cfg["viscosity"]["nu"],
                          "sigma_unit_ring_g_cm2": units.sigma_code_to_cgs(rg["mass"] / rg["r0"] ** 2)})
    return out


def collect_file(restart_path: str, out_path: str) -> str:
    """Read (and verify) a restart file, write the collected netCDF atomically; returns out_path."""
    ds = io.read_verified(restart_path)
    out = collect(ds, source=restart_path)
    folder = os.path.dirname(os.path.abspath(out_path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{os.path.basename(out_path)}.tmp{os.getpid()}")
    enc = {name: {"zlib": True, "complevel": 4} for name in out.data_vars if out[name].dtype.kind == "f"}
    try:
        out.to_netcdf(tmp, engine="netcdf4", encoding=enc)
        os.replace(tmp, out_path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return out_path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphcore.collect", description=__doc__.splitlines()[0])
    parser.add_argument("restart", help="final restart file of a run (restart_<step>.nc)")
    parser.add_argument("out", help="collected netCDF file to write")
    args = parser.parse_args(argv)
    try:
        collect_file(args.restart, args.out)
    except (io.CheckpointError, OSError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"collected {args.restart} -> {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
