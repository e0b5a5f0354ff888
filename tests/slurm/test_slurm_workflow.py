"""The real workflow (profile `tiny`) through a real SLURM scheduler, compared with a local run.

Run with `make test-slurm` or `pytest -m slurm tests/slurm` (the default suite deselects the
`slurm` marker). Needs Debian's slurm-wlm (cluster/install_slurm.sh); the one-node cluster is
started with cluster/start_slurm.sh if it is not up; skips if `sbatch` is not on PATH.

Both runs work in temporary copies of the workflow (as tests/test_workflow.py does) with the
same test profile: `tiny`, except that the one run that is cancelled, `migration_relax`, has
more particles, a longer end time and frequent restart files (TEST_GROUP_CHANGES), so that it
runs for ~15 s after its first restart file. (A `tiny` simulation computes for under a second;
there would be no window for scancel.) Every other run is exactly `tiny`.

  1. locally: `snakemake --cores 2` (the default workflow profile), the reference result;
  2. through SLURM: `--workflow-profile workflow/profiles/slurm --keep-going`; several
     simulation jobs are queued and run at once (checked with squeue while it runs and with
     sacct's submit/start/end times afterwards); `migration_relax` is cancelled with scancel
     once it has written a restart file; snakemake reports the job failed and exits non-zero;
     only simulations (and warm_numba) became sbatch jobs: collect, figures and the summary
     are `localrules`;
  3. the same command again: it submits only the cancelled run and the two runs released from
     it; the cancelled run RESUMES from its restart file ("resuming from" in its log and in its
     restart folder's history.log) and the workflow finishes;
  4. every collected file results/collected/<run>.nc (and every run's final.nc restart file)
     of the SLURM run equals the local one: `np.array_equal` on every variable (data and
     coordinates) and `xarray.Dataset.identical` (values, dims, coordinates, every variable's
     attributes, every global attribute). No attribute is ignored: nothing in these files
     depends on the path, the host, the wall clock or the thread count.

Both runs import one snapshot of sphcore, copied at the start of the test (PYTHONPATH, which
sbatch --export=ALL passes on to the jobs), and a private numba cache: the working tree is
edited by other people at the same time, and a change of sphcore between the two runs changes
the results in the last bits. Outside git, that snapshot's `sphcore_version` is "unknown".
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
from conftest import run as _run
import xarray as xr
import yaml

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]

CANCEL_RUN = "migration_relax"           # rule relax; migration_fixed/_growing start from it
CANCEL_RULE = "relax"
# the test profile = tiny with these changes to one group (only CANCEL_RUN is in it)
TEST_GROUP = "migration_relax"
TEST_GROUP_CHANGES = {"until": 5.0, "disc": {"n_particles": 6000}, "checkpoint_every": 0.25}
SIM_RULES = {"warm_numba", "gap", "ring", "relax", "release"}
# global attributes left out of the comparison: none (see the module docstring)
IGNORED_ATTRS: tuple[str, ...] = ()
TIMEOUT = 1200





def _env(tmp: Path):
    """The environment of both runs: one sphcore snapshot, a private numba cache."""
    src = tmp / "src"
    if not src.exists():
        shutil.copytree(REPO / "sphcore", src / "sphcore", ignore=shutil.ignore_patterns("__pycache__"))
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join([str(src)] + [p for p in [env.get("PYTHONPATH")] if p])
    env["NUMBA_CACHE_DIR"] = str(tmp / "numba_cache")
    # sbatch exports this environment: the job step must find the same python/snakemake
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _copy(dest: Path) -> Path:
    """The workflow in a fresh folder (as tests/test_workflow.py), with the test profile."""
    dest.mkdir(parents=True)
    shutil.copy(REPO / "Snakefile", dest)
    for sub in ("workflow", "params"):
        shutil.copytree(REPO / sub, dest / sub, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", ".snakemake"))
    os.symlink("workflow/profiles", dest / "profiles")
    prof_path = dest / "params/profiles/tiny.yaml"
    prof = yaml.safe_load(prof_path.read_text())
    grp = prof["groups"][TEST_GROUP]
    grp["until"] = TEST_GROUP_CHANGES["until"]
    grp["set"].setdefault("disc", {}).update(TEST_GROUP_CHANGES["disc"])
    grp["set"]["output"]["checkpoint_every"] = TEST_GROUP_CHANGES["checkpoint_every"]
    prof_path.write_text(yaml.safe_dump(prof, sort_keys=False))
    return dest


def _slurm_cmd(wd: Path, *extra: str) -> list[str]:
    return [*SNAKEMAKE, "--workflow-profile", str(wd / "workflow/profiles/slurm"),
            "--slurm-init-seconds-before-status-checks", "5", *extra, "--config", "profile=tiny"]


def _our_jobs(wd: Path) -> dict[str, tuple[str, str]]:
    """jobid -> (state, comment) of every job squeue knows (MinJobAge 3600) with this work dir."""
    out = _run(["squeue", "-h", "--states=all", "-o", "%i|%T|%k|%Z"]).stdout
    jobs = {}
    for line in out.splitlines():
        parts = line.split("|")
        if len(parts) == 4 and Path(parts[3]) == wd:
            jobs[parts[0]] = (parts[1], parts[2])
    return jobs


def _rule_of(comment: str) -> str:
    """'rule_relax_wildcards_migration_relax' -> 'relax' (the plugin's --comment)."""
    return comment[len("rule_"):].split("_wildcards_")[0]


def _sacct(jobids) -> dict[str, dict[str, str]]:
    fields = ["JobIDRaw", "State", "Submit", "Start", "End", "Elapsed", "Comment"]
    out = _run(["sacct", "-X", "-n", "-P", "-j", ",".join(jobids),
                f"--format={','.join(fields)}"]).stdout
    rows = {}
    for line in out.splitlines():
        vals = line.split("|")
        if len(vals) == len(fields):
            row = dict(zip(fields, vals))
            row["State"] = row["State"].split()[0]        # "CANCELLED by 0" -> CANCELLED
            rows[row["JobIDRaw"]] = row
    return rows


def _max_overlap(intervals) -> int:
    """Largest number of [a, b) intervals that contain one instant."""
    events = sorted([(a, 1) for a, b in intervals] + [(b, -1) for a, b in intervals])
    n = best = 0
    for _, d in events:
        n += d
        best = max(best, n)
    return best


def _ts(s: str) -> float:
    return datetime.fromisoformat(s).timestamp()


def _restart_files(wd: Path, run: str) -> list[Path]:
    return sorted((wd / "results/runs" / run / "restart").glob("*/restart_*.nc"))


def _compare(a: Path, b: Path) -> list[str]:
    """Differences between two netCDF files (empty list = equal); see the module docstring."""
    da, db = xr.load_dataset(a), xr.load_dataset(b)
    problems = []
    if set(da.variables) != set(db.variables):
        return [f"{a.name}: variables {sorted(set(da.variables) ^ set(db.variables))} differ"]
    for name in da.variables:
        x, y = da[name].values, db[name].values
        eq_nan = x.dtype.kind in "fc"
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=eq_nan):
            problems.append(f"{a.name}: variable {name} differs")
    for k in IGNORED_ATTRS:
        da.attrs.pop(k, None)
        db.attrs.pop(k, None)
    if not da.identical(db):
        def differ(x, y):
            return not np.array_equal(np.asarray(x, dtype=object), np.asarray(y, dtype=object))
        diff = sorted(k for k in set(da.attrs) | set(db.attrs) if differ(da.attrs.get(k), db.attrs.get(k)))
        diff += sorted(f"{v}.{k}" for v in da.variables for k in set(da[v].attrs) | set(db[v].attrs)
                       if differ(da[v].attrs.get(k), db[v].attrs.get(k)))
        problems.append(f"{a.name}: not identical (attributes {diff})")
    return problems


