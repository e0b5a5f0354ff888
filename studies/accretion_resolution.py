"""How much gas the planet of the reference gap run accretes, against resolution.

Docs: docs/results.md, "Two planets (Figs. 7-9)": the accreted fraction of the disc after 10 orbits
at N = 2,000-16,000.
Command: NUMBA_NUM_THREADS=1 python studies/accretion_resolution.py

    NUMBA_NUM_THREADS=1 python studies/accretion_resolution.py [--orbits 10] [--n 2000 4000 8000 16000]

The reference gap run of the `figures` profile as the workflow composes it (workflow/scripts/
study.py: 1-10 AU, 0.01 Msun, Jupiter on a fixed orbit at 5.2 AU accreting at fixed mass inside
0.5 Roche radii, the default scheme, individual timesteps), with only the particle number
changed. For each N it prints the accreted mass over the disc's initial mass after --orbits
orbits, Sigma(5.2 AU)/Sigma_0 (mean particle Sigma within 0.25 AU of 5.2 AU), the smoothing
length within 0.3 AU of 5.2 AU at t = 0 over the accretion radius, and the CPU time. If the accreted fraction
falls as h/r_acc falls, the accretion at the workflow's resolutions is set by the resolution.
"""
import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import study  # noqa: E402

RUN = "gap_nu1_h0.05"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbits", type=float, default=10.0)
    ap.add_argument("--n", type=int, nargs="+", default=[2000, 4000, 8000, 16000])
    args = ap.parse_args()
    from sphcore.config import validate
    from sphcore.physics.sinks import roche_radii
    from sphcore.simulation import Simulation

    config = {**yaml.safe_load((ROOT / "params" / "study.yaml").read_text()), "profile": "figures"}
    runs = study.Study(config, ROOT).compose(validate)
    print("| N | accreted / initial disc mass | Sigma(5.2 AU)/Sigma_0 | h(5.2 AU) / r_acc | CPU s |")
    print("| --- | --- | --- | --- | --- |")
    for n in args.n:
        cfg = study.deep_merge(runs.run_config(RUN)["cfg"], {"disc": {"n_particles": n}})
        cfg["output"] = {**cfg["output"], "map_times": [], "progress_every": 1e9, "checkpoint_every": 1e9,
                         "profile_every": args.orbits}
        sim = Simulation.from_config(validate(cfg), log=lambda msg: None)
        sim.recorder.due(sim)
        sim.step()
        sim.recorder.due(sim)
        g, b = sim.gas, sim.bodies
        r = np.hypot(g.x - b.x[0], g.y - b.y[0])
        r_acc = sim.params.planets[0].accretion_radius * float(roche_radii(sim.params, b)[1])
        h_ratio = float(np.median(g.h[np.abs(r - 5.2) < 0.3])) / r_acc
        m0 = sim.mass_initial
        c0 = time.process_time()
        unit = sim.params.output.time_unit
        while sim.t < args.orbits * unit:
            sim.step()
            sim.recorder.due(sim)
        cpu = time.process_time() - c0
        accreted = float(np.sum(sim.ledger.events["mass"])) / m0
        edges = sim.params.output.r_edges
        centres = 0.5 * (edges[1:] + edges[:-1])
        near = np.abs(centres - 5.2) <= 0.25
        prof = np.asarray(sim.recorder.profiles["sigma_sph"])
        with warnings.catch_warnings():   # an annulus the initial lattice leaves empty: nan
            warnings.simplefilter("ignore", RuntimeWarning)
            depth = float(np.nanmean(prof[-1][near]) / np.nanmean(prof[0][near]))
        print(f"| {n} | {accreted:.3f} | {depth:.3f} | {h_ratio:.2f} | {cpu:.0f} |", flush=True)


if __name__ == "__main__":
    main()
