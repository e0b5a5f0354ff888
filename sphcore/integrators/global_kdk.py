"""One global timestep for every particle: kick-drift-kick leapfrog with predicted velocities.

    v^{n+1/2} = v^n + dt/2 a^n,                  Sigma^{n+1/2} = Sigma^n + dt/2 dSigma^n
    r^{n+1}   = r^n + dt (v^{n+1/2} + x dv_XSPH^n)
    a^{n+1}   = a(r^{n+1}, v^{n+1/2} + dt/2 a^n, Sigma^{n+1/2} + dt/2 dSigma^n)
    v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1},        Sigma^{n+1} = Sigma^{n+1/2} + dt/2 dSigma^{n+1}

(the Sigma updates with continuity density only, as Sigma exp(dt dSigma/dt / Sigma)). Free
bodies take the same kicks and drift (their forces depend on positions only, so this is the
symplectic leapfrog); fixed-orbit bodies follow their Kepler orbit exactly. The timestep is
dt = safety * min(min_i min(C_cour h_i / (c_i + h_i |div_i| + v_sig,i), C_force sqrt(h_i / |a_i|),
C_visc h_i^2 / nu), the free bodies' limit). Every kick, drift and continuity update is made in
place in the particle fields.
"""
import numpy as np

from .. import failure
from ..physics import buffers
from ..pointwise import axpy, drift
from .common import advance_sigma, body_limit, dt_limits, particle_limits


def kick_torques(derivs, gas, bodies, free):
    """(hydrodynamic, gas-body gravity) torque of the last evaluation on the gas and the free
    bodies, sum m (x a_y - y a_x) (output.lz_budget; None without its per-row torques)."""
    if derivs is None or derivs.hydro_torque is None:
        return None
    return (float(np.dot(gas.m, derivs.hydro_torque)),
            float(np.dot(gas.m, derivs.gravity_torque)) + float(np.dot(bodies.m[free], derivs.body_torque[free])))


def book_kick(ledger, derivs, gas, bodies, free, half):
    """output.lz_budget: the L_z a kick of half a step gives, into the ledger: the hydrodynamic
    forces' (lz_scheme) and the gas-body gravity's (lz_gravity). The first kick of a resumed run
    has no evaluation of its own: the restart file's torques (ledger.kick_torques)."""
    torques = kick_torques(derivs, gas, bodies, free)
    if torques is None:
        torques, ledger.kick_torques = ledger.kick_torques, None
    if torques is not None:
        ledger.lz_scheme += half * torques[0]
        ledger.lz_gravity += half * torques[1]


class GlobalKDK:
    """The global-step integrator (module docstring; interface: `sphcore.integrators`)."""
    name = "global"

    def start(self, sim):
        sim.dt_next = self.timestep(sim)

    def dt_limits(self, sim):
        return dt_limits(sim)

    def timestep(self, sim):
        """The next step: safety * the smallest limit; a step below integrator.dt_floor stops the run."""
        dt = particle_limits(sim)
        dt_gas = float(dt.min()) if dt.size else np.inf
        dt_body = body_limit(sim)
        dt = sim.params.integrator.safety * min(dt_gas, dt_body) if np.isfinite(dt_gas) else dt_body
        failure.check_dt_floor(sim, dt)
        return dt

    def advance(self, sim):
        dt = sim.dt_next
        gas, b, ws = sim.gas, sim.bodies, sim.ws
        summation = sim.params.summation
        half = 0.5 * dt
        n = gas.n
        book = sim.lz_ledger
        if book is not None:   # the first half kick's share of the torques
            book_kick(book, sim.derivs, gas, b, sim.params.feels_gas, half)
        vx_half = axpy(gas.vx, half, gas.ax, gas.vx)
        vy_half = axpy(gas.vy, half, gas.ay, gas.vy)
        sig_half = advance_sigma(summation, gas.sigma, gas.dsigma, half, ws, gas.sigma)
        if book is not None:   # the XSPH share of the drift, dt m (w x v), every row (the held ones' reset books it back)
            book.lz_xsph += dt * float(np.dot(gas.m, gas.xsph_x * vy_half - gas.xsph_y * vx_half))
        gas.x = drift(gas.x, dt, vx_half, gas.xsph_x, gas.x)
        gas.y = drift(gas.y, dt, vy_half, gas.xsph_y, gas.y)
        free = sim.params.feels_gas
        b.vx[free] += half * b.ax[free]
        b.vy[free] += half * b.ay[free]
        b.x[free] += dt * b.vx[free]
        b.y[free] += dt * b.vy[free]
        sim.t += dt
        b.move_fixed(sim.t)
        gas.vx, gas.vy, gas.sigma = vx_half, vy_half, sig_half
        vx_pred = axpy(vx_half, half, gas.ax, ws.array("vx_pred", n))
        vy_pred = axpy(vy_half, half, gas.ay, ws.array("vy_pred", n))
        sig_pred = advance_sigma(summation, sig_half, gas.dsigma, half, ws, ws.array("sig_pred", n))
        if gas.buffer is not None:   # the held annuli on their orbits at t + dt
            buffers.hold(gas, b, sim.t, ((vx_pred, vy_pred),), book)
        # the evaluation reorders the particles (v_half among them) and the predictions
        sim.evaluate(vx_pred, vy_pred, sig_pred)
        gas = sim.gas
        sim.counters.updates += gas.n
        sim.counters.evaluations += 1
        if book is not None:   # the closing half kick's share
            book_kick(book, sim.derivs, gas, b, free, half)
        gas.vx = axpy(gas.vx, half, gas.ax, gas.vx)
        gas.vy = axpy(gas.vy, half, gas.ay, gas.vy)
        gas.sigma = advance_sigma(summation, gas.sigma, gas.dsigma, half, ws, gas.sigma)
        b.vx[free] += half * b.ax[free]
        b.vy[free] += half * b.ay[free]
        if gas.buffer is not None:
            buffers.hold(gas, b, sim.t, ledger=book)
        failure.check_energy(sim)
        sim.step_count += 1
        sim.remove_particles()
        sim.dt_next = self.timestep(sim)
