"""Fig. 5: radial distance of the released planet vs time, fixed-mass and growing-mass models."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for ds, label in zip(dss, ["fixed mass", "growing mass"]):
    ax.plot(ds["time"], ds["r_planet"][:, 0], label=label, lw=0.8)
t = dss[0]["time"].values
nu_au2_yr = sm.params.nu0 / (1.495978707e13 ** 2) * 3.15576e7
r0 = float(dss[0]["r_planet"][0, 0])
ax.plot(t, r0 - 1.5 * nu_au2_yr / r0 * t, "k:", lw=0.8, label=r"type II, $3\nu_0/(2r)$")
ax.set_xlabel("Time [yr]")
ax.set_ylabel("Distance to central object [AU]")
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, dss[0])
