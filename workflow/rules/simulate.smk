# Simulations. Each run rule calls `python -m sphcore run PARAMS --until T --resume --out DIR`
# through workflow/scripts/run_sphcore.py, with the restart files in the UNDECLARED folder
# results/runs/<run>/restart/<key>/ (key: hash of the run's parameters and starting state), so
# Snakemake never deletes them: a killed job rerun with the same command resumes from the
# newest intact restart file. The declared output final.nc is a hard link (or copy) of the final
# restart file, written atomically once the run has reached its end time.

# Rule warm_numba and every simulation job share one warm-up, workflow/scripts/numba_warm.py: under
# an exclusive lock, a tiny run with every switch on unless the cache's stamp matches the hash of
# the sphcore sources (then a job pays a lock and a stat). Sims take the flag with ancient():
# re-warming never reruns finished simulations. Every sphcore call is in a `script:`, whose
# sys.executable is the job's interpreter (the conda env's python with --use-conda).
WARM = "results/.numba_warm/warm.txt"


rule warm_numba:
    """Compile every numba kernel once into the shared cache before simulations start."""
    output:
        WARM,
    log:
        "results/logs/warm_numba.log",
    benchmark:
        "results/benchmarks/warm_numba.tsv"
    threads: THREADS
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/numba_warm.py"


rule gap:
    """Gap opening with a planet on a fixed orbit: reference, nu and H/r sweeps, XSPH off."""
    input:
        warm=ancient(WARM),
    output:
        "results/runs/{run}/final.nc",
    wildcard_constraints:
        run=alternatives(GAP_NAMES),
    params:
        **SIM_PARAMS,
    log:
        "results/logs/simulate/{run}.log",
    benchmark:
        "results/benchmarks/simulate/{run}.tsv"
    threads: THREADS
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/run_sphcore.py"


use rule gap as ring with:
    wildcard_constraints:
        run=alternatives(RING_NAMES),


# The relaxation -> release chains are the study's longest (the migration chain is about a quarter
# of the figures profile's CPU): scheduled before the independent gap runs, so that on 2 cores
# they do not run alone at the end while a core idles.
use rule gap as relax with:
    wildcard_constraints:
        run=alternatives(RELAX_NAMES),
    priority: 1


rule release:
    """Planets released after a relaxation (--init-from its final state): migration, two planets."""
    input:
        warm=ancient(WARM),
        init=lambda w: final(RUNS[w.run]["init_from"]),
    output:
        "results/runs/{run}/final.nc",
    wildcard_constraints:
        run=alternatives(RELEASE_NAMES),
    priority: 1
    params:
        **SIM_PARAMS,
    log:
        "results/logs/simulate/{run}.log",
    benchmark:
        "results/benchmarks/simulate/{run}.tsv"
    threads: THREADS
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/run_sphcore.py"
