"""Projected cost of a workflow profile: each run's CPU time over a short stretch, scaled to its end.

    NUMBA_NUM_THREADS=1 python benchmarks/profile_cost.py figures [RUN SPAN ...]

Default runs and spans (in each run's output time unit): every gap run of the sweeps over 1
orbit, the relaxations over 1 orbit, the released planets over 24 yr, the rings over 3e4 s. A
run's parameters are composed as the workflow composes them (params/reference.yaml, the run's
`set` in params/runs.yaml or the sweep values of a gap run, the profile group's `set`; a run
with `init_from` starts from its source's parameters), without the maps. It starts from the
initial state, not from the relaxed one, and a disc's cost changes as its gap opens, so this
is an estimate of the order of the run time, not a measurement of it. Prints CPU per time unit,
the projected CPU hours of each run and in total, and the two-core wall time of the longest
chain (relaxation + release) beside half the total.
"""
import copy
import re
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
GAP = re.compile(r"gap_nu([0-9.e+-]+)_h([0-9.e+-]+)")


def merge(base, changes):
    out = copy.deepcopy(base)
    for k, v in (changes or {}).items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def load(name):
    return yaml.safe_load((ROOT / name).read_text())


def main(argv):
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    profile = argv[0] if argv else "figures"
    study, ref, runs = load("params/study.yaml"), load("params/reference.yaml"), load("params/runs.yaml")["runs"]
    groups = load(f"params/profiles/{profile}.yaml")["groups"]
    nu0 = study["nu0"]
    gap_runs = {f"gap_nu{float(f):g}_h{float(study['reference_h_over_r']):g}" for f in study["sweeps"]["nu_factor"]} | \
        {f"gap_nu1_h{float(h):g}" for h in study["sweeps"]["h_over_r"]}

    def definition(name):
        if name in runs:
            return runs[name]
        nu, h = GAP.fullmatch(name).groups()
        return {"group": "gap", "set": {"viscosity": {"nu": float(nu) * nu0}, "eos": {"h_over_r": float(h)}}}

    def config(name):
        d = definition(name)
        base = config(d["init_from"]) if d.get("init_from") else ref
        return merge(merge(base, d["set"]), groups[d["group"]]["set"])

    if len(argv) > 1:
        todo = [(n, float(s)) for n, s in zip(argv[1::2], argv[2::2])]
    else:
        span = {"gap": 1.0, "migration_relax": 1.0, "two_planets_relax": 1.0, "migration": 24.0, "two_planets": 24.0,
                "ring": 3.0e4}
        todo = [(n, span["gap"]) for n in sorted(gap_runs)] + \
            [(n, span[d["group"]]) for n, d in runs.items()]
    hours = {}
    for name, span in todo:
        cfg = config(name)
        cfg["name"] = name
        cfg["output"] = {**cfg.get("output", {}), "map_times": [], "progress_every": 1e9, "checkpoint_every": 1e9}
        sim = Simulation.from_config(validate(cfg), log=lambda msg: None)
        sim.step()   # compiled kernels loaded, first evaluation done
        unit = sim.params.output.time_unit
        t0, c0 = sim.t, time.process_time()
        while sim.t - t0 < span * unit:
            sim.step()
        per_unit = (time.process_time() - c0) / ((sim.t - t0) / unit)
        until = groups[definition(name)["group"]]["until"]
        hours[name] = per_unit * until / 3600.0
        print(f"{name}: {sim.gas.n} particles, {per_unit:.3g} s CPU per {sim.params.output.time_unit_name}, "
              f"until {until:g}: {hours[name]:.2f} h ({60 * hours[name]:.1f} min)", flush=True)
    total = sum(hours.values())
    chains = [hours.get(relax, 0.0) + max(hours.get(r, 0.0) for r, d in runs.items() if d.get("init_from") == relax)
              for relax in ("migration_relax", "two_planets_relax") if relax in hours]
    wall = max([total / 2] + chains)
    print(f"total {total:.2f} CPU hours ({60 * total:.0f} min); on 2 cores at least max(total / 2, longest chain) = "
          f"{wall:.2f} h ({60 * wall:.0f} min)")


if __name__ == "__main__":
    main(sys.argv[1:])
