"""One evaluation of every time derivative, for both integrators.

`evaluate(params, gas, bodies, vx, vy, sigma, ws, active=None, timer=direct, sort=True)` computes,
at the current positions, with velocities (vx, vy) and densities sigma (the integrator's predictions):

1. the Hilbert reordering of the particles, when `sort` asks for it (`Simulation.evaluate`: at
   every sph.sort_every-th evaluation with global steps) and every row is evaluated (during a
   cycle of individual steps the order stays fixed);
2. h from Sigma (N_nb neighbours inside 2h), with summation density Sigma and then h again;
3. the gradient pass: continuity rate, velocity divergence, velocity gradient (for the shear
   stress), XSPH sums, neighbour counts;
4. c_s and p (locally isothermal), the shear stress, and the force pass: pressure + the viscous
   terms of the switch record (`physics/viscosity.py`), plus the star's and planets' gravity;
5. the bodies' accelerations (mutual, and from the gas for free bodies).

It writes gas.h (and gas.sigma with summation) and the derivative fields gas.ax, ay, dsigma,
xsph_x, xsph_y, and returns a `Derivs` with the rest. With `active` (a bool mask: individual
steps), forces are computed for the active rows only, and Sigma, h, the divergence, the stress
and the pressure for the rows an active particle needs (its neighbours, `needed_rows_box`);
the derivative fields change on the active rows only. Held particles (`physics/buffers.py`) enter
every sum as neighbours, but their own force row is not evaluated (their hydrodynamic
acceleration is 0: they follow their orbits), nor their density row (their Sigma is reset to
the held value, `hold_sigma`), and their gradient row only where a disc particle whose force is
evaluated needs their divergence or stress (the neighbours of the disc's force rows): a held
particle with no such disc particle within r_ij < h_i + h_j (`neighbour_rows`) costs no density
or gradient row (only its leaf's share of the candidate walks and flags). Their dsigma and
XSPH are 0. The disc's rows see the same neighbours, flags and sums in the same order as with
every held row evaluated, so they are bitwise the same (tests/test_held_annuli.py); the
candidate walks still cover the held particles' leaves, since the neighbour rung floor of the
individual steps (`Hierarchical._floor`) reads their candidate lists.

With `mfm.enabled` (params.mfm, `scheme: mfm`) steps 3-4 are the meshless finite-mass passes
instead (`mfm/hydro.mfm_hydro`: matrix gradients with slope limiters, then the face fluxes of
pressure and shear stress; docs/physics.md "Meshless finite mass"), on the same rows, neighbour
flags and density; dsigma is -Sigma div v of the matrix gradient, XSPH is 0.

`timer`: None, or a callable timer(name, f, *args, **kwargs) through which every pass is
called (per-pass timing, `benchmarks/step.py`).
"""
import numpy as np

from .physics.buffers import hold_sigma, stress_weights
from .physics.eos import isothermal
from .physics.gravity import body_accelerations, gas_accel_from_bodies, star_acceleration
from .physics.sinks import roche_radii
from .physics.viscosity import needs_velocity_gradient, shear_tensor, xsph_velocity
from .mfm.hydro import mfm_hydro
from .pointwise import merge_rows, smoothing_length, zero_unless
from .sph.leafpass import (SLACK, active_leaves, every_row, leaf_candidates, leaf_neighbours, reuse_candidates,
                            walked_leaves)
from .sph.corrections import corrected_gradient, inverse_moments
from .sph.passes import leaf_density, leaf_force, leaf_gradient
from .sph.neighbours import LEAF, tree_size
from .sph import single
from .sph.rows import needed_rows_box, neighbour_rows
from .state import Derivs


def direct(name, f, *args, **kwargs):
    """The default `timer`: just the call."""
    return f(*args, **kwargs)


