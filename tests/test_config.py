"""Parameter files (sphcore.config, `python -m sphcore check|run`): every refused input of the
issue is refused with a ConfigError whose message starts with the dotted name of the field, and
before any work is done; valid inputs next to each refused one are accepted (so the checks are
not simply "refuse everything")."""
import copy
import math
import os
import subprocess
import sys

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphcore import config as config_mod
from sphcore.config import DEFAULTS, MIN_PARTICLES, PLANET_DEFAULTS, ConfigError, load_config, validate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# A small valid disc with one planet: the base every refused case perturbs by one field.
BASE = {
    "name": "base",
    "star_mass": 1.0,
    "disc": {"r_in": 1.0, "r_out": 10.0, "mass": 0.01, "n_particles": 1000},
    "planets": [{"mass": 1.0, "a": 5.2, "e": 0.0, "orbit": "fixed"}],
    "viscosity": {"nu": 1.0e15},
    "output": {"checkpoint_every": 1.0},
}


def with_(path, value, base=BASE):
    """Copy of `base` with the dotted `path` (planets[i] allowed) set to `value`."""
    cfg = copy.deepcopy(base)
    node = cfg
    parts = path.replace("[", ".[").split(".")
    for part in parts[:-1]:
        if part.startswith("["):
            node = node[int(part[1:-1])]
        else:
            node = node.setdefault(part, {})
    last = parts[-1]
    if last.startswith("["):
        node[int(last[1:-1])] = value
    else:
        node[last] = value
    return cfg


def refused(user, field):
    """validate(user) raises ConfigError whose message starts with `field`; returns the message."""
    with pytest.raises(ConfigError) as info:
        validate(user)
    msg = str(info.value)
    assert msg.startswith(field), f"message does not start with {field!r}: {msg!r}"
    return msg


def test_base_is_valid_and_complete():
    cfg = validate(BASE)
    assert cfg["disc"]["n_particles"] == 1000 and cfg["planets"][0]["a"] == 5.2
    # every default is filled in, also for the planet
    assert set(cfg) == set(DEFAULTS) and set(cfg["planets"][0]) == set(PLANET_DEFAULTS)
    # a validated tree validates to itself (restart files store it and re-read it)
    assert validate(cfg) == cfg


# ----------------------------------------------------------------------------- unknown keys
@pytest.mark.parametrize("path, field", [
    ("stellar_mass", "stellar_mass"),                      # top level (typo of star_mass)
    ("disc.rin", "disc.rin"),                              # nested
    ("viscosity.alpha", "viscosity.alpha"),
    ("planets[0].mas", "planets[0].mas"),                  # inside a planet
])
def test_unknown_keys(path, field):
    msg = refused(with_(path, 1.0), field)
    assert "unknown key" in msg


def test_unknown_key_in_second_planet():
    user = copy.deepcopy(BASE)
    user["planets"].append({"a": 7.0, "wobble": True})
    refused(user, "planets[1].wobble")


# ----------------------------------------------------------------------------- wrong types
@pytest.mark.parametrize("path, value", [
    ("star_mass", "one"),                  # string for a number
    ("disc.mass", "0.01 Msun"),
    ("planets[0].a", "5.2"),
    ("disc.n_particles", 1000.5),          # non-integral float for an int field
    ("disc.seed", 1.5),
    ("star_mass", True),                   # bool where a number is expected
    ("disc.n_particles", True),            # bool where an int is expected
    ("planets[0].mass", False),
    ("viscosity.bulk", 1),                 # number where a bool is expected
    ("viscosity.bulk", "yes"),
    ("name", 3),                           # number where a string is expected
    ("disc", 5),                           # a number where a section is expected
    ("planets", {"a": 5.2}),               # a mapping where the planet list is expected
    ("planets[0]", 5.2),                   # a number where a planet is expected
    ("output.map_times", 3.0),             # a number where a list is expected
    ("output.map_times", [1.0, "two"]),    # a string inside the list
])
def test_wrong_types(path, value):
    refused(with_(path, value), path)


def test_integral_float_accepted_for_int_field():
    # documented choice of config._check_leaf: 1000.0 is the integer 1000 (YAML writes 1e3 so)
    cfg = validate(with_("disc.n_particles", 1000.0))
    assert cfg["disc"]["n_particles"] == 1000 and isinstance(cfg["disc"]["n_particles"], int)


# ----------------------------------------------------------------------------- unphysical values
@pytest.mark.parametrize("path, value", [
    ("star_mass", 0.0), ("star_mass", -1.0),
    ("disc.mass", 0.0), ("disc.mass", -0.01),
    ("planets[0].mass", 0.0), ("planets[0].mass", -1.0),
    ("eos.h_over_r", 0.0),
    ("viscosity.nu", -1.0e15),
])
def test_non_positive(path, value):
    refused(with_(path, value), path)


def test_zero_viscosity_is_allowed():
    # nu = 0 is a valid run (the stress pass is skipped), unlike nu < 0
    assert validate(with_("viscosity.nu", 0.0))["viscosity"]["nu"] == 0.0


