"""Fig. 4: the discs with H/r = 0.1, 0.05, 0.025 after 100 orbits face-on (x, y in AU, star at the
centre), log greyscale surface density on one colour scale, each planet's Roche lobe as a red
circle."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
maps = [plotlib.face_on_map(ds, sm.params.time) for ds in dss]
norm = plotlib.log_norm(*(m[3][m[5]] for m in maps))     # one scale: the three discs' pixels
fig, axes = plt.subplots(1, len(dss), figsize=(4.4 * len(dss) + 1.0, 4.6), squeeze=False,
                         layout="constrained")
for ax, ds, h in zip(axes[0], dss, sm.params.h_values):
    i = plotlib.nearest(ds["time_map_orbits"].values, sm.params.time)
    im = plotlib.face_on_panel(ax, fig, ds, sm.params.time,
                               f"H/r = {h}, after {float(ds['time_map_orbits'][i]):.3g} orbits",
                               norm=norm, colorbar=False)
fig.colorbar(im, ax=list(axes[0]), label=r"Surface density $\Sigma$ [g/cm$^2$]", shrink=0.8,
             extend="min")
plotlib.save(fig, sm, dss[0])
