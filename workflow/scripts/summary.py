"""Rule summary: each headline number of the paper beside this workflow's value (md + csv), and a
verdict (pass / fail / n.a.) against the headline bands (workflow/scripts/verdicts.py).

Every planet quantity is relative to the star: a and e are the osculating elements relative to
the star, r_planet the distance to the star (sphcore.collect); the profiles are centred on the
star (sphcore.recorder).

Importable (workflow/scripts/progress.py, the summary of a study in progress): `measure(D, P)`
takes the collected datasets by run name and the study's names (P: runs, ref_run, nu_runs,
h_runs, nu_factors, h_values, ring_runs, profile, profile_description, nu0); a section whose
runs are not all in D gives its bands as n.a. with the missing runs named. `write` writes the
md and csv."""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import plotlib  # noqa: E402
import verdicts as vd  # noqa: E402

import yaml  # noqa: E402

from sphcore import analytic as an  # noqa: E402
from sphcore import units  # noqa: E402
from sphcore.initial import initial_h  # noqa: E402
from sphcore.params import law_from_config  # noqa: E402

g = vd.g
FIELDS = ["quantity", "paper", "this_run", "run", "profile", "verdict", "band", "figure", "note"]


class Rows:
    """The summary's rows: `row` (no band) and `band` (a band of verdicts.BANDS with its verdict)."""

    def __init__(self, profile):
        self.profile, self.rows = profile, []

    def row(self, quantity, paper, ours, run, note="", figure=""):
        """A row without a band (verdict n.a., note 'no band')."""
        self.rows.append({"quantity": quantity, "paper": paper, "this_run": ours, "run": run, "profile": self.profile,
                          "verdict": vd.NA, "band": "-", "figure": figure,
                          "note": "; ".join(x for x in ("no band", note) if x)})

    def band(self, key, verdict, run, note="", end_value=""):
        """A band row of verdicts.BANDS; for n.a., end_value (the value at the run's end) goes to the note."""
        figure, quantity, band, paper = vd.BANDS[key]
        assert verdict.verdict in vd.VERDICTS, verdict
        notes = [note] if note else []
        if verdict.verdict == vd.NA and end_value:
            notes.append(f"at the run's end (not judged): {end_value}")
        self.rows.append({"quantity": quantity, "paper": paper, "this_run": verdict.measured, "run": run,
                          "profile": self.profile, "verdict": verdict.verdict, "band": band, "figure": figure,
                          "note": "; ".join(notes)})


def fl(v):
    return float(v)


def h_over_H(cfg, r=5.2):
    """The initial smoothing length of a run's power-law disc at r [AU] over the scale height
    there (sphcore.initial.initial_h); cfg: the run's configuration (its `config` attribute)."""
    d = cfg["disc"]
    h = initial_h(r, d["n_particles"], d["r_in"], d["r_out"], d["mass"], d["sigma_slope"], cfg["sph"]["n_neighbours"],
                  law_from_config(cfg))
    return h / (cfg["eos"]["h_over_r"] * r)


def nearest_time(t, target):
    """Index of the output nearest `target`, never past the end."""
    t = np.asarray(t)
    return plotlib.nearest(t, min(target, float(t[-1])))


def areas(ds):
    rb = ds["r_bounds"].values
    return np.pi * (rb[:, 1] ** 2 - rb[:, 0] ** 2)


def sigma_at(ds, i, r, half_width=0.25):
    """Sigma (Fig. 2's profile: plotlib.profile) averaged over the bins within half_width of r."""
    sel = np.abs(ds["r"].values - r) <= half_width
    return float(np.nanmean(plotlib.profile(ds)[i].values[sel])) if sel.any() else float("nan")


def depth_at(ds, t_orbits):
    """(Sigma(5.2 AU)/Sigma_0 at the profile nearest t_orbits, the time of that profile)."""
    i = nearest_time(ds["time_profile_orbits"].values, t_orbits)
    s0 = sigma_at(ds, 0, 5.2)
    return (sigma_at(ds, i, 5.2) / s0 if s0 > 0 else float("nan")), fl(ds["time_profile_orbits"][i])


