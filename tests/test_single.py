"""The float32 pair arithmetic of the SPH passes (`sph.pair_precision: float32`, `sph/single.py`)
against the float64 passes on the same particles.

Why: the float32 passes must give the float64 sums to float32's precision, not to that of the
positions: a float32 position keeps 6e-8 of |x|, far less than the pair needs where |x| >> h,
which the split positions (x = hi + lo) restore.
"""
import numpy as np

from sphcore.physics.viscosity import ViscositySwitches, shear_tensor
from sphcore.sph import corrections, leafpass, passes, single
from sphcore.sph.neighbours import morton_order
from sphcore.workspace import Workspace
from test_leafpass import _particles   # a Keplerian disc of 3000 particles with h varying 2x

RAV = ViscositySwitches(shear=True, bulk=True, bulk_f=0.5, xsph=True, xsph_x=0.5, rav=True)


def _passes(x, y, vx, vy, m, h, f32):
    """Density, gradient (with the correction matrix) and force (shear, bulk, reconstructed-jump
    viscosity) in float64, or with f32 on the float32 copies of `single`."""
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    ws = Workspace()
    lo = None
    px, py, pvx, pvy, pm, ph = x, y, vx, vy, m, h
    if f32:
        px, py, lo = single.positions(ws, x, y)
        pvx, pvy, pm, ph = (single.single(ws, k, a) for k, a in (("vx", vx), ("vy", vy), ("m", m), ("h", h)))
    sigma = passes.leaf_density(px, py, pm, ph, nb.runs, lo=lo)
    psig = single.single(ws, "sigma", sigma) if f32 else sigma
    cmat = np.zeros((x.size, 3))
    ds, div, vgrad, xsph, _ = passes.leaf_gradient(px, py, pvx, pvy, pm, psig, ph, nb.runs, True, True, cmat=cmat,
                                                   lo=lo)
    tau = shear_tensor(vgrad, 1e-5, sigma)
    cs = 0.05 / np.sqrt(np.hypot(x, y))
    gradv = corrections.corrected_gradient(vgrad, cmat)
    if f32:
        div, cs32, gradv = single.single(ws, "div", div), single.single(ws, "cs", cs), single.single(ws, "gradv", gradv)
    else:
        cs32 = cs
    ax, ay, vsig = passes.leaf_force(px, py, pvx, pvy, pm, psig, ph, cs * cs * sigma, div, tau, cs32, nb.runs, RAV,
                                     gradv=gradv, lo=lo)
    return dict(sigma=sigma, ds=ds, vgrad=vgrad, xsph=xsph, ax=ax, ay=ay, vsig=vsig)


def _err(a, b):
    """Largest difference over the rms of the float64 field."""
    return np.max(np.abs(a - b)) / np.sqrt(np.mean(a ** 2))


def test_float32_pair_sums_match_float64():
    """Measured on this disc (the largest difference over the rms): Sigma 2.9e-7, the continuity
    rate 1.8e-6, the velocity gradient 3.3e-6, XSPH 1.1e-6, the hydrodynamic acceleration
    9.8e-6 / 4.0e-6 (x / y) and the signal speed 8.5e-7. The bounds are ~10x that: float32's
    6e-8 per operation, grown by the ~100-term sums and by the cancellation in the continuity
    rate (div v of a shear flow is a small difference of large terms) and in the pressure force."""
    parts = _particles()
    a, b = _passes(*parts, f32=False), _passes(*parts, f32=True)
    bounds = {"sigma": 3e-6, "ds": 2e-5, "vgrad": 3e-5, "xsph": 1e-5, "ax": 1e-4, "ay": 1e-4, "vsig": 1e-5}
    errors = {k: _err(a[k], b[k]) for k in bounds}
    assert all(errors[k] < bounds[k] for k in bounds), errors
    assert all(v.dtype == np.float64 for v in b.values())


def test_split_positions_keep_the_pair_precision_far_from_the_origin():
    """A jittered lattice of spacing 1e-3 at (4000, 3000): float32 positions alone are rounded
    to 2.4e-4, a quarter of the spacing, and Sigma is off by 4 % of its rms (measured); with the
    split positions Sigma agrees with float64 to 2.1e-7 of its rms (measured), as at the origin,
    bounded here by 1e-6."""
    rng = np.random.default_rng(5)
    g = np.arange(40) * 1e-3
    x0, y0 = np.meshgrid(g, g)
    x = 4000.0 + x0.ravel() + 2e-4 * rng.standard_normal(x0.size)
    y = 3000.0 + y0.ravel() + 2e-4 * rng.standard_normal(x0.size)
    order = morton_order(x, y)
    x, y = x[order], y[order]
    m = np.full(x.size, 1e-6)
    h = np.full(x.size, 2.5e-3)
    nb = leafpass.leaf_neighbours(x, y, h, leafpass.leaf_candidates(x, y, h))
    exact = passes.leaf_density(x, y, m, h, nb.runs)
    ws = Workspace()
    hx, hy, lo = single.positions(ws, x, y)
    m32, h32 = single.single(ws, "m", m), single.single(ws, "h", h)
    split = passes.leaf_density(hx, hy, m32, h32, nb.runs, lo=lo)
    rounded = passes.leaf_density(hx, hy, m32, h32, nb.runs)
    assert _err(exact, split) < 1e-6
    assert _err(exact, rounded) > 1e-2
