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


# Beyond the paper: animations (GIF, matplotlib's Pillow writer) of the Sigma maps of the
# reference gap run and of the two-planet runs (relaxation, then the free run), drawn from the
# collected netCDF files only: rule animate_<name> runs workflow/scripts/animate.py and puts
# results/animations/<name>.gif into the report with the caption workflow/report/anim_<name>.rst.
# The frames are the map times of the profile's groups (`set.output.map_times`, taken by the
# animated runs only: common.smk, ANIM_RUNS); a run that stores no maps is left out of its
# animation, and the animation's log and footer say so. A function as figure_rule() above.


def animation_rule(anim):
    rule:
        name:
            f"animate_{anim}"
        input:
            [collected(r) for r in anim_runs(anim)],
        output:
            report(
                f"results/animations/{anim}.gif",
                caption=f"../report/anim_{anim}.rst",
                category="Animations",
                labels={"animation": anim, "profile": PROFILE},
            ),
        params:
            runs=anim_runs(anim),
            wanted=ANIM_RUNS[anim],
            title=ANIM_TITLES[anim],
            profile=PROFILE,
        log:
            f"results/logs/animations/{anim}.log",
        benchmark:
            f"results/benchmarks/animations/{anim}.tsv"
        localrule: True
        conda:
            "../envs/sphcore.yaml"
        script:
            "../scripts/animate.py"


for anim in ANIM_RUNS:
    animation_rule(anim)
