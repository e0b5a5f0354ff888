"""The migration runs against resolution: where a(t), the accreted mass and the disc converge.

Docs: docs/results.md, "Migration (Figs. 5, 6)": the resolution study.

    NUMBA_NUM_THREADS=1 python studies/migration_resolution.py run --n 16000 [--scheme mfm]
        [--relax 100] [--years 5000] [--every 100] [--branches fixed,growing,none] [--seed 1] [--name LABEL]
    python studies/migration_resolution.py table [--at 1000,3000,5000]
    python studies/migration_resolution.py plot FILE.png     (a, the accreted mass, the disc mass and
                                                             the CPU against t, one panel row per branch)

The `figures` profile's migration runs as the workflow composes them (workflow/scripts/study.py:
the disc 1-13 AU with 3.33e-3 Msun, a Jupiter on a fixed orbit at 5.2 AU accreting at fixed
mass for `--relax` orbits, then released, `planets[0].orbit: free`), with the particle number
--n and the scheme --scheme (mfm: the MFM with its open edges, 60 neighbours; quiet: the
profile's SPH setting) changed, and three branches from the relaxation's end state: the
planet's mass fixed (the paper's "fixed"), growing with what it accretes ("growing"), and a
planet that accretes nothing (`accretion: none`, the case a grid code computes). Every
`--every` yr of a branch one JSON line: a and e of the planet, its mass, the accreted mass
and its rate over the last interval, the disc mass between the boundaries and the masses lost
through each, Sigma(a_p) / Sigma_0(a_p) (the mass within 0.2 AU of the planet's orbital radius
over its initial value), the CPU seconds of the branch and of the relaxation. Lines go to
results/studies/migration_resolution.jsonl.

`table` prints, per branch and time, each run's a, Delta a = 5.2 - a, the accreted mass and the
disc mass, and the change of Delta a and of the accreted mass from the run of next higher N of
the same family (scheme and edges: the name without its N, `family`; relative): converged to
10 % where both are below 0.1.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import study  # noqa: E402
from sphcore.config import SCHEMES as config_schemes  # noqa: E402
from sphcore.config import default_tree  # noqa: E402

OUT = ROOT / "results" / "studies" / "migration_resolution.jsonl"
SCHEMES = ("mfm", "quiet")   # --scheme: the MFM with its preset (open edges), or the profile's own (quiet)


def rebase_scheme(cfg, scheme):
    """The validated `cfg` on another scheme. The profile's runs are composed and validated with
    their own scheme, which writes out its preset (sphcore.config.SCHEMES: edges, zones, terms);
    a scheme changed afterwards must bring its preset in full and return the old preset's other
    keys to their defaults, or the MFM would keep the default scheme's held annuli. The same
    scheme: `cfg` itself (its own values over its preset stay)."""
    old = cfg["scheme"]
    if scheme == old:
        return cfg
    defaults = default_tree()
    out = json.loads(json.dumps(cfg))
    for section, keys in config_schemes[old].items():
        for key in keys:
            out[section][key] = defaults[section][key]
    for section, keys in config_schemes[scheme].items():
        out[section].update(keys)
    out["scheme"] = scheme
    return out


def configs(n, scheme, seed=1):
    """(relaxation config, {branch: release config}) of the profile's migration runs at N = n,
    the initial lattice's ring phases drawn with `seed` (disc.seed)."""
    from sphcore.config import validate
    config = {**yaml.safe_load((ROOT / "params" / "study.yaml").read_text()), "profile": "figures"}
    runs = study.Study(config, ROOT).compose(validate)
    quiet = {"map_times": [], "progress_every": 1e9, "checkpoint_every": 1e9}
    relax = study.deep_merge(runs.run_config("migration_relax")["cfg"], {"disc": {"n_particles": n, "seed": seed}})
    relax = rebase_scheme(relax, scheme)
    relax["output"] = {**relax["output"], **quiet}
    branches = {}
    for branch, accretion in (("fixed", "fixed"), ("growing", "growing"), ("none", "none")):
        cfg = study.deep_merge(runs.run_config("migration_fixed")["cfg"], {"disc": {"n_particles": n, "seed": seed}})
        cfg = rebase_scheme(cfg, scheme)
        cfg["planets"] = [{**cfg["planets"][0], "accretion": accretion}]
        cfg["output"] = {**cfg["output"], **quiet}
        branches[branch] = cfg
    return validate(relax), {k: validate(v) for k, v in branches.items()}


