"""The sensor and its faults: each fault does what it says, on its own stream, paired runs."""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest
import scipy.stats
import yaml
from conftest import tiny_config
from test_config import assert_rejected_naming

from aptrack import cli, config, evaluate, experiment, measure, report, scenario

SIGMA_MRAD = 0.2


@pytest.fixture(scope="module")
def base(default_config) -> dict:
    """The default config, validated."""
    return config.validate(copy.deepcopy(default_config))


@pytest.fixture(scope="module")
def scn(base):
    return scenario.build(base["scenario"], config.frame_period(base))


def with_faults(cfg: dict, faults: dict, runs: int = 30) -> dict:
    out = copy.deepcopy(cfg)
    out["measurement"]["faults"] = faults
    out["monte_carlo"]["runs"] = runs
    # The airborne study's still runs are Tab. 1's first ones: no more of them than there are.
    out["airborne"]["runs"] = min(out["airborne"]["runs"], runs)
    for study in ("handover", "matrix"):
        out["airborne"][study]["runs"] = min(out["airborne"][study]["runs"], runs)
    return config.validate(out)


def binomial_ok(count: int, n: int, p: float, z: float = 5.0) -> bool:
    """``count`` within z standard deviations of a binomial(n, p)'s mean."""
    return abs(count - n * p) <= z * np.sqrt(n * p * (1 - p)) + 1


# -- no fault: the data of before ----------------------------------------------------------------


def test_no_fault_is_the_plain_gaussian_noise(base, scn):
    """measurement.faults = {} gives exactly truth + sigma * N(0, 1) from the measurement stream."""
    data = measure.measurements(scn, with_faults(base, {}, runs=5))
    truth = np.stack([scn.azimuth, scn.elevation])
    children = np.random.SeedSequence(base["seed"]).spawn(2)[0].spawn(5)
    noise = np.stack([np.random.default_rng(c).standard_normal(truth.shape) for c in children])
    expected = truth[None] + SIGMA_MRAD * 1e-3 * noise
    assert data["z"].tobytes() == expected.tobytes()
    legacy = copy.deepcopy(with_faults(base, {}, runs=5))
    del legacy["measurement"]["faults"]  # a config from before the faults existed
    assert measure.measurements(scn, legacy)["z"].tobytes() == expected.tobytes()


def test_fault_stream_is_new():
    seed = 12345
    keys = {s.spawn_key for s in measure.streams(seed)} | {measure.tuning_stream(seed).spawn_key}
    assert measure.fault_stream(seed).spawn_key not in keys
    assert measure.fault_stream(seed, held_out=True).spawn_key not in keys
    assert measure.fault_stream(seed).spawn_key != measure.fault_stream(seed, True).spawn_key


# -- dropouts ------------------------------------------------------------------------------------


def test_dropouts_fraction_within_binomial_bounds(base, scn):
    clean = measure.measurements(scn, with_faults(base, {}))["z"]
    z = measure.measurements(scn, with_faults(base, {"dropout": {"fraction": 0.1}}))["z"]
    lost = np.isnan(z)
    # A lost frame loses both axes.
    assert np.array_equal(lost[:, 0], lost[:, 1])
    frames = lost[:, 0]
    assert binomial_ok(int(frames.sum()), frames.size, 0.1)
    for run in frames:  # every run, not just the pool
        assert binomial_ok(int(run.sum()), run.size, 0.1)
    # What is not lost is the no-fault measurement, unchanged: the faults have their own stream.
    assert np.array_equal(z[~lost], clean[~lost])


def test_dropout_zero_fraction_loses_nothing(base, scn):
    clean = measure.measurements(scn, with_faults(base, {}, runs=3))["z"]
    z = measure.measurements(scn, with_faults(base, {"dropout": {"fraction": 0.0}}, runs=3))["z"]
    assert np.array_equal(z, clean)


# -- blackout ------------------------------------------------------------------------------------


@pytest.mark.parametrize(("start", "duration"), [(100.0, 2.0), (0.0, 1.0), (33.33, 0.05)])
def test_blackout_exactly_where_configured(base, scn, start, duration):
    cfg = with_faults(base, {"blackout": {"start_s": start, "duration_s": duration}}, runs=4)
    clean = measure.measurements(scn, with_faults(base, {}, runs=4))["z"]
    z = measure.measurements(scn, cfg)["z"]
    h = config.frame_period(base)
    k = np.arange(scn.t.size)
    # Samples k h in [start, start + duration), by integer arithmetic on the sample index.
    expected = (k >= np.ceil(start / h - 1e-9)) & (k < np.ceil((start + duration) / h - 1e-9))
    assert np.array_equal(np.isnan(z), np.broadcast_to(expected, z.shape))
    assert np.array_equal(z[:, :, ~expected], clean[:, :, ~expected])
    assert measure.gap_end(cfg, scn.t) == pytest.approx(start + duration)


