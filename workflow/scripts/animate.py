"""Rules animate_gap, animate_two_planets: a GIF of the Sigma maps of one or more runs, in order
(matplotlib.animation with its Pillow writer).

Frames as the paper's maps: log greyscale (white = empty), one colour scale over all frames (2nd
to 99.5th percentile of the positive pixels of every frame, at most 4 decades), the time in
orbits at 5.2 AU in the title (counted from the start of the first run: a released run's time
adds the time of the state it started from), each planet's Roche lobe in red and a red cross at
its centre, the star as a black plus. The maps and the positions are in the inertial frame
(collected x_planet, y_planet are relative to the star: the star's position is added back).
A run without maps is left out (said in the log and the last frame's footer); a released run's
map at t = 0 repeats the last map of the run it started from and is skipped."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import plotlib  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

sm = snakemake  # noqa: F821
P = sm.params
dss = plotlib.setup(sm)
by_run = dict(zip(P.runs, dss))
left_out = [r for r in P.wanted if r not in by_run or by_run[r].sizes.get("time_map", 0) == 0]
for r in left_out:
    print(f"{r}: stores no maps, left out of the animation")

frames = []          # (run, dataset, map index, time since the start of the first run [orbits])
last = -np.inf
for run in P.runs:
    ds = by_run[run]
    n = ds.sizes.get("time_map", 0)
    period = float(ds.attrs["orbit_period_yr"])
    offset = float(ds.attrs.get("time_offset_yr", 0.0))
    for i in range(n):
        t = (offset + float(ds["time_map"][i])) / period
        if t <= last + 1e-9:
            continue
        frames.append((run, ds, i, t))
        last = t
if not frames:
    raise SystemExit(f"no maps in {', '.join(P.runs)}: set output.map_times in the profile's groups")
print(f"{len(frames)} frames from {', '.join(P.runs)}")

pos = np.concatenate([ds["sigma_map"][i].values.ravel() for _, ds, i, _ in frames])
pos = pos[pos > 0]
hi = float(np.percentile(pos, 99.5)) if pos.size else 1.0
lo = max(float(np.percentile(pos, 2)), hi * 1e-4) if pos.size else 1e-4
norm = LogNorm(vmin=lo, vmax=hi)
cmap = plt.get_cmap("gray_r").copy()
cmap.set_bad("white")
cmap.set_under("white")


def image(ds, i):
    z = ds["sigma_map"][i].values
    return np.ma.masked_less_equal(z, 0.0)


def extent(ds):
    x, y = ds["x"].values, ds["y"].values
    dx, dy = x[1] - x[0], y[1] - y[0]
    return (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)


def bodies(ds, t_yr):
    """Star (x, y) and per planet (x, y, Roche radius), inertial frame, at the record nearest t_yr."""
    if ds.sizes.get("time", 0) == 0:
        return None, []
    j = plotlib.nearest(ds["time"].values, t_yr)
    star = (float(ds["star_x"][j]), float(ds["star_y"][j]))
    planets = []
    for k in range(ds.sizes.get("planet", 0)):
        planets.append((float(ds["x_planet"][j, k]) + star[0], float(ds["y_planet"][j, k]) + star[1],
                        plotlib.roche_radius(float(ds["mass"][j, k]), float(ds["r_planet"][j, k]))))
    return star, planets


run0, ds0, i0, _ = frames[0]
fig, ax = plt.subplots(figsize=(5.6, 5.0))
im = ax.imshow(image(ds0, i0), origin="lower", extent=extent(ds0), cmap=cmap, norm=norm, interpolation="nearest")
fig.colorbar(im, ax=ax, label=r"Surface density [g/cm$^2$]", shrink=0.9)
ax.set_xlabel("x [AU]")
ax.set_ylabel("y [AU]")
ax.set_aspect("equal")
n_pl = max(ds.sizes.get("planet", 0) for _, ds, _, _ in frames)
ang = np.linspace(0, 2 * np.pi, 100)
lobes = [ax.plot([], [], "r-", lw=0.8)[0] for _ in range(n_pl)]
centres = [ax.plot([], [], "r+", ms=5, mew=0.8)[0] for _ in range(n_pl)]
star_mark, = ax.plot([], [], "k+", ms=6, mew=0.8)
title = ax.set_title("", fontsize=9)
plotlib.stamp(fig, sm, ds0)
if left_out:
    fig.text(0.01, 0.005, f"no maps stored: {', '.join(left_out)}", ha="left", va="bottom", fontsize=6, color="0.4")
fig.tight_layout()


def draw(n):
    run, ds, i, t_orb = frames[n]
    im.set_data(image(ds, i))
    im.set_extent(extent(ds))
    t_yr = float(ds["time_map"][i])
    star, planets = bodies(ds, t_yr)
    if star is not None:
        star_mark.set_data([star[0]], [star[1]])
    for k in range(n_pl):
        if k < len(planets):
            xp, yp, rr = planets[k]
            lobes[k].set_data(xp + rr * np.cos(ang), yp + rr * np.sin(ang))
            centres[k].set_data([xp], [yp])
        else:
            lobes[k].set_data([], [])
            centres[k].set_data([], [])
    when = f"after {t_orb:.3g} orbits"
    if float(ds.attrs.get("time_offset_yr", 0.0)) > 0:
        when += f" ({t_yr:.4g} yr after the release)"
    title.set_text(f"{P.title}: {run}\n{when}")
    return [im, star_mark, title, *lobes, *centres]


anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
anim.save(sm.output[0], writer=animation.PillowWriter(fps=4), dpi=80)
plt.close(fig)
print(f"wrote {sm.output[0]}: {len(frames)} frames, colour scale {lo:.3g}-{hi:.3g} g/cm^2 (log)")
