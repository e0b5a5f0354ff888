"""Fig. 8: semi-major axes of the two released planets vs time."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
(ds,) = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for k, label in enumerate(["inner planet", "outer planet"]):
    ax.plot(ds["time"], ds["a"][:, k], label=label, lw=0.8)
ax.set_xlabel("Time [yr]")
ax.set_ylabel("Semi-major axis [AU]")
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, ds)
