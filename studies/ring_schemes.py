"""The viscous ring (the appendix set-up) under both schemes: does the default scheme keep the
ring's conclusions?

Docs: docs/stability.md, "A quiet disc", "The viscous ring under both schemes" (table), and
"A linearly consistent scheme: MFM" (the mfm row).
Command: python studies/ring_schemes.py 10000 20000 40000

    python studies/ring_schemes.py [N ...]     (default 10000 20000 40000)
    python studies/ring_schemes.py --schemes mfm[,quiet] [N ...]   (those schemes: nu only, and nu = 0)
    python studies/ring_schemes.py --schemes mfm-central 10000       (scheme mfm with mfm.faces: central)

For each N and scheme (paper, quiet): the ring with physical nu only, with nu + bulk + XSPH, and
with nu = 0 and no paper term (so quiet leaves only its reconstructed-jump viscosity), each to
6e5 s; nu_eff / nu0 with its uncertainty from the 1D fit to the profiles after t = 0
(sphcore.ringtest.effective_nu_fit, sphcore.ringfit) and the L1 error against the analytic nu0
profile at 0, 3e5 and 6e5 s. Writes
results/studies/ring_schemes.csv and prints a Markdown table. One process, one numba thread.
"""
import csv
import os
import sys
import time

from sphcore import ringtest

CASES = [("nu", "paper"), ("nu", "quiet"), ("nu_bulk_xsph", "paper"), ("nu_bulk_xsph", "quiet"), ("none", "quiet")]


def main(sizes, cases=CASES):
    rows = []
    print("| N | variant | scheme | nu_eff / nu0 (1D fit) | L1 at 0 / 3e5 / 6e5 s | wall [s] |\n|---|---|---|---|---|---|")
    for n in sizes:
        for variant, scheme in cases:
            t0 = time.perf_counter()
            base, _, faces = scheme.partition("-")   # mfm-central: the scheme mfm, its faces central
            res = ringtest.run_ring(variant, n_particles=n, scheme=base, mfm={"faces": faces} if faces else None)
            fit = ringtest.effective_nu_fit(res)
            row = {"n": n, "variant": variant, "scheme": scheme, "nu_eff": fit.nu, "nu_eff_err": fit.err,
                   "l1_0": res["l1"][0], "l1_mid": res["l1"][1], "l1_end": res["l1"][-1],
                   "wall_s": time.perf_counter() - t0}
            rows.append(row)
            print(f"| {n} | {variant} | {scheme} | {row['nu_eff']:.3f} ± {row['nu_eff_err']:.3f} | {row['l1_0']:.3f} / "
                  f"{row['l1_mid']:.3f} / "
                  f"{row['l1_end']:.3f} | {row['wall_s']:.0f} |", flush=True)
    os.makedirs("results/studies", exist_ok=True)
    with open("results/studies/ring_schemes.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    args = sys.argv[1:]
    cases = CASES
    if "--schemes" in args:
        k = args.index("--schemes")
        cases = [(variant, scheme) for scheme in args[k + 1].split(",") for variant in ("nu", "none")]
        del args[k:k + 2]
    main([int(a) for a in args] or [10000, 20000, 40000], cases)
