"""The substep cost of the cycle-length choice, A/B: the same run with several values, in lockstep.

    NUMBA_NUM_THREADS=1 python benchmarks/substep_cost.py [--input benchmarks/inputs/gap16k.yaml]
                                                          [--orbits 3] [--costs 0 0.05 0.1 0.15]

Each value c starts the run of --input (default: the `figures` gap run on the default scheme,
16,000 particles, individual steps) from t = 0 with `Hierarchical(substep_cost=c)` (the cycle
length minimises the updates plus c N per substep, `timestep.choose_dt_max`; 0 counts the
updates only). The runs share one process and advance in lockstep (the one behind in simulated
time takes its next cycle), so their CPU ratios hold on a shared machine. Prints per value: CPU
s per orbit of the planet (process time of its cycles), cycles, evaluations and particle
updates.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sphcore.config import validate  # noqa: E402
from sphcore.simulation import Simulation  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", default=str(ROOT / "benchmarks/inputs/gap16k.yaml"))
    ap.add_argument("--orbits", type=float, default=3.0)
    ap.add_argument("--costs", type=float, nargs="+", default=[0.0, 0.05, 0.1, 0.15])
    args = ap.parse_args()
    with open(args.input) as fh:
        cfg = validate(yaml.safe_load(fh))
    if not cfg["integrator"]["individual"]:
        sys.exit("substep_cost.py: the input must have integrator.individual: true")
    sims = []
    for c in args.costs:
        sim = Simulation.from_config(cfg, log=lambda msg: None)
        sim.integrator.substep_cost = c
        sim.integrator.start(sim)   # the first cycle's length with this cost
        sims.append(sim)
    cpu = [0.0] * len(sims)
    t_end = args.orbits * sims[0].params.output.time_unit
    while min(s.t for s in sims) < t_end:
        k = int(np.argmin([s.t for s in sims]))
        t0 = time.process_time()
        sims[k].step()
        cpu[k] += time.process_time() - t0
    print("| substep cost | CPU s per orbit | ratio to the first | cycles | evaluations | particle updates |")
    print("|---|---|---|---|---|---|")
    for c, sim, used in zip(args.costs, sims, cpu):
        per_orbit = used / (sim.t / sim.params.output.time_unit)
        first = cpu[0] / (sims[0].t / sims[0].params.output.time_unit)
        print(f"| {c:g} | {per_orbit:.2f} | {per_orbit / first:.3f} | {sim.step_count} | {sim.counters.evaluations} "
              f"| {sim.counters.updates:.3g} |")


if __name__ == "__main__":
    main()
