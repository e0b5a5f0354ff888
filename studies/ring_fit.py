"""The viscous ring's effective viscosity by the 1D fit (sphcore.ringfit): the figures ring at
both pair precisions, a resolution series, the schemes, the ring's pressure, the particles' noise,
the MFM's switches, narrower rings; the velocity-gradient estimates on the ring; the fit on
synthetic rings of known nu.

Command: NUMBA_NUM_THREADS=1 python studies/ring_fit.py run all      (every run not yet cached, one at a time)
         python studies/ring_fit.py table                            (every table, from the cache)

    python studies/ring_fit.py run NAME [NAME ...]    one run each (NAME in `list`; `all`: those not cached)
    python studies/ring_fit.py table [TABLE ...]      figures, resolution, realisations, pressure, noise, mfm,
                                                      check, narrow, mfm_narrow, gradients, synthetic
    python studies/ring_fit.py list                   the runs and the tables

A run NAME in RUNS is the `figures` profile's ring run (params/runs.yaml, params/profiles/
figures.yaml: scheme paper, nu = nu0 only, 20,000 particles over 0.3-1.8 R0, 60 neighbours,
profiles every 1e5 s to 6e5 s in 80 bins over 0.5-2 R0, H/r = 0.05, tau0 = 0.02) with the changes
of its entry; one in RT_RUNS is a sphcore.ringtest.run_ring ring (0.5-1.5 R0, 30 bins, profiles at
0, 3e5 and 6e5 s, 50 neighbours) at another tau0 and N. A run writes results/studies/ring_fit/
NAME.npz (the profiles, mass-binned and mean particle Sigma, the figures rings' particles at 0, 3e5
and 6e5 s, its parameters and wall time); `table` fits them again, so a change of the fit needs no
new run. A table's columns: nu_eff / nu0 by the 1D fit +- its stated uncertainty (curvature /
bootstrap), the fit to each profile alone (the mean nu over [0, t]), what the fit gives for the
same ring with its pressure and exactly nu0 (sphcore.ringfit.pressure_nu; nan where that ring has
no such solution or the particles' range cuts it) and nu_eff over that, the earlier measure
(sphcore.ringtest.effective_nu_from_spreading), the L1 of the mean particle Sigma against the
Lynden-Bell & Pringle profile at nu0 at the end (sphcore.ringtest.l1_error: the users' L1) and of
the mass-binned Sigma against the 1D one, h/w = h at R0 over the ring's width (tau0 / 2)^1/2 R0.
One process, one numba thread; the runs take 5-120 s each (the exact Riemann solver the longest).
"""
from __future__ import annotations

import copy
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "results", "studies", "ring_fit")
sys.path.insert(0, os.path.join(ROOT, "workflow", "scripts"))

SNAP_TIMES_S = (0.0, 3e5, 6e5)


def _merge(base, changes):
    out = copy.deepcopy(base)
    for k, v in (changes or {}).items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def figures_ring(variant="ring_nu"):
    """The parameters of the figures profile's ring run `variant` as the workflow composes them
    (params/reference.yaml, the run's set, the group's set; not yet validated, so that a scheme
    preset given on top still applies) and its end [s]."""
    from study import Study, deep_merge, load_yaml

    from sphcore.config import validate
    conf = load_yaml(os.path.join(ROOT, "params", "study.yaml"))
    conf["profile"] = "figures"
    st = Study(conf, root=ROOT).compose(validate)
    d = st.runs[variant]
    return deep_merge(deep_merge(st.reference, d["set"]), st.groups[d["group"]]["set"]), st.until(variant)


def _p(n=None, nb=None, prec=None, **more):
    out = {}
    if n is not None:
        out["ring"] = {"n_particles": n}
    sph = {}
    if nb is not None:
        sph["n_neighbours"] = nb
    if prec is not None:
        sph["pair_precision"] = prec
    if sph:
        out["sph"] = sph
    return _merge(out, more)


