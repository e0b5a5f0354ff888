"""Failure handling: a failing run stops at once naming the step, time, particle and
term, keeps the last good restart file untouched, and a writer killed mid-write leaves no
corrupt restart file under its final name.

- Term diagnosis: each force term is sabotaged in turn (an infinite coefficient or a NaN input
  of that term only); the error must name that term, found by re-evaluating the passes one
  term at a time for the offending particle (`failure.term_report`).
- Energy blow-up: a particle kicked to 20x its Kepler speed (v^2 r / G M = 400 > 100) stops
  the step with the particle's id.
- Last good checkpoint: a run that fails after writing restart files leaves every file byte-
  and mtime-identical, no new file and no temporary file; the newest one still verifies and
  the run continues from it.
- SIGKILL mid-write: a subprocess writes restart files in a loop; it is killed the moment its
  temporary file appears. Every `restart_*.nc` then verifies, the temporary file is ignored,
  and the newest good file resumes.
"""
import dataclasses
import hashlib
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from sphcore import failure, io, units
from sphcore.config import validate
from sphcore.simulation import Simulation, SimulationError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
QUIET = dict(log=lambda msg: None)

# 600 particles, 2-9 AU, a fixed Jupiter, all terms of the reference model on (~5 ms a step)
USER = {
    "name": "fail", "scheme": "paper",   # the paper's terms: c_s enters the pressure only
    "disc": {"n_particles": 600, "r_in": 2.0, "r_out": 9.0, "mass": 0.01, "seed": 5},
    "planets": [{"a": 5.2, "orbit": "fixed", "accretion": "fixed"}],
    "sph": {"n_neighbours": 40},
    "output": {"checkpoint_every": 0.05, "record_every": 0.05, "profile_every": 0.1,
               "profile_bins": 10, "map_pixels": 8, "progress_every": 1.0e9},
}


def new_sim(**viscosity):
    user = {**USER, "viscosity": viscosity} if viscosity else USER
    return Simulation.from_config(validate(user), **QUIET)


def _change(sim, **fields):
    """Change run parameters (code units) of a running simulation."""
    sim.params = dataclasses.replace(sim.params, **fields)


def _change_viscosity(sim, **fields):
    _change(sim, visc=sim.params.visc._replace(**fields))


def _break_pressure(sim):
    _change(sim, h_over_r=math.nan)     # cs^2 = NaN: only the pressure uses it (MG is off)


def _break_shear(sim):
    _change(sim, nu=math.inf)           # tau = inf nu Sigma s: only the shear force uses it


def _break_bulk(sim):
    _change_viscosity(sim, bulk_f=math.inf)   # zeta_ij = inf for approaching, converging pairs


def _break_mg(sim):
    _change_viscosity(sim, mg=True, mg_alpha=0.0, mg_beta=math.inf)


def _break_gravity(sim):
    sim.bodies.m[1] = math.nan          # the planet's mass: only gravity uses it


@pytest.mark.parametrize("term, sabotage", [
    ("pressure", _break_pressure), ("shear", _break_shear), ("bulk", _break_bulk),
    ("MG", _break_mg), ("gravity", _break_gravity)])
def test_nonfinite_names_the_term(term, sabotage):
    sim = new_sim()
    for _ in range(3):
        sim.step()
    sabotage(sim)
    with pytest.raises(SimulationError) as err:
        sim.step()
    msg = str(err.value)
    assert msg.startswith("non-finite a"), msg
    assert f"failing term: {term} (" in msg, msg
    assert "at step 3," in msg and "particle id" in msg and "t = " in msg, msg
    # the other terms are reported finite at that particle
    for other in ("pressure", "shear", "bulk", "gravity"):
        if other != term:
            assert f"{other} |a| = nan" not in msg and f"{other} |a| = inf" not in msg, msg


def test_nonfinite_state_names_quantity_and_particle():
    sim = new_sim()
    sim.step()
    j = 17
    pid = int(sim.gas.pid[j])
    sim.gas.vx[j] = math.nan
    with pytest.raises(SimulationError) as err:
        sim.step()
    # the NaN has spread to the neighbours' derivatives, but the particle where it entered is named
    assert f"particle id {pid} " in str(err.value), str(err.value)
    assert "non-finite" in str(err.value)


def test_energy_blow_up_stops_with_the_particle():
    sim = new_sim()
    sim.step()
    g, j = sim.gas, 42
    pid = int(g.pid[j])
    r = math.hypot(g.x[j], g.y[j])
    v_kep = math.sqrt(sim.params.m_star / r)
    g.vx[j], g.vy[j] = -20 * v_kep * g.y[j] / r, 20 * v_kep * g.x[j] / r   # ratio 400
    with pytest.raises(SimulationError) as err:
        sim.step()
    msg = str(err.value)
    assert "energy blow-up" in msg and f"particle id {pid} " in msg and "largest term:" in msg, msg


def test_normal_steps_far_below_the_energy_threshold():
    sim = new_sim()
    for _ in range(20):
        sim.step()
    ratio, _ = sim.energy_ratio()
    assert 0.5 < ratio < 0.1 * failure.MAX_ENERGY_RATIO


def _snapshot(folder):
    out = {}
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        with open(path, "rb") as fh:
            out[name] = (hashlib.sha256(fh.read()).hexdigest(), os.stat(path).st_mtime_ns)
    return out


