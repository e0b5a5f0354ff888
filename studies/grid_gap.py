"""The reference gap against a grid code: L1 and gap depth of the SPH profile against FARGO3D,
with the CPU time it cost (docs/stability.md, "Against the grid code"; its Pareto plot).

    python studies/grid_gap.py --n 16000 [--neighbours 60] [--orbits 20] [--threads 1]
                               [--variant '{"scheme": "paper"}'] [--name LABEL] [--seed 1]
                               [--save DIR] [--resume DIR/restart.nc]
    python studies/grid_gap.py --summary          # the table, the Pareto and the profiles

Set-up (that of the grid reference, studies/refs/README.md): the reference disc (1-10 AU,
0.01 Msun, Sigma ~ r^-3/4, H/r = 0.05, nu = 1e15 cm^2/s) with a Jupiter on a fixed circular
orbit at 5.2 AU that accretes nothing, its potential softened by 0.63 Roche radii
(`gravity.gas_softening`, = 0.6 H at the planet as on the grid), the code's default scheme with
individual timesteps, `--neighbours` neighbours (default 60), `disc.n_particles` = --n. A
`--variant` (JSON, merged section by section) changes anything else; the label is --name.

Measured at 0, 1, 10 and 20 orbits (the grid's snapshots; the first step at or after each) and
at 50 and 100 orbits when the run gets there:
- the SPH profile, two ways: the azimuthal mean of the SPH field sum_j m_j W(r - r_j, h_j) at
  the grid's radii (`sphcore.diagnostics.azimuthal_profile_kernel`: the primary numbers), and
  the mass in 60 annuli over 1-10 AU over their area (the workflow's `sigma` profiles: the
  `bins_` numbers). The annuli alias the initial ring lattice (L1 0.15 against the grid at
  t = 0 at N = 16,000; the kernel profile 5e-4), and shear keeps the rings;
- L1 = sum |Sigma_sph - Sigma_grid| / sum Sigma_grid over the grid's radii in 3.5-7.5 AU (the
  annuli's profile interpolated linearly to them), where the grid has the snapshot; also without
  the radii within one Roche radius of the orbit (the planet's bound envelope: isothermal gas in
  the softened potential piles up to a density that each code resolves differently);
- f_min: the minimum of f = Sigma / Sigma_0 in 3.64-6.76 AU (Sigma_0 the initial power law),
  with its radius; the edge peaks (the maxima of f in 3.5-5.2 and 5.2-7.5 AU, with radii) and
  the gap width between the half-depth points f = (1 + f_min) / 2 on both sides of the
  minimum; the same numbers of the grid where it has the snapshot;
- the disc mass between the edges over the initial one.
CPU and wall time cover the evolution only (numba compilation is done first on a small disc).
One JSON line per run is appended to results/studies/grid_gap.jsonl (with the profiles);
`--summary` prints the Markdown table of every line and draws results/studies/grid_gap_pareto.png
(L1 at 20 orbits against CPU hours; runs continued past 20 orbits are left out, runs whose line
carries a `cpu_note` are drawn hollow) and grid_gap_profiles.png (f(r) at 10 and 20 orbits, of
the runs PROFILE_RUNS when present).
`--save DIR` writes a restart file at the end, `--resume FILE` continues such a run to --orbits
(its CPU time is added to the saved run's).
"""
import argparse
import copy
import fcntl
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))   # the helpers shared with the benchmarks
import _util  # noqa: E402
REF = Path(__file__).resolve().parent / "refs" / "grid_gap_reference.csv"
OUT = ROOT / "results" / "studies"
A_PLANET = 5.2
L1_RANGE = (3.5, 7.5)        # where the two codes' boundary treatments do not matter
GAP_RANGE = (3.64, 6.76)     # where the gap minimum is sought (0.7-1.3 a_p)
SNAPSHOTS = (0.0, 1.0, 10.0, 20.0, 50.0, 100.0)   # orbits
GRID_COLUMNS = {0.0: "sigma_t0", 1.0: "sigma_1orb", 10.0: "sigma_10orb", 20.0: "sigma_20orb"}
BINS, R_MIN, R_MAX = 60, 1.0, 10.0
Q_PLANET = 9.55e-4           # 1 Mjup / 1 Msun
# the runs drawn in the profile plot when present (every run is in the table): the default, the
# paper's scheme, the default's best point, and the MFM from 16,000 to 64,000 particles
PROFILE_RUNS = ("default", "paper", "N32k-nb30", "mfm_central", "mfm32k_central", "mfm56k", "mfm64k")
DISC = {"r_in": 1.0, "r_out": 10.0, "mass": 0.01, "sigma_slope": 0.75}   # the grid's disc (studies/refs)


