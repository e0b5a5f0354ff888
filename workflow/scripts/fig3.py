"""Fig. 3: Sigma(r) after 100 orbits for nu = 1, 2, 4 nu0."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for ds, f in zip(dss, sm.params.nu_factors):
    i = plotlib.nearest(ds["time_profile_orbits"].values, sm.params.time)
    ax.plot(ds["r"], plotlib.profile(ds)[i], label=rf"$\nu$ = {f} $\nu_0$")
ax.set_title(f"after {float(dss[0]['time_profile_orbits'][i]):.3g} orbits")
ax.set_xlabel("Distance to central object [AU]")
ax.set_ylabel(r"Surface density [g/cm$^2$]")
ax.set_xlim(0, 12)
ax.set_ylim(bottom=0)
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, dss[0])
