"""The torque that the damping zones' targets exert on the disc, from one restart file: with the
target interpolated linearly in v_phi and in v_phi / v_K (disc.damping_interpolation), beside
the viscous couple 3 pi nu Sigma r^2 Omega (docs/stability.md, "The zones' target between its bins").

    python studies/zone_torque.py RESTART.nc

The torque is the zones' own kernel (`damping.damp_zones`) over a short interval dt on a copy of
the state, dL_z/dt = sum m (x dvy - y dvx) / dt, with the mean-target tables built as the run
builds them (bins of a quarter of the median h, the disc's own particles). Code units (G = 1, AU,
Msun, yr / 2 pi); the couple with the run's nu at three radii inside and just outside the inner
zone and inside the outer one.
"""
import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sphcore.config import validate  # noqa: E402
from sphcore.params import RunParams  # noqa: E402
from sphcore.physics.damping import bin_means, damp_zones  # noqa: E402
from sphcore.units import nu_cgs_to_code  # noqa: E402


def zone_torques(ds, dt=1e-4):
    """{interpolation: (dL/dt inner zone, dL/dt outer zone)} and the config of the restart."""
    cfg = validate(yaml.safe_load(ds.attrs["config"]))
    d = cfg["disc"]
    damping = RunParams.from_config(cfg).damping
    own = ds.gas_buffer.values == 0
    x, y, vx, vy, m, h = (ds[f"gas_{k}"].values[own] for k in ("x", "y", "vx", "vy", "m", "h"))
    x0, y0, m_star = float(ds.body_x[0]), float(ds.body_y[0]), float(ds.body_m[0])
    dx, dy = x - x0, y - y0
    out = {}
    for name, keplerian in (("linear", False), ("keplerian", True)):
        tab_r, tab_v, tab_vr = bin_means(dx, dy, vx, vy, m, h, damping, m_star if keplerian else None)
        rates = []
        for w_in, w_out in ((d["damping_in"], 0.0), (0.0, d["damping_out"])):
            ux, uy = vx.copy(), vy.copy()
            damp_zones(x, y, ux, uy, x0, y0, m_star, d["r_in"], w_in, d["r_out"], w_out, tab_r, tab_v, dt,
                       d["damping_time"], tab_vr, keplerian)
            rates.append(float(np.sum(m * (dx * (uy - vy) - dy * (ux - vx)))) / dt)
        out[name] = rates
    return out, cfg, (np.hypot(dx, dy), m, m_star)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("restart")
    args = ap.parse_args()
    with xr.open_dataset(args.restart) as ds:
        torques, cfg, (r, m, m_star) = zone_torques(ds)
        t = float(ds.attrs["t"]) / float(ds.attrs["time_unit_code"])
    d = cfg["disc"]
    nu = nu_cgs_to_code(cfg["viscosity"]["nu"])
    print(f"{args.restart}: t = {t:.1f} {cfg['output']['time_unit']}, zones {d['damping_in']:g} / "
          f"{d['damping_out']:g} AU, run's interpolation {d['damping_interpolation']}")
    for name, (t_in, t_out) in torques.items():
        print(f"  target {name:9s}: dL_z/dt into the inner zone {t_in:+.3e}, the outer zone {t_out:+.3e}")
    for rc in (d["r_in"] + 0.5 * d["damping_in"], d["r_in"] + d["damping_in"], d["r_out"] - 0.5 * d["damping_out"]):
        sel = np.abs(r - rc) < 0.1
        sigma = m[sel].sum() / (np.pi * ((rc + 0.1) ** 2 - (rc - 0.1) ** 2))
        couple = 3 * np.pi * nu * sigma * rc ** 2 * np.sqrt(m_star / rc ** 3)
        print(f"  viscous couple 3 pi nu Sigma r^2 Omega at {rc:.2f} AU: {couple:.3e}")


if __name__ == "__main__":
    main()
