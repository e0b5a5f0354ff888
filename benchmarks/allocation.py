"""What the step loop allocates, and what that costs, on the reference disc.

    python benchmarks/allocation.py [--n 100000] [--steps 6]

Global stepping writes every array into the run's Workspace (sphcore/workspace.py: buffers
reused from step to step, the particle fields double-buffered); individual timesteps allocate
their outputs and temporaries afresh (numpy arrays and numba's NRT arrays; numba allocates
through CPython's allocator, so tracemalloc sees both). Per step, for global and for
individual timesteps (one cycle), and for global stepping with the planet free (the migration
runs: the gas-on-body sums add a few partial-sum arrays of N/4096 rows):

  - workspace_allocations: Workspace buffers allocated or grown (global stepping only);
  - nrt_allocations: NRT allocations counted by NUMBA_NRT_STATS: arrays allocated inside
    numba code, and one meminfo (~48 B) for every numpy array passed into a compiled function
    (nrt_per_array_argument: measured on a function of three arrays that allocates nothing);
  - transient_bytes_step / _per_particle: the high-water mark of memory above the state during
    the step (tracemalloc peak minus the memory held before it);
  - nrt_alloc_us: the time of one small allocation inside numba code (np.empty(64) and
    its release, in a loop of 1e5, less the same loop writing into one existing array);
  - alloc_overhead_us: the extra time of a fresh array of n doubles (allocate + write every
    element) over writing the same values into an array that already exists (median of 200,
    after the allocator has reached its steady state; within noise of 0, floored at 0);
  - alloc_cost_ms: nrt_allocations * nrt_alloc_us + transient_arrays_of_n * alloc_overhead_us,
    where the numpy temporaries are counted as transient bytes / (8 n) arrays of n doubles (an
    estimate: they are not counted one by one), and its share of the step's CPU time.

Writes results/benchmarks/allocation.csv and prints a table.
"""
import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def _sim(n, individual, free=False):
    import yaml

    from sphcore.config import validate
    from sphcore.simulation import Simulation
    cfg = yaml.safe_load(open(_util.ROOT / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = n
    cfg.setdefault("integrator", {}).update(individual=individual, max_levels=8)
    if free:   # the migration setup: the planet (and so the star) feel the gas
        cfg["planets"][0].update(orbit="free", accretion="growing")
    return Simulation.from_config(validate(cfg), log=lambda m: None)


def _alloc_overhead_us(n, repeat=200):
    """Median extra microseconds of a fresh n-array (allocate + fill) over filling an existing one."""
    import numpy as np
    src = np.random.default_rng(0).random(n)
    dst = np.empty(n)
    fresh, reuse = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        a = src * 1.0            # allocates n doubles and writes them
        t1 = time.perf_counter()
        np.multiply(src, 1.0, out=dst)
        t2 = time.perf_counter()
        del a
        fresh.append(t1 - t0)
        reuse.append(t2 - t1)
    return 1e6 * (float(np.median(fresh)) - float(np.median(reuse)))


def _nrt_alloc_us(k=100000):
    """Microseconds of one small numba (NRT) allocation and release."""
    import numpy as np
    from numba import njit

    @njit
    def fresh(k):
        s = 0
        for i in range(k):
            buf = np.empty(64, dtype=np.int64)
            buf[i % 64] = i
            s += buf[i % 64]
        return s

    @njit
    def reuse(k, buf):
        s = 0
        for i in range(k):
            buf[i % 64] = i
            s += buf[i % 64]
        return s
    buf = np.empty(64, dtype=np.int64)
    fresh(10)
    reuse(10, buf)
    best = []
    for f, args in ((fresh, (k,)), (reuse, (k, buf))):
        t = []
        for _ in range(5):
            t0 = time.perf_counter()
            f(*args)
            t.append(time.perf_counter() - t0)
        best.append(min(t))
    return 1e6 * (best[0] - best[1]) / k


def _nrt_per_array_argument():
    """NRT allocations of one call of a compiled function of three arrays that allocates nothing, / 3."""
    import numpy as np
    from numba import njit
    from numba.core.runtime import rtsys

    @njit
    def first_sum(a, b, c):
        return a[0] + b[0] + c[0]
    a = np.ones(8)
    first_sum(a, a, a)
    s0 = rtsys.get_allocation_stats().alloc
    first_sum(a, a, a)
    return (rtsys.get_allocation_stats().alloc - s0) / 3.0


def worker(a):
    import tracemalloc

    from numba.core.runtime import rtsys
    rows = []
    for mode in ("global", "global_free_planet", "individual"):
        individual = mode == "individual"
        sim = _sim(a.n, individual, free=mode == "global_free_planet")
        for _ in range(2):
            sim.step()
        n = int(sim.gas.n)
        overhead = max(_alloc_overhead_us(n), 0.0)
        small = _nrt_alloc_us()
        per_arg = _nrt_per_array_argument()
        cpu, nrt, transient = [], [], []
        ws0 = sim.ws.allocations
        for _ in range(a.steps):   # timed without tracemalloc
            s0 = rtsys.get_allocation_stats().alloc
            c0 = time.process_time()
            sim.step()
            cpu.append(time.process_time() - c0)
            nrt.append(rtsys.get_allocation_stats().alloc - s0)
        ws_per_step = (sim.ws.allocations - ws0) / a.steps
        tracemalloc.start()
        for _ in range(a.steps):
            tracemalloc.reset_peak()
            held = tracemalloc.get_traced_memory()[0]
            sim.step()
            transient.append(tracemalloc.get_traced_memory()[1] - held)
        tracemalloc.stop()
        step_ms = 1e3 * sum(cpu) / len(cpu)
        n_nrt = sum(nrt) / len(nrt)
        trans = sum(transient) / len(transient)
        numpy_arrays = trans / (8.0 * n)
        cost_ms = 1e-3 * (small * n_nrt + overhead * numpy_arrays)
        rows.append({"mode": mode, "n": n, "steps": a.steps,
                     "cpu_ms_step": step_ms, "workspace_allocations": ws_per_step, "nrt_allocations": n_nrt,
                     "nrt_per_array_argument": per_arg, "transient_bytes_step": trans,
                     "transient_bytes_per_particle": trans / n, "transient_arrays_of_n": numpy_arrays,
                     "nrt_alloc_us": small, "alloc_overhead_us": overhead, "alloc_cost_ms": cost_ms,
                     "alloc_share_of_step": cost_ms / step_ms, "load": _util.load_average()})
    return {"rows": rows}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", action="store_true")
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--steps", type=int, default=6)
    a = ap.parse_args()
    if a.worker:
        _util.emit(worker(a))
        return
    os.environ["NUMBA_NRT_STATS"] = "1"   # inherited by the worker
    out = _util.run_worker("allocation.py", ["--n", str(a.n), "--steps", str(a.steps)], threads=1)
    _util.write_csv("allocation.csv", out["rows"])
    _util.print_table(out["rows"], ["mode", "n", "cpu_ms_step", "workspace_allocations", "nrt_allocations",
                                    "nrt_per_array_argument", "transient_bytes_step", "transient_bytes_per_particle",
                                    "transient_arrays_of_n", "nrt_alloc_us", "alloc_overhead_us", "alloc_cost_ms",
                                    "alloc_share_of_step", "load"])


if __name__ == "__main__":
    main()