def test_dry_run_through_slurm_profile(slurm_cluster, tmp_path):
    """46 jobs, the localrules refer to existing rules, through the executor plugin's settings."""
    wd = _copy(tmp_path / "wf")
    r = _run([*SNAKEMAKE, "-n", "--workflow-profile", str(wd / "workflow/profiles/slurm"),
              "--config", "profile=tiny"], cwd=wd, env=_env(tmp_path), timeout=300)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "localrules directive specifies rules that are not" not in out, out
    counts = {line.split()[0]: int(line.split()[1]) for line in out.splitlines()
              if len(line.split()) == 2 and line.split()[1].isdigit()}
    assert counts.get("total") == 46, counts
    assert counts["gap"] == 6 and counts["ring"] == 4 and counts["relax"] == 2 and counts["release"] == 3


def test_tiny_workflow_through_slurm_cancel_resume_identical_to_local(slurm_cluster, tmp_path):
    tmp_path = tmp_path.resolve()
    env = _env(tmp_path)
    timings = {"sphcore_snapshot_of": _run(["git", "-C", str(REPO), "describe", "--always", "--dirty"]).stdout.strip()}

    # --- 1. local reference run ------------------------------------------------------------
    local = _copy(tmp_path / "local")
    t0 = time.monotonic()
    r = _run([*SNAKEMAKE, "--cores", "2", "--config", "profile=tiny"], cwd=local, env=env, timeout=TIMEOUT)
    timings["local_s"] = round(time.monotonic() - t0, 1)
    assert r.returncode == 0, r.stdout[-5000:] + r.stderr[-5000:]

    # --- 2. through SLURM, one simulation cancelled mid-run ----------------------------------
    wd = _copy(tmp_path / "slurm")
    log1 = wd / "run1.log"
    t0 = time.monotonic()
    with open(log1, "w") as fh:
        proc = subprocess.Popen(_slurm_cmd(wd, "--keep-going"), cwd=wd, env=env,
                                stdout=fh, stderr=subprocess.STDOUT, text=True)
    max_active = max_running = 0      # simulation jobs PENDING+RUNNING / RUNNING at one poll
    cancelled = None
    restart_at_cancel = []
    try:
        deadline = time.time() + TIMEOUT
        while proc.poll() is None and time.time() < deadline:
            jobs = _our_jobs(wd)
            sims = {j: v for j, v in jobs.items() if _rule_of(v[1]) in SIM_RULES - {"warm_numba"}}
            max_active = max(max_active, sum(v[0] in ("PENDING", "RUNNING") for v in sims.values()))
            max_running = max(max_running, sum(v[0] == "RUNNING" for v in sims.values()))
            if cancelled is None:
                target = [j for j, v in sims.items()
                          if v == ("RUNNING", f"rule_{CANCEL_RULE}_wildcards_{CANCEL_RUN}")]
                if target and _restart_files(wd, CANCEL_RUN):
                    restart_at_cancel = [p.name for p in _restart_files(wd, CANCEL_RUN)]
                    rc = _run(["scancel", target[0]])
                    assert rc.returncode == 0, rc.stderr
                    cancelled = target[0]
                    timings["cancelled_after_s"] = round(time.monotonic() - t0, 1)
            time.sleep(0.25)
        rc1 = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=60)
    timings["slurm_run1_s"] = round(time.monotonic() - t0, 1)
    text1 = log1.read_text()
    assert cancelled is not None, f"{CANCEL_RUN} never seen running with a restart file:\n{text1[-5000:]}"
    assert rc1 != 0, "snakemake should fail after a job was cancelled:\n" + text1[-5000:]
    assert f"SLURM-job '{cancelled}' failed" in text1, text1[-5000:]
    assert not (wd / f"results/runs/{CANCEL_RUN}/final.nc").exists()
    assert _restart_files(wd, CANCEL_RUN), "the cancelled run's restart files are gone"
    assert not (wd / "results/runs/migration_fixed/final.nc").exists()   # depends on it
    run1_jobs = _our_jobs(wd)
    # collect, figures, summary ran in the snakemake process (localrules), not through sbatch
    assert "localrule collect:" in text1 and "localrule fig1:" in text1, text1[-3000:]
    assert {_rule_of(c) for _, c in run1_jobs.values()} <= SIM_RULES, run1_jobs
    # 15 simulations + warm_numba, less the 2 released from the cancelled relaxation
    assert len(run1_jobs) == 14, run1_jobs
    assert max_active >= 2 and max_running >= 2, (max_active, max_running)

    # --- 3. the same command again: resumes the cancelled run -------------------------------
    t0 = time.monotonic()
    r2 = _run(_slurm_cmd(wd), cwd=wd, env=env, timeout=TIMEOUT)
    timings["slurm_run2_s"] = round(time.monotonic() - t0, 1)
    text2 = r2.stdout + r2.stderr
    (wd / "run2.log").write_text(text2)
    assert r2.returncode == 0, text2[-5000:]
    all_jobs = _our_jobs(wd)
    run2_jobs = {j: v for j, v in all_jobs.items() if j not in run1_jobs}
    assert sorted(v[1] for v in run2_jobs.values()) == sorted(
        [f"rule_{CANCEL_RULE}_wildcards_{CANCEL_RUN}", "rule_release_wildcards_migration_fixed",
         "rule_release_wildcards_migration_growing"]), run2_jobs
    assert text2.count("has been submitted with SLURM jobid") == 3, text2[-5000:]
    sim_log = (wd / f"results/logs/simulate/{CANCEL_RUN}.log").read_text()
    assert "resuming from" in sim_log, sim_log
    resumed_from = sim_log.split("resuming from ")[1].split()[0]
    step = int(Path(resumed_from).stem.split("_")[1])
    assert step >= max(int(n[len("restart_"):-3]) for n in restart_at_cancel), (resumed_from, restart_at_cancel)
    history = next((wd / "results/runs" / CANCEL_RUN / "restart").glob("*/history.log")).read_text()
    assert "new run" in history and "resuming from" in history, history

    # the scheduler's own records: states, concurrency from submit/start/end times
    ids = sorted(all_jobs)
    acct = {}
    for _ in range(30):   # accounting reaches slurmdbd asynchronously
        acct = _sacct(ids)
        if len(acct) == len(ids) and all(a["End"] not in ("Unknown", "None", "") for a in acct.values()):
            break
        time.sleep(1)
    assert len(acct) == len(ids), (ids, acct)
    assert acct[cancelled]["State"] == "CANCELLED", acct[cancelled]
    for j in ids:
        if j != cancelled:
            assert acct[j]["State"] == "COMPLETED", acct[j]
    sims1 = [a for j, a in acct.items() if j in run1_jobs and _rule_of(a["Comment"]) != "warm_numba"]
    queued_together = _max_overlap([(_ts(a["Submit"]), _ts(a["End"])) for a in sims1])
    running_together = _max_overlap([(_ts(a["Start"]), _ts(a["End"])) for a in sims1])
    assert queued_together >= 2 and running_together >= 2, (queued_together, running_together)
    timings.update(
        sbatch_jobs_run1=len(run1_jobs), sbatch_jobs_run2=len(run2_jobs),
        squeue_max_sim_jobs_pending_or_running=max_active, squeue_max_sim_jobs_running=max_running,
        sacct_max_sim_jobs_queued_together=queued_together, sacct_max_sim_jobs_running_together=running_together,
        cancelled_job=cancelled, restart_files_at_cancel=restart_at_cancel, resumed_from=Path(resumed_from).name,
        sigterm_reached_sphcore="stopped by SIGTERM" in history,
        sacct={j: f'{a["Comment"]} {a["State"]} {a["Elapsed"]}' for j, a in sorted(acct.items(), key=lambda x: int(x[0]))},
    )

    # --- 4. the SLURM results equal the local ones -------------------------------------------
    collected = sorted(p.name for p in (local / "results/collected").glob("*.nc"))
    assert len(collected) == 14, collected   # every run but migration_relax (no figure reads it)
    assert sorted(p.name for p in (wd / "results/collected").glob("*.nc")) == collected
    problems = []
    for name in collected:
        problems += _compare(local / "results/collected" / name, wd / "results/collected" / name)
    for run_dir in sorted((local / "results/runs").iterdir()):
        problems += [f"final.nc of {run_dir.name}: {p}" for p in
                     _compare(run_dir / "final.nc", wd / "results/runs" / run_dir.name / "final.nc")]
    assert not problems, problems
    for fig in [f"fig{i}" for i in range(1, 10)] + [f"figA{i}" for i in range(1, 6)]:
        assert (wd / f"results/figures/{fig}.png").exists(), fig
    assert (wd / "results/summary.md").exists()
    timings["collected_files_compared"] = len(collected)
    timings["final_files_compared"] = len(list((local / "results/runs").iterdir()))
    print("slurm workflow test:", json.dumps(timings, indent=1))
    (tmp_path / "timings.json").write_text(json.dumps(timings, indent=1))
