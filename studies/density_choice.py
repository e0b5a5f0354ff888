"""Summation density versus the continuity equation on the same viscous ring (README: choices).

Docs: docs/physics.md, "Choices the paper leaves open" (summation density) and the rows "nu0 only"
of the viscous-ring table under "Checks against known solutions".
Command: python studies/density_choice.py

    python studies/density_choice.py [N]

Prints, for each density scheme, the L1 error against the Lynden-Bell & Pringle solution at
each profile time and the fitted spreading rate, or where and why the run failed.
"""
import sys
import time

from sphcore import ringtest
from sphcore.simulation import SimulationError


def main(n=10000):
    for density in ("summation", "continuity"):
        t0 = time.perf_counter()
        try:
            res = ringtest.run_ring("nu", n_particles=n, density=density)
        except SimulationError as exc:
            print(f"{density:>10}: FAILED after {time.perf_counter() - t0:.0f} s: {exc}")
            continue
        l1 = ", ".join(f"{v:.3f}" for v in res["l1"])
        print(f"{density:>10}: L1 = [{l1}] at t = {[round(t) for t in res['time_s']]} s; "
              f"nu_eff / nu0 (1D fit) = {ringtest.effective_nu_fit(res)}; "
              f"{res['steps']} steps, {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10000)
