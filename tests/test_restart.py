"""Restart files (sphcore.io, Simulation.to_dataset / from_dataset, `run --restart/--resume`).

A restart continues exactly: a tiny disc run to T in one go and the same run stopped at T/2 and
continued from its restart file to T end in bitwise identical particle arrays, body states,
records, accretion events, profiles and maps (np.array_equal, no tolerance: every kernel
reduces in a fixed order and the netCDF round trip of float64 is exact). A restart whose
physics differs is refused with the field named; a corrupted file is detected and skipped.
"""
import copy
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from sphcore import io
from sphcore.config import validate
from sphcore.simulation import Simulation

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# 1000 particles between 2 and 9 AU around a fixed Jupiter that accretes ("fixed" model), so the
# run has accretion events, boundary losses, records, profiles and maps to restore. Times in
# orbits of the planet; one step is ~0.007 orbits (Courant-limited), so T = 0.4 is ~63 steps.
# (Writing a restart file costs ~0.1 s, more than ten steps: checkpoints every 0.1 orbit.)
USER = {
    "name": "tiny",
    "disc": {"n_particles": 1000, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 3},
    "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
    "sph": {"n_neighbours": 40},
    "output": {"checkpoint_every": 0.1, "record_every": 0.02, "profile_every": 0.1,
               "profile_bins": 20, "map_times": [0.1, 0.3], "map_pixels": 16, "progress_every": 1.0e9},
}
T = 0.4

# The same with the planet free (star integrated, gas forces on both bodies, eq. 23): the
# timestep is then body-limited, 1/500 orbit, so T_FREE = 0.1 is ~50 steps.
USER_FREE = copy.deepcopy(USER)
USER_FREE["planets"] = [{"a": 5.2, "orbit": "free", "accretion": "growing"}]
T_FREE = 0.1

QUIET = dict(log=lambda msg: None)


def assert_same_run(a, b):
    """Two restart datasets hold the same state, records and bookkeeping, bit for bit."""
    assert sorted(a.variables) == sorted(b.variables)
    for name in a.variables:
        va, vb = a[name].values, b[name].values
        assert va.dtype == vb.dtype and va.shape == vb.shape, name
        # equal_nan: empty profile bins are NaN in the SPH-averaged profile
        same = np.array_equal(va, vb, equal_nan=va.dtype.kind == "f")
        assert same, f"{name} differs (max |diff| {np.nanmax(np.abs(va - vb)) if va.size else 0})"
    skip = {"checksum", "sphcore_version", "cpu_seconds", "wall_seconds"}   # the time taken differs
    assert set(a.attrs) - skip == set(b.attrs) - skip
    for key in set(a.attrs) - skip:
        if key == "next_checkpoint":
            # bookkeeping only: a restart from a mid-run checkpoint recomputes the next
            # checkpoint time as (floor(t/every) + 1) every, the uninterrupted run has summed
            # `every` k times; the two differ in the last bit (measured 1 ulp)
            assert a.attrs[key] == pytest.approx(b.attrs[key], rel=1e-14)
            continue
        assert np.array_equal(np.asarray(a.attrs[key]), np.asarray(b.attrs[key])), key


def assert_same_state(a, b):
    """Two simulations hold the same particles and bodies, bit for bit."""
    fa, fb = dict(a.gas.arrays()), dict(b.gas.arrays())
    assert set(fa) == set(fb)
    for key in fa:
        assert np.array_equal(fa[key], fb[key]), key
    for key, value in a.bodies.arrays():
        assert np.array_equal(value, getattr(b.bodies, key)), key


def assert_resumes_bitwise(a, steps=3):
    """A run resumed from `a`'s restart dataset now (before a moves on: the dataset shares a's
    arrays) and `a` itself reach the same time and state, bit for bit, after `steps` more steps
    each; returns the resumed run."""
    b = Simulation.from_dataset(a.to_dataset(), **QUIET)
    for _ in range(steps):
        a.step()
        b.step()
    assert a.t == b.t and a.gas.n == b.gas.n
    assert_same_state(a, b)
    return b


def run_to(user, until, out_dir):
    sim = Simulation.from_config(validate(user), **QUIET)
    path = sim.run(until, str(out_dir))
    return sim, path