#: run name -> (figures ring variant, changes of its parameters)
RUNS = {
    "paper20k": ("ring_nu", _p()),
    "paper20k_f64": ("ring_nu", _p(prec="float64")),
    "paper10k": ("ring_nu", _p(n=10000)),
    "paper2k": ("ring_nu", _p(n=2000, nb=30)),
    "paper40k": ("ring_nu", _p(n=40000)),
    "paper20k_nb30": ("ring_nu", _p(nb=30)),
    "paper20k_nb100": ("ring_nu", _p(nb=100)),
    **{f"paper20k_seed{k}": ("ring_nu", _p(ring={"seed": k})) for k in (2, 3, 4, 5)},
    **{f"paper{n // 100 / 10:g}k": ("ring_nu", _p(n=n)) for n in (19000, 19500, 20500, 21000)},
    "paper20k_hr025": ("ring_nu", _p(eos={"h_over_r": 0.025})),
    "paper20k_hr0125": ("ring_nu", _p(eos={"h_over_r": 0.0125})),
    "paper20k_tau04": ("ring_nu", _p(ring={"tau0": 0.04})),
    "quiet20k": ("ring_nu", _p(scheme="quiet")),
    "quiet20k_f64": ("ring_nu", _p(scheme="quiet", prec="float64")),
    "mfm20k": ("ring_nu", _p(scheme="mfm")),
    "mfm10k": ("ring_nu", _p(scheme="mfm", n=10000)),
    "mfm40k": ("ring_nu", _p(scheme="mfm", n=40000)),
    "mfm20k_central": ("ring_nu", _p(scheme="mfm", mfm={"faces": "central"})),
    "mfm20k_exact": ("ring_nu", _p(scheme="mfm", mfm={"riemann": "exact"})),
    "mfm20k_beta2": ("ring_nu", _p(scheme="mfm", mfm={"slope_beta": 2.0})),
    "mfm20k_over0": ("ring_nu", _p(scheme="mfm", mfm={"pair_overshoot": 0.0})),
    "mfm20k_over1": ("ring_nu", _p(scheme="mfm", mfm={"pair_overshoot": 1.0})),
    "mfm20k_nb30": ("ring_nu", _p(scheme="mfm", nb=30)),
    "mfm20k_hr025": ("ring_nu", _p(scheme="mfm", eos={"h_over_r": 0.025})),
    "none20k": ("ring_nu", _p(viscosity={"nu": 0.0})),
    "none40k": ("ring_nu", _p(n=40000, viscosity={"nu": 0.0})),
    "mfm_none20k": ("ring_nu", _p(scheme="mfm", viscosity={"nu": 0.0})),
    **{f"{sch}{n // 1000}k_hr0125": ("ring_nu", _p(scheme=sch, n=n, eos={"h_over_r": 0.0125}))
       for sch in ("quiet", "mfm") for n in (20000, 40000)},
    "paper40k_hr0125": ("ring_nu", _p(n=40000, eos={"h_over_r": 0.0125})),
    "paper20k_hr0125_f64": ("ring_nu", _p(prec="float64", eos={"h_over_r": 0.0125})),
    "quiet20k_hr0125_f64": ("ring_nu", _p(scheme="quiet", prec="float64", eos={"h_over_r": 0.0125})),
    "nuxsph20k_hr0125": ("ring_nu_bulk_xsph", _p(eos={"h_over_r": 0.0125})),
    "bulk20k_hr0125": ("ring_bulk", _p(eos={"h_over_r": 0.0125})),
    "none20k_hr0125": ("ring_nu", _p(viscosity={"nu": 0.0}, eos={"h_over_r": 0.0125})),
    "mfm_none20k_hr0125": ("ring_nu", _p(scheme="mfm", viscosity={"nu": 0.0}, eos={"h_over_r": 0.0125})),
    "nuxsph20k": ("ring_nu_bulk_xsph", _p()),
    "bulk20k": ("ring_bulk", _p()),
}


