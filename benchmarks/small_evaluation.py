"""The fixed cost of an individual-step evaluation: one that updates only a few particles.

    NUMBA_NUM_THREADS=1 python benchmarks/small_evaluation.py [--input benchmarks/inputs/gap16k.yaml]
                                                              [--active 5] [--repeat 300] [--profile 25]

The run of --input (default: the `figures` gap run on the default scheme, 16,000 particles and
the held annuli) is started and advanced three cycles; then the same partial evaluation
(`Simulation.evaluate` with the --active innermost disc particles active, as on the fastest rung
at the disc's inner edge) is repeated --repeat times. Prints its CPU per call, the CPU per
particle of a full evaluation of the same state (so the ratio is the fixed cost in particle
updates, the unit of `integrator.timestep.SUBSTEP_COST`), and a profile of the partial
evaluation (the --profile functions with the most own time). The full evaluations come last
(their Hilbert sort reorders the particles that the active mask indexes).
"""
import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sphcore.config import validate  # noqa: E402
from sphcore.simulation import Simulation  # noqa: E402


def cpu_per_call(f, repeat):
    t0 = time.process_time()
    for _ in range(repeat):
        f()
    return (time.process_time() - t0) / repeat


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", default=str(ROOT / "benchmarks/inputs/gap16k.yaml"))
    ap.add_argument("--active", type=int, default=5, help="active particles of the partial evaluation")
    ap.add_argument("--repeat", type=int, default=300)
    ap.add_argument("--profile", type=int, default=25, help="functions listed from the profile (0: none)")
    args = ap.parse_args()
    with open(args.input) as fh:
        sim = Simulation.from_config(validate(yaml.safe_load(fh)), log=lambda msg: None)
    for _ in range(3):
        sim.step()
    gas = sim.gas
    r = np.hypot(gas.x - sim.bodies.x[0], gas.y - sim.bodies.y[0])
    own = np.ones(gas.n, dtype=bool) if gas.buffer is None else gas.buffer == 0
    order = np.argsort(np.where(own, r, np.inf))
    active = np.zeros(gas.n, dtype=bool)
    active[order[:args.active]] = True
    vx, vy, sigma = gas.vx.copy(), gas.vy.copy(), gas.sigma.copy()

    def partial():
        sim.evaluate(vx, vy, sigma, active)

    def full():
        sim.evaluate(vx, vy, sigma, np.ones(gas.n, dtype=bool))

    partial()   # compiled and warm
    t_partial = cpu_per_call(partial, args.repeat)
    prof = None
    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(args.repeat):
            partial()
        prof.disable()
    full()
    t_full = cpu_per_call(full, max(3, args.repeat // 30))
    per_particle = t_full / gas.n
    print(f"{gas.n} particles ({0 if gas.buffer is None else int(np.count_nonzero(gas.buffer))} held); "
          f"partial evaluation of {args.active}: {1e3 * t_partial:.3f} ms CPU; full evaluation {1e3 * t_full:.2f} ms "
          f"= {1e6 * per_particle:.2f} us per particle; the partial one costs {t_partial / per_particle:.0f} particle "
          f"updates = {t_partial / t_full:.3f} N")
    if prof is not None:
        pstats.Stats(prof).sort_stats("tottime").print_stats(args.profile)


if __name__ == "__main__":
    main()
