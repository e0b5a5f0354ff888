"""Run time against error: the viscous ring, and the cost per simulated orbit of the disc.

    python benchmarks/run_time_vs_error.py [--ring-n 2000 5000 10000 20000 50000] [--safeties 1.0 0.5]
                                           [--integrators global individual]
                                           [--disc-n 10000 30000 100000 300000] [--threads 1]

1. Viscous ring (sphcore.ringtest, variant "nu": physical shear viscosity only, Lynden-Bell &
   Pringle solution; the same configuration as the ring tests, 50 neighbours) run to
   t = 6e5 s for each N and each timestep factor: L1 error of the SPH profile against the
   analytic one at t = 3e5 s and 6e5 s, versus wall time. The timestep factor is
   `integrator.safety`, which scales all three limits: in the ring the Courant limit is not
   the binding one (halving `integrator.courant` leaves dt unchanged), so varying it alone
   would measure nothing. Each N and factor with global timesteps and with individual
   power-of-two timesteps (`integrator.individual`); particle updates are counted.
2. Reference disc: time per step (a few steps after warm-up) times steps per orbit (from the
   timestep at that resolution) = wall time per simulated orbit, against N; the fitted
   exponent of cost ~ N^k (k = 1 + 1/2 if dt ~ h ~ N^-1/2 and the step is O(N)).

Writes results/benchmarks/ring_error.csv, disc_cost.csv, run_time_vs_error.png, cost_vs_n.png.
Threads: 1 by default (on a shared, loaded 2-core machine numba's parallel regions are slowed
by oversubscription far more than they gain; pass --threads 2 on an idle machine).
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def worker_ring(n, safety, individual=False):
    import numpy as np
    from sphcore import ringtest, units
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    cfg = ringtest.ring_config("nu", n_particles=n)
    cfg["integrator"]["safety"] = safety
    cfg["integrator"]["individual"] = bool(individual)
    cfg = validate(cfg)
    sim = Simulation.from_config(cfg, log=lambda m: None)
    sim.step()                         # compile / warm (excluded: both cached in production)
    w0, c0 = time.perf_counter(), time.process_time()
    t_end = 6e5 * sim.params.output.time_unit
    while sim.t < t_end:
        sim.step()
        sim.recorder.due(sim)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    edges = sim.params.output.r_edges
    rc = 0.5 * (edges[1:] + edges[:-1])
    out = {"n": n, "safety": safety, "integrator": "individual" if individual else "global",
           "steps": sim.step_count, "updates": sim.counters.updates, "wall_s": wall, "cpu_s": cpu,
           "load": _util.load_average(), "mean_neighbours": float(np.mean(sim.derivs.n_nb))}
    for t, sig in zip(sim.recorder.profiles["time"], sim.recorder.profiles["sigma_sph"]):
        ts = units.code_to_seconds(t)
        if ts < 1.0:
            continue
        tau = ringtest.analytic_tau(cfg, t)       # at the actual output time (just past the nominal one)
        label = f"t{round(ts / 1e5) * 100000:d}s"
        out[f"l1_{label}"] = ringtest.l1_error(cfg, rc, sig, tau)
        out[f"tau_{label}"] = tau
        out[f"time_s_{label}"] = ts
    return out


def worker_disc(n, steps):
    import yaml
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    cfg = yaml.safe_load(open(_util.ROOT / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = n
    sim = Simulation.from_config(validate(cfg), log=lambda m: None)
    sim.step()
    sim.step()
    w0, c0 = time.perf_counter(), time.process_time()
    t0 = sim.t
    for _ in range(steps):
        sim.step()
    wall, cpu = (time.perf_counter() - w0) / steps, (time.process_time() - c0) / steps
    steps_per_orbit = sim.params.output.time_unit / ((sim.t - t0) / steps)
    return {"n": n, "wall_s_per_step": wall, "cpu_s_per_step": cpu, "steps_per_orbit": steps_per_orbit,
            "wall_s_per_orbit": wall * steps_per_orbit, "cpu_s_per_orbit": cpu * steps_per_orbit,
            "load": _util.load_average()}


def main():
    import numpy as np
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", choices=["ring", "disc"])
    ap.add_argument("--n", type=int)
    ap.add_argument("--safety", type=float, default=1.0)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--ring-n", type=int, nargs="+", default=[2000, 5000, 10000, 20000, 50000])
    ap.add_argument("--safeties", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--integrators", nargs="+", choices=["global", "individual"], default=["global", "individual"])
    ap.add_argument("--individual", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--disc-n", type=int, nargs="+", default=[10000, 30000, 100000, 300000])
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    if a.worker == "ring":
        _util.emit(worker_ring(a.n, a.safety, a.individual))
        return
    if a.worker == "disc":
        _util.emit(worker_disc(a.n, a.steps))
        return

    disc = []
    for n in a.disc_n:
        r = _run("disc", ["--n", str(n), "--steps", str(a.steps)], a.threads)
        r["threads"] = a.threads
        disc.append(r)
        print(f"disc N {n}: {r['wall_s_per_step'] * 1e3:.1f} ms/step, {r['steps_per_orbit']:.0f} steps/orbit, "
              f"{r['wall_s_per_orbit']:.1f} s/orbit (load {r['load']:.2f})", flush=True)
    ns = np.array([r["n"] for r in disc], dtype=float)
    k_wall = float(np.polyfit(np.log(ns), np.log([r["wall_s_per_orbit"] for r in disc]), 1)[0])
    k_cpu = float(np.polyfit(np.log(ns), np.log([r["cpu_s_per_orbit"] for r in disc]), 1)[0])
    k_steps = float(np.polyfit(np.log(ns), np.log([r["steps_per_orbit"] for r in disc]), 1)[0])
    for r in disc:
        r.update(fit_exponent_wall=k_wall, fit_exponent_cpu=k_cpu, fit_exponent_steps_per_orbit=k_steps)
    _util.write_csv("disc_cost.csv", disc)
    print(f"cost per orbit ~ N^{k_wall:.2f} (wall), N^{k_cpu:.2f} (CPU); steps per orbit ~ N^{k_steps:.2f}")

    ring = []
    for integ in a.integrators:
        for safety in a.safeties:
            for n in a.ring_n:
                extra = ["--individual"] if integ == "individual" else []
                r = _run("ring", ["--n", str(n), "--safety", str(safety)] + extra, a.threads)
                r["threads"] = a.threads
                ring.append(r)
                _util.write_csv("ring_error.csv", ring)      # progressively: a long series keeps what ran
                print(f"ring N {n} safety {safety} {integ}: {r['steps']} steps, {r['updates']:.3g} updates, "
                      f"{r['wall_s']:.1f} s, L1(6e5 s) = {r.get('l1_t600000s', float('nan')):.4f} "
                      f"(load {r['load']:.2f})", flush=True)
    # measured convergence order of the L1 error in the particle spacing (~ N^-1/2)
    for integ in a.integrators:
        for safety in a.safeties:
            sel = [r for r in ring if r["safety"] == safety and r["integrator"] == integ]
            p = float(np.polyfit(0.5 * np.log([r["n"] for r in sel]), -np.log([r["l1_t600000s"] for r in sel]), 1)[0])
            for r in sel:
                r["convergence_order_in_spacing"] = p
            print(f"{integ}, safety {safety}: L1 ~ dx^{p:.2f}")
    # updates and CPU of individual against global steps at the same N and factor
    for r in ring:
        ref = [g for g in ring if g["integrator"] == "global" and g["n"] == r["n"] and g["safety"] == r["safety"]]
        if ref:
            r["updates_global_over_this"] = ref[0]["updates"] / r["updates"]
            r["cpu_global_over_this"] = ref[0]["cpu_s"] / r["cpu_s"]
    _util.write_csv("ring_error.csv", ring)
    _util.print_table(ring, ["n", "integrator", "safety", "steps", "updates", "updates_global_over_this", "wall_s",
                             "cpu_s", "cpu_global_over_this", "l1_t300000s", "l1_t600000s",
                             "convergence_order_in_spacing", "load"])
    _util.print_table(disc, ["n", "steps_per_orbit", "wall_s_per_step", "wall_s_per_orbit", "cpu_s_per_orbit", "load"])
    _plots(ring, disc, a.safeties, a.integrators, k_wall)


def _run(kind, args, threads):
    """One worker process (`--worker kind args`) with `threads` numba threads."""
    return _util.run_worker("run_time_vs_error.py", [kind] + args, threads)


def _plots(ring, disc, safeties, integrators, k_wall):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(6, 4))
    for integ, ls in zip(integrators, ("-", "--")):
        for safety, mk in zip(safeties, "os^v"):
            sel = [r for r in ring if r["safety"] == safety and r["integrator"] == integ]
            ax.plot([r["wall_s"] for r in sel], [r["l1_t600000s"] for r in sel], marker=mk, ls=ls,
                    label=f"{integ} dt, safety {safety}")
            for r in sel:
                ax.annotate(f"{r['n']}", (r["wall_s"], r["l1_t600000s"]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time to t = 6e5 s [s]")
    ax.set_ylabel("L1 error vs Lynden-Bell & Pringle")
    ax.set_title("viscous ring (shear viscosity only), labels: N")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(_util.OUT / "run_time_vs_error.png", dpi=120)
    fig, ax = plt.subplots(figsize=(6, 4))
    ns = np.array([r["n"] for r in disc], dtype=float)
    cost = np.array([r["wall_s_per_orbit"] for r in disc])
    ax.loglog(ns, cost, "o-", label="measured (wall)")
    ax.loglog(ns, cost[0] * (ns / ns[0]) ** k_wall, "k--", lw=0.8, label=f"fit N^{k_wall:.2f}")
    ax.set_xlabel("N")
    ax.set_ylabel("wall time per simulated orbit [s]")
    ax.set_title("reference disc, global timesteps")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(_util.OUT / "cost_vs_n.png", dpi=120)
    print("wrote results/benchmarks/run_time_vs_error.png, cost_vs_n.png")


if __name__ == "__main__":
    main()
