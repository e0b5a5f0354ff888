"""Shared helpers of the benchmark scripts (benchmarks/) and of the numerical studies (studies/):
workers in subprocesses with a fixed thread count, timing (wall and CPU), CSV output, merging a
variant into a configuration.

A study imports it with `sys.path.insert(0, str(ROOT / "benchmarks"))`; it passes its own
`__file__` to `run_worker` and `STUDIES` (results/studies/) as `out` to `write_csv`.

Every configuration runs in its own process with NUMBA_NUM_THREADS set before numba is
imported, so the thread count is exact. Variants that are compared run in the same process,
back to back, so their ratio is meaningful even on a loaded machine; the load average is
recorded with every row (numba parallel regions slow down badly when the machine is
oversubscribed, see docs/performance.md).
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "benchmarks"     # the benchmarks' outputs
STUDIES = ROOT / "results" / "studies"    # the studies' outputs
PY = sys.executable


def merge(cfg, change):
    """cfg with a variant's changes (in place): a dict value updates that section, any other
    value replaces the field."""
    for k, v in change.items():
        if isinstance(v, dict):
            cfg.setdefault(k, {}).update(v)
        else:
            cfg[k] = v
    return cfg


def run_worker(script: str | Path, args: list[str], threads: int, cache_dir: str | None = None, timeout=None,
               stream_stderr: bool = False) -> dict:
    """Run `script --worker args` with `threads` numba threads; returns its JSON result.

    `script`: a file name in benchmarks/, or the path of the script (a study passes `__file__`).

    With `stream_stderr` the worker's stderr (its progress lines) goes to this process's stderr
    as it is written instead of being kept for the error message."""
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = str(threads)
    env["NUMBA_CACHE_DIR"] = cache_dir or str(ROOT / ".numba_cache")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    path = Path(script) if Path(script).is_absolute() else ROOT / "benchmarks" / script
    cmd = [PY, str(path), "--worker", *args]
    res = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=None if stream_stderr else subprocess.PIPE,
                         text=True, timeout=timeout, cwd=ROOT)
    if res.returncode != 0:
        tail = "(its stderr is above)" if stream_stderr else res.stderr[-3000:]
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{tail}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def emit(result: dict):
    """Worker side: print the result as the last line of stdout."""
    print(json.dumps(result), flush=True)


def load_average() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


class Timer:
    """Accumulates wall and process-CPU seconds per label (CPU time of all threads)."""

    def __init__(self):
        self.wall = {}
        self.cpu = {}

    def time(self, label, fn, *args, **kw):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn(*args, **kw)
        self.wall[label] = self.wall.get(label, 0.0) + time.perf_counter() - w0
        self.cpu[label] = self.cpu.get(label, 0.0) + time.process_time() - c0
        return out


def write_csv(name: str, rows: list[dict], out: Path = OUT):
    """rows as out/name (default results/benchmarks/; studies pass STUDIES)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)
    print(f"wrote {path.relative_to(ROOT)}")
    return path


def print_table(rows: list[dict], keys: list[str]):
    """A Markdown table of the chosen columns (the form the docs quote)."""
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"
        return str(v)
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |")