def test_blackout_mask_counts_two_seconds():
    t = np.arange(6000) * 0.02
    mask = measure.blackout_mask(t, 100.0, 2.0)
    assert mask.sum() == 100
    assert t[mask][0] == pytest.approx(100.0) and t[mask][-1] == pytest.approx(101.98)


# -- outliers ------------------------------------------------------------------------------------


def test_outliers_count_and_size(base, scn):
    faults = {"outliers": {"fraction": 0.01, "sigma_multiple": 50.0}}
    clean = measure.measurements(scn, with_faults(base, {}))["z"]
    z = measure.measurements(scn, with_faults(base, faults))["z"]
    d = (z - clean) / (SIGMA_MRAD * 1e-3)
    hit = np.abs(d) > 1e-6
    # A hit frame is displaced on both axes, by exactly 50 sigma with either sign.
    assert np.array_equal(hit[:, 0], hit[:, 1])
    assert np.allclose(np.abs(d[hit]), 50.0, rtol=1e-6)
    frames = hit[:, 0]
    assert binomial_ok(int(frames.sum()), frames.size, 0.01)
    positive = int(np.sum(d[hit] > 0))
    assert binomial_ok(positive, int(hit.sum()), 0.5)
    # Signs are independent between the axes: both combinations occur.
    same = np.sign(d[:, 0][frames]) == np.sign(d[:, 1][frames])
    assert 0 < same.sum() < same.size
    assert not np.isnan(z).any()


def test_outlier_displacement_scales_with_sigma(base, scn):
    small = measure.outlier_displacements((3, 2, 500), 0.05, 1.0, seed=7)
    large = measure.outlier_displacements((3, 2, 500), 0.05, 2.5, seed=7)
    assert np.array_equal(2.5 * small, large)
    assert not measure.outlier_displacements((3, 2, 500), 0.05, 0.0, seed=7).any()


# -- Student-t noise -----------------------------------------------------------------------------


def _t_noise(base, scn, match):
    faults = {"student_t": {"df": 3.0, "match": match}}
    data = measure.measurements(scn, with_faults(base, faults))
    return data["z"] - data["truth"][None]


def test_student_t_is_t3_at_the_stated_scale(base, scn):
    sigma = SIGMA_MRAD * 1e-3
    noise = _t_noise(base, scn, "std")
    scale = sigma * np.sqrt(1 / 3)  # same std: scale sqrt((df - 2) / df) sigma
    x = (noise / scale).ravel()
    assert scipy.stats.kstest(x, "t", args=(3,)).pvalue > 1e-3
    # The quartiles of t(3) at that scale, not of the Gaussian.
    q75 = np.quantile(np.abs(x), 0.5)
    assert q75 == pytest.approx(scipy.stats.t.ppf(0.75, 3), rel=0.02)
    # Heavy tails: beyond 5 sigma as often as t(3) says, where a Gaussian gives almost none.
    beyond = np.mean(np.abs(noise) > 5 * sigma)
    expected = 2 * scipy.stats.t.sf(5 * sigma / scale, 3)
    assert beyond == pytest.approx(expected, rel=0.1)
    assert 2 * scipy.stats.norm.sf(5) < expected / 1000
    # Same std: the sample std (a slowly converging estimate for df = 3) near sigma.
    assert np.std(noise) == pytest.approx(sigma, rel=0.15)


def test_student_t_scale_match_is_sqrt3_wider(base, scn):
    by_std, by_scale = _t_noise(base, scn, "std"), _t_noise(base, scn, "scale")
    assert np.allclose(by_scale, np.sqrt(3.0) * by_std, rtol=1e-9, atol=1e-15)
    x = (by_scale / (SIGMA_MRAD * 1e-3)).ravel()
    assert scipy.stats.kstest(x, "t", args=(3,)).pvalue > 1e-3