@pytest.mark.parametrize("r_in, r_out", [(10.0, 10.0), (12.0, 10.0)])
def test_r_in_not_below_r_out(r_in, r_out):
    user = with_("disc.r_out", r_out, with_("disc.r_in", r_in))
    user["planets"] = []
    user["output"]["t_ref_radius"] = 5.0
    refused(user, "disc.r_in")


@pytest.mark.parametrize("a, e", [
    (12.0, 0.0),    # outside r_out
    (0.5, 0.0),     # inside r_in
    (9.0, 0.2),     # circular at 9 AU fits, but the apocentre 10.8 AU leaves the disc
    (1.2, 0.3),     # pericentre 0.84 AU inside r_in
])
def test_planet_outside_disc(a, e):
    user = with_("planets[0].e", e, with_("planets[0].a", a))
    msg = refused(user, "planets[0].a")
    assert "inside the disc" in msg
    # the same semi-major axis on a circular orbit is accepted when it lies inside (1, 10)
    if 1.0 < a < 10.0:
        validate(with_("planets[0].a", a))


@pytest.mark.parametrize("e", [1.0, 1.5, -0.1])
def test_unbound_or_negative_eccentricity(e):
    refused(with_("planets[0].e", e), "planets[0].e")


def test_particle_number_minimum():
    refused(with_("disc.n_particles", MIN_PARTICLES - 1), "disc.n_particles")
    refused(with_("disc.n_particles", 0), "disc.n_particles")
    assert validate(with_("disc.n_particles", MIN_PARTICLES))["disc"]["n_particles"] == MIN_PARTICLES
    ring = {"setup": "ring", "ring": {"n_particles": MIN_PARTICLES - 1}}
    refused(ring, "ring.n_particles")


@pytest.mark.parametrize("path, value", [
    ("planets[0].orbit", "wobbly"),
    ("planets[0].accretion", "sometimes"),
    ("setup", "torus"),
    ("sph.density", "SPH"),
    ("output.time_unit", "days"),
    ("planets[0].orbit", 1),
])
def test_bad_enum_values(path, value):
    msg = refused(with_(path, value), path)
    assert "must be one of" in msg


@pytest.mark.parametrize("path", ["star_mass", "disc.r_out", "viscosity.nu", "planets[0].a",
                                  "output.checkpoint_every"])
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_non_finite(path, value):
    refused(with_(path, value), path)


def test_non_finite_int_field():
    refused(with_("disc.n_particles", math.inf), "disc.n_particles")
    refused(with_("disc.n_particles", math.nan), "disc.n_particles")


def test_huge_integer_for_a_float_field():
    # YAML reads `star_mass: 1000...0` (400 digits) as a Python int; float() of it overflows.
    # It must be refused as a ConfigError naming the field, not crash with OverflowError.
    refused(with_("star_mass", 10 ** 400), "star_mass")


def test_ring_setup_takes_no_planets():
    refused({"setup": "ring", "planets": [{"a": 0.04}]}, "planets")


def test_negative_seed_refused():
    # numpy's default_rng refuses negative seeds; validation must catch it before the run
    # starts (otherwise `run` dies with a ValueError traceback after creating --out).
    refused(with_("disc.seed", -1), "disc.seed")


def test_orbit_time_unit_without_planets_refused_by_validation():
    # time_unit 'orbits' (the default) with no planet and t_ref_radius = 0 has no orbit to
    # count; Simulation refuses it, so `check` (validate) must refuse it too.
    user = copy.deepcopy(BASE)
    user["planets"] = []
    refused(user, "output.t_ref_radius")
    user["output"]["t_ref_radius"] = 5.2          # the fix a user makes: accepted
    validate(user)


def test_profile_range_inverted_refused():
    # profile_r_min > profile_r_max gives decreasing histogram bins: refuse before the run
    user = with_("output.profile_r_max", 3.0, with_("output.profile_r_min", 5.0))
    refused(user, "output.profile_r_min")


