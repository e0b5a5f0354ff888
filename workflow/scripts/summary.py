"""Rule summary: each headline number of the paper beside this workflow's value (md + csv)."""
import csv
import math
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import numpy as np  # noqa: E402
import plotlib  # noqa: E402
import xarray as xr  # noqa: E402

from sphcore import analytic as an  # noqa: E402
from sphcore import units  # noqa: E402

sm = snakemake  # noqa: F821
P = sm.params
if sm.log:
    sys.stdout = sys.stderr = open(sm.log[0], "w")
D = {name: xr.open_dataset(path) for name, path in zip(P.runs, sm.input)}
rows = []


def add(quantity, paper, ours, run, note=""):
    rows.append({"quantity": quantity, "paper": paper, "this_run": ours, "run": run, "profile": P.profile,
                 "note": note})


def g(v, digits=3):
    return "nan" if v is None or not np.isfinite(v) else f"{v:.{digits}g}"


def sigma_at(ds, i, r, half_width=0.25):
    sel = np.abs(ds["r"].values - r) <= half_width
    return float(np.nanmean(plotlib.profile(ds)[i].values[sel])) if sel.any() else float("nan")


def value_at(ds, var, t_yr, k=None):
    i = plotlib.nearest(ds["time"].values, min(t_yr, float(ds["time"][-1])))
    v = ds[var][i] if k is None else ds[var][i, k]
    return float(v), float(ds["time"][i])


# ------------------------------------------------------------------ gap runs
ref = D[P.ref_run]
t_end = float(ref["time_profile_orbits"][-1])
depth = sigma_at(ref, -1, 5.2) / sigma_at(ref, 0, 5.2)
add("gap depth Sigma(5.2 AU)/Sigma_0 after 100 orbits", "< 1e-2 (more than two orders of magnitude)",
    f"{g(depth)} after {t_end:.3g} orbits", P.ref_run)
hr = 0.05
alpha = an.alpha_from_nu(units.nu_cgs_to_code(P.nu0), hr, 5.2)
K = (units.MJUP_MSUN) ** 2 * hr ** -5 / alpha
add("Kanagawa et al. (2015) steady gap depth 1/(1+0.04K) (independent check)", g(1 / (1 + 0.04 * K)),
    g(depth), P.ref_run, f"K = {K:.3g}, alpha = {alpha:.2g}")
lost, depths = [], []
for run, f in zip(P.nu_runs, P.nu_factors):
    ds = D[run]
    lost.append(f"{f} nu0: {g(float(ds['mass_lost_inner'][-1]) / float(ds['disc_mass'][0]))}")
    depths.append(f"{f} nu0: {g(sigma_at(ds, -1, 5.2) / sigma_at(ds, 0, 5.2))}")
add("higher nu: more loss through the inner boundary (fraction of M_disc)", "increases with nu", "; ".join(lost),
    ",".join(P.nu_runs))
add("gap depth vs nu (weak dependence)", "gap width depends only weakly on nu", "; ".join(depths), ",".join(P.nu_runs))
depths = []
for run, h in zip(P.h_runs, P.h_values):
    ds = D[run]
    depths.append(f"H/r={h}: {g(sigma_at(ds, -1, 5.2) / sigma_at(ds, 0, 5.2))}")
add("gap depth vs H/r (smaller H/r: deeper)", "deeper for smaller H/r", "; ".join(depths), ",".join(P.h_runs))

# ------------------------------------------------------------------ migration
rate_est = an.type2_migration_rate(units.nu_cgs_to_code(P.nu0), 5.2) * units.YR_CODE
fx, gr = D["migration_fixed"], D["migration_growing"]
t_f = fx["time"].values
mig_rate = (float(fx["r_planet"][0, 0]) - float(fx["r_planet"][-1, 0])) / max(t_f[-1], 1e-300)
add("type II estimate 3 nu/(2r) at 5.2 AU [AU/yr]", "4.1e-5", f"{g(rate_est)} (analytic); measured mean "
    f"dr/dt of the fixed-mass planet {g(mig_rate)} over {t_f[-1]:.3g} yr", "migration_fixed")
v, t = value_at(fx, "r_planet", 20000.0, 0)
add("fixed-mass planet distance after 20,000 yr [AU]", "4.5", f"{g(v)} at {t:.4g} yr", "migration_fixed")
v, t = value_at(gr, "r_planet", 30900.0, 0)
m, _ = value_at(gr, "mass", 30900.0, 0)
add("growing-mass planet distance after 30,900 yr [AU]; mass [Mjup]", "4.27; 2 (doubled)",
    f"{g(v)}; {g(m)} at {t:.4g} yr", "migration_growing")
dm = float(gr["disc_mass"][-1]) / float(gr["disc_mass"][0])
add("migration: disc mass end/start", "~0.1 (nearly an order of magnitude)", f"{g(dm)} at {t:.4g} yr",
    "migration_growing")