@pytest.fixture(scope="module")
def one_go(tmp_path_factory):
    """The fixed-planet run to T without interruption: (sim, path of the final restart file)."""
    return run_to(USER, T, tmp_path_factory.mktemp("one_go"))


@pytest.fixture(scope="module")
def one_go_free(tmp_path_factory):
    return run_to(USER_FREE, T_FREE, tmp_path_factory.mktemp("one_go_free"))


def test_run_has_something_to_restore(one_go):
    sim, path = one_go
    ds = io.read_verified(path)
    # the comparison below is only meaningful if the run evolved: many steps, records,
    # accretion events and particles removed (the default scheme's held annuli beyond the
    # boundaries keep the edges from draining in 0.4 orbits, so the removals are accretions)
    assert sim.step_count > 30
    assert ds.sizes["record"] >= int(T / 0.02)
    assert ds.sizes["event"] > 0 and ds.sizes["map"] == 2
    assert ds.sizes["particle"] < Simulation.from_config(validate(USER), **QUIET).gas.n
    assert "gas_buffer" in ds   # the held annuli are part of the restart state


def test_restart_is_bitwise_identical(one_go, tmp_path):
    sim_a, path_a = one_go
    _, half = run_to(USER, T / 2, tmp_path)
    ds_half = io.read_verified(half)
    assert 0.5 * T <= ds_half.attrs["t"] / ds_half.attrs["time_unit_code"] < T
    # the file falls between two Hilbert sorts (sph.sort_every 4): the resumed run must keep
    # the written order and the cadence
    assert validate(USER)["sph"]["sort_every"] == 4 and ds_half.attrs["sort_phase"] != 0
    sim_b = Simulation.from_dataset(ds_half, validate(USER), **QUIET)
    path_b = sim_b.run(T, str(tmp_path))
    assert os.path.basename(path_b) == os.path.basename(path_a)
    assert sim_b.step_count == sim_a.step_count
    assert_same_state(sim_a, sim_b)
    assert_same_run(io.read_verified(path_a), io.read_verified(path_b))


def test_restart_free_planet_bitwise_identical(one_go_free, tmp_path):
    path_a = one_go_free[1]
    _, half = run_to(USER_FREE, T_FREE / 2, tmp_path / "b")
    sim_b = Simulation.from_dataset(io.read_verified(half), validate(USER_FREE), **QUIET)
    path_b = sim_b.run(T_FREE, str(tmp_path / "b"))
    ds_a = io.read_verified(path_a)
    # the free path was exercised: the planet grew by accretion (mass and momentum added)
    assert ds_a["body_accreted"].values[1] > 0.0
    assert ds_a["body_m"].values[1] > ds_a["rec_m"].values[0, 0]
    assert_same_run(ds_a, io.read_verified(path_b))


def test_restart_twice_in_a_row(one_go, tmp_path):
    # T/4 -> T/2 -> T through two restart files (records appended twice)
    _, path = run_to(USER, T / 4, tmp_path)
    for until in (T / 2, T):
        before = io.read_verified(path).attrs
        sim = Simulation.from_dataset(io.read_verified(path), validate(USER), **QUIET)
        path = sim.run(until, str(tmp_path))
        # the run's time is summed over the attempts: each file has the earlier attempts' time and more
        after = io.read_verified(path).attrs
        assert after["cpu_seconds"] > before["cpu_seconds"] > 0 and after["wall_seconds"] > before["wall_seconds"] > 0
    assert_same_run(io.read_verified(one_go[1]), io.read_verified(path))


def _cli(*args):
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", os.path.join(ROOT, ".numba_cache"))   # as the Makefile
    res = subprocess.run([sys.executable, "-m", "sphcore", *args], capture_output=True, text=True,
                         env=env, timeout=300)
    return res


def test_cli_restart_matches_uninterrupted(one_go, tmp_path):
    # `run --until T/2`, then `run --restart FILE --until T` (the relaxation phase of the
    # workflow: a fixed planet). The reference is the API run of the same parameters: the CLI
    # runs the same code, so the files must agree bit for bit, config attribute included.
    params = tmp_path / "tiny.yaml"
    params.write_text(yaml.safe_dump(USER))
    out = str(tmp_path / "out")
    res = _cli("run", str(params), "--until", str(T / 2), "--out", out)
    assert res.returncode == 0, res.stderr
    half = io.list_checkpoints(out)[-1]
    res = _cli("run", str(params), "--until", str(T), "--out", out, "--restart", half)
    assert res.returncode == 0, res.stderr
    assert "restarting from" in res.stderr
    assert_same_run(io.read_verified(one_go[1]), io.read_verified(io.list_checkpoints(out)[-1]))