def _rt(n, tau0, scheme="paper", prec=None, nb=50, **kw):
    sph = {"pair_precision": prec} if prec else {}
    return {"n_particles": n, "n_neighbours": nb, "tau0": tau0, "scheme": scheme, "sph": sph, **kw}


#: rings of sphcore.ringtest.run_ring (particles over 0.5-1.5 R0, 30 bins over 0.5-2 R0, profiles at
#: 0, 3e5, 6e5 s, nu only, 50 neighbours): name -> its arguments
RT_RUNS = {f"rt_{sch}{'_f64' if prec else ''}_n{n // 1000}k_tau{tau0:g}": _rt(n, tau0, sch, prec)
           for n in (5000, 15000) for tau0 in (0.01, 0.03)
           for sch, prec in (("paper", None), ("paper", "float64"), ("quiet", None), ("quiet", "float64"), ("mfm", None))}
RT_RUNS.update({f"rt_{sch}_n{n // 1000}k_tau{tau0:g}": _rt(n, tau0, sch) for n in (10000, 20000, 40000)
                for tau0 in (0.005,) for sch in ("paper", "quiet", "mfm")})
RT_RUNS.update({f"rt_mfm_n20k_tau0.005_{tag}": _rt(20000, 0.005, "mfm", mfm=mfm, **kw) for tag, mfm, kw in (
    ("central", {"faces": "central"}, {}), ("exact", {"riemann": "exact"}, {}), ("beta2", {"slope_beta": 2.0}, {}),
    ("over0", {"pair_overshoot": 0.0}, {}), ("over1", {"pair_overshoot": 1.0}, {}), ("nb30", None, {"nb": 30}),
    ("nb100", None, {"nb": 100}))})
RT_RUNS.update({f"rt_paper_n20k_tau0.005_nb{nb}": _rt(20000, 0.005, "paper", nb=nb) for nb in (30, 100)})
RT_RUNS.update({f"rt_{sch}_none_n20k_tau0.005": _rt(20000, 0.005, sch, variant="none") for sch in ("paper", "mfm")})
RT_RUNS.update({f"rt_{sch}_n{n // 1000}k_tau{tau0:g}": _rt(n, tau0, sch) for n in (8000, 30000)
                for tau0 in (0.04, 0.08) for sch in ("paper", "quiet", "mfm")})
RT_RUNS.update({f"rt_{sch}_n{n // 1000}k_tau{tau0:g}_hr0125": _rt(n, tau0, sch, eos={"h_over_r": 0.0125})
                for n in (10000, 20000) for tau0 in (0.005, 0.01) for sch in ("paper", "quiet", "mfm")})


def run_rt(name):
    """One ringtest.run_ring ring of RT_RUNS; writes OUT/NAME.npz as `run` does (no particles)."""
    import yaml

    from sphcore import ringtest, units
    kw = dict(RT_RUNS[name])
    variant = kw.pop("variant", "nu")
    t0 = time.perf_counter()
    res = ringtest.run_ring(variant, **kw)
    os.makedirs(OUT, exist_ok=True)
    np.savez_compressed(
        os.path.join(OUT, f"{name}.npz"), time=units.seconds_to_code(np.array(res["time_s"])), r_edges=res["r_edges"],
        sigma=res["sigma_mass"], sigma_sph=np.array(res["sigma"]), config=yaml.safe_dump(res["cfg"]),
        wall_s=time.perf_counter() - t0, steps=res["steps"], n_particles=res["cfg"]["ring"]["n_particles"])
    print(f"{name}: {res['steps']} steps, {time.perf_counter() - t0:.0f} s wall", flush=True)


def run_config(name):
    variant, changes = RUNS[name]
    from sphcore.config import validate
    base, until = figures_ring(variant)
    cfg = _merge(base, changes)
    cfg["name"] = f"ringfit_{name}"
    return validate(cfg), until