def band_mean_ratio(ds, i, r_lo, r_hi):
    """Area-weighted mean Sigma over the bins with centres in [r_lo, r_hi] at profile i / the same at
    profile 0 (= the mass in that annulus relative to its initial mass, for Fig. 2's profile)."""
    sel = (ds["r"].values >= r_lo) & (ds["r"].values <= r_hi)
    if not sel.any():
        return float("nan")
    w = areas(ds)[sel]
    s = plotlib.profile(ds).values
    den = float(np.sum(s[0][sel] * w))
    return float(np.sum(s[i][sel] * w)) / den if den > 0 else float("nan")


def value_at(ds, var, t_yr, k=None):
    i = nearest_time(ds["time"].values, t_yr)
    v = ds[var][i] if k is None else ds[var][i, k]
    return fl(v), fl(ds["time"][i])


def t_prof_end(ds):
    return fl(ds["time_profile_orbits"][-1])


def t_rec_end(ds):
    return fl(ds["time"][-1])


def sigma0_note(dss):
    t0 = max(fl(ds["time_profile_orbits"][0]) for ds in dss)
    return "Sigma_0 = the profile at t = 0" if t0 == 0 else f"Sigma_0 = the first profile (t = {g(t0)} orbits)"



def nu_fit(ds, nu0):
    """The ring's effective kinematic viscosity (in nu0) with its uncertainty: the one nu with which
    the 1D solution of the same ring (its initial profile and open boundaries) matches the run's
    mass-binned profiles at every time after t = 0 (sphcore.ringfit.fit_profiles: NuFit)."""
    return plotlib.ring_nu_fit(ds, nu0)


def nu_eff(ds, nu0):
    """nu_eff / nu0 of `nu_fit`."""
    return nu_fit(ds, nu0).nu


def pressure_nu(ds, nu0):
    """What `nu_fit` gives for the run's ring with its pressure and exactly nu0 (sphcore.ringfit.pressure_nu);
    NaN if the ring has no pressure-supported solution, or is not viscous."""
    from sphcore import ringfit

    cfg, times, edges, _ = plotlib.ring_profiles(ds)
    return ringfit.pressure_nu(cfg, times, edges, nu0_cgs=nu0)


# ------------------------------------------------------------------ the sections (one per group of runs)
def gap_reference(out, D, P):
    ref = D[P.ref_run]
    depth100, t100 = depth_at(ref, 100.0)
    depth_end, t_end = depth_at(ref, math.inf)
    out.band("gap_depth", vd.gap_depth(t_prof_end(ref), depth100), P.ref_run,
             f"{sigma0_note([ref])}; Sigma = mean particle Sigma per annulus (Fig. 2's profile) over the bins "
             "within 0.25 AU of 5.2 AU; the reference gap run (planet on a fixed orbit, accretion at fixed mass)",
             f"{g(depth_end)} at {g(t_end, 4)} orbits")
    hr = 0.05
    alpha = an.alpha_from_nu(units.nu_cgs_to_code(P.nu0), hr, 5.2)
    K = (units.MJUP_MSUN) ** 2 * hr ** -5 / alpha
    out.row("Kanagawa et al. (2015) steady gap depth 1/(1+0.04K) (independent check)", g(1 / (1 + 0.04 * K)),
            f"{g(depth_end)} at {g(t_end, 4)} orbits", P.ref_run, f"K = {K:.3g}, alpha = {alpha:.2g}")

    i100 = nearest_time(ref["time_profile_orbits"].values, 100.0)
    outer100 = band_mean_ratio(ref, i100, 7.0, 9.0)
    outer_end = band_mean_ratio(ref, -1, 7.0, 9.0)
    out.band("outer_disc", vd.outer_disc(t_prof_end(ref), outer100), P.ref_run,
             "area-weighted mean of Sigma over the bins with centres in 7-9 AU / the same at t = 0 "
             "(the mass in 7-9 AU relative to its initial mass)",
             f"{g(outer_end)} at {g(t_end, 4)} orbits")


