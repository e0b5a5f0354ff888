"""The Snakemake workflow: dry runs of every profile, the config schema's refusals, resuming a
killed run (SIGTERM and SIGKILL) and a smoke run of the `tiny` profile that draws every figure,
the summary (with the verdicts), the animations and the report. Each test works in a temporary
copy of the workflow."""
import csv
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from PIL import Image

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
PROFILES = ["tiny", "quick", "figures", "paper"]
FIGS = [f"fig{i}" for i in range(1, 10)] + [f"figA{i}" for i in range(1, 6)]
ANIMS = ["animate_gap", "animate_two_planets"]

pytestmark = pytest.mark.skipif(not Path(SNAKEMAKE).exists(), reason="snakemake not installed in the venv")


def _env():
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", str(REPO / ".numba_cache"))
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _copy(tmp_path):
    dest = tmp_path / "wf"
    dest.mkdir()
    shutil.copy(REPO / "Snakefile", dest)
    for sub in ("workflow", "params"):
        shutil.copytree(REPO / sub, dest / sub, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", ".snakemake"))
    os.symlink("workflow/profiles", dest / "profiles")
    return dest


def _smk(wd, *args, timeout=600):
    return subprocess.run([SNAKEMAKE, *args], cwd=wd, env=_env(), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    return _copy(tmp_path_factory.mktemp("dry"))


@pytest.mark.parametrize("profile", PROFILES)
def test_dry_run_every_profile(wf, profile):
    res = _smk(wf, "-n", "--config", f"profile={profile}")
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout + res.stderr
    for rule in ["warm_numba", "gap", "ring", "relax", "release", "collect", "summary"] + FIGS + ANIMS:
        assert f"rule {rule}:" in out or f"localrule {rule}:" in out, rule
    groups = yaml.safe_load((REPO / "params" / "profiles" / f"{profile}.yaml").read_text())["groups"]
    # reference + 2 nu + 2 H/r + XSPH off (shared reference), and Fig. A.4's XSPH-on twin where
    # the profile gives the pair a group of its own (its gap group runs a scheme without XSPH)
    assert out.count("rule gap:") == 6 + ("xsph" in groups)
    a4 = "gap_nu1_h0.05_xsph" if "xsph" in groups else "gap_nu1_h0.05"
    assert (f"input: results/collected/{a4}.nc, results/collected/gap_nu1_h0.05_noxsph.nc"
            in out.split("rule figA4:")[1]), "Fig. A.4's inputs"
    assert out.count("rule release:") == 3      # two migration branches from one relaxation, two planets
    assert out.count("rule ring:") == 4


def test_fig_a4_compares_xsph_on_and_off():
    """Fig. A.4's two runs differ in viscosity.xsph only, on the default SPH scheme, in every
    profile: the reference gap run and its XSPH-off twin, or, in the figures profile (gap group
    on scheme mfm, which has no XSPH), the pair of its xsph group (the DAG's A.4 inputs are
    checked in the dry run above)."""
    sys.path.insert(0, str(REPO / "workflow" / "scripts"))
    from study import Study
    from sphcore.config import validate
    for profile in PROFILES:
        study = Study({**yaml.safe_load((REPO / "params" / "study.yaml").read_text()), "profile": profile}, root=REPO)
        study.compose(validate)
        on, off = (study.run_config(r)["cfg"] for r in (study.xsph_run, study.noxsph_run))
        assert on["viscosity"]["xsph"] and not off["viscosity"]["xsph"], profile
        assert on["scheme"] == off["scheme"] == "quiet", profile
        assert {**on["viscosity"], "xsph": None} == {**off["viscosity"], "xsph": None}, profile
        assert (study.xsph_run == study.ref_run) == (profile != "figures"), profile


def test_one_figure_runs_only_its_runs(wf):
    res = _smk(wf, "-n", "results/figures/fig3.png")
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    runs = sorted(line.split("run=")[1].strip() for line in out.splitlines() if "wildcards: run=" in line)
    assert runs == sorted(["gap_nu1_h0.05", "gap_nu2_h0.05", "gap_nu4_h0.05"] * 2)  # simulate + collect


@pytest.mark.parametrize("override, key", [
    ("bogus_key=1", "bogus_key"),
    ("profile=huge", "profile"),
    ("nu0=-1", "nu0"),
    ("sweeps={nu_factor: [1, -2], h_over_r: [0.05]}", "nu_factor"),
    ("sweeps={nu_factor: [1], h_over_r: [0.05], extra: [1]}", "extra"),
])
def test_config_schema_refuses(wf, override, key):
    t0 = time.monotonic()
    res = _smk(wf, "-n", "--config", override)
    out = res.stdout + res.stderr
    assert res.returncode != 0, out
    assert key in out
    assert "rule gap:" not in out                # stopped before building any job
    assert time.monotonic() - t0 < 60


def test_run_definition_refused_with_field_named(tmp_path):
    wd = _copy(tmp_path)
    runs = yaml.safe_load((wd / "params/runs.yaml").read_text())
    runs["runs"]["ring_bulk"]["set"]["viscosity"]["bulk_ff"] = 0.5
    (wd / "params/runs.yaml").write_text(yaml.safe_dump(runs))
    res = _smk(wd, "-n")
    out = res.stdout + res.stderr
    assert res.returncode != 0
    assert "ring_bulk" in out and "viscosity.bulk_ff" in out


def _numba_warm():
    sys.path.insert(0, str(REPO / "workflow/scripts"))
    try:
        import numba_warm
    finally:
        sys.path.pop(0)
    return numba_warm


def test_numba_warm_hashes_every_sphcore_module(tmp_path, monkeypatch):
    """The stamp's hash covers sphcore/**/*.py (subpackages too, caches not); a warm cache costs
    a lock and a stat, no run."""
    numba_warm = _numba_warm()
    pkg = tmp_path / "sphcore"
    (pkg / "physics" / "__pycache__").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "physics" / "__init__.py").write_text("")
    fake = types.ModuleType("sphcore")
    fake.__file__ = str(pkg / "__init__.py")
    monkeypatch.setitem(sys.modules, "sphcore", fake)
    h0 = numba_warm.sphcore_fingerprint()
    (pkg / "physics" / "eos.py").write_text("X = 1\n")
    h1 = numba_warm.sphcore_fingerprint()
    (pkg / "physics" / "eos.py").write_text("X = 2\n")
    h2 = numba_warm.sphcore_fingerprint()
    (pkg / "physics" / "__pycache__" / "eos.cpython-311.py").write_text("ignored")
    (pkg / "notes.txt").write_text("ignored")
    assert len({h0, h1, h2}) == 3 and numba_warm.sphcore_fingerprint() == h2

    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / f".warm-{h2}").write_text("warm\n")
    monkeypatch.setattr(numba_warm.subprocess, "call", lambda *a, **k: pytest.fail("warm cache rebuilt"))
    assert numba_warm.ensure_warm(str(cache), 1, sys.stderr) == str(cache / f".warm-{h2}")


