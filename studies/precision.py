"""float32 against float64 pair arithmetic (`sph.pair_precision`) on the three problems, with two
lattice seeds each: is the float32 result within the spread of the float64 seeds?

Docs: docs/performance.md, "float32 pair arithmetic: accuracy". The runs (one numba thread
each, so that their CPU times compare), for P in float64, float32 and S in 1, 2:

    python studies/grid_gap.py --n 16000 --orbits 20 --threads 1 --seed S --name prec_P_sS \\
        --variant '{"sph": {"pair_precision": "P"}}'
    python studies/quiet_disc.py --setup disc --n 16000 --orbits 10 --name prec_free_P_sS \\
        --variant '{"disc": {"buffer": 0.0, "seed": S}, "sph": {"n_neighbours": 60, "pair_precision": "P"}}'
    NUMBA_NUM_THREADS=1 python studies/precision.py --ring 10000

then the table:

    python studies/precision.py --summary

The problems are those of studies/neighbours.py: the reference gap against the grid code
(L1 and f_min at 20 orbits), the planet-free disc without held annuli (rms v_r/c_s at 10
orbits, its mean over the samples of orbits 5-10, which scatter by 0.005-0.01 about it, and
alpha_R over orbits 5-10), and the viscous ring with nu only under the default scheme
(nu_eff / nu0 from the 1D fit to its profiles, sphcore.ringfit, and L1 against the analytic profile
at 6e5 s, 60 neighbours).
Ring rows go to results/studies/precision_ring.jsonl. The summary gives, for every number,
the two seeds of each precision, the float64 seeds' spread, and the float32 mean's distance from
the float64 mean in units of that spread (<= 1: within it).
"""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "studies"
RING = OUT / "precision_ring.jsonl"
PRECISIONS = ("float64", "float32")
SEEDS = (1, 2)


def ring(n):
    """One ring per precision and seed, appended to RING."""
    from sphcore import ringtest
    OUT.mkdir(parents=True, exist_ok=True)
    for prec in PRECISIONS:
        for seed in SEEDS:
            c0 = time.process_time()
            res = ringtest.run_ring("nu", n_particles=n, n_neighbours=60, scheme="quiet",
                                    sph={"pair_precision": prec}, seed=seed)
            fit = ringtest.effective_nu_fit(res)     # the 1D fit (sphcore.ringfit) and its uncertainty
            row = {"precision": prec, "seed": seed, "n": n, "nu_eff": fit.nu, "nu_eff_err": fit.err,
                   "l1_end": res["l1"][-1], "steps": res["steps"], "cpu_s": time.process_time() - c0}
            with open(RING, "a") as fh:
                fh.write(json.dumps(row) + "\n")
            print(f"ring {prec} seed {seed}: nu_eff/nu0 {row['nu_eff']:.4f}, L1 {row['l1_end']:.4f}, "
                  f"{row['steps']} steps, CPU {row['cpu_s']:.0f} s", flush=True)


def numbers():
    """{precision: {quantity: [seed 1, seed 2]}} of the runs on record (missing: NaN)."""
    sys.path.insert(0, str(ROOT / "studies"))
    from grid_gap import _snap
    from neighbours import free_disc, latest
    gaps = latest(OUT / "grid_gap.jsonl", lambda r: r["name"])
    rings = latest(RING, lambda r: (r["precision"], r["seed"]))
    free_path = OUT / "quiet_disc.jsonl"
    free_rows = [json.loads(line) for line in open(free_path)] if free_path.exists() else []
    nan = float("nan")
    out = {}
    for prec in PRECISIONS:
        q = {}
        for seed in SEEDS:
            g = gaps.get(f"prec_{prec}_s{seed}")
            s20 = _snap(g, 20.0) if g else None
            f = free_disc(free_rows, f"prec_free_{prec}_s{seed}")
            rms = [row["rms_max"] for row in free_rows
                   if row["name"] == f"prec_free_{prec}_s{seed}" and 5.0 <= row["orbit"] <= 10.0]
            r = rings.get((prec, seed))
            for key, value in (("gap L1 at 20 orbits", s20["L1"] if s20 else nan),
                               ("gap f_min at 20 orbits", s20["f_min"] if s20 else nan),
                               ("gap CPU h", g["cpu_s"] / 3600 if g else nan),
                               ("free disc rms v_r/c_s at 10 orbits", f["rms10"] if f else nan),
                               ("free disc rms v_r/c_s, mean of orbits 5-10", sum(rms) / len(rms) if rms else nan),
                               ("free disc alpha_R (5-10)", f["alpha_R"] if f else nan),
                               ("free disc CPU s per orbit", f["cpu_orbit"] if f else nan),
                               ("ring nu_eff/nu0", r["nu_eff"] if r else nan),
                               ("ring L1 at 6e5 s", r["l1_end"] if r else nan),
                               ("ring CPU s", r["cpu_s"] if r else nan)):
                q.setdefault(key, []).append(value)
        out[prec] = q
    return out


def summary():
    import numpy as np
    nums = numbers()
    print("| quantity | float64: seed 1 / 2 | float32: seed 1 / 2 | float64 seeds' spread | "
          "float32 mean - float64 mean, in spreads |")
    print("|---|---|---|---|---|")
    for key, a in nums["float64"].items():
        b = nums["float32"][key]
        spread = abs(a[1] - a[0])
        shift = (np.mean(b) - np.mean(a)) / spread if spread > 0 else float("nan")
        fmt = "{:.3g}"
        print(f"| {key} | {' / '.join(fmt.format(v) for v in a)} | {' / '.join(fmt.format(v) for v in b)} | "
              f"{fmt.format(spread)} | {shift:+.2f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ring", type=int, help="run the rings at this particle number")
    ap.add_argument("--summary", action="store_true", help="print the table of the runs on record")
    a = ap.parse_args()
    if a.ring:
        ring(a.ring)
    if a.summary or not a.ring:
        summary()


if __name__ == "__main__":
    main()
