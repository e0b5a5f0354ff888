"""Effective shear viscosity of the artificial terms on the viscous ring, against resolution.

Docs: docs/physics.md, "Checks against known solutions": the viscous-ring table's rows "bulk only",
"nothing" and "Monaghan-Gingold beta = 1"; the 4e4-particle number quoted in tests/test_ring.py.
Command: python studies/ring_effective_viscosity.py

    python studies/ring_effective_viscosity.py [N ...]     (default 10000 20000 40000)

For each N: nu_eff / nu0 with its uncertainty from the 1D fit to the profiles (sphcore.ringtest.
effective_nu_fit, sphcore.ringfit) of the bulk-only, the inviscid and the Monaghan-Gingold
(beta = 1) rings over 6e5 s, and the torque ratio through R0 (sphcore.ringtest).
Writes results/studies/ring_effective_viscosity.csv.
"""
import csv
import os
import sys
import time

import numpy as np

from sphcore import ringtest


def main(sizes):
    rows = []
    for n in sizes:
        for variant in ("bulk", "none", "mg_beta1"):
            t0 = time.perf_counter()
            res = ringtest.run_ring(variant, n_particles=n, sample_torque=True)
            key = "bulk" if variant in ("bulk", "none") else "mg_beta1"
            torque = float(np.median([t[key] for t in res["torques"]]))
            fit = ringtest.effective_nu_fit(res)
            row = {"n": n, "variant": variant, "nu_eff_spreading": fit.nu, "nu_eff_err": fit.err,
                   "torque_ratio_" + key: torque, "l1_end": res["l1"][-1],
                   "wall_s": time.perf_counter() - t0}
            print(row, flush=True)
            rows.append(row)
    os.makedirs("results/studies", exist_ok=True)
    keys = sorted({k for r in rows for k in r})
    with open("results/studies/ring_effective_viscosity.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [10000, 20000, 40000])
