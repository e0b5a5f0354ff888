"""The neighbour number and the kernel, at (nearly) equal CPU: the viscous ring, the planet-free
disc and the reference gap against the grid code, under the default scheme.

Docs: docs/performance.md, "Neighbours and kernel" (table, `docs/figures/neighbours.png`).

Each setting is a kernel (m4, wendland_c4) and a neighbour number NB. At a fixed particle number
fewer neighbours mean a smaller h: fewer pairs per step but more steps (the Courant step follows
h), so the CPU of a run changes little with NB; the table gives it beside every error. The runs
(one numba thread each, so that their CPU times compare):

    python studies/grid_gap.py --n 16000 --neighbours NB --orbits 20 --threads 1 --name nbNB_KERNEL \\
        --variant '{"sph": {"kernel": "KERNEL"}}'
    python studies/quiet_disc.py --setup disc --n 16000 --orbits 10 --name free16k_nbNB_KERNEL \\
        --variant '{"disc": {"buffer": 0.0}, "sph": {"n_neighbours": NB, "kernel": "KERNEL"}}'
    NUMBA_NUM_THREADS=1 python studies/neighbours.py --ring 10000 --settings m4:30,m4:45,m4:60,wendland_c4:45

then the table (and the plot with --plot FILE):

    python studies/neighbours.py --summary --settings m4:30,m4:45,m4:60,wendland_c4:30,... [--plot FILE]

The ring is the appendix ring with the physical nu only (no bulk term, no XSPH) under the default
scheme, to 6e5 s: nu_eff / nu0 from the 1D fit to its profiles (sphcore.ringfit) and L1 against the
analytic profile at the end
(sphcore.ringtest). Its rows go to results/studies/neighbours_ring.jsonl. The planet-free disc
has no held annuli (so that the torque part of nu_eff closes); its columns are rms v_r/c_s at
10 orbits (the largest of the bands), alpha_R and nu_eff / nu0 averaged over orbits 5-10.
"""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "studies"
RING = OUT / "neighbours_ring.jsonl"


def settings(text):
    """[(kernel, NB)] of 'kernel:NB,kernel:NB'; a clear error for anything else."""
    out = []
    for item in text.split(","):
        kernel, _, nb = item.partition(":")
        if kernel not in ("m4", "wendland_c4") or not nb.isdigit():
            raise SystemExit(f"--settings: '{item}' is not KERNEL:NB with KERNEL m4 or wendland_c4")
        out.append((kernel, int(nb)))
    return out


