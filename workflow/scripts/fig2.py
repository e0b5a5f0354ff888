"""Fig. 2: azimuthally averaged Sigma(r) of the reference model at 1, 10, 20, 50, 100 orbits."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
(ds,) = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for t in sm.params.times:
    i = plotlib.nearest(ds["time_profile_orbits"].values, t)
    ax.plot(ds["r"], plotlib.profile(ds)[i], label=f"after {float(ds['time_profile_orbits'][i]):.3g} orbits")
ax.axvline(5.2, color="0.7", lw=0.6)
ax.set_xlabel("Distance to central object [AU]")
ax.set_ylabel(r"Surface density [g/cm$^2$]")
ax.set_xlim(0, 12)
ax.set_ylim(bottom=0)
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, ds)