def test_student_t_keeps_the_runs_gaussian_draws(base, scn):
    """Paired: the t noise is the run's own Gaussian draw rescaled, so its signs are the same."""
    clean = measure.measurements(scn, with_faults(base, {}))
    gauss = clean["z"] - clean["truth"][None]
    t_noise = _t_noise(base, scn, "std")
    assert np.array_equal(np.sign(gauss), np.sign(t_noise))


def test_student_t_scale_function():
    assert measure.student_t_scale(2.0, 3.0, "scale") == 2.0
    assert measure.student_t_scale(2.0, 3.0, "std") == pytest.approx(2.0 / np.sqrt(3))
    assert measure.student_t_scale(1.0, 1e9, "std") == pytest.approx(1.0)
    for df, match in ((2.0, "std"), (0.0, "scale"), (-1.0, "scale"), (np.nan, "scale")):
        with pytest.raises(ValueError):
            measure.student_t_scale(1.0, df, match)


# -- seeding -------------------------------------------------------------------------------------

ALL = {
    "student_t": {"df": 3.0, "match": "std"},
    "outliers": {"fraction": 0.01, "sigma_multiple": 50.0},
    "dropout": {"fraction": 0.1},
    "blackout": {"start_s": 100.0, "duration_s": 2.0},
}


def test_faults_reproducible_and_seeded(base, scn):
    cfg = with_faults(base, ALL, runs=4)
    a, b = measure.measurements(scn, cfg)["z"], measure.measurements(scn, cfg)["z"]
    assert a.tobytes() == b.tobytes()
    other = copy.deepcopy(cfg)
    other["seed"] += 1
    c = measure.measurements(scn, other)["z"]
    assert not np.array_equal(np.isnan(a), np.isnan(c))


def test_a_run_does_not_depend_on_the_number_of_runs(base, scn):
    few = measure.measurements(scn, with_faults(base, ALL, runs=3))["z"]
    many = measure.measurements(scn, with_faults(base, ALL, runs=8))["z"]
    assert few.tobytes() == many[:3].tobytes()


def test_one_fault_does_not_change_anothers_draws(base, scn):
    drop = {"dropout": {"fraction": 0.1}}
    alone = measure.measurements(scn, with_faults(base, drop, runs=4))["z"]
    combined = measure.measurements(scn, with_faults(base, {**drop, **ALL}, runs=4))["z"]
    blackout = measure.blackout_mask(scn.t, 100.0, 2.0)
    lost_alone = np.isnan(alone[:, 0]) | blackout
    assert np.array_equal(lost_alone, np.isnan(combined[:, 0]))


@pytest.mark.parametrize(
    "seed",
    [11, np.random.SeedSequence(11), np.random.default_rng(11)],
    ids=["int", "seedsequence", "generator"],
)
def test_random_functions_take_any_seed(seed):
    mask = measure.dropout_mask((3, 1000), 0.2, seed)
    assert mask.shape == (3, 1000) and binomial_ok(int(mask.sum()), mask.size, 0.2)
    assert np.array_equal(mask, measure.dropout_mask((3, 1000), 0.2, 11))
    factors = measure.student_t_factors((3, 2, 100), 3.0, seed)
    assert factors.shape == (3, 2, 100) and np.all(factors > 0)
    out = measure.outlier_displacements((3, 2, 100), 0.1, 1.0, seed)
    assert out.shape == (3, 2, 100)


def test_bad_arguments_raise():
    with pytest.raises(ValueError):
        measure.dropout_mask((2, 10), 1.0, 0)
    with pytest.raises(ValueError):
        measure.outlier_displacements((2, 2, 10), 0.1, -1.0, 0)
    with pytest.raises(ValueError):
        measure.blackout_mask(np.arange(10.0), 1.0, 0.0)
    with pytest.raises(ValueError, match="unknown fault"):
        measure.apply_faults(
            np.zeros((2, 5)), np.zeros((1, 2, 5)), np.arange(5.0), 1.0, {"x": {}}, 0
        )


# -- the fault scenarios of the config -----------------------------------------------------------


def test_fault_point_is_paired_with_the_sweeps_reference(base):
    ref = config.sweep_point(base, "default", 0)
    none = config.fault_point(base, "none")
    assert none["monte_carlo"]["runs"] == base["sweeps"]["runs"]
    assert none["variants"]["rls_pf_robust"]["likelihood"] == "student_t"
    # The no-fault reference is the default sweep point's runs: the pipeline shares its tracks.
    for v in ("rls_pf", "kalman"):
        assert config.sweep_track_key(none, v) == config.sweep_track_key(ref, v)
    drop = config.fault_point(base, "dropouts")
    assert drop["measurement"]["faults"] == {"dropout": {"fraction": 0.1}}
    assert config.sweep_track_key(drop, "rls_pf") != config.sweep_track_key(none, "rls_pf")