def nu_sweep(out, D, P):
    # Fig. 3: the nu sweep at the last common time of its runs
    nu = {f: D[run] for run, f in zip(P.nu_runs, P.nu_factors)}
    t_common = min(t_prof_end(ds) for ds in nu.values())
    widths, widths_sigma0 = {}, {}
    for f, ds in nu.items():
        i = nearest_time(ds["time_profile_orbits"].values, t_common)
        s = plotlib.profile(ds).values
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(s[0] > 0, s[i] / s[0], np.nan)
        r, q = ds["r"].values.tolist(), q.tolist()
        widths[f] = vd.gap_width_at_edges(r, q, 5.2)
        widths_sigma0[f] = vd.gap_width(r, q, 5.2, 0.5)
    out.band("gap_width", vd.gap_width_spread(widths, t_common), ",".join(P.nu_runs),
             f"{sigma0_note(nu.values())}; width between the radii where Sigma/Sigma_0 rises to half its "
             "largest value within 3 AU on that side of 5.2 AU (linear between bin centres), on Fig. 3's "
             "profile at the last common profile time of the three runs")
    out.row("gap width where Sigma/Sigma_0 < 0.5 (an open disc drains as a whole with nu)",
            "higher nu: slightly lower profile overall",
            "; ".join(f"{f} nu0: {g(w)} AU" for f, w in widths_sigma0.items()) + f" at {g(t_common, 4)} orbits",
            ",".join(P.nu_runs), "edges where Sigma/Sigma_0 crosses 0.5 around 5.2 AU")
    t_common_rec = min(t_rec_end(ds) for ds in nu.values())
    lost = {}
    for f, ds in nu.items():
        i = nearest_time(ds["time"].values, t_common_rec)
        lost[f] = fl(ds["mass_lost_inner"][i]) / fl(ds["disc_mass"][0])
    out.band("inner_loss", vd.inner_loss(lost), ",".join(P.nu_runs),
             f"cumulative mass lost through r_in / disc mass at the first record, at {g(t_common_rec, 4)} yr "
             "(the last common record)")
    depths = []
    for f, ds in nu.items():
        d, t = depth_at(ds, math.inf)
        depths.append(f"{f} nu0: {g(d)}")
    out.row("gap depth vs nu (weak dependence)", "gap width depends only weakly on nu",
            "; ".join(depths) + f" at {g(t_common, 4)} orbits", ",".join(P.nu_runs))


def h_sweep(out, D, P):
    # Fig. 4: the H/r sweep
    hs = {h: D[run] for run, h in zip(P.h_runs, P.h_values)}
    t_h_end = min(t_prof_end(ds) for ds in hs.values())
    d100 = {h: depth_at(ds, 100.0)[0] for h, ds in hs.items()}
    d_end = "; ".join(f"H/r={h}: {g(depth_at(ds, math.inf)[0])}" for h, ds in hs.items())
    out.band("depth_order", vd.depth_order(t_h_end, d100), ",".join(P.h_runs),
             "depth = Sigma(5.2 AU)/Sigma_0 as in Fig. 2's band; smaller is deeper",
             f"{d_end} at {g(t_h_end, 4)} orbits")


def migration_fixed_mass(out, D, P):
    """The fixed-mass branch alone. Time: yr since the release."""
    rate_est = an.type2_migration_rate(units.nu_cgs_to_code(P.nu0), 5.2) * units.YR_CODE
    fx = D["migration_fixed"]
    t_f = t_rec_end(fx)
    mig_rate = (fl(fx["a"][0, 0]) - fl(fx["a"][-1, 0])) / max(t_f, 1e-300)
    out.row("type II estimate 3 nu/(2r) at 5.2 AU [AU/yr]", "4.1e-5", f"{g(rate_est)} (analytic); measured mean "
            f"-da/dt of the fixed-mass planet {g(mig_rate)} over {g(t_f, 4)} yr", "migration_fixed",
            "a relative to the star")

    a20, ta20 = value_at(fx, "a", 20000.0, 0)
    r20, _ = value_at(fx, "r_planet", 20000.0, 0)
    v_a20 = vd.a_fixed(t_f, a20)
    out.band("a_fixed", v_a20, "migration_fixed",
             "osculating a relative to the star at the record nearest 20,000 yr"
             + (f"; distance to the star there {g(r20)} AU at {g(ta20, 4)} yr" if v_a20.verdict != vd.NA else ""),
             f"a {g(fl(fx['a'][-1, 0]))} AU, distance to the star {g(fl(fx['r_planet'][-1, 0]))} AU at {g(t_f, 4)} yr")