def grid_reference():
    """(r [AU], {orbits: Sigma [g/cm^2]}) of the grid code."""
    import numpy as np
    data = np.genfromtxt(REF, delimiter=",", names=True)
    return data["r_au"], {t: data[c] for t, c in GRID_COLUMNS.items()}


def config(n, neighbours, seed, variant):
    from sphcore.config import validate
    cfg = {
        "name": "grid_gap",
        "disc": {"n_particles": n, **DISC, "seed": seed},
        "eos": {"h_over_r": 0.05},
        "viscosity": {"nu": 1.0e15},
        "sph": {"n_neighbours": neighbours},
        "gravity": {"gas_softening": 0.63},
        "planets": [{"mass": 1.0, "a": A_PLANET, "orbit": "fixed", "accretion": "none"}],
        "integrator": {"individual": True},
        "output": {"t_ref_radius": A_PLANET, "checkpoint_every": 1e9, "record_every": 1e9, "profile_every": 1e9,
                   "progress_every": 1e9, "profile_bins": BINS, "profile_r_min": R_MIN, "profile_r_max": R_MAX},
    }
    return validate(_util.merge(cfg, variant))


def gap_numbers(r, f):
    """f_min and its radius, the edge peaks, the half-depth width of a profile f(r) = Sigma/Sigma_0.
    The band within one Roche radius of the orbit (the planet's envelope) is left out: the
    minimum and the peaks are sought outside it, 2 R_L away for the peaks, and the walk from the
    minimum to the half-depth points steps over it."""
    import numpy as np
    from sphcore.analytic import eggleton_roche_radius
    r, f = np.asarray(r), np.asarray(f)
    r_l = eggleton_roche_radius(Q_PLANET, A_PLANET)
    ok = np.isfinite(f)
    band = np.abs(r - A_PLANET) < r_l
    inside = ok & ~band & (r >= GAP_RANGE[0]) & (r <= GAP_RANGE[1])
    k = np.flatnonzero(inside)[np.argmin(f[inside])]
    f_min, r_min = float(f[k]), float(r[k])
    out = {"f_min": f_min, "r_min": r_min}
    far = np.abs(r - A_PLANET) >= 2.0 * r_l
    for side, sel in (("in", ok & far & (r >= L1_RANGE[0]) & (r <= A_PLANET)),
                      ("out", ok & far & (r >= A_PLANET) & (r <= L1_RANGE[1]))):
        j = np.flatnonzero(sel)[np.argmax(f[sel])]
        out[f"peak_{side}"], out[f"r_peak_{side}"] = float(f[j]), float(r[j])
    half = 0.5 * (1.0 + f_min)
    edges = []
    for step in (-1, 1):        # walk out from the minimum to the first crossing of half depth
        j = k
        while 0 <= j + step < r.size and ok[j + step] and (f[j + step] < half or band[j + step]):
            j += step
        if not (0 <= j + step < r.size and ok[j + step]):
            edges.append(float("nan"))
            continue
        lo, hi = f[j], f[j + step]
        edges.append(float(r[j] + (r[j + step] - r[j]) * (half - lo) / (hi - lo)) if hi != lo else float(r[j]))
    out["width"] = edges[1] - edges[0]
    return out


def l1_against_grid(r_sph, sigma_sph, r_grid, sigma_grid, exclude_roche=False):
    """L1 over the grid's radii in L1_RANGE; with exclude_roche, without the radii within one
    Roche radius of the planet's orbit (the bound envelope, resolved differently by the codes)."""
    import numpy as np
    from sphcore.analytic import eggleton_roche_radius
    ok = np.isfinite(sigma_sph)
    sel = (r_grid >= L1_RANGE[0]) & (r_grid <= L1_RANGE[1])
    if exclude_roche:
        sel &= np.abs(r_grid - A_PLANET) >= eggleton_roche_radius(Q_PLANET, A_PLANET)
    s = np.interp(r_grid[sel], r_sph[ok], sigma_sph[ok])
    return float(np.sum(np.abs(s - sigma_grid[sel])) / np.sum(sigma_grid[sel]))


