"""The run: one object owns the state of a simulation and composes the parts that advance it.

    params.RunParams      the parameters in code units (built once from the configuration)
    state.Gas, Bodies     the particles and the star + planets
    derivs.evaluate       one evaluation of every time derivative (both integrators)
    integrators.*         global KDK leapfrog, or hierarchical individual timesteps
    physics.sinks         accretion and the open boundaries
    failure               checks and error messages
    recorder.Recorder     records, profiles, maps on their cadence
    checkpoint            restart files; driver: the run loop

Frame: with only fixed-orbit planets the star sits at the origin and feels nothing. As soon as
one planet is free, the star is integrated too: an inertial frame in which the star feels the
planets and all gas, with the total momentum set to zero at release.

Public API for scripts, tests and benchmarks: `from_config`, `from_dataset`, `init_from`,
`step()`, `run()`, `evaluate()`, `remove_particles()`, `to_dataset()`, `write_checkpoint()`,
the state (`gas`, `bodies`, `derivs`, `t`, `dt_next`, `step_count`, `ledger`, `counters`,
`recorder`, `params`, `integrator`, `ws`), `roche_radii()`, `elements()`, `energy_ratio()`,
`hooks` (callables run after each step, on each removal, after each substep's rung update)
and `timer` (per-pass timing).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from . import checkpoint, config as config_mod, driver, failure, initial, integrators, io
from .derivs import direct, evaluate
from .failure import SimulationError  # noqa: F401  (part of the API: raised by every failing run)
from .params import RunParams, edge_buffers, law_from_config
from .physics import buffers, damping, sinks, splitting
from .recorder import Recorder
from .state import Bodies, Counters, Gas, Ledger
from .workspace import Workspace


@dataclass
class Hooks:
    """Callables a script can add to watch a run without changing it."""
    on_step: list = field(default_factory=list)      # f(sim) after every step (cycle)
    on_removal: list = field(default_factory=list)   # f(sim, code) before particles are removed (`sinks`)
    on_substep: list = field(default_factory=list)   # f(sim, tnow) after the rung update of a substep


class Simulation:
    """State, parameters and records of one run (code units inside)."""

    def __init__(self, cfg: dict, log=None):
        self.cfg = cfg
        self.params = RunParams.from_config(cfg)
        self.log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
        self.integrator = integrators.make(self.params)
        self.ws = Workspace()          # the step's reusable arrays (`workspace.py`)
        self.gas: Gas | None = None
        self.bodies: Bodies | None = None
        self.derivs = None             # the last evaluation's `state.Derivs`
        self.t = 0.0
        self.t_offset = 0.0            # time of the state a run was initialised from (init_from)
        self.step_count = 0
        self.dt_next = 0.0
        self.next_pid = 0
        self.mass_initial = 0.0
        self.next_checkpoint = 0.0
        self.stop_requested = None
        self.damping_table = None      # target (r, v_phi) of the wave-damping zones (`physics/damping.py`)
        self.edge_reference = None     # (M_in, M_out) of the disc's edge annuli at the start (`buffers.follow`)
        self.edge_scale = (1.0, 1.0)   # the held annuli's Sigma over Sigma_0 at a follow / outflow edge
        self.edge_drift = (math.nan, math.nan)   # a conveyor annulus's radial speed [code] (`buffers.convey`)
        self.ledger = Ledger()
        # output.lz_budget: the ledger that books the L_z the method does not conserve (`Ledger`)
        self.lz_ledger = self.ledger if cfg["output"]["lz_budget"] else None
        self.counters = Counters()
        self.recorder = Recorder(self.params.output)
        self.hooks = Hooks()
        self.timer = direct

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, cfg: dict, log=None) -> "Simulation":
        """Initial conditions of the configured setup at t = 0."""
        sim = cls(cfg, log)
        c, par = cfg, sim.params
        nnb = c["sph"]["n_neighbours"]
        if c["setup"] == "disc":
            d = c["disc"]
            gas = initial.disc_particles(d["n_particles"], d["r_in"], d["r_out"], d["mass"],
                                         d["sigma_slope"], par.m_star, par.h_over_r, seed=d["seed"],
                                         pressure_corrected=d["pressure_corrected"], n_neighbours=nnb,
                                         buffer=edge_buffers(d)[0], buffer_out=edge_buffers(d)[1],
                                         law=law_from_config(c))
        else:
            rg = c["ring"]
            gas = initial.ring_particles(rg["n_particles"], rg["tau0"], rg["x_min"], rg["x_max"],
                                         rg["mass"], rg["r0"], par.m_star, par.h_over_r, seed=rg["seed"],
                                         pressure_corrected=True, n_neighbours=nnb)
        fields = {k: np.ascontiguousarray(gas[k], dtype=np.float64) for k in ("x", "y", "vx", "vy", "m", "sigma", "h")}
        n = fields["x"].size
        sim.gas = Gas(**fields, pid=np.arange(n, dtype=np.int64), buffer=gas.get("buffer"))
        sim.next_pid = n
        b = sim.bodies = Bodies.zeros(1 + par.n_planets)
        b.m[0] = par.m_star
        for k, pl in enumerate(par.planets, start=1):
            b.x[k], b.y[k], b.vx[k], b.vy[k] = initial.circular_body(pl.a, pl.mass, par.m_star, e=pl.e, phase=pl.phase)
            b.m[k] = pl.mass
        b.fix_orbits(par.planets, sim.t)
        sim._start(fresh=True)
        return sim

    @classmethod
    def from_dataset(cls, ds, cfg: dict | None = None, log=None) -> "Simulation":
        """Continue a run exactly from a restart file. `cfg` may differ from the stored
        parameters only in output settings; a change of any physics field is refused with the
        fields named."""
        stored = io.config_from_attr(ds.attrs["config"])
        if cfg is None:
            cfg = stored
        else:
            changed = config_mod.diff_physics(stored, cfg)
            if changed:
                raise io.CheckpointError("the restart file was written with different physics parameters: "
                                         + ", ".join(changed) + " (start a new run with --init-from instead)")
        sim = cls(cfg, log)
        checkpoint.restore(sim, ds, stored)
        return sim

    @classmethod
    def init_from(cls, ds, cfg: dict, log=None) -> "Simulation":
        """A new run (time 0, empty records) from another run's final state: the particles and
        bodies as they are, the planet modes (orbit, accretion) and outputs from `cfg`."""
        stored = io.config_from_attr(ds.attrs["config"])
        for key in ("star_mass", "setup", "eos", "sph"):
            if stored[key] != cfg[key]:
                raise config_mod.ConfigError(f"{key}: differs from the state's run ({stored[key]!r} there)")
        sim = cls(cfg, log)
        checkpoint.init_from(sim, ds)
        sim._start(fresh=False)
        return sim

    def _start(self, fresh):
        """Zero momentum (free star), the initial mass, one evaluation, the equilibrium start
        (a new run only), the damping zones' target, the first timestep."""
        if self.params.star_free:
            self.bodies.zero_momentum(self.gas)
        self.mass_initial = self.gas.disc_mass()
        g = self.gas
        if g.buffer is not None and g.b_r is None:   # a new run with held annuli: their orbits
            d = self.cfg["disc"]
            buffers.set_orbits(g, self.bodies, self.t, self.params.m_star, self.params.h_over_r, d["sigma_slope"])
        if g.buffer is not None and g.b_vr is None:   # a restart file from before the conveyor edge
            g.b_vr = np.zeros(g.n)
        self.evaluate(g.vx, g.vy, g.sigma, resume=not fresh)
        if fresh and self.params.equilibrium_start != "none":
            self._equilibrium_start()
        edges = self.params.edges
        if edges is not None and edges.any_follow and self.edge_reference is None:   # the edge annuli now
            self.edge_reference = buffers.edge_masses(g, self.bodies, edges)
        if self.params.damping is not None:
            self.damping_table = damping.target_table(self.gas, self.bodies, self.params.damping)
        self.integrator.start(self)

    def _equilibrium_start(self):
        """disc.equilibrium_start: v_r = 0 and v_phi^2 = -r a_r from the evaluation just made
        (`initial.equilibrium_vphi`), then a new evaluation with these velocities."""
        g, b, d = self.gas, self.bodies, self.cfg["disc"]
        own = g.disc()   # the bins average the disc's own particles, not the held annuli
        weights = g.m if own is None else np.where(own, g.m, 0.0)
        n_bins = max(20, int((d["r_out"] - d["r_in"]) / (0.25 * float(np.median(g.own("h")[0])))))
        vphi = initial.equilibrium_vphi(g.x, g.y, g.ax, g.ay, weights, b.x[0], b.y[0], d["equilibrium_start"],
                                        d["r_in"], d["r_out"], n_bins)
        dx, dy = g.x - b.x[0], g.y - b.y[0]
        r = np.hypot(dx, dy)
        g.vx = np.ascontiguousarray(-vphi * dy / r)
        g.vy = np.ascontiguousarray(vphi * dx / r)
        if self.params.star_free:
            b.zero_momentum(g)
        self.evaluate(g.vx, g.vy, g.sigma)

    # ------------------------------------------------------------------ the step and its parts
    def step(self):
        """One step of the integrator (one cycle with individual timesteps), the wave-damping
        zones over it, then the hooks."""
        t0 = self.t
        self.integrator.advance(self)
        if self.damping_table is not None:
            damping.apply(self.gas, self.bodies, self.params.m_star, self.params.damping, self.damping_table,
                          self.t - t0, self.lz_ledger)
        edges = self.params.edges
        if edges is not None and edges.any_follow:   # the held annuli's Sigma after the disc's edges
            self.edge_scale = buffers.follow(self.gas, self.bodies, edges, self.edge_reference, self.lz_ledger)
        if edges is not None and edges.any_conveyor:   # the conveyor annuli move with the edges' flow
            self.edge_drift = buffers.convey(self.gas, self.bodies, edges, self.t, self.t - t0, self.params.m_star,
                                             self.params.h_over_r)
        if self.params.split is not None:   # the halves enter the neighbour structure: all evaluated anew
            k, self.next_pid = splitting.split(self.gas, self.bodies.x[0], self.bodies.y[0], self.params.split,
                                               self.next_pid, self.ws)
            if k:
                self.counters.split += k
                self.evaluate(self.gas.vx, self.gas.vy, self.gas.sigma)
                self.integrator.start(self)
        for hook in self.hooks.on_step:
            hook(self)

    def evaluate(self, vx, vy, sigma, active=None, resume=False):
        """All time derivatives (`derivs.evaluate`), then the finite checks; returns the Derivs.
        The particles are sorted along the Hilbert curve first at every sph.sort_every-th
        evaluation with global steps (counters.sort_phase, kept in the restart files), at every
        full evaluation with individual steps. resume: the first evaluation of a resumed run with
        global steps, which re-evaluates the state in the order it was written (as the
        uninterrupted run had it) and does not count."""
        if self.params.integrator.individual:
            sort = True
        elif resume:
            sort = False
        else:
            sort = self.counters.sort_phase == 0
            self.counters.sort_phase = (self.counters.sort_phase + 1) % self.params.sort_every
        self.derivs = evaluate(self.params, self.gas, self.bodies, vx, vy, sigma, self.ws, active, self.timer, sort,
                               held_forces=self.lz_ledger is not None)
        failure.check_finite(self, None if active is None or active.all() else active)
        return self.derivs

    def remove_particles(self, vel=None):
        """Accretion and open boundaries (`physics.sinks`); vel: the gas velocities now, if not
        gas.vx, gas.vy. Stops the run when no particle is left."""
        hooks = [lambda code, f=f: f(self, code) for f in self.hooks.on_removal]
        sinks.remove_particles(self.params, self.gas, self.bodies, self.derivs, self.ledger, self.t, self.ws,
                               vel, hooks)
        failure.check_particles_left(self)

    # ------------------------------------------------------------------ diagnostics
    def roche_radii(self):
        """Eggleton Roche radius of each body (0 for the star), eq. 24."""
        return sinks.roche_radii(self.params, self.bodies)

    def mass_split(self):
        """(disc, beyond_in, beyond_out): the gas mass between the disc's boundaries and beyond
        them on its way through the held annuli (`physics.sinks.mass_split`)."""
        return sinks.mass_split(self.params, self.gas, self.bodies)

    def elements(self):
        """Osculating (a, e) of each planet relative to the star."""
        return self.bodies.elements()

    def energy_ratio(self):
        """(max_i v_i^2 r_i / (G M_star), i), the quantity of the energy check."""
        return failure.energy_ratio(self.gas, self.bodies)

    # ------------------------------------------------------------------ running, restart files
    def run(self, until, out_dir, keep=3):
        """Advance to t >= until (output time units) with restart files in out_dir (`driver.run`)."""
        return driver.run(self, until, out_dir, keep)

    def to_dataset(self):
        return checkpoint.to_dataset(self)

    def write_checkpoint(self, out_dir, keep=3):
        return checkpoint.write(self, out_dir, keep)
