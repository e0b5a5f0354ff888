"""Particle noise, transport and mass of a disc under a scheme: one run, one JSON line per sample.

Docs: docs/stability.md, "A quiet disc: the schemes tried, and the default": the target-disc,
fixed-Jupiter and screening tables (one run per row), and the numbers in tests/test_quiet_disc.py.
Command: python studies/quiet_disc.py --setup disc --n 36000 --orbits 50 --name quiet --variant '{"scheme": "quiet"}'
    (one row; the variants' JSON as in the tables), then python studies/quiet_disc.py --summary FILE

    python studies/quiet_disc.py --setup annulus|disc|jupiter --n N --orbits T --name NAME \
        [--variant '{"viscosity": {...}, "sph": {...}, "disc": {...}}'] [--every 0.5] [--out FILE] \
        [--checkpoint DIR [--checkpoint-every 10]]
    python studies/quiet_disc.py --resume DIR/restart_*.nc --orbits T --name NAME [--out FILE] ...
        (continues a run that wrote --checkpoint files: its rows go on from the restart's time, its cpu
        and wall counted from the run's start; set-up and variant are the restart's)
    python studies/quiet_disc.py --summary FILE [--orbits 1,4,10,20,50] [--runs A,B] [--plot F.png] ...   (the decision table)

Set-ups (H/r = 0.05, 100 M4 neighbours unless the variant changes them; one "orbit" = the
Kepler period at 5.2 AU):
  annulus  a planet-free screening annulus (4-6.5 AU, 2.8e-3 Msun, Sigma ~ r^-3/4, open
           boundaries at 2 and 12 AU, pressure-corrected v_phi);
  disc     the paper's reference disc: 1-10 AU, boundaries AT the edges (r_in = 1, r_out = 10),
           0.01 Msun, nu = nu0 = 1e15 cm^2/s (unless the variant changes it), pressure-corrected
           analytic v_phi (the paper starts from v_kep; the correction removes the start's
           epicycles from the noise measurement) unless the variant sets disc.equilibrium_start;
           planet-free;
  jupiter  the same disc with a fixed Jupiter at 5.2 AU that does not accrete, its potential
           softened by 0.63 Roche radii (0.6 H): the disc-mass target (0.8 / 0.7 / 0.6 of the
           disc kept at 20 / 50 / 100 orbits).

Every sample (every `--every` orbits) records:
  rms      rms v_r / c_s of the particles in each band (annulus: 0.5 AU bands 4-6.5 AU; disc: 1 AU
           bands 1-10 AU); rms_max the largest over the bands inside 3-8 AU (annulus: all bands);
  alpha_R  Reynolds stress sum_i m_i dv_r,i dv_phi,i / sum_i m_i c_s,i^2 over 3-8 AU (annulus
           4-6.5 AU), dv the deviation from the mass-weighted mean of v_r (v_phi) in 0.1 AU bins
           (so <Sigma dv_r dv_phi> / <Sigma c_s^2> with particle mass weights);
  nu_eff   at radii R (disc 4.0, 4.5, ..., 7.0; annulus 4.75, 5.25, 5.75 AU), in units of nu0:
             F(R) = -T(R) + (R / dR) sum_{|r_i - R| < dR/2} m_i dv_r,i dv_phi,i,   dR = 0.2 AU,
             T(R) = sum_{r_i < R} m_i (x_i a_y,i - y_i a_x,i)  with the hydrodynamic acceleration
                    only (the last evaluation's a minus the star's pull, `gas_accel_from_bodies`),
             nu_eff = F / (3 pi Sigma(R) R^2 Omega_K(R)), Sigma(R) = M(|r - R| < dR/2) / (2 pi R dR);
           nu_torque and nu_reyn are the two parts; profile_r, profile_nu_torque, profile_nu_reyn:
           the same at 1.25, 1.5, ..., 9.25 AU (disc set-ups), the radial profile of the
           transport. (The torque includes pressure, viscosity, AV; XSPH moves particles but
           exerts no force, so its transport is not in T.) With held annuli T sums their
           particles too, with their force rows from a diagnostic evaluation of a copy of the
           state (`held_force_rows`: a run does not evaluate them), so that the pull of the inner
           annulus on the disc's edge cancels in the sum as every other pair's does;
           edge_torque: the torque of the disc on the inner / outer held annulus in units of the
           viscous couple 3 pi nu0 Sigma_0 r^2 Omega of the initial power law at that edge (held
           annuli pass about -1 / +1 of it with nu0; a zero-torque edge should pass 0);
  mass     disc mass between the disc's boundaries / initial, lost_in / lost_out (fractions: removed, or
           beyond a boundary in a held annulus); mass_integrated: all disc particles / initial;
  p_hydro  |sum m a_hydro| / sum m |a_hydro|, l_hydro = sum m r x a_hydro / sum m |r x a_hydro|;
  lz       total gas angular momentum, lz_lost: that carried off through the boundaries is not
           tracked by the code, so lz is compared only while nothing is removed;
  hH       median h / H at 5.0-5.4 AU (H = 0.05 r), hH_eff = hH * sigma_kernel / sigma_M4 (the
           M4-equivalent resolution, kernels.sigma_per_h);
  steps, cpu (process time since start), wall.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))   # the shared _util

from _util import merge  # noqa: E402
from sphcore import units  # noqa: E402
from sphcore.config import validate  # noqa: E402
from sphcore.diagnostics import radial_velocity_noise  # noqa: E402
from sphcore.physics.gravity import gas_accel_from_bodies  # noqa: E402
from sphcore.derivs import evaluate  # noqa: E402
from sphcore.simulation import Simulation  # noqa: E402
from sphcore.state import Bodies, Gas  # noqa: E402
from sphcore.workspace import Workspace  # noqa: E402
from sphcore.sph import kernels  # noqa: E402

NU0_CODE = units.nu_cgs_to_code(1.0e15)


def base_config(setup, n):
    if setup == "annulus":
        return {"name": "noise_annulus",
                "disc": {"n_particles": n, "r_in": 4.0, "r_out": 6.5, "mass": 2.8e-3,
                         "boundary_in": 2.0, "boundary_out": 12.0, "pressure_corrected": True},
                "sph": {"n_neighbours": 100},
                "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9}}
    cfg = {"name": "noise_disc",
           "disc": {"n_particles": n, "r_in": 1.0, "r_out": 10.0, "mass": 0.01, "pressure_corrected": True},
           "viscosity": {"nu": 1.0e15},
           "sph": {"n_neighbours": 100},
           "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9}}
    if setup == "jupiter":
        cfg["planets"] = [{"mass": 1.0, "a": 5.2, "orbit": "fixed", "accretion": "none"}]
        cfg["gravity"] = {"gas_softening": 0.63}
    return cfg


def held_force_rows(sim):
    """(ax, ay) of every particle, the held ones' force rows included, from one evaluation of a
    copy of the run's state (in the run's particle order)."""
    g, b = sim.gas, sim.bodies
    copy = Gas(**{name: a.copy() for name, a in g.arrays()})
    bodies = Bodies(**{name: getattr(b, name).copy() for name in Bodies.FIELDS})
    evaluate(sim.params, copy, bodies, copy.vx, copy.vy, copy.sigma, Workspace(), held_forces=True)
    by_id = np.argsort(copy.pid)   # the copy was sorted: back to the run's order by particle id
    order = by_id[np.searchsorted(copy.pid[by_id], g.pid)]
    return copy.ax[order], copy.ay[order]


def measure(sim, setup, h_over_r):
    g, b = sim.gas, sim.bodies
    x, y = g.x - b.x[0], g.y - b.y[0]
    m = g.m
    m_star = sim.params.m_star
    r = np.hypot(x, y)
    cs = h_over_r * np.sqrt(m_star / r)
    vr = (g.vx * x + g.vy * y) / r
    vphi = (x * g.vy - y * g.vx) / r
    if setup == "annulus":
        bands = [(4.0 + 0.5 * k, 4.5 + 0.5 * k) for k in range(5)]
        inner = bands
        a_lo, a_hi = 4.0, 6.5
        radii = [4.75, 5.25, 5.75]
    else:
        bands = [(1.0 + k, 2.0 + k) for k in range(9)]
        inner = [bd for bd in bands if bd[0] >= 3.0 and bd[1] <= 8.0]
        a_lo, a_hi = 3.0, 8.0
        radii = [4.0 + 0.5 * k for k in range(7)]
    rms = [float(v) for v in radial_velocity_noise(g.x, g.y, g.vx, g.vy, b.x[0], b.y[0], m_star, h_over_r, bands)]
    rms_in = [v for (lo, hi), v in zip(bands, rms) if (lo, hi) in inner]
    # deviations from the mass-weighted means in 0.1 AU bins
    edges = np.arange(0.0, 20.0 + 1e-9, 0.1)
    k = np.clip(np.searchsorted(edges, r) - 1, 0, edges.size - 2)
    mb = np.bincount(k, weights=m, minlength=edges.size)
    mean_vr = np.bincount(k, weights=m * vr, minlength=edges.size) / np.maximum(mb, 1e-300)
    mean_vp = np.bincount(k, weights=m * vphi, minlength=edges.size) / np.maximum(mb, 1e-300)
    dvr, dvp = vr - mean_vr[k], vphi - mean_vp[k]
    s = (r >= a_lo) & (r < a_hi)
    alpha_r = float(np.sum(m[s] * dvr[s] * dvp[s]) / np.sum(m[s] * cs[s] ** 2)) if s.any() else float("nan")
    # hydrodynamic acceleration: the evaluation's a minus the star's (and bodies') pull
    ax_all, ay_all = g.ax, g.ay
    if g.buffer is not None:
        # The torque of the particles outside R on those inside R is the sum over the particles
        # inside R only if the pair forces inside R cancel: the held annuli's own force rows,
        # which a run does not evaluate, from a diagnostic evaluation of a copy of the state
        # (`derivs.evaluate(held_forces=True)`; the run is not touched)
        ax_all, ay_all = held_force_rows(sim)
    gx, gy = np.zeros_like(x), np.zeros_like(x)
    gas_accel_from_bodies(g.x, g.y, b.x, b.y, b.m, sim.derivs.eps2, gx, gy)
    ahx, ahy = ax_all - gx, ay_all - gy
    torque = m * (x * ahy - y * ahx)
    nu_t, nu_r = [], []
    dR = 0.2
    for R in radii:
        T = float(np.sum(torque[r < R]))
        band = np.abs(r - R) < 0.5 * dR
        sig = float(np.sum(m[band])) / (2 * math.pi * R * dR)
        rey = (R / dR) * float(np.sum(m[band] * dvr[band] * dvp[band]))
        norm = 3 * math.pi * sig * R * R * math.sqrt(m_star / R ** 3) * NU0_CODE
        nu_t.append(-T / norm if norm > 0 else float("nan"))
        nu_r.append(rey / norm if norm > 0 else float("nan"))
    # the same across the whole disc (setup disc: 1.5-9 AU), for the radial profile of nu_eff
    prof_r, prof_t, prof_rey = [], [], []
    if setup != "annulus":
        for R in np.arange(1.25, 9.26, 0.25):
            band = np.abs(r - R) < 0.5 * dR
            sig = float(np.sum(m[band])) / (2 * math.pi * R * dR)
            norm = 3 * math.pi * sig * R * R * math.sqrt(m_star / R ** 3) * NU0_CODE
            prof_r.append(float(R))
            prof_t.append(-float(np.sum(torque[r < R])) / norm if norm > 0 else float("nan"))
            prof_rey.append((R / dR) * float(np.sum(m[band] * dvr[band] * dvp[band])) / norm if norm > 0 else float("nan"))
    # the hydrodynamic torque of the disc on each held annulus (minus the torque the annulus exerts
    # on the disc through the edge), in units of the viscous couple 3 pi nu0 Sigma_0 r^2 Omega of
    # the initial power law at the edge
    edge_torque = [float("nan"), float("nan")]
    e = sim.params.edges
    if e is not None:
        for k, (code, r_e) in enumerate(((1, e.r_in), (2, e.r_out))):
            held = g.buffer == code
            if held.any():
                couple = 3 * math.pi * NU0_CODE * e.sigma0 * r_e ** -e.slope * r_e * r_e * math.sqrt(m_star / r_e ** 3)
                edge_torque[k] = float(np.sum(torque[held])) / couple
    ph = float(math.hypot(np.sum(m * ahx), np.sum(m * ahy)) / max(np.sum(m * np.hypot(ahx, ahy)), 1e-300))
    lh = float(np.sum(torque) / max(np.sum(np.abs(torque)), 1e-300))
    sel = (r > 5.0) & (r < 5.4)
    hH = float(np.median(g.h[sel]) / (0.05 * 5.2)) if sel.any() else float("nan")
    return {"rms": rms, "rms_max": float(np.nanmax(rms_in)), "alpha_R": alpha_r,
            "radii": radii, "nu_torque": nu_t, "nu_reyn": nu_r,
            "nu_eff": [a + c for a, c in zip(nu_t, nu_r)],
            "profile_r": prof_r, "profile_nu_torque": prof_t, "profile_nu_reyn": prof_rey,
            "edge_torque": edge_torque,
            "p_hydro": ph, "l_hydro": lh, "lz": float(np.sum(np.where(g.buffer == 0, m, 0.0) * (x * g.vy - y * g.vx)) if g.buffer is not None
                        else np.sum(m * (x * g.vy - y * g.vx))),
            "hH": hH}


def main():
    if "--summary" in sys.argv:
        k = sys.argv.index("--summary")
        return summary(sys.argv[k + 1], sys.argv[1:k] + sys.argv[k + 2:])
    ap = argparse.ArgumentParser()
    ap.add_argument("--setup", choices=("annulus", "disc", "jupiter"), default="annulus")
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--orbits", type=float, default=6.0)
    ap.add_argument("--every", type=float, default=0.5)
    ap.add_argument("--variant", default="{}")
    ap.add_argument("--name", default="paper")
    ap.add_argument("--out", default=str(ROOT / "results" / "studies" / "quiet_disc.jsonl"))
    ap.add_argument("--summary", help="print the decision table of this JSON-lines file and exit (its own options: "
                                      "--orbits, --avg, --nu-avg, --band, --mass-at)")
    ap.add_argument("--snap-at", default="", help="orbits (comma-separated) at which to save particle npz files")
    ap.add_argument("--checkpoint", default=None, help="directory for restart files (the latest kept), "
                                                       "each with a JSON sidecar of the run's options")
    ap.add_argument("--checkpoint-every", type=float, default=10.0, help="orbits between restart files")
    ap.add_argument("--resume", default=None, help="a restart file written with --checkpoint, continued to --orbits")
    args = ap.parse_args()
    if args.checkpoint_every <= 0:
        ap.error("--checkpoint-every must be > 0 orbits")
    snaps = {round(float(v), 3) for v in args.snap_at.split(",") if v}
    spent = {"cpu": 0.0, "wall": 0.0}
    if args.resume:
        import xarray as xr
        side = Path(args.resume).with_suffix(".json")
        if not side.exists():
            ap.error(f"--resume: {side} (the run's options, written with the restart file) is missing")
        prev = json.loads(side.read_text())
        args.setup, args.n, change = prev["setup"], prev["n0"], prev["variant"]
        spent = {"cpu": prev["cpu"], "wall": prev["wall"]}
        with xr.open_dataset(args.resume) as ds:
            ds.load()
        sim = Simulation.from_dataset(ds, log=lambda msg: None)
        cfg = sim.cfg
    else:
        change = json.loads(args.variant)
        cfg = validate(merge(base_config(args.setup, args.n), change))
    sig_ratio = kernels.sigma_per_h(cfg["sph"]["kernel"]) / kernels.sigma_per_h("m4")
    cpu0, wall0 = time.process_time() - spent["cpu"], time.time() - spent["wall"]
    if not args.resume:
        sim = Simulation.from_config(cfg, log=lambda msg: None)
    m0 = sim.mass_initial
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    out = open(args.out, "a")

    def emit(orbit, status="ok"):
        # the disc between its boundaries; lost: removed, or beyond a boundary in a held annulus
        disc, beyond_in, beyond_out = sim.mass_split()
        row = {"name": args.name, "setup": args.setup, "n0": args.n, "variant": change, "orbit": orbit,
               "status": status, "n": int(sim.gas.n), "mass": disc / m0, "mass_integrated": sim.gas.disc_mass() / m0,
               "lost_in": (sim.ledger.lost_inner + beyond_in) / m0, "lost_out": (sim.ledger.lost_outer + beyond_out) / m0,
               "steps": sim.step_count, "disc_config": cfg["disc"],
               "cpu": time.process_time() - cpu0, "wall": time.time() - wall0}
        row.update(measure(sim, args.setup, cfg["eos"]["h_over_r"]))
        row["hH_eff"] = row["hH"] * sig_ratio
        out.write(json.dumps(row) + "\n")
        out.flush()
        print(f"{args.name} {orbit:5.1f} rms_max {row['rms_max']:.3f} aR {row['alpha_R']:+.2e} "
              f"nu {np.mean(row['nu_eff']):+.2f} (T {np.mean(row['nu_torque']):+.2f}) mass {row['mass']:.3f} "
              f"hH {row['hH']:.2f} steps {row['steps']} cpu {row['cpu']:.0f}", flush=True)

    def checkpoint():
        path = Path(sim.write_checkpoint(args.checkpoint, keep=1))
        path.with_suffix(".json").write_text(json.dumps(
            {"setup": args.setup, "n0": args.n, "variant": change, "name": args.name,
             "cpu": time.process_time() - cpu0, "wall": time.time() - wall0}))
        for old in Path(args.checkpoint).glob("restart_*.json"):   # sidecars of restart files no longer kept
            if not old.with_suffix(".nc").exists():
                old.unlink()

    unit = sim.params.output.time_unit
    k = int(round(sim.t / unit / args.every))
    if not args.resume:
        emit(0.0)
    while True:
        k += 1
        t_orb = args.every * k
        if t_orb > args.orbits + 1e-9:
            break
        try:
            while sim.t < t_orb * sim.params.output.time_unit - 1e-12:
                sim.step()
        except Exception as exc:   # a failed variant is a result too
            emit(sim.t / sim.params.output.time_unit, status=f"failed: {type(exc).__name__}: {exc}"[:400])
            break
        emit(t_orb)
        if args.checkpoint and (abs(t_orb / args.checkpoint_every - round(t_orb / args.checkpoint_every)) < 1e-6
                                or t_orb + args.every > args.orbits + 1e-9):
            checkpoint()
        if round(t_orb, 3) in snaps:
            g = sim.gas
            np.savez_compressed(Path(args.out).parent / f"snap_{args.setup}_{args.name}_{args.n}_{t_orb:g}.npz",
                                **{key: getattr(g, key) for key in ("x", "y", "vx", "vy", "h", "sigma", "m")})
    out.close()


def summary(path, rest):
    """The decision table of a JSON-lines file: per run, rms v_r/c_s at chosen orbits, alpha_R
    and nu_eff averages, disc mass kept, CPU per orbit."""
    from collections import OrderedDict
    ap = argparse.ArgumentParser(prog="quiet_disc.py --summary FILE")
    ap.add_argument("--orbits", default="1,2,3,4,6")
    ap.add_argument("--avg", default="10,50")
    ap.add_argument("--nu-avg", default="5,20")
    ap.add_argument("--band", default="max")
    ap.add_argument("--mass-at", default="20,50")
    ap.add_argument("--runs", default="", help="only these runs (comma-separated names), in this order")
    ap.add_argument("--plot", default="", help="also draw rms v_r/c_s and nu_eff against time of the runs into this file")
    args = ap.parse_args(rest)
    runs = OrderedDict()
    for line in open(path):
        row = json.loads(line)
        runs.setdefault((row.get("setup", "?"), row["name"], row["n0"]), []).append(row)
    if args.runs:
        names = args.runs.split(",")
        missing = sorted(set(names) - {k[1] for k in runs})
        if missing:
            raise SystemExit(f"--runs: no run named {', '.join(missing)} in {path}")
        runs = OrderedDict(sorted(((k, v) for k, v in runs.items() if k[1] in names), key=lambda kv: names.index(kv[0][1])))
    orbits = [float(o) for o in args.orbits.split(",")]
    a0, a1 = (float(v) for v in args.avg.split(","))
    n0, n1 = (float(v) for v in args.nu_avg.split(","))


    def val(row):
        if args.band == "max":
            return row["rms_max"]
        if args.band == "interior":   # annulus: 4.5-6.0 AU bands
            return max(row["rms"][1:4])
        if args.band == "all":
            return float(np.nanmax(row["rms"]))
        idx = {"4.0": 0, "4.5": 1, "5.0": 2, "5.5": 3, "6.0": 4}[args.band]
        return row["rms"][idx]


    print("| set-up | run | N | h/H | h/H eff | " + " | ".join(f"{o:g} orb" for o in orbits) +
          f" | alpha_R ({a0:g}-{a1:g}) | nu_eff/nu0 ({n0:g}-{n1:g}) [torque, Reynolds] | mass at " + "/".join(args.mass_at.split(",")) +
          " | mass end | cpu/orbit [s] | status |")
    print("|" + "---|" * (10 + len(orbits)))
    for (setup, name, n), rows in runs.items():
        by = {round(r["orbit"], 3): r for r in rows}
        cells = []
        for o in orbits:
            r = by.get(round(o, 3))
            cells.append(f"{val(r):.3f}" if r else "-")
        sel = [r for r in rows if a0 <= r["orbit"] <= a1 and r["status"] == "ok"]
        aR = f"{np.mean([r['alpha_R'] for r in sel]):+.1e}" if sel else "-"
        seln = [r for r in rows if n0 <= r["orbit"] <= n1 and r["status"] == "ok"]
        if seln:
            nu = np.mean([np.mean(r["nu_eff"]) for r in seln])
            nt = np.mean([np.mean(r["nu_torque"]) for r in seln])
            nr = np.mean([np.mean(r["nu_reyn"]) for r in seln])
            nus = f"{nu:.2f} [{nt:.2f}, {nr:.2f}]"
        else:
            nus = "-"
        last = rows[-1]
        hh = np.median([r["hH"] for r in rows])
        hhe = np.median([r["hH_eff"] for r in rows])
        cpu = last["cpu"] / max(last["orbit"], 1e-9)
        st = "ok" if last["status"] == "ok" else last["status"][:60]
        masses = "/".join(f"{by[round(float(o), 3)]['mass']:.3f}" if round(float(o), 3) in by else "-"
                          for o in args.mass_at.split(","))
        print(f"| {setup} | {name} | {n} | {hh:.2f} | {hhe:.2f} | " + " | ".join(cells) +
              f" | {aR} | {nus} | {masses} | {last['mass']:.3f} @ {last['orbit']:g} | {cpu:.1f} | {st} |")
    if args.plot:
        plot_runs(runs, args.plot, (n0, n1))


def plot_runs(runs, out, nu_window):
    """rms v_r/c_s (largest band in 3-8 AU) and nu_eff / nu0 (mean over the radii, with its torque
    part dashed) against time, one colour per run; the nu_eff averaging window shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax_rms, ax_nu) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    for (setup, name, n), rows in runs.items():
        rows = [r for r in rows if r["status"] == "ok"]
        t = [r["orbit"] for r in rows]
        line, = ax_rms.plot(t, [r["rms_max"] for r in rows], label=f"{name} (N = {n})")
        ax_nu.plot(t, [np.mean(r["nu_eff"]) for r in rows], color=line.get_color())
        ax_nu.plot(t, [np.mean(r["nu_torque"]) for r in rows], color=line.get_color(), ls="--", lw=0.8)
    ax_rms.set(xlabel="t [orbits at 5.2 AU]", ylabel="rms $v_r/c_s$ (largest 1 AU band, 3-8 AU)")
    ax_nu.set(xlabel="t [orbits at 5.2 AU]", ylabel=r"$\nu_{\rm eff}/\nu_0$ (4-7 AU; dashed: torque part)")
    ax_nu.axvspan(*nu_window, color="0.9", zorder=0)
    ax_rms.legend(fontsize=7)
    fig.savefig(out, dpi=120)
    print(f"plot: {out}")


if __name__ == "__main__":
    main()
