"""Fig. 1: the reference model after 10 orbits face-on (x, y in AU, star at the centre), log
greyscale surface density, the planet's Roche lobe as a red circle."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import matplotlib.pyplot as plt  # noqa: E402
import plotlib  # noqa: E402

sm = snakemake  # noqa: F821
(ds,) = plotlib.setup(sm)
fig, ax = plt.subplots(figsize=(6.4, 5.4))
i = plotlib.nearest(ds["time_map_orbits"].values, sm.params.time)
plotlib.face_on_panel(ax, fig, ds, sm.params.time,
                      f"reference model after {float(ds['time_map_orbits'][i]):.3g} orbits")
fig.tight_layout()
plotlib.save(fig, sm, ds)
