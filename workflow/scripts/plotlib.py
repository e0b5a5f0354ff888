"""Shared helpers of the figure scripts: read collected files, pick times, face-on maps, the ring."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
import yaml  # noqa: E402

MJUP_MSUN = 9.5458e-4


def setup(sm):
    """Send stdout/stderr to the rule's log and name the rule and the script drawing it there
    (Snakemake runs a copy, .snakemake/scripts/tmp<random>.<script>); returns the open datasets
    of sm.input."""
    if sm.log:
        log = open(sm.log[0], "w")
        sys.stdout = sys.stderr = log
    print(f"rule {sm.rule}: script {os.path.basename(sys.argv[0])}")
    return [xr.open_dataset(p) for p in sm.input]


def config_of(ds):
    return yaml.safe_load(ds.attrs["config"])


def profile(ds):
    """Azimuthal Sigma(time_profile, r) to plot: the mean particle Sigma per annulus when the run
    recorded it (smooth even when an annulus holds only a few of the initial lattice rings),
    else the mass-binned one."""
    return ds["sigma_sph"] if "sigma_sph" in ds else ds["sigma"]


def nearest(values, target):
    values = np.asarray(values)
    if values.size == 0:
        raise ValueError("no outputs in the file")
    return int(np.argmin(np.abs(values - target)))


def stamp(fig, sm, ds=None):
    """Small footer: profile and code version (the figure's provenance)."""
    version = ds.attrs.get("sphcore_version", "?") if ds is not None else "?"
    fig.text(0.99, 0.005, f"profile {sm.params.profile}, sphcore {version}", ha="right", va="bottom",
             fontsize=6, color="0.4")


def save(fig, sm, ds=None):
    stamp(fig, sm, ds)
    os.makedirs(os.path.dirname(sm.output[0]), exist_ok=True)
    fig.savefig(sm.output[0], dpi=120)
    plt.close(fig)


def roche_radius(m_mjup, a, m_star=1.0):
    """Roche-lobe radius [AU] of a planet of m_mjup Jupiter masses at distance a [AU] from a star of
    m_star [Msun]: the code's Eggleton (1983) radius (paper eq. 24, sphcore.analytic)."""
    from sphcore.analytic import eggleton_roche_radius

    return float(eggleton_roche_radius(m_mjup * MJUP_MSUN / m_star, a))


def log_norm(*maps):
    """The maps' log colour scale: 2nd to 99.5th percentile of their positive pixels, at most
    4 decades."""
    from matplotlib.colors import LogNorm

    z = np.concatenate([np.asarray(m, dtype=float).ravel() for m in maps])
    z = z[z > 0]
    if z.size == 0:
        return LogNorm(vmin=1e-4, vmax=1.0)
    lo, hi = np.percentile(z, 2), np.percentile(z, 99.5)
    return LogNorm(vmin=max(lo, hi * 1e-4), vmax=hi)


def greyscale(ax, X, Y, Z, norm=None, **kw):
    """Log greyscale pcolormesh (white = empty); Z <= 0 is left blank."""
    Z = np.where(Z > 0, Z, np.nan)
    cmap = plt.get_cmap("gray_r").with_extremes(bad="white", under="white")
    return ax.pcolormesh(X, Y, Z, cmap=cmap, norm=norm if norm is not None else log_norm(Z),
                         shading="auto", **kw)


def _edges(c):
    """Pixel edges of equally spaced pixel centres c."""
    c = np.asarray(c, dtype=float)
    d = c[1] - c[0] if c.size > 1 else 1.0
    return np.concatenate([c - d / 2, [c[-1] + d / 2]])


def face_on_map(ds, t_orbits):
    """The Sigma map nearest t_orbits seen face-on from the star: (i_map, X edges, Y edges,
    sigma(y, x) [g/cm^2], planets, in_disc) with X, Y [AU] relative to the star (the collected
    map is on the inertial x, y pixel grid; the star's position at the nearest record is
    subtracted), planets a list of (x, y, Roche radius) [AU], relative to the star, at that
    record, and in_disc the pixels between the disc's r_in and r_out (their values set the colour
    scale: the smoothed edges beyond would stretch it over decades the disc does not have)."""
    i = nearest(ds["time_map_orbits"].values, t_orbits)
    t_yr = float(ds["time_map"][i])
    j = nearest(ds["time"].values, t_yr) if ds.sizes.get("time", 0) else None
    sx, sy = (float(ds["star_x"][j]), float(ds["star_y"][j])) if j is not None else (0.0, 0.0)
    m_star = float(config_of(ds).get("star_mass", 1.0))
    planets = []
    for k in range(ds.sizes.get("planet", 0) if j is not None else 0):
        planets.append((float(ds["x_planet"][j, k]), float(ds["y_planet"][j, k]),
                        roche_radius(float(ds["mass"][j, k]), float(ds["r_planet"][j, k]), m_star)))
    X, Y = _edges(ds["x"].values) - sx, _edges(ds["y"].values) - sy
    disc = config_of(ds).get("disc", {})
    r = np.hypot(*np.meshgrid(0.5 * (X[1:] + X[:-1]), 0.5 * (Y[1:] + Y[:-1])))
    in_disc = (r >= disc.get("r_in", 0.0)) & (r <= disc.get("r_out", np.inf))
    return i, X, Y, ds["sigma_map"][i].values, planets, in_disc


def face_on_panel(ax, fig, ds, t_orbits, title="", norm=None, colorbar=True):
    """Figs. 1 and 4 as the paper draws them: the disc face-on in x, y [AU] with the star at the
    centre (black star), log greyscale Sigma [g/cm^2], each planet as a red cross with its Roche
    lobe (Eggleton radius, the code's) as a red circle. norm: a shared colour scale (log_norm of
    several maps' disc pixels), else this map's own; pixels below it are white. Returns the
    QuadMesh."""
    from matplotlib.patches import Circle

    i, X, Y, z, planets, in_disc = face_on_map(ds, t_orbits)
    im = greyscale(ax, X, Y, z, norm=norm if norm is not None else log_norm(z[in_disc]))
    ax.plot([0.0], [0.0], "k*", ms=8, gid="star")
    for k, (xp, yp, rr) in enumerate(planets):
        ax.plot([xp], [yp], "r+", ms=5, mew=0.8, gid=f"planet{k}")
        ax.add_patch(Circle((xp, yp), rr, fill=False, ec="r", lw=0.9, gid=f"roche{k}"))
    half = max(abs(X[0]), abs(X[-1]), abs(Y[0]), abs(Y[-1]))
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x [AU]")
    ax.set_ylabel("y [AU]")
    ax.set_title(title or f"after {float(ds['time_map_orbits'][i]):.3g} orbits")
    if colorbar:
        fig.colorbar(im, ax=ax, label=r"Surface density $\Sigma$ [g/cm$^2$]", shrink=0.85, extend="min")
    return im


def smooth_rate(t, rate, n_bins=40):
    """Accretion rate averaged over n_bins equal time bins (mass-weighted, i.e. exact averages)."""
    t = np.asarray(t)
    rate = np.asarray(rate)
    if t.size < 3:
        return t, rate
    dt = np.diff(t)
    dm = rate[1:] * dt
    edges = np.linspace(t[0], t[-1], min(n_bins, t.size - 1) + 1)
    idx = np.clip(np.searchsorted(edges, t[1:], side="left") - 1, 0, edges.size - 2)
    m = np.bincount(idx, weights=dm, minlength=edges.size - 1)
    width = np.diff(edges)
    return 0.5 * (edges[1:] + edges[:-1]), m / width


def ring_profiles(ds):
    """(parameters, profile times [code], bin edges [AU], mass-binned Sigma [code]) of a collected ring run:
    the input of sphcore.ringfit.fit_profiles."""
    from sphcore import units

    bounds = ds["r_bounds"].values
    edges = np.concatenate([bounds[:, 0], bounds[-1:, 1]])
    times = units.seconds_to_code(ds["time_profile_s"].values.astype(np.float64))
    return config_of(ds), times, edges, ds["sigma"].values / units.SIGMA_CGS


def ring_nu_fit(ds, nu0_cgs=1.0e15):
    """The ring's nu_eff / nu0 with its uncertainty (sphcore.ringfit.fit_profiles: the 1D solution of the same
    ring fitted to the mass-binned profiles after t = 0)."""
    from sphcore import ringfit

    cfg, times, edges, sigma = ring_profiles(ds)
    return ringfit.fit_profiles(cfg, times, edges, sigma, nu0_cgs=nu0_cgs)


def ring_figure(sm, analytic="all"):
    """Figs. A.1-A.3, A.5: ring Sigma(R) [M/R0^2] at the requested times [s], analytic dotted."""
    from sphcore import analytic as an
    from sphcore import units

    (ds,) = setup(sm)
    r0, mass, tau0 = ds.attrs["ring_r0_AU"], ds.attrs["ring_mass_Msun"], ds.attrs["ring_tau0"]
    unit = ds.attrs["sigma_unit_ring_g_cm2"]
    nu_code = units.nu_cgs_to_code(float(ds.attrs["nu_cgs"]))
    nu0_code = units.nu_cgs_to_code(1.0e15)
    x = ds["r"].values / r0
    xf = np.linspace(1e-3, x.max(), 600)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    styles = ["--", "-", "-."]
    for k, t in enumerate(sm.params.times):
        i = nearest(ds["time_profile_s"].values, t)
        ts = float(ds["time_profile_s"][i])
        line, = ax.plot(x, profile(ds)[i].values / unit, styles[k % 3], lw=1.2,
                        label=f"t = {ts:.2g} s")
        if analytic == "all" or k == 0:
            nu = nu_code if nu_code > 0 else nu0_code
            tau = tau0 + float(an.ring_tau(units.seconds_to_code(ts), nu, r0)) if analytic == "all" else tau0
            ax.plot(xf, an.viscous_ring_sigma(xf, tau, 1.0, 1.0), ":", color=line.get_color(), lw=1,
                    label=f"analytic, tau = {tau:.3g}")
    ax.set_xlim(0, 2)
    ax.set_xlabel(r"radius [$R_0$]")
    ax.set_ylabel(r"Surface density [$M/R_0^2$]")
    ax.legend(fontsize=7)
    vis = config_of(ds)["viscosity"]
    fit = ring_nu_fit(ds)
    ax.set_title(f"viscous ring: nu = {vis['nu']:.2g} cm$^2$/s, bulk {vis['bulk']}, XSPH {vis['xsph']}, "
                 f"MG {vis['mg']}; fitted nu_eff = {fit.nu:.3f} +- {fit.err:.3f} nu0", fontsize=8)
    fig.tight_layout()
    save(fig, sm, ds)
