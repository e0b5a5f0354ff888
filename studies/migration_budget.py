"""Angular-momentum budget of a migrating, accreting planet: how much of the change of its
semi-major axis comes from the gas it accretes and how much from the torques on it.

Docs: docs/results.md, "Migration (Figs. 5, 6)": the growing planet's angular-momentum budget table.
Command: NUMBA_NUM_THREADS=2 python studies/migration_budget.py --init results/runs/migration_relax/final.nc
    --params results/runs/migration_growing/restart/*/params.yaml --years 15000

    NUMBA_NUM_THREADS=2 python studies/migration_budget.py \
        --init results/runs/migration_relax/final.nc --params PARAMS.yaml [--years 15000]

Starts a new run from --init (as the workflow's `release` rule does) with the parameters in
--params (e.g. the `params.yaml` of the migration_growing run's restart directory) and steps
it for --years, watching it without changing it:

- around every call of `remove_particles` the planet's angular momentum about the star,
  L_p = m_p (r_p - r_s) x (v_p - v_s), is taken before and after; the jumps are the accretion
  part. The accretion step adds the accreted momentum at the planet's position, so a jump is
  sum_g m_g (r_p - r_s) x (v_g - v_s);
- the accreted gas's own angular momentum about the star, sum_g m_g (r_g - r_s) x (v_g - v_s)
  (taken from the removal hook, velocities at the removal time), is recorded beside it: their
  difference is the angular momentum the accretion step drops (the gas's motion about the planet);
- the rest of the change of L_p between samples is the torque part (the gas's gravity and the
  star's reflex).

For a near-circular orbit a = j^2 / mu with j = L_p / m_p, mu = G (M_s + m_p), so
d ln a = 2 d ln L_p - 2 d ln m_p - d ln mu. Splitting d ln L_p into its accretion and torque
parts gives
  accretion: 2 dL_acc / L_p - 2 dm / m_p - dm / (M_s + m_p),
  torque:    2 dL_torque / L_p,
summed over the samples (every --every yr); their sum is compared with ln(a / a0) of the
osculating a (which also holds e, so the two agree to O(e^2)).

Prints a table (time, m_p, a, ln(a/a0), the two parts, the accreted gas's specific angular
momentum over the planet's, the dropped fraction) and writes it to
results/studies/migration_budget.csv (a row per sample, as it is taken). A progress line on stderr every 60 s of wall time.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))   # the shared _util
import _util  # noqa: E402
from sphcore.units import MJUP_MSUN  # noqa: E402


def planet_lz(b, k=1):
    """Angular momentum of body k about the star, m_k (r_k - r_s) x (v_k - v_s) (code units)."""
    dx, dy = b.x[k] - b.x[0], b.y[k] - b.y[0]
    dvx, dvy = b.vx[k] - b.vx[0], b.vy[k] - b.vy[0]
    return float(b.m[k] * (dx * dvy - dy * dvx))


class Budget:
    """Watches a Simulation: accretion jumps of L_p, the accreted gas's own L about the star."""

    def __init__(self, sim, k=1):
        self.k = k
        self.dl_acc = 0.0       # sum of the jumps of L_p at accretion
        self.l_gas = 0.0        # the accreted gas's own angular momentum about the star
        self.vel = None
        plain = sim.remove_particles

        def remove(vel=None):
            self.vel = vel
            l0 = planet_lz(sim.bodies, k)
            plain(vel)
            self.dl_acc += planet_lz(sim.bodies, k) - l0
        sim.remove_particles = remove
        sim.hooks.on_removal.append(self.on_removal)

    def on_removal(self, sim, code):
        g, b = sim.gas, sim.bodies
        vx, vy = self.vel if self.vel is not None else (g.vx, g.vy)
        hit = np.flatnonzero(code == 2 + self.k)
        if hit.size:
            dx, dy = g.x[hit] - b.x[0], g.y[hit] - b.y[0]
            dvx, dvy = vx[hit] - b.vx[0], vy[hit] - b.vy[0]
            self.l_gas += float(np.sum(g.m[hit] * (dx * dvy - dy * dvx)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--init", required=True, help="final state of the relaxation (restart file)")
    ap.add_argument("--params", required=True, help="the released run's params.yaml")
    ap.add_argument("--years", type=float, default=15000.0, help="simulated time to follow")
    ap.add_argument("--every", type=float, default=250.0, help="years between samples of the budget")
    ap.add_argument("--out", default=str(_util.STUDIES / "migration_budget.csv"))
    a = ap.parse_args()

    from sphcore import config, io
    from sphcore.simulation import Simulation
    cfg = config.load_config(a.params)
    sim = Simulation.init_from(io.read_verified(a.init), cfg, log=lambda m: None)
    pl = sim.params.planets[0] if sim.params.planets else None
    if pl is None or pl.accretion != "growing" or pl.orbit != "free":
        raise SystemExit(f"{a.params}: planets[0] must have orbit: free and accretion: growing")
    k = 1
    yr = sim.params.output.time_unit
    budget = Budget(sim, k)
    m_star = float(sim.bodies.m[0])
    a0 = float(sim.elements()[0][0])
    l_prev, m_prev = planet_lz(sim.bodies, k), float(sim.bodies.m[k])
    acc_prev, gas_prev = 0.0, 0.0
    part_acc = part_torque = 0.0
    rows = []

    def sample():
        nonlocal l_prev, m_prev, acc_prev, gas_prev, part_acc, part_torque
        l_now, m_now = planet_lz(sim.bodies, k), float(sim.bodies.m[k])
        dl_acc = budget.dl_acc - acc_prev
        dl_torque = (l_now - l_prev) - dl_acc
        dm = m_now - m_prev
        l_mid, m_mid = 0.5 * (l_now + l_prev), 0.5 * (m_now + m_prev)
        part_acc += 2 * dl_acc / l_mid - 2 * dm / m_mid - dm / (m_star + m_mid)
        part_torque += 2 * dl_torque / l_mid
        j_p = l_mid / m_mid
        a_now, e_now = (float(v[0]) for v in sim.elements())
        rows.append({
            "t_yr": sim.t / yr, "m_Mjup": m_now / MJUP_MSUN, "a_AU": a_now, "e": e_now,
            "ln_a_over_a0": np.log(a_now / a0), "accretion_part": part_acc, "torque_part": part_torque,
            "sum_parts": part_acc + part_torque,
            # specific angular momentum of this interval's accreted gas over the planet's
            "j_acc_over_j_p": (dl_acc / dm) / j_p if dm > 0 else float("nan"),
            "j_gas_over_j_p": ((budget.l_gas - gas_prev) / dm) / j_p if dm > 0 else float("nan"),
            "dropped_fraction": (budget.l_gas - gas_prev - dl_acc) / (budget.l_gas - gas_prev)
            if budget.l_gas != gas_prev else float("nan"),
            "n_disc": int(sim.gas.n - (np.count_nonzero(sim.gas.buffer) if sim.gas.buffer is not None else 0)),
        })
        l_prev, m_prev, acc_prev, gas_prev = l_now, m_now, budget.dl_acc, budget.l_gas

    keys = ["t_yr", "m_Mjup", "a_AU", "e", "ln_a_over_a0", "accretion_part", "torque_part", "sum_parts",
            "j_acc_over_j_p", "j_gas_over_j_p", "dropped_fraction", "n_disc"]
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(",".join(keys) + "\n")

    def write_last():
        """Each sample goes to the CSV as it is taken: a stopped run keeps what it measured."""
        with out.open("a") as f:
            f.write(",".join(str(v) if isinstance(v, int) else repr(float(v))
                             for v in (rows[-1][key] for key in keys)) + "\n")

    sample()
    write_last()
    t_end = a.years * yr
    next_sample = a.every * yr
    wall0 = last = time.perf_counter()
    while sim.t < t_end and sim.gas.n:
        sim.step()
        sim.recorder.due(sim)
        if sim.t >= next_sample:
            sample()
            write_last()
            next_sample += a.every * yr
        if time.perf_counter() - last > 60:
            last = time.perf_counter()
            r = rows[-1]
            print(f"t = {sim.t / yr:.0f}/{a.years:.0f} yr  step {sim.step_count}  a = {r['a_AU']:.4f} AU  "
                  f"m = {r['m_Mjup']:.3f} Mjup  {last - wall0:.0f} s", file=sys.stderr, flush=True)
    if rows[-1]["t_yr"] < sim.t / yr:
        sample()
        write_last()
    _util.print_table(rows, keys)
    print(f"{len(rows)} samples, {sim.step_count} steps in {time.perf_counter() - wall0:.0f} s wall -> {out}")


if __name__ == "__main__":
    main()
