"""The toy workflow cluster/selftest/Snakefile through a real SLURM scheduler.

Run with `pytest -m slurm tests/slurm` (the default suite deselects the
`slurm` marker).  Needs Debian's slurm-wlm (cluster/install_slurm.sh); the
one-node cluster is started with cluster/start_slurm.sh if it is not up.

What it checks, with snakemake-executor-plugin-slurm and the workflow profile
workflow/profiles/slurm:
  * several part jobs are queued at once through sbatch (2 CPUs: 2 run, the
    rest pend), each sees SLURM_CPUS_PER_TASK = its rule's threads;
  * one running job is killed with scancel: snakemake reports it failed,
    the other jobs finish (--keep-going), snakemake exits non-zero;
  * a re-run resubmits only the cancelled job and finishes the workflow;
  * sacct (slurmdbd accounting) and squeue saw every job with its final state.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import run as _run

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[2]
SNAKEFILE = REPO / "cluster" / "selftest" / "Snakefile"
PROFILE = REPO / "workflow" / "profiles" / "slurm"

NPARTS = 4
SLEEP = 15  # seconds per part job: long enough to scancel one mid-run





def _env():
    env = os.environ.copy()
    # jobs inherit this environment (sbatch --export=ALL): the job step must
    # find the same snakemake/python
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _snakemake_cmd(workdir: Path, *extra: str) -> list[str]:
    return [
        sys.executable, "-m", "snakemake",
        "-s", str(SNAKEFILE),
        "-d", str(workdir),
        "--workflow-profile", str(PROFILE),
        "--jobs", "4",
        "--default-resources", "slurm_partition=debug", "runtime=5", "mem_mb=500",
        "--slurm-init-seconds-before-status-checks", "5",
        "--config", f"nparts={NPARTS}", f"sleep={SLEEP}",
        *extra,
    ]


def _our_jobs(workdir: Path) -> list[tuple[str, str, str]]:
    """(jobid, state, comment) of the jobs squeue knows with this work dir."""
    out = _run(["squeue", "-h", "--states=all", "-o", "%i|%T|%k|%Z"]).stdout
    jobs = []
    for line in out.splitlines():
        parts = line.split("|")
        if len(parts) == 4 and Path(parts[3]) == workdir:
            jobs.append((parts[0], parts[1], parts[2]))
    return jobs


def _sacct_states(jobids) -> dict[str, str]:
    out = _run(
        ["sacct", "-X", "-n", "-P", "-j", ",".join(jobids), "--format=JobIdRaw,State"]
    ).stdout
    states = {}
    for line in out.splitlines():
        if "|" in line:
            jid, state = line.split("|", 1)
            states[jid] = state.split()[0]  # "CANCELLED by 0" -> CANCELLED
    return states


def _parse_kv(path: Path) -> dict[str, str]:
    return dict(
        line.split("=", 1) for line in path.read_text().splitlines() if "=" in line
    )


def test_selftest_through_slurm_with_scancel_and_resume(slurm_cluster, tmp_path):
    workdir = tmp_path.resolve()
    env = _env()

    # --- run 1: queue all part jobs, scancel one while it runs ------------
    log1 = open(workdir / "run1.log", "w")  # noqa: SIM115 (closed in the finally below)
    proc = subprocess.Popen(
        _snakemake_cmd(workdir, "--keep-going"),
        cwd=workdir, env=env, stdout=log1, stderr=subprocess.STDOUT, text=True,
    )
    cancelled = None
    queued_at_once = 0
    deadline = time.time() + 60
    try:
        while time.time() < deadline and proc.poll() is None:
            jobs = [j for j in _our_jobs(workdir) if j[2].startswith("rule_part")]
            active = [j for j in jobs if j[1] in ("PENDING", "RUNNING")]
            queued_at_once = max(queued_at_once, len(active))
            running = [j for j in jobs if j[1] == "RUNNING"]
            if running and queued_at_once >= NPARTS:
                cancelled = running[0]
                break
            time.sleep(0.5)
        assert cancelled is not None, (
            "no running part job seen; log:\n" + (workdir / "run1.log").read_text()
        )
        r = _run(["scancel", cancelled[0]])
        assert r.returncode == 0, r.stderr
        rc1 = proc.wait(timeout=150)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=30)
        log1.close()
    text1 = (workdir / "run1.log").read_text()

    assert queued_at_once == NPARTS, f"expected {NPARTS} part jobs queued at once"
    assert rc1 != 0, "snakemake should fail after a job was cancelled:\n" + text1
    assert f"SLURM-job '{cancelled[0]}' failed" in text1, text1
    cancelled_part = cancelled[2].rsplit("_", 1)[-1]
    assert not (workdir / "parts" / f"part_{cancelled_part}.txt").exists()
    done_first = sorted(p.name for p in (workdir / "parts").glob("part_*.txt"))
    assert len(done_first) == NPARTS - 1, done_first

    # --- run 2: resubmits only the cancelled job, finishes -----------------
    r2 = _run(_snakemake_cmd(workdir), cwd=workdir, env=env, timeout=150)
    text2 = r2.stdout + r2.stderr
    (workdir / "run2.log").write_text(text2)
    assert r2.returncode == 0, text2
    assert text2.count("has been submitted with SLURM jobid") == 2, text2  # part + combine

    # --- outputs -----------------------------------------------------------
    parts = sorted((workdir / "parts").glob("part_*.txt"))
    assert len(parts) == NPARTS
    job_ids = set()
    for p in parts:
        kv = _parse_kv(p)
        assert kv["SLURM_JOB_ID"] != "none", f"{p} not written inside a SLURM job"
        assert kv["SLURM_CPUS_PER_TASK"] == kv["threads"] == "1"
        job_ids.add(kv["SLURM_JOB_ID"])
    assert len(job_ids) == NPARTS
    combined = (workdir / "combined.txt").read_text()
    assert "SLURM_CPUS_PER_TASK=2" in combined  # threads: 2 -> --cpus-per-task=2
    combine_id = combined.split("combine SLURM_JOB_ID=")[1].split()[0]
    summary = (workdir / "summary.txt").read_text().splitlines()
    assert summary[0] == str(NPARTS)
    assert summary[1] == "summary SLURM_JOB_ID=none"  # localrule: not submitted

    # --- the scheduler's own records ----------------------------------------
    all_ids = sorted(job_ids | {combine_id, cancelled[0]})
    states = {}
    for _ in range(30):  # accounting reaches slurmdbd asynchronously
        states = _sacct_states(all_ids)
        if len(states) == len(all_ids):
            break
        time.sleep(1)
    assert states.get(cancelled[0]) == "CANCELLED", states
    for jid in job_ids | {combine_id}:
        assert states.get(jid) == "COMPLETED", (jid, states)

    seen = {j[0]: j[1] for j in _our_jobs(workdir)}
    assert seen.get(cancelled[0]) == "CANCELLED", seen
    for jid in job_ids | {combine_id}:
        assert seen.get(jid) == "COMPLETED", (jid, seen)
