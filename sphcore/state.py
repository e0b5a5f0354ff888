"""The state a run carries from step to step: the gas particles, the bodies, the last
evaluation's results, the mass ledger and the counters.

- `Gas`: the SPH particles as a struct of arrays (positions, velocities, masses, Sigma, h, the
  time derivatives of the last evaluation, ids; during a cycle of individual steps also the
  rungs and step ends). `reorder` sorts them along the Hilbert curve into the spare half of
  each field's double buffer; `compact` removes particles in place.
- `Bodies`: the star (index 0) and the planets, with the prescribed Kepler orbits of the fixed
  ones.
- `Derivs`: what an evaluation computed besides the derivative fields of `Gas` (c_s, div,
  v_sig, neighbour counts, the neighbour structure, and the pass inputs that a failure
  diagnosis re-evaluates).
- `Ledger`: mass removed through each boundary and accreted by each planet, with times.
- `Counters`: particle updates, evaluations, wake-ups, gradient rows (for benchmarks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import analytic
from .pointwise import compact, gathered
from .sph.neighbours import hilbert_order

GAS_FIELDS = ("x", "y", "vx", "vy", "m", "sigma", "h", "ax", "ay", "dsigma", "xsph_x", "xsph_y", "pid")
CYCLE_FIELDS = ("rung", "t0", "t1")   # individual steps: rung of the next step; step [t0, t1] in ticks
BUFFER_FIELDS = ("buffer", "b_r", "b_omega", "b_phase", "b_sigma", "b_vr")   # held annuli (`physics/buffers.py`)
BODY_FIELDS = ("x", "y", "vx", "vy", "m", "ax", "ay", "accreted")


class Gas:
    """The particles (module docstring); a field is None until it is first computed."""
    FIELDS = GAS_FIELDS
    __slots__ = GAS_FIELDS + CYCLE_FIELDS + BUFFER_FIELDS + ("_extra",)

    def __init__(self, **arrays):
        for name in GAS_FIELDS + CYCLE_FIELDS + BUFFER_FIELDS:
            setattr(self, name, arrays.pop(name, None))
        if arrays:
            raise TypeError(f"Gas: unknown fields {sorted(arrays)}")
        self._extra = {}

    @property
    def n(self):
        return self.x.size

    def arrays(self):
        """(name, array) of every field that is set (the restart fields, the cycle's, the held annuli's)."""
        for name in GAS_FIELDS + CYCLE_FIELDS + BUFFER_FIELDS:
            a = getattr(self, name)
            if a is not None:
                yield name, a

    def reorder(self, ws, vx, vy, sigma):
        """Sort every field along the Hilbert curve (each into the half of its double buffer
        that it does not occupy), with the velocities and densities (vx, vy, sigma) of the
        coming evaluation, which are not fields; returns those three, reordered."""
        order = hilbert_order(self.x, self.y, ws)
        for name, a in list(self.arrays()) + [("_vx", vx), ("_vy", vy), ("_sig", sigma)]:
            out = gathered(a, order, ws.spare(name, a))
            if name.startswith("_"):
                self._extra[name] = out
            else:
                setattr(self, name, out)
        extra = self._extra
        return extra.pop("_vx"), extra.pop("_vy"), extra.pop("_sig")

    def disc(self):
        """Mask of the disc's own particles (all but the held annuli), or None when there are none held."""
        return None if self.buffer is None else self.buffer == 0

    def own(self, *names):
        """The named fields of the disc's own particles (the held annuli left out): the arrays
        themselves without held annuli, else copies of their disc rows."""
        d = self.disc()
        return tuple(getattr(self, k) if d is None else getattr(self, k)[d] for k in names)

    @property
    def n_disc(self):
        """Number of the disc's own particles (all but the held annuli)."""
        d = self.disc()
        return self.n if d is None else int(np.count_nonzero(d))

    def disc_mass(self):
        return float(self.own("m")[0].sum())

    def compact(self, code):
        """Remove the particles with code != 0, in place and in order."""
        for name, a in list(self.arrays()):
            setattr(self, name, compact(a, code))

    def output(self, name, ws):
        """The array to write field `name`'s new value into: the field's own array (its contents
        are about to be overwritten, whether or not the particles were just reordered), or a
        workspace buffer while the field is not set yet (the first evaluation) or has another
        length."""
        a = getattr(self, name)
        n = self.x.size
        return a if a is not None and a.shape[0] == n else ws.array("new_" + name, n)


