"""Stability stress tests (timestep safety, particle penetration, extremes, conservation) of the
default scheme.

Docs: docs/stability.md, "Timestep safety factor", "Particle penetration", "Extremes" and
"Long-run conservation" (results/stress/summary.md holds their tables).
Command: python studies/stress.py --jobs 2   (or `make stress`; one part: --parts safety)

    python studies/stress.py [--parts safety,penetration,extremes,conservation] [--jobs 2] [--quick]

Writes results/stress/{safety,penetration,extremes,conservation,conservation_series}.csv and
results/stress/summary.md (the tables of docs/stability.md). Every run is single-threaded
(NUMBA_NUM_THREADS=1) and `--jobs` runs go in parallel; the longest run goes first.

Low-resolution versions of the reference model (params/reference.yaml with the `figures`
profile's deviations: r_in = 2 AU, 60 neighbours), sized so the whole set takes ~25 min on 2
cores of a loaded machine:

- safety: integrator.safety in SAFETY on the reference model (H/r = 0.05) and the coldest disc
  (H/r = 0.025), N = 2000, 20 orbits. Per factor: whether it ran (or the stop message), the
  largest v^2 r / (G M_star) seen in any step (the energy blow-up check stops at 100), and the
  L1 error of the azimuthal Sigma(r) profile over 3-8 AU against the smallest factor,
  sum |S - S_ref| / sum S_ref. Noise floor: the same error between two lattice seeds at the
  smallest factor (a dt change cannot be resolved below it).
- penetration: the reference model (N = 4000, 4 orbits) with nu + bulk + XSPH, nu only,
  nu + bulk, nu + XSPH. Measure: radial-order flips of close pairs. Every 0.1 orbits between
  orbits 2 and 4, take the pairs closer than h_ij in the planet's annulus 3.7-6.7 AU (where the
  spiral wakes are strongest) whose radial separation exceeds 0.1 h_ij; a flip is such a pair
  whose radial order is reversed (again by more than 0.1 h_ij) at the next snapshot, i.e. one
  particle has passed through the other (shorter intervals see fewer reversals that large,
  longer ones mix in epicyclic and shear exchanges: 0.1 orbit separates the variants best). Reported as flips per pair per orbit, and the fraction
  of particles whose nearest neighbour is closer than 0.1 h (clumping, the other symptom).
- extremes: 10 Mjup fixed and free, a planet at 2.2 AU with r_in = 2 AU, nu = 0 with bulk only,
  200 particles, and a disc that loses most of its mass (nu = 1000 nu0). Each runs to the end
  or stops with an explicit SimulationError; the final state is checked for non-finite values.
- conservation: the migration setup (disc 2-13 AU, 3.33e-3 Msun, 1 Mjup at 5.2 AU free and
  growing from t = 0, no relaxation), N = 800, 40 neighbours, 200 steps per planet orbit,
  30,900 yr. Mass budget disc + beyond(inner) + beyond(outer) + accreted + lost(inner) +
  lost(outer) - initial, relative to the initial mass (disc: the disc's own particles between
  its boundaries; beyond: its particles past a boundary on their way through a held annulus);
  angular momentum budget L(t) + L carried off through each boundary + L removed at accretion
  + the channels of output.lz_budget - L(0), L of the disc's own particles and the bodies; the
  channels (`state.Ledger`) book the L_z that the held annuli and the damping zones take from
  the disc, and that the non-central hydrodynamic torques, the XSPH drift and the gas-planet
  gravity (the planet feels only the gas outside its Roche lobe, eq. 23) add. The table gives the
  residual without and with them.

Every mass, particle number and angular momentum here is the disc's own particles' (`Gas.disc`):
the held annuli beyond the boundaries (`disc.buffer`, on in the default scheme) are no part of
the disc, and at a follow or outflow edge their masses change with the disc's edge.
"""
from __future__ import annotations

import argparse
import copy
import csv
import math
import multiprocessing as mp
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "results", "stress")

