# Snakemake workflow of the study: gap opening, migration, two planets and viscous-ring tests
# of Schäfer, Speith, Hipp & Kley (2004), figures 1-9 and A.1-A.5. See docs/WORKFLOW.md.
#
#   snakemake --cores 2                              # the default profile (quick)
#   snakemake --cores 2 --config profile=figures     # paper times, one night on 2 cores
#   snakemake --cores 2 results/figures/fig3.png     # one figure (and only its runs)
from snakemake.utils import min_version

min_version("8.0")


configfile: "params/study.yaml"


# Only the simulations (warm_numba, gap, ring, relax, release) become cluster jobs; collect, the
# figures, summary and all take seconds and are `localrule: True` (run in the snakemake process).
include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/summary.smk"


rule all:
    input:
        FIGURES,
        "results/summary.md",
        "results/summary.csv",
    localrule: True
    default_target: True