def candidates(rows, x, y, h, slack, ws, timer=direct):
    """`leaf_candidates` for an evaluation: every leaf when every row is evaluated (rows None);
    else only the leaves within reach of a leaf with an active particle (a walk of the active
    leaves gives them, a second walk their candidates), which hold every row the passes evaluate
    for the active particles and every neighbour whose wake-up they decide."""
    if rows is None:
        return timer("leaf_candidates", leaf_candidates, x, y, h, slack, ws=ws)
    n_leaf = tree_size(x.size)[0]
    first = leaf_candidates(x, y, h, slack, active_leaves(rows, LEAF, ws.array("leaves_active", n_leaf, dtype=np.uint8)),
                            ws=ws)
    walked = walked_leaves(rows, first[0], first[1], LEAF, ws.array("leaves_walked", n_leaf, dtype=np.uint8))
    return leaf_candidates(x, y, h, slack, walked, ws=ws, built=True)   # the first walk's tree


def gradient_buffers(ws, dsigma, want_gradient, want_xsph, vol_dtype=np.float64):
    """The `out` of `leaf_gradient` in the workspace, with dsigma the continuity rate's array:
    (dsigma, div, vgrad, xsph, n_nb, vol); vgrad (xsph) of one row when not wanted; vol of
    vol_dtype, the pair precision (that of the h the pass gets)."""
    n = dsigma.size
    return (dsigma, ws.array("div", n), ws.array("vgrad", n if want_gradient else 1, (2, 2)),
            ws.array("xsph", n if want_xsph else 1, (2,)), ws.array("n_nb", n, dtype=np.int32),
            ws.array("vol", n, dtype=vol_dtype))


def read_leaves(ws, full, cand):
    """The leaves whose particles the pair passes can read with candidates cand
    (`single.read_leaves`; a few active particles read a few), None for every leaf (full)."""
    if full:
        return None
    return single.read_leaves(cand[0], cand[1], ws.array("read_leaves", cand[0].size - 1, dtype=np.uint8))


def operands(params, ws, read):
    """The pair passes' operands (`single.Operands`): float64, or with params.single float32
    copies, of every particle (read None) or of the leaves read (`read_leaves`)."""
    return single.Operands(params.single, ws, read)


def force_options(params, gradv, tinv, operand=None):
    """The keyword arguments of `leaf_force` beyond the switch record: the kernel (compile-time:
    None is M4), the linearly exact velocity gradient for the reconstructed-jump viscosity, the
    nu of the pairwise shear form, the inverse moment matrices of the IAD0 pressure gradient
    (None: off). operand: the `single.Operands` of the pass (None: the float64 arrays as given)."""
    visc = params.visc
    if operand is None:
        def operand(key, a):
            return a
    return {"wendland": True if params.wendland else None,
            "gradv": operand("gradv", gradv) if visc.rav else None,
            "pair_nu": params.nu if visc.pairwise else None,
            "tinv": operand("tinv", tinv) if params.iad else None,
            "rav_eta_crit": visc.rav_eta_crit if visc.rav and visc.rav_eta_crit > 0.0 else None}