def test_fault_scenarios_replace_the_main_faults(base):
    cfg = with_faults(base, {"outliers": {"fraction": 0.5, "sigma_multiple": 1.0}})
    assert config.fault_point(cfg, "none")["measurement"]["faults"] == {}
    assert config.fault_point(cfg, "blackout")["measurement"]["faults"] == {
        "blackout": {"start_s": 100.0, "duration_s": 2.0}
    }


def test_describe():
    assert measure.describe({}) == "no fault"
    assert measure.describe(ALL) == (
        "Student-t noise, df 3 (same std), outliers 1% at 50 sigma, dropouts 10%, "
        "blackout 2 s from 100 s"
    )


# -- every tracker stays finite under every fault ------------------------------------------------


@pytest.fixture(scope="module")
def tiny(default_config) -> dict:
    cfg = tiny_config(default_config)
    cfg["faults"]["scenarios"].update(
        {
            "everything": {**ALL, "blackout": {"start_s": 6.0, "duration_s": 2.0}},
            "blackout_at_start": {"blackout": {"start_s": 0.0, "duration_s": 3.0}},
            "many_dropouts": {"dropout": {"fraction": 0.9}},
            "heavy_outliers": {"outliers": {"fraction": 0.2, "sigma_multiple": 1000.0}},
        }
    )
    return config.validate(cfg)


def test_every_tracker_is_finite_under_every_fault(tiny):
    for fault in tiny["faults"]["scenarios"]:
        pcfg, data = cli._fault_data(tiny, fault)
        for variant in tiny["faults"]["variants"]:
            _, res = experiment.run_variant(pcfg, variant, data["z"])
            assert res.predicted.shape == data["z"].shape
            # Finite from each run's hand-over (its first finite measurement) on.
            handed = np.maximum.accumulate(np.isfinite(data["z"]), axis=-1)
            assert np.all(np.isfinite(res.predicted[handed])), (fault, variant)
            assert np.all(np.isfinite(res.filtered[handed])), (fault, variant)


# -- re-acquisition ------------------------------------------------------------------------------


def _reacq(err_mrad, gap_end, cfg):
    t = np.arange(err_mrad.shape[-1]) * 0.1
    return evaluate.reacquisition(np.asarray(err_mrad) * 1e-3, t, cfg, gap_end)


def test_reacquisition_rule(tiny):
    # 10 s at 10 Hz, FOV 3 mrad, hold 1 s (10 samples); the gap ends at t = 4 s (sample 40).
    n = 100
    in_lock = np.full(n, 1.0)
    late = in_lock.copy()
    late[:45] = 5.0  # out of lock until 4.5 s, then in for good
    never = in_lock.copy()
    never[30:] = 5.0
    brief = in_lock.copy()
    brief[:60] = 5.0
    brief[50:55] = 1.0  # 0.5 s back in lock is not a settled lock; the lock settles at 6 s
    out = _reacq(np.stack([in_lock, late, never, brief]), 4.0, tiny)
    assert np.allclose(out["reacquisition_time"], [0.0, 0.5, 6.0, 2.0])
    assert np.array_equal(out["reacquired"], [1.0, 1.0, 0.0, 1.0])


def test_reacquisition_needs_a_full_hold(tiny):
    err = np.full(100, 5.0)
    err[95:] = 1.0  # back for the last 0.5 s only: shorter than hold_s
    out = _reacq(err[None], 4.0, tiny)
    assert out["reacquired"][0] == 0.0 and out["reacquisition_time"][0] == pytest.approx(6.0)


# -- the report's text comes from the data -------------------------------------------------------


