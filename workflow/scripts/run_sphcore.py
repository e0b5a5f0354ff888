"""Run rules (gap, ring, relax, release): one sphcore run that resumes after a kill.

Writes the run's parameter file and calls

    NUMBA_NUM_THREADS={threads} python -m sphcore run PARAMS --until T --resume \
        --out results/runs/<run>/restart/<key> [--init-from INIT]

The restart folder is not a declared output (Snakemake deletes declared outputs of failed jobs);
its key hashes the parameters (without the end time, so a longer --until continues the run) and
the starting state, so a changed run never resumes from a stale file. SIGTERM/SIGINT are passed
on to sphcore, which writes a restart file and exits 143/130. At the end the final restart file
is hard-linked (or copied) atomically to the declared output. Each attempt's log is also appended
to <restart folder>/history.log (Snakemake replaces the job log on a rerun).
"""
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys

import yaml

from sphcore import io

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import numba_warm  # noqa: E402

sm = snakemake  # noqa: F821  (provided by Snakemake)
# one numba cache for all jobs (compiled once by rule warm_numba): $NUMBA_CACHE_DIR or ./.numba_cache
NUMBA_CACHE = os.environ.get("NUMBA_CACHE_DIR") or os.path.abspath(".numba_cache")
cfg, until = sm.params.cfg, float(sm.params.until)
out_path = sm.output[0]
run_dir = os.path.dirname(out_path)
init = sm.input.get("init") if hasattr(sm.input, "get") else None
init = init or None

key_src = json.dumps(cfg, sort_keys=True)
if init:
    key_src += io.read_verified(init).attrs.get("checksum", "")
key = hashlib.sha256(key_src.encode()).hexdigest()[:12]
restart_dir = os.path.join(run_dir, "restart", key)
os.makedirs(restart_dir, exist_ok=True)
params_path = os.path.join(restart_dir, "params.yaml")
tmp = params_path + ".tmp"
with open(tmp, "w") as fh:
    yaml.safe_dump(cfg, fh, sort_keys=False)
os.replace(tmp, params_path)

cmd = [sys.executable, "-m", "sphcore", "run", params_path, "--until", repr(until),
       "--out", restart_dir, "--resume", "--keep", "3"]
if init:
    cmd += ["--init-from", init]
env = dict(os.environ, NUMBA_NUM_THREADS=str(sm.threads), OMP_NUM_THREADS=str(sm.threads),
           NUMBA_CACHE_DIR=NUMBA_CACHE)



def keep_history():
    """Snakemake replaces the job's log on a rerun: append each attempt to history.log too."""
    with open(sm.log[0]) as src, open(os.path.join(restart_dir, "history.log"), "a") as dst:
        dst.write(src.read())


with open(sm.log[0], "a") as log:
    numba_warm.ensure_warm(NUMBA_CACHE, sm.threads, log)
    log.write(f"$ NUMBA_NUM_THREADS={sm.threads} {' '.join(cmd)}\n")
    log.flush()
    child = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)

    def forward(signum, frame):
        child.send_signal(signum)

    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, forward)
    while True:
        try:
            rc = child.wait()
            break
        except InterruptedError:
            continue
    if rc != 0:
        log.write(f"sphcore run exited with {rc}; restart files kept in {restart_dir}\n")
        log.flush()
        keep_history()
        sys.exit(rc)
    found = io.newest_good_checkpoint(restart_dir, log=lambda m: log.write(m + "\n"))
    if not found:
        log.write("no intact restart file after the run\n")
        sys.exit(3)
    src, ds = found
    t_end = until * float(ds.attrs["time_unit_code"])
    if float(ds.attrs["t"]) < t_end * (1 - 1e-12):
        log.write(f"final restart file {src} is at t = {ds.attrs['t']} < {t_end}\n")
        sys.exit(3)
    tmp = os.path.join(run_dir, f".final.nc.tmp{os.getpid()}")
    try:
        os.link(src, tmp)
    except OSError:
        shutil.copyfile(src, tmp)
    os.replace(tmp, out_path)
    log.write(f"final state: {src} -> {out_path}\n")
    log.flush()
    keep_history()