def _snapshot(sim):
    g = sim.gas
    x, y, vx, vy, m, h, sig = g.own("x", "y", "vx", "vy", "m", "h", "sigma")
    return np.stack([x - sim.bodies.x[0], y - sim.bodies.y[0], vx - sim.bodies.vx[0], vy - sim.bodies.vy[0],
                     m, h, sig]).astype(np.float64)


def run(name):
    """One run of RUNS to its end; writes OUT/NAME.npz."""
    import yaml

    from sphcore.simulation import Simulation
    cfg, until = run_config(name)
    t0 = time.perf_counter()
    sim = Simulation.from_config(cfg, log=lambda msg: None)
    unit = sim.params.output.time_unit
    snaps, snap_t = {}, list(SNAP_TIMES_S)
    sim.recorder.due(sim)
    snaps[0.0] = _snapshot(sim)
    snap_t.pop(0)
    while sim.t < until * unit * (1 - 1e-12):
        sim.step()
        sim.recorder.due(sim)
        while snap_t and sim.t >= snap_t[0] * unit * (1 - 1e-12):
            snaps[snap_t.pop(0)] = _snapshot(sim)
    wall = time.perf_counter() - t0
    prof = sim.recorder.profiles
    os.makedirs(OUT, exist_ok=True)
    np.savez_compressed(
        os.path.join(OUT, f"{name}.npz"), time=np.array(prof["time"]), r_edges=np.array(sim.params.output.r_edges),
        sigma=np.array(prof["sigma"]), sigma_sph=np.array(prof["sigma_sph"]),
        snap_time=np.array(sorted(snaps)) * unit, snaps=np.array([snaps[k] for k in sorted(snaps)]),
        config=yaml.safe_dump(cfg), wall_s=wall, steps=sim.step_count, n_particles=cfg["ring"]["n_particles"])
    print(f"{name}: {sim.step_count} steps, {wall:.0f} s wall", flush=True)


def load(name):
    """The cached run NAME as a dict (the fit's input: sphcore.ringfit.fit_run)."""
    import yaml
    with np.load(os.path.join(OUT, f"{name}.npz")) as z:
        d = {k: z[k] for k in z.files}
    d["cfg"] = yaml.safe_load(str(d.pop("config")))
    d["name"] = name
    return d


# ----------------------------------------------------------------------------- the tables
def old_measure(d):
    """The previous measure (the summary's before the 1D fit): the change of the L1-fitted
    Lynden-Bell & Pringle tau of the mean particle Sigma between the first and the last profile."""
    from sphcore import ringtest
    cfg = d["cfg"]
    rc = 0.5 * (d["r_edges"][1:] + d["r_edges"][:-1])
    taus = [ringtest.fit_tau(cfg, rc, d["sigma_sph"][i]) for i in (0, -1)]
    exact = [ringtest.analytic_tau(cfg, d["time"][i]) for i in (0, -1)]
    return (taus[1] - taus[0]) / (exact[1] - exact[0])


def row(name):
    """The numbers of one cached run (the columns of `table`)."""
    from sphcore import ringfit, ringtest
    d = load(name)
    cfg = d["cfg"]
    fit = ringfit.fit_run(d)
    rc = 0.5 * (d["r_edges"][1:] + d["r_edges"][:-1])
    r0, tau0 = cfg["ring"]["r0"], cfg["ring"]["tau0"]
    if "snaps" in d:
        x, y, _, _, _, h, _ = d["snaps"][0]
        near = np.abs(np.hypot(x, y) - r0) < 0.02 * r0
        h_w = float(np.median(h[near]) / (r0 * np.sqrt(tau0 / 2.0)))
    else:
        h_w = float("nan")
    nu_p = _pressure_nu(cfg, d["time"], d["r_edges"]) if cfg["viscosity"]["nu"] > 0.0 else float("nan")
    return {"run": name, "scheme": cfg["scheme"], "n": cfg["ring"]["n_particles"], "nb": cfg["sph"]["n_neighbours"],
            "h_over_r": cfg["eos"]["h_over_r"], "tau0": tau0, "nu_pressure": nu_p,
            "prec": "f32" if cfg["sph"]["pair_precision"] == "float32" and cfg["scheme"] != "mfm" else "f64",
            "h_over_width": h_w,
            "nu": fit.nu, "err": fit.err, "err_curv": fit.err_curv, "err_boot": fit.err_boot,
            "nu_per_time": fit.nu_per_time, "old": old_measure(d),
            "l1_sph_end": ringtest.l1_error(cfg, rc, d["sigma_sph"][-1], ringtest.analytic_tau(cfg, d["time"][-1])),
            "l1_mass_end": float(fit.l1_nu0[-1]), "l1_mass_fit_end": float(fit.l1_fit[-1]),
            "steps": int(d["steps"]), "wall_s": float(d["wall_s"])}