def _rows(cfg, robust_better_under, failed_runs):
    names = list(cfg["faults"]["scenarios"])
    ratios, summary = [], []
    for i, name in enumerate(names):
        good = name in robust_better_under
        for ind in ("rmse", "error_margin", "lose_tracking"):
            ratios.append(
                {
                    "sweep": "faults",
                    "point": str(i),
                    "numerator": "rls_pf",
                    "denominator": "rls_pf_robust",
                    "axis": "radial",
                    "indicator": ind,
                    "ratio": "3.0" if good else "1.0",
                    "ci_low": "2.0" if good else "0.9",
                    "ci_high": "4.0" if good else "1.1",
                    "runs": "30",
                }
            )
        if "blackout" in cfg["faults"]["scenarios"][name]:
            for tracker in cfg["faults"]["variants"]:
                fails = failed_runs.get(tracker, 0)
                for ind, mean in (("reacquired", 1 - fails / 30), ("reacquisition_time", 0.4)):
                    summary.append(
                        {
                            "sweep": "faults",
                            "point": str(i),
                            "tracker": tracker,
                            "axis": "radial",
                            "indicator": ind,
                            "mean": str(mean),
                            "ci_low": str(mean),
                            "ci_high": str(mean),
                            "runs": "30",
                        }
                    )
    return ratios, summary


def test_fault_text_follows_the_data(base):
    ratios, summary = _rows(base, {"outliers"}, {"rls_pf": 7})
    text = report.fault_text(ratios, summary, base, "radial")
    assert "significantly better under outliers" in text
    assert "no significant difference under none, dropouts, blackout, student_t" in text
    assert "`rls_pf` in 7 of 30 runs" in text
    ratios, summary = _rows(base, {"outliers", "student_t"}, {})
    text = report.fault_text(ratios, summary, base, "radial")
    assert "significantly better under outliers, student_t" in text
    assert "every tracker re-acquired in every run" in text
    assert "re-acquisition time is 0.400 s for every tracker" in text
    table = report.fault_table(summary, base, "radial")
    assert len(table) == len(base["faults"]["scenarios"]) * len(base["faults"]["variants"])
    assert {r["re-acquired"] for r in table if r["fault"].startswith("blackout")} == {
        "30 of 30 runs"
    }


# -- validation ----------------------------------------------------------------------------------


def _set(path, value):
    def mutate(cfg):
        node = cfg
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value

    return mutate


M = ("measurement", "faults")
S = ("faults", "scenarios")
# (description, mutation, key the error must name)
FAULT_BAD = [
    (
        "dropout fraction 1",
        _set((*M, "dropout"), {"fraction": 1.0}),
        "measurement.faults.dropout.fraction",
    ),
    (
        "dropout fraction negative",
        _set((*M, "dropout"), {"fraction": -0.1}),
        "measurement.faults.dropout.fraction",
    ),
    (
        "dropout fraction NaN",
        _set((*M, "dropout"), {"fraction": float("nan")}),
        "measurement.faults.dropout.fraction",
    ),
    (
        "dropout fraction inf",
        _set((*M, "dropout"), {"fraction": float("inf")}),
        "measurement.faults.dropout.fraction",
    ),
    (
        "dropout fraction text",
        _set((*M, "dropout"), {"fraction": "ten"}),
        "measurement.faults.dropout.fraction",
    ),
    ("dropout without fraction", _set((*M, "dropout"), {}), "measurement.faults.dropout.fraction"),
    ("unknown fault", _set((*M, "jitter"), {"fraction": 0.1}), "measurement.faults.jitter"),
    (
        "unknown fault key",
        _set((*M, "dropout"), {"fraction": 0.1, "rate": 1}),
        "measurement.faults.dropout.rate",
    ),
    (
        "blackout beyond the run",
        _set((*M, "blackout"), {"start_s": 119.0, "duration_s": 2.0}),
        "measurement.faults.blackout",
    ),
    (
        "blackout leaves no time to re-acquire",
        _set((*M, "blackout"), {"start_s": 118.0, "duration_s": 1.5}),
        "measurement.faults.blackout",
    ),
    (
        "blackout negative start",
        _set((*M, "blackout"), {"start_s": -1.0, "duration_s": 2.0}),
        "measurement.faults.blackout.start_s",
    ),
    (
        "blackout zero duration",
        _set((*M, "blackout"), {"start_s": 10.0, "duration_s": 0}),
        "measurement.faults.blackout.duration_s",
    ),
    (
        "blackout between samples",
        _set((*M, "blackout"), {"start_s": 10.005, "duration_s": 0.01}),
        "measurement.faults.blackout",
    ),
    (
        "negative sigma multiple",
        _set((*M, "outliers"), {"fraction": 0.01, "sigma_multiple": -50.0}),
        "measurement.faults.outliers.sigma_multiple",
    ),
    (
        "outlier fraction 1.5",
        _set((*M, "outliers"), {"fraction": 1.5, "sigma_multiple": 50.0}),
        "measurement.faults.outliers.fraction",
    ),
    (
        "df zero",
        _set((*M, "student_t"), {"df": 0, "match": "scale"}),
        "measurement.faults.student_t.df",
    ),
    (
        "df negative",
        _set((*M, "student_t"), {"df": -3.0, "match": "std"}),
        "measurement.faults.student_t.df",
    ),
    (
        "df NaN",
        _set((*M, "student_t"), {"df": float("nan"), "match": "std"}),
        "measurement.faults.student_t.df",
    ),
    (
        "df 2 at the same std",
        _set((*M, "student_t"), {"df": 2.0, "match": "std"}),
        "measurement.faults.student_t.df",
    ),
    (
        "unknown match",
        _set((*M, "student_t"), {"df": 3.0, "match": "iqr"}),
        "measurement.faults.student_t.match",
    ),
    ("faults not a mapping", _set(M, "none"), "measurement.faults"),
    (
        "scenario blackout beyond the run",
        _set((*S, "blackout"), {"blackout": {"start_s": 200.0, "duration_s": 2.0}}),
        "faults.scenarios.blackout.blackout",
    ),
    (
        "scenario dropout fraction 1",
        _set((*S, "dropouts"), {"dropout": {"fraction": 1.0}}),
        "faults.scenarios.dropouts.dropout.fraction",
    ),
    (
        "fault variant undefined",
        _set(("faults", "variants", "mystery"), {"likelihood": "student_t"}),
        "faults.variants.mystery",
    ),
    (
        "fault variant tuned",
        _set(("faults", "variants", "kalman"), {"process_noise": "tuned"}),
        "faults.variants.kalman.process_noise",
    ),
    (
        "fault variant bad likelihood",
        _set(("faults", "variants", "rls_pf_robust"), {"method": "rls_pf", "likelihood": "cauchy"}),
        "faults.variants.rls_pf_robust.likelihood",
    ),
    ("fault ratio unknown", _set(("faults", "ratios"), [["rls_pf", "nobody"]]), "faults.ratios[0]"),
    ("faults section missing", lambda c: c.pop("faults"), "faults"),
    ("no scenarios", _set(("faults", "scenarios"), {}), "faults.scenarios"),
]