def sample(sim, t_years, cpu, cpu_relax, m0, acc_prev, t_prev):
    g, b = sim.gas, sim.bodies
    a, e = float(sim.elements()[0][0]), float(sim.elements()[1][0])
    disc, beyond_in, beyond_out = sim.mass_split()
    accreted = float(b.accreted[1])
    own = g.disc()
    x, y, m = g.x - b.x[0], g.y - b.y[0], g.m if own is None else np.where(own, g.m, 0.0)
    r = np.hypot(x, y)
    rp = math.hypot(b.x[1] - b.x[0], b.y[1] - b.y[0])
    band = np.abs(r - rp) < 0.2
    sigma = float(m[band].sum()) / (2 * math.pi * rp * 0.4)
    d = sim.cfg["disc"]
    from sphcore.initial import power_law_sigma
    sigma0 = float(power_law_sigma(rp, d["mass"], d["r_in"], d["r_out"], d["sigma_slope"]))
    rate = (accreted - acc_prev) / max(t_years - t_prev, 1e-30) / 9.546e-4   # Mjup / yr
    return {"t": t_years, "a": a, "e": e, "m_p": float(b.m[1]) / 9.546e-4, "accreted": accreted / m0,
            "rate_mjup_yr": rate, "disc": disc / m0, "lost_in": (sim.ledger.lost_inner + beyond_in) / m0,
            "lost_out": (sim.ledger.lost_outer + beyond_out) / m0, "sigma_planet": sigma / sigma0,
            "n": int(g.n_disc), "cpu": cpu, "cpu_relax": cpu_relax}


def run(args):
    from sphcore import units
    from sphcore.simulation import Simulation
    relax_cfg, branch_cfgs = configs(args.n, args.scheme, args.seed)
    name = args.name or f"{args.scheme}{args.n // 1000}k" + (f"_s{args.seed}" if args.seed != 1 else "")
    out_path = Path(args.out)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    # the relaxation's end state, kept beside the output so that further branches start from it
    relaxed = out_path.parent / "migration_resolution" / f"{name}_relax{args.relax:g}.nc"
    if relaxed.exists():
        import xarray as xr
        with xr.open_dataset(relaxed) as ds:
            ds.load()
        sim = Simulation.from_dataset(ds, log=lambda msg: None)
        cpu_relax = float(ds.attrs["study_cpu_relax"])
    else:
        sim = Simulation.from_config(relax_cfg, log=lambda msg: None)
        c0 = time.process_time()
        until = args.relax * sim.params.output.time_unit
        while sim.t < until:
            sim.step()
        cpu_relax = time.process_time() - c0
    state = sim.to_dataset()
    if not relaxed.exists():
        from sphcore import io
        relaxed.parent.mkdir(parents=True, exist_ok=True)
        state.attrs["study_cpu_relax"] = cpu_relax
        io.write_atomic(state, relaxed)
    m_relax = sim.mass_initial
    print(f"{name}: relaxed {args.relax:g} orbits in {cpu_relax:.0f} CPU s, disc {sim.mass_split()[0] / m_relax:.3f}",
          flush=True)
    for branch in args.branches.split(","):
        b = Simulation.init_from(state, branch_cfgs[branch], log=lambda msg: None)
        m0 = b.mass_initial
        c0 = time.process_time()
        acc_prev, t_prev = 0.0, 0.0
        k = 0
        with open(out_path, "a") as out:
            row = sample(b, 0.0, 0.0, cpu_relax, m0, 0.0, 0.0)
            out.write(json.dumps({"name": name, "scheme": args.scheme, "n0": args.n, "branch": branch,
                                  "relax": args.relax, **row}) + "\n")
            while True:
                k += 1
                t_next = args.every * k
                if t_next > args.years + 1e-9:
                    break
                try:
                    while b.t < units.years_to_code(t_next) - 1e-12:
                        b.step()
                except Exception as exc:   # a failed run is a result too
                    out.write(json.dumps({"name": name, "branch": branch, "status": f"failed: {exc}"[:300]}) + "\n")
                    break
                row = sample(b, t_next, time.process_time() - c0, cpu_relax, m0, acc_prev * m0, t_prev)
                acc_prev, t_prev = row["accreted"], t_next
                out.write(json.dumps({"name": name, "scheme": args.scheme, "n0": args.n, "branch": branch,
                                      "relax": args.relax, **row}) + "\n")
                out.flush()
                print(f"{name} {branch} {t_next:6.0f} yr a {row['a']:.3f} m_p {row['m_p']:.2f} acc {row['accreted']:.3f} "
                      f"disc {row['disc']:.3f} Sigma_p {row['sigma_planet']:.3f} cpu {row['cpu']:.0f}", flush=True)


def family(name):
    """A run's family: its name without the particle number (mfm20k_held -> mfm_held), so that
    the change to the next N compares runs of one scheme and one set of edges."""
    return re.sub(r"\d+k", "", name, count=1)


