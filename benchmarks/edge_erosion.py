"""Disc erosion through open boundaries at the disc edges, with pressure alone.

    python benchmarks/edge_erosion.py [N ...]        (default 4000 16000; one thread each)

A planet-free disc, 3.5-7.5 AU, Sigma ~ r^-3/4, 0.005 Msun, H/r = 0.05, 50 neighbours, no shear
viscosity, no bulk viscosity, no XSPH: only pressure and the star's gravity. Prints the fraction
of particles left after each of 6 orbits (of 5.2 AU) and the mass lost through each boundary, to
show whether the drain of the workflow's discs depends on the viscosity terms or on resolution.
"""
import sys

from sphcore.config import validate
from sphcore.simulation import Simulation

ORBITS = 6


def erosion(n, **viscosity):
    cfg = validate({
        "name": "edge_erosion",
        "disc": {"n_particles": n, "r_in": 3.5, "r_out": 7.5, "mass": 0.005},
        "viscosity": viscosity or {"nu": 0.0, "bulk": False, "xsph": False},
        "sph": {"n_neighbours": 50},
        "output": {"t_ref_radius": 5.2, "checkpoint_every": 1e9, "progress_every": 1e9},
    })
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    left = []
    for k in range(1, ORBITS + 1):
        while sim.t < k * sim.params.output.time_unit:
            sim.step()
        left.append(sim.gas.n / n)
    mass = cfg["disc"]["mass"]
    return left, sim.ledger.lost_inner / mass, sim.ledger.lost_outer / mass


def main(sizes):
    print(f"| particles | {' | '.join(str(k) for k in range(1, ORBITS + 1))} orbits | lost inner / outer |")
    print("| --- |" + " --- |" * (ORBITS + 1))
    for n in sizes:
        left, lost_in, lost_out = erosion(n)
        print(f"| {n} | {' | '.join(f'{v:.2f}' for v in left)} | {lost_in:.2f} / {lost_out:.2f} |", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [4000, 16000])
