"""The run: one object owns the particle and body state, advances it, records it, restarts it.

Time integration (PHYSICS.md "second-order integrator"): kick-drift-kick leapfrog with a
predicted velocity for the velocity-dependent terms,

    v^{n+1/2} = v^n + dt/2 a^n,                  Sigma^{n+1/2} = Sigma^n + dt/2 dSigma^n
    r^{n+1}   = r^n + dt (v^{n+1/2} + x dv_XSPH^n)
    a^{n+1}   = a(r^{n+1}, v^{n+1/2} + dt/2 a^n, Sigma^{n+1/2} + dt/2 dSigma^n)
    v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1},        Sigma^{n+1} = Sigma^{n+1/2} + dt/2 dSigma^{n+1}

Free bodies take the same kicks and drift (their forces depend on positions only, so this is
the symplectic leapfrog); fixed-orbit bodies follow their Kepler orbit exactly. The timestep is
dt = safety * min_i min(C_cour h_i / (c_i + h_i |div_i| + v_sig,i), C_force sqrt(h_i / |a_i|),
C_visc h_i^2 / nu), and at most 1/body_steps_per_orbit of the innermost planet's period.

Individual timesteps (integrator.individual, `_step_block`): the same KDK leapfrog per particle
with power-of-two steps dt_max / 2^k; one `step()` is then one cycle dt_max between full
synchronisation points (outputs, checkpoints and the energy check happen only there). The
default, global stepping, is a separate code path and unchanged.

Memory: every array a step (or an individual-step cycle) writes is a buffer of the run's
`Workspace` (`self.ws`), reused from step to step, the particle fields double-buffered for the
Hilbert reordering; the kicks, drifts, continuity updates and the merges of the active rows are
made in place, and removed particles are compacted in place. So a step allocates no array after
the first steps (`benchmarks/allocation.py` counts what is left; only the rare wake-up of an
individual step with continuity density allocates, arrays of the woken particles). With
`self.ws = None` the same code allocates every array afresh (the reference of
`tests/test_workspace.py`).

Frame (PHYSICS.md "open"): with only fixed-orbit planets the star sits at the origin and feels
nothing. As soon as one planet is free, the star is integrated too: an inertial frame in which
the star feels the planets and all gas, with the total momentum set to zero at release.
"""
from __future__ import annotations

import math
import signal
import sys
import time as wallclock

import numpy as np
import xarray as xr

from . import analytic, config as config_mod, diagnostics, initial, io, units
from .checks import count_nonfinite, count_nonfinite_where, first_nonfinite, first_nonpositive, max_energy_ratio
from .gravity import (body_accel_from_gas, body_accel_mutual, gas_accel_from_bodies)
from .hydro import shear_tensor
from .leafpass import (SLACK, active_leaves, leaf_candidates, leaf_density, leaf_force, leaf_gradient,
                       leaf_neighbours, reuse_candidates, walked_leaves)
from .neighbours import LEAF, hilbert_order, tree_size
from .pointwise import (axpy, boundary_codes, compact, drift, gathered, indices_of, isothermal, mark_within,
                        masked_min, scale_column, smoothing_length, zero_unless)
from .timestep import (TICK_BITS, WAKE_LEVELS, choose_dt_max, needed_rows_box, neighbour_rung_floor,
                       particle_timesteps, rungs_for, wake_up)
from .workspace import Workspace

GAS_FIELDS = ("x", "y", "vx", "vy", "m", "sigma", "h", "ax", "ay", "dsigma", "xsph_x", "xsph_y", "pid")


class SimulationError(RuntimeError):
    """The run cannot continue (non-finite values, no particles, timestep below the floor)."""


