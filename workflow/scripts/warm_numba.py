"""Rule warm_numba: compile every numba kernel once into the shared cache (see numba_warm.py)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import numba_warm  # noqa: E402

sm = snakemake  # noqa: F821  (provided by Snakemake)
# one numba cache for all jobs: $NUMBA_CACHE_DIR or ./.numba_cache
NUMBA_CACHE = os.environ.get("NUMBA_CACHE_DIR") or os.path.abspath(".numba_cache")
with open(sm.log[0], "w") as log:
    stamp = numba_warm.ensure_warm(NUMBA_CACHE, sm.threads, log)
with open(sm.output[0], "w") as fh:
    fh.write(f"numba cache {NUMBA_CACHE} warm ({os.path.basename(stamp)})\n")
