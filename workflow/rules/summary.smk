# The headline numbers of Schäfer et al. (2004) beside this workflow's values, each headline band
# with a verdict (pass / fail / n.a.; workflow/scripts/verdicts.py).

SUMMARY_RUNS = STUDY.summary_runs  # the gap sweeps, the migration and two-planet runs, the rings


rule summary:
    """results/summary.md and .csv: paper value, this run's value, the verdict against the band, the profile."""
    input:
        [collected(r) for r in SUMMARY_RUNS],
    output:
        md=report("results/summary.md", caption="../report/summary.rst", category="Summary"),
        csv="results/summary.csv",
    params:
        runs=list(SUMMARY_RUNS),
        ref_run=REF_RUN,
        nu_runs=NU_RUNS,
        h_runs=H_RUNS,
        nu_factors=NU_FACTORS,
        h_values=H_VALUES,
        ring_runs=RING_NAMES,
        profile=PROFILE,
        profile_description=PROF["description"],
        nu0=config["nu0"],
    log:
        "results/logs/summary.log",
    benchmark:
        "results/benchmarks/summary.tsv"
    localrule: True
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/summary.py"