def ring(n, which):
    """One ring per setting, appended to RING."""
    from sphcore import ringtest
    OUT.mkdir(parents=True, exist_ok=True)
    for kernel, nb in which:
        c0, w0 = time.process_time(), time.perf_counter()
        res = ringtest.run_ring("nu", n_particles=n, n_neighbours=nb, scheme="quiet", sph={"kernel": kernel})
        fit = ringtest.effective_nu_fit(res)         # the 1D fit (sphcore.ringfit) and its uncertainty
        row = {"kernel": kernel, "neighbours": nb, "n": n, "nu_eff": fit.nu, "nu_eff_err": fit.err,
               "l1_end": res["l1"][-1], "steps": res["steps"], "cpu_s": time.process_time() - c0,
               "wall_s": time.perf_counter() - w0}
        with open(RING, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        print(f"ring {kernel} {nb}: nu_eff/nu0 {row['nu_eff']:.3f}, L1 {row['l1_end']:.3f}, {row['steps']} steps, "
              f"CPU {row['cpu_s']:.0f} s", flush=True)


def latest(path, key):
    """The last row of a JSON-lines file for each key(row) (a rerun replaces an earlier one)."""
    rows = {}
    if path.exists():
        for line in open(path):
            row = json.loads(line)
            rows[key(row)] = row
    return rows


def free_disc(records, name):
    """(rms v_r/c_s at 10 orbits, alpha_R and nu_eff/nu0 over orbits 5-10, CPU s per orbit) of a
    planet-free run among the rows of results/studies/quiet_disc.jsonl (records), or None."""
    import numpy as np
    rows = [r for r in records if r["name"] == name]
    if not rows:
        return None
    at10 = [r for r in rows if abs(r["orbit"] - 10.0) < 1e-6]
    window = [r for r in rows if 5.0 <= r["orbit"] <= 10.0 and r["status"] == "ok"]
    return {"rms10": at10[-1]["rms_max"] if at10 else float("nan"),
            "alpha_R": float(np.mean([r["alpha_R"] for r in window])) if window else float("nan"),
            "nu_eff": float(np.mean([np.mean(r["nu_eff"]) for r in window])) if window else float("nan"),
            "cpu_orbit": rows[-1]["cpu"] / max(rows[-1]["orbit"], 1e-9), "mass": rows[-1]["mass"]}


def summary(which, plot):
    sys.path.insert(0, str(ROOT / "studies"))
    from grid_gap import _snap
    gaps = latest(OUT / "grid_gap.jsonl", lambda r: r["name"])
    rings = latest(RING, lambda r: (r["kernel"], r["neighbours"], r["n"]))
    free_path = OUT / "quiet_disc.jsonl"
    free_rows = [json.loads(line) for line in open(free_path)] if free_path.exists() else []
    ring_n = sorted({key[2] for key in rings})
    sizes = " / ".join(f"{n:,}" for n in ring_n)
    print("| kernel | neighbours | h/H at 5.2 AU | gap: CPU h per 20 orbits | gap: L1 at 10 / 20 | gap: f_min at 10 / 20 "
          "(grid 0.589 / 0.464) | free disc: rms v_r/c_s at 10 orbits | free disc: alpha_R (5-10) | "
          f"free disc: nu_eff/nu0 (5-10) | free disc: CPU s per orbit | ring ({sizes}): nu_eff/nu0 | ring: L1 at 6e5 s "
          "| ring: CPU s |")
    print("|" + "---|" * 13)
    table = []
    for kernel, nb in which:
        g = gaps.get(f"nb{nb}_{kernel}")
        f = free_disc(free_rows, f"free16k_nb{nb}_{kernel}")
        r = [rings.get((kernel, nb, n)) for n in ring_n]
        ring_cell = (lambda key, fmt: " / ".join(fmt.format(x[key]) if x else "-" for x in r) if r else "-")
        s10, s20 = (_snap(g, 10.0), _snap(g, 20.0)) if g else (None, None)
        cells = [kernel, str(nb), f"{g['h_over_H']:.2f}" if g else "-",
                 f"{g['cpu_s'] / 3600 * 20.0 / g['orbits']:.3f}" if g else "-",
                 f"{s10['L1']:.3f} / {s20['L1']:.3f}" if s20 else "-",
                 f"{s10['f_min']:.3f} / {s20['f_min']:.3f}" if s20 else "-",
                 f"{f['rms10']:.3f}" if f else "-", f"{f['alpha_R']:.1e}" if f else "-",
                 f"{f['nu_eff']:.2f}" if f else "-", f"{f['cpu_orbit']:.1f}" if f else "-",
                 ring_cell("nu_eff", "{:.3f}"), ring_cell("l1_end", "{:.3f}"), ring_cell("cpu_s", "{:.0f}")]
        print("| " + " | ".join(cells) + " |")
        table.append((kernel, nb, g, s20, f, r))
    if plot:
        draw(table, plot)


def draw(table, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    ring_n = sorted({r["n"] for t in table for r in t[5] if r})
    for kernel, marker in (("m4", "o"), ("wendland_c4", "s")):
        rows = [t for t in table if t[0] == kernel]
        gap = [(t[2]["cpu_s"] / 3600 * 20.0 / t[2]["orbits"], t[3]["L1"], t[1]) for t in rows if t[3]]
        if gap:
            axes[0].plot([c for c, _, _ in gap], [e for _, e, _ in gap], marker, color=f"C{0 if kernel == 'm4' else 1}",
                         label=kernel)
            for c, e, nb in gap:
                axes[0].annotate(str(nb), (c, e), textcoords="offset points", xytext=(4, 3), fontsize=8)
        free = [(t[1], t[4]["rms10"]) for t in rows if t[4]]
        axes[1].plot([nb for nb, _ in free], [v for _, v in free], marker + "-", color=f"C{0 if kernel == 'm4' else 1}",
                     label=kernel)
        for k, n in enumerate(ring_n):
            ring_rows = [(t[1], t[5][k]["nu_eff"]) for t in rows if t[5][k]]
            axes[2].plot([nb for nb, _ in ring_rows], [v for _, v in ring_rows], marker + ("-" if k else ":"),
                         color=f"C{0 if kernel == 'm4' else 1}", label=f"{kernel}, N = {n:,}")
    axes[0].set(xlabel="CPU h per 20 orbits (1 thread)", ylabel="L1 against the grid at 20 orbits",
                title="reference gap, 16,000 particles")
    axes[1].set(xlabel="neighbours", ylabel="rms v_r / c_s at 10 orbits", title="planet-free disc, 16,000 particles")
    axes[2].axhline(1.0, color="0.6", lw=0.8)
    axes[2].set(xlabel="neighbours", ylabel="nu_eff / nu0", title="viscous ring (nu only)")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--settings", default="m4:30,m4:45,m4:60,wendland_c4:30,wendland_c4:45,wendland_c4:60,wendland_c4:90",
                    help="KERNEL:NB,... (KERNEL m4 or wendland_c4)")
    ap.add_argument("--ring", type=int, metavar="N", help="run the ring with N particles for each setting")
    ap.add_argument("--summary", action="store_true", help="the table of the runs of each setting")
    ap.add_argument("--plot", default="", help="with --summary: draw the three problems into this file")
    a = ap.parse_args()
    which = settings(a.settings)
    if a.ring is None and not a.summary:
        ap.error("give --ring N or --summary")
    if a.ring is not None:
        ring(a.ring, which)
    if a.summary:
        summary(which, a.plot)


if __name__ == "__main__":
    main()
