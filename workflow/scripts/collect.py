"""Rule collect: `python -m sphcore.collect FINAL.nc OUT.nc`, in the job's own interpreter.

A `script:` runs in the rule's environment: the conda env's python with --use-conda /
--sdm conda, the interpreter of Snakemake otherwise (no PATH lookup). Output and errors go
to the job's log, as `> {log} 2>&1` would.
"""
import os
import sys

sm = snakemake  # noqa: F821  (provided by Snakemake)
with open(sm.log[0], "w") as log:
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    from sphcore import collect

    print(f"{sys.executable}: sphcore {os.path.dirname(collect.__file__)}", file=sys.stderr)
    rc = collect.main([sm.input[0], sm.output[0]])
sys.exit(rc)
