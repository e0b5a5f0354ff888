"""What both integrators share: the timestep limits and the continuity update."""
import math

import numpy as np

from ..sph.leafpass import every_row
from .timestep import particle_timesteps


def particle_limits(sim, active=None, factor=1.0):
    """factor * min(Courant, force, viscous) limit of every particle from the last evaluation
    (without the safety factor for factor 1; `timestep.particle_timesteps`), in the workspace
    buffer "dt"; with active (bool) only those rows are written. The held annuli
    (`physics/buffers.py`) follow their orbits exactly and set no limit (inf)."""
    it, gas, d, ws = sim.params.integrator, sim.gas, sim.derivs, sim.ws
    rows = None if active is None else active.view(np.uint8)
    return sim.timer("particle_timesteps", particle_timesteps, gas.h, gas.ax, gas.ay, d.cs, d.div, d.vsig,
                     it.courant, it.force, it.viscous, sim.params.nu, ws.array("dt", gas.n), gas.buffer,
                     every_row(rows, gas.n, ws), factor)


def body_limit(sim):
    """The free bodies' limit: the shortest orbital period about the star over
    integrator.body_steps_per_orbit (inf without free bodies; a fixed orbit is exact at any step)."""
    b, feels_gas = sim.bodies, sim.params.feels_gas
    dt_body = np.inf
    for k in range(1, b.x.size):
        if not feels_gas[k]:
            continue
        sep = math.hypot(b.x[k] - b.x[0], b.y[k] - b.y[0])
        period = 2 * math.pi * math.sqrt(sep ** 3 / (b.m[0] + b.m[k]))
        dt_body = min(dt_body, period / sim.params.integrator.body_steps_per_orbit)
    return dt_body


def dt_limits(sim, active=None):
    """safety * (per-particle limit) and safety * the free bodies' limit; with active (bool) the
    particle limits of those rows only (the others are left as they were)."""
    safety = sim.params.integrator.safety
    return particle_limits(sim, active, safety), safety * body_limit(sim)


def advance_sigma(summation, sigma, dsigma, dt, ws, out):
    """Continuity over dt as Sigma exp(dt dSigma/dt / Sigma) = Sigma exp(-div dt): second order
    like the linear update, and Sigma stays positive for any divergence (an edge particle that
    loses its neighbours no longer drives Sigma through zero). Summation: sigma unchanged.
    out (may be sigma itself): the result's array; dt a scalar or an array (individual steps)."""
    if summation:
        return sigma
    rate = ws.array("continuity", sigma.size)
    np.multiply(dt, dsigma, out=rate)
    np.divide(rate, sigma, out=rate)
    np.exp(rate, out=rate)
    return np.multiply(sigma, rate, out=out)


def kick(v, half, a, ws):
    """v += half * a in place (half an array: the same operations as v + half * a)."""
    step = np.multiply(half, a, out=ws.array("kick", v.size))
    return np.add(v, step, out=v)
