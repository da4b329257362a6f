"""Config validation: every bad value gives one line naming its key; the open-choices table."""

from __future__ import annotations

import copy
import re

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from aptrack import config

# (description, mutation, key the error must name)
BAD = [
    ("negative h", lambda c: c["frames"].__setitem__("period_s", -0.02), "frames.period_s"),
    ("zero h", lambda c: c["frames"].__setitem__("period_s", 0), "frames.period_s"),
    ("h as string", lambda c: c["frames"].__setitem__("period_s", "fast"), "frames.period_s"),
    ("h NaN", lambda c: c["frames"].__setitem__("period_s", float("nan")), "frames.period_s"),
    ("h inf", lambda c: c["frames"].__setitem__("period_s", float("inf")), "frames.period_s"),
    (
        "h not dividing duration",
        lambda c: c["frames"].__setitem__("period_s", 0.07),
        "frames.period_s",
    ),
    (
        "negative duration",
        lambda c: c["scenario"]["segments"][1].__setitem__("duration_s", -25),
        "scenario.segments[1].duration_s",
    ),
    (
        "zero duration",
        lambda c: c["scenario"]["segments"][4].__setitem__("duration_s", 0),
        "scenario.segments[4].duration_s",
    ),
    (
        "durations not adding up",
        lambda c: c["scenario"]["segments"][1].__setitem__("duration_s", 20),
        "scenario.segments",
    ),
    ("unknown top-level key", lambda c: c.__setitem__("colour", "red"), "colour"),
    (
        "unknown nested key",
        lambda c: c["scenario"]["geometry"].__setitem__("Z3_m", 1.0),
        "scenario.geometry.Z3_m",
    ),
    (
        "unknown segment kind",
        lambda c: c["scenario"]["segments"][0].__setitem__("kind", "spiral"),
        "scenario.segments[0].kind",
    ),
    (
        "turn rate on a line",
        lambda c: c["scenario"]["segments"][1].__setitem__("turn_rate_deg_s", 3),
        "scenario.segments[1].turn_rate_deg_s",
    ),
    (
        "circle with zero rate",
        lambda c: c["scenario"]["segments"][0].__setitem__("turn_rate_deg_s", 0),
        "scenario.segments[0].turn_rate_deg_s",
    ),
    ("missing section", lambda c: c.pop("measurement"), "measurement"),
    (
        "negative noise",
        lambda c: c["measurement"].__setitem__("meas_std_mrad", -1),
        "measurement.meas_std_mrad",
    ),
    ("L zero", lambda c: c["scenario"]["geometry"].__setitem__("L_m", 0), "scenario.geometry.L_m"),
    (
        "start of wrong length",
        lambda c: c["scenario"].__setitem__("start_m", [1.0]),
        "scenario.start_m",
    ),
    ("seed negative", lambda c: c.__setitem__("seed", -1), "seed"),
    ("seed float", lambda c: c.__setitem__("seed", 1.5), "seed"),
    (
        "bool for a number",
        lambda c: c["scenario"].__setitem__("speed_m_s", True),
        "scenario.speed_m_s",
    ),
    ("dpi zero", lambda c: c["figures"].__setitem__("dpi", 0), "figures.dpi"),
    (
        "n_particles zero",
        lambda c: c["trackers"].__setitem__("n_particles", 0),
        "trackers.n_particles",
    ),
    (
        "n_particles negative",
        lambda c: c["trackers"].__setitem__("n_particles", -100),
        "trackers.n_particles",
    ),
    (
        "n_particles fractional",
        lambda c: c["trackers"].__setitem__("n_particles", 10.5),
        "trackers.n_particles",
    ),
    (
        "forgetting zero",
        lambda c: c["trackers"].__setitem__("forgetting", 0),
        "trackers.forgetting",
    ),
    (
        "forgetting above one",
        lambda c: c["trackers"].__setitem__("forgetting", 1.01),
        "trackers.forgetting",
    ),
    ("fov zero", lambda c: c["metrics"].__setitem__("fov_mrad", 0), "metrics.fov_mrad"),
    ("fov negative", lambda c: c["metrics"].__setitem__("fov_mrad", -3), "metrics.fov_mrad"),
    (
        "unknown tracker method",
        lambda c: c["variants"]["rls_pf"].__setitem__("method", "no_such_tracker"),
        "variants.rls_pf.method",
    ),
    (
        "unknown tracker in the sweeps",
        lambda c: c["sweeps"].__setitem__("variants", ["rls_pf", "ukf"]),
        "sweeps.variants",
    ),
    (
        "unknown likelihood",
        lambda c: c["trackers"].__setitem__("likelihood", "cauchy"),
        "trackers.likelihood",
    ),
]

