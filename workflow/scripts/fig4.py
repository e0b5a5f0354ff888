"""Fig. 4: greyscale surface density after 100 orbits for H/r = 0.1, 0.05, 0.025."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
fig, axes = plt.subplots(len(dss), 1, figsize=(7, 4 * len(dss)), squeeze=False)
for ax, ds, h in zip(axes[:, 0], dss, sm.params.h_values):
    plotlib.polar_panel(ax, fig, ds, sm.params.time, f"H/r = {h}, after {sm.params.time:g} orbits")
fig.tight_layout()
plotlib.save(fig, sm, dss[0])
