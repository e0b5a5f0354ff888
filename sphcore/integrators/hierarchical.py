"""Individual timesteps: hierarchical power-of-two steps, one cycle between synchronisation points.

Each particle i makes KDK leapfrog steps of dt_max / 2^k_i (its rung). Times inside the cycle
are integer ticks (2^TICK_BITS per cycle). At each substep (the next end of a particle step,
or of a free body's step) all particles drift with their half-kicked velocity (+ XSPH) and the
bodies make one KDK step; the particles whose step ends then ("active") get new forces and
their closing half kick. Velocities and Sigma (continuity) of the others are predicted to the
current time from their last derivatives, and their Sigma / divergence / stress / pressure are
recomputed where an active particle needs them (the evaluation with `active`). An active
particle then takes its new rung: the one of its timestep limit, at least the fastest rung
among its candidate neighbours - wake_levels, and no slower than the current tick allows (a
step starts at a multiple of its length); then its opening half kick. An inactive particle
whose neighbour floor is now faster than its rung is woken (Saitoh & Makino 2009): its step is
cut at the next tick of the floor rung, and its half kick is corrected to the shortened step.
Accretion and the open boundaries are applied at every substep. At the end of the cycle all
particles are synchronised (all active in the last substep: v, Sigma, a as in global stepping),
and the rungs of the next cycle are assigned (`start`). The arrays are the workspace's buffers
and the updates are made in place (the same numpy operations as the expressions in the
comments).
"""
import math

import numpy as np

from .. import failure
from ..physics import buffers
from ..physics.gravity import body_accelerations
from ..physics.sinks import roche_radii
from ..pointwise import masked_min
from ..sph.neighbours import LEAF
from .common import advance_sigma, dt_limits, kick
from .substep import active_rungs, closing_kicks, drift_and_predict, opening_steps, wake_mask
from .timestep import (SUBSTEP_COST, TICK_BITS, WAKE_LEVELS, choose_dt_max, leaf_rung_floor, neighbour_rung_floor,
                       rungs_for, wake_up)


