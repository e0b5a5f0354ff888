"""Two-thread speed-up of the full reference-disc step, measured in one process.

    python benchmarks/threads.py [--n 100000] [--pairs 12]

One process with NUMBA_NUM_THREADS=2 steps the reference disc (params/reference.yaml, N = --n)
alternately with numba.set_num_threads(1) and (2), so each pair of consecutive steps sees the
same machine state; on a shared or noisy host this is steadier than comparing separate 1- and
2-thread processes (`benchmarks/step.py`). The results do not depend on the thread count
(gather form), so the trajectory is the same either way. Reports the wall ms per step of each
thread count, the speed-up of every pair (1-thread step / the 2-thread step after it), and
their median. A pair's steps are blocks of `sph.sort_every` steps, each holding one Hilbert
sort (`Simulation.evaluate`). Writes results/benchmarks/threads.csv.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def worker(n, pairs):
    import numba
    import yaml

    from sphcore.config import validate
    from sphcore.simulation import Simulation
    cfg = yaml.safe_load(open(_util.ROOT / "params" / "reference.yaml"))
    cfg["disc"]["n_particles"] = n
    sim = Simulation.from_config(validate(cfg), log=lambda m: None)
    for threads in (1, 2):   # load the kernels, start the thread pool
        numba.set_num_threads(threads)
        sim.step()
    # a pair compares blocks of sph.sort_every steps, so that each thread count gets one Hilbert
    # sort per block (with single steps a sort every 4th step would always fall on one side)
    block = sim.params.sort_every
    rows = []
    for k in range(pairs):
        ms = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            for _ in range(block):
                sim.step()
            ms[threads] = 1e3 * (time.perf_counter() - t0) / block
        rows.append({"pair": k, "n": int(sim.gas.n), "wall_ms_1_thread": ms[1], "wall_ms_2_threads": ms[2],
                     "speedup": ms[1] / ms[2], "load": _util.load_average()})
    return {"rows": rows}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--worker", action="store_true")
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--pairs", type=int, default=12)
    a = ap.parse_args()
    if a.worker:
        _util.emit(worker(a.n, a.pairs))
        return
    import numpy as np
    rows = _util.run_worker("threads.py", ["--n", str(a.n), "--pairs", str(a.pairs)], threads=2)["rows"]
    _util.write_csv("threads.csv", rows)
    _util.print_table(rows, ["pair", "n", "wall_ms_1_thread", "wall_ms_2_threads", "speedup", "load"])
    s = np.array([r["speedup"] for r in rows])
    print(f"2-thread speed-up: median {np.median(s):.2f}x (range {s.min():.2f}-{s.max():.2f}), "
          f"median 1 thread {np.median([r['wall_ms_1_thread'] for r in rows]):.1f} ms, "
          f"2 threads {np.median([r['wall_ms_2_threads'] for r in rows]):.1f} ms")


if __name__ == "__main__":
    main()