def table(args):
    rows = [json.loads(line) for line in open(args.out)]
    rows = [r for r in rows if "a" in r]
    times = [float(v) for v in args.at.split(",")]
    runs = sorted({(r["scheme"], r["n0"], r["name"]) for r in rows})
    print("| branch | t [yr] | run | N | a [AU] | 5.2 - a | accreted / disc | disc left | Sigma(a_p)/Sigma_0 | "
          "change of 5.2 - a / of accreted to the next N | CPU h (relax + branch) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for branch in ("fixed", "growing", "none"):
        for t in times:
            by = {}
            for scheme, n, name in runs:
                sel = [r for r in rows if r["name"] == name and r["branch"] == branch and abs(r["t"] - t) < 1e-6]
                if sel:
                    by[(scheme, n, name)] = sel[-1]
            keys = sorted(by)
            for i, key in enumerate(keys):
                r = by[key]
                nxt = next((by[k2] for k2 in keys[i + 1:] if family(k2[2]) == family(key[2])), None)
                change = "-"
                if nxt is not None:
                    da, da2 = 5.2 - r["a"], 5.2 - nxt["a"]
                    dc = abs(r["accreted"] - nxt["accreted"]) / max(abs(nxt["accreted"]), 1e-30)
                    change = f"{abs(da - da2) / max(abs(da2), 1e-30):.2f} / {dc:.2f}"
                print(f"| {branch} | {t:g} | {key[2]} | {key[1]} | {r['a']:.3f} | {5.2 - r['a']:.3f} | {r['accreted']:.3f} | "
                      f"{r['disc']:.3f} | {r['sigma_planet']:.3f} | {change} | "
                      f"{(r['cpu_relax'] + r['cpu']) / 3600:.2f} |")


def plot(args):
    """a(t), the accreted mass, the disc left and the branch's CPU against t for every run, one
    row of panels per branch (the type II drift 3 nu / (2 a) from 5.2 AU dashed in the a panel)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sphcore import units
    rows = [json.loads(line) for line in open(args.out)]
    rows = [r for r in rows if "a" in r]
    branches = [b for b in ("fixed", "growing", "none") if any(r["branch"] == b for r in rows)]
    runs = sorted({(r["scheme"], r["n0"], r["name"]) for r in rows})
    fig, axes = plt.subplots(len(branches), 4, figsize=(14, 3.2 * len(branches)), squeeze=False,
                             constrained_layout=True)
    nu = units.nu_cgs_to_code(1.0e15)
    for row_axes, branch in zip(axes, branches):
        for k, (scheme, n, name) in enumerate(runs):
            sel = {r["t"]: r for r in rows if r["name"] == name and r["branch"] == branch}
            if not sel:
                continue
            t = np.array(sorted(sel))
            get = lambda key: np.array([sel[v][key] for v in t])   # noqa: E731
            style = dict(color=f"C{k}", ls="-" if scheme == "mfm" else "--", label=f"{name} ({n})")
            row_axes[0].plot(t, get("a"), **style)
            row_axes[1].plot(t, get("accreted"), **style)
            row_axes[2].plot(t, get("disc"), **style)
            row_axes[3].plot(t, get("cpu") / 3600, **style)
        t_max = max(r["t"] for r in rows if r["branch"] == branch)
        t_line = np.linspace(0.0, t_max, 50)
        a_code = 5.2   # code length unit = 1 AU; da/dt = -3 nu / (2 a)
        rate = 3.0 * nu / (2.0 * a_code) * units.years_to_code(1.0)
        row_axes[0].plot(t_line, np.sqrt(np.maximum(a_code**2 - 3.0 * nu * units.years_to_code(1.0) * t_line, 0.0)),
                         "k:", lw=1, label=f"type II, 3 nu0/(2a) = {rate * 1e3:.3f} AU/kyr")
        row_axes[0].set(ylabel=f"{branch}: a [AU]")
        row_axes[1].set(ylabel="accreted / disc at release")
        row_axes[2].set(ylabel="disc left / at release")
        row_axes[3].set(ylabel="CPU h of the branch")
        row_axes[0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t since release [yr]")
    fig.savefig(args.file, dpi=110)
    print(f"plot: {args.file}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--n", type=int, required=True)
    r.add_argument("--scheme", choices=sorted(SCHEMES), default="mfm")
    r.add_argument("--relax", type=float, default=100.0, help="orbits of the relaxation with the planet fixed")
    r.add_argument("--years", type=float, default=5000.0)
    r.add_argument("--every", type=float, default=100.0)
    r.add_argument("--branches", default="fixed,growing,none")
    r.add_argument("--seed", type=int, default=1,
                   help="disc.seed, the initial lattice's ring phases: a second seed tells a resolution "
                        "trend from the lattice's scatter (name suffix _sSEED)")
    r.add_argument("--name", default="")
    t = sub.add_parser("table")
    t.add_argument("--at", default="1000,3000,5000")
    pl = sub.add_parser("plot")
    pl.add_argument("file")
    for p in (r, t, pl):
        p.add_argument("--out", default=str(OUT), help="the JSON-lines file")
    args = ap.parse_args()
    {"run": run, "table": table, "plot": plot}[args.cmd](args)


if __name__ == "__main__":
    main()