def test_rules_run_sphcore_in_the_job_environment():
    """sphcore is called from `script:`s only (conda env's python with --use-conda); no rule
    passes the Snakemake process's interpreter (sys.executable in a .smk file) to a job."""
    for path in [REPO / "Snakefile", *sorted((REPO / "workflow/rules").glob("*.smk"))]:
        code = "\n".join(line.split("#")[0] for line in path.read_text().splitlines())
        assert "sys.executable" not in code and "shell:" not in code and "run:" not in code, path


def _restarts(wd, run):
    return sorted((wd / "results/runs" / run / "restart").glob("*/restart_*.nc"))


def _wait_for(pred, timeout):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.1)
    return False


def test_killed_run_resumes_to_the_same_result(tmp_path):
    """SIGTERM (a cluster's walltime) and SIGKILL (a crash) mid-run; the rerun resumes."""
    wd = _copy(tmp_path)
    prof_path = wd / "params/profiles/tiny.yaml"
    prof = yaml.safe_load(prof_path.read_text())
    prof["groups"]["gap"]["until"] = 6.0
    prof["groups"]["gap"]["set"]["output"]["checkpoint_every"] = 0.25
    prof_path.write_text(yaml.safe_dump(prof))
    run = "gap_nu1_h0.1"
    target = f"results/runs/{run}/final.nc"

    def start():
        return subprocess.Popen([SNAKEMAKE, target, "--cores", "1", "--config", "profile=tiny"], cwd=wd, env=_env(),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    # SIGTERM to the whole job (as SLURM does at the walltime): sphcore writes a restart file
    proc = start()
    assert _wait_for(lambda: len(_restarts(wd, run)) >= 1, 120), "no restart file appeared"
    os.killpg(proc.pid, signal.SIGTERM)
    proc.wait(60)
    assert not (wd / target).exists()
    log = (wd / f"results/logs/simulate/{run}.log").read_text()
    assert "stopped by SIGTERM" in log
    n_before = max(int(p.stem.split("_")[1]) for p in _restarts(wd, run))

    # SIGKILL of everything (a node crash): nothing is written, the newest intact file survives
    proc = start()
    assert _wait_for(lambda: max(int(p.stem.split("_")[1]) for p in _restarts(wd, run)) > n_before, 120)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(60)
    assert not (wd / target).exists()
    assert "resuming from" in (wd / f"results/logs/simulate/{run}.log").read_text()
    _smk(wd, "--unlock")

    res = _smk(wd, target, "--cores", "1", "--config", "profile=tiny")  # targets before --config
    assert res.returncode == 0, res.stdout + res.stderr
    assert "resuming from" in (wd / f"results/logs/simulate/{run}.log").read_text()
    history = next((wd / "results/runs" / run / "restart").glob("*/history.log")).read_text()
    assert "stopped by SIGTERM" in history and history.count("resuming from") >= 1

    # the same run without interruption, straight through sphcore, ends in the same state
    params = next((wd / "results/runs" / run / "restart").glob("*/params.yaml"))
    ref_dir = tmp_path / "uninterrupted"
    subprocess.run([sys.executable, "-m", "sphcore", "run", str(params), "--until", "6.0", "--out", str(ref_dir)],
                   env=dict(_env(), NUMBA_NUM_THREADS="1"), check=True, capture_output=True, timeout=300)
    ref = xr.open_dataset(sorted(ref_dir.glob("restart_*.nc"))[-1])
    got = xr.open_dataset(wd / target)
    assert int(got.attrs["step"]) == int(ref.attrs["step"])
    for name in ("gas_x", "gas_y", "gas_vx", "gas_vy", "rec_disc_mass"):
        np.testing.assert_array_equal(got[name].values, ref[name].values)


def test_tiny_profile_end_to_end(tmp_path):
    wd = _copy(tmp_path)
    t0 = time.monotonic()
    res = _smk(wd, "--cores", "2", "--config", "profile=tiny")
    wall = time.monotonic() - t0
    assert res.returncode == 0, res.stdout[-5000:] + res.stderr[-5000:]
    for fig in FIGS:
        png = wd / f"results/figures/{fig}.png"
        assert png.exists() and png.stat().st_size > 5000, fig
        # the generated rule <fig> ran workflow/scripts/<fig>.py (not another figure's script)
        log = (wd / f"results/logs/figures/{fig}.log").read_text()
        assert re.search(rf"^rule {fig}: script \S*\b{fig}\.py$", log, re.M), log[:500]
    pngs = {fig: (wd / f"results/figures/{fig}.png").read_bytes() for fig in FIGS}
    assert len(set(pngs.values())) == len(FIGS)     # 14 different figures (fig8 and fig9 read the same run)
    md = (wd / "results/summary.md").read_text()
    assert "Profile `tiny`" in md and "4.27" in md and "0.18; 0.1" in md
    # every run's resolution: h/H at 5.2 AU a positive number for each disc run, '-' for the rings
    res = re.findall(r"^\| (\w[\w.]*) \| (quiet|paper) \| ([^|]+?) \| \d+ \| \d+ \| ([^|]+?) \|", md, re.M)
    # and the CPU and wall hours each run took (positive numbers)
    hours = re.findall(r"^\| \w[\w.]* \| (?:quiet|paper) \|.* \| (\d+) \| ([^|]+) \| ([^|]+) \|$", md, re.M)
    assert len(hours) == 13 and all(float(c) > 0 and float(w) > 0 for _, c, w in hours), hours
    assert len(res) == 13, md[-3000:]   # 5 gap runs, 2 migration, 2 two-planet, 4 rings
    discs = [r for r in res if r[2] != "ring"]
    assert len(discs) == 9 and all(float(r[3]) > 0 and r[1] == "quiet" for r in discs)
    assert all(r[3] == "-" and r[1] == "paper" for r in res if r[2] == "ring")
    line = re.search(r"^(\d+) of (\d+) bands pass \((\d+) n\.a\.\)$", md, re.M)
    assert line, md[:2000]
    with open(wd / "results/summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:6] == ["quantity", "paper", "this_run", "run", "profile", "verdict"]
    assert len(rows) > 15
    assert {r["verdict"] for r in rows} <= {"pass", "fail", "n.a."}
    bands = [r for r in rows if r["band"] != "-"]
    assert len(bands) == int(line.group(2)) == 18
    assert sum(r["verdict"] == "pass" for r in bands) == int(line.group(1))
    assert sum(r["verdict"] == "n.a." for r in bands) == int(line.group(3))
    assert all(r["note"].startswith("no band") and r["verdict"] == "n.a." for r in rows if r["band"] == "-")
    # tiny runs end long before the paper's times: those bands are n.a. with the reason, not judged
    depth = next(r for r in bands if r["quantity"].startswith("gap depth Sigma(5.2 AU)/Sigma_0 after 100 orbits,"))
    assert depth["verdict"] == "n.a." and re.fullmatch(r"run ends at 1(\.\d+)? orbits, band at 100 orbits",
                                                        depth["this_run"]), depth
    # the animations: GIFs of more than one frame, in the report
    for name, runs in (("gap", ["gap_nu1_h0.05"]), ("two_planets", ["two_planets_relax", "two_planets_free"])):
        gif = wd / f"results/animations/{name}.gif"
        with Image.open(gif) as im:
            assert im.format == "GIF" and im.n_frames > 1, name
        log = (wd / f"results/logs/animations/{name}.log").read_text()
        assert f"frames from {', '.join(runs)}" in log and "left out" not in log, log
    # the collected files: physical units and provenance
    ds = xr.open_dataset(wd / "results/collected/migration_growing.nc")
    for var, unit in (("sigma", "g cm-2"), ("a", "AU"), ("mass", "Mjup"), ("accretion_rate", "Mjup/yr"),
                      ("disc_mass", "Msun"), ("mass_lost_inner", "Msun"), ("time", "yr")):
        assert ds[var].attrs["units"] == unit and ds[var].attrs["long_name"]
    assert ds.attrs["sphcore_version"] and "planets" in yaml.safe_load(ds.attrs["config"])
    assert ds.attrs["time_offset_yr"] > 0           # released from the relaxation's final state
    ref = xr.open_dataset(wd / "results/collected/gap_nu1_h0.05.nc")
    nu2 = xr.open_dataset(wd / "results/collected/gap_nu2_h0.05.nc")
    # maps only where a figure or an animation needs them: the animation's frames (0, 0.25, ..., 1 orbit,
    # with Figs. 1 and A.4 at 0.5 and Fig. 4 at 1) in the reference run, none in the nu sweep
    assert ref.sizes["time_map"] == 5 and nu2.sizes["time_map"] == 0
    np.testing.assert_allclose(ref["time_map_orbits"].values, [0, 0.25, 0.5, 0.75, 1.0], atol=0.05)
    # the progress summary (workflow/scripts/progress.py) of the finished study gives the summary's rows;
    # with a run's final state gone it reads the newest restart file, with a run gone its bands are n.a.
    # (in a copy of the finished study)
    def progress(cwd, out):
        res = subprocess.run([sys.executable, "workflow/scripts/progress.py", "--profile", "tiny", "--out", out],
                             cwd=cwd, env=_env(), capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
        with open(cwd / out / "summary.csv", newline="") as fh:
            return list(csv.DictReader(fh)), (cwd / out / "summary.md").read_text()

    rows_all, md_all = progress(wd, "results/progress")
    assert rows_all == rows and "| two_planets_free | finished |" in md_all
    part = tmp_path / "progress"
    shutil.copytree(wd / "results", part / "results", symlinks=True)
    for item in ("params", "workflow"):
        shutil.copytree(wd / item, part / item, symlinks=True)
    (part / "results/runs/two_planets_free/final.nc").unlink()
    shutil.rmtree(part / "results/runs/migration_growing")
    rows_part, md_part = progress(part, "results/progress")
    assert "| two_planets_free | in progress |" in md_part and "| migration_growing | no output yet |" in md_part
    by_q = {r["quantity"]: r for r in rows_part}
    for r in rows:
        if r["run"] == "two_planets_free" or r["run"].startswith("gap_"):
            assert by_q[r["quantity"]] == r, r["quantity"]
        if r["band"] != "-" and "migration_growing" in r["run"]:
            assert by_q[r["quantity"]]["verdict"] == "n.a." and by_q[r["quantity"]]["this_run"] == \
                "no output yet: migration_growing", by_q[r["quantity"]]
    # the runs' state packed (workflow/scripts/pack_state.py) and unpacked into a fresh copy of the workflow:
    # no simulation runs again there, only the collection and the figures
    res = subprocess.run([sys.executable, "workflow/scripts/pack_state.py", str(tmp_path / "state.tar.gz")],
                         cwd=wd, env=_env(), capture_output=True, text=True, timeout=300)
    n_runs = sum(1 for p in (wd / "results/runs").iterdir() if p.is_dir())
    assert res.returncode == 0 and f"of {n_runs} runs" in res.stdout, res.stdout + res.stderr
    (tmp_path / "fresh_clone").mkdir()
    fresh = _copy(tmp_path / "fresh_clone")
    subprocess.run(["tar", "-xzf", str(tmp_path / "state.tar.gz")], cwd=fresh, check=True)
    res = _smk(fresh, "-n", "--config", "profile=tiny")
    out = res.stdout + res.stderr
    assert res.returncode == 0 and "rule summary:" in out, out[-3000:]
    assert not re.search(r"^(local)?rule (gap|ring|relax|release|warm_numba):", out, re.M), out[-3000:]
    # nothing left to do; the report gathers the figures
    res = _smk(wd, "-n", "--config", "profile=tiny")
    assert "Nothing to be done" in res.stdout + res.stderr
    # changing only a migration branch reruns only that branch (the relaxation is shared)
    runs = yaml.safe_load((wd / "params/runs.yaml").read_text())
    runs["runs"]["migration_growing"]["set"]["planets"][0]["accretion_radius"] = 0.4
    (wd / "runs_changed.yaml").write_text(yaml.safe_dump(runs))
    res = _smk(wd, "-n", "--config", "profile=tiny", "runs=runs_changed.yaml")
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    sims = [line.strip() for line in out.splitlines() if line.startswith(("rule gap:", "rule ring:", "rule relax:",
                                                                          "rule release:"))]
    assert sims == ["rule release:"] and "run=migration_growing" in out and "run=migration_relax" not in out
    res = _smk(wd, "--report", "results/report.html", "--config", "profile=tiny")
    assert res.returncode == 0, res.stderr[-3000:]
    assert (wd / "results/report.html").stat().st_size > 10000
    print(f"tiny profile end to end: {wall:.0f} s")
