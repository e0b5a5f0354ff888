"""Fig. 7: Sigma(r) of the two-planet relaxation at several numbers of inner-planet orbits."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
(ds,) = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for t in sm.params.times:
    i = plotlib.nearest(ds["time_profile_orbits"].values, t)
    ax.plot(ds["r"], plotlib.profile(ds)[i], label=f"{float(ds['time_profile_orbits'][i]):.3g} orbits")
for a in (5.2, 10.4):
    ax.axvline(a, color="0.7", lw=0.6)
ax.set_xlabel("Distance to central object [AU]")
ax.set_ylabel(r"Surface density [g/cm$^2$]")
ax.set_ylim(bottom=0)
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, ds)
