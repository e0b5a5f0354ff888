# Configuration, run definitions and the parameters of every run (no rules here). The runs are
# composed by workflow/scripts/study.py (shared with benchmarks/profile_cost.py and the progress
# summary, workflow/scripts/progress.py); this file names them for the rules.
import re
import sys

from snakemake.utils import validate

from sphcore import config as sph_config

sys.path.insert(0, f"{workflow.basedir}/workflow/scripts")
import study  # noqa: E402

validate(config, "../schemas/config.schema.yaml")

STUDY = study.Study(config)
validate(STUDY.profile_def, "../schemas/profile.schema.yaml")
validate(STUDY.rundefs_file, "../schemas/runs.schema.yaml")
STUDY.compose(sph_config.validate)

PROFILE = STUDY.profile
PROFILE_PATH = str(STUDY.profile_path)
PROF = STUDY.profile_def
GROUPS = STUDY.groups
THREADS = STUDY.threads
fmt = study.fmt

# ------------------------------------------------------------------ the gap runs (sweeps)
NU_FACTORS = STUDY.nu_factors
H_VALUES = STUDY.h_values
REF_RUN = STUDY.ref_run
NU_RUNS = STUDY.nu_runs  # Fig. 3
H_RUNS = STUDY.h_runs  # Fig. 4
NOXSPH_RUN = STUDY.noxsph_run  # Fig. A.4, XSPH off
XSPH_RUN = STUDY.xsph_run  # Fig. A.4, XSPH on (the reference run, or its twin in the profile's xsph group)
RUNS = STUDY.runs  # run name -> definition (group, set, init_from)

# The animations (animate_<name> in workflow/rules/figures.smk): name -> the runs whose maps
# are its frames, in order (study.ANIM_RUNS_OF).
ANIM_RUNS = STUDY.anim_runs
ANIM_TITLES = {"gap": "reference gap run", "two_planets": "two planets"}
map_times = STUDY.map_times
run_config = STUDY.run_config
runs_of = STUDY.runs_of


def alternatives(names):
    return "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True)) or "(?!)"


GAP_NAMES = [n for n in runs_of("gap", "xsph") if not RUNS[n].get("init_from")]
RING_NAMES = runs_of("ring")
RELAX_NAMES = [n for n in RUNS if not RUNS[n].get("init_from") and RUNS[n]["group"].endswith("_relax")]
RELEASE_NAMES = [n for n in RUNS if RUNS[n].get("init_from")]


def final(name):
    return f"results/runs/{name}/final.nc"


def collected(name):
    return f"results/collected/{name}.nc"


# ------------------------------------------------------------------ simulation rules' parameters
def _sim_params(wildcards):
    return run_config(wildcards.run)


SIM_PARAMS = dict(
    cfg=lambda w: _sim_params(w)["cfg"],
    until=lambda w: _sim_params(w)["until"],
)


# ------------------------------------------------------------------ figures: runs read and plot parameters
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
    "figA4": ([XSPH_RUN, NOXSPH_RUN], {"time": _G["gap"]["map_time"]}),
    "figA5": (["ring_mg"], {"times": _G["ring"].get("profile_times", [0.0, _G["ring"]["until"]]), "analytic": "initial"}),
}
# The figures that the target all builds: the PNGs and the animations (GIFs, animate_<name> in
# figures.smk).
FIGURES = [f"results/figures/{name}.png" for name in FIG_SPECS]


def anim_runs(name):
    """The runs of an animation that store maps (a run without map times is left out; the script
    stops with a message if none has any)."""
    return [r for r in ANIM_RUNS[name] if map_times(r)] or ANIM_RUNS[name][:1]


ANIMATIONS = [f"results/animations/{name}.gif" for name in ANIM_RUNS]
FIGURES += ANIMATIONS


def figure_inputs(name):
    return [collected(r) for r in FIG_SPECS[name][0]]


def figure_output(name):
    return report(
        f"results/figures/{name}.png",
        caption=f"../report/{name}.rst",
        category="Figures",
        labels={"figure": name, "profile": PROFILE},
    )


def figure_params(name):
    return dict(runs=FIG_SPECS[name][0], profile=PROFILE, **FIG_SPECS[name][1])