def measure(sim, t_orbits, r_grid, grid):
    """The numbers of one snapshot (module docstring)."""
    import numpy as np
    from sphcore import diagnostics, initial, units
    gas, b = sim.gas, sim.bodies
    d = sim.cfg["disc"]
    x, y, m, h = gas.own("x", "y", "m", "h")
    centre = (b.x[0], b.y[0])

    def f_of(r, sigma_cgs):
        return sigma_cgs / units.sigma_code_to_cgs(initial.power_law_sigma(r, d["mass"], d["r_in"], d["r_out"],
                                                                            d["sigma_slope"]))
    # the kernel profile at the grid's radii (3-8 AU: the L1 range and the plots)
    sel = (r_grid >= 3.0) & (r_grid <= 8.0)
    rk = r_grid[sel]
    sigma_k = units.sigma_code_to_cgs(diagnostics.azimuthal_profile_kernel(x, y, m, h, rk, centre=centre))
    # the mass in annuli
    edges = sim.params.output.r_edges
    rc = diagnostics.bin_centres(edges)
    sigma_b = units.sigma_code_to_cgs(np.asarray(diagnostics.azimuthal_profile(x, y, m, edges, centre=centre)))
    row = {"t_orbits": t_orbits, "t_actual": sim.t / sim.params.output.time_unit,
           "mass_kept": sim.mass_split()[0] / sim.mass_initial, **gap_numbers(rk, f_of(rk, sigma_k)),
           **{f"bins_{k}": v for k, v in gap_numbers(rc, f_of(rc, sigma_b)).items()},
           "r": [float(v) for v in rk], "sigma": [float(v) for v in sigma_k],
           "r_bins": [float(v) for v in rc], "sigma_bins": [float(v) for v in sigma_b]}
    if t_orbits in grid:
        row["L1"] = l1_against_grid(rk, sigma_k, r_grid, grid[t_orbits])
        row["bins_L1"] = l1_against_grid(rc, sigma_b, r_grid, grid[t_orbits])
        g = gap_numbers(r_grid, grid[t_orbits] / grid[0.0])
        row.update({f"grid_{k}": v for k, v in g.items()})
    return row


def _warm(neighbours, variant):
    """Compile the kernels on a 600-particle disc of the run's options. A graded mass law
    (disc.max_h_over_H) cannot be met by 600 particles; it changes the masses, not what is
    compiled, so the small disc has equal masses."""
    from sphcore.simulation import Simulation
    small = copy.deepcopy(variant)
    small.get("disc", {}).pop("max_h_over_H", None)
    sim = Simulation.from_config(config(600, min(neighbours, 30), 1, small), log=lambda m: None)
    for _ in range(2):
        sim.step()


def run(args):
    import numpy as np
    from sphcore.initial import initial_h
    from sphcore.params import law_from_config
    from sphcore.io import project_version
    from sphcore.simulation import Simulation
    variant = json.loads(args.variant)
    r_grid, grid = grid_reference()
    prev = None
    if args.resume:
        import xarray as xr
        with xr.open_dataset(args.resume) as ds:
            ds.load()
        sim = Simulation.from_dataset(ds, log=lambda m: None)
        prev = json.loads(Path(args.resume).with_suffix(".json").read_text())
        cfg = sim.cfg
    else:
        cfg = config(args.n, args.neighbours, args.seed, variant)
    _warm(cfg["sph"]["n_neighbours"], variant if not args.resume else {})
    if not args.resume:
        sim = Simulation.from_config(cfg, log=lambda m: None)
    unit = sim.params.output.time_unit
    d = cfg["disc"]
    h_over_H = initial_h(A_PLANET, d["n_particles"], d["r_in"], d["r_out"], d["mass"], d["sigma_slope"],
                         cfg["sph"]["n_neighbours"], law_from_config(cfg)) / (cfg["eos"]["h_over_r"] * A_PLANET)
    snaps = list(prev["snapshots"]) if prev else []
    done = {s["t_orbits"] for s in snaps}
    todo = [t for t in SNAPSHOTS if t <= args.orbits + 1e-9 and t not in done]
    cpu0, wall0 = (prev["cpu_s"], prev["wall_s"]) if prev else (0.0, 0.0)
    commit = project_version()   # the code of this run; a resumed run keeps the earlier one(s) too
    if prev and prev.get("commit", "unknown") != commit:
        commit = f"{prev.get('commit', 'unknown')}, then {commit}"
    c0, w0, last = time.process_time(), time.perf_counter(), time.perf_counter()
    steps = 0
    while todo:
        if sim.t >= todo[0] * unit - 1e-12:
            snaps.append(measure(sim, todo.pop(0), r_grid, grid))
            s = snaps[-1]
            print(f"[grid_gap] {args.name}: {s['t_orbits']:g} orbits, f_min {s['f_min']:.3f}"
                  + (f", L1 {s['L1']:.3f}" if "L1" in s else "") + f", CPU {cpu0 + time.process_time() - c0:.0f} s",
                  file=sys.stderr, flush=True)
            continue
        sim.step()
        steps += 1
        if time.perf_counter() - last > 60:
            last = time.perf_counter()
            print(f"[grid_gap] {args.name}: t = {sim.t / unit:.2f} orbits, {steps} steps, "
                  f"CPU {cpu0 + time.process_time() - c0:.0f} s", file=sys.stderr, flush=True)
    result = {"name": args.name, "n": d["n_particles"], "neighbours": cfg["sph"]["n_neighbours"],
              "scheme": cfg["scheme"], "variant": prev["variant"] if prev else variant, "seed": d["seed"],
              "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0")), "h_over_H": float(h_over_H),
              "orbits": args.orbits, "cpu_s": cpu0 + time.process_time() - c0,
              "wall_s": wall0 + time.perf_counter() - w0, "load": os.getloadavg()[0], "commit": commit,
              "snapshots": snaps}
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "grid_gap.jsonl", "a") as fh:       # runs may end together: one line under a lock
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.write(json.dumps(result) + "\n")
    if args.save:
        path = Path(sim.write_checkpoint(args.save, keep=1))
        path.with_suffix(".json").write_text(json.dumps(result))
        print(f"[grid_gap] restart file {path}", file=sys.stderr)
    print(summary_line(result))