def migration(out, D, P):
    """Both branches (fixed and growing mass). Time: yr since the release."""
    fx, gr = D["migration_fixed"], D["migration_growing"]
    t_g = t_rec_end(gr)
    t_mig = min(t_rec_end(fx), t_g)
    ag, tg = value_at(gr, "a", 30900.0, 0)
    af, _ = value_at(fx, "a", 30900.0, 0)
    rg, _ = value_at(gr, "r_planet", 30900.0, 0)
    out.band("a_growing", vd.a_growing(t_mig, ag, af), "migration_growing,migration_fixed",
             f"osculating a relative to the star; distance of the growing planet to the star {g(rg)} AU at {g(tg, 4)} yr",
             f"growing {g(ag)} AU, fixed {g(af)} AU at {g(tg, 4)} yr")
    out.band("e_single", vd.e_single(fl(fx["e"][:, 0].max()), fl(gr["e"][:, 0].max()), t_mig),
             "migration_fixed,migration_growing", "osculating e relative to the star, max over all records")
    m309, tm = value_at(gr, "mass", 30900.0, 0)
    out.band("m_growing", vd.m_growing(t_g, m309), "migration_growing", end_value=f"{g(m309)} Mjup at {g(tm, 4)} yr")
    ratios = {}
    for name, ds in (("fixed", fx), ("growing", gr)):
        i = nearest_time(ds["time"].values, 30900.0)
        ratios[name] = fl(ds["disc_mass"][i]) / fl(ds["disc_mass"][0])
    out.band("migration_disc", vd.migration_disc(t_mig, ratios["fixed"], ratios["growing"]),
             "migration_fixed,migration_growing",
             "start = the migration run's own first record (the release), end = its record nearest 30,900 yr",
             f"fixed {g(ratios['fixed'])}, growing {g(ratios['growing'])} at {g(t_mig, 4)} yr")

    smooth = {name: plotlib.smooth_rate(ds["time"].values, ds["accretion_rate"][:, 0].values)
              for name, ds in (("fixed", fx), ("growing", gr))}
    out.band("rate_start", vd.rate_start(fl(smooth["fixed"][1][0]), fl(smooth["growing"][1][0]),
                                         fl(smooth["fixed"][0][0]), t_mig),
             "migration_fixed,migration_growing",
             "the first value of the smoothed rate (plotlib.smooth_rate: mean over 40 equal time bins, as in Fig. 6)")


    def rate_at(t_req):
        vals, t_used = {}, None
        for name, (t, rate) in smooth.items():
            i = nearest_time(t, t_req)
            vals[name], t_used = fl(rate[i]), fl(t[i])
        return vals, t_used


    for t_req, paper in ((3000.0, "5e-5"),):
        vals, t_used = rate_at(t_req)
        out.row(f"accretion rate at {t_req:g} yr [Mjup/yr]", paper,
                f"fixed {g(vals['fixed'])}; growing {g(vals['growing'])} at {g(t_used, 4)} yr",
                "migration_fixed,migration_growing", "smoothed rate nearest the time")
    vals, t_used = rate_at(15000.0)
    out.band("rate_15kyr", vd.rate_15kyr(t_mig, vals["fixed"], vals["growing"], t_used),
             "migration_fixed,migration_growing", "the smoothed rate (as in Fig. 6) at the bin nearest 15,000 yr",
             f"fixed {g(vals['fixed'])}, growing {g(vals['growing'])} at {g(t_used, 4)} yr")
    vals, t_used = rate_at(math.inf)
    out.row("accretion rate at the end [Mjup/yr]", "1e-5 (end)",
            f"fixed {g(vals['fixed'])}; growing {g(vals['growing'])} at {g(t_used, 4)} yr",
            "migration_fixed,migration_growing", "smoothed rate, last bin")


def two_planet_relaxation(out, D, P):
    rel = D["two_planets_relax"]
    t_rel = t_prof_end(rel)
    inner = rel["r"].values < 4.0
    w_in = areas(rel)[inner]

    def inner_mass(i):
        return float(np.sum(rel["sigma"][i].values[inner] * w_in))

    m_in0 = inner_mass(0)
    i200 = nearest_time(rel["time_profile_orbits"].values, 200.0)
    frac200 = inner_mass(i200) / m_in0 if m_in0 > 0 else float("nan")
    frac_end = inner_mass(-1) / m_in0 if m_in0 > 0 else float("nan")
    out.band("inner_disc", vd.inner_disc(t_rel, frac200), "two_planets_relax",
             "mass-binned Sigma x annulus area over the bins with centres < 4 AU (profiles centred on the star), "
             "at the profile nearest 200 orbits / at t = 0",
             f"{g(frac_end)} at {g(t_rel, 4)} orbits")