_PRESSURE = {}


def _pressure_nu(cfg, times, edges):
    """sphcore.ringfit.pressure_nu, once per ring (H/r, tau0, profile times and bins)."""
    from sphcore import ringfit
    key = (cfg["eos"]["h_over_r"], cfg["ring"]["tau0"], cfg["ring"]["x_min"], cfg["ring"]["x_max"],
           tuple(np.round(times / times[-1], 3)), float(times[-1]), tuple(edges))
    if key not in _PRESSURE:
        _PRESSURE[key] = ringfit.pressure_nu(cfg, times, edges)
    return _PRESSURE[key]


def markdown(rows):
    head = ("run", "scheme", "N", "nb", "pairs", "H/r", "tau0", "h/w", "nu_eff/nu0 (1D fit)", "curv / boot",
            "mean nu over [0, t] per profile", "nu0 ring with pressure", "nu_eff / that", "old measure",
            "L1 sph/LBP end", "L1 mass/1D end")
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["run"], r["scheme"], str(r["n"]), str(r["nb"]), r["prec"], f"{r['h_over_r']:g}", f"{r['tau0']:g}",
                 f"{r['h_over_width']:.2f}", f"{r['nu']:.3f} ± {r['err']:.3f}", f"{r['err_curv']:.3f} / {r['err_boot']:.3f}",
                 " ".join(f"{v:.2f}" for v in r["nu_per_time"]), f"{r['nu_pressure']:.3f}",
                 f"{r['nu'] / r['nu_pressure']:.3f}", f"{r['old']:.3f}", f"{r['l1_sph_end']:.3f}",
                 f"{r['l1_mass_end']:.3f}"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def synthetic(cases=((20000, 0.0), (20000, 0.3), (3000, 0.0), (3000, 0.3)), n_draws=30, seed=5):
    """The fit on synthetic rings of known nu (sphcore.ringfit.synthetic_profiles: the lattice moved
    with the 1D flow, each particle displaced by jitter x (t / t_end) x the lattice spacing), nu drawn
    in 0.85-1.15 and N within 10 % of the case's: rows of the mean and rms of nu_fit - nu and the rms
    of (nu_fit - nu) / err_curv, / err_boot, / err, on the figures ring's bins and times."""
    from sphcore import ringfit
    cfg, _ = run_config("paper20k")
    times = units_code(np.linspace(0.0, 6e5, 7))
    edges = np.linspace(0.5, 2.0, 81) * cfg["ring"]["r0"]
    ref = ringfit.Reference(cfg, edges)
    rng = np.random.default_rng(seed)
    rows = []
    for n0, jitter in cases:
        out = []
        for k in range(n_draws):
            nu, n = rng.uniform(0.85, 1.15), int(n0 * rng.uniform(0.9, 1.1))
            prof = ringfit.synthetic_profiles(cfg, times, edges, nu=nu, n_particles=n, jitter=jitter, seed=k)
            f = ringfit.fit_profiles(cfg, times, edges, prof, n_particles=n, reference=ref, bootstrap=300)
            out.append((f.nu - nu, f.err_curv, f.err_boot, f.err))
        o = np.array(out)
        rows.append({"n": n0, "jitter": jitter, "mean": o[:, 0].mean(), "rms": np.sqrt(np.mean(o[:, 0] ** 2)),
                     "err_curv": o[:, 1].mean(), "err_boot": o[:, 2].mean(),
                     "pull_curv": np.sqrt(np.mean((o[:, 0] / o[:, 1]) ** 2)),
                     "pull_boot": np.sqrt(np.mean((o[:, 0] / o[:, 2]) ** 2)),
                     "pull": np.sqrt(np.mean((o[:, 0] / o[:, 3]) ** 2))})
    return rows