def _snap(r, t):
    return next((s for s in r["snapshots"] if s["t_orbits"] == t), None)


def summary_line(r):
    import numpy as np
    cells = [r["name"], f"{r['n']:,}", str(r["neighbours"]), f"{r['h_over_H']:.2f}", r["scheme"],
             json.dumps(r["variant"]) if r["variant"] else "-"]
    s20 = _snap(r, 20.0)
    cells.append(f"{r['cpu_s'] / 3600 * 20.0 / r['orbits']:.3f}" + ("" if s20 else " (scaled)"))
    from sphcore import initial, units
    r_grid, grid = grid_reference()
    for s in r["snapshots"]:          # again from the stored profile, so that every line is judged alike
        rk, sk = np.asarray(s["r"]), np.asarray(s["sigma"])
        s.update(gap_numbers(rk, sk / units.sigma_code_to_cgs(initial.power_law_sigma(rk, DISC["mass"], DISC["r_in"], DISC["r_out"],
                                                                                    DISC["sigma_slope"]))))
        if s["t_orbits"] in grid:
            s["L1_no_roche"] = l1_against_grid(rk, sk, r_grid, grid[s["t_orbits"]], exclude_roche=True)
    for key, fmt in (("L1", "{:.3f}"), ("L1_no_roche", "{:.3f}"), ("bins_L1", "{:.3f}"), ("f_min", "{:.3f}"),
                     ("bins_f_min", "{:.3f}"), ("mass_kept", "{:.3f}")):
        vals = [_snap(r, t) for t in (10.0, 20.0)]
        cells.append(" / ".join(fmt.format(v[key]) if v and key in v else "-" for v in vals))
    return "| " + " | ".join(cells) + " |"