def two_planets(out, D, P):
    """Time: yr since the release."""
    rel, fr = D["two_planets_relax"], D["two_planets_free"]
    t_rel = t_prof_end(rel)
    a = fr["a"].values
    t_fr = fr["time"].values
    ratio = (a[:, 1] / a[:, 0]) ** 1.5
    out.band("capture", vd.capture(t_fr.tolist(), ratio.tolist()), "two_planets_free",
             "period ratio (a_outer/a_inner)^1.5 from the osculating a relative to the star, on every record "
             "(no running mean, no excursion allowed); time since the release")
    e30 = [value_at(fr, "e", 30000.0, k)[0] for k in (0, 1)]
    t_e = value_at(fr, "e", 30000.0, 0)[1]
    out.band("e_two", vd.e_two(t_rec_end(fr), *e30), "two_planets_free", "osculating e relative to the star",
             f"{g(e30[0])}; {g(e30[1])} at {g(t_e, 4)} yr")
    out.row("final masses inner; outer [Mjup]", "1.34; 2.9",
            f"{g(fl(fr['mass'][-1, 0]))}; {g(fl(fr['mass'][-1, 1]))} at {g(t_rec_end(fr), 4)} yr", "two_planets_free")
    i30 = nearest_time(t_fr, 30000.0)
    m_start, m_end = fl(rel["disc_mass"][0]), fl(fr["disc_mass"][i30])
    out.band("two_planet_disc", vd.two_planet_disc(t_rel, t_rec_end(fr), m_end / m_start),
             "two_planets_relax,two_planets_free",
             f"start = the relaxation's first record ({g(m_start)} Msun), end = the free run's record nearest "
             f"30,000 yr ({g(m_end)} Msun)",
             f"{g(m_end / m_start)} at {g(fl(t_fr[i30]), 4)} yr")


def rings(out, D, P):
    fits = {run: nu_fit(D[run], P.nu0) for run in P.ring_runs}
    eff = {run: f.nu for run, f in fits.items()}
    err = {run: f.err for run, f in fits.items()}

    def pm(run):
        return f"{run} {g(eff[run])} +- {g(err[run], 2)}" if run in fits else ""

    ring_note = ("the one nu with which the 1D solution of the same ring (viscous1d: its initial profile and open "
                 "boundaries) matches the mass-binned profiles at every time after t = 0 (sphcore.ringfit), in nu0, "
                 "+- its stated uncertainty")
    nu_note = ring_note
    if "ring_nu" in D:
        expect = pressure_nu(D["ring_nu"], P.nu0)
        nu_note += (f"; {pm('ring_nu')}, {pm('ring_nu_bulk_xsph')}; a ring with exactly nu0 and the run's pressure "
                    f"gives {g(expect)} by this fit (sphcore.ringfit.pressure_nu: the pressure slows a ring this narrow)")
    out.band("ring_nu", vd.ring_nu(eff.get("ring_nu"), eff.get("ring_nu_bulk_xsph")),
             "ring_nu,ring_nu_bulk_xsph", nu_note)
    out.band("ring_bulk", vd.ring_bulk(eff.get("ring_bulk")), "ring_bulk",
             ring_note + (f"; {pm('ring_bulk')}" if "ring_bulk" in fits else ""))
    if "ring_mg" in eff:
        out.row("ring: effective shear of Monaghan-Gingold beta = 1 (nu = 0) [nu0]", "~1", g(eff["ring_mg"]), "ring_mg",
                ring_note + f"; {pm('ring_mg')}")


