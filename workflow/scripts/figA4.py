"""Fig. A.4: Cartesian greyscale Sigma of the inner disc, reference model with (top) and without XSPH."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
fig, axes = plt.subplots(2, 1, figsize=(5.5, 10))
for ax, ds, label in zip(axes, dss, ["with XSPH", "without XSPH"]):
    i = plotlib.nearest(ds["time_map_orbits"].values, sm.params.time)
    x, y = ds["x"].values, ds["y"].values
    sel_x, sel_y = np.abs(x) <= 4.0, np.abs(y) <= 4.0
    z = ds["sigma_map"][i].values[np.ix_(sel_y, sel_x)]
    im = plotlib.greyscale(ax, x[sel_x], y[sel_y], z)
    ax.set_aspect("equal")
    ax.set_xlabel("x [AU]")
    ax.set_ylabel("y [AU]")
    ax.set_title(f"{label}, after {float(ds['time_map_orbits'][i]):.3g} orbits")
    fig.colorbar(im, ax=ax, label=r"Surface density [g/cm$^2$]")
fig.tight_layout()
plotlib.save(fig, sm, dss[0])