class Simulation:
    """State, physics switches and records of one run (code units inside)."""

    # ------------------------------------------------------------------ construction
    def __init__(self, cfg: dict, log=None):
        self.cfg = cfg
        self.log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
        self._derive_constants()
        self.t = 0.0
        self.t_offset = 0.0
        self.step_count = 0
        self.dt_next = 0.0
        self.updates = 0          # particle updates (force evaluations + closing kicks) so far
        self.individual = cfg["integrator"]["individual"]
        # the step's reusable arrays (module docstring); None: allocate afresh
        self.ws = Workspace()
        self.body_rung = 0        # individual steps: rung of the free bodies in the current cycle
        self.woken = 0            # individual steps: particles woken by a faster neighbour so far
        self.evaluations = 0      # force evaluations (global: one per step; individual: one per substep)
        self.gradient_rows = 0    # individual steps: rows of the density/gradient passes (active + neighbours)
        self.lost_inner = 0.0
        self.lost_outer = 0.0
        self.next_pid = 0
        self.records = {k: [] for k in ("time", "x", "y", "vx", "vy", "m", "a", "e", "accreted",
                                        "disc_mass", "lost_inner", "lost_outer", "lz", "n", "dt")}
        self.events = {"time": [], "planet": [], "mass": []}
        self.profiles = {"time": [], "sigma": [], "sigma_sph": []}
        self.maps = {"time": [], "sigma": []}
        self.next_record = 0.0
        self.next_profile = 0.0
        self.next_checkpoint = 0.0
        self.map_index = 0
        self.stop_requested = None

    def _derive_constants(self):
        c = self.cfg
        self.m_star = c["star_mass"]
        self.h_over_r = c["eos"]["h_over_r"]
        self.nu = units.nu_cgs_to_code(c["viscosity"]["nu"])
        vis = c["viscosity"]
        self.want_shear = self.nu > 0.0
        self.want_bulk = vis["bulk"] and vis["bulk_f"] > 0.0
        self.want_xsph = vis["xsph"] and vis["xsph_x"] > 0.0
        self.want_mg = vis["mg"] and (vis["mg_alpha"] > 0.0 or vis["mg_beta"] > 0.0)
        self.summation = c["sph"]["density"] == "summation"
        self.planets = c["planets"]
        self.n_planets = len(self.planets)
        self.star_free = any(p["orbit"] == "free" for p in self.planets)
        self.feels_gas = np.array([self.star_free] + [p["orbit"] == "free" for p in self.planets])
        if c["setup"] == "disc":
            d = c["disc"]
            self.r_in, self.r_out = d["boundary_in"] or d["r_in"], d["boundary_out"] or d["r_out"]
        else:
            r0 = c["ring"]["r0"]
            self.r_in, self.r_out = c["ring"]["r_in"] * r0, c["ring"]["r_out"] * r0
        out = c["output"]
        unit = out["time_unit"]
        if unit == "yr":
            self.time_unit = units.YR_CODE
        elif unit == "s":
            self.time_unit = units.seconds_to_code(1.0)
        else:
            if out["t_ref_radius"] > 0:
                r_ref, m_tot = out["t_ref_radius"], self.m_star
            elif c["setup"] == "ring":
                r_ref, m_tot = c["ring"]["r0"], self.m_star
            elif self.planets:
                r_ref = self.planets[0]["a"]
                m_tot = self.m_star + self.planets[0]["mass"] * units.MJUP_MSUN
            else:
                raise config_mod.ConfigError("output.t_ref_radius: needed for time_unit 'orbits' without planets")
            self.time_unit = units.orbital_period(r_ref, m_tot)
        r_lo = out["profile_r_min"] or self.r_in
        r_hi = out["profile_r_max"] or self.r_out
        self.r_edges = np.linspace(r_lo, r_hi, out["profile_bins"] + 1)
        self.map_times = sorted(out["map_times"])
        half = self.r_out if c["setup"] == "disc" else min(self.r_out, 2.5 * c["ring"]["r0"])
        self.map_extent = (-half, half, -half, half)

    @classmethod
    def from_config(cls, cfg: dict, log=None) -> "Simulation":
        """Initial conditions of the configured setup at t = 0."""
        sim = cls(cfg, log)
        c = cfg
        nnb = c["sph"]["n_neighbours"]
        if c["setup"] == "disc":
            d = c["disc"]
            gas = initial.disc_particles(d["n_particles"], d["r_in"], d["r_out"], d["mass"],
                                         d["sigma_slope"], sim.m_star, sim.h_over_r, seed=d["seed"],
                                         pressure_corrected=d["pressure_corrected"], n_neighbours=nnb)
        else:
            rg = c["ring"]
            gas = initial.ring_particles(rg["n_particles"], rg["tau0"], rg["x_min"], rg["x_max"],
                                         rg["mass"], rg["r0"], sim.m_star, sim.h_over_r, seed=rg["seed"],
                                         pressure_corrected=True, n_neighbours=nnb)
        n = gas["x"].size
        sim.p = {k: np.ascontiguousarray(gas[k], dtype=np.float64) for k in ("x", "y", "vx", "vy", "m", "sigma", "h")}
        sim.p["pid"] = np.arange(n, dtype=np.int64)
        sim.next_pid = n
        nb = 1 + sim.n_planets
        sim.b = {k: np.zeros(nb) for k in ("x", "y", "vx", "vy", "m", "ax", "ay", "accreted")}
        sim.b["m"][0] = sim.m_star
        for k, pl in enumerate(sim.planets, start=1):
            mp = pl["mass"] * units.MJUP_MSUN
            x, y, vx, vy = initial.circular_body(pl["a"], mp, sim.m_star, e=pl["e"], phase=pl["phase"])
            sim.b["x"][k], sim.b["y"][k], sim.b["vx"][k], sim.b["vy"][k], sim.b["m"][k] = x, y, vx, vy, mp
        sim._fixed_orbits_from_bodies()
        if sim.star_free:
            sim._zero_momentum()
        sim.mass_initial = float(np.sum(sim.p["m"]))
        sim._evaluate(sim.p["vx"], sim.p["vy"], sim.p["sigma"])
        sim.dt_next = sim._timestep()
        if sim.individual:
            sim._assign_rungs()
        return sim

    def _fixed_orbits_from_bodies(self):
        """Osculating orbit (relative to the star) of each fixed planet, followed exactly from now."""
        self.fixed_orbit = []
        for k, pl in enumerate(self.planets, start=1):
            if pl["orbit"] != "fixed":
                self.fixed_orbit.append(None)
                continue
            dx, dy = self.b["x"][k] - self.b["x"][0], self.b["y"][k] - self.b["y"][0]
            dvx, dvy = self.b["vx"][k] - self.b["vx"][0], self.b["vy"][k] - self.b["vy"][0]
            mu = self.b["m"][0] + self.b["m"][k]
            el = diagnostics.orbital_elements(dx, dy, dvx, dvy, mu)
            a, e = float(el.a), float(el.e)
            # time since pericentre from the mean anomaly
            mean_anom = (float(el.mean_longitude) - float(el.pomega)) % (2 * math.pi) if e > 1e-12 else \
                float(math.atan2(dy, dx)) % (2 * math.pi)
            n_mean = math.sqrt(mu / a ** 3)
            pomega = float(el.pomega) if e > 1e-12 else 0.0
            self.fixed_orbit.append((a, e, mu, pomega, self.t - mean_anom / n_mean))

    def _zero_momentum(self):
        """Give the star the velocity that makes the total momentum (gas + bodies) zero."""
        px = np.sum(self.p["m"] * self.p["vx"]) + np.sum(self.b["m"][1:] * self.b["vx"][1:])
        py = np.sum(self.p["m"] * self.p["vy"]) + np.sum(self.b["m"][1:] * self.b["vy"][1:])
        self.b["vx"][0] = -px / self.b["m"][0]
        self.b["vy"][0] = -py / self.b["m"][0]

    # ------------------------------------------------------------------ physics
    def roche_radii(self):
        """Eggleton Roche radius of each body (0 for the star), eq. 24, with the current separation."""
        out = np.zeros(1 + self.n_planets)
        for k, pl in enumerate(self.planets, start=1):
            m_p = self.b["m"][k]
            if pl["accretion"] == "fixed" and pl["orbit"] == "fixed":
                m_p = pl["mass"] * units.MJUP_MSUN   # paper: the Roche lobe stays as at the start
            sep = math.hypot(self.b["x"][k] - self.b["x"][0], self.b["y"][k] - self.b["y"][0])
            out[k] = analytic.eggleton_roche_radius(m_p / self.b["m"][0], sep)
        return out

    def _reorder(self):
        ws = self.ws
        order = hilbert_order(self.p["x"], self.p["y"], ws)
        for key, a in self.p.items():
            if a.ndim == 1:   # into the half of the field's double buffer it does not occupy
                self.p[key] = gathered(a, order, None if ws is None else ws.spare(key, a))
            else:
                self.p[key] = a[order]
        return order

    def _reorder_with(self, vx, vy, sigma):
        """`_reorder` the particle arrays and (vx, vy, sigma), which are not (yet) in p; returns those."""
        p = self.p
        p["_vx"], p["_vy"], p["_sig"] = vx, vy, sigma
        self._reorder()
        return p.pop("_vx"), p.pop("_vy"), p.pop("_sig")

    def _smoothing_length(self, m, sigma, out=None):
        """h with sph.n_neighbours inside 2h, pi (2h)^2 Sigma = N_nb m, capped at sph.h_max."""
        sph = self.cfg["sph"]
        return smoothing_length(m, sigma, float(sph["n_neighbours"]), float(sph["h_max"]), out)

    def _field(self, key, n):
        """The array of p[key] to overwrite with a new value (after the reordering), or a workspace
        buffer while p has no such field yet (the first evaluation)."""
        a = self.p.get(key)
        return a if a is not None and a.shape[0] == n else self.ws.array("new_" + key, n)

    def _buffer(self, name, n, tail=(), dtype=np.float64):
        """The workspace buffer `name` (n rows), or None without a workspace (a kernel then allocates)."""
        return None if self.ws is None else self.ws.array(name, n, tail, dtype)

    def _evaluate(self, vx, vy, sigma):
        """All time derivatives at the current positions with velocities (vx, vy), densities sigma.

        Fills p[ax, ay, dsigma, xsph_x, xsph_y, h] and b[ax, ay]; reorders the particles along
        the Hilbert curve first (vx, vy, sigma are reordered with them and returned).
        """
        p, ws = self.p, self.ws
        vx, vy, sigma = self._reorder_with(vx, vy, sigma)
        x, y, m = p["x"], p["y"], p["m"]
        n = x.size
        # with a workspace the outputs go into the buffers of p's fields (just reordered, and
        # overwritten here) and of the workspace
        buf = (lambda key: None) if ws is None else (lambda key: self._field(key, n))
        h = self._smoothing_length(m, sigma, None if ws is None else
                                   ws.array("h_first", n) if self.summation else buf("h"))
        # leaf-buffered passes (leafpass.py): no neighbour list, pairs inside the support of h
        if self.summation:
            cand = leaf_candidates(x, y, h, SLACK, ws=ws)
            sigma = leaf_density(x, y, m, h, *leaf_neighbours(x, y, h, cand, ws=ws), out=buf("sigma"))
            h_old = h
            h = self._smoothing_length(m, sigma, buf("h"))
            cand = reuse_candidates(cand, x, y, h_old, h, SLACK, ws=ws)
            p["sigma"] = sigma
        else:
            cand = leaf_candidates(x, y, h, ws=ws)
        p["h"] = h
        nb = leaf_neighbours(x, y, h, cand, ws=ws)   # one particle-leaf test for both passes with this h
        grad_out = None if ws is None else self._gradient_buffers(buf("dsigma"))
        dsigma, div, vgrad, xsph, n_nb = leaf_gradient(x, y, vx, vy, m, sigma, h, *nb,
                                                       self.want_shear, self.want_xsph, out=grad_out)
        ax, ay, vsig, cs, pressure, tau, roche, eps2 = self._gas_forces(x, y, vx, vy, m, sigma, h, div,
                                                                         vgrad, nb)
        p["ax"], p["ay"], p["dsigma"] = ax, ay, dsigma
        p["xsph_x"], p["xsph_y"] = self._xsph_velocity(xsph, x)
        self._body_accel(x, y, m, roche)
        self._cs, self._div, self._vsig, self.n_nb = cs, div, vsig, n_nb
        # the pass inputs, kept (no copies) so that a failure can name the term (_term_report)
        self._terms_input = (x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, nb, eps2, xsph)
        self._check_finite()
        return vx, vy, sigma

    def _gradient_buffers(self, dsigma):
        """The `out` of `leaf_gradient` in the workspace, with dsigma the continuity rate's array:
        (dsigma, div, vgrad, xsph, n_nb, vol); vgrad (xsph) of one row without shear (XSPH)."""
        ws, n = self.ws, dsigma.size
        return (dsigma, ws.array("div", n), ws.array("vgrad", n if self.want_shear else 1, (2, 2)),
                ws.array("xsph", n if self.want_xsph else 1, (2,)), ws.array("n_nb", n, dtype=np.int32),
                ws.array("vol", n))

    def _gas_forces(self, x, y, vx, vy, m, sigma, h, div, vgrad, nb, active=None, into=None):
        """Locally isothermal cs and p = cs^2 Sigma, the shear stress, and the gas accelerations:
        hydrodynamic (`leaf_force`, on the `active` rows only if given) plus the bodies' pull.
        Returns ax, ay, vsig, cs, pressure, tau, roche radii, eps2 (softening^2 per body). With
        the workspace, ax and ay go into `into` (two arrays), by default p's own."""
        b, ws, n = self.b, self.ws, x.size
        cs, pressure = isothermal(x, y, b["x"][0], b["y"][0], self.h_over_r ** 2 * self.m_star, sigma,
                                  None if ws is None else (ws.array("cs", n), ws.array("pressure", n)))
        if self.want_shear:
            tau = shear_tensor(vgrad, self.nu, sigma, self._buffer("tau", n, (3,)))
        else:
            tau = np.zeros((1, 3)) if ws is None else ws.array("tau", 1, (3,))
            tau[:] = 0.0
        vis = self.cfg["viscosity"]
        rows = () if active is None else (active,)
        if ws is not None and into is None:
            into = (self._field("ax", n), self._field("ay", n))
        out = None if ws is None else (into[0], into[1], ws.array("vsig", n),
                                       ws.array("force_scratch", 5 * n).reshape(5, n))
        ax, ay, vsig = leaf_force(x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, *nb,
                                  self.want_shear, self.want_bulk, vis["bulk_f"],
                                  self.want_mg, vis["mg_alpha"], vis["mg_beta"], *rows, out=out)
        roche = self.roche_radii()
        eps2 = (self.cfg["gravity"]["gas_softening"] * roche) ** 2
        gas_accel_from_bodies(x, y, b["x"], b["y"], b["m"], eps2, ax, ay)
        return ax, ay, vsig, cs, pressure, tau, roche, eps2

    def _xsph_velocity(self, xsph, x, into=None):
        """The XSPH drift correction x * sum_j ... (eq. 22), or zeros without XSPH. With the
        workspace, into `into` (two arrays), by default p's own."""
        if self.ws is not None and into is None:
            into = (self._field("xsph_x", x.size), self._field("xsph_y", x.size))
        if self.want_xsph:
            factor = self.cfg["viscosity"]["xsph_x"]
            if self.ws is None:
                return factor * xsph[:, 0], factor * xsph[:, 1]
            return scale_column(xsph, 0, factor, into[0]), scale_column(xsph, 1, factor, into[1])
        if self.ws is None:   # two arrays: p's fields never share memory (removal compacts each in place)
            return np.zeros_like(x), np.zeros_like(x)
        xs, ys = into
        xs[:] = 0.0
        ys[:] = 0.0
        return xs, ys

    def _check_finite(self):
        """Stop on a non-finite state or derivative: the state (x, y, v, Sigma, h) is checked first,
        so the particle named is where the bad value entered, not a neighbour it spread to; a bad
        derivative is traced to the term that produced it (`_term_report`)."""
        p = self.p
        for name in ("x", "y", "vx", "vy", "sigma", "h", "dsigma", "ax", "ay", "xsph_x", "xsph_y"):
            if count_nonfinite(p[name]):
                i = first_nonfinite(p[name])
                raise SimulationError(
                    f"non-finite {name} at step {self.step_count}, t = {self.t / self.time_unit:.6g} "
                    f"{self.cfg['output']['time_unit']}, particle id {int(p['pid'][i])} at "
                    f"r = {math.hypot(p['x'][i], p['y'][i]):.4g} AU" + self._describe_terms(i))
        i = first_nonpositive(p["sigma"])
        if i >= 0:
            raise SimulationError(f"non-positive sigma ({p['sigma'][i]:.3g}) at step {self.step_count}, particle id "
                                  f"{int(p['pid'][i])} (continuity equation; reduce integrator.safety)")
        for name in ("ax", "ay", "x", "y"):
            if not np.all(np.isfinite(self.b[name])):
                raise SimulationError(f"non-finite body {name} at step {self.step_count}")

    # a step that leaves a particle with v^2 r / (G M_star) above this (relative to the star:
    # 1 on a Kepler circle, 2 at escape speed) has blown the energy up; measured maxima in normal
    # runs and the margin: docs/STABILITY.md
    max_energy_ratio = 100.0

    def _energy_ratio(self):
        """(max_i v_i^2 r_i / (G M_star), i): specific kinetic energy over the local Keplerian one."""
        p, b = self.p, self.b
        ratio, i = max_energy_ratio(p["x"], p["y"], p["vx"], p["vy"], b["x"][0], b["y"][0], b["vx"][0], b["vy"][0],
                                    b["m"][0])
        return float(ratio), int(i)   # the first NaN, if any

    def _check_energy(self):
        ratio, i = self._energy_ratio()
        if not ratio <= self.max_energy_ratio:
            p = self.p
            what = "non-finite velocity" if not math.isfinite(ratio) else \
                f"energy blow-up: v^2 r / (G M_star) = {ratio:.3g} > {self.max_energy_ratio:g}"
            raise SimulationError(
                f"{what} at step {self.step_count}, t = {self.t / self.time_unit:.6g} "
                f"{self.cfg['output']['time_unit']}, particle id {int(p['pid'][i])} at "
                f"r = {math.hypot(p['x'][i], p['y'][i]):.4g} AU (reduce integrator.safety)"
                + self._describe_terms(i, blow_up=True))

    def _term_report(self, i):
        """Acceleration (ax, ay) of particle i (current order) from each term alone, at the last
        evaluation: pressure, shear, bulk, MG and gravity each re-evaluated by itself (only on a
        failure; costs one force pass per term). Also the gradient-pass values of i."""
        x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, _, eps2, xsph = self._terms_input
        # every leaf walked and every row flagged (an individual-step evaluation has them only
        # near its active particles)
        nb = leaf_neighbours(x, y, h, leaf_candidates(x, y, h))
        vis = self.cfg["viscosity"]
        none = np.zeros_like(pressure)

        def alone(pres, shear, bulk, mg):
            ax, ay, _ = leaf_force(x, y, vx, vy, m, sigma, h, pres, div, tau, cs, *nb, shear, bulk,
                                   vis["bulk_f"], mg, vis["mg_alpha"], vis["mg_beta"])
            return float(ax[i]), float(ay[i])

        terms = {"pressure": alone(pressure, False, False, False)}
        if self.want_shear:
            terms["shear"] = alone(none, True, False, False)
        if self.want_bulk:
            terms["bulk"] = alone(none, False, True, False)
        if self.want_mg:
            terms["MG"] = alone(none, False, False, True)
        gx, gy = np.zeros(1), np.zeros(1)
        b = self.b
        gas_accel_from_bodies(x[i:i + 1], y[i:i + 1], b["x"], b["y"], b["m"], eps2, gx, gy)
        terms["gravity"] = (float(gx[0]), float(gy[0]))
        gradient = {"continuity": float(self.p["dsigma"][i]), "divergence": float(div[i])}
        if self.want_xsph:
            gradient["XSPH"] = float(xsph[i, 0] + xsph[i, 1])
        return terms, gradient

    def _describe_terms(self, i, blow_up=False):
        """'; failing term: ...' (or the largest term for a blow-up) for an error message."""
        try:
            terms, gradient = self._term_report(i)
        except Exception as exc:   # the diagnosis must never hide the failure itself
            return f"; term diagnosis failed ({type(exc).__name__}: {exc})"
        mag = {k: math.hypot(*v) for k, v in terms.items()}
        listing = ", ".join(f"{k} |a| = {v:.3g}" for k, v in mag.items())
        bad_grad = [k for k, v in gradient.items() if not math.isfinite(v)]
        bad = [k for k, v in mag.items() if not math.isfinite(v)]
        if blow_up:
            finite = {k: v for k, v in mag.items() if math.isfinite(v)}
            head = f"largest term: {max(finite, key=finite.get)}" if finite else "all terms non-finite"
        elif bad_grad:
            head = f"failing term: {', '.join(bad_grad)} (gradient pass)"
        elif bad:
            head = f"failing term: {', '.join(bad)}"
        else:
            head = "failing term: none alone (their sum or the update overflowed)"
        return f"; {head} ({listing})"

    def _body_dt_limit(self):
        """The free bodies' limit: the shortest orbital period about the star over
        integrator.body_steps_per_orbit (inf without free bodies; a fixed orbit is exact at any step)."""
        it = self.cfg["integrator"]
        b = self.b
        dt_body = np.inf
        for k in range(1, 1 + self.n_planets):
            if not self.feels_gas[k]:
                continue
            sep = math.hypot(b["x"][k] - b["x"][0], b["y"][k] - b["y"][0])
            period = 2 * math.pi * math.sqrt(sep ** 3 / (b["m"][0] + b["m"][k]))
            dt_body = min(dt_body, period / it["body_steps_per_orbit"])
        return dt_body

    def _timestep(self):
        it = self.cfg["integrator"]
        p = self.p
        dt = particle_timesteps(p["h"], p["ax"], p["ay"], self._cs, self._div, self._vsig,
                                it["courant"], it["force"], it["viscous"], self.nu, self._buffer("dt", p["h"].size))
        dt_gas = float(dt.min()) if dt.size else np.inf
        dt_body = self._body_dt_limit()
        dt = it["safety"] * min(dt_gas, dt_body) if np.isfinite(dt_gas) else dt_body
        floor = units.years_to_code(it["dt_floor"])
        if not dt >= floor:
            raise SimulationError(f"timestep {dt:.3g} below the floor {floor:.3g} (integrator.dt_floor) at "
                                  f"step {self.step_count}, t = {self.t / self.time_unit:.6g}")
        return dt

    def _move_fixed_bodies(self):
        b = self.b
        for k, orb in enumerate(self.fixed_orbit, start=1):
            if orb is None:
                continue
            a, e, mu, pomega, t_peri = orb
            x, y, vx, vy = analytic.kepler_orbit(a, e, mu, self.t, pomega=pomega, t_peri=t_peri)
            b["x"][k], b["y"][k] = b["x"][0] + float(x), b["y"][0] + float(y)
            b["vx"][k], b["vy"][k] = b["vx"][0] + float(vx), b["vy"][0] + float(vy)

    def _advance_sigma(self, sigma, dsigma, dt, out=None):
        """Continuity over dt as Sigma exp(dt dSigma/dt / Sigma) = Sigma exp(-div dt): second order
        like the linear update, and Sigma stays positive for any divergence (an edge particle
        that loses its neighbours no longer drives Sigma through zero). Summation: unchanged.
        out (may be sigma itself): the result's buffer, with the workspace's scratch (the same
        numpy operations in the same order, so bitwise the expression)."""
        if self.summation:
            return sigma
        if out is None:
            return sigma * np.exp(dt * dsigma / sigma)
        rate = self._tmp("continuity", sigma.size)
        np.multiply(dt, dsigma, out=rate)
        np.divide(rate, sigma, out=rate)
        np.exp(rate, out=rate)
        return np.multiply(sigma, rate, out=out)

    def step(self):
        """Advance one global timestep (module docstring), then accrete and apply the boundaries.

        With integrator.individual: one cycle of individual timesteps instead (`_step_block`),
        from one full synchronisation point to the next."""
        if self.individual:
            return self._step_block()
        dt = self.dt_next
        p, b = self.p, self.b
        half = 0.5 * dt
        n = p["x"].size
        # with the workspace: the kicks, drifts and continuity updates in place (elementwise)
        place = self._in_place
        vx_half = axpy(p["vx"], half, p["ax"], place(p["vx"]))
        vy_half = axpy(p["vy"], half, p["ay"], place(p["vy"]))
        sig_half = self._advance_sigma(p["sigma"], p["dsigma"], half, place(p["sigma"]))
        p["x"] = drift(p["x"], dt, vx_half, p["xsph_x"], place(p["x"]))
        p["y"] = drift(p["y"], dt, vy_half, p["xsph_y"], place(p["y"]))
        free = self.feels_gas
        b["vx"][free] += half * b["ax"][free]
        b["vy"][free] += half * b["ay"][free]
        b["x"][free] += dt * b["vx"][free]
        b["y"][free] += dt * b["vy"][free]
        self.t += dt
        self._move_fixed_bodies()
        p["vx"], p["vy"], p["sigma"] = vx_half, vy_half, sig_half
        vx_pred = axpy(vx_half, half, p["ax"], self._buffer("vx_pred", n))
        vy_pred = axpy(vy_half, half, p["ay"], self._buffer("vy_pred", n))
        sig_pred = self._advance_sigma(sig_half, p["dsigma"], half, self._buffer("sig_pred", n))
        # the evaluation reorders p (including vx_half, ... stored in p) and the predictions
        self._evaluate(vx_pred, vy_pred, sig_pred)
        self.updates += self.p["x"].size
        self.evaluations += 1
        p = self.p
        p["vx"] = axpy(p["vx"], half, p["ax"], place(p["vx"]))
        p["vy"] = axpy(p["vy"], half, p["ay"], place(p["vy"]))
        p["sigma"] = self._advance_sigma(p["sigma"], p["dsigma"], half, place(p["sigma"]))
        b["vx"][free] += half * b["ax"][free]
        b["vy"][free] += half * b["ay"][free]
        self._check_energy()
        self.step_count += 1
        self._remove_particles()
        if p["x"].size == 0:
            raise SimulationError(f"no particles left at step {self.step_count} (all accreted or lost)")
        self.dt_next = self._timestep()

    # ------------------------------------------------------------------ individual timesteps
    def _dt_limits(self):
        """safety * (per-particle limit) from the last evaluation, and safety * the free bodies' limit."""
        it = self.cfg["integrator"]
        p = self.p
        dt = particle_timesteps(p["h"], p["ax"], p["ay"], self._cs, self._div, self._vsig,
                                it["courant"], it["force"], it["viscous"], self.nu, self._tmp("dt", p["h"].size))
        np.multiply(it["safety"], dt, out=dt)
        return dt, it["safety"] * self._body_dt_limit()

    def _tmp(self, name, n, dtype=np.float64):
        """Scratch array `name` of n elements: the workspace buffer, or a new array without one."""
        return np.empty(n, dtype=dtype) if self.ws is None else self.ws.array(name, n, dtype=dtype)

    def _check_dt_floor(self, dt):
        floor = units.years_to_code(self.cfg["integrator"]["dt_floor"])
        if not dt >= floor:
            raise SimulationError(f"timestep {dt:.3g} below the floor {floor:.3g} (integrator.dt_floor) at "
                                  f"step {self.step_count}, t = {self.t / self.time_unit:.6g}")

    def _assign_rungs(self):
        """At a full synchronisation point (after an evaluation of all particles): the cycle
        length dt_next = dt_max (`timestep.choose_dt_max`), every particle's rung k (step
        dt_max / 2^k <= its limit), raised to within WAKE_LEVELS of the fastest rung among its
        candidate neighbours, and the free bodies' rung."""
        p, ws = self.p, self.ws
        dt, dt_body = self._dt_limits()
        n = dt.size
        allv = dt
        if np.isfinite(dt_body):
            allv = self._tmp("dt_all", n + 1)
            allv[:n] = dt
            allv[n] = dt_body
        self._check_dt_floor(float(allv.min()))
        dt_max = choose_dt_max(allv, self.cfg["integrator"]["max_levels"], ws=ws)
        rung = rungs_for(dt, dt_max, ws)
        cstart, cleaf = self._terms_input[11][:2]
        floor = neighbour_rung_floor(rung, cstart, cleaf, LEAF, WAKE_LEVELS, self._tmp("rung_floor", n, np.int64),
                                     self._tmp("rung_lmax", cstart.size, np.int64))
        new = self._rung_field(n)
        p["rung"] = np.maximum(rung, floor, out=new)
        self.body_rung = int(rungs_for(np.array([dt_body]), dt_max)[0]) if np.isfinite(dt_body) else 0
        self.dt_next = dt_max

    def _rung_field(self, n):
        """An int64 array for p["rung"]'s next value that does not overlap the current one."""
        if self.ws is None:
            return np.empty(n, dtype=np.int64)
        cur = self.p.get("rung")
        return self.ws.spare("rung", cur) if cur is not None and cur.size == n else \
            self.ws.array("new_rung", n, dtype=np.int64)

    def _int_field(self, key, n):
        """An int64 array for the step-bookkeeping field p[key] (t0, t1) of this cycle."""
        return np.empty(n, dtype=np.int64) if self.ws is None else self.ws.array("cycle_" + key, n, dtype=np.int64)

    def _kick(self, v, half, a):
        """v += half * a in place (half an array: the same operations as v + half * a)."""
        kick = np.multiply(half, a, out=self._tmp("kick", v.size))
        return np.add(v, kick, out=v)

    def _step_block(self):
        """One cycle of hierarchical (power-of-two) individual timesteps, t -> t + dt_max.

        Each particle i makes KDK leapfrog steps of dt_max / 2^k_i (its rung). Times inside the
        cycle are integer ticks (2^TICK_BITS per cycle). At each substep (the next end of a
        particle step, or of a free body's step) all particles drift with their half-kicked
        velocity (+ XSPH) and the bodies make one KDK step; the particles whose step ends then
        ("active") get new forces and their closing half kick. Velocities and Sigma (continuity)
        of the others are predicted to the current time from their last derivatives, and their
        Sigma / divergence / stress / pressure are recomputed where an active particle needs
        them (`_evaluate_block`). An active particle then takes its new rung: the one of its
        timestep limit, at least the fastest rung among its candidate neighbours - WAKE_LEVELS,
        and no slower than the current tick allows (a step starts at a multiple of its length);
        then its opening half kick. An inactive particle whose neighbour floor is now faster
        than its rung is woken (Saitoh & Makino 2009): its step is cut at the next tick of the
        floor rung, and its half kick is corrected to the shortened step. Accretion and the
        open boundaries are applied at every substep. At the end of the cycle all particles
        are synchronised (all active in the last substep: v, Sigma, a as in global stepping),
        and the rungs of the next cycle are assigned. The arrays are the workspace's buffers
        and the updates are made in place (the same numpy operations as the expressions in
        the comments, so bitwise the same).
        """
        p, b = self.p, self.b
        full_ticks = 1 << TICK_BITS
        dt_max = self.dt_next
        tick = math.ldexp(dt_max, -TICK_BITS)
        t_start = self.t
        n = p["x"].size
        # length = 2^(TICK_BITS - rung); t0 = 0, t1 = length; half = tick length / 2
        length = np.subtract(TICK_BITS, p["rung"], out=self._tmp("length", n, np.int64))
        np.left_shift(1, length, out=length)
        p["t0"] = self._int_field("t0", n)
        p["t0"][:] = 0
        p["t1"] = self._int_field("t1", n)
        p["t1"][:] = length
        half = np.multiply(0.5 * tick, length, out=self._tmp("half", n))
        self._kick(p["vx"], half, p["ax"])
        self._kick(p["vy"], half, p["ay"])
        p["sigma"] = self._advance_sigma(p["sigma"], p["dsigma"], half, self._in_place(p["sigma"]))
        free = self.feels_gas
        body_len = 1 << (TICK_BITS - self.body_rung)
        tnow = 0
        while True:
            p = self.p
            n = p["x"].size
            t_next = int(p["t1"].min())
            if free.any():
                t_next = min(t_next, (tnow // body_len + 1) * body_len)
            dt_sub = (t_next - tnow) * tick
            bh = 0.5 * dt_sub
            drift(p["x"], dt_sub, p["vx"], p["xsph_x"], p["x"])   # x + dt (v + XSPH), in place
            drift(p["y"], dt_sub, p["vy"], p["xsph_y"], p["y"])
            b["vx"][free] += bh * b["ax"][free]
            b["vy"][free] += bh * b["ay"][free]
            b["x"][free] += dt_sub * b["vx"][free]
            b["y"][free] += dt_sub * b["vy"][free]
            tnow = t_next
            self.t = t_start + dt_max if tnow == full_ticks else t_start + tnow * tick
            self._move_fixed_bodies()
            # velocities and Sigma at the current time: offset from the middle of each step,
            # tau = (tnow - (t0 + t1) / 2) tick; v_pred = v + tau a
            mid = np.add(p["t0"], p["t1"], out=self._tmp("mid", n, np.int64))
            tau = np.multiply(0.5, mid, out=self._tmp("time_offset", n))
            np.subtract(tnow, tau, out=tau)
            np.multiply(tau, tick, out=tau)
            vx_pred = np.multiply(tau, p["ax"], out=self._tmp("vx_pred", n))
            np.add(p["vx"], vx_pred, out=vx_pred)
            vy_pred = np.multiply(tau, p["ay"], out=self._tmp("vy_pred", n))
            np.add(p["vy"], vy_pred, out=vy_pred)
            sig_pred = self._advance_sigma(p["sigma"], p["dsigma"], tau, self._tmp("sig_pred", n))
            active = np.equal(p["t1"], tnow, out=self._tmp("active", n, np.bool_))
            vx_pred, vy_pred, active = self._evaluate_block(vx_pred, vy_pred, sig_pred, active)
            p = self.p
            n = p["x"].size
            n_active = int(np.count_nonzero(active))
            self.updates += n_active
            self.evaluations += 1
            # closing half kick of the active: half = where(active, tick (t1 - t0) / 2, 0)
            span = np.subtract(p["t1"], p["t0"], out=self._tmp("mid", n, np.int64))
            half = np.multiply(0.5 * tick, span, out=self._tmp("half", n))
            zero_unless(active, half)
            self._kick(p["vx"], half, p["ax"])
            self._kick(p["vy"], half, p["ay"])
            if not self.summation:   # sigma = where(active, advance(sigma, half), sigma)
                np.copyto(p["sigma"], self._advance_sigma(p["sigma"], p["dsigma"], half, self._tmp("sig_adv", n)),
                          where=active)
            b["vx"][free] += bh * b["ax"][free]
            b["vy"][free] += bh * b["ay"][free]
            if tnow == full_ticks:
                break
            if n_active:
                self._new_rungs(tnow, active)
            # the velocities now: the active ones are synchronised, the others predicted
            np.copyto(vx_pred, p["vx"], where=active)
            np.copyto(vy_pred, p["vy"], where=active)
            self._remove_particles((vx_pred, vy_pred))
            if self.p["x"].size == 0:
                raise SimulationError(f"no particles left at step {self.step_count} (all accreted or lost)")
        p = self.p
        del p["t0"], p["t1"]
        self._check_energy()
        self.step_count += 1
        self._remove_particles()
        if p["x"].size == 0:
            raise SimulationError(f"no particles left at step {self.step_count} (all accreted or lost)")
        self._assign_rungs()

    def _in_place(self, a):
        """The `out` of an elementwise update of the field a: a itself with a workspace, else
        None (a new array)."""
        return None if self.ws is None else a

    def _new_rungs(self, tnow, active):
        """Rungs, step ends and opening half kicks of the particles active at tick tnow, then the
        wake-up of inactive particles whose neighbours became too fast (`_step_block`)."""
        p = self.p
        n = p["x"].size
        tick = math.ldexp(self.dt_next, -TICK_BITS)
        dt, _ = self._dt_limits()
        self._check_dt_floor(masked_min(dt, active))
        rung = self._rung_field(n)
        rung[:] = p["rung"]
        k_sync = TICK_BITS - ((tnow & -tnow).bit_length() - 1)   # slowest rung with a step starting now
        # rung[active] = max(rungs_for(dt[active]), k_sync)
        k = rungs_for(dt, self.dt_next, self.ws)
        np.maximum(k, k_sync, out=k)
        np.copyto(rung, k, where=active)
        cstart, cleaf = self._terms_input[11][:2]
        floor = neighbour_rung_floor(rung, cstart, cleaf, LEAF, WAKE_LEVELS, self._tmp("rung_floor", n, np.int64),
                                     self._tmp("rung_lmax", cstart.size, np.int64))
        # rung[active] = max(rung, min(floor, TICK_BITS))[active]
        np.minimum(floor, TICK_BITS, out=floor)
        np.copyto(rung, np.maximum(rung, floor, out=floor), where=active)
        length = np.subtract(TICK_BITS, rung, out=self._tmp("length", n, np.int64))
        np.left_shift(1, length, out=length)
        np.copyto(p["t0"], tnow, where=active)
        np.copyto(p["t1"], np.add(length, tnow, out=self._tmp("t1_new", n, np.int64)), where=active)
        half = np.multiply(0.5 * tick, length, out=self._tmp("half", n))
        zero_unless(active, half)
        self._kick(p["vx"], half, p["ax"])
        self._kick(p["vy"], half, p["ay"])
        if not self.summation:
            np.copyto(p["sigma"], self._advance_sigma(p["sigma"], p["dsigma"], half, self._tmp("sig_adv", n)),
                      where=active)
        # wake-up: the active particles' new rungs raise the floor of their inactive neighbours
        floor = neighbour_rung_floor(rung, cstart, cleaf, LEAF, WAKE_LEVELS, self._tmp("rung_floor", n, np.int64),
                                     self._tmp("rung_lmax", cstart.size, np.int64))
        np.minimum(floor, TICK_BITS, out=floor)
        wake = np.greater(floor, rung, out=self._tmp("wake", n, np.bool_))
        np.logical_and(wake, np.logical_not(active, out=self._tmp("inactive", n, np.bool_)), out=wake)
        if wake.any():   # the step of a woken particle is cut at the next tick of its floor rung
            cut = self._tmp("wake_cut", n)
            woken = wake_up(wake, floor, rung, p["t0"], p["t1"], p["vx"], p["vy"], p["x"], p["y"], p["ax"], p["ay"],
                            tnow, tick, cut)
            if woken and not self.summation:   # Sigma back by the half kick's continuity step (rare)
                p["sigma"][wake] = self._advance_sigma(p["sigma"][wake], p["dsigma"][wake], -cut[wake])
            self.woken += woken
        p["rung"] = rung

    def _evaluate_block(self, vx, vy, sigma, active):
        """`_evaluate` for individual steps: forces on the `active` particles only.

        Sigma (summation), h, the continuity rate, divergence, velocity gradient and pressure are
        recomputed for the particles that an active particle needs (`timestep.needed_rows`);
        the others keep Sigma and h of their last evaluation. p[ax, ay, dsigma, xsph_*] change
        for the active rows only. The particles are reordered along the Hilbert curve only when
        all are active (a synchronisation point), so the order is fixed inside a cycle.
        Returns (vx, vy, active) in the current order.
        """
        p, ws = self.p, self.ws
        if not active.any():   # a substep of the free bodies only: their accelerations
            self._body_accel(p["x"], p["y"], p["m"], self.roche_radii())
            return vx, vy, active
        full = bool(active.all())
        if full:
            vx, vy, sigma = self._reorder_with(vx, vy, sigma)
        act8 = active.view(np.uint8)
        x, y, m = p["x"], p["y"], p["m"]
        n = x.size
        # the new values of p's fields: into their own arrays at a synchronisation point (all
        # rows are new), else into scratch that is merged into them for the active rows
        into = (lambda key: self._field(key, n)) if full and ws is not None else (lambda key: self._tmp("blk_" + key, n))
        h = self._smoothing_length(m, sigma, self._tmp("h_first", n) if self.summation or ws is None
                                   else self._field("h", n))
        if self.summation:
            cand = self._block_candidates(act8, x, y, h, full, SLACK)
            # Sigma of the neighbours of active particles, with a margin for the growth of h
            need = act8 if full else needed_rows_box(act8, x, y, h, *cand, LEAF, 1.0 + SLACK,
                                                     self._tmp("need", n, np.uint8))
            sig_new = leaf_density(x, y, m, h, *leaf_neighbours(x, y, h, cand, need, ws), need,
                                   out=into("sigma") if full else self._tmp("sig_new", n))
            if full:
                sigma = sig_new
            else:   # sigma = where(need, sig_new, sigma), in sigma's array (p["sigma"] in summation)
                np.copyto(sigma, sig_new, where=need.view(np.bool_))
            h_old = h
            h = self._smoothing_length(m, sigma, self._field("h", n) if ws is not None else None)
            cand_walk = cand[0]
            cand = reuse_candidates(cand, x, y, h_old, h, SLACK, ws)
            if not full and cand[0] is not cand_walk:   # h grew by more than SLACK: new walk
                need = needed_rows_box(act8, x, y, h, *cand, LEAF, 1.0, self._tmp("need", n, np.uint8))
            p["sigma"] = sigma
        else:
            cand = self._block_candidates(act8, x, y, h, full, 0.0)
            need = act8 if full else needed_rows_box(act8, x, y, h, *cand, LEAF, 1.0, self._tmp("need", n, np.uint8))
        p["h"] = h
        nb = leaf_neighbours(x, y, h, cand, need, ws)   # rows need: those of both passes
        grad_out = None if ws is None else self._gradient_buffers(into("dsigma"))
        dsigma, div, vgrad, xsph, n_nb = leaf_gradient(x, y, vx, vy, m, sigma, h, *nb,
                                                       self.want_shear, self.want_xsph, need, out=grad_out)
        if not full:   # rows outside the support still enter the branch-free force sums (times 0)
            zero_unless(need, div)
        self.gradient_rows += int(np.count_nonzero(need))
        ax, ay, vsig, cs, pressure, tau, roche, eps2 = self._gas_forces(
            x, y, vx, vy, m, sigma, h, div, vgrad, nb, act8,
            into=None if ws is None else (into("ax"), into("ay")))
        xs, ys = self._xsph_velocity(xsph, x, into=None if ws is None else (into("xsph_x"), into("xsph_y")))
        if full:
            p["ax"], p["ay"], p["dsigma"], p["xsph_x"], p["xsph_y"] = ax, ay, dsigma, xs, ys
        else:   # p[key] = where(active, new, p[key])
            for key, new in (("ax", ax), ("ay", ay), ("dsigma", dsigma), ("xsph_x", xs), ("xsph_y", ys)):
                np.copyto(p[key], new, where=active)
        self._body_accel(x, y, m, roche)
        self._cs, self._div, self._vsig, self.n_nb = cs, div, vsig, n_nb
        self._terms_input = (x, y, vx, vy, m, sigma, h, pressure, div, tau, cs, nb, eps2, xsph)
        self._check_finite_block(active)
        return vx, vy, active

    def _block_candidates(self, act8, x, y, h, full, slack):
        """`leaf_candidates` for an individual-step evaluation: every leaf at a synchronisation
        point; else only the leaves within reach of a leaf with an active particle (a walk of the
        active leaves gives them, a second walk their candidates), which hold every row the
        passes evaluate for the active particles and every neighbour whose wake-up they decide."""
        ws = self.ws
        if full:
            return leaf_candidates(x, y, h, slack, ws=ws)
        n_leaf = tree_size(x.size)[0]
        first = leaf_candidates(x, y, h, slack, active_leaves(act8, LEAF, self._tmp("leaves_active", n_leaf, np.uint8)),
                                ws=ws)
        walked = walked_leaves(act8, first[0], first[1], LEAF, self._tmp("leaves_walked", n_leaf, np.uint8))
        return leaf_candidates(x, y, h, slack, walked, ws=ws)

    def _body_accel(self, x, y, m, roche):
        """b[ax, ay]: the bodies' mutual gravity and, for those that feel it, the gas (as `_evaluate`)."""
        b = self.b
        bacc = body_accel_mutual(b["x"], b["y"], b["m"])
        if self.feels_gas.any():
            delta2 = np.where(np.arange(b["x"].size) == 0, 0.0, self.cfg["gravity"]["delta"] ** 2)
            bacc += body_accel_from_gas(x, y, m, b["x"], b["y"], self.feels_gas, roche, delta2)
        b["ax"], b["ay"] = bacc[:, 0], bacc[:, 1]

    def _check_finite_block(self, active):
        """`_check_finite` on the rows updated now (the state of all, the derivatives of the active)."""
        p = self.p
        for name in ("x", "y", "vx", "vy", "sigma", "h"):
            if count_nonfinite(p[name]):
                return self._check_finite()
        for name in ("dsigma", "ax", "ay", "xsph_x", "xsph_y"):
            if count_nonfinite_where(p[name], active):
                return self._check_finite()
        if first_nonpositive(p["sigma"]) >= 0 or not all(np.all(np.isfinite(self.b[k])) for k in ("ax", "ay", "x", "y")):
            return self._check_finite()

    def _remove_particles(self, vel=None):
        """Accretion inside accretion_radius * r_Roche, and the open inner and outer boundaries.

        vel: the gas velocities (vx, vy) at the current time if p[vx, vy] are not (individual
        steps: the half-kicked velocities of the particles in the middle of their step)."""
        p, b = self.p, self.b
        n = p["x"].size
        vx_now, vy_now = vel if vel is not None else (p["vx"], p["vy"])
        # code per particle: 0 kept, 1 inside the inner boundary, 2 outside the outer one,
        # 2 + k accreted by planet k
        code = self._buffer("removal_code", n, dtype=np.uint8)
        code = np.empty(n, dtype=np.uint8) if code is None else code
        index = self._buffer("removal_index", n, dtype=np.int64)
        index = np.empty(n, dtype=np.int64) if index is None else index
        removed = boundary_codes(p["x"], p["y"], b["x"][0], b["y"][0], self.r_in ** 2, self.r_out ** 2, code)
        if removed:
            self.lost_inner += float(p["m"][indices_of(code, 1, index)].sum())
            self.lost_outer += float(p["m"][indices_of(code, 2, index)].sum())
        roche = self.roche_radii()
        for k, pl in enumerate(self.planets, start=1):
            if pl["accretion"] == "none":
                continue
            ra = pl["accretion_radius"] * roche[k]
            if not mark_within(p["x"], p["y"], b["x"][k], b["y"][k], ra * ra, code, 2 + k):
                continue
            removed += 1
            hit = indices_of(code, 2 + k, index)
            dm = float(p["m"][hit].sum())
            if pl["accretion"] == "growing":
                mom_x = b["m"][k] * b["vx"][k] + float(np.sum(p["m"][hit] * vx_now[hit]))
                mom_y = b["m"][k] * b["vy"][k] + float(np.sum(p["m"][hit] * vy_now[hit]))
                b["m"][k] += dm
                b["vx"][k], b["vy"][k] = mom_x / b["m"][k], mom_y / b["m"][k]
            b["accreted"][k] += dm
            self.events["time"].append(self.t)
            self.events["planet"].append(k - 1)
            self.events["mass"].append(dm)
        if removed:
            # in place (stable); also the last evaluation's per-particle values that the next
            # timestep uses with p[h, ax, ay], so that they stay aligned with the particles
            for key in self.p:
                self.p[key] = compact(self.p[key], code)
            for name in ("_cs", "_div", "_vsig", "n_nb"):
                a = getattr(self, name, None)
                if a is not None and a.shape[0] == n:
                    setattr(self, name, compact(a, code))

    # ------------------------------------------------------------------ records
    def elements(self):
        """Osculating (a, e) of each planet relative to the star."""
        b = self.b
        dx, dy = b["x"][1:] - b["x"][0], b["y"][1:] - b["y"][0]
        dvx, dvy = b["vx"][1:] - b["vx"][0], b["vy"][1:] - b["vy"][0]
        el = diagnostics.orbital_elements(dx, dy, dvx, dvy, b["m"][0] + b["m"][1:])
        return np.atleast_1d(el.a), np.atleast_1d(el.e)

    def _record(self):
        r, p, b = self.records, self.p, self.b
        a, e = self.elements()
        r["time"].append(self.t)
        for key in ("x", "y", "vx", "vy", "m"):
            r[key].append(b[key][1:].copy())
        r["a"].append(a)
        r["e"].append(e)
        r["accreted"].append(b["accreted"][1:].copy())
        r["disc_mass"].append(float(p["m"].sum()))
        r["lost_inner"].append(self.lost_inner)
        r["lost_outer"].append(self.lost_outer)
        r["lz"].append(diagnostics.angular_momentum(p["x"], p["y"], p["vx"], p["vy"], p["m"],
                                                    b["x"], b["y"], b["vx"], b["vy"], b["m"]))
        r["n"].append(p["x"].size)
        r["dt"].append(self.dt_next)

    def _profile(self):
        p, b = self.p, self.b
        sig = diagnostics.azimuthal_profile(p["x"], p["y"], p["m"], self.r_edges, centre=(b["x"][0], b["y"][0]))
        sig_sph = diagnostics.azimuthal_profile_sph(p["x"], p["y"], p["sigma"], self.r_edges,
                                                    centre=(b["x"][0], b["y"][0]))
        self.profiles["time"].append(self.t)
        self.profiles["sigma"].append(np.asarray(sig, dtype=np.float64))
        self.profiles["sigma_sph"].append(np.asarray(sig_sph, dtype=np.float64))

    def _map(self):
        p = self.p
        npix = self.cfg["output"]["map_pixels"]
        out = diagnostics.sigma_map(p["x"], p["y"], p["m"], p["h"], self.map_extent, npix)
        grid = out[0] if isinstance(out, tuple) else out
        self.maps["time"].append(self.t)
        self.maps["sigma"].append(np.asarray(grid, dtype=np.float64))

    def _outputs_due(self):
        out = self.cfg["output"]
        u = self.time_unit
        while self.t >= self.next_record:
            self._record()
            self.next_record += out["record_every"] * u
        while self.t >= self.next_profile:
            self._profile()
            self.next_profile += out["profile_every"] * u
        while self.map_index < len(self.map_times) and self.t >= self.map_times[self.map_index] * u:
            self._map()
            self.map_index += 1

    # ------------------------------------------------------------------ driver
    def run(self, until, out_dir, keep=3):
        """Advance to t >= until (in output time units), writing restart files to out_dir.

        Restart files every output.checkpoint_every and at the end; SIGTERM/SIGINT stop the run
        cleanly after the current step with a restart file written. Returns the final path.
        """
        t_end = until * self.time_unit
        out = self.cfg["output"]
        every = out["checkpoint_every"] * self.time_unit
        if self.next_checkpoint <= self.t:
            self.next_checkpoint = (math.floor(self.t / every) + 1) * every
        previous = {}

        def _handler(signum, frame):
            self.stop_requested = signal.Signals(signum).name

        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                previous[sig] = signal.signal(sig, _handler)
            except ValueError:   # not in the main thread
                pass
        wall0 = wallclock.monotonic()
        last_progress = wall0
        steps0, t0 = self.step_count, self.t
        path = None
        try:
            self._outputs_due()
            while self.t < t_end:
                self.step()
                self._outputs_due()
                if self.t >= self.next_checkpoint:
                    self.next_checkpoint += every
                    path = self.write_checkpoint(out_dir, keep)
                now = wallclock.monotonic()
                if now - last_progress >= out["progress_every"]:
                    last_progress = now
                    self._progress(now - wall0, self.step_count - steps0, t0, t_end)
                if self.stop_requested:
                    path = self.write_checkpoint(out_dir, keep)
                    self.log(f"stopped by {self.stop_requested} at t = {self.t / self.time_unit:.6g} "
                             f"{out['time_unit']}; restart file {path}")
                    raise KeyboardInterrupt(self.stop_requested)
            path = self.write_checkpoint(out_dir, keep)
            self._progress(wallclock.monotonic() - wall0, self.step_count - steps0, t0, t_end)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        return path

    def _progress(self, wall, steps, t0, t_end):
        u = self.time_unit
        rate = steps / wall if wall > 0 else 0.0
        frac = (self.t - t0) / max(t_end - t0, 1e-300)
        eta = max(wall * (1 - frac) / frac, 0.0) if frac > 0 else float("nan")
        eta_s = f"{int(eta // 3600)}:{int(eta % 3600 // 60):02d}:{int(eta % 60):02d}" if math.isfinite(eta) else "?"
        self.log(f"t = {self.t / u:.4g}/{t_end / u:.4g} {self.cfg['output']['time_unit']}  step {self.step_count}  "
                 f"dt = {self.dt_next / u:.3g}  N = {self.p['x'].size}  {rate:.1f} steps/s  "
                 f"{rate * self.p['x'].size:.3g} particle-steps/s  ETA {eta_s}")

    # ------------------------------------------------------------------ restart files
    def to_dataset(self) -> xr.Dataset:
        p, b = self.p, self.b
        data = {f"gas_{k}": ("particle", p[k]) for k in GAS_FIELDS}
        if "rung" in p:   # individual steps: the rungs of the next cycle (written at synchronisation points only)
            data["gas_rung"] = ("particle", p["rung"])
        for k in ("x", "y", "vx", "vy", "m", "ax", "ay", "accreted"):
            data[f"body_{k}"] = ("body", b[k])
        orbit = np.full((self.n_planets, 5), np.nan)
        for k, orb in enumerate(self.fixed_orbit):
            if orb is not None:
                orbit[k] = orb
        data["fixed_orbit"] = (("planet", "orbit_element"), orbit)   # a, e, mu, pomega, t_peri
        r = self.records
        nrec = len(r["time"])
        npl = self.n_planets
        data["rec_time"] = ("record", np.asarray(r["time"], dtype=np.float64))
        for k in ("x", "y", "vx", "vy", "m", "a", "e", "accreted"):
            arr = np.asarray(r[k], dtype=np.float64).reshape(nrec, npl)
            data[f"rec_{k}"] = (("record", "planet"), arr)
        for k in ("disc_mass", "lost_inner", "lost_outer", "lz", "dt"):
            data[f"rec_{k}"] = ("record", np.asarray(r[k], dtype=np.float64))
        data["rec_n"] = ("record", np.asarray(r["n"], dtype=np.int64))
        data["acc_time"] = ("event", np.asarray(self.events["time"], dtype=np.float64))
        data["acc_planet"] = ("event", np.asarray(self.events["planet"], dtype=np.int64))
        data["acc_mass"] = ("event", np.asarray(self.events["mass"], dtype=np.float64))
        nbin = self.r_edges.size - 1
        data["r_edges"] = ("r_edge", self.r_edges)
        data["prof_time"] = ("profile", np.asarray(self.profiles["time"], dtype=np.float64))
        for key in ("sigma", "sigma_sph"):
            data[f"prof_{key}"] = (("profile", "r_bin"),
                                   np.asarray(self.profiles[key], dtype=np.float64).reshape(-1, nbin))
        npix = self.cfg["output"]["map_pixels"]
        data["map_time"] = ("map", np.asarray(self.maps["time"], dtype=np.float64))
        data["map_sigma"] = (("map", "map_y", "map_x"),
                             np.asarray(self.maps["sigma"], dtype=np.float64).reshape(-1, npix, npix))
        attrs = {
            "t": self.t, "t_offset": self.t_offset, "step": self.step_count, "dt_next": self.dt_next,
            "lost_inner": self.lost_inner, "lost_outer": self.lost_outer, "mass_initial": self.mass_initial,
            "next_pid": self.next_pid, "next_record": self.next_record, "next_profile": self.next_profile,
            "next_checkpoint": self.next_checkpoint, "map_index": self.map_index,
            "updates": self.updates, "body_rung": self.body_rung, "woken": self.woken,
            "evaluations": self.evaluations, "gradient_rows": self.gradient_rows,
            "time_unit_code": self.time_unit, "time_unit": self.cfg["output"]["time_unit"],
            "map_extent": list(self.map_extent), "config": io.config_to_attr(self.cfg),
            "sphcore_version": io.project_version(), "units": "code: G=1, AU, Msun, yr/2pi",
        }
        return xr.Dataset(data, attrs=attrs)

    def write_checkpoint(self, out_dir, keep=3):
        path = io.checkpoint_path(out_dir, self.step_count)
        io.write_atomic(self.to_dataset(), path)
        io.prune_checkpoints(out_dir, keep)
        return path

    @classmethod
    def from_dataset(cls, ds: xr.Dataset, cfg: dict | None = None, log=None) -> "Simulation":
        """Continue a run exactly from a restart file.

        `cfg` may differ from the stored parameters only in output settings; a change of any
        physics field is refused with the fields named.
        """
        stored = io.config_from_attr(ds.attrs["config"])
        if cfg is None:
            cfg = stored
        else:
            changed = config_mod.diff_physics(stored, cfg)
            if changed:
                raise io.CheckpointError("the restart file was written with different physics parameters: "
                                         + ", ".join(changed) + " (start a new run with --init-from instead)")
        sim = cls(cfg, log)
        sim._load_state(ds)
        # the prescribed orbits as they were (re-deriving them from the state differs in the last bits)
        sim.fixed_orbit = [None if np.isnan(row[0]) else tuple(float(v) for v in row)
                           for row in ds["fixed_orbit"].values.reshape(sim.n_planets, 5)]
        a = ds.attrs
        sim.t, sim.t_offset, sim.step_count, sim.dt_next = float(a["t"]), float(a["t_offset"]), int(a["step"]), float(a["dt_next"])
        sim.lost_inner, sim.lost_outer = float(a["lost_inner"]), float(a["lost_outer"])
        sim.mass_initial, sim.next_pid = float(a["mass_initial"]), int(a["next_pid"])
        sim.updates, sim.body_rung = int(a.get("updates", 0)), int(a.get("body_rung", 0))
        sim.woken, sim.evaluations = int(a.get("woken", 0)), int(a.get("evaluations", 0))
        sim.gradient_rows = int(a.get("gradient_rows", 0))
        if sim.individual and "rung" not in sim.p:
            raise io.CheckpointError("integrator.individual: the restart file has no rungs (written by global stepping)")
        sim.next_checkpoint = float(a["next_checkpoint"])
        if cfg["output"] == stored["output"]:
            sim.next_record, sim.next_profile = float(a["next_record"]), float(a["next_profile"])
            sim.map_index = int(a["map_index"])
        else:   # output settings changed: next outputs from now on
            out, u = cfg["output"], sim.time_unit
            sim.next_record = (math.floor(sim.t / (out["record_every"] * u)) + 1) * out["record_every"] * u
            sim.next_profile = (math.floor(sim.t / (out["profile_every"] * u)) + 1) * out["profile_every"] * u
            sim.map_index = sum(1 for tm in sim.map_times if tm * u <= sim.t)
            sim.next_checkpoint = sim.t
        r = sim.records
        r["time"] = list(ds["rec_time"].values)
        for k in ("x", "y", "vx", "vy", "m", "a", "e", "accreted"):
            r[k] = [row for row in ds[f"rec_{k}"].values]
        for k in ("disc_mass", "lost_inner", "lost_outer", "lz", "dt", "n"):
            r[k] = list(ds[f"rec_{k}"].values)
        sim.events = {"time": list(ds["acc_time"].values), "planet": list(ds["acc_planet"].values),
                      "mass": list(ds["acc_mass"].values)}
        if ds["r_edges"].size == sim.r_edges.size and np.allclose(ds["r_edges"].values, sim.r_edges):
            sim.profiles = {"time": list(ds["prof_time"].values),
                            "sigma": [row for row in ds["prof_sigma"].values],
                            "sigma_sph": [row for row in ds["prof_sigma_sph"].values]}
        if ds["map_sigma"].shape[1:] == (cfg["output"]["map_pixels"],) * 2:
            sim.maps = {"time": list(ds["map_time"].values), "sigma": [g for g in ds["map_sigma"].values]}
        sim._cs = sim._div = sim._vsig = None
        return sim

    def _load_state(self, ds):
        self.p = {k: ds[f"gas_{k}"].values.copy() for k in GAS_FIELDS}
        if "gas_rung" in ds and self.individual:
            self.p["rung"] = ds["gas_rung"].values.astype(np.int64)
        self.b = {k: ds[f"body_{k}"].values.copy() for k in ("x", "y", "vx", "vy", "m", "ax", "ay", "accreted")}
        if self.b["x"].size != 1 + self.n_planets:
            raise io.CheckpointError(f"restart file has {self.b['x'].size - 1} planets, parameters have {self.n_planets}")
        self._fixed_orbits_from_bodies()

    @classmethod
    def init_from(cls, ds: xr.Dataset, cfg: dict, log=None) -> "Simulation":
        """A new run (time 0, empty records) starting from another run's final state.

        Used to release planets after a relaxation: the particles and bodies are taken as they
        are, the planet modes (orbit, accretion) and output settings come from `cfg`.
        """
        stored = io.config_from_attr(ds.attrs["config"])
        for key in ("star_mass", "setup", "eos", "sph"):
            if stored[key] != cfg[key]:
                raise config_mod.ConfigError(f"{key}: differs from the state's run ({stored[key]!r} there)")
        sim = cls(cfg, log)
        sim._load_state(ds)
        sim.t = 0.0
        sim.t_offset = float(ds.attrs["t"]) + float(ds.attrs["t_offset"])
        sim.next_pid = int(ds.attrs["next_pid"])
        for k, pl in enumerate(cfg["planets"], start=1):
            if pl["accretion"] != "growing":
                sim.b["m"][k] = pl["mass"] * units.MJUP_MSUN
        sim.b["accreted"][:] = 0.0
        sim._fixed_orbits_from_bodies()
        if sim.star_free:
            sim._zero_momentum()
        sim.mass_initial = float(np.sum(sim.p["m"]))
        sim._evaluate(sim.p["vx"], sim.p["vy"], sim.p["sigma"])
        sim.dt_next = sim._timestep()
        if sim.individual:
            sim._assign_rungs()
        return sim
