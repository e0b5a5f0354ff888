"""The disc's edge conditions against the 1D viscous disc: the decision table of docs/stability.md,
"Open boundaries".

Reads the JSON lines of `quiet_disc.py` runs of the planet-free reference disc (one run per edge
condition and viscosity) and sets beside each run's mass lost through each boundary the loss of
the 1D viscous disc (`sphcore.viscous1d`) of the same problem (the run's disc, nu and zero-torque
edges at its boundaries) at the same times:

    python studies/quiet_disc.py --setup disc --n 56000 --orbits 20 --every 0.5 --name NAME \
        --variant '{"scheme": "mfm", "sph": {"n_neighbours": 60}, "viscosity": {"bulk": false, "xsph": false},
                    "integrator": {"individual": true}, "disc": {"inner_edge": "outflow", ...}}'
    python studies/open_edges.py FILE.jsonl [--runs A,B,...] [--at 20] [--plot F.png]

Columns: the loss through each edge (fraction of the initial disc) and its ratio to the 1D
solution's; nu_in and nu_out, the constant nu of the 1D disc that loses as much through that
edge by then (the 1D loss depends on nu t alone, so it is inverted from one solution); the
nu = 0 run's loss over the nu0 run's of the same edges (what the boundary and the scheme drain
without physical viscosity); the losses of the 1D disc whose nu(r) is the run's own measured
nu_eff profile (torque and Reynolds stress, orbits 5-20): what the edges pass if they pass
exactly the flow the disc's own transport drives; rms v_r/c_s (largest 1 AU band in 3-8 AU) after 5 orbits,
alpha_R and nu_eff (4-7 AU) over orbits 5-20 as `quiet_disc.py --summary` has them; CPU per orbit.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import OrderedDict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "studies"))

from _util import merge  # noqa: E402
from quiet_disc import base_config  # noqa: E402
from sphcore import units, viscous1d  # noqa: E402
from sphcore.config import validate  # noqa: E402

NU0 = 1.0e15


def read_runs(path, names=None):
    runs = OrderedDict()
    for line in open(path):
        row = json.loads(line)
        runs.setdefault(row["name"], {})[round(row["orbit"], 3)] = row   # a resumed run's repeated rows: the last
    runs = OrderedDict((k, [v[t] for t in sorted(v)]) for k, v in runs.items())
    if names:
        missing = sorted(set(names) - set(runs))
        if missing:
            raise SystemExit(f"--runs: no run named {', '.join(missing)} in {path}")
        runs = OrderedDict((k, runs[k]) for k in names)
    return runs


def run_config(row):
    """The run's configuration: its variant over the study's base, with the disc section as the
    run had it (`disc_config`, which keeps the edge settings of the preset of its day)."""
    cfg = merge(base_config(row["setup"], row["n0"]), row["variant"])
    if "disc_config" in row:
        cfg["disc"] = row["disc_config"]
    return validate(cfg)


def loss_curves(cfg, orbits_max, nu_factor_max=8.0, n_times=400, n_cells=800):
    """(x, f_in, f_out): the 1D disc's (nu0, zero-torque edges) fractions lost through each edge at
    nu t = x nu0 t_orbit for x up to nu_factor_max * orbits_max (the loss depends on nu t alone)."""
    x = np.linspace(0.0, nu_factor_max * orbits_max, n_times + 1)[1:]
    cfg = json.loads(json.dumps(cfg))
    cfg["viscosity"]["nu"] = NU0
    problem = viscous1d.problem_from_config(cfg)
    sol = viscous1d.solve(problem, viscous1d.code_times(cfg, x), n_cells=n_cells)
    return np.concatenate(([0.0], x)), np.concatenate(([0.0], sol.mass_in / sol.mass0)), \
        np.concatenate(([0.0], sol.mass_out / sol.mass0))


def profile_prediction(cfg, rows, orbit, window=(5.0, 20.0), n_cells=400):
    """(in, out): the losses by `orbit` of the 1D disc whose nu(r) is the run's own measured
    nu_eff profile (torque + Reynolds parts, `quiet_disc.py`'s profile_*, mean over the window's
    samples; flat beyond the measured radii, clipped at 0): what the boundaries would pass if they
    passed exactly the flow that the disc's own transport drives. NaN without profiles."""
    sel = [r for r in rows if r["status"] == "ok" and window[0] <= r["orbit"] <= window[1] and r.get("profile_r")]
    if not sel:
        return float("nan"), float("nan")
    radii = np.array(sel[0]["profile_r"])
    nu_eff = np.nanmean([np.array(r["profile_nu_torque"]) + np.array(r["profile_nu_reyn"]) for r in sel], axis=0)
    nu0 = units.nu_cgs_to_code(NU0)
    problem = viscous1d.problem_from_config(cfg)
    problem = viscous1d.Problem(problem.r_in, problem.r_out, lambda r: nu0 * np.clip(np.interp(r, radii, nu_eff), 0, None),
                                problem.sigma0, problem.sigma0_range)
    sol = viscous1d.solve(problem, viscous1d.code_times(cfg, [orbit]), n_cells=n_cells)
    return float(sol.mass_in[0] / sol.mass0), float(sol.mass_out[0] / sol.mass0)


