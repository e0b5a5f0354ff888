"""Compile the numba cache once, safely when several jobs start together.

`ensure_warm(cache, threads, log)` takes an exclusive lock (fcntl.flock on <cache>/.warm.lock),
and unless <cache>/.warm-<hash of the sphcore sources> exists runs a tiny simulation with every
physics switch on (so every kernel is compiled into the cache) and writes that stamp. Rule
warm_numba calls it before any simulation; every simulation job calls it again, which costs a
lock and a stat when the cache is warm, and after a change of sphcore makes the first job
recompile while the others wait (instead of several jobs compiling the same cache at once).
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
    "viscosity": {"nu": 1.0e15, "bulk": True, "xsph": True, "mg": True, "mg_alpha": 0.1, "mg_beta": 1.0},
    "planets": [{"a": 4.5, "orbit": "free", "accretion": "growing"},
                {"a": 6.5, "orbit": "fixed", "accretion": "fixed"}],
    "output": {"checkpoint_every": 0.01, "record_every": 0.005, "profile_every": 0.01,
               "map_times": [0.0], "map_pixels": 8, "profile_bins": 8},
}


def sphcore_fingerprint():
    import sphcore

    folder = os.path.dirname(os.path.abspath(sphcore.__file__))
    digest = hashlib.sha256()
    for fn in sorted(os.listdir(folder)):
        if fn.endswith(".py"):
            with open(os.path.join(folder, fn), "rb") as fh:
                digest.update(fn.encode() + fh.read())
    return digest.hexdigest()[:16]


def ensure_warm(cache, threads, log):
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
                yaml.safe_dump(WARM_CFG, fh)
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
