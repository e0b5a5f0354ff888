"""The MFM hydrodynamics of one evaluation, as `derivs.evaluate` calls it (`mfm_hydro`)."""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..sph.leafpass import every_row
from .passes import N_GRAD, N_LIM, N_SCRATCH, mfm_force, mfm_gradient
from .single import N_SCRATCH32, mfm_force32, mfm_gradient32, operands


@dataclass(frozen=True)
class MfmParams:
    """The `mfm` section in code units (`config.DEFAULTS['mfm']`)."""
    slope_beta: float        # beta of the per-particle slope limiter (`passes.slope_limit`)
    pair_overshoot: float    # overshoot of the pairwise limiter (`passes.pair_limit`)
    exact: bool = False      # the exact isothermal Riemann solver (else HLLC)
    central: bool = False    # faces projected on the pair separation (mfm.faces: central)
    edge_central: bool = False  # faces across a zero-torque edge projected too (mfm.edge_faces: central)
    single: bool = False     # float32 operands in the pair sums (mfm.pair_precision: float32; `single.py`)


@njit(parallel=True, cache=True)
def stress(grad, nu, sigma, out):
    """The Navier-Stokes shear stress tau_i = nu Sigma_i (G + G^T - 2/3 tr G I) of the matrix
    velocity gradient G_i (rows 2-5 of grad: G^xx, G^xy, G^yx, G^yy), as (n, 3) xx, xy, yy
    into out: the stress of `physics.viscosity.shear_tensor` (the study's physics, with its 2/3)
    from the linearly exact gradient."""
    for i in prange(sigma.size):
        gxx = grad[2, i]
        gxy = grad[3, i]
        gyx = grad[4, i]
        gyy = grad[5, i]
        trace = gxx + gyy
        c = nu * sigma[i]
        out[i, 0] = c * (2.0 * gxx - 2.0 / 3.0 * trace)
        out[i, 1] = c * (gxy + gyx)
        out[i, 2] = c * (2.0 * gyy - 2.0 / 3.0 * trace)
    return out


def mfm_hydro(params, x, y, vx, vy, m, sigma, h, cs, nb, need, force_rows, ws, timer, ax, ay, stress_w=None,
              read=None):
    """The gradient pass (rows `need`, None: all), the stress and the force pass (rows
    `force_rows`) into ax, ay; stress_w: the per-particle weights of the viscous flux
    (`passes.mfm_force`; None: all 1). With params.mfm.single the float32 passes (`single.py`)
    on float32 copies of the operands of the leaves `read` (`single.operands`,
    `sph.single.read_leaves`; None: every leaf). Returns (div, n_nb, tau (n, 3) or (1, 3) zeros without shear, gradv (4, n) the
    unlimited velocity gradient, vsig)."""
    n = x.size
    mp = params.mfm
    wendland = True if params.wendland else None
    grads = (ws.array("mfm_omega", n), ws.array("mfm_binv", 3 * n).reshape(3, n),
             ws.array("mfm_grad", N_GRAD * n).reshape(N_GRAD, n), ws.array("mfm_alpha", N_LIM * n).reshape(N_LIM, n),
             ws.array("div", n), ws.array("n_nb", n, dtype=np.int32))
    if mp.single:
        px, py, lo, pvx, pvy, psig, ph = timer("mfm_operands", operands, ws, read, x, y, vx, vy, sigma, h)
        omega, binv, grad, alpha, div, n_nb = timer("mfm_gradient", mfm_gradient32, px, py, lo, pvx, pvy, psig, ph,
                                                    nb.runs, mp.slope_beta, every_row(need, n, ws), out=grads,
                                                    wendland=wendland)
    else:
        omega, binv, grad, alpha, div, n_nb = timer("mfm_gradient", mfm_gradient, x, y, vx, vy, sigma, h, nb.runs,
                                                    mp.slope_beta, every_row(need, n, ws), out=grads,
                                                    wendland=wendland)
    if need is not None:
        div[need == 0] = 0.0
    want_shear = params.nu > 0.0
    tau = ws.array("tau", n if want_shear else 1, (3,))
    if want_shear:
        timer("stress", stress, grad, params.nu, sigma, tau)
    else:
        tau[:] = 0.0
    options = dict(wendland=wendland, exact=True if mp.exact else None, central=True if mp.central else None,
                   stress_w=stress_w if want_shear or mp.edge_central else None,
                   edge_central=True if mp.edge_central and stress_w is not None else None)
    if mp.single:
        ax, ay, vsig = timer("mfm_force", mfm_force32, px, py, lo, pvx, pvy, m, psig, ph, cs, binv, grad, alpha, tau,
                             nb.runs, mp.pair_overshoot, want_shear, every_row(force_rows, n, ws),
                             out=(ax, ay, ws.array("vsig", n),
                                  ws.array("mfm_scratch32", N_SCRATCH32 * n, dtype=np.float32).reshape(N_SCRATCH32, n)),
                             read=read, **options)
    else:
        ax, ay, vsig = timer("mfm_force", mfm_force, x, y, vx, vy, m, sigma, h, cs, binv, grad, alpha, tau, nb.runs,
                             mp.pair_overshoot, want_shear, every_row(force_rows, n, ws),
                             out=(ax, ay, ws.array("vsig", n),
                                  ws.array("mfm_lgrad", N_SCRATCH * n).reshape(N_SCRATCH, n)), **options)
    return div, n_nb, tau, grad[2:], vsig
