"""CPU per particle-step of the method variants, alternated step by step in one process.

    NUMBA_NUM_THREADS=1 python benchmarks/scheme_cost.py [--n 36000] [--steps 20]
        [--variants paper,quiet_no_annuli,quiet]

The planet-free reference disc (1-10 AU, 0.01 Msun, nu0, H/r 0.05, 100 neighbours) under each
variant; two untimed steps, then --steps timed steps, the variants taking turns so that they see
the same machine load. Prints CPU microseconds per particle-step and the ratio to the first
variant (the numbers of docs/stability.md, "A quiet disc"), per particle (held annuli included)
and per disc particle (the N asked for). Steps per orbit differ between variants too (the held
annuli keep particles at the inner edge, where the step is shortest); this measures the cost of
one step only.
"""
import argparse
import time

from _util import merge

VARIANTS = {
    "paper": {"scheme": "paper"},
    "quiet": {"scheme": "quiet"},                                   # the default: with held annuli
    "quiet_no_annuli": {"scheme": "quiet", "disc": {"buffer": 0.0}},
    "quiet_c4": {"scheme": "quiet", "sph": {"kernel": "wendland_c4", "n_neighbours": 149}},
    "quiet_iad0": {"scheme": "quiet", "sph": {"gradient": "iad0"}},
}


def config(n, change):
    from sphcore.config import validate
    cfg = {"name": "scheme_cost", "disc": {"n_particles": n, "r_in": 1.0, "r_out": 10.0, "mass": 0.01},
           "sph": {"n_neighbours": 100}, "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9}}
    return validate(merge(cfg, change))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=36000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--variants", default="paper,quiet_no_annuli,quiet")
    a = ap.parse_args()
    from sphcore.simulation import Simulation
    names = a.variants.split(",")
    sims = {}
    for name in names:
        sims[name] = Simulation.from_config(config(a.n, VARIANTS[name]), log=lambda m: None)
        for _ in range(2):
            sims[name].step()
    cpu = dict.fromkeys(names, 0.0)
    updates = dict.fromkeys(names, 0)
    disc_updates = dict.fromkeys(names, 0)
    for _ in range(a.steps):
        for name, sim in sims.items():
            n = sim.gas.n
            n_disc = n if sim.gas.buffer is None else int((sim.gas.buffer == 0).sum())
            c0 = time.process_time()
            sim.step()
            cpu[name] += time.process_time() - c0
            updates[name] += n
            disc_updates[name] += n_disc
    first = names[0]
    for name in names:
        per = 1e6 * cpu[name] / updates[name]
        ref = 1e6 * cpu[first] / updates[first]
        per_disc = 1e6 * cpu[name] / disc_updates[name]
        ref_disc = 1e6 * cpu[first] / disc_updates[first]
        print(f"{name}: {per:.2f} us per particle-step (N = {sims[name].gas.n}), ratio to {first} {per / ref:.2f}; "
              f"{per_disc:.2f} us per disc particle-step, ratio {per_disc / ref_disc:.2f}")


if __name__ == "__main__":
    main()
