"""The face-on maps of Figs. 1 and 4 (workflow/scripts/plotlib.py), on a synthetic collected
dataset (no simulation): the star at the centre, the Roche circle at the planet with the code's
(Eggleton) radius, a log colour scale; and fig1.py / fig4.py drawing from such files."""
import runpy
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "workflow/scripts"
sys.path.insert(0, str(SCRIPTS))
import plotlib  # noqa: E402

sys.path.pop(0)

STAR = (0.3, -0.2)            # the star in the inertial frame of the map [AU]
A, PHI_P = 5.2, np.pi / 3     # the planet relative to the star [AU, rad]


def synthetic(h_over_r=0.05, n_pix=160, r_out=10.0):
    """A collected file's variables as the figures read them: one map of a disc Sigma ~ r^-3/4
    (2-8 AU around the star, zero elsewhere) on the inertial pixel grid, the star off the origin,
    a 1 Mjup planet at 5.2 AU from it."""
    half = r_out
    c = np.linspace(-half, half, n_pix + 1)
    c = 0.5 * (c[1:] + c[:-1])
    xx, yy = np.meshgrid(c, c)
    rs = np.hypot(xx - STAR[0], yy - STAR[1])
    sig = np.where((rs > 2.0) & (rs < 8.0), 100.0 * (rs / 5.2) ** -0.75, 0.0)
    xp, yp = A * np.cos(PHI_P), A * np.sin(PHI_P)
    cfg = {"star_mass": 1.0, "eos": {"h_over_r": h_over_r}, "disc": {"r_in": 2.0, "r_out": r_out}}
    t = np.array([0.0, 118.6])
    return xr.Dataset(
        {
            "time_map": ("time_map", [118.6]),
            "time_map_orbits": ("time_map", [10.0]),
            "sigma_map": (("time_map", "y", "x"), sig[None]),
            "star_x": ("time", [0.0, STAR[0]]),
            "star_y": ("time", [0.0, STAR[1]]),
            "x_planet": (("time", "planet"), np.array([[A], [xp]])),
            "y_planet": (("time", "planet"), np.array([[0.0], [yp]])),
            "r_planet": (("time", "planet"), np.array([[A], [A]])),
            "mass": (("time", "planet"), np.array([[1.0], [1.0]])),
        },
        coords={"x": c, "y": c, "time": t},
        attrs={"config": yaml.safe_dump(cfg), "sphcore_version": "test"},
    )


def test_face_on_panel_star_at_centre_roche_circle_log_norm():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    mesh = plotlib.face_on_panel(ax, fig, synthetic(), 10.0)
    assert isinstance(mesh.norm, LogNorm)
    assert ax.get_aspect() == 1.0
    # the disc (an annulus around the star) is centred on (0, 0) of the axes
    xy = mesh.get_coordinates()
    xc = 0.25 * (xy[:-1, :-1] + xy[1:, :-1] + xy[:-1, 1:] + xy[1:, 1:])
    filled = ~np.ma.getmaskarray(np.ma.masked_invalid(mesh.get_array())).reshape(xc.shape[:2])
    centroid = xc[filled].mean(axis=0)
    assert np.allclose(centroid, 0.0, atol=0.02), centroid
    for lim in (ax.get_xlim(), ax.get_ylim()):           # the frame is centred on the star too
        assert lim[0] == pytest.approx(-lim[1]) and lim[1] >= 10.0
    star = [ln for ln in ax.lines if ln.get_gid() == "star"]
    assert len(star) == 1 and np.allclose(star[0].get_xydata(), [[0.0, 0.0]])
    # the Roche lobe: a circle at the planet (relative to the star) of the Eggleton radius
    lobes = [p for p in ax.patches if isinstance(p, Circle) and p.get_gid() == "roche0"]
    assert len(lobes) == 1
    assert np.allclose(lobes[0].center, (A * np.cos(PHI_P), A * np.sin(PHI_P)))
    assert lobes[0].radius == pytest.approx(0.248, abs=5e-4)        # 0.0476 a for 1 Mjup at 5.2 AU
    assert "g/cm" in fig.axes[-1].get_ylabel()                       # the colour bar, with units
    plt.close(fig)


@pytest.mark.parametrize("fig, n_in", [("fig1", 1), ("fig4", 3)])
def test_fig1_and_fig4_scripts_draw_from_collected_files(tmp_path, fig, n_in):
    inputs = []
    for k, h in enumerate([0.1, 0.05, 0.025][:n_in]):
        inputs.append(str(tmp_path / f"run{k}.nc"))
        synthetic(h).to_netcdf(inputs[-1])
    params = types.SimpleNamespace(time=10.0, h_values=[0.1, 0.05, 0.025], profile="test")
    sm = types.SimpleNamespace(input=inputs, output=[str(tmp_path / f"{fig}.png")], log=[str(tmp_path / "log")],
                               params=params, rule=fig, scriptdir=str(SCRIPTS))
    stdout, stderr = sys.stdout, sys.stderr
    try:
        runpy.run_path(str(SCRIPTS / f"{fig}.py"), init_globals={"snakemake": sm})
    finally:
        sys.stdout, sys.stderr = stdout, stderr
    assert (tmp_path / f"{fig}.png").stat().st_size > 5000