SAFETY = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0]
BASE = {
    "disc": {"n_particles": 2000, "r_in": 2.0, "r_out": 10.0, "mass": 0.01, "seed": 1},
    "sph": {"n_neighbours": 60},
    "planets": [{"mass": 1.0, "a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
    "output": {"checkpoint_every": 1.0e9, "record_every": 0.1, "profile_every": 1.0e9,
               "profile_bins": 30, "map_pixels": 16, "progress_every": 1.0e9},
}
PROFILE_EDGES = (2.0, 10.0, 33)        # r_min, r_max, number of edges (0.25 AU bins)
L1_RANGE = (3.0, 8.0)                  # AU: the gap and its edges, away from the boundaries
ANNULUS = (3.7, 6.7)                   # AU: the planet's wakes, for the penetration measure


def merged(base, change):
    out = copy.deepcopy(base)
    for key, value in change.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


# ---------------------------------------------------------------------------------- cases
def cases(quick=False):
    scale = 0.25 if quick else 1.0
    out = []
    t_conv = 30900.0 * (0.02 if quick else 1.0)
    out.append(dict(part="conservation", name="migration_growing_N800", until=t_conv, user={
        "disc": {"n_particles": 800, "r_out": 13.0, "mass": 3.33e-3},
        "sph": {"n_neighbours": 40},
        "integrator": {"body_steps_per_orbit": 200},
        "planets": [{"mass": 1.0, "a": 5.2, "orbit": "free", "accretion": "growing"}],
        "output": {"time_unit": "yr", "record_every": 20.0, "lz_budget": True}}))
    t_safe = max(2.0, 20.0 * scale)
    for hr in (0.05, 0.025):
        for s in SAFETY:
            out.append(dict(part="safety", name=f"h{hr}_s{s:g}", h_over_r=hr, safety=s, seed=1,
                            until=t_safe, user={"eos": {"h_over_r": hr}, "integrator": {"safety": s}}))
        out.append(dict(part="safety", name=f"h{hr}_s{SAFETY[0]:g}_seed2", h_over_r=hr, safety=SAFETY[0],
                        seed=2, until=t_safe,
                        user={"eos": {"h_over_r": hr}, "integrator": {"safety": SAFETY[0]},
                              "disc": {"seed": 2}}))
    n_pen = 1000 if quick else 4000
    for name, vis in (("nu+bulk+xsph", {}), ("nu", {"bulk": False, "xsph": False}),
                      ("nu+bulk", {"xsph": False}), ("nu+xsph", {"bulk": False})):
        out.append(dict(part="penetration", name=name, until=4.0 * scale, snap_from=2.0 * scale,
                        snap_every=0.1 * scale, user={"disc": {"n_particles": n_pen}, "viscosity": vis}))
    t_ext = 3.0 * scale
    extremes = [
        ("10 Mjup fixed", {"planets": [{"mass": 10.0, "a": 5.2, "orbit": "fixed", "accretion": "fixed"}]}, t_ext),
        ("10 Mjup free growing", {"planets": [{"mass": 10.0, "a": 5.2, "orbit": "free", "accretion": "growing"}]}, t_ext),
        ("planet at 2.2 AU (r_in 2)", {"planets": [{"mass": 1.0, "a": 2.2, "orbit": "fixed", "accretion": "fixed"}]}, t_ext),
        ("nu = 0, bulk only", {"viscosity": {"nu": 0.0, "xsph": False}}, t_ext),
        ("200 particles", {"disc": {"n_particles": 200}}, 10.0 * scale),
        ("disc loses most mass (nu = 1000 nu0)", {"viscosity": {"nu": 1.0e18}}, 20.0 * scale),
    ]
    for name, user, until in extremes:
        out.append(dict(part="extremes", name=name, until=until, user=user))
    return out


# ---------------------------------------------------------------------------------- worker
def disc_lz(sim):
    """Angular momentum about the origin of the disc's own particles (the held annuli left out)
    and the bodies: the records' `lz`."""
    from sphcore import diagnostics
    g, b = sim.gas, sim.bodies
    x, y, vx, vy, m = g.own("x", "y", "vx", "vy", "m")
    return diagnostics.angular_momentum(x, y, vx, vy, m, b.x, b.y, b.vx, b.vy, b.m)


class Tracker:
    """Watches a run (the run itself is unchanged): the largest energy ratio v^2 r / (G M_star)
    of any step, and the angular momentum carried off by removed particles, per channel (inner
    boundary, outer boundary, accretion).

    The energy check of a step looks at the state before that step's removal, so the ratio is
    taken both in `removal` (all particles still there) and in `step` (after the step: the
    same state when nothing was removed, a subset of it otherwise), and of the state a run
    stopped in (`stopped`). The Lz of the particles removed through a boundary is summed from
    the removal codes (held particles are never removed); the accretion channel is what else
    the removal changed: `disc_lz` just before sim.remove_particles - just after - inner - outer
    (the run's remove_particles is wrapped, so nothing else that changes Lz in the step, such as
    the damping zones, enters the channel). Global stepping only: with individual steps the
    accreted particles' velocities are the half-kicked ones, not gas.vx, gas.vy."""

    def __init__(self, sim):
        if sim.params.integrator.individual:
            raise ValueError("Tracker: the accretion channel's Lz needs global stepping")
        self.emax = 0.0
        self.lz_in = self.lz_out = self.lz_acc = 0.0
        self.boundary_lz = (0.0, 0.0)   # Lz removed through (inner, outer) in the removal under way
        sim.hooks.on_removal.append(self.removal)
        sim.hooks.on_step.append(self.step)
        plain = sim.remove_particles

        def remove_particles(vel=None):
            before = disc_lz(sim)
            self.boundary_lz = (0.0, 0.0)
            try:
                plain(vel)
            finally:   # also when the removal emptied the run (a SimulationError)
                inner, outer = self.boundary_lz
                self.lz_in += inner
                self.lz_out += outer
                self.lz_acc += (before - disc_lz(sim)) - inner - outer
        sim.remove_particles = remove_particles

    def energy(self, sim):
        if sim.gas.n:
            ratio, _ = sim.energy_ratio()
            if math.isfinite(ratio):
                self.emax = max(self.emax, ratio)

    def removal(self, sim, code):
        self.energy(sim)
        g = sim.gas
        lz = g.m * (g.x * g.vy - g.y * g.vx)
        self.boundary_lz = (float(lz[code == 1].sum()), float(lz[code == 2].sum()))

    def step(self, sim):
        self.energy(sim)

    def stopped(self, sim, exc):
        """After a SimulationError: the checks after the evaluation (energy, timestep floor)
        raise with the state they checked."""
        if sim.gas.n == 0:
            return
        tb = exc.__traceback__
        while tb.tb_next is not None:
            tb = tb.tb_next
        if tb.tb_frame.f_code.co_name != "check_finite":   # a non-finite evaluation: no energy check ran
            self.energy(sim)


def _profile(sim):
    import numpy as np
    from sphcore import diagnostics
    edges = np.linspace(*PROFILE_EDGES)
    b = sim.bodies
    x, y, m = sim.gas.own("x", "y", "m")   # the disc's own particles
    return diagnostics.azimuthal_profile(x, y, m, edges, centre=(b.x[0], b.y[0]))


def _snapshot(sim):
    g, b = sim.gas, sim.bodies
    return dict(x=g.x - b.x[0], y=g.y - b.y[0], h=g.h.copy(), pid=g.pid.copy())


def _penetration(snaps, dt_orbits):
    """(flips per pair per orbit, mean close-pair fraction) over consecutive snapshots."""
    import numpy as np
    from scipy.spatial import cKDTree
    flips = pairs = 0
    close = []
    for a, b in zip(snaps[:-1], snaps[1:]):
        ra = np.hypot(a["x"], a["y"])
        pts = np.column_stack([a["x"], a["y"]])
        tree = cKDTree(pts)
        ij = tree.query_pairs(r=float(a["h"].max()), output_type="ndarray")
        i, j = ij[:, 0], ij[:, 1]
        hij = 0.5 * (a["h"][i] + a["h"][j])
        d = np.hypot(a["x"][i] - a["x"][j], a["y"][i] - a["y"][j])
        mid = 0.5 * (ra[i] + ra[j])
        sel = (d < hij) & (mid > ANNULUS[0]) & (mid < ANNULUS[1])
        i, j, hij = i[sel], j[sel], hij[sel]
        # the same pairs at the next snapshot (both particles still there)
        pos = {int(p): k for k, p in enumerate(b["pid"])}
        ib = np.array([pos.get(int(p), -1) for p in a["pid"][i]], dtype=np.int64)
        jb = np.array([pos.get(int(p), -1) for p in a["pid"][j]], dtype=np.int64)
        ok = (ib >= 0) & (jb >= 0)
        rb = np.hypot(b["x"], b["y"])
        dra = ra[i] - ra[j]
        drb = np.where(ok, rb[ib] - rb[jb], 0.0)
        eps = 0.1 * hij
        valid = ok & (np.abs(dra) > eps)
        flip = valid & (dra * drb < 0) & (np.abs(drb) > eps)
        flips += int(flip.sum())
        pairs += int(valid.sum())
        inside = (ra > ANNULUS[0]) & (ra < ANNULUS[1])
        dist, _ = tree.query(pts[inside], k=2)
        close.append(float(np.mean(dist[:, 1] < 0.1 * a["h"][inside])) if inside.any() else 0.0)
    rate = flips / pairs / dt_orbits if pairs else float("nan")
    return rate, float(np.mean(close)) if close else float("nan"), pairs // max(len(snaps) - 1, 1)


def run_case(case):
    import numpy as np
    from sphcore import config
    from sphcore.simulation import Simulation, SimulationError
    from sphcore.physics import buffers

    user = merged(BASE, case["user"])
    cfg = config.validate(user)
    t0 = time.perf_counter()
    sim = Simulation.from_config(cfg, log=lambda m: None)
    track = Tracker(sim)
    unit = sim.params.output.time_unit
    lz0 = disc_lz(sim)
    held0 = buffers.held_lz(sim.gas)
    status, message = "ran", ""
    snaps, series = [], []
    next_snap = case.get("snap_from", math.inf) * unit
    next_series = 0.0
    until = case["until"] * unit
    every_series = 500.0 * unit if case["part"] == "conservation" else math.inf

    def budget():
        disc, beyond_in, beyond_out = sim.mass_split()   # the disc's own particles only
        acc = float(sim.bodies.accreted[1:].sum())
        led = sim.ledger
        m_res = (disc + beyond_in + beyond_out + acc + led.lost_inner + led.lost_outer
                 - sim.mass_initial) / sim.mass_initial
        lz = disc_lz(sim)
        a, e = sim.elements()
        # the channels of output.lz_budget (`state.Ledger`; tests/test_lz_budget.py): what the held
        # annuli's resets took (with their own L_z change), the damping zones, the hydrodynamic
        # pairs' torques, the XSPH drift and the gas-body gravity's asymmetry (eq. 23)
        held_change = buffers.held_lz(sim.gas) - held0 if sim.lz_ledger is not None else 0.0
        held = led.lz_held + held_change
        booked = held_change + led.lz_booked()
        return dict(t=sim.t / unit, n=sim.gas.n_disc, disc_mass=disc, beyond_inner=beyond_in,
                    beyond_outer=beyond_out, accreted=acc,
                    lost_inner=led.lost_inner, lost_outer=led.lost_outer, mass_residual=m_res,
                    lz=lz / lz0, lz_lost_inner=track.lz_in / lz0, lz_lost_outer=track.lz_out / lz0,
                    lz_accretion=track.lz_acc / lz0, lz_held=held / lz0, lz_damping=led.lz_damping / lz0,
                    lz_scheme=led.lz_scheme / lz0, lz_xsph=led.lz_xsph / lz0, lz_gravity=led.lz_gravity / lz0,
                    lz_residual_unbooked=(lz + track.lz_in + track.lz_out + track.lz_acc - lz0) / lz0,
                    lz_residual=(lz + track.lz_in + track.lz_out + track.lz_acc + booked - lz0) / lz0,
                    planet_a=float(a[0]), planet_m_mjup=float(sim.bodies.m[1]) / 9.547919e-4)

    try:
        while sim.t < until:
            if sim.t >= next_snap:
                snaps.append(_snapshot(sim))
                next_snap += case["snap_every"] * unit
            if sim.t >= next_series:
                series.append(budget())
                next_series += every_series
            sim.step()
    except SimulationError as exc:
        status, message = "stopped", str(exc)
        track.stopped(sim, exc)
    wall = time.perf_counter() - t0
    g = sim.gas
    finite = all(bool(np.all(np.isfinite(getattr(g, k)))) for k in ("x", "y", "vx", "vy", "sigma", "h"))
    row = dict(part=case["part"], name=case["name"], status=status, message=message,
               t_end=sim.t / unit, until=case["until"], steps=sim.step_count,
               n_end=g.n_disc, n_start=cfg["disc"]["n_particles"],
               mass_left=sim.mass_split()[0] / sim.mass_initial,   # between the boundaries
               emax=track.emax, finite_state=finite, wall_s=round(wall, 1))
    extra = {}
    if case["part"] == "safety":
        row.update(h_over_r=case["h_over_r"], safety=case["safety"], seed=case["seed"])
        extra["profile"] = _profile(sim) if status == "ran" else None
    if case["part"] == "penetration":
        row["flip_rate"], row["close_fraction"], row["pairs_per_snapshot"] = \
            _penetration(snaps, case["snap_every"])
    if case["part"] == "conservation":
        series.append(budget())
        extra["series"] = series
        row.update({k: v for k, v in series[-1].items() if k not in ("t", "n")})
    print(f"[{row['wall_s']:7.1f} s] {case['part']:>12} {case['name']:<36} {status} "
          f"steps={sim.step_count} emax={track.emax:.3g} {message[:160]}", flush=True)
    return row, extra


# ---------------------------------------------------------------------------------- output
def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def analyse_safety(results):
    import numpy as np
    edges = np.linspace(*PROFILE_EDGES)
    centres = 0.5 * (edges[1:] + edges[:-1])
    sel = (centres > L1_RANGE[0]) & (centres < L1_RANGE[1])
    rows = []
    for hr in (0.05, 0.025):
        mine = [(r, e) for r, e in results if r["part"] == "safety" and r["h_over_r"] == hr]
        ref = next(e["profile"] for r, e in mine if r["safety"] == SAFETY[0] and r["seed"] == 1)
        noise = next(e["profile"] for r, e in mine if r["seed"] == 2)
        floor = float(np.abs(noise[sel] - ref[sel]).sum() / ref[sel].sum()) if noise is not None else float("nan")
        for r, e in mine:
            if e["profile"] is not None and ref is not None:
                r["l1_vs_smallest"] = float(np.abs(e["profile"][sel] - ref[sel]).sum() / ref[sel].sum())
                k = int(np.argmin(np.abs(centres - 5.2)))
                r["sigma_at_planet_over_smallest"] = float(e["profile"][k] / ref[k]) if ref[k] > 0 else float("nan")
            else:
                r["l1_vs_smallest"] = float("nan")
            r["seed_noise_floor"] = floor
            rows.append(r)
    return rows


def summary_md(rows_by_part, wall_total, args):
    lines = [f"Generated by `{' '.join(['python studies/stress.py'] + sys.argv[1:])}` "
             f"({wall_total / 60:.1f} min wall, {args.jobs} jobs).", ""]
    if rows_by_part.get("safety"):
        lines += ["### Timestep safety factor (N = 2000, 20 orbits; L1 of Sigma(r) over 3-8 AU vs the smallest factor)",
                  "", "| H/r | safety | outcome | steps | max v^2 r/GM | L1 vs smallest | seed-noise floor | Sigma(r_p) / smallest |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in rows_by_part["safety"]:
            if r["seed"] != 1:
                continue
            out = "ran" if r["status"] == "ran" else f"stopped at t = {r['t_end']:.3g}: {r['message'][:70]}"
            lines.append(f"| {r['h_over_r']} | {r['safety']:g} | {out} | {r['steps']} | {r['emax']:.3g} | "
                         f"{r['l1_vs_smallest']:.3f} | {r['seed_noise_floor']:.3f} | "
                         f"{r.get('sigma_at_planet_over_smallest', float('nan')):.2f} |")
        lines.append("")
    if rows_by_part.get("penetration"):
        lines += ["### Particle penetration (N = 4000, orbits 2-4, annulus 3.7-6.7 AU)", "",
                  "| terms | radial-order flips per pair per orbit | nearest neighbour < 0.1 h | outcome |",
                  "| --- | --- | --- | --- |"]
        for r in rows_by_part["penetration"]:
            lines.append(f"| {r['name']} | {r['flip_rate']:.4f} | {r['close_fraction']:.4f} | {r['status']} |")
        lines.append("")
    if rows_by_part.get("extremes"):
        lines += ["### Extremes (N = 2000 unless stated)", "",
                  "| case | outcome | t_end / until [orbits] | N end | disc mass left | max v^2 r/GM | state finite |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in rows_by_part["extremes"]:
            out = "ran" if r["status"] == "ran" else f"stopped: {r['message'][:90]}"
            lines.append(f"| {r['name']} | {out} | {r['t_end']:.3g} / {r['until']:g} | {r['n_end']} | "
                         f"{r['mass_left']:.3f} | {r['emax']:.3g} | {r['finite_state']} |")
        lines.append("")
    if rows_by_part.get("conservation"):
        r = rows_by_part["conservation"][0]
        lines += ["### Long-run conservation (migration setup, N = 800, 1 Mjup free + growing)", "",
                  "| quantity | value |", "| --- | --- |",
                  f"| outcome | {r['status']} to t = {r['t_end']:.4g} yr, {r['steps']} steps |",
                  f"| disc mass left / initial | {r['mass_left']:.4f} |",
                  f"| beyond the inner / outer boundary, in transit [Msun] | {r['beyond_inner']:.4g} / {r['beyond_outer']:.4g} |",
                  f"| accreted / lost inner / lost outer [Msun] | {r['accreted']:.4g} / {r['lost_inner']:.4g} / {r['lost_outer']:.4g} |",
                  f"| mass budget residual (relative) | {r['mass_residual']:.2e} |",
                  f"| L(t)/L(0) | {r['lz']:.5f} |",
                  f"| L lost inner / outer / at accretion [L(0)] | {r['lz_lost_inner']:.4f} / {r['lz_lost_outer']:.4f} / {r['lz_accretion']:.2e} |",
                  f"| L taken by the held annuli / the damping zones [L(0)] | {r['lz_held']:.4f} / {r['lz_damping']:.4f} |",
                  f"| L added by the hydrodynamic torques / the XSPH drift / the gas-planet gravity [L(0)] | "
                  f"{r['lz_scheme']:.4f} / {r['lz_xsph']:.4f} / {r['lz_gravity']:.4f} |",
                  f"| L budget residual without / with these channels [L(0)] | {r['lz_residual_unbooked']:.2e} / "
                  f"{r['lz_residual']:.2e} |",
                  f"| planet a, mass at the end | {r['planet_a']:.3f} AU, {r['planet_m_mjup']:.3f} Mjup |",
                  f"| max v^2 r/GM | {r['emax']:.3g} |", ""]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="conservation,safety,penetration,extremes")
    parser.add_argument("--jobs", type=int, default=int(os.environ.get("CORES", 2)))
    parser.add_argument("--quick", action="store_true", help="shortened runs (a smoke test)")
    parser.add_argument("--out", default=OUT)
    args = parser.parse_args(argv)
    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(ROOT, ".numba_cache"))
    parts = args.parts.split(",")
    todo = [c for c in cases(args.quick) if c["part"] in parts]
    # longest first: the conservation run, then by particle-steps (~ N / safety * until)
    todo.sort(key=lambda c: (c["part"] != "conservation", -c["until"] / c.get("safety", 1.0)))
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(args.jobs, maxtasksperchild=4) as pool:
        results = pool.map(run_case, todo, chunksize=1)
    wall = time.perf_counter() - t0
    by_part = {}
    for part in parts:
        mine = [(r, e) for r, e in results if r["part"] == part]
        if not mine:
            continue
        rows = analyse_safety(mine) if part == "safety" else [r for r, _ in mine]
        by_part[part] = rows
        write_csv(os.path.join(args.out, f"{part}.csv"), rows)
        if part == "conservation":
            write_csv(os.path.join(args.out, "conservation_series.csv"), mine[0][1]["series"])
    text = summary_md(by_part, wall, args)
    with open(os.path.join(args.out, "summary.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)
    bad = [r for rows in by_part.values() for r in rows if not r["finite_state"] and r["status"] == "ran"]
    if bad:
        print("NON-FINITE STATE WITHOUT A STOP:", [r["name"] for r in bad], file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
