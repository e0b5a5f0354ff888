"""Rule warm_numba: a tiny run with every physics switch on compiles the numba cache once."""
import os
import subprocess
import sys
import tempfile

import yaml

sm = snakemake  # noqa: F821  (provided by Snakemake)
cfg = {
    "name": "warm_numba",
    "disc": {"n_particles": 400, "r_in": 3.0, "r_out": 8.0},
    "sph": {"n_neighbours": 20},
    "viscosity": {"nu": 1.0e15, "bulk": True, "xsph": True, "mg": True, "mg_alpha": 0.1, "mg_beta": 1.0},
    "planets": [{"a": 4.5, "orbit": "free", "accretion": "growing"},
                {"a": 6.5, "orbit": "fixed", "accretion": "fixed"}],
    "output": {"checkpoint_every": 0.01, "record_every": 0.005, "profile_every": 0.01,
               "map_times": [0.0], "map_pixels": 8, "profile_bins": 8},
}
env = dict(os.environ, NUMBA_CACHE_DIR=sm.params.numba_cache, NUMBA_NUM_THREADS=str(sm.threads),
           OMP_NUM_THREADS=str(sm.threads))
with tempfile.TemporaryDirectory() as tmp, open(sm.log[0], "w") as log:
    params = os.path.join(tmp, "warm.yaml")
    with open(params, "w") as fh:
        yaml.safe_dump(cfg, fh)
    cmd = [sys.executable, "-m", "sphcore", "run", params, "--until", "0.02", "--out", os.path.join(tmp, "out")]
    log.write(" ".join(cmd) + "\n")
    log.flush()
    rc = subprocess.call(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        sys.exit(rc)
    restart = sorted(f for f in os.listdir(os.path.join(tmp, "out")) if f.endswith(".nc"))[-1]
    cmd = [sys.executable, "-m", "sphcore.collect", os.path.join(tmp, "out", restart), os.path.join(tmp, "c.nc")]
    rc = subprocess.call(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        sys.exit(rc)
with open(sm.output[0], "w") as fh:
    fh.write(f"numba cache {sm.params.numba_cache} warm for sphcore sources {sm.params.sphcore}\n")