class Bodies:
    """Star (index 0) and planets (1..n): arrays of 1 + n_planets, code units."""
    FIELDS = BODY_FIELDS
    __slots__ = BODY_FIELDS + ("fixed_orbit",)

    def __init__(self, **arrays):
        for name in BODY_FIELDS:
            setattr(self, name, arrays.pop(name))
        if arrays:
            raise TypeError(f"Bodies: unknown fields {sorted(arrays)}")
        self.fixed_orbit = []   # per planet: (a, e, mu, pomega, t_peri) of its prescribed orbit, or None

    @classmethod
    def zeros(cls, n_bodies):
        return cls(**{k: np.zeros(n_bodies) for k in BODY_FIELDS})

    def arrays(self):
        for name in BODY_FIELDS:
            yield name, getattr(self, name)

    def fix_orbits(self, planets, t):
        """The osculating orbit (relative to the star) of each planet with orbit 'fixed', to be
        followed exactly from time t on."""
        self.fixed_orbit = []
        for k, pl in enumerate(planets, start=1):
            if pl.orbit != "fixed":
                self.fixed_orbit.append(None)
                continue
            dx, dy = self.x[k] - self.x[0], self.y[k] - self.y[0]
            dvx, dvy = self.vx[k] - self.vx[0], self.vy[k] - self.vy[0]
            mu = self.m[0] + self.m[k]
            el = analytic.orbital_elements(dx, dy, dvx, dvy, mu)
            a, e = float(el.a), float(el.e)
            # time since pericentre from the mean anomaly
            mean_anom = (float(el.mean_longitude) - float(el.pomega)) % (2 * math.pi) if e > 1e-12 else \
                float(math.atan2(dy, dx)) % (2 * math.pi)
            n_mean = math.sqrt(mu / a ** 3)
            pomega = float(el.pomega) if e > 1e-12 else 0.0
            self.fixed_orbit.append((a, e, mu, pomega, t - mean_anom / n_mean))

    def move_fixed(self, t):
        """Put the fixed-orbit planets where their prescribed orbits are at time t."""
        for k, orb in enumerate(self.fixed_orbit, start=1):
            if orb is None:
                continue
            a, e, mu, pomega, t_peri = orb
            x, y, vx, vy = analytic.kepler_orbit(a, e, mu, t, pomega=pomega, t_peri=t_peri)
            self.x[k], self.y[k] = self.x[0] + float(x), self.y[0] + float(y)
            self.vx[k], self.vy[k] = self.vx[0] + float(vx), self.vy[0] + float(vy)

    def zero_momentum(self, gas):
        """Give the star the velocity that makes the total momentum (disc gas + bodies) zero."""
        m, vx, vy = gas.own("m", "vx", "vy")
        px = np.sum(m * vx) + np.sum(self.m[1:] * self.vx[1:])
        py = np.sum(m * vy) + np.sum(self.m[1:] * self.vy[1:])
        self.vx[0] = -px / self.m[0]
        self.vy[0] = -py / self.m[0]

    def elements(self):
        """Osculating (a, e) of each planet relative to the star."""
        dx, dy = self.x[1:] - self.x[0], self.y[1:] - self.y[0]
        dvx, dvy = self.vx[1:] - self.vx[0], self.vy[1:] - self.vy[0]
        el = analytic.orbital_elements(dx, dy, dvx, dvy, self.m[0] + self.m[1:])
        return np.atleast_1d(el.a), np.atleast_1d(el.e)