def evaluate(params, gas, bodies, vx, vy, sigma, ws, active=None, timer=direct, sort=True, held_forces=False):
    """All time derivatives (module docstring); returns the `Derivs`. sort: a full evaluation
    first sorts the particles along the Hilbert curve (`Gas.reorder`). held_forces: the held
    particles' force rows too (a diagnostic, not for a run: the hydrodynamic force the disc and
    the annuli exert on them, so that the torques of all pairs cancel in a sum over a region)."""
    visc = params.visc
    wendland = True if params.wendland else None   # the passes' compile-time kernel choice
    full = active is None or bool(active.all())
    if full and sort:
        vx, vy, sigma = timer("reorder", gas.reorder, ws, vx, vy, sigma)
    rows = None if full else active.view(np.uint8)
    x, y, m = gas.x, gas.y, gas.m
    n = x.size
    if gas.buffer is not None:   # the held annuli keep their initial Sigma (`physics/buffers.py`)
        hold_sigma(gas, sigma)
    # the new values of the fields: into their own arrays when every row is new, else into
    # scratch that is merged into them for the active rows
    into = (lambda key: gas.output(key, ws)) if full else (lambda key: ws.array("blk_" + key, n))
    own = force_rows = None
    if gas.buffer is not None:   # the disc's own particles, and the rows whose forces are wanted
        own = np.less(gas.buffer, 1, out=ws.array("own_rows", n, dtype=np.uint8))
        force_rows = own if rows is None else np.logical_and(own, rows, out=ws.array("force_rows", n, dtype=np.uint8))
        if held_forces:
            force_rows = np.ones(n, dtype=np.uint8) if rows is None else rows
    h = smoothing_length(m, sigma, params.n_neighbours, params.h_max,
                         ws.array("h_first", n) if params.summation else gas.output("h", ws))
    need = None
    operand = None   # the pair operands (`operands`), kept from the density pass while its candidates hold
    if params.summation:
        cand = candidates(rows, x, y, h, SLACK, ws, timer)
        # Sigma of the neighbours of active particles, with a margin for the growth of h
        if not full:
            need = timer("needed_rows_box", needed_rows_box, rows, x, y, h, *cand, LEAF, 1.0 + SLACK,
                         ws.array("need", n, dtype=np.uint8))
        if own is not None:   # no density row of a held particle: its Sigma is reset below
            need = own if need is None else np.logical_and(need, own, out=need)
        nb = timer("leaf_neighbours", leaf_neighbours, x, y, h, cand, need, ws, False)
        read = read_leaves(ws, full, cand)
        operand = operands(params, ws, read)
        (px, py, lo), pm = operand.positions(x, y), operand("m", m)
        sig_new = timer("leaf_density", leaf_density, px, py, pm, operand("h", h), nb.runs, every_row(need, n, ws),
                        out=into("sigma") if full else ws.array("sig_new", n), wendland=wendland, lo=lo)
        if full:
            sigma = sig_new
        else:   # sigma = where(need, sig_new, sigma), in sigma's array (gas.sigma in summation)
            merge_rows(sigma, sig_new, need, read)
        if gas.buffer is not None:   # the held annuli keep their initial Sigma (`physics/buffers.py`)
            hold_sigma(gas, sigma)
        h_old = h
        h = smoothing_length(m, sigma, params.n_neighbours, params.h_max, gas.output("h", ws))
        cand_walk = cand[0]
        cand = reuse_candidates(cand, x, y, h_old, h, SLACK, ws)
        if not full and own is None and cand[0] is not cand_walk:   # h grew by more than SLACK: a new walk
            need = timer("needed_rows_box", needed_rows_box, rows, x, y, h, *cand, LEAF, 1.0,
                         ws.array("need", n, dtype=np.uint8))
        gas.sigma = sigma
    else:
        cand = candidates(rows, x, y, h, 0.0, ws, timer)
        if not full and own is None:
            need = timer("needed_rows_box", needed_rows_box, rows, x, y, h, *cand, LEAF, 1.0,
                         ws.array("need", n, dtype=np.uint8))
    gas.h = h
    if own is not None:   # flags for the rows near the force rows (their leaves' boxes), then the gradient
        # rows: the force rows' neighbours only (module docstring)
        need = timer("needed_rows_box", needed_rows_box, force_rows, x, y, h, *cand, LEAF, 1.0,
                     ws.array("need", n, dtype=np.uint8))
    read = read_leaves(ws, full, cand)   # the leaves the pair sums of these candidates can read
    nb = timer("leaf_neighbours", leaf_neighbours, x, y, h, cand, need, ws, True, read)   # one test for both passes
    if own is not None:
        need = timer("neighbour_rows", neighbour_rows, force_rows, x, y, h, *nb[:3], LEAF,
                     ws.array("need_exact", n, dtype=np.uint8))
    if params.mfm is not None:   # the MFM scheme family in place of the SPH gradient and force passes
        return _finish(params, gas, bodies, vx, vy, sigma, ws, active, timer, full, rows, into, own, force_rows,
                       need, nb, *_mfm_terms(params, gas, bodies, vx, vy, sigma, ws, timer, into, own,
                                             rows if force_rows is None else force_rows, need, nb, read),
                       held_forces=held_forces)
    want_gradient = needs_velocity_gradient(visc)
    cmat = tmat = None
    if visc.rav:   # the correction matrix of the linearly exact gradient; rows not evaluated: 0
        cmat = ws.array("cmat", n, (3,))
        cmat[:] = 0.0
    if params.iad:   # the moment matrix of the integral approach; rows not evaluated: 0
        tmat = ws.array("tmat", n, (3,))
        tmat[:] = 0.0
    # the pair passes' operands: the float64 arrays, or their float32 copies (`sph/single.py`);
    # positions and masses are those of the density pass unless its candidates were walked again
    if operand is None or cand[0] is not cand_walk:
        operand = operands(params, ws, read)
        (px, py, lo), pm = operand.positions(x, y), operand("m", m)
    pvx, pvy, psig, ph = (operand(key, a) for key, a in (("vx", vx), ("vy", vy), ("sigma", sigma), ("h", h)))
    dsigma, div, vgrad, xsph, n_nb = timer(
        "leaf_gradient", leaf_gradient, px, py, pvx, pvy, pm, psig, ph, nb.runs, want_gradient, visc.xsph,
        every_row(need, n, ws),
        out=gradient_buffers(ws, into("dsigma"), want_gradient, visc.xsph, ph.dtype), wendland=wendland,
        cmat=cmat, tmat=tmat, lo=lo, read=read)
    # the per-particle fields from here on: for the leaves read (a row outside them is read by no sum)
    if need is not None:   # rows outside the support still enter the branch-free force sums (times 0)
        zero_unless(need, div, read)
    if own is not None:   # the held rows' continuity rate: not evaluated, 0 (their XSPH sums are 0)
        zero_unless(own, dsigma, read)
    cs, pressure = isothermal(x, y, bodies.x[0], bodies.y[0], params.cs2_coeff, sigma,
                              (ws.array("cs", n), ws.array("pressure", n)), read)
    if visc.shear:
        tau = timer("shear_tensor", shear_tensor, vgrad, params.nu, sigma, ws.array("tau", n, (3,)), read)
    else:
        tau = ws.array("tau", 1, (3,))
        tau[:] = 0.0
    gradv = corrected_gradient(vgrad, cmat, ws.array("gradv", 4 * n).reshape(4, n), read) if visc.rav else None
    tinv = inverse_moments(tmat, ws.array("tinv", 3 * n).reshape(3, n)) if params.iad else None
    if force_rows is None:   # the held annuli need no force of their own (`physics/buffers.py`)
        force_rows = rows
    ax, ay, vsig = timer("leaf_force", leaf_force, px, py, pvx, pvy, pm, psig, ph, pressure,
                         operand("div", div), tau, operand("cs", cs), nb.runs, visc,
                         every_row(force_rows, n, ws), out=(into("ax"), into("ay"), ws.array("vsig", n),
                                          ws.array("force_scratch", 5 * n, dtype=ph.dtype).reshape(5, n)),
                         lo=lo, read=read, **force_options(params, gradv, tinv, operand))
    xs, ys = xsph_velocity(visc, xsph, (into("xsph_x"), into("xsph_y")))
    return _finish(params, gas, bodies, vx, vy, sigma, ws, active, timer, full, rows, into, own, force_rows, need,
                   nb, ax, ay, dsigma, xs, ys, cs, pressure, div, tau, vsig, n_nb, xsph, gradv, tinv, read,
                   held_forces=held_forces)


