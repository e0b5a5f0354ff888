# Snakemake workflow of the study: gap opening, migration, two planets and viscous-ring tests
# of Schäfer, Speith, Hipp & Kley (2004), figures 1-9 and A.1-A.5. See docs/WORKFLOW.md.
#
#   snakemake --cores 2                              # the default profile (quick)
#   snakemake --cores 2 --config profile=figures     # paper times, one night on 2 cores
#   snakemake --cores 2 results/figures/fig3.png     # one figure (and only its runs)
from snakemake.utils import min_version

min_version("8.0")


configfile: "params/study.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/summary.smk"


# Kept in the snakemake process on a cluster (--executor slurm): collection, figures and the
# summary take seconds, a batch job for each would mostly wait in the queue.
localrules:
    all,
    collect,
    summary,
    fig1,
    fig2,
    fig3,
    fig4,
    fig5,
    fig6,
    fig7,
    fig8,
    fig9,
    figA1,
    figA2,
    figA3,
    figA4,
    figA5,


rule all:
    input:
        FIGURES,
        "results/summary.md",
        "results/summary.csv",
    default_target: True