# ----------------------------------------------------------------------------- files
def write_yaml(tmp_path, text, name="params.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(str(tmp_path / "nope.yaml"))


def test_invalid_yaml(tmp_path):
    path = write_yaml(tmp_path, "disc: {r_in: 1.0, r_out: [10\nplanets: - a\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(path)


def test_yaml_top_level_not_a_mapping(tmp_path):
    with pytest.raises(ConfigError, match="^parameters: must be a mapping"):
        load_config(write_yaml(tmp_path, "- 1\n- 2\n"))


def test_minimal_yaml_file_gets_the_defaults(tmp_path):
    text = yaml.safe_dump({"planets": [{"a": 5.2}]})
    cfg = load_config(write_yaml(tmp_path, text))
    assert cfg["viscosity"]["nu"] == DEFAULTS["viscosity"]["nu"][0]


@pytest.mark.parametrize("text", ["1e15", "1.0e15", "1.0e+15"])
def test_yaml_exponent_notation_is_a_number(tmp_path, text):
    # The paper's reference viscosity nu0 = 1e15 cm^2/s. PyYAML (YAML 1.1) reads `1e15` and
    # `1.0e15` as *strings* (only `1.0e+15` is a float), so a parameter file written the
    # natural way is refused with "viscosity.nu: must be a number, got '1e15'".
    path = write_yaml(tmp_path, f"planets: [{{a: 5.2}}]\nviscosity: {{nu: {text}}}\n")
    assert load_config(path)["viscosity"]["nu"] == 1.0e15


def _cli(*args, cwd):
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", os.path.join(ROOT, ".numba_cache"))   # as the Makefile
    return subprocess.run([sys.executable, "-m", "sphcore", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


BAD_FILES = {
    "planets[0].orbit": "planets: [{a: 5.2, orbit: wobbly}]\n",
    "disc.r_in": "disc: {r_in: 10.0, r_out: 2.0}\noutput: {t_ref_radius: 5.0}\n",
    "disc.n_particles": "disc: {n_particles: 10}\nplanets: [{a: 5.2}]\n",
    "planets[0].a": "planets: [{a: 9.0, e: 0.2}]\n",
    "disc.foo": "disc: {foo: 1.0}\nplanets: [{a: 5.2}]\n",
}


def test_cli_check(tmp_path):
    good = write_yaml(tmp_path, "disc: {n_particles: 1000}\nplanets: [{a: 5.2}]\n", "good.yaml")
    res = _cli("check", good, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for field, text in BAD_FILES.items():
        bad = write_yaml(tmp_path, text, "bad.yaml")
        res = _cli("check", bad, cwd=tmp_path)
        assert res.returncode == 2, (field, res.stderr)
        assert f"error: {field}" in res.stderr, (field, res.stderr)
    res = _cli("check", str(tmp_path / "missing.yaml"), cwd=tmp_path)
    assert res.returncode == 2 and "not found" in res.stderr


@pytest.mark.parametrize("field", ["planets[0].orbit", "disc.n_particles", "planets[0].a"])
def test_cli_run_refuses_before_any_work(tmp_path, field):
    bad = write_yaml(tmp_path, BAD_FILES[field], "bad.yaml")
    out = tmp_path / "out"
    res = _cli("run", bad, "--until", "1", "--out", str(out), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert f"error: {field}" in res.stderr
    # nothing was started: no restart file (the folder is not even created) and no
    # "new run" line (printed once the initial conditions exist)
    assert not out.exists() or not any(p.name.startswith("restart_") for p in out.iterdir())
    assert "new run" not in res.stderr and "Traceback" not in res.stderr


def test_cli_run_bad_until(tmp_path):
    good = write_yaml(tmp_path, "disc: {n_particles: 1000}\nplanets: [{a: 5.2}]\n", "good.yaml")
    out = tmp_path / "out"
    res = _cli("run", good, "--until", "-1", "--out", str(out), cwd=tmp_path)
    assert res.returncode == 2 and "--until" in res.stderr
    assert not out.exists()


# ----------------------------------------------------------------------------- fuzz
_SCALARS = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-10 ** 6, max_value=10 ** 6),
    st.integers(min_value=10 ** 300, max_value=10 ** 400),       # beyond float range
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, 5.2, 10.0, 0.5, 100, 1000, 1.0e15, "fixed", "free", "growing", "none",
                     "orbits", "yr", "disc", "ring", "summation", "continuity", "wobbly", ""]),
    st.text(max_size=6),
)
_VALUES = st.recursive(_SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=3),
    st.dictionaries(st.one_of(st.text(max_size=5), st.integers(), st.sampled_from(["a", "mass", "e", "r_in"])),
                    inner, max_size=3)), max_leaves=8)


def _schema_dict(schema):
    """Strategy for a mapping over (a random subset of) the schema's keys with random values,
    recursing into sections with a schema-shaped dict half the time, plus unknown keys."""
    entries = {}
    for key, spec in schema.items():
        if isinstance(spec, dict):
            entries[key] = st.one_of(_schema_dict(spec), _VALUES)
        elif isinstance(spec, list):
            entries[key] = st.one_of(st.lists(_schema_dict(PLANET_DEFAULTS), max_size=3), _VALUES)
        else:
            entries[key] = _VALUES
    known = st.fixed_dictionaries({}, optional=entries)
    return st.one_of(known, known, known, st.tuples(known, st.dictionaries(st.text(max_size=4), _VALUES,
                                                                          max_size=2)).map(
        lambda kv: {**kv[0], **kv[1]}))


@settings(max_examples=400, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(_schema_dict(DEFAULTS))
def test_validate_fuzz_raises_only_config_error(user):
    try:
        cfg = validate(user)
    except ConfigError as exc:
        # the message names a field (or says what is wrong with the whole tree)
        assert str(exc)
        return
    # accepted: a complete tree that validates to itself
    assert set(cfg) == set(DEFAULTS)
    assert validate(cfg) == cfg


def test_physics_diff_names_fields():
    a = validate(BASE)
    b = validate(with_("viscosity.nu", 2.0e15, with_("planets[0].a", 5.0)))
    assert config_mod.diff_physics(a, b) == ["planets[0].a", "viscosity.nu"]
    c = validate(with_("output.checkpoint_every", 3.0, with_("name", "other")))
    assert config_mod.diff_physics(a, c) == []