def units_code(t_s):
    from sphcore import units
    return units.seconds_to_code(np.asarray(t_s, dtype=np.float64))


#: table name -> (what it shows, its runs)
TABLES = {
    "figures": ("the figures profile's rings (ring_nu at both pair precisions, each scheme; ring_nu_bulk_xsph, "
                "ring_bulk)", ["paper20k", "paper20k_f64", "quiet20k", "quiet20k_f64", "mfm20k", "nuxsph20k",
                               "bulk20k"]),
    "resolution": ("particle and neighbour number", ["paper10k", "paper20k", "paper40k", "paper20k_nb30",
                                                     "paper20k_nb100", "mfm10k", "mfm20k", "mfm40k", "mfm20k_nb30"]),
    "realisations": ("the same ring on other lattices (seeds: other ring phases; N within 5 %: other ring radii)",
                     ["paper20k", "paper20k_seed2", "paper20k_seed3", "paper20k_seed4", "paper20k_seed5", "paper19k",
                      "paper19.5k", "paper20.5k", "paper21k"]),
    "pressure": ("the ring's pressure: H/r and tau0", ["paper20k_hr0125", "paper20k_hr0125_f64", "paper20k_hr025",
                                                       "paper20k",
                                                       "paper20k_tau04", "paper40k_hr0125", "paper40k",
                                                       "quiet20k_hr0125", "quiet20k_hr0125_f64", "quiet40k_hr0125",
                                                       "mfm20k_hr0125", "mfm20k_hr025", "mfm40k_hr0125",
                                                       "nuxsph20k_hr0125", "bulk20k_hr0125"]),
    "noise": ("no viscosity: what the particles' noise (and bulk viscosity) spread", [
        "none20k", "none40k", "mfm_none20k", "none20k_hr0125", "mfm_none20k_hr0125", "bulk20k"]),
    "mfm": ("the MFM's switches on the figures ring", ["paper20k", "mfm20k", "mfm20k_central", "mfm20k_exact",
                                                       "mfm20k_beta2", "mfm20k_over0", "mfm20k_over1", "mfm20k_nb30",
                                                       "mfm10k", "mfm40k"]),
    "check": ("sphcore.ringtest.run_ring rings (0.5-1.5 R0, 30 bins, 50 neighbours) at other tau0 and N", [
        k for k in RT_RUNS if k.count("_") == 3 and "tau0.005" not in k]),
    "narrow": ("the narrow ring (tau0 = 0.005: as wide as its scale height) and at H/r = 0.0125", [
        f"rt_{sch}_n{n}k_tau0.005" for n in (10, 20, 40) for sch in ("paper", "quiet", "mfm")]
        + [k for k in RT_RUNS if k.endswith("_hr0125")]),
    "mfm_narrow": ("the MFM's switches on the narrow ring", ["rt_paper_n20k_tau0.005", "rt_paper_n20k_tau0.005_nb30",
                                                             "rt_paper_n20k_tau0.005_nb100", "rt_paper_none_n20k_tau0.005",
                                                             "rt_mfm_none_n20k_tau0.005", "rt_mfm_n20k_tau0.005"]
                   + [k for k in RT_RUNS if k.startswith("rt_mfm_n20k_tau0.005_") and "hr" not in k]),
}


