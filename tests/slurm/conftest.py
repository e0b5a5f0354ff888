"""Shared pieces of the SLURM integration tests: the one-node cluster fixture."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
START = REPO / "cluster" / "start_slurm.sh"


def run(cmd, **kw):
    return subprocess.run(cmd, check=False, capture_output=True, text=True, **kw)


def cluster_up() -> bool:
    """Controller answers, the node is usable, and accounting (sacct: slurmdbd + MariaDB) works."""
    r = run(["scontrol", "ping"])
    if "UP" not in r.stdout:
        return False
    st = run(["sinfo", "-h", "-o", "%T"]).stdout.split()
    if not any(s.startswith(("idle", "mixed", "allocated")) for s in st):
        return False
    return run(["sacct", "-n", "-X", "-S", "now"]).returncode == 0


@pytest.fixture(scope="module")
def slurm_cluster():
    if shutil.which("sbatch") is None:
        pytest.skip("sbatch not on PATH (run cluster/install_slurm.sh)")
    pytest.importorskip("snakemake_executor_plugin_slurm")
    if not cluster_up():
        if os.geteuid() != 0:
            pytest.skip("SLURM cluster not running and not root to start it")
        r = run(["bash", str(START)], timeout=180)
        assert r.returncode == 0, f"start_slurm.sh failed:\n{r.stdout}\n{r.stderr}"
        assert cluster_up(), "cluster not up after start_slurm.sh"
    return True
