# One CF-style netCDF per run, in physical units (sphcore.collect): what the figures read.


rule collect:
    """Final restart file of a run -> results/collected/<run>.nc (no particles)."""
    input:
        "results/runs/{run}/final.nc",
    output:
        "results/collected/{run}.nc",
    params:
        python=PYTHON,
    log:
        "results/logs/collect/{run}.log",
    benchmark:
        "results/benchmarks/collect/{run}.tsv"
    conda:
        "../envs/sphcore.yaml"
    shell:
        "{params.python} -m sphcore.collect {input} {output} > {log} 2>&1"