def table(name):
    if name == "gradients":
        for run, snap in (("paper20k", 0), ("paper10k", 0), ("paper40k", 0)):
            print(f"\n{run}, t = {SNAP_TIMES_S[snap]:g} s: shear rate r dOmega/dr of each gradient / the exact one "
                  "(mass-weighted mean per bin; rms of the particles' ratio - 1)\n")
            print("| R/R0 | particles | h/w | SPH kernel gradient | corrected (viscosity.rav) | MFM matrix |\n"
                  "|---|---|---|---|---|---|")
            for r in gradients(run, snap):
                print(f"| {r['x']:.3f} | {r['n']} | {r['h_over_width']:.2f} | {r['sph']:.3f} ({r['sph_rms']:.3f}) | "
                      f"{r['corrected']:.4f} ({r['corrected_rms']:.3f}) | {r['mfm']:.4f} ({r['mfm_rms']:.3f}) |")
        return
    if name == "synthetic":
        print("\nsynthetic: the fit on rings of known nu (the lattice moved with the 1D flow, 30 draws each)\n")
        print("| N | jitter [spacing] | mean nu_fit - nu | rms | err_curv | err_boot | rms pull curv / boot / stated |\n"
              "|---|---|---|---|---|---|---|")
        for r in synthetic():
            print(f"| {r['n']} | {r['jitter']:g} | {r['mean']:+.4f} | {r['rms']:.4f} | {r['err_curv']:.4f} | "
                  f"{r['err_boot']:.4f} | {r['pull_curv']:.2f} / {r['pull_boot']:.2f} / {r['pull']:.2f} |")
        return
    what, runs = TABLES[name]
    have = [r for r in runs if os.path.exists(os.path.join(OUT, f"{r}.npz"))]
    print(f"\n{name}: {what}" + (f" (not run yet: {', '.join(sorted(set(runs) - set(have)))})" if len(have) < len(runs)
                                 else "") + "\n")
    print(markdown([row(r) for r in have]))


