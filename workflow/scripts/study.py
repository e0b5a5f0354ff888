"""The study's runs, composed from its parameter files: one place for the workflow
(workflow/rules/common.smk), benchmarks/profile_cost.py and the progress summary
(workflow/scripts/progress.py), so that none of them can compose a run differently.

A run's parameters are params/reference.yaml, then the run's `set` (params/runs.yaml, or the
sweep values of a gap run), then its profile group's `set`; a run with `init_from` starts from
its source run's complete parameters instead of the reference. Pure Python and PyYAML (no
Snakemake): the workflow validates the files against its schemas between `Study(...)` and
`compose()`.
"""
from __future__ import annotations

import copy
import re
from pathlib import Path

import yaml

GAP_RE = re.compile(r"gap_nu([0-9.e+-]+)_h([0-9.e+-]+)")

# The animations (rules animate_<name>): name -> the runs whose maps are its frames, in order.
ANIM_RUNS_OF = {"gap": ["{ref}"], "two_planets": ["two_planets_relax", "two_planets_free"]}
# The runs the summary reads, besides the gap sweeps and the rings.
SUMMARY_OTHERS = ["migration_fixed", "migration_growing", "two_planets_relax", "two_planets_free"]


def load_yaml(path):
    with open(path) as fh:
        return yaml.safe_load(fh)


def fmt(v):
    """Sweep value -> the string used in run names (1, 2, 4; 0.1, 0.05, 0.025)."""
    return f"{float(v):g}"


def gap_run(nu, h, variant=""):
    return f"gap_nu{fmt(nu)}_h{fmt(h)}{variant}"


def deep_merge(base, changes):
    """`base` with `changes` merged in, nested dicts key by key (neither argument is modified)."""
    out = copy.deepcopy(base)
    for k, v in (changes or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


class Study:
    """The runs of one profile. `config` is the workflow configuration (params/study.yaml with
    its overrides: profile, nu0, sweeps, reference_h_over_r, reference, runs); paths in it are
    relative to `root` (the workflow's directory)."""

    def __init__(self, config, root="."):
        root = Path(root)
        self.config = config
        self.profile = config["profile"]
        self.profile_path = root / "params" / "profiles" / f"{self.profile}.yaml"
        self.profile_def = load_yaml(self.profile_path)
        self.reference = load_yaml(root / config["reference"])
        self.rundefs_file = load_yaml(root / config["runs"])
        self._cfg_cache = {}

    def compose(self, validate):
        """Name the runs and check every run's parameters (`validate`: a run's parameter dict ->
        the complete, validated one, sphcore.config.validate; it raises a ValueError naming the
        field)."""
        c = self.config
        self.groups = self.profile_def["groups"]
        self.threads = self.profile_def["threads"]
        self.rundefs = self.rundefs_file["runs"]
        self.nu_factors = [fmt(v) for v in c["sweeps"]["nu_factor"]]
        self.h_values = [fmt(v) for v in c["sweeps"]["h_over_r"]]
        h_ref = fmt(c["reference_h_over_r"])
        self.ref_run = gap_run(1, h_ref)
        self.nu_runs = [gap_run(n, h_ref) for n in self.nu_factors]  # Fig. 3
        self.h_runs = [gap_run(1, h) for h in self.h_values]  # Fig. 4
        self.noxsph_run = f"{self.ref_run}_noxsph"  # Fig. A.4, XSPH off
        if self.noxsph_run not in self.rundefs:
            raise ValueError(f"params/runs.yaml: run {self.noxsph_run} (Fig. A.4) is missing")
        # Fig. A.4, XSPH on: the reference gap run, or with an `xsph` group in the profile (its gap
        # group runs a scheme without XSPH) a twin of it in that group, beside the _noxsph run
        self.xsph_group = "xsph" if "xsph" in self.groups else "gap"
        self.xsph_run = self.ref_run if self.xsph_group == "gap" else f"{self.ref_run}_xsph"
        runs = {}  # run name -> definition (group, set, init_from)
        for name in dict.fromkeys([self.ref_run] + self.nu_runs + self.h_runs):
            nu, h = GAP_RE.fullmatch(name).groups()
            runs[name] = {"group": "gap", "set": {"viscosity": {"nu": float(nu) * c["nu0"]},
                                                  "eos": {"h_over_r": float(h)}}}
        runs.update(self.rundefs)
        if self.xsph_group != "gap":
            runs[self.noxsph_run] = {**runs[self.noxsph_run], "group": self.xsph_group}
            runs[self.xsph_run] = {"group": self.xsph_group, "set": copy.deepcopy(runs[self.ref_run]["set"])}
        for name, d in runs.items():
            if d.get("init_from") and d["init_from"] not in runs:
                raise ValueError(f"params/runs.yaml: runs.{name}.init_from: unknown run {d['init_from']!r}")
        self.runs = runs
        self.anim_runs = {k: [r.format(ref=self.ref_run) for r in v] for k, v in ANIM_RUNS_OF.items()}
        self.animated = {r for v in self.anim_runs.values() for r in v}
        self.ring_names = self.runs_of("ring")
        self.summary_runs = list(dict.fromkeys([self.ref_run] + self.nu_runs + self.h_runs + SUMMARY_OTHERS
                                               + self.ring_names))
        self._validate = validate
        for name in runs:  # every run's parameters are checked before any job starts
            self.run_config(name)
        return self

    def runs_of(self, *groups):
        return [n for n, d in self.runs.items() if d["group"] in groups]

    def frame_times(self, name):
        """The profile's output.map_times of the run's group, for an animated run; [] otherwise."""
        if name not in self.animated:
            return []
        out = self.groups[self.runs[name]["group"]]["set"].get("output", {})
        return [float(t) for t in out.get("map_times", [])]

    def map_times(self, name):
        """The map times of a run: those its figures need and, for an animated run, the frames of
        its animation (only those: profile-only runs write no maps)."""
        g = self.groups["gap"]
        times = set(self.frame_times(name))
        if self.runs[name]["group"] not in ("gap", self.xsph_group):
            return sorted(times)
        if name in (self.ref_run, self.xsph_run, self.noxsph_run):
            times.add(g["map_time"])  # Fig. 1; Fig. A.4 (XSPH on, off)
        if name in self.h_runs:
            times.add(g["until"])  # Fig. 4
        return sorted(times)

    def until(self, name):
        """The run's end time, in its output time unit."""
        return float(self.groups[self.runs[name]["group"]]["until"])

    def run_config(self, name):
        """{"cfg": complete, validated parameters of a run (physical units), "until": its end time}.
        The source run of `init_from` is the validated one (the release inherits its defaults)."""
        if name in self._cfg_cache:
            return self._cfg_cache[name]
        d = self.runs[name]
        base = self.run_config(d["init_from"])["cfg"] if d.get("init_from") else self.reference
        cfg = deep_merge(deep_merge(base, d["set"]), self.groups[d["group"]]["set"])
        cfg["name"] = name
        cfg.setdefault("output", {})["map_times"] = self.map_times(name)
        try:
            full = self._validate(cfg)
        except ValueError as exc:  # sphcore.config.ConfigError: name the run and the profile
            raise ValueError(f"run {name} (profile {self.profile}): {exc}") from None
        self._cfg_cache[name] = {"cfg": full, "until": self.until(name)}
        return self._cfg_cache[name]
