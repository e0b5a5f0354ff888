"""Fig. 6: accretion rate [Mjup/yr] of the planet vs time, fixed-mass and growing-mass models."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
dss = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for ds, label in zip(dss, ["fixed mass", "growing mass"]):
    t, rate = plotlib.smooth_rate(ds["time"].values, ds["accretion_rate"][:, 0].values)
    ax.plot(t, rate, label=label, drawstyle="steps-mid")
ax.set_yscale("log")
ax.set_xlabel("Time [yr]")
ax.set_ylabel(r"Accretion rate [$M_{\rm Jup}$/yr]")
ax.legend(fontsize=8)
fig.tight_layout()
plotlib.save(fig, sm, dss[0])
