# Figures 1-9 and A.1-A.5, each drawn from collected netCDF files only
# (workflow/scripts/<fig>.py, helpers in workflow/scripts/plotlib.py).

rule fig1:
    input:
        figure_inputs("fig1"),
    output:
        figure_output("fig1"),
    params:
        **figure_params("fig1"),
    log:
        "results/logs/figures/fig1.log",
    benchmark:
        "results/benchmarks/figures/fig1.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig1.py"


rule fig2:
    input:
        figure_inputs("fig2"),
    output:
        figure_output("fig2"),
    params:
        **figure_params("fig2"),
    log:
        "results/logs/figures/fig2.log",
    benchmark:
        "results/benchmarks/figures/fig2.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig2.py"


rule fig3:
    input:
        figure_inputs("fig3"),
    output:
        figure_output("fig3"),
    params:
        **figure_params("fig3"),
    log:
        "results/logs/figures/fig3.log",
    benchmark:
        "results/benchmarks/figures/fig3.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig3.py"


rule fig4:
    input:
        figure_inputs("fig4"),
    output:
        figure_output("fig4"),
    params:
        **figure_params("fig4"),
    log:
        "results/logs/figures/fig4.log",
    benchmark:
        "results/benchmarks/figures/fig4.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig4.py"


rule fig5:
    input:
        figure_inputs("fig5"),
    output:
        figure_output("fig5"),
    params:
        **figure_params("fig5"),
    log:
        "results/logs/figures/fig5.log",
    benchmark:
        "results/benchmarks/figures/fig5.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig5.py"


rule fig6:
    input:
        figure_inputs("fig6"),
    output:
        figure_output("fig6"),
    params:
        **figure_params("fig6"),
    log:
        "results/logs/figures/fig6.log",
    benchmark:
        "results/benchmarks/figures/fig6.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig6.py"


rule fig7:
    input:
        figure_inputs("fig7"),
    output:
        figure_output("fig7"),
    params:
        **figure_params("fig7"),
    log:
        "results/logs/figures/fig7.log",
    benchmark:
        "results/benchmarks/figures/fig7.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig7.py"


rule fig8:
    input:
        figure_inputs("fig8"),
    output:
        figure_output("fig8"),
    params:
        **figure_params("fig8"),
    log:
        "results/logs/figures/fig8.log",
    benchmark:
        "results/benchmarks/figures/fig8.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig8.py"


rule fig9:
    input:
        figure_inputs("fig9"),
    output:
        figure_output("fig9"),
    params:
        **figure_params("fig9"),
    log:
        "results/logs/figures/fig9.log",
    benchmark:
        "results/benchmarks/figures/fig9.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/fig9.py"


rule figA1:
    input:
        figure_inputs("figA1"),
    output:
        figure_output("figA1"),
    params:
        **figure_params("figA1"),
    log:
        "results/logs/figures/figA1.log",
    benchmark:
        "results/benchmarks/figures/figA1.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/figA1.py"


rule figA2:
    input:
        figure_inputs("figA2"),
    output:
        figure_output("figA2"),
    params:
        **figure_params("figA2"),
    log:
        "results/logs/figures/figA2.log",
    benchmark:
        "results/benchmarks/figures/figA2.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/figA2.py"


rule figA3:
    input:
        figure_inputs("figA3"),
    output:
        figure_output("figA3"),
    params:
        **figure_params("figA3"),
    log:
        "results/logs/figures/figA3.log",
    benchmark:
        "results/benchmarks/figures/figA3.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/figA3.py"


rule figA4:
    input:
        figure_inputs("figA4"),
    output:
        figure_output("figA4"),
    params:
        **figure_params("figA4"),
    log:
        "results/logs/figures/figA4.log",
    benchmark:
        "results/benchmarks/figures/figA4.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/figA4.py"


rule figA5:
    input:
        figure_inputs("figA5"),
    output:
        figure_output("figA5"),
    params:
        **figure_params("figA5"),
    log:
        "results/logs/figures/figA5.log",
    benchmark:
        "results/benchmarks/figures/figA5.tsv"
    conda:
        "../envs/sphcore.yaml"
    script:
        "../scripts/figA5.py"
