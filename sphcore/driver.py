"""The run loop: steps until the end time, outputs on their cadence, restart files, a progress
line, and a clean stop on SIGTERM/SIGINT.

`run(sim, until, out_dir, keep)` advances to t >= until (in output time units), writing restart
files to out_dir every output.checkpoint_every and at the end (keeping the newest `keep`), each
with the CPU and wall seconds the run has taken so far over all its attempts; on
SIGTERM/SIGINT it finishes the current step, writes a restart file and raises KeyboardInterrupt
with the signal's name. A `SimulationError` leaves the restart files written so far. Returns
the final restart file's path.
"""
import math
import signal
import time as wallclock

from . import checkpoint


def run(sim, until, out_dir, keep=3):
    out = sim.params.output
    t_end = until * out.time_unit
    every = out.checkpoint_every
    if sim.next_checkpoint <= sim.t:
        sim.next_checkpoint = (math.floor(sim.t / every) + 1) * every
    previous = {}

    def _handler(signum, frame):
        sim.stop_requested = signal.Signals(signum).name

    for sig in (signal.SIGTERM, signal.SIGINT):
        try:
            previous[sig] = signal.signal(sig, _handler)
        except ValueError:   # not in the main thread
            pass
    wall0, cpu0 = wallclock.monotonic(), wallclock.process_time()
    c = sim.counters
    cpu_before, wall_before = c.cpu_seconds, c.wall_seconds   # earlier attempts (a resumed run)

    def write():
        c.cpu_seconds = cpu_before + wallclock.process_time() - cpu0
        c.wall_seconds = wall_before + wallclock.monotonic() - wall0
        return checkpoint.write(sim, out_dir, keep)

    last_progress = wall0
    steps0, t0 = sim.step_count, sim.t
    path = None
    try:
        sim.recorder.due(sim)
        while sim.t < t_end:
            sim.step()
            sim.recorder.due(sim)
            if sim.t >= sim.next_checkpoint:
                sim.next_checkpoint += every
                path = write()
            now = wallclock.monotonic()
            if now - last_progress >= out.progress_every:
                last_progress = now
                progress(sim, now - wall0, sim.step_count - steps0, t0, t_end)
            if sim.stop_requested:
                path = write()
                sim.log(f"stopped by {sim.stop_requested} at t = {sim.t / out.time_unit:.6g} "
                        f"{out.time_unit_name}; restart file {path}")
                raise KeyboardInterrupt(sim.stop_requested)
        path = write()
        progress(sim, wallclock.monotonic() - wall0, sim.step_count - steps0, t0, t_end)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return path


def progress(sim, wall, steps, t0, t_end):
    """One progress line: time reached, step, dt, N (the disc's particles, and the held annuli's),
    speed and the estimated time left."""
    out = sim.params.output
    u = out.time_unit
    rate = steps / wall if wall > 0 else 0.0
    frac = (sim.t - t0) / max(t_end - t0, 1e-300)
    eta = max(wall * (1 - frac) / frac, 0.0) if frac > 0 else float("nan")
    eta_s = f"{int(eta // 3600)}:{int(eta % 3600 // 60):02d}:{int(eta % 60):02d}" if math.isfinite(eta) else "?"
    n, n_disc = sim.gas.n, sim.gas.n_disc
    held = "" if n_disc == n else f" (+{n - n_disc} held)"
    sim.log(f"t = {sim.t / u:.4g}/{t_end / u:.4g} {out.time_unit_name}  step {sim.step_count}  "
            f"dt = {sim.dt_next / u:.3g}  N = {n_disc}{held}  "
            f"{rate:.1f} steps/s  {rate * n:.3g} particle-steps/s  ETA {eta_s}")