def _mfm_terms(params, gas, bodies, vx, vy, sigma, ws, timer, into, own, force_rows, need, nb, read):
    """The hydrodynamic terms of the MFM scheme (`mfm.hydro.mfm_hydro`) in the order of `_finish`'s
    arguments: continuity rate -Sigma div (summation density: used only by the predictions of
    the integrators), no XSPH, no IAD matrices. read: the leaves the pair sums read (the float32
    operands' copies, mfm.pair_precision: float32)."""
    x, y, m, h = gas.x, gas.y, gas.m, gas.h
    n = x.size
    cs, pressure = isothermal(x, y, bodies.x[0], bodies.y[0], params.cs2_coeff, sigma,
                              (ws.array("cs", n), ws.array("pressure", n)))
    ax, ay = into("ax"), into("ay")
    stress_w = None   # zero-torque edges: no viscous flux between the disc and their held annuli
    if params.edges is not None and params.edges.stress_mask:
        stress_w = stress_weights(gas, params.edges, ws.array("stress_w", n))
    div, n_nb, tau, gradv, vsig = mfm_hydro(params, x, y, vx, vy, m, sigma, h, cs, nb, need, force_rows, ws, timer,
                                            ax, ay, stress_w, read)
    dsigma = np.multiply(sigma, div, out=into("dsigma"))
    np.negative(dsigma, out=dsigma)
    if own is not None:   # the held rows' continuity rate: 0
        zero_unless(own, dsigma)
    xsph = ws.array("xsph", 1, (2,))
    xsph[:] = 0.0
    xs, ys = into("xsph_x"), into("xsph_y")
    xs[:] = 0.0
    ys[:] = 0.0
    return ax, ay, dsigma, xs, ys, cs, pressure, div, tau, vsig, n_nb, xsph, gradv, None