# At least 20 bad configs, each through the CLI and the Snakefile (test_pipeline
# runs every case above, and its own YAML-text cases, through both).
assert len(BAD) >= 20, len(BAD)


def test_default_config_is_valid(default_config):
    assert config.validate(copy.deepcopy(default_config)) == default_config
    assert config.load(config.DEFAULT_CONFIG) == default_config


def assert_rejected_naming(cfg: dict, mutate, key: str) -> None:
    """The mutated copy of cfg fails validation with one line naming ``key``."""
    cfg = copy.deepcopy(cfg)
    mutate(cfg)
    with pytest.raises(config.ConfigError) as exc:
        config.validate(cfg)
    message = str(exc.value)
    assert message.startswith(f"config error: {key}: "), message
    assert "\n" not in message


@pytest.mark.parametrize(("what", "mutate", "key"), BAD, ids=[b[0] for b in BAD])
def test_bad_values_name_their_key(default_config, what, mutate, key):
    assert_rejected_naming(default_config, mutate, key)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("", "the file is empty"),
        ("seed: [1, 2\n", "YAML syntax error at line"),
        ("- 1\n- 2\n", "expected a mapping"),
        ("seed: .nan\n", "non-finite"),
    ],
    ids=["empty", "yaml-syntax", "not-a-mapping", "yaml-nan"],
)
def test_bad_files(tmp_path, text, problem):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(config.ConfigError, match=problem):
        config.load(path)


def test_missing_file(tmp_path):
    with pytest.raises(config.ConfigError, match="cannot read the file"):
        config.load(tmp_path / "nope.yaml")


@settings(max_examples=150, deadline=None)
@given(
    path=st.sampled_from(
        [
            ("frames", "period_s"),
            ("scenario", "duration_s"),
            ("scenario", "speed_m_s"),
            ("scenario", "geometry", "L_m"),
            ("measurement", "meas_std_mrad"),
            ("trackers", "n_particles"),
            ("trackers", "forgetting"),
            ("trackers", "meas_std"),
            ("metrics", "fov_mrad"),
        ]
    ),
    value=st.one_of(
        st.floats(max_value=0.0),
        st.sampled_from([float("nan"), float("inf"), -float("inf")]),
        st.text(max_size=5),
        st.none(),
        st.lists(st.integers(), max_size=2),
    ),
)
def test_invalid_positive_numbers_are_rejected(default_config, path, value):
    cfg = copy.deepcopy(default_config)
    node = cfg
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    with pytest.raises(config.ConfigError) as exc:
        config.validate(cfg)
    assert str(exc.value).startswith("config error: ")
    assert "\n" not in str(exc.value)


def leaves(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, f"{prefix}.{k}" if prefix else k)
    else:
        yield prefix


def test_every_key_has_a_reason(default_config):
    rows = config.open_choices(default_config)
    keys = {r["key"] for r in rows}
    assert all(r["reason"] for r in rows)
    for leaf in leaves(default_config):
        # A key is explained by its own comment or by that of the entry it belongs to.
        ancestors = [leaf[: m.start()] for m in re.finditer(r"[.\[]", leaf)] + [leaf]
        assert keys & set(ancestors), f"{leaf} has no reason comment in config.yaml"
    by_key = {r["key"]: r for r in rows}
    assert by_key["frames.period_s"]["value"] == "0.02"
    assert "50 Hz" in by_key["frames.period_s"]["reason"]
    assert by_key["scenario.segments[4]"]["value"].startswith("{accel_m_s2: 0.2")