def test_cli_resume_matches_uninterrupted(one_go_free, tmp_path):
    # `run --resume` continues from the newest good file in --out (the free-planet phase
    # after a SIGTERM); the reference is the uninterrupted API run
    params = tmp_path / "free.yaml"
    params.write_text(yaml.safe_dump(USER_FREE))
    out = str(tmp_path / "out")
    assert _cli("run", str(params), "--until", str(T_FREE / 2), "--out", out).returncode == 0
    res = _cli("run", str(params), "--until", str(T_FREE), "--out", out, "--resume")
    assert res.returncode == 0 and "resuming from" in res.stderr, res.stderr
    assert_same_run(io.read_verified(one_go_free[1]), io.read_verified(io.list_checkpoints(out)[-1]))


def test_cli_restart_refuses_changed_physics(half_run, tmp_path):
    changed = copy.deepcopy(USER)
    changed["viscosity"] = {"nu": 2.0e15}
    params = tmp_path / "changed.yaml"
    params.write_text(yaml.safe_dump(changed))
    out = tmp_path / "out"
    res = _cli("run", str(params), "--until", str(T), "--out", str(out), "--restart", half_run)
    assert res.returncode == 2, res.stderr
    assert "viscosity.nu" in res.stderr and "Traceback" not in res.stderr
    assert io.list_checkpoints(str(out)) == []


# ----------------------------------------------------------------------------- (b) parameters
@pytest.fixture(scope="module")
def half_run(tmp_path_factory):
    _, path = run_to(USER, T / 2, tmp_path_factory.mktemp("half"))
    return path


@pytest.mark.parametrize("path, value", [
    ("viscosity.nu", 2.0e15),
    ("viscosity.bulk", False),
    ("eos.h_over_r", 0.06),
    ("planets[0].mass", 2.0),
    ("integrator.safety", 0.5),
    ("disc.n_particles", 1200),
])
def test_restart_refuses_changed_physics(half_run, path, value):
    user = copy.deepcopy(USER)
    node = user
    parts = path.replace("[0]", ".0").split(".")
    for part in parts[:-1]:
        node = node[int(part)] if part.isdigit() else node.setdefault(part, {})
    node[parts[-1]] = value
    with pytest.raises(io.CheckpointError, match=r"different physics parameters: " + path.replace("[", r"\[")
                       .replace("]", r"\]")):
        Simulation.from_dataset(io.read_verified(half_run), validate(user), **QUIET)


def test_restart_accepts_output_changes(one_go, half_run, tmp_path):
    user = copy.deepcopy(USER)
    user["name"] = "renamed"
    user["output"]["checkpoint_every"] = 0.13
    user["output"]["progress_every"] = 5.0e8
    sim = Simulation.from_dataset(io.read_verified(half_run), validate(user), **QUIET)
    sim.run(T, str(tmp_path))
    # output settings do not touch the physics: the state is the uninterrupted one, bit for bit
    ref = one_go[0]
    assert_same_state(ref, sim)
    assert np.array_equal(ref.recorder.records["time"], sim.recorder.records["time"])
    assert np.array_equal(np.asarray(ref.recorder.records["disc_mass"]), np.asarray(sim.recorder.records["disc_mass"]))


# ----------------------------------------------------------------------------- (c) corruption
def _flip_inside(path, needle):
    """Flip every bit of 8 bytes in the middle of the first occurrence of `needle` in the file
    (the raw bytes of one stored variable), so the change lands in data, not in padding."""
    raw = bytearray(open(path, "rb").read())
    at = raw.find(needle)
    assert at >= 0, "variable bytes not found in the file (compressed storage?)"
    mid = at + len(needle) // 2
    for k in range(mid, mid + 8):
        raw[k] ^= 0xFF
    with open(path, "wb") as fh:
        fh.write(raw)