def equivalent_nu(x, f, loss, orbit):
    """The nu [nu0] of the 1D disc that has lost `loss` by `orbit`: f(x) inverted at x = nu t."""
    if not np.isfinite(loss) or loss <= 0.0:
        return 0.0
    if loss > f[-1]:
        return float("inf")
    return float(np.interp(loss, f, x)) / orbit


def at(rows, orbit):
    by = {round(r["orbit"], 3): r for r in rows if r["status"] == "ok"}
    return by.get(round(orbit, 3))


def table(runs, orbit, curves):
    print(f"| run | nu [nu0] | edges | lost in at {orbit:g} (1D) | ratio | nu_in [nu0] | lost out (1D) | ratio | "
          "nu_out [nu0] | nu = 0 run / this, in / out | 1D with the run's nu_eff(r), in / out | rms after 5 | "
          "alpha_R (5-20) | nu_eff (5-20) [nu0] | nu_eff / nu | CPU s / orbit |")
    print("|" + "---|" * 16)
    for name, rows in runs.items():
        row = at(rows, orbit)
        if row is None:
            print(f"| {name} | not at {orbit:g} orbits (last {rows[-1]['orbit']:g}: {rows[-1]['status'][:40]}) |")
            continue
        cfg = run_config(row)
        nu = cfg["viscosity"]["nu"] / NU0
        d = cfg["disc"]
        edges = f"{d['inner_edge']}/{d['outer_edge']}" if d["buffer"] > 0 else "free/free"
        edges += "" if not (d["damping_in"] or d["damping_out"]) else \
            f", zones {d['damping_target']}{' keplerian' if d['damping_interpolation'] == 'keplerian' else ''} " \
            f"{d['damping_in']:g}/{d['damping_out']:g} AU"
        edges += f", h/H <= {d['max_h_over_H']:g}" if d["max_h_over_H"] else ""
        edges += f", split above h/H {d['split_h_over_H']:g} to {d['split_mass_min']:g} m0" \
            if d["split_h_over_H"] else ""
        edges += f", {cfg['sph']['n_neighbours']} nb" if cfg["sph"]["n_neighbours"] != 60 else ""
        edges += ", central edge faces" if cfg["mfm"]["edge_faces"] == "central" else ""
        x, f_in, f_out = curves(cfg)
        ref_in = float(np.interp(nu * orbit, x, f_in)) if nu > 0 else np.nan
        ref_out = float(np.interp(nu * orbit, x, f_out)) if nu > 0 else np.nan
        nu_in = equivalent_nu(x, f_in, row["lost_in"], orbit)
        nu_out = equivalent_nu(x, f_out, row["lost_out"], orbit)
        twin = inviscid_twin(runs, row)
        drain = "-"
        if twin is not None and nu > 0:
            t = at(twin, orbit)
            if t is not None:
                drain = f"{t['lost_in'] / max(row['lost_in'], 1e-300):.2f} / {t['lost_out'] / max(row['lost_out'], 1e-300):.2f}"
        late = [r for r in rows if r["status"] == "ok" and r["orbit"] >= 5.0]
        win = [r for r in late if r["orbit"] <= 20.0]
        rms = max(r["rms_max"] for r in late) if late else np.nan
        a_r = np.mean([r["alpha_R"] for r in win]) if win else np.nan
        nu_eff = np.mean([np.mean(r["nu_eff"]) for r in win]) if win else np.nan
        cpu = row["cpu"] / orbit
        pred_in, pred_out = profile_prediction(cfg, rows, orbit)
        ratio = lambda a, b: f"{a / b:.2f}" if b and np.isfinite(b) else "-"   # noqa: E731
        print(f"| {name} | {nu:g} | {edges} | {row['lost_in']:.4f} ({ref_in:.4f}) | {ratio(row['lost_in'], ref_in)} | "
              f"{nu_in:.2f} | {row['lost_out']:.4f} ({ref_out:.4f}) | {ratio(row['lost_out'], ref_out)} | {nu_out:.2f} | "
              f"{drain} | {pred_in:.4f} / {pred_out:.4f} | {rms:.3f} | {a_r:.1e} | {nu_eff:.2f} | "
              f"{ratio(nu_eff, nu)} | {cpu:.0f} |")