def test_open_choices_show_resolved_values(default_config):
    cfg = copy.deepcopy(default_config)
    cfg["frames"]["period_s"] = 0.01
    by_key = {r["key"]: r for r in config.open_choices(cfg)}
    assert by_key["frames.period_s"]["value"] == "0.01"


def test_hash_is_canonical(default_config):
    shuffled = yaml.safe_load(yaml.safe_dump(default_config, sort_keys=True))
    assert config.config_hash(shuffled) == config.config_hash(default_config)
    changed = copy.deepcopy(default_config)
    changed["seed"] += 1
    assert config.config_hash(changed) != config.config_hash(default_config)


def test_a_job_skips_validating_what_the_workflow_validated(tmp_path, monkeypatch):
    """load() trusts the workflow's stamp (the hash of the config it validated) and nothing else:
    a config with a bad value passes under its own hash, fails under any other, and the
    validate subcommand checks it whatever the stamp says."""
    import subprocess
    import sys

    bad = yaml.safe_load(config.DEFAULT_CONFIG.read_text())
    bad["trackers"]["n_particles"] = 0
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    monkeypatch.setenv(config.VALIDATED_ENV, config.config_hash(bad))
    assert config.load(path)["trackers"]["n_particles"] == 0
    res = subprocess.run([sys.executable, "-m", "aptrack", "validate", "--config", str(path)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "trackers.n_particles" in res.stderr, res.stderr
    monkeypatch.setenv(config.VALIDATED_ENV, "0" * 64)
    with pytest.raises(config.ConfigError, match=r"trackers\.n_particles"):
        config.load(path)


def test_an_old_config_setting_scenario_h_is_told_where_it_moved(default_config):
    cfg = copy.deepcopy(default_config)
    cfg["scenario"]["h"] = 0.02
    with pytest.raises(config.ConfigError) as exc:
        config.validate(cfg)
    assert exc.value.key == "scenario.h" and "frames.period_s" in exc.value.problem
    assert "\n" not in str(exc.value)


def test_a_sweep_point_overriding_scenario_h_is_told_where_it_moved(default_config):
    cfg = copy.deepcopy(default_config)
    cfg["sweeps"]["points"]["sampling_period"] = [{"scenario.h": 0.01}]
    with pytest.raises(config.ConfigError) as exc:
        config.validate(cfg)
    assert exc.value.key == "sweeps.points.sampling_period[0]"
    assert exc.value.problem.startswith("scenario.h: moved to frames.period_s")


def test_the_frame_period_lives_in_frames(default_config):
    cfg = copy.deepcopy(default_config)
    assert config.frame_period(cfg) == 0.02 and "h" not in cfg["scenario"]
    cfg["frames"]["period_s"] = 0.01
    assert config.frame_period(config.validate(cfg)) == 0.01


def test_the_hand_over_window_is_bounded_by_tab1s_trajectory(default_config):
    cfg = copy.deepcopy(default_config)
    assert config.experiment_duration(cfg) == pytest.approx(120.0)
    cfg["airborne"]["handover"]["duration_s"] = config.experiment_duration(cfg)
    config.validate(cfg)  # the whole trajectory: allowed
    cfg["airborne"]["handover"]["duration_s"] = 121.0
    with pytest.raises(config.ConfigError) as exc:
        config.validate(cfg)
    assert exc.value.key == "airborne.handover.duration_s" and "120 s" in exc.value.problem


def test_loading_the_config_imports_no_numerical_library():
    # Every pipeline job loads the config at start-up: a check that pulls in scipy, numba,
    # matplotlib or python-control makes every job pay for it (scipy.linalg alone ~0.25 s).
    import subprocess
    import sys

    heavy = ("scipy", "numba", "matplotlib", "control", "filterpy", "skyfield")
    code = (
        "import sys\n"
        "from aptrack import cli, config\n"
        "config.load(config.DEFAULT_CONFIG)\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r})))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