class Hierarchical:
    """The individual-step integrator (module docstring; interface: `sphcore.integrators`).

    wake_levels: a particle's rung may be at most this many levels slower than the fastest
    rung among its candidate neighbours (a large value switches the wake-up off). substep_cost:
    the fixed cost of a substep in updates per particle, in the choice of the cycle length
    (`timestep.choose_dt_max`; 0: the updates only)."""
    name = "individual"

    def __init__(self, wake_levels=WAKE_LEVELS, substep_cost=SUBSTEP_COST):
        self.wake_levels = wake_levels
        self.substep_cost = substep_cost
        self.body_rung = 0   # rung of the free bodies in the current cycle

    def dt_limits(self, sim):
        return dt_limits(sim)

    def _floor(self, sim, rung):
        """The slowest rung each particle may have: fastest rung among its candidate
        neighbours - wake_levels (`timestep.neighbour_rung_floor`)."""
        cstart, cleaf = sim.derivs.nb[:2]
        n, ws = rung.size, sim.ws
        return neighbour_rung_floor(rung, cstart, cleaf, LEAF, self.wake_levels, ws.array("rung_floor", n, dtype=np.int64),
                                    ws.array("rung_lmax", cstart.size, dtype=np.int64))

    def _leaf_floor(self, sim, rung):
        """`_floor` per leaf (`timestep.leaf_rung_floor`: a particle's is its leaf's), at most
        TICK_BITS."""
        cstart, cleaf = sim.derivs.nb[:2]
        ws = sim.ws
        floor = leaf_rung_floor(rung, cstart, cleaf, LEAF, self.wake_levels,
                                ws.array("rung_lmax", cstart.size, dtype=np.int64),
                                ws.array("leaf_floor", cstart.size - 1, dtype=np.int64))
        return np.minimum(floor, TICK_BITS, out=floor)

    @staticmethod
    def _rung_field(gas, ws):
        """An int64 array for gas.rung's next value that does not overlap the current one."""
        cur = gas.rung
        return ws.spare("rung", cur) if cur is not None and cur.size == gas.n else \
            ws.array("new_rung", gas.n, dtype=np.int64)

    def start(self, sim):
        """At a full synchronisation point (after an evaluation of all particles): the cycle
        length dt_next = dt_max (`timestep.choose_dt_max`), every particle's rung k (step
        dt_max / 2^k <= its limit), raised to within wake_levels of the fastest rung among its
        candidate neighbours, and the free bodies' rung."""
        gas, ws = sim.gas, sim.ws
        dt, dt_body = dt_limits(sim)
        n = dt.size
        allv = dt
        if np.isfinite(dt_body):
            allv = ws.array("dt_all", n + 1)
            allv[:n] = dt
            allv[n] = dt_body
        failure.check_dt_floor(sim, float(allv.min()))
        dt_max = choose_dt_max(allv, sim.params.integrator.max_levels, ws=ws, substep_cost=self.substep_cost)
        rung = rungs_for(dt, dt_max, ws)
        floor = self._floor(sim, rung)
        gas.rung = np.maximum(rung, floor, out=self._rung_field(gas, ws))
        self.body_rung = int(rungs_for(np.array([dt_body]), dt_max)[0]) if np.isfinite(dt_body) else 0
        sim.dt_next = dt_max

    def advance(self, sim):
        """One cycle t -> t + dt_max (module docstring)."""
        gas, b, ws = sim.gas, sim.bodies, sim.ws
        summation = sim.params.summation
        full_ticks = 1 << TICK_BITS
        dt_max = sim.dt_next
        tick = math.ldexp(dt_max, -TICK_BITS)
        t_start = sim.t
        n = gas.n
        # length = 2^(TICK_BITS - rung); t0 = 0, t1 = length; half = tick length / 2
        length = np.subtract(TICK_BITS, gas.rung, out=ws.array("length", n, dtype=np.int64))
        np.left_shift(1, length, out=length)
        gas.t0 = ws.array("cycle_t0", n, dtype=np.int64)
        gas.t0[:] = 0
        gas.t1 = ws.array("cycle_t1", n, dtype=np.int64)
        gas.t1[:] = length
        half = np.multiply(0.5 * tick, length, out=ws.array("half", n))
        kick(gas.vx, half, gas.ax, ws)
        kick(gas.vy, half, gas.ay, ws)
        gas.sigma = advance_sigma(summation, gas.sigma, gas.dsigma, half, ws, gas.sigma)
        free = sim.params.feels_gas
        body_len = 1 << (TICK_BITS - self.body_rung)
        tnow = 0
        while True:
            gas = sim.gas
            n = gas.n
            t_next = int(gas.t1.min())
            if free.any():
                t_next = min(t_next, (tnow // body_len + 1) * body_len)
            dt_sub = (t_next - tnow) * tick
            bh = 0.5 * dt_sub
            b.vx[free] += bh * b.ax[free]
            b.vy[free] += bh * b.ay[free]
            b.x[free] += dt_sub * b.vx[free]
            b.y[free] += dt_sub * b.vy[free]
            tnow = t_next
            sim.t = t_start + dt_max if tnow == full_ticks else t_start + tnow * tick
            b.move_fixed(sim.t)
            # x += dt (v + XSPH); velocities and Sigma at the current time, offset from the middle
            # of each step: tau = (tnow - (t0 + t1) / 2) tick; v_pred = v + tau a; active: t1 == tnow
            vx_pred, vy_pred, tau = ws.array("vx_pred", n), ws.array("vy_pred", n), ws.array("time_offset", n)
            active = ws.array("active", n, dtype=np.bool_)
            n_active = drift_and_predict(tnow, tick, dt_sub, gas.t0, gas.t1, gas.x, gas.y, gas.vx, gas.vy, gas.xsph_x,
                                         gas.xsph_y, gas.ax, gas.ay, vx_pred, vy_pred, tau, active)
            sig_pred = advance_sigma(summation, gas.sigma, gas.dsigma, tau, ws, ws.array("sig_pred", n))
            if gas.buffer is not None:   # the held annuli on their orbits now
                buffers.hold(gas, b, sim.t, ((vx_pred, vy_pred),))
            if n_active:
                d = sim.evaluate(vx_pred, vy_pred, sig_pred, active)
                vx_pred, vy_pred = d.vx, d.vy
                sim.counters.gradient_rows += d.rows
            else:   # a substep of the free bodies only: their accelerations
                body_accelerations(b, free, sim.params.delta, gas.x, gas.y, gas.m, roche_radii(sim.params, b))
            gas = sim.gas
            n = gas.n
            sim.counters.updates += n_active
            sim.counters.evaluations += 1
            # closing half kick of the active: half = where(active, tick (t1 - t0) / 2, 0)
            half = ws.array("half", n)
            closing_kicks(tick, gas.t0, gas.t1, active, gas.vx, gas.vy, gas.ax, gas.ay, half)
            if not summation:   # sigma = where(active, advance(sigma, half), sigma)
                np.copyto(gas.sigma, advance_sigma(summation, gas.sigma, gas.dsigma, half, ws, ws.array("sig_adv", n)),
                          where=active)
            b.vx[free] += bh * b.ax[free]
            b.vy[free] += bh * b.ay[free]
            if tnow == full_ticks:
                break
            if n_active:
                self._new_rungs(sim, tnow, active)
                for hook in sim.hooks.on_substep:
                    hook(sim, tnow)
            if gas.buffer is not None:   # kicks and wake-ups moved them: back on their orbits
                buffers.hold(gas, b, sim.t, ((vx_pred, vy_pred),))
            # the velocities now: the active ones are synchronised, the others predicted
            np.copyto(vx_pred, gas.vx, where=active)
            np.copyto(vy_pred, gas.vy, where=active)
            sim.remove_particles((vx_pred, vy_pred))
        gas = sim.gas
        gas.t0 = gas.t1 = None
        if gas.buffer is not None:
            buffers.hold(gas, b, sim.t)
        failure.check_energy(sim)
        sim.step_count += 1
        sim.remove_particles()
        self.start(sim)

    def _new_rungs(self, sim, tnow, active):
        """Rungs, step ends and opening half kicks of the particles active at tick tnow, then the
        wake-up of inactive particles whose neighbours became too fast (module docstring)."""
        gas, ws = sim.gas, sim.ws
        n = gas.n
        tick = math.ldexp(sim.dt_next, -TICK_BITS)
        dt, _ = dt_limits(sim, active)   # the active rows' limits (the others are not read)
        failure.check_dt_floor(sim, masked_min(dt, active))
        k_sync = TICK_BITS - ((tnow & -tnow).bit_length() - 1)   # slowest rung with a step starting now
        # rung[active] = max(rungs_for(dt[active]), k_sync), then at least the neighbour floor:
        # its step [tnow, tnow + length] and its opening half kick (`substep.opening_steps`)
        rung = active_rungs(dt, sim.dt_next, k_sync, active, gas.rung, self._rung_field(gas, ws))
        floor = self._leaf_floor(sim, rung)
        half = ws.array("half", n)
        opening_steps(tnow, tick, floor, LEAF, active, rung, gas.t0, gas.t1, gas.vx, gas.vy, gas.ax, gas.ay, half)
        summation = sim.params.summation
        if not summation:
            np.copyto(gas.sigma, advance_sigma(summation, gas.sigma, gas.dsigma, half, ws, ws.array("sig_adv", n)),
                      where=active)
        # wake-up: the active particles' new rungs raise the floor of their inactive neighbours
        floor = self._leaf_floor(sim, rung)
        wake = ws.array("wake", n, dtype=np.bool_)
        if wake_mask(floor, LEAF, rung, active, wake):   # the step of a woken particle is cut at the next tick of its floor rung
            cut = ws.array("wake_cut", n)
            woken = wake_up(wake, floor, LEAF, rung, gas.t0, gas.t1, gas.vx, gas.vy, gas.x, gas.y, gas.ax, gas.ay,
                            tnow, tick, cut)
            if woken and not summation:   # Sigma back by the half kick's continuity step (rare)
                k_woken = int(np.count_nonzero(wake))
                gas.sigma[wake] = advance_sigma(summation, gas.sigma[wake], gas.dsigma[wake], -cut[wake], ws,
                                                np.empty(k_woken))
            sim.counters.woken += woken
        gas.rung = rung
