"""How the gap depth evolves in the gap runs, and where it is heading.

Docs: docs/results.md, "Gap opening (Figs. 1-4)": the table of the gap depth over time (its
N = 16,000 rows from the `figures` profile's gap runs, the N = 2,000-8,000 rows from --params --n).
Command: python studies/gap_depth_history.py, then NUMBA_NUM_THREADS=1 python studies/gap_depth_history.py
    --params results/runs/gap_nu1_h0.05/restart/*/params.yaml --n 2000 4000 8000

    python studies/gap_depth_history.py [--collected results/collected] [--from-orbits 40]
    NUMBA_NUM_THREADS=1 python studies/gap_depth_history.py --params PARAMS --n 2000 4000 8000 \
        [--orbits 100] [--jobs 2]

For every gap run in --collected (files gap_*.nc written by the workflow's collect rule) prints
Sigma(5.2 AU)/Sigma_0 (the summary's measure: workflow/scripts/summary.depth_at) at 10, 20, 40,
60, 80 and 100 orbits, and fits d(t) = d_inf + A exp(-t / tau) to the profiles from
--from-orbits on (scipy.optimize.curve_fit). From d_inf it gives the alpha that Kanagawa et
al. (2015)'s steady depth 1/(1 + 0.04 K), K = q^2 (H/r)^-5 / alpha, would need, beside the
alpha of the run's physical nu at 5.2 AU. An extrapolation: the gaps are still deepening at
100 orbits, and the fit's d_inf is only as good as the exponential form (reported as nan when
the fit fails or gives d_inf outside (0, 1) or tau beyond ten times the fitted span).

With --params (a gap run's params.yaml, e.g. results/runs/gap_nu1_h0.05/restart/*/params.yaml)
and --n, first runs that set-up with disc.n_particles = each N for --orbits orbits (`python -m
sphcore run`, --jobs at a time, into results/studies/gap_depth_n/), collects each run
(`python -m sphcore.collect`) and then prints the table for those runs, with h/H at 5.2 AU.
"""
import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr
import yaml
from scipy.optimize import curve_fit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import summary  # noqa: E402  (the summary's depth measure)

from sphcore import analytic, units  # noqa: E402

TIMES = (10, 20, 40, 60, 80, 100)   # orbits at 5.2 AU


def alpha_of(cfg, r=5.2):
    """alpha of the run's physical nu at radius r (AU), as the summary's Kanagawa check computes it."""
    return analytic.alpha_from_nu(units.nu_cgs_to_code(cfg["viscosity"]["nu"]), cfg["eos"]["h_over_r"], r)


def run_resolutions(params, ns, orbits, jobs):
    """The set-up of `params` at each N for `orbits` orbits, collected; returns the collected files."""
    base = yaml.safe_load(Path(params).read_text())
    if base.get("setup", "disc") != "disc":
        raise SystemExit(f"--params: {params} is not a disc set-up (setup: {base.get('setup')})")
    top = ROOT / "results" / "studies" / "gap_depth_n"
    collected = top / "collected"
    collected.mkdir(parents=True, exist_ok=True)

    def one(n):
        cfg = dict(base, name=f"{base['name']}_n{n}", disc=dict(base["disc"], n_particles=int(n)))
        d = top / f"n{n}"
        d.mkdir(parents=True, exist_ok=True)
        (d / "params.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
        with open(d / "run.log", "w") as log:
            subprocess.run([sys.executable, "-m", "sphcore", "run", str(d / "params.yaml"), "--until", str(orbits),
                            "--out", str(d / "out"), "--resume"], stdout=log, stderr=subprocess.STDOUT, check=True)
        final = sorted((d / "out").glob("restart_*.nc"))[-1]
        subprocess.run([sys.executable, "-m", "sphcore.collect", str(final), str(collected / f"{cfg['name']}.nc")],
                       stdout=subprocess.DEVNULL, check=True)
        print(f"N = {n}: {orbits:g} orbits done ({d / 'run.log'})", file=sys.stderr, flush=True)
        return collected / f"{cfg['name']}.nc"
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(one, ns))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--collected", default=str(ROOT / "results" / "collected"))
    ap.add_argument("--from-orbits", type=float, default=40.0)
    ap.add_argument("--params", default="", help="a gap run's params.yaml: run it at each --n first")
    ap.add_argument("--n", type=int, nargs="*", default=[], help="disc particle numbers for --params")
    ap.add_argument("--orbits", type=float, default=100.0)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if bool(a.params) != bool(a.n):
        raise SystemExit("--params and --n go together")
    files = run_resolutions(a.params, a.n, a.orbits, a.jobs) if a.params else sorted(Path(a.collected).glob("gap_*.nc"))
    if not files:
        raise SystemExit(f"--collected: no gap_*.nc in {a.collected} (run the workflow first)")
    print("| run | N | h/H at 5.2 AU | " + " | ".join(f"{t} orb" for t in TIMES)
          + " | d_inf (fit) | tau [orb] | alpha needed | alpha of nu |")
    print("|" + "---|" * (len(TIMES) + 7))
    for path in files:
        ds = xr.open_dataset(path)
        cfg = yaml.safe_load(ds.attrs["config"])
        t_prof = ds["time_profile_orbits"].values
        d_all = np.array([summary.depth_at(ds, t)[0] for t in t_prof])
        depths = [d_all[summary.nearest_time(t_prof, t)] for t in TIMES]
        sel = t_prof >= a.from_orbits
        d_inf = tau = float("nan")
        try:
            if sel.sum() < 4:
                raise RuntimeError("fewer than 4 profiles to fit")
            (d_inf, amp, tau), _ = curve_fit(lambda t, d, A, tau: d + A * np.exp(-t / tau), t_prof[sel], d_all[sel],
                                            p0=(d_all[sel][-1] * 0.8, 0.3, 40.0), maxfev=20000)
        except (RuntimeError, TypeError):
            pass
        span = t_prof[sel].max() - t_prof[sel].min() if sel.sum() > 1 else 0.0
        if not (0.0 < d_inf < 1.0 and 0.0 < tau < 10.0 * span):
            d_inf = tau = float("nan")
        h = cfg["eos"]["h_over_r"]
        q = cfg["planets"][0]["mass"] * units.MJUP_MSUN / cfg.get("star_mass", 1.0)
        k_needed = (1.0 / d_inf - 1.0) / 0.04 if d_inf > 0 else float("nan")
        alpha_needed = q * q * h ** -5 / k_needed if k_needed > 0 else float("nan")
        print(f"| {path.stem} | {cfg['disc']['n_particles']} | {summary.h_over_H(cfg):.2f} | " + " | ".join(f"{x:.3f}" for x in depths)
              + f" | {d_inf:.3f} | {tau:.0f} | {alpha_needed:.3g} | {alpha_of(cfg):.3g} |")


if __name__ == "__main__":
    main()