class Derivs:
    """The results of one evaluation that are not fields of `Gas` (module docstring). Arrays
    are workspace buffers, valid until the next evaluation."""
    PER_PARTICLE = ("cs", "div", "vsig", "n_nb", "hydro_torque", "gravity_torque")   # kept aligned with the particles on removal
    __slots__ = ("vx", "vy", "sigma", "cs", "pressure", "div", "tau", "vsig", "n_nb", "nb", "eps2", "roche",
                 "xsph", "gradv", "tinv", "rows", "hydro_torque", "gravity_torque", "body_torque")

    def __init__(self, **values):
        for name in ("hydro_torque", "gravity_torque", "body_torque"):   # output.lz_budget only
            values.setdefault(name, None)
        for name in self.__slots__:
            setattr(self, name, values.pop(name))
        if values:
            raise TypeError(f"Derivs: unknown fields {sorted(values)}")

    def compact(self, code, n):
        """Remove the particles with code != 0 from the per-particle results (arrays of n)."""
        for name in self.PER_PARTICLE:
            a = getattr(self, name)
            if a is not None and a.shape[0] == n:
                setattr(self, name, compact(a, code))


@dataclass
class Ledger:
    """Where the mass went: lost through the open boundaries, and every accretion event. With
    output.lz_budget, where the angular momentum L_z (about the origin) went: taken by the held
    annuli's resets to their orbits and masses (`buffers.hold`, `buffers.follow`) and by the
    damping zones (`damping.apply`), added by the hydrodynamic torques, the XSPH drift and the
    gas-body gravity (`integrators.global_kdk`), so that

        L_disc + L_bodies + L_held - L_held(0) + lz_held + lz_damping - lz_scheme - lz_xsph - lz_gravity

    (plus what left through the edges and at accretion) is L(0) to round-off (tests/test_lz_budget.py)."""
    lost_inner: float = 0.0
    lost_outer: float = 0.0
    lz_held: float = 0.0      # sum over resets of L_z(held, before) - L_z(held, after)
    lz_damping: float = 0.0   # sum over the zones' updates of L_z(gas, before) - L_z(gas, after)
    lz_scheme: float = 0.0    # L_z the hydrodynamic forces add to the gas, held rows included (their pairs'
                              # torques do not cancel: the shear stress and the MFM faces are not central)
    lz_xsph: float = 0.0      # L_z the XSPH drift adds to the gas, held rows included (r moved along v + dv_XSPH)
    lz_gravity: float = 0.0   # L_z the gravity between gas and bodies adds to both: not 0, as a free planet feels
                              # the gas outside its Roche lobe only (softened by delta, eq. 23) and a fixed one none
    kick_torques: tuple | None = None   # a resumed run's first kick: the torques of the restart file's state
    events: dict = field(default_factory=lambda: {"time": [], "planet": [], "mass": []})

    def lz_booked(self):
        """The booked channels' term of the identity in the docstring,
        lz_held + lz_damping - lz_scheme - lz_xsph - lz_gravity."""
        return self.lz_held + self.lz_damping - self.lz_scheme - self.lz_xsph - self.lz_gravity


@dataclass
class Counters:
    """Work done so far (benchmarks compare integrators with these)."""
    updates: int = 0          # particle updates: force evaluations + closing kicks
    evaluations: int = 0      # force evaluations (global: one per step; individual: one per substep)
    woken: int = 0            # individual steps: particles woken by a faster neighbour
    gradient_rows: int = 0    # individual steps: rows of the gradient pass (Derivs.rows)
    sort_phase: int = 0       # global steps: evaluations since the last Hilbert sort, modulo sph.sort_every
    split: int = 0            # particles split in two (disc.split_h_over_H; physics/splitting.py)
    # CPU and wall time of the run loop, summed over every attempt (resumes included); not work,
    # so two runs that did the same work compare equal whatever they took
    cpu_seconds: float = field(default=0.0, compare=False)
    wall_seconds: float = field(default=0.0, compare=False)