@pytest.mark.parametrize(("what", "mutate", "key"), FAULT_BAD, ids=[b[0] for b in FAULT_BAD])
def test_bad_fault_values_name_their_key(default_config, what, mutate, key):
    assert_rejected_naming(default_config, mutate, key)


def test_good_fault_values_pass(default_config):
    cfg = copy.deepcopy(default_config)
    cfg["measurement"]["faults"] = {
        **ALL,
        "student_t": {"df": 1.0, "match": "scale"},  # Cauchy noise, at the sensor's scale
        "blackout": {"start_s": 117.0, "duration_s": 2.0},  # ends exactly hold_s before the end
    }
    config.validate(cfg)


CLI_CASES = [
    b
    for b in FAULT_BAD
    if b[0]
    in {
        "dropout fraction 1",
        "dropout fraction NaN",
        "blackout beyond the run",
        "negative sigma multiple",
        "df zero",
        "scenario blackout beyond the run",
    }
]


@pytest.mark.parametrize(("what", "mutate", "key"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
@pytest.mark.parametrize("command", ["measure", "sweep-track"])
def test_bad_fault_values_stop_the_cli(tmp_path, default_config, what, mutate, key, command):
    cfg = copy.deepcopy(default_config)
    mutate(cfg)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg, sort_keys=False))
    args = {
        "measure": ["--scenario", "data/scenario.csv", "--out", "data/m.npz"],
        "sweep-track": ["--fault", "dropouts", "--variant", "rls_pf", "--out", "data/t.npz"],
    }[command]
    res = subprocess.run(
        [sys.executable, "-m", "aptrack", command, "--config", str(bad), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"config error: {key}: "), res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not (tmp_path / "data").exists()


def test_unknown_fault_scenario_on_the_cli(tmp_path, tiny_config_file):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "aptrack",
            "sweep-track",
            "--config",
            str(tiny_config_file),
            "--fault",
            "lightning",
            "--variant",
            "rls_pf",
            "--out",
            str(tmp_path / "t.npz"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    assert res.stderr.startswith("config error: faults.scenarios: no fault scenario named")
    assert not (tmp_path / "t.npz").exists()
