# Figures 1-9 and A.1-A.5, each drawn from collected netCDF files only
# (workflow/scripts/<fig>.py, helpers in workflow/scripts/plotlib.py).

_G = GROUPS
FIG_SPECS = {
    # name: (runs read, parameters of the plot)
    "fig1": ([REF_RUN], {"time": _G["gap"]["map_time"]}),
    "fig2": ([REF_RUN], {"times": _G["gap"].get("profile_times", [_G["gap"]["until"]])}),
    "fig3": (NU_RUNS, {"time": _G["gap"]["until"], "nu_factors": NU_FACTORS}),
    "fig4": (H_RUNS, {"time": _G["gap"]["until"], "h_values": H_VALUES}),
    "fig5": (["migration_fixed", "migration_growing"], {"nu0": config["nu0"]}),
    "fig6": (["migration_fixed", "migration_growing"], {}),
    "fig7": (["two_planets_relax"],
             {"times": _G["two_planets_relax"].get("profile_times", [_G["two_planets_relax"]["until"]])}),
    "fig8": (["two_planets_free"], {}),
    "fig9": (["two_planets_free"], {}),
    "figA1": (["ring_nu"], {"times": _G["ring"].get("profile_times", [0.0, _G["ring"]["until"]]), "analytic": "all"}),
    "figA2": (["ring_nu_bulk_xsph"], {"times": _G["ring"].get("profile_times", [0.0, _G["ring"]["until"]]), "analytic": "all"}),
    "figA3": (["ring_bulk"], {"times": _G["ring"].get("profile_times", [0.0, _G["ring"]["until"]]), "analytic": "initial"}),
    "figA4": ([REF_RUN, NOXSPH_RUN], {"time": _G["gap"]["map_time"]}),
    "figA5": (["ring_mg"], {"times": _G["ring"].get("profile_times", [0.0, _G["ring"]["until"]]), "analytic": "initial"}),
}
FIGURES = [f"results/figures/{name}.png" for name in FIG_SPECS]

for _fig, (_runs, _extra) in FIG_SPECS.items():

    rule:
        name:
            _fig
        input:
            [collected(r) for r in _runs],
        output:
            report(
                f"results/figures/{_fig}.png",
                caption=f"../report/{_fig}.rst",
                category="Figures",
                labels={"figure": _fig, "profile": PROFILE},
            ),
        params:
            runs=_runs,
            profile=PROFILE,
            **_extra,
        log:
            f"results/logs/figures/{_fig}.log",
        benchmark:
            f"results/benchmarks/figures/{_fig}.tsv"
        conda:
            "../envs/sphcore.yaml"
        script:
            f"../scripts/{_fig}.py"
