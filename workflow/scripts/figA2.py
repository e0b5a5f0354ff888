"""Fig. A.2: viscous ring Sigma(R) [M/R0^2] at t = 0, 3e5, 6e5 s: physical + bulk viscosity + XSPH, analytic solutions dotted."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
import plotlib  # noqa: E402

plotlib.ring_figure(snakemake, analytic=snakemake.params.analytic)  # noqa: F821
