"""The viscous terms and their switches: one record for every pass (paper Sects. 2.2-2.4).

`ViscositySwitches` is what the SPH passes read about viscosity (a namedtuple, so numba passes
it into compiled code as one argument); `switches_from_config` builds it once from the
`viscosity` section. A term whose flag is False adds nothing (the production pair loops add the
stress and bulk terms with a zero factor, so that they test no switch inside the loop). The
pair sums themselves live in the leaf passes (`sph/leafpass.py`, production) and in the
list-based reference (`sph/reference.py`); this module holds the per-particle parts:

- Flebbe et al. (1994) shear stress tau_i = nu Sigma_i s_i (eqs. 16-18), `shear_tensor`;
- the XSPH drift correction x * sum_j 2 m_j/(Sigma_i + Sigma_j) (v_j - v_i) W_ij (eq. 22),
  `xsph_velocity`;
- the artificial bulk viscosity (eqs. 19-21) and the Monaghan-Gingold viscosity (comparison
  runs, Fig. A.5) are pair terms only (`leaf_force`).
"""
from collections import namedtuple

from numba import njit, prange
import numpy as np

from ..pointwise import scale_column
from ..sph.leafpass import every_leaf
from ..sph.neighbours import LEAF

# field: (default: every term off, comment); ViscositySwitches() is the inviscid pressure-only scheme
_FIELDS = {
    "shear": (False, "Flebbe shear stress with constant nu (nu > 0)"),
    "bulk": (False, "the paper's artificial bulk viscosity"),
    "bulk_f": (0.5, "its coefficient f (eq. 20)"),
    "xsph": (False, "XSPH drift correction"),
    "xsph_x": (0.5, "its coefficient x (eq. 22)"),
    "mg": (False, "Monaghan-Gingold artificial viscosity"),
    "mg_alpha": (0.0, "its alpha"),
    "mg_beta": (1.0, "its beta"),
    "pairwise": (False, "a central pairwise shear viscosity with the same nu in place of Flebbe's stress"),
    "rav": (False, "artificial viscosity on reconstructed velocity jumps (Rosswog 2015)"),
    "rav_alpha": (1.0, "its alpha"),
    "rav_beta": (2.0, "its beta"),
    "rav_limiter": (1, "slope limiter of the reconstruction: 0 none, 1 van Leer, 2 minmod"),
    "rav_eta_crit": (0.0, "r_ij/h_ij below which the reconstruction fades out; 0: off"),
}
ViscositySwitches = namedtuple("ViscositySwitches", tuple(_FIELDS), defaults=tuple(v[0] for v in _FIELDS.values()))

RAV_LIMITERS = {"none": 0, "vanleer": 1, "minmod": 2}

# the flags of the pair terms of the force pass, with the names a failure report gives them
# (each can be evaluated alone, `failure.term_report`); pressure and gravity are always on
FORCE_TERMS = {"shear": "shear", "bulk": "bulk", "mg": "MG", "pairwise": "pairwise shear", "rav": "RAV"}


def switches_from_config(vis: dict, nu: float) -> ViscositySwitches:
    """The record for the `viscosity` section of the parameters, nu in code units."""
    pairwise = bool(nu > 0.0 and vis["shear_form"] == "pairwise")
    return ViscositySwitches(shear=bool(nu > 0.0 and not pairwise), bulk=bool(vis["bulk"] and vis["bulk_f"] > 0.0),
                             bulk_f=float(vis["bulk_f"]), xsph=bool(vis["xsph"] and vis["xsph_x"] > 0.0),
                             xsph_x=float(vis["xsph_x"]),
                             mg=bool(vis["mg"] and (vis["mg_alpha"] > 0.0 or vis["mg_beta"] > 0.0)),
                             mg_alpha=float(vis["mg_alpha"]), mg_beta=float(vis["mg_beta"]), pairwise=pairwise,
                             rav=bool(vis["rav"] and (vis["rav_alpha"] > 0.0 or vis["rav_beta"] > 0.0)),
                             rav_alpha=float(vis["rav_alpha"]), rav_beta=float(vis["rav_beta"]),
                             rav_limiter=RAV_LIMITERS[vis["rav_limiter"]], rav_eta_crit=float(vis["rav_eta_crit"]))


def only(visc: ViscositySwitches, term) -> ViscositySwitches:
    """The record with every force term off but `term` (None: all off)."""
    return visc._replace(**{t: (t == term) and getattr(visc, t) for t in FORCE_TERMS})


def needs_velocity_gradient(visc: ViscositySwitches) -> bool:
    """Does a term need the velocity-gradient tensor of the gradient pass?"""
    return visc.shear or visc.rav


def shear_tensor(vgrad, nu, sigma, out=None, leaves=None):
    """tau_i^{ab} = nu Sigma_i s_i^{ab}, s^{ab} = V^{ab} + V^{ba} - (2/3) delta^{ab} V^{cc} (eq. 17).

    Returned as (n, 3): xx, xy, yy components (symmetric); the 3D factor 2/3 is kept as the
    paper does. Into out ((n, 3)) if given; leaves (uint8 per leaf of LEAF particles): only
    those leaves' rows (`leafpass.every_leaf`).
    """
    n = sigma.size
    return _shear_tensor(vgrad, float(nu), sigma, np.empty((n, 3)) if out is None else out, every_leaf(leaves, n))


@njit(parallel=True, cache=True)
def _shear_tensor(vgrad, nu, sigma, tau, leaves):
    """The work of `shear_tensor`, every argument given."""
    n = sigma.size
    for leaf in prange(leaves.size):
        if leaves[leaf] == 0:
            continue
        for i in range(leaf * LEAF, min(n, (leaf + 1) * LEAF)):
            trace = vgrad[i, 0, 0] + vgrad[i, 1, 1]
            c = nu * sigma[i]
            tau[i, 0] = c * (2.0 * vgrad[i, 0, 0] - 2.0 / 3.0 * trace)
            tau[i, 1] = c * (vgrad[i, 0, 1] + vgrad[i, 1, 0])
            tau[i, 2] = c * (2.0 * vgrad[i, 1, 1] - 2.0 / 3.0 * trace)
    return tau


def xsph_velocity(visc: ViscositySwitches, xsph, into):
    """The XSPH drift correction (eq. 22) from the gradient pass's sums xsph (n, 2): x * xsph,
    or zeros without XSPH; into `into` (two arrays of n)."""
    xs, ys = into
    if visc.xsph:
        return scale_column(xsph, 0, visc.xsph_x, xs), scale_column(xsph, 1, visc.xsph_x, ys)
    xs[:] = 0.0
    ys[:] = 0.0
    return xs, ys
