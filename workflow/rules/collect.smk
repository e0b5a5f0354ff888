# One CF-style netCDF per run, in physical units (sphcore.collect): what the figures read.


rule collect:
    """Final restart file of a run -> results/collected/<run>.nc (no particles)."""
    input:
        "results/runs/{run}/final.nc",
    output:
        "results/collected/{run}.nc",
    log:
        "results/logs/collect/{run}.log",
    benchmark:
        "results/benchmarks/collect/{run}.tsv"
    localrule: True
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/collect.py"