def _finish(params, gas, bodies, vx, vy, sigma, ws, active, timer, full, rows, into, own, force_rows, need, nb,
            ax, ay, dsigma, xs, ys, cs, pressure, div, tau, vsig, n_nb, xsph, gradv, tinv, read=None,
            held_forces=False):
    """Gravity of the star and planets on the gas, the new fields into `gas`, the bodies'
    accelerations and the `Derivs` (steps 4-5 of the module docstring, both scheme families);
    read: the leaves the pair sums read (None: every leaf), which hold the rows kept.
    held_forces (a full evaluation): the hydrodynamic torque per unit mass on every row, held
    ones included, x a_y - y a_x about the origin, into Derivs.hydro_torque (output.lz_budget)."""
    x, y, m = gas.x, gas.y, gas.m
    n = x.size
    hydro_torque = x * ay - y * ax if held_forces and full else None
    if force_rows is None:
        force_rows = rows
    if gas.buffer is not None:   # their rows were not evaluated: no hydrodynamic acceleration
        zero_unless(force_rows, ax, read)
        zero_unless(force_rows, ay, read)
    roche = roche_radii(params, bodies)
    eps2 = (params.gas_softening * roche) ** 2
    # on the rows kept: all, or the active ones (the others' ax, ay are scratch, not merged)
    timer("gas_accel_from_bodies", gas_accel_from_bodies, x, y, bodies.x, bodies.y, bodies.m, eps2, ax, ay,
          every_row(rows, n, ws))
    if params.indirect and not params.star_free:   # the star-centred frame's indirect term
        a_star = timer("star_acceleration", star_acceleration, bodies, x, y, m)
        ax -= a_star[0]
        ay -= a_star[1]
    if full:
        gas.ax, gas.ay, gas.dsigma, gas.xsph_x, gas.xsph_y = ax, ay, dsigma, xs, ys
    else:   # field = where(active, new, field)
        for key, new in (("ax", ax), ("ay", ay), ("dsigma", dsigma), ("xsph_x", xs), ("xsph_y", ys)):
            merge_rows(getattr(gas, key), new, rows, read)
    body_accelerations(bodies, params.feels_gas, params.delta, x, y, m, roche)
    gravity_torque = body_torque = None
    if hydro_torque is not None:
        gravity_torque = x * gas.ay - y * gas.ax - hydro_torque
        body_torque = bodies.x * bodies.ay - bodies.y * bodies.ax
    return Derivs(vx=vx, vy=vy, sigma=sigma, cs=cs, pressure=pressure, div=div, tau=tau, vsig=vsig, n_nb=n_nb,
                  nb=nb, eps2=eps2, roche=roche, xsph=xsph, gradv=gradv, tinv=tinv,
                  rows=n if need is None else int(np.count_nonzero(need)), hydro_torque=hydro_torque,
                  gravity_torque=gravity_torque, body_torque=body_torque)