# (function, the runs it reads, the bands it gives, in the order it gives them): a section whose runs are not all collected
# gives its bands as n.a., naming the runs (the progress summary of a study still running).
def sections(P):
    return [
        (gap_reference, [P.ref_run], ["gap_depth", "outer_disc"]),
        (nu_sweep, list(P.nu_runs), ["gap_width", "inner_loss"]),
        (h_sweep, list(P.h_runs), ["depth_order"]),
        (migration_fixed_mass, ["migration_fixed"], ["a_fixed"]),
        (migration, ["migration_fixed", "migration_growing"],
         ["a_growing", "e_single", "m_growing", "migration_disc", "rate_start", "rate_15kyr"]),
        (two_planet_relaxation, ["two_planets_relax"], ["inner_disc"]),
        (two_planets, ["two_planets_relax", "two_planets_free"], ["capture", "e_two", "two_planet_disc"]),
        (rings, list(P.ring_runs), ["ring_nu", "ring_bulk"]),
    ]


def measure(D, P):
    """The summary's rows (FIELDS) from the collected datasets D {run: xarray.Dataset}."""
    out = Rows(P.profile)
    for fn, needs, keys in sections(P):
        missing = [r for r in needs if r not in D]
        if not missing:
            fn(out, D, P)
            continue
        for key in keys:
            out.band(key, vd.Verdict(vd.NA, "no output yet: " + ", ".join(missing)), ",".join(needs))
    return out.rows


def cell(text):
    return str(text).replace("|", "\\|")


def write(rows, D, P, md_path, csv_path, title="Headline numbers: paper vs this run", preface=""):
    """results/summary.md (the table, the count of passing bands, the resolution of each run) and .csv."""
    line = vd.count_line([r["verdict"] for r in rows if r["band"] != "-"])
    print(line)
    version = next(iter(D.values())).attrs.get("sphcore_version", "?") if D else "?"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    with open(md_path, "w") as fh:
        fh.write(f"# {title}\n\n{preface}Profile `{P.profile}`: {P.profile_description}. "
                 f"sphcore {version}.\n\n{line}\n\n"
                 "Verdicts against the headline bands (workflow/scripts/verdicts.py): n.a. when the run a band "
                 "needs ends before the band's time (the value at the run's end is then in the note, not judged); "
                 "rows without a band are n.a. with the note 'no band'. Planet quantities are relative to the star; "
                 "migration and two-planet times are in yr since the release.\n\n")
        fh.write("| figure | quantity | band | paper | this run | verdict | run | note |\n"
                 "| --- | --- | --- | --- | --- | --- | --- | --- |\n")
        for r in rows:
            fh.write("| " + " | ".join(cell(r[k]) for k in ("figure", "quantity", "band", "paper", "this_run", "verdict",
                                                            "run", "note")) + " |\n")
        fh.write("\n## Resolution of each run\n\nh/H at 5.2 AU: the initial smoothing length of the power-law "
                 "disc there over the scale height (sphcore.initial.initial_h); the ring runs have no disc.\n\n"
                 "CPU h and wall h: the run loop's time, summed over its attempts (a run resumed from a restart "
                 "file included), without the relaxation a release starts from.\n\n"
                 "| run | scheme | disc | particles | neighbours | h/H at 5.2 AU | timesteps | steps | CPU h | wall h |\n"
                 "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n")
        for name, ds in D.items():
            c = yaml.safe_load(ds.attrs["config"])
            hours = f"{g(ds.attrs.get('cpu_hours'))} | {g(ds.attrs.get('wall_hours'))}"
            d, nb = c["disc"], c["sph"]["n_neighbours"]
            steps = "individual" if c["integrator"]["individual"] else "global"
            if c.get("setup", "disc") == "ring":
                fh.write(f"| {name} | {c.get('scheme', '?')} | ring | {c['ring']['n_particles']} | {nb} | - | {steps} | "
                         f"{ds.attrs.get('steps', '?')} | {hours} |\n")
                continue
            fh.write(f"| {name} | {c.get('scheme', '?')} | {d['r_in']:g}-{d['r_out']:g} AU | {d['n_particles']} | {nb} | "
                     f"{h_over_H(c):.2f} | {steps} | {ds.attrs.get('steps', '?')} | {hours} |\n")


if "snakemake" in globals():  # rule summary
    import xarray as xr

    sm = snakemake  # noqa: F821
    P = sm.params
    if sm.log:
        sys.stdout = sys.stderr = open(sm.log[0], "w")
    D = {name: xr.open_dataset(path) for name, path in zip(P.runs, sm.input)}
    write(measure(D, P), D, P, sm.output.md, sm.output.csv)
