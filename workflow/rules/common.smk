# Configuration, run definitions and the parameters of every run (no rules here).
import copy
import re

import yaml
from snakemake.utils import validate

from sphcore import config as sph_config

validate(config, "../schemas/config.schema.yaml")

PROFILE = config["profile"]


def _load_yaml(path):
    with open(path) as fh:
        return yaml.safe_load(fh)


PROFILE_PATH = f"params/profiles/{PROFILE}.yaml"
PROF = _load_yaml(PROFILE_PATH)
validate(PROF, "../schemas/profile.schema.yaml")
GROUPS = PROF["groups"]
THREADS = PROF["threads"]
REFERENCE = _load_yaml(config["reference"])
RUNDEFS = _load_yaml(config["runs"])
validate(RUNDEFS, "../schemas/runs.schema.yaml")
RUNDEFS = RUNDEFS["runs"]


def fmt(v):
    """Sweep value -> the string used in run names (1, 2, 4; 0.1, 0.05, 0.025)."""
    return f"{float(v):g}"


# ------------------------------------------------------------------ the gap runs (sweeps)
NU_FACTORS = [fmt(v) for v in config["sweeps"]["nu_factor"]]
H_VALUES = [fmt(v) for v in config["sweeps"]["h_over_r"]]
H_REF = fmt(config["reference_h_over_r"])


def gap_run(nu, h, variant=""):
    return f"gap_nu{fmt(nu)}_h{fmt(h)}{variant}"


REF_RUN = gap_run(1, H_REF)
NU_RUNS = [gap_run(n, H_REF) for n in NU_FACTORS]  # Fig. 3
H_RUNS = [gap_run(1, h) for h in H_VALUES]  # Fig. 4
NOXSPH_RUN = f"{REF_RUN}_noxsph"  # Fig. A.4
if NOXSPH_RUN not in RUNDEFS:
    raise ValueError(f"params/runs.yaml: run {NOXSPH_RUN} (Fig. A.4) is missing")

_GAP_RE = re.compile(r"gap_nu([0-9.e+-]+)_h([0-9.e+-]+)")
RUNS = {}  # run name -> definition (group, set, init_from)
for name in dict.fromkeys([REF_RUN] + NU_RUNS + H_RUNS):
    nu, h = _GAP_RE.fullmatch(name).groups()
    RUNS[name] = {"group": "gap", "set": {"viscosity": {"nu": float(nu) * config["nu0"]},
                                          "eos": {"h_over_r": float(h)}}}
for name, d in RUNDEFS.items():
    RUNS[name] = d
for name, d in RUNS.items():
    if d.get("init_from") and d["init_from"] not in RUNS:
        raise ValueError(f"params/runs.yaml: runs.{name}.init_from: unknown run {d['init_from']!r}")


# The animations (animate_<name> in workflow/rules/figures.smk): name -> the runs whose maps
# are its frames, in order. Their frames are the `set.output.map_times` of the run's group in the profile; those are
# taken by these runs only (the other runs of a group write only the maps a figure needs).
ANIM_RUNS = {
    "gap": [REF_RUN],
    "two_planets": ["two_planets_relax", "two_planets_free"],
}
ANIM_TITLES = {"gap": "reference gap run", "two_planets": "two planets"}
ANIMATED = {r for runs in ANIM_RUNS.values() for r in runs}


def frame_times(name):
    """The profile's output.map_times of the run's group, for an animated run; [] otherwise."""
    if name not in ANIMATED:
        return []
    return [float(t) for t in GROUPS[RUNS[name]["group"]]["set"].get("output", {}).get("map_times", [])]


def map_times(name):
    """The map times of a run, those its figures need and, for an animated run, the frames of its
    animation (only those: profile-only runs write no maps)."""
    g = GROUPS["gap"]
    times = set(frame_times(name))
    if RUNS[name]["group"] != "gap":
        return sorted(times)
    if name == REF_RUN:
        times.add(g["map_time"])  # Fig. 1, Fig. A.4 (XSPH on)
    if name == NOXSPH_RUN:
        times.add(g["map_time"])  # Fig. A.4 (XSPH off)
    if name in H_RUNS:
        times.add(g["until"])  # Fig. 4
    return sorted(times)


def deep_merge(base, changes):
    out = copy.deepcopy(base)
    for k, v in (changes or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


_CFG_CACHE = {}


def run_config(name):
    """Complete, validated sphcore parameters of a run (physical units), and its end time."""
    if name in _CFG_CACHE:
        return _CFG_CACHE[name]
    d = RUNS[name]
    group = GROUPS[d["group"]]
    if d.get("init_from"):
        base = run_config(d["init_from"])["cfg"]  # inherits the source run's disc and resolution
    else:
        base = REFERENCE
    cfg = deep_merge(base, d["set"])
    cfg = deep_merge(cfg, group["set"])
    cfg["name"] = name
    cfg.setdefault("output", {})["map_times"] = map_times(name)
    try:
        full = sph_config.validate(cfg)
    except sph_config.ConfigError as exc:
        raise ValueError(f"run {name} (profile {PROFILE}): {exc}") from None
    _CFG_CACHE[name] = {"cfg": full, "until": float(group["until"])}
    return _CFG_CACHE[name]


for _name in RUNS:  # every run's parameters are checked before any job starts
    run_config(_name)


def runs_of(*groups):
    return [n for n, d in RUNS.items() if d["group"] in groups]


def alternatives(names):
    return "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True)) or "(?!)"


GAP_NAMES = [n for n in runs_of("gap") if not RUNS[n].get("init_from")]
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
    "figA4": ([REF_RUN, NOXSPH_RUN], {"time": _G["gap"]["map_time"]}),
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
