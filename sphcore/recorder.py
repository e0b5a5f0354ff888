"""What a run records on its cadence: scalar records, azimuthal profiles and Sigma maps.

`Recorder.due(sim)` takes every output whose time has come (several if a step jumped over
more than one): a record (planet positions, velocities, masses, osculating a and e relative to
the star, the star's position, accreted masses, disc mass between the boundaries, mass lost
per boundary (removed, or beyond the boundary in a held annulus), total angular momentum, particle
number, timestep) every output.record_every; an azimuthal Sigma(r) profile (mass in annuli, and
the mean particle Sigma) every output.profile_every; a kernel-interpolated Sigma map at each of
output.map_times. The restart file stores all of it (`checkpoint.py`).
"""
import numpy as np

from . import diagnostics

RECORD_KEYS = ("time", "x", "y", "vx", "vy", "m", "a", "e", "accreted", "disc_mass", "lost_inner", "lost_outer",
               "lz", "n", "dt", "star_x", "star_y")


class Recorder:
    """The records of one run and the times of the next outputs (module docstring)."""

    def __init__(self, output):
        self.output = output     # params.Output
        self.records = {k: [] for k in RECORD_KEYS}
        self.profiles = {"time": [], "sigma": [], "sigma_sph": []}
        self.maps = {"time": [], "sigma": []}
        self.next_record = 0.0
        self.next_profile = 0.0
        self.map_index = 0

    def due(self, sim):
        """Take the outputs due at sim.t."""
        out = self.output
        while sim.t >= self.next_record:
            self.record(sim)
            self.next_record += out.record_every
        while sim.t >= self.next_profile:
            self.profile(sim)
            self.next_profile += out.profile_every
        while self.map_index < len(out.map_times) and sim.t >= out.map_times[self.map_index]:
            self.map(sim)
            self.map_index += 1

    def record(self, sim):
        r, gas, b = self.records, sim.gas, sim.bodies
        a, e = b.elements()
        r["time"].append(sim.t)
        for key in ("x", "y", "vx", "vy", "m"):
            r[key].append(getattr(b, key)[1:].copy())
        r["a"].append(a)
        r["e"].append(e)
        r["accreted"].append(b.accreted[1:].copy())
        disc, beyond_in, beyond_out = sim.mass_split()   # the disc between its boundaries
        r["disc_mass"].append(disc)
        r["lost_inner"].append(sim.ledger.lost_inner + beyond_in)
        r["lost_outer"].append(sim.ledger.lost_outer + beyond_out)
        x, y, vx, vy, m = gas.own("x", "y", "vx", "vy", "m")   # without the held annuli, if any
        r["lz"].append(diagnostics.angular_momentum(x, y, vx, vy, m, b.x, b.y, b.vx, b.vy, b.m))
        r["n"].append(gas.n_disc)
        r["dt"].append(sim.dt_next)
        r["star_x"].append(float(b.x[0]))
        r["star_y"].append(float(b.y[0]))

    def profile(self, sim):
        gas, b = sim.gas, sim.bodies
        edges = self.output.r_edges
        x, y, m, sigma = gas.own("x", "y", "m", "sigma")   # without the held annuli, if any
        sig = diagnostics.azimuthal_profile(x, y, m, edges, centre=(b.x[0], b.y[0]))
        sig_sph = diagnostics.azimuthal_profile_sph(x, y, sigma, edges, centre=(b.x[0], b.y[0]))
        self.profiles["time"].append(sim.t)
        self.profiles["sigma"].append(np.asarray(sig, dtype=np.float64))
        self.profiles["sigma_sph"].append(np.asarray(sig_sph, dtype=np.float64))

    def map(self, sim):
        gas = sim.gas
        x, y, m, h = gas.own("x", "y", "m", "h")
        out = diagnostics.sigma_map(x, y, m, h, self.output.map_extent, self.output.map_pixels)
        grid = out[0] if isinstance(out, tuple) else out
        self.maps["time"].append(sim.t)
        self.maps["sigma"].append(np.asarray(grid, dtype=np.float64))