def gradients(name, snap=0, bins=np.arange(0.55, 1.46, 0.05)):
    """The shear rate S = e_r . (G + G^T) . e_phi = r dOmega/dr of three velocity-gradient
    estimates G on the run's particles at snapshot `snap` (0: t = 0) against the exact one of the
    initial rotation (`analytic.equilibrium_v_phi` with the ring's pressure, as
    `initial.ring_particles` sets it; at a later snapshot: a cubic fit of the mean particle Omega(r)):
    the SPH kernel gradient (sum_j V_j (v_j - v_i) grad_i W_ij, the paper's eq. 18), the linearly
    exact corrected gradient (that times C_i^-1, viscosity.rav's `corrected_gradient`) and the MFM's
    least-squares matrix gradient (unlimited, `mfm_gradient`). Returns rows per radial bin [R0]:
    the mass-weighted mean of S_estimate / S_exact and its rms."""
    from sphcore import analytic
    from sphcore.sph.neighbours import neighbour_list
    d = load(name)
    cfg = d["cfg"]
    r0, tau0 = cfg["ring"]["r0"], cfg["ring"]["tau0"]
    x, y, vx, vy, m, h, sig = d["snaps"][snap]
    r = np.hypot(x, y)
    start, nbr = neighbour_list(x, y, h)
    i = np.repeat(np.arange(x.size), np.diff(start))
    j = nbr[: start[-1]]
    dx, dy = x[j] - x[i], y[j] - y[i]
    rij = np.hypot(dx, dy)
    hij = 0.5 * (h[i] + h[j])
    fac = _dw_vec(rij, hij)
    gwx, gwy = -fac * dx, -fac * dy          # grad_i W_ij = dW/dr (r_i - r_j) / r
    vol = m[j] / sig[j]
    dvx, dvy = vx[j] - vx[i], vy[j] - vy[i]

    def tensor(a, b, wgt):
        return np.stack([np.bincount(i, wgt * a[k] * b[l], x.size) for k in range(2) for l in range(2)],
                        axis=1).reshape(-1, 2, 2)

    sph = tensor((dvx, dvy), (gwx, gwy), vol)
    cmat = tensor((dx, dy), (gwx, gwy), vol)
    corr = sph @ np.linalg.inv(cmat)
    w = _w_vec(rij, hij)
    bmat = tensor((dx, dy), (dx, dy), w)
    mfm = tensor((dvx, dvy), (dx, dy), w) @ np.linalg.inv(bmat)
    er = np.stack([x / r, y / r], axis=1)
    ep = np.stack([-y / r, x / r], axis=1)

    def shear(g, s):
        gs = g[s] + np.transpose(g[s], (0, 2, 1))
        return np.einsum("na,nab,nb->n", er[s], gs, ep[s])

    if snap == 0:
        rr = np.linspace(0.2 * r0, 2.0 * r0, 4001)
        vphi = analytic.equilibrium_v_phi(rr, cfg["star_mass"], cfg["eos"]["h_over_r"],
                                          analytic.viscous_ring_dlog_sigma(rr / r0, tau0), True)
        om = vphi / rr
        exact = np.interp(r, rr, rr * np.gradient(om, rr))
    else:
        om = (x * vy - y * vx) / r ** 2
        sel = (r > 0.5 * r0) & (r < 1.5 * r0)
        p = np.polyfit(r[sel] / r0, om[sel], 5)
        exact = r / r0 * np.polyval(np.polyder(p), r / r0)
    rows = []
    xr = r / r0
    for lo, hi in zip(bins[:-1], bins[1:]):
        s = (xr >= lo) & (xr < hi)
        if s.sum() < 10:
            continue
        row = {"x": 0.5 * (lo + hi), "n": int(s.sum()), "h_over_width": float(np.median(h[s]) / (r0 * np.sqrt(tau0 / 2)))}
        for key, g in (("sph", sph), ("corrected", corr), ("mfm", mfm)):
            ratio = shear(g, s) / exact[s]
            row[key] = float(np.sum(m[s] * ratio) / np.sum(m[s]))
            row[key + "_rms"] = float(np.sqrt(np.mean((ratio - 1.0) ** 2)))
        rows.append(row)
    return rows


def _w_vec(r, h):
    from sphcore.sph.kernels import SIGMA_2D
    q = r / h
    a, b = np.maximum(2.0 - q, 0.0), np.maximum(1.0 - q, 0.0)
    return SIGMA_2D / (h * h) * (0.25 * a ** 3 - b ** 3)


def _dw_vec(r, h):
    """dW/dr / r of the M4 kernel (`kernels.dw_m4`), vectorised; 0 at r = 0."""
    from sphcore.sph.kernels import SIGMA_2D
    q = r / h
    a, b = np.maximum(2.0 - q, 0.0), np.maximum(1.0 - q, 0.0)
    dw = SIGMA_2D / h ** 3 * (-0.75 * a ** 2 + 3.0 * b ** 2)
    return np.where(r > 0, dw / np.maximum(r, 1e-300), 0.0)


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0] not in ("run", "table", "list"):
        sys.exit(__doc__)
    if args[0] == "run":
        names = args[1:]
        if names == ["all"]:
            names = [k for k in list(RUNS) + list(RT_RUNS) if not os.path.exists(os.path.join(OUT, f"{k}.npz"))]
        for nm in names:
            run_rt(nm) if nm in RT_RUNS else run(nm)
    elif args[0] == "list":
        print(json.dumps({k: v[1] | {"variant": v[0]} for k, v in RUNS.items()}, indent=1))
        print(json.dumps(RT_RUNS, indent=1))
        print("tables:", ", ".join(list(TABLES) + ["gradients", "synthetic"]))
    else:
        for nm in args[1:] or list(TABLES) + ["gradients", "synthetic"]:
            table(nm)