def summary():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    rows = [json.loads(line) for line in open(OUT / "grid_gap.jsonl")]
    print("| run | N | neighbours | h/H at 5.2 AU | scheme | variant | CPU h per 20 orbits | L1 at 10 / 20 | "
          "L1 without r_p +- R_L | L1 of the annuli | f_min at 10 / 20 (grid 0.589 / 0.464) | f_min of the annuli | mass kept at 10 / 20 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(summary_line(r))
    later = rows
    if later:
        print("\n| run | orbits | f_min (r) | inner peak (r) | outer peak (r) | half-depth width [AU] | mass kept |")
        print("|---|---|---|---|---|---|---|")
        for r in later:
            for s in r["snapshots"]:
                if s["t_orbits"] >= 10:
                    print(f"| {r['name']} | {s['t_orbits']:g} | {s['f_min']:.3f} ({s['r_min']:.2f}) | "
                          f"{s['peak_in']:.2f} ({s['r_peak_in']:.2f}) | {s['peak_out']:.2f} ({s['r_peak_out']:.2f}) | "
                          f"{s['width']:.2f} | {s['mass_kept']:.3f} |")
        r_grid, grid = grid_reference()
        for t in (10.0, 20.0):
            g = gap_numbers(r_grid, grid[t] / grid[0.0])
            print(f"| grid | {t:g} | {g['f_min']:.3f} ({g['r_min']:.2f}) | {g['peak_in']:.2f} ({g['r_peak_in']:.2f}) | "
                  f"{g['peak_out']:.2f} ({g['r_peak_out']:.2f}) | {g['width']:.2f} | - |")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in rows:
        s = _snap(r, 20.0)
        if s is None or r["orbits"] > 20.0 + 1e-9:
            continue   # a run continued past 20 orbits: its CPU covers more than the 20 orbits
        cpu_h = r["cpu_s"] / 3600 * 20.0 / r["orbits"]
        color = "k" if r["scheme"] == "quiet" and not r["variant"] else ("C1" if r["scheme"] == "mfm" else "C0")
        ax.plot(cpu_h, s["L1"], "o", color=color, mfc="none" if r.get("cpu_note") else color)
        ax.annotate(f"{r['name']}", (cpu_h, s["L1"]), textcoords="offset points", xytext=(4, 3), fontsize=7)
    # the grid code's own point: 100 orbits in 23 min on one core of this machine kind (the
    # reference's README); its L1 against its own 256 x 512 run is at most the 1-3 % by which the
    # two differ in 3.5-7 AU, drawn as an upper limit at 0.03
    grid_cpu_h = 23.0 / 60.0 * 20.0 / 100.0
    ax.errorbar([grid_cpu_h], [0.03], yerr=[[0.012], [0.0]], uplims=[True], fmt="s", color="k", mfc="w", ms=6)
    ax.annotate("grid code 192 x 384\n(L1 vs 256 x 512 <= 0.03)", (grid_cpu_h, 0.03), textcoords="offset points",
                xytext=(6, -4), fontsize=7)
    ax.plot([], [], "ko", label="default scheme")
    ax.plot([], [], "o", color="C0", label="SPH variants")
    ax.plot([], [], "o", color="C1", label="MFM")
    ax.plot([], [], "o", color="C1", mfc="none", label="MFM, CPU of the scalar passes")
    ax.legend(fontsize=7, loc="lower right")
    ax.axhline(0.10, color="grey", ls="--", lw=0.8)
    ax.axvline(0.25, color="grey", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU hours for 20 orbits")
    ax.set_ylabel("L1 against the grid code at 20 orbits")
    ax.set_title("reference gap: error against CPU (target: L1 <= 0.10 under 0.25 CPU h)", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "grid_gap_pareto.png", dpi=120)
    r_grid, grid = grid_reference()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, t in zip(axes, (10.0, 20.0)):
        ax.plot(r_grid, grid[t] / grid[0.0], "k-", lw=2, label="FARGO3D 192 x 384")
        for r in rows:
            s = _snap(r, t)
            if s is None or (PROFILE_RUNS and r["name"] not in PROFILE_RUNS):
                continue
            rc, sig = np.asarray(s["r"]), np.asarray(s["sigma"])
            f = sig / np.interp(rc, r_grid, grid[0.0])     # the grid's Sigma_0, within 0.03 % of the power law
            ax.plot(rc, f, lw=1, label=f"{r['name']} (L1 {s['L1']:.3f})")
        ax.set_xlim(3.0, 8.0)
        ax.axvspan(*L1_RANGE, color="0.95", zorder=0)
        ax.set_xlabel("r [AU]")
        ax.set_title(f"{t:g} orbits")
    axes[0].set_ylabel(r"$\Sigma / \Sigma_0$")
    handles, labels = axes[1].get_legend_handles_labels()   # the 20-orbit L1 in the labels, in the emptier panel
    axes[0].legend(handles, labels, fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(OUT / "grid_gap_profiles.png", dpi=120)
    print(f"\nwrote {OUT / 'grid_gap_pareto.png'} and {OUT / 'grid_gap_profiles.png'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=16000, help="disc particles")
    ap.add_argument("--neighbours", type=int, default=60)
    ap.add_argument("--orbits", type=float, default=20.0)
    ap.add_argument("--threads", type=int, default=1, help="numba threads (1: CPU time unaffected by a loaded machine)")
    ap.add_argument("--seed", type=int, default=1, help="disc.seed (the lattice's ring phases)")
    ap.add_argument("--variant", default="{}", help="JSON changes to the configuration, section by section")
    ap.add_argument("--name", default=None, help="label of the run (default: N and the variant)")
    ap.add_argument("--save", default=None, help="directory for a restart file at the end")
    ap.add_argument("--resume", default=None, help="a restart file written with --save, continued to --orbits")
    ap.add_argument("--summary", action="store_true", help="the table and plots of results/studies/grid_gap.jsonl")
    args = ap.parse_args()
    if args.summary:
        return summary()
    os.environ["NUMBA_NUM_THREADS"] = str(args.threads)   # before numba is imported
    sys.path.insert(0, str(ROOT))
    if args.name is None:
        args.name = f"N{args.n}-nb{args.neighbours}" + ("" if args.variant == "{}" else "-" + args.variant)
    run(args)


if __name__ == "__main__":
    main()
