"""A run is the same bits whether its process compiled the numba kernels or loaded them from
the cache, and an MFM run resumed in a process that compiles them continues bitwise.

Why it is worth a test: numba compiles the body of a parallel loop as a library of its own. A
process that compiles a pass runs that library's code, optimised once; the cached code that
later processes load holds the copy linked into the caller's library and optimised again. Under
fastmath (reassoc, contract, nsz) the second optimisation regrouped sums and fused other
products in the MFM force pass, so the forces, and with them the set-up's velocities and every
later state, differed in the last bits between the two (docs/performance.md). The MFM passes
are now IEEE but for their running sums (`sphcore.mfm.passes`, module docstring). The SPH
passes keep fastmath: they are bitwise compiled or loaded because the second optimisation
happens to leave their arithmetic as it was, which the second test watches.

Each run is a fresh process (`python tests/test_cache_bits.py ...`) on its own numba cache
directory under tmp_path:

  1. cold: the MFM and SPH passes (`sphcore/mfm/*`, `sphcore/sph/passes.py`: the compiled code
     with floating-point sums) are compiled; the rest of the cache is copied from the suite's
     shared one (NUMBA_CACHE_DIR, else .numba_cache), so that only their compilation is paid
     (without a shared cache the first cold run compiles everything: ~50 s more);
  2. warm: the same run in a new process that loads every kernel from the cache run 1 left;
  3. resumed (MFM): a new process on a cold cache again continues run 2's restart file at T/2.

Runs 1 and 2 end in bitwise the same state (every particle array and body), and run 3 in run
2's (tests/test_restart.py's claim, across a cold cache). numba's cache log (NUMBA_DEBUG_CACHE)
shows that each process compiled (1, 3) or loaded (2) the passes, so that a comparison cannot
pass by both sides compiling. The runs: 300 particles in the figures gap group's setting (and
the same on the default scheme, and with the float32 MFM passes, runs 1 and 2), individual
steps, to 0.4 orbit (17 cycles). Cost, on one core
with the other busy: 25-40 s of wall time, the MFM test 16-29 s (two compilations of the
passes), the SPH one 9-13 s; on 2 cores shared with three other runs (load 5-6) 186 s, 82 s
and the float32 MFM test 90 s (one compilation)."""
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

# the figures gap group's setting (params/profiles/figures.yaml, group gap) at 300 particles:
# scheme mfm (its damping zones, equilibrium start and held annuli), viscosity without the SPH
# terms, individual steps, the fixed accreting Jupiter; the float64 MFM pair passes (the float32
# ones, the default, below)
USER = {
    "name": "cache_bits",
    "scheme": "mfm",
    "mfm": {"pair_precision": "float64"},
    "disc": {"n_particles": 300, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 5},
    "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
    "sph": {"n_neighbours": 40},
    "viscosity": {"bulk": False, "xsph": False},
    "integrator": {"individual": True},
    "output": {"checkpoint_every": 0.2, "record_every": 0.1, "profile_every": 1.0e9, "profile_bins": 10,
               "map_pixels": 8, "progress_every": 1.0e9},
}
T = 0.4
# the same on the default (SPH) scheme, whose passes keep numba's fastmath: bitwise compiled
# or loaded as measured, not by construction (the second optimisation happens to leave their
# arithmetic as it was)
USER_SPH = {**USER, "name": "cache_bits_sph", "scheme": "paper", "viscosity": {}}
# the MFM setting with the float32 pair passes (mfm.pair_precision: float32, the default,
# `sphcore/mfm/single.py`), IEEE but for their running sums as the float64 ones
USER_MFM32 = {**USER, "name": "cache_bits_mfm32", "mfm": {"pair_precision": "float32"}}

# the compiled passes the test is about, by the names of their cache files (compiled by the cold
# processes, loaded by the warm one), and the source files whose cache entries a cold process
# must not find
KERNELS = {"mfm": ("passes._mfm_gradient-", "passes._mfm_force-", "passes._leaf_density-"),
           "sph": ("passes._leaf_density-", "passes._leaf_gradient-", "passes._leaf_force-"),
           "mfm32": ("single._mfm_gradient32-", "single._mfm_force32-", "passes._leaf_density-")}
COLD_SOURCES = ("sphcore/mfm/passes.py", "sphcore/mfm/hydro.py", "sphcore/mfm/riemann.py", "sphcore/mfm/single.py",
                "sphcore/sph/passes.py")


def _shared_cache():
    """The suite's numba cache directory, if there is one."""
    for path in (os.environ.get("NUMBA_CACHE_DIR"), ROOT / ".numba_cache"):
        if path and Path(path).is_dir():
            return Path(path)
    return None


def _cache_subdir(source):
    """The directory numba's NUMBA_CACHE_DIR locator keeps a source file's entries in
    (numba.core.caching._UserProvidedCacheLocator: the folder's name and the SHA-1 of its path)."""
    folder = os.path.dirname(os.path.abspath(source))
    return f"{os.path.basename(folder)}_{hashlib.sha1(folder.encode()).hexdigest()}"


