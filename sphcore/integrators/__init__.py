"""Time integrators. Each is one class with the same small interface:

- `start(sim)`: after an evaluation of every particle at a synchronisation point (a new run, a
  release from a relaxed state), set `sim.dt_next` (and whatever the integrator keeps, e.g.
  the rungs);
- `advance(sim)`: one step (global) or one cycle between synchronisation points
  (hierarchical), with accretion and the open boundaries applied; on return the particles
  are synchronised (v, Sigma and a at sim.t) and `sim.dt_next` is set;
- `dt_limits(sim)`: the per-particle timestep limits (times the safety factor) from the last
  evaluation, and the free bodies' limit.

Both use the run's one evaluation (`sim.evaluate`), its checks and its removal of particles.
"""
from .global_kdk import GlobalKDK
from .hierarchical import Hierarchical


def make(params):
    """The integrator the parameters ask for (integrator.individual)."""
    return Hierarchical() if params.integrator.individual else GlobalKDK()
