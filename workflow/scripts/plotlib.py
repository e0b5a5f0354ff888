"""Shared helpers of the figure scripts: read collected files, pick times, polar maps, the ring."""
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
    q = m_mjup * MJUP_MSUN / m_star
    return 0.49 * q ** (2 / 3) / (0.6 * q ** (2 / 3) + np.log1p(q ** (1 / 3))) * a


def planet_at(ds, t_yr, k=0):
    """(x, y, mass) of planet k at the record nearest t_yr, x and y in the frame of the maps
    (inertial; the collected positions are relative to the star)."""
    i = nearest(ds["time"].values, t_yr)
    return (float(ds["x_planet"][i, k] + ds["star_x"][i]), float(ds["y_planet"][i, k] + ds["star_y"][i]),
            float(ds["mass"][i, k]))


def polar_map(ds, i_map, n_r=200, n_phi=360):
    """Cartesian sigma map -> (r, phi, sigma(phi, r)) by bilinear interpolation."""
    from scipy.ndimage import map_coordinates

    cfg = config_of(ds)
    sig = ds["sigma_map"][i_map].values
    x, y = ds["x"].values, ds["y"].values
    r = np.linspace(cfg["disc"]["r_in"], cfg["disc"]["r_out"], n_r)
    phi = np.linspace(0, 2 * np.pi, n_phi, endpoint=False)
    rr, pp = np.meshgrid(r, phi)
    xi = (rr * np.cos(pp) - x[0]) / (x[1] - x[0])
    yi = (rr * np.sin(pp) - y[0]) / (y[1] - y[0])
    out = map_coordinates(sig, [yi, xi], order=1, mode="nearest")
    return r, phi, out


def greyscale(ax, X, Y, Z, **kw):
    Z = np.where(Z > 0, Z, np.nan)
    lo, hi = np.nanpercentile(Z, 2), np.nanpercentile(Z, 99.5)
    from matplotlib.colors import LogNorm

    return ax.pcolormesh(X, Y, Z, cmap="gray_r", norm=LogNorm(vmin=max(lo, hi * 1e-4), vmax=hi),
                         shading="auto", **kw)


def polar_panel(ax, fig, ds, t_orbits, title=""):
    i = nearest(ds["time_map_orbits"].values, t_orbits)
    r, phi, z = polar_map(ds, i)
    im = greyscale(ax, r, phi, z)
    t_yr = float(ds["time_map"][i])
    if "planet" in ds.dims and ds.sizes["planet"]:
        xp, yp, mp = planet_at(ds, t_yr)
        rr = roche_radius(mp, float(ds["r_planet"][nearest(ds["time"].values, t_yr), 0]))
        ang = np.linspace(0, 2 * np.pi, 200)
        cx, cy = xp + rr * np.cos(ang), yp + rr * np.sin(ang)
        cr, cphi = np.hypot(cx, cy), np.mod(np.arctan2(cy, cx), 2 * np.pi)
        wrap = np.flatnonzero(np.abs(np.diff(cphi)) > np.pi) + 1   # break the curve at phi = 0 / 2 pi
        ax.plot(np.insert(cr, wrap, np.nan), np.insert(cphi, wrap, np.nan), "r-", lw=0.8)
    ax.set_xlabel("Distance to central object [AU]")
    ax.set_ylabel("Azimuth [rad]")
    ax.set_title(title or f"after {float(ds['time_map_orbits'][i]):.3g} orbits")
    fig.colorbar(im, ax=ax, label=r"Surface density [g/cm$^2$]")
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
    ax.set_title(f"viscous ring: nu = {vis['nu']:.2g} cm$^2$/s, bulk {vis['bulk']}, XSPH {vis['xsph']}, "
                 f"MG {vis['mg']}", fontsize=8)
    fig.tight_layout()
    save(fig, sm, ds)
