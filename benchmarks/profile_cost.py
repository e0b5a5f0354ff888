"""Projected cost of a workflow profile: each run's CPU time over a short stretch, scaled to its end.

    NUMBA_NUM_THREADS=1 python benchmarks/profile_cost.py figures [RUN SPAN ...]

Default runs and spans (in each run's output time unit): every gap run of the sweeps over 1
orbit, the relaxations over 1 orbit, the released planets over 24 yr, the rings over 3e4 s. A
run's parameters are the workflow's own (workflow/scripts/study.py composes them for both),
without the maps. It starts from the initial state, not from the relaxed one, and a disc's
cost changes as its gap opens, so this is an estimate of the order of the run time, not a measurement of it. Prints CPU per time unit,
the projected CPU hours of each run and in total, and the two-core wall time of the longest
chain (relaxation + release) beside half the total.
"""
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import study  # noqa: E402


def main(argv):
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    profile = argv[0] if argv else "figures"
    config = {**yaml.safe_load((ROOT / "params" / "study.yaml").read_text()), "profile": profile}
    runs = study.Study(config, ROOT).compose(validate)

    if len(argv) > 1:
        todo = [(n, float(s)) for n, s in zip(argv[1::2], argv[2::2])]
    else:
        span = {"gap": 1.0, "migration_relax": 1.0, "two_planets_relax": 1.0, "migration": 24.0, "two_planets": 24.0,
                "ring": 3.0e4}
        todo = [(n, span[d["group"]]) for n, d in runs.runs.items()]
    hours = {}
    for name, span in todo:
        cfg = dict(runs.run_config(name)["cfg"])  # a copy: the composed parameters stay as they are
        cfg["output"] = {**cfg.get("output", {}), "map_times": [], "progress_every": 1e9, "checkpoint_every": 1e9}
        sim = Simulation.from_config(validate(cfg), log=lambda msg: None)
        sim.step()   # compiled kernels loaded, first evaluation done
        unit = sim.params.output.time_unit
        t0, c0 = sim.t, time.process_time()
        while sim.t - t0 < span * unit:
            sim.step()
        per_unit = (time.process_time() - c0) / ((sim.t - t0) / unit)
        until = runs.until(name)
        hours[name] = per_unit * until / 3600.0
        print(f"{name}: {sim.gas.n} particles, {per_unit:.3g} s CPU per {sim.params.output.time_unit_name}, "
              f"until {until:g}: {hours[name]:.2f} h ({60 * hours[name]:.1f} min)", flush=True)
    total = sum(hours.values())
    chains = [hours.get(relax, 0.0) + max(hours.get(r, 0.0) for r, d in runs.runs.items() if d.get("init_from") == relax)
              for relax in ("migration_relax", "two_planets_relax") if relax in hours]
    wall = max([total / 2] + chains)
    print(f"total {total:.2f} CPU hours ({60 * total:.0f} min); on 2 cores at least max(total / 2, longest chain) = "
          f"{wall:.2f} h ({60 * wall:.0f} min)")


if __name__ == "__main__":
    main(sys.argv[1:])