for t_req, paper in ((0.0, "2.5e-4 (at first)"), (3000.0, "5e-5"), (15000.0, "2.5e-5"), (math.inf, "1e-5 (end)")):
    vals = []
    for name, ds in (("fixed", fx), ("growing", gr)):
        t, rate = plotlib.smooth_rate(ds["time"].values, ds["accretion_rate"][:, 0].values)
        target = min(t_req, t[-1]) if np.isfinite(t_req) else t[-1]
        i = plotlib.nearest(t, target)
        vals.append(f"{name} {g(rate[i])} at {t[i]:.4g} yr")
    add(f"accretion rate at {t_req:g} yr [Mjup/yr]".replace("inf yr", "the end"), paper, "; ".join(vals),
        "migration_fixed,migration_growing")

# ------------------------------------------------------------------ two planets
rel, fr = D["two_planets_relax"], D["two_planets_free"]
inner = (rel["r"].values < 4.0)
m_in = [float(np.sum(rel["sigma"][i].values[inner] * rel["r"].values[inner])) for i in (0, -1)]
add("two planets: inner disc (r < 4 AU) mass left after 200 inner orbits (fraction)", "~0 (gone)",
    f"{g(m_in[1] / m_in[0] if m_in[0] > 0 else float('nan'))} after {float(rel['time_profile_orbits'][-1]):.3g} orbits",
    "two_planets_relax")
a = fr["a"].values
ratio = (a[:, 1] / a[:, 0]) ** 1.5
near = np.abs(ratio - 2.0) < 0.05
t_cap = float(fr["time"].values[np.argmax(near)]) if near.any() else float("nan")
add("capture into 2:1 resonance [yr]", "~7500", f"{g(t_cap)} (period ratio at the end {g(ratio[-1])}, "
    f"run length {float(fr['time'][-1]):.4g} yr)", "two_planets_free")
add("final eccentricities inner; outer", "0.18; 0.1", f"{g(float(fr['e'][-1, 0]))}; {g(float(fr['e'][-1, 1]))}",
    "two_planets_free")
add("final masses inner; outer [Mjup]", "1.34; 2.9", f"{g(float(fr['mass'][-1, 0]))}; {g(float(fr['mass'][-1, 1]))}",
    "two_planets_free")
add("two planets: disc mass start -> end [Msun]", "0.01 -> 5.64e-3",
    f"{g(float(rel['disc_mass'][0]))} -> {g(float(fr['disc_mass'][-1]))}", "two_planets_relax,two_planets_free")


# ------------------------------------------------------------------ viscous ring
def nu_eff(ds):
    """Effective kinematic viscosity (in nu0) from the ring's fitted spreading between the first
    and the last profile (sphcore.ringtest.fit_tau: the tau of the closest analytic profile)."""
    from sphcore import ringtest

    cfg = {"ring": {"r0": ds.attrs["ring_r0_AU"], "mass": ds.attrs["ring_mass_Msun"],
                    "tau0": ds.attrs["ring_tau0"]}}
    sig = plotlib.profile(ds).values / units.SIGMA_CGS
    r = ds["r"].values
    taus = [ringtest.fit_tau(cfg, r, sig[i]) for i in (0, -1)]
    dt = units.seconds_to_code(float(ds["time_profile_s"][-1]) - float(ds["time_profile_s"][0]))
    return (taus[1] - taus[0]) / float(an.ring_tau(dt, units.nu_cgs_to_code(P.nu0), cfg["ring"]["r0"]))


eff = {run: nu_eff(D[run]) for run in P.ring_runs}
if "ring_nu" in eff and "ring_nu_bulk_xsph" in eff:
    add("ring: bulk + XSPH leave the evolution unchanged (effective nu / nu0, physical nu = nu0)",
        "unchanged (same as physical nu only)",
        f"nu only {g(eff['ring_nu'])}; nu + bulk + XSPH {g(eff['ring_nu_bulk_xsph'])}", "ring_nu,ring_nu_bulk_xsph")
if "ring_bulk" in eff:
    add("ring: effective shear of bulk viscosity alone (nu = 0) [nu0]", "< 0.09", g(eff["ring_bulk"]), "ring_bulk")
if "ring_mg" in eff:
    add("ring: effective shear of Monaghan-Gingold beta = 1 (nu = 0) [nu0]", "~1", g(eff["ring_mg"]), "ring_mg")

# ------------------------------------------------------------------ write
version = ref.attrs.get("sphcore_version", "?")
with open(sm.output.csv, "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
with open(sm.output.md, "w") as fh:
    fh.write(f"# Headline numbers: paper vs this run\n\nProfile `{P.profile}`: {P.profile_description}. "
             f"sphcore {version}.\nValues at the paper's times, or at the end of a shorter run (time stated).\n\n")
    fh.write("| quantity | paper | this run | run | note |\n| --- | --- | --- | --- | --- |\n")
    for r in rows:
        fh.write(f"| {r['quantity']} | {r['paper']} | {r['this_run']} | {r['run']} | {r['note']} |\n")
