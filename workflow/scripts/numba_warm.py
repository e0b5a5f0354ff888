"""The numba warm-up: compile every kernel once into the shared cache, safely when several jobs
start together. Rule warm_numba runs this file as its script; every simulation job imports it
(workflow/scripts/run_sphcore.py) and calls `ensure_warm` again before it starts sphcore.

`ensure_warm(cache, threads, log)` takes an exclusive lock (fcntl.flock on <cache>/.warm.lock)
and, unless the stamp <cache>/.warm-<hash> exists, runs a tiny simulation with every physics
switch on through the public CLI (`python -m sphcore run`, then `python -m sphcore.collect`) and
writes the stamp. The hash covers every sphcore/**/*.py (path and contents), so a change anywhere
in the package, new subpackages included, makes the first job recompile while the others wait on
the lock; with a warm cache a call costs a lock, reading the sources and a stat.

The subprocesses use sys.executable: the interpreter of the job running this code, which is the
conda env's python under --use-conda / --sdm conda (Snakemake runs a rule's script with it).

Outside Snakemake: python workflow/scripts/numba_warm.py [--cache DIR] [--threads N]
"""
import fcntl
import hashlib
import os
import subprocess
import sys
import tempfile

import yaml

WARM_CFG = {
    "name": "warm_numba",
    "disc": {"n_particles": 400, "r_in": 3.0, "r_out": 8.0},
    "sph": {"n_neighbours": 20},
    # every boolean switch of the viscosity section is turned on as well (`warm_config`)
    "viscosity": {"nu": 1.0e15, "mg_alpha": 0.1, "mg_beta": 1.0},
    "planets": [{"a": 4.5, "orbit": "free", "accretion": "growing"},
                {"a": 6.5, "orbit": "fixed", "accretion": "fixed"}],
    "output": {"checkpoint_every": 0.01, "record_every": 0.005, "profile_every": 0.01,
               "map_times": [0.0], "map_pixels": 8, "profile_bins": 8},
}


def warm_config():
    """WARM_CFG with every boolean of the parameters' viscosity section on, so that a new
    viscous term (a new switch in sphcore.config.DEFAULTS) is compiled too."""
    from sphcore.config import DEFAULTS

    cfg = {k: (dict(v) if isinstance(v, dict) else v) for k, v in WARM_CFG.items()}
    for key, (default, typ, _) in DEFAULTS["viscosity"].items():
        if typ is bool:
            cfg["viscosity"][key] = True
    return cfg


def default_cache():
    """One numba cache for all jobs: $NUMBA_CACHE_DIR, else ./.numba_cache."""
    return os.environ.get("NUMBA_CACHE_DIR") or os.path.abspath(".numba_cache")


def sphcore_fingerprint():
    """Hash of every sphcore/**/*.py (relative path and contents), in a fixed order."""
    import sphcore

    root = os.path.dirname(os.path.abspath(sphcore.__file__))
    digest = hashlib.sha256()
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
        for fn in sorted(files):
            if fn.endswith(".py"):
                path = os.path.join(folder, fn)
                rel = os.path.relpath(path, root).replace(os.sep, "/")
                with open(path, "rb") as fh:
                    digest.update(rel.encode() + b"\0" + fh.read() + b"\0")
    return digest.hexdigest()[:16]


def ensure_warm(cache, threads, log):
    """Warm `cache` unless it is warm for these sphcore sources; returns the stamp's path."""
    os.makedirs(cache, exist_ok=True)
    stamp = os.path.join(cache, f".warm-{sphcore_fingerprint()}")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS=str(threads), OMP_NUM_THREADS=str(threads))
    with open(os.path.join(cache, ".warm.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if os.path.exists(stamp):
            return stamp
        with tempfile.TemporaryDirectory() as tmp:
            params = os.path.join(tmp, "warm.yaml")
            with open(params, "w") as fh:
                yaml.safe_dump(warm_config(), fh)
            out = os.path.join(tmp, "out")
            cmd = [sys.executable, "-m", "sphcore", "run", params, "--until", "0.02", "--out", out]
            log.write("warming the numba cache: " + " ".join(cmd) + "\n")
            log.flush()
            rc = subprocess.call(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
            if rc == 0:
                restart = sorted(f for f in os.listdir(out) if f.endswith(".nc"))[-1]
                rc = subprocess.call([sys.executable, "-m", "sphcore.collect", os.path.join(out, restart),
                                      os.path.join(tmp, "c.nc")], env=env, stdout=log, stderr=subprocess.STDOUT)
            if rc != 0:
                raise SystemExit(rc)
        with open(stamp, "w") as fh:
            fh.write("warm\n")
    return stamp


def _rule(sm):
    """Rule warm_numba: warm the cache, then write the flag file the simulations wait for."""
    cache = default_cache()
    with open(sm.log[0], "w") as log:
        stamp = ensure_warm(cache, sm.threads, log)
    with open(sm.output[0], "w") as fh:
        fh.write(f"numba cache {cache} warm ({os.path.basename(stamp)})\n")


if __name__ == "__main__":
    if "snakemake" in globals():
        _rule(snakemake)  # noqa: F821  (provided by Snakemake)
    else:
        import argparse

        parser = argparse.ArgumentParser(description="compile sphcore's numba kernels into the cache")
        parser.add_argument("--cache", default=default_cache())
        parser.add_argument("--threads", type=int, default=1)
        args = parser.parse_args()
        print(ensure_warm(args.cache, args.threads, sys.stdout))
