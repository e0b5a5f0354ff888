"""The `box` comparison problem: a periodic 2D jittered lattice.

    python benchmarks/box.py [--n 40000 160000 300000] [--threads 1 2] [--repeat 3]

N particles on a sqrt(N) x sqrt(N) lattice in the unit square, each displaced uniformly by up
to 0.3 dx per axis, h = 2.82 dx (pi (2h)^2 / dx^2 = 99.9 neighbours), Sigma = 1, p = Sigma,
a smooth periodic velocity field plus noise. Periodicity by ghost copies of the particles
within 2h of an edge (their Sigma, div and stress are copied from the originals after each
pass, so every real particle sees a complete periodic neighbourhood); the timed passes run over
real + ghost particles, the rates count real particles only (the ghosts add ~25% at N = 4e4,
~6% at 3e5).

Passes (fixed h, no h update): density, velocity gradient (with divergence and continuity
rate), stress tensor, pressure + full viscous stress (+ bulk viscosity) force. Both the leaf
passes (production) and the list-based passes (neighbour list + gather over it) are timed on
the same particles in the same process, --repeat times after one untimed round (which loads
the kernels from the numba cache). Writes results/benchmarks/box.csv and box.png.
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def lattice(n, seed=1):
    import numpy as np
    from sphcore.sph.neighbours import hilbert_order
    side = int(round(np.sqrt(n)))
    dx = 1.0 / side
    rng = np.random.default_rng(seed)
    gx, gy = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    x = ((gx.ravel() + 0.5) * dx + rng.uniform(-0.3, 0.3, side * side) * dx) % 1.0
    y = ((gy.ravel() + 0.5) * dx + rng.uniform(-0.3, 0.3, side * side) * dx) % 1.0
    h = 2.82 * dx
    vx = 0.01 * np.sin(2 * np.pi * y) + 1e-3 * rng.standard_normal(x.size)
    vy = 0.01 * np.cos(2 * np.pi * x) + 1e-3 * rng.standard_normal(x.size)
    # ghosts: images of the particles within `margin` of an edge
    margin = 2.0 * h * 1.01
    src = [np.arange(x.size)]
    gxs, gys = [x], [y]
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            if sx == 0 and sy == 0:
                continue
            X, Y = x + sx, y + sy
            keep = (X > -margin) & (X < 1 + margin) & (Y > -margin) & (Y < 1 + margin)
            src.append(np.nonzero(keep)[0])
            gxs.append(X[keep])
            gys.append(Y[keep])
    src = np.concatenate(src)
    X, Y = np.concatenate(gxs), np.concatenate(gys)
    order = hilbert_order(X, Y)          # the production order (state.Gas.reorder)
    X, Y, src = X[order], Y[order], src[order]
    real = np.zeros(X.size, dtype=bool)
    first = np.full(x.size, -1)
    # the real particle is the copy inside the unit square
    inside = (X >= 0) & (X < 1) & (Y >= 0) & (Y < 1)
    real[inside] = True
    first[src[inside]] = np.nonzero(inside)[0]
    owner = first[src]          # index (in the sorted arrays) of each particle's original
    return dict(x=X, y=Y, vx=vx[src], vy=vy[src], m=np.full(X.size, dx * dx), h=np.full(X.size, h),
                real=real, owner=owner, n_real=int(x.size), dx=dx)


def worker(n, repeat):
    import numpy as np
    from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
    from sphcore.sph import leafpass, neighbours, passes, reference
    b = lattice(n)
    x, y, vx, vy, m, h, own = b["x"], b["y"], b["vx"], b["vy"], b["m"], b["h"], b["owner"]
    nu = 1e-4
    # pressure + shear stress + bulk viscosity (f = 0.5), no Monaghan-Gingold term
    visc = ViscositySwitches(shear=True, bulk=True, bulk_f=0.5, xsph=False, xsph_x=0.0, mg=False, mg_alpha=0.0,
                             mg_beta=0.0)
    res = {}
    for variant in ("leaf", "list"):
        for rep in range(repeat + 1):
            if rep < 2:   # round 0 loads the kernels from the numba cache: the timer restarts at round 1
                t = _util.Timer()
            if variant == "leaf":
                cand = t.time("tree", lambda *a: leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(*a)), x, y, h)
                sig = t.time("density", passes.leaf_density, x, y, m, h, cand.runs)[own]
                ds, div, vg, _, nnb = t.time("gradient", passes.leaf_gradient, x, y, vx, vy, m, sig, h, cand.runs,
                                             True, False)
            else:
                start, nbr = t.time("tree", neighbours.neighbour_list, x, y, h)
                sig = t.time("density", reference.density_sum, x, y, m, h, start, nbr)[own]
                _, ds, div, vg, _, nnb = t.time("gradient", reference.gradient_pass, x, y, vx, vy, m, sig, h, start, nbr,
                                                True, False)
            div = div[own]
            tau = t.time("stress", shear_tensor, vg, nu, sig)[own]
            cs = np.ones(x.size)
            if variant == "leaf":
                ax, ay, _ = t.time("force", passes.leaf_force, x, y, vx, vy, m, sig, h, sig, div, tau, cs, cand.runs,
                                   visc)
            else:
                ax, ay, _ = t.time("force", reference.force_pass, x, y, vx, vy, m, sig, h, sig, div, tau, cs, start, nbr,
                                   visc)
        real = b["real"]
        res[variant] = {"wall": {k: v / repeat for k, v in t.wall.items()},
                        "cpu": {k: v / repeat for k, v in t.cpu.items()},
                        "sigma_err": float(np.max(np.abs(sig[real] - 1.0))),
                        "mean_nnb": float(np.mean(nnb[real])), "ax": ax[real]}
    dev = float(np.max(np.abs(res["leaf"].pop("ax") - res["list"].pop("ax"))))
    return {"n_real": b["n_real"], "n_total": int(x.size), "load": _util.load_average(),
            "max_force_difference_leaf_vs_list": dev, **res}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", action="store_true")
    ap.add_argument("--n", type=int, nargs="+", default=[40000, 160000, 300000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if a.worker:
        _util.emit(worker(a.n[0], a.repeat))
        return
    rows = []
    for n in a.n:
        for t in a.threads:
            r = _util.run_worker("box.py", ["--n", str(n), "--repeat", str(a.repeat)], t)
            for variant in ("leaf", "list"):
                v = r[variant]
                row = {"n": r["n_real"], "n_with_ghosts": r["n_total"], "threads": t, "variant": variant,
                       "load": r["load"], "mean_neighbours": v["mean_nnb"], "max_sigma_error": v["sigma_err"],
                       "max_force_difference_leaf_vs_list": r["max_force_difference_leaf_vs_list"]}
                for kind in ("wall", "cpu"):
                    for k, s in v[kind].items():
                        row[f"{kind}_ms_{k}"] = 1e3 * s
                    tot = sum(v[kind].values())
                    row[f"{kind}_ms_total"] = 1e3 * tot
                    row[f"{kind}_particle_steps_per_s"] = r["n_real"] / tot
                rows.append(row)
            print(f"N {n} threads {t}: leaf {rows[-2]['wall_ms_total']:.1f} ms, list {rows[-1]['wall_ms_total']:.1f} ms "
                  f"(load {r['load']:.2f})", flush=True)
    _util.write_csv("box.csv", rows)
    _util.print_table(rows, ["n", "threads", "variant", "load", "wall_ms_tree", "wall_ms_density", "wall_ms_gradient",
                             "wall_ms_force", "wall_ms_total", "wall_particle_steps_per_s",
                             "cpu_particle_steps_per_s"])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for variant, ls in (("leaf", "-"), ("list", "--")):
        for t in a.threads:
            sel = [r for r in rows if r["variant"] == variant and r["threads"] == t]
            ax.plot([r["n"] for r in sel], [r["wall_particle_steps_per_s"] for r in sel], ls, marker="o",
                    label=f"{variant}, {t} thread{'s' if t > 1 else ''}")
    ax.set_xscale("log")
    ax.set_xlabel("N")
    ax.set_ylabel("particle-steps / s (wall)")
    ax.set_title("periodic jittered lattice, ~100 neighbours")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(_util.OUT / "box.png", dpi=120)
    print(f"wrote {(_util.OUT / 'box.png').relative_to(_util.ROOT)}")


if __name__ == "__main__":
    main()
