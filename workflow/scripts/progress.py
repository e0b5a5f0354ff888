"""The summary of a study still running: every band judged on what the runs have reached so far.

    python workflow/scripts/progress.py [--profile figures] [--out results/progress]

Runs beside a running `snakemake` (it takes no lock and writes only under --out). For each run
of the summary it takes, in this order: the run's final state (results/runs/<run>/final.nc), or
the newest intact restart file of the run's current parameters (results/runs/<run>/restart/*/,
the folder whose params.yaml holds the run's parameters as the workflow composes them now), or
nothing. Each is collected (sphcore.collect) into <out>/collected/<run>.nc, and the summary's
own code (workflow/scripts/summary.py) writes <out>/summary.md and .csv: a band whose run has not
reached the band's time is n.a. with the value so far in its note; a band whose runs have no
output yet is n.a. naming them. <out>/summary.md starts with the state of each run.
"""
import argparse
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
import study  # noqa: E402


def reached(path):
    """The time a restart file has reached, in the run's output time unit."""
    from sphcore import io

    attrs = io.read_verified(str(path)).attrs
    return float(attrs["t"]) / float(attrs["time_unit_code"])


def source_of(name, cfg, root):
    """(path, state) of the file that holds the run's newest state, or (None, 'no output yet')."""
    from sphcore import io

    run_dir = root / "results" / "runs" / name
    final = run_dir / "final.nc"
    if final.exists():
        return final, "finished"
    found = []
    for params in sorted((run_dir / "restart").glob("*/params.yaml")):
        if yaml.safe_load(params.read_text()) != cfg:
            continue  # restart files of other parameters (the workflow would not resume from them)
        newest = io.newest_good_checkpoint(str(params.parent), log=lambda msg: print(f"{name}: {msg}"))
        if newest:
            found.append((os.path.getmtime(newest[0]), newest[0]))
    if not found:
        return None, "no output yet"
    return Path(max(found)[1]), "in progress"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", help="resolution profile (default: the one in params/study.yaml)")
    ap.add_argument("--out", default="results/progress", help="output folder (default: %(default)s)")
    ap.add_argument("--root", default=str(ROOT), help="the workflow's folder (default: this checkout)")
    args = ap.parse_args(argv)
    root = Path(args.root)

    import xarray as xr

    import summary
    from sphcore import collect
    from sphcore import config as sph_config

    config = yaml.safe_load((root / "params" / "study.yaml").read_text())
    if args.profile:
        config["profile"] = args.profile
    if not (root / "params" / "profiles" / f"{config['profile']}.yaml").exists():
        ap.error(f"--profile: no params/profiles/{config['profile']}.yaml")
    s = study.Study(config, root).compose(sph_config.validate)
    out = Path(args.out)
    (out / "collected").mkdir(parents=True, exist_ok=True)

    D, states = {}, []
    for name in s.runs:  # the state of every run; the summary's runs are collected
        run = s.run_config(name)
        src, state = source_of(name, run["cfg"], root)
        if src is None:
            states.append((name, state, "-", "-"))
            continue
        states.append((name, state, f"{src.relative_to(root) if src.is_relative_to(root) else src}",
                       f"{reached(src):.5g} of {run['until']:g} {run['cfg']['output'].get('time_unit', '')}"))
        print(f"{name}: {state}, {states[-1][3]} ({src})", flush=True)
        if name in s.summary_runs:
            dst = out / "collected" / f"{name}.nc"
            tmp = dst.with_suffix(".nc.tmp")
            collect.collect_file(str(src), str(tmp))
            os.replace(tmp, dst)
            D[name] = xr.load_dataset(dst)

    P = SimpleNamespace(runs=[n for n in s.summary_runs if n in D], ref_run=s.ref_run, nu_runs=s.nu_runs, h_runs=s.h_runs,
                        nu_factors=s.nu_factors, h_values=s.h_values, ring_runs=s.ring_names,
                        profile=s.profile, profile_description=s.profile_def["description"], nu0=config["nu0"])
    rows = summary.measure(D, P)
    table = ("| run | state | file | reached |\n| --- | --- | --- | --- |\n"
             + "".join(f"| {n} | {st} | {f} | {t} |\n" for n, st, f, t in states))
    preface = ("The study is still running: each run's newest state so far (`python workflow/scripts/progress.py "
               f"--profile {s.profile}`).\n\n{table}\n")
    summary.write(rows, D, P, out / "summary.md", out / "summary.csv", title="Headline numbers so far: paper vs this run",
                  preface=preface)
    print(f"wrote {out / 'summary.md'} and {out / 'summary.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
