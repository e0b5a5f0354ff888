# Figures 1-9 and A.1-A.5, each drawn from collected netCDF files only: one rule per figure,
# generated from FIG_SPECS (common.smk: runs read, plot parameters). Rule <fig> runs
# workflow/scripts/<fig>.py (helpers in workflow/scripts/plotlib.py) and puts
# results/figures/<fig>.png into the report with the caption workflow/report/<fig>.rst.
# Local rules: a figure takes seconds, a cluster job for it would mostly wait in the queue.
#
# figure_rule() defines one figure's rule; the loop below calls it once per figure. Written in a
# function, not in the loop's body: Snakemake evaluates the `script:` path again when the job
# runs, in the namespace the rule was written in. In the loop's body that is the module, where
# `fig` is the last figure by then (every figure would run figA5.py); in the function it is the
# `fig` of that call.


def figure_rule(fig):
    rule:
        name:
            fig
        input:
            figure_inputs(fig),
        output:
            figure_output(fig),
        params:
            **figure_params(fig),
        log:
            f"results/logs/figures/{fig}.log",
        benchmark:
            f"results/benchmarks/figures/{fig}.tsv"
        localrule: True
        conda:
            "../envs/sphcore.yaml"
        script:
            f"../scripts/{fig}.py"


for fig in FIG_SPECS:
    figure_rule(fig)