def inviscid_twin(runs, row):
    """The rows of the run with the same variant but nu = 0, if any."""
    want = json.loads(json.dumps(row["variant"]))
    want.setdefault("viscosity", {})["nu"] = 0.0
    for rows in runs.values():
        v = rows[0]["variant"]
        if rows[0]["n0"] == row["n0"] and json.dumps(v, sort_keys=True) == json.dumps(want, sort_keys=True):
            return rows
    return None


def plot(runs, curves, out):
    """The loss through each edge against time, each run beside its 1D disc (dashed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True, sharey=True)
    done = set()
    for name, rows in runs.items():
        rows = [r for r in rows if r["status"] == "ok"]
        cfg = run_config(rows[0])
        nu = cfg["viscosity"]["nu"] / NU0
        t = np.array([r["orbit"] for r in rows])
        for ax, key, k in ((axes[0], "lost_in", 1), (axes[1], "lost_out", 2)):
            line, = ax.plot(t, [r[key] for r in rows], label=name, ls="-" if nu > 0 else ":")
            if nu > 0 and nu not in done:
                curve = curves(cfg)
                ax.plot(t, np.interp(nu * t, curve[0], curve[k]), color="k", ls="--", lw=0.8)
        done.add(nu)
    axes[0].set(xlabel="t [orbits at 5.2 AU]", ylabel="fraction of the disc lost", title="inner boundary (dashed: 1D, zero torque)")
    axes[1].set(xlabel="t [orbits at 5.2 AU]", title="outer boundary (dotted: runs with nu = 0)")
    axes[0].legend(fontsize=7)
    fig.savefig(out, dpi=120)
    print(f"plot: {out}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("jsonl")
    ap.add_argument("--runs", default="", help="only these runs (comma-separated), in this order")
    ap.add_argument("--at", default="20", help="orbits of the table (comma-separated: one table each)")
    ap.add_argument("--plot", default="")
    args = ap.parse_args(argv)
    runs = read_runs(args.jsonl, [s for s in args.runs.split(",") if s])
    last = max(r["orbit"] for rows in runs.values() for r in rows)
    cache = {}

    def curves(cfg):
        d = cfg["disc"]
        key = (d["r_in"], d["r_out"], d["mass"], d["sigma_slope"])
        if key not in cache:
            cache[key] = loss_curves(cfg, last)
        return cache[key]

    for orbit in (float(v) for v in args.at.split(",")):
        table(runs, orbit, curves)
        print()
    if args.plot:
        plot(runs, curves, args.plot)


if __name__ == "__main__":
    main()
