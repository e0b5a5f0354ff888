"""Fig. 1: greyscale surface density of the reference model after 10 orbits, Roche lobe circle."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
(ds,) = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(7, 5))
plotlib.polar_panel(ax, fig, ds, sm.params.time, "reference model after {:g} orbits".format(sm.params.time))
fig.tight_layout()
plotlib.save(fig, sm, ds)