def test_corrupted_restart_detected_and_skipped(one_go, tmp_path):
    _, final = one_go
    folder = os.path.dirname(final)
    files = io.list_checkpoints(folder)
    assert len(files) == 3            # keep = 3 (default) of the files at 0.2, 0.3, 0.4 orbits
    work = tmp_path / "ckpt"
    work.mkdir()
    for f in files:
        (work / os.path.basename(f)).write_bytes(open(f, "rb").read())
    newest, previous = (str(work / os.path.basename(f)) for f in files[-1:-3:-1])
    ds_newest = io.read_verified(newest)
    _flip_inside(newest, ds_newest["gas_vx"].values.tobytes())
    with pytest.raises(io.CheckpointError, match="checksum"):
        io.read_verified(newest)
    warnings = []
    path, ds = io.newest_good_checkpoint(str(work), log=warnings.append)
    assert path == previous
    assert len(warnings) == 1 and os.path.basename(newest) in warnings[0]
    assert_same_run(ds, io.read_verified(previous))


def test_continue_from_mid_run_checkpoint(one_go, tmp_path):
    # the fallback of the test above is a checkpoint written in the middle of a run (not at
    # its end): continued from there, the run reaches the uninterrupted result
    previous = io.list_checkpoints(os.path.dirname(one_go[1]))[-2]
    sim = Simulation.from_dataset(io.read_verified(previous), validate(USER), **QUIET)
    out = sim.run(T, str(tmp_path / "continued"))
    assert_same_run(io.read_verified(one_go[1]), io.read_verified(out))


@pytest.mark.parametrize("damage", ["middle", "truncate", "empty"])
def test_damaged_file_raises_checkpoint_error(one_go, tmp_path, damage):
    raw = bytearray(open(one_go[1], "rb").read())
    if damage == "middle":     # the byte at the middle of the file (the particle arrays fill it)
        for k in range(len(raw) // 2 - 4, len(raw) // 2 + 4):
            raw[k] ^= 0xFF
    elif damage == "truncate":  # what a kill during a non-atomic write would leave
        raw = raw[: len(raw) // 2]
    else:
        raw = b""
    path = tmp_path / "restart_000000001.nc"
    path.write_bytes(bytes(raw))
    with pytest.raises(io.CheckpointError):
        io.read_verified(str(path))
    assert io.newest_good_checkpoint(str(tmp_path), log=lambda m: None) is None


def test_missing_restart_file(tmp_path):
    with pytest.raises(io.CheckpointError, match="no such restart file"):
        io.read_verified(str(tmp_path / "restart_000000001.nc"))


# ----------------------------------------------------------------------------- (d) collection
def test_collected_planet_positions_are_relative_to_the_star(one_go_free):
    """Once a planet is free the star moves (it is integrated, and gas leaves through the open
    boundaries with its momentum): the collected distance, x and y of a planet are relative to
    the star, not to the coordinate origin; a and e were always relative to the star."""
    from sphcore.collect import collect
    sim, path = one_go_free
    out = collect(io.read_verified(path))
    star = np.hypot(out["star_x"].values, out["star_y"].values)
    assert star[-1] > 0.0                      # the star has moved off the origin
    rec = sim.recorder.records
    rel = np.hypot(np.array(rec["x"])[:, 0] - np.array(rec["star_x"]), np.array(rec["y"])[:, 0] - np.array(rec["star_y"]))
    assert np.allclose(out["r_planet"].values[:, 0], rel, rtol=0, atol=1e-12)
    assert np.allclose(np.hypot(out["x_planet"], out["y_planet"])[:, 0], rel, rtol=0, atol=1e-12)


def test_restart_file_from_before_a_new_section(one_go, half_run, tmp_path):
    """A restart file whose stored configuration lacks a section added later (here `mfm`, as in
    files written before the MFM scheme family) takes that section's defaults and continues
    bitwise as the uninterrupted run."""
    ds = io.read_verified(half_run)
    stored = yaml.safe_load(ds.attrs["config"])
    del stored["mfm"]
    ds.attrs["config"] = yaml.safe_dump(stored)
    sim = Simulation.from_dataset(ds, validate(USER), **QUIET)
    sim.run(T, str(tmp_path))
    assert_same_state(one_go[0], sim)