def cold_cache(path, shared=None):
    """A cache directory with the entries of `shared` (None: the suite's cache) but those of
    COLD_SOURCES."""
    path.mkdir()
    shared = shared or _shared_cache()
    if shared is None:
        return path
    drop = {}
    for source in COLD_SOURCES:
        drop.setdefault(_cache_subdir(ROOT / source), set()).add(Path(source).stem + ".")
    for sub in shared.iterdir():
        if not sub.is_dir() or sub.name not in {_cache_subdir(p) for p in ROOT.glob("sphcore/**/*.py")}:
            continue   # another tree's entries
        (path / sub.name).mkdir()
        for f in sub.iterdir():
            if not any(f.name.startswith(stem) for stem in drop.get(sub.name, ())):
                shutil.copy2(f, path / sub.name / f.name)
    return path


def _process(cache, scheme, *args):
    """A worker process (`main`) on the cache directory `cache`: its report, with the cache files of
    KERNELS[scheme] it loaded and saved (numba's cache log)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": str(cache), "NUMBA_NUM_THREADS": "1",
           "NUMBA_DEBUG_CACHE": "1"}
    res = subprocess.run([sys.executable, __file__, scheme, *map(str, args)], env=env, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    lines = res.stdout.strip().splitlines()
    report = json.loads(lines[-1])
    for what in ("loaded", "saved"):
        files = [os.path.basename(line.split(" from " if what == "loaded" else " to ")[-1].strip("'\""))
                 for line in lines if line.startswith(f"[cache] data {what} ")]
        report[what] = {k: sum(f.startswith(k) for f in files) for k in KERNELS[scheme]}
    return report


def _same(a, b):
    """The fields of two saved states that differ (every field bitwise, NaN equal to NaN)."""
    x, y = np.load(a), np.load(b)
    assert set(x.files) == set(y.files)
    return [k for k in x.files if not np.array_equal(x[k], y[k], equal_nan=x[k].dtype.kind == "f")]


def compiled(report):
    return all(report["saved"][k] > 0 and report["loaded"][k] == 0 for k in report["saved"])


def loaded(report):
    return all(report["loaded"][k] > 0 and report["saved"][k] == 0 for k in report["saved"])


def compiled_then_loaded(tmp_path, scheme):
    """Runs 1 and 2 of the module docstring in tmp_path/cache: the warm run's report."""
    cache = cold_cache(tmp_path / "cache")
    cold = _process(cache, scheme, "run", tmp_path / "cold", tmp_path / "cold.npz")
    assert compiled(cold), cold
    warm = _process(cache, scheme, "run", tmp_path / "warm", tmp_path / "warm.npz")
    assert loaded(warm), warm
    assert cold["steps"] == warm["steps"] > 10
    assert _same(tmp_path / "cold.npz", tmp_path / "warm.npz") == []
    return warm


def test_mfm_compiled_loaded_and_resumed_give_the_same_bits(tmp_path):
    warm = compiled_then_loaded(tmp_path, "mfm")
    # run 3: the warm run's restart file at T/2 continued in a process that compiles the kernels
    half = min(warm["times"].items(), key=lambda kv: abs(kv[1] - 0.5 * T))
    assert 0.4 * T < half[1] < 0.7 * T
    cache = cold_cache(tmp_path / "cache2", shared=tmp_path / "cache")   # the rest as runs 1 and 2 had it
    resumed = _process(cache, "mfm", "resume", half[0], tmp_path / "resumed", tmp_path / "resumed.npz")
    assert compiled(resumed), resumed
    assert resumed["steps"] == warm["steps"]
    assert _same(tmp_path / "warm.npz", tmp_path / "resumed.npz") == []


def test_default_scheme_compiled_and_loaded_give_the_same_bits(tmp_path):
    compiled_then_loaded(tmp_path, "sph")


def test_mfm_float32_compiled_and_loaded_give_the_same_bits(tmp_path):
    compiled_then_loaded(tmp_path, "mfm32")


def _save(sim, path):
    arrays = {f"gas_{k}": np.asarray(v) for k, v in sim.gas.arrays()}
    arrays.update({f"body_{k}": np.asarray(v) for k, v in sim.bodies.arrays()})
    np.savez(path, **arrays)


def main(argv):
    """Worker: `SCHEME run OUT_DIR STATE` (the run to T from the configuration) or `SCHEME resume
    FILE OUT_DIR STATE` (continued from a restart file to T), SCHEME mfm (USER), sph (USER_SPH) or
    mfm32 (USER_MFM32);
    prints the step count and the times of the restart files in OUT_DIR."""
    from sphcore import io
    from sphcore.config import validate
    from sphcore.simulation import Simulation
    quiet = {"log": lambda msg: None}
    user = {"mfm": USER, "sph": USER_SPH, "mfm32": USER_MFM32}[argv[0]]
    if argv[1] == "run":
        out, state = argv[2:]
        sim = Simulation.from_config(validate(user), **quiet)
    else:
        restart, out, state = argv[2:]
        sim = Simulation.from_dataset(io.read_verified(restart), validate(user), **quiet)
    sim.run(T, out)
    times = {p: io.read_verified(p).attrs["t"] / sim.params.output.time_unit for p in io.list_checkpoints(out)}
    _save(sim, state)
    print(json.dumps({"steps": sim.step_count, "times": times}))


if __name__ == "__main__":
    main(sys.argv[1:])