def test_failure_keeps_last_good_checkpoint_untouched(tmp_path):
    sim = new_sim()
    sim.run(0.1, str(tmp_path))                        # restart files at 0.05, 0.1 (+ final)
    before = _snapshot(tmp_path)
    assert len([n for n in before if n.startswith("restart_")]) >= 2
    newest = io.list_checkpoints(str(tmp_path))[-1]
    step_good = io.read_verified(newest).attrs["step"]
    _break_pressure(sim)
    with pytest.raises(SimulationError, match="failing term: pressure"):
        sim.run(0.3, str(tmp_path))                    # fails in its first step
    assert _snapshot(tmp_path) == before               # same files, same bytes, same mtimes
    path, ds = io.newest_good_checkpoint(str(tmp_path), log=lambda m: None)
    assert path == newest and ds.attrs["step"] == step_good
    again = Simulation.from_dataset(ds, **QUIET)
    again.run(0.12, str(tmp_path))                     # and the run continues from it
    assert again.step_count > step_good


SABOTAGED_CLI = textwrap.dedent("""
    import dataclasses, math, sys
    from sphcore import cli, simulation
    original = simulation.Simulation.step
    def step(self):                   # the resumed run breaks the pressure in its first step
        self.params = dataclasses.replace(self.params, h_over_r=math.nan)
        return original(self)
    simulation.Simulation.step = step
    sys.exit(cli.main(sys.argv[1:]))
""")


def test_cli_failure_exit_code_and_kept_file(tmp_path):
    """The CLI reports the failure with the term (exit 3), names the restart file it kept and
    leaves the folder as it was."""
    import yaml
    params = tmp_path / "p.yaml"
    params.write_text(yaml.safe_dump(USER))
    out = tmp_path / "out"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    ok = subprocess.run([sys.executable, "-m", "sphcore", "run", str(params), "--until", "0.05",
                         "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    before = _snapshot(out)
    kept = io.list_checkpoints(str(out))[-1]
    fail = subprocess.run([sys.executable, "-c", SABOTAGED_CLI, "run", str(params), "--until", "0.1",
                           "--out", str(out), "--resume"], cwd=ROOT, env=env, capture_output=True, text=True)
    assert fail.returncode == 3, fail.stderr
    assert "simulation failed: non-finite" in fail.stderr and "failing term: pressure" in fail.stderr
    assert f"last restart file kept: {kept}" in fail.stderr, fail.stderr
    assert _snapshot(out) == before


WRITER = textwrap.dedent("""
    import os, sys, time
    from sphcore import failure, io, units
    from sphcore.simulation import Simulation
    folder, mode = sys.argv[1], sys.argv[2]
    if mode == "hold":                # on the third rename, stop with the complete temporary file
        replace, calls = os.replace, [0]      # in place and tell the parent (deterministic window)
        def held_replace(src, dst):
            calls[0] += 1
            if calls[0] == 3:
                print("HOLDING", src, flush=True)
                time.sleep(600)
            replace(src, dst)
        os.replace = held_replace
    path, ds = io.newest_good_checkpoint(folder)
    sim = Simulation.from_dataset(ds, log=lambda m: None)
    while True:                       # a new restart file (next step number) again and again
        sim.step_count += 1
        sim.write_checkpoint(folder, keep=3)
""")


def _check_folder_after_kill(folder):
    """Every file under a final name is complete and verifies, no temporary file counts as a
    restart file, and the newest good one resumes."""
    files = io.list_checkpoints(folder)
    assert files and all(os.path.basename(f).startswith("restart_") for f in files)
    assert not any(".tmp" in f for f in files)
    for f in files:
        io.read_verified(f)
    path, ds = io.newest_good_checkpoint(folder, log=pytest.fail)
    assert path == files[-1]
    resumed = Simulation.from_dataset(ds, **QUIET)
    resumed.step()
    assert np.all(np.isfinite(resumed.gas.x))


def test_sigkill_mid_write_leaves_no_corrupt_file(tmp_path):
    """SIGKILL a checkpoint writer (a) while its complete temporary file waits for the rename
    (held there on purpose, so the case is always exercised) and (b) twice at arbitrary moments of
    a busy write loop. The folder stays usable every time."""
    sim = Simulation.from_config(validate({**USER, "disc": {**USER["disc"], "n_particles": 3000}}), **QUIET)
    sim.write_checkpoint(str(tmp_path))
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    folder = str(tmp_path)

    held = subprocess.Popen([sys.executable, "-c", WRITER, folder, "hold"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, text=True)
    line = held.stdout.readline()
    assert line.startswith("HOLDING"), line
    held.send_signal(signal.SIGKILL)
    held.wait(timeout=30)
    assert held.returncode == -signal.SIGKILL
    leftover = os.path.basename(line.split()[1])
    assert leftover in os.listdir(tmp_path)          # the killed write left its temporary file
    _check_folder_after_kill(folder)

    for attempt in range(2):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, folder, "free"], cwd=ROOT, env=env)
        n_start = len(io.list_checkpoints(folder))
        seen = set(io.list_checkpoints(folder))
        deadline = time.monotonic() + 60
        while len(seen) < n_start + 2 + attempt and time.monotonic() < deadline:
            seen.update(io.list_checkpoints(folder))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        assert proc.returncode == -signal.SIGKILL
        assert len(seen) >= n_start + 2 + attempt, "the writer wrote too few files in 60 s"
        _check_folder_after_kill(folder)


def test_no_particles_left_stops_explicitly():
    sim = new_sim()
    _change(sim, r_in=100.0)             # every particle is now inside the inner boundary
    with pytest.raises(SimulationError, match="no particles left at step 1"):
        sim.step()


def test_timestep_below_floor_stops_explicitly():
    sim = new_sim()
    _change(sim, integrator=dataclasses.replace(sim.params.integrator, dt_floor=units.years_to_code(1.0e3)))
    with pytest.raises(SimulationError, match=r"below the floor .* \(integrator.dt_floor\) at step 1"):
        sim.step()
