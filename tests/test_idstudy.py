"""The identification study (aptrack.idstudy) and its paths (aptrack.modelpaths)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from aptrack import config, idstudy, modelpaths
from aptrack.store import load_npz, read_csv


@pytest.fixture(scope="module")
def cfg(default_config) -> dict:
    """The default config with a study small enough for a unit test."""
    c = copy.deepcopy(default_config)
    sec = c["identification"]
    sec["runs"] = 2
    sec["control"] = {**sec["control"], "runs": 4}
    # The joint particles, the study's slowest tracker (numpy), at a fifth of their count: the
    # study's bookkeeping is under test here, tests/test_joint_pf.py tests the filter.
    sec["variants"]["joint_pf"] = {**sec["variants"]["joint_pf"], "n_particles": 100}
    # The singer path at 10 s (two 5 s segments), for the same reason:
    # tests/test_idstudy.py's one-second-step test runs the default's.
    sec["paths"]["singer"] = {**sec["paths"]["singer"], "duration_s": 10, "segment_s": 5}
    return config.validate(c)


def third_derivative(x: np.ndarray, h: float) -> np.ndarray:
    return (x[..., 3:] - 3 * x[..., 2:-1] + 3 * x[..., 1:-2] - x[..., :-3]) / h**3


def test_singer_path_follows_eq_2_with_its_a() -> None:
    h, tau = 0.02, 2.0
    t, x, starts, params = modelpaths.singer_path(20.0, 10.0, tau, 0.05, h)
    np.testing.assert_allclose(starts, [0.0, 10.0])
    assert np.all(params[..., 0] == -1 / tau) and np.all(params[..., 1] == 0)
    # Away from the joins: x''' = a x'' (finite differences, O(h) accurate).
    jerk = third_derivative(x, h)
    acc = (x[..., 2:-1] - 2 * x[..., 1:-2] + x[..., :-3]) / h**2
    inside = (t[:-3] > 0.5) & (t[:-3] < 9.5)
    np.testing.assert_allclose(jerk[:, inside], -acc[:, inside] / tau, rtol=0.01)
    # The acceleration steps to +-A at each start, the elevation's half the azimuth's.
    assert acc[0, 0] == pytest.approx(0.05, rel=0.02)
    assert acc[1, 0] == pytest.approx(0.025, rel=0.02)


def test_jerk_path_has_the_constant_jerk_of_its_segment() -> None:
    h, j = 0.02, 0.01
    t, x, starts, _ = modelpaths.jerk_path(10.0, 2.5, j, h)
    jerk = third_derivative(x, h)
    for k, s0 in enumerate(starts):
        sel = (t[:-3] > s0 + 0.1) & (t[:-3] < s0 + 2.4)
        sign = modelpaths.JERK_SIGNS[k % 4]
        np.testing.assert_allclose(jerk[0, sel], sign * j, rtol=1e-5)
        np.testing.assert_allclose(jerk[1, sel], -0.5 * sign * j, rtol=1e-5)
    # The sign pattern keeps the rate bounded: back to zero acceleration after four segments
    # (up to the last frames' j h and the differences' offset).
    acc = np.diff(x, 2) / h**2
    assert abs(acc[0, -1]) < 3 * j * h
    assert np.max(np.abs(acc[0])) == pytest.approx(2.5 * j, rel=0.01)


def test_wall_path_at_scale_one_is_the_papers(cfg) -> None:
    from aptrack import scenario

    _, truth, starts, params = modelpaths.wall_path(cfg, (85.0, 35.0), 1.0)
    scn = scenario.build(cfg["scenario"], config.frame_period(cfg))
    np.testing.assert_array_equal(truth[0], scn.azimuth[4250:])
    np.testing.assert_allclose(starts, [0.0, 30.0])
    assert params is None
    _, fast, _, _ = modelpaths.wall_path(cfg, (85.0, 35.0), 5.0)
    rate = np.abs(np.diff(fast[0]))
    np.testing.assert_allclose(rate, 5 * np.abs(np.diff(truth[0])), rtol=1e-9)


def test_study_returns_the_truth_where_it_should(cfg) -> None:
    # The bias table's positive control: clean data give (a, b) within kappa's 1%; noisy least
    # squares goes to the ceiling at M = 1; bias compensation removes it at 1 s.
    rows = {
        (r["stride"], r["length_s"], r["noise_mrad"], r["estimator"]): r
        for r in idstudy.bias_rows(cfg)
    }
    assert rows[(1, 60, 0.0, "ls")]["a_pooled"] == pytest.approx(-0.5, rel=0.01)
    assert rows[(1, 60, 0.2, "ls")]["a_pooled"] == pytest.approx(15.625, rel=0.05)
    assert rows[(50, 60, 0.2, "bias_compensated")]["a_pooled"] == pytest.approx(-0.5, abs=0.1)
    assert rows[(50, 60, 0.2, "ls")]["a_pooled"] > -0.45
    # Against N and the noise: the first 10 s hold 500 rows at M = 1 (5 frames fewer); the
    # decimated least squares' bias at 1 s grows with the noise (towards its ceiling 0.31).
    assert rows[(1, 10, 0.0, "ls")]["rows"] == 495
    assert rows[(50, 60, 1.0, "ls")]["a_pooled"] > rows[(50, 60, 0.2, "ls")]["a_pooled"]


def test_the_later_segments_shrink_through_the_rows_across_their_joins(cfg) -> None:
    # Noise-free, batch, no guard: the rows inside a later Singer segment give its a, and the
    # few (5M) rows whose stencil straddles the acceleration's step pull it towards 0.
    rows = [r for r in idstudy.join_rows(cfg) if r["path"] == "singer" and r["stride"] == 1]
    assert rows[0]["rows_straddling"] == 0
    assert rows[0]["a_with_joins"] == pytest.approx(-0.5, abs=0.01)
    later = rows[1]
    assert later["rows_straddling"] == 5 and later["rows_inside"] > 200
    assert later["a_inside"] == pytest.approx(-0.5, abs=0.01)
    assert later["a_with_joins"] > -0.35


@pytest.fixture(scope="module")
def study(cfg, tmp_path_factory) -> Path:
    """The study's job files on ``cfg``, written once for the tests that read them."""
    folder = tmp_path_factory.mktemp("identification")
    idstudy.run(cfg, folder)
    return folder


def test_run_path_scores_every_variant_in_both_loops(cfg, study) -> None:
    assert cfg["identification"]["closed"]
    tab1 = [r for r in read_csv(study / "tab1.csv") if r["path"] == "singer"]
    ratios = [r for r in read_csv(study / "ratios.csv") if r["path"] == "singer"]
    params = [r for r in read_csv(study / "params.csv") if r["path"] == "singer"]
    series = {k.split("/", 1)[1]: v for k, v in load_npz(study / "series.npz").items()
              if k.startswith("singer/")}  # fmt: skip
    variants = set(cfg["identification"]["variants"])
    assert {r["tracker"] for r in tab1 if r["loop"] == "open"} == variants
    # The closed loop: every variant and the oracle's floor, which no tracker's pointing beats.
    assert {r["tracker"] for r in tab1 if r["loop"] == "closed"} == variants | {"oracle"}
    rmse = {
        (r["loop"], r["tracker"]): float(r["mean"])
        for r in tab1
        if r["axis"] == "radial" and r["indicator"] == "rmse"
    }
    assert all(rmse[("closed", "oracle")] < rmse[("closed", v)] for v in variants)
    # The servo's lag is in the closed loop's error, not in the open loop's.
    assert rmse[("closed", "kalman")] > rmse[("open", "kalman")]
    # Told the path's true (a, b), the same Kalman filter tracks better: the model matters here.
    assert rmse[("open", "known_singer_ab")] < 0.995 * rmse[("open", "kalman")]
    for loop in ("open", "closed"):
        assert {(r["numerator"], r["denominator"]) for r in ratios if r["loop"] == loop} == {
            tuple(p) for p in cfg["identification"]["verdict"]
        }
    # The (a, b) rows carry the path's truth; the identifying variants' series are there.
    assert {float(r["a_true"]) for r in params} == {-0.5}
    assert series["rls_kf_bc"].shape == (2, series["t"].size, 2)
    assert series["joint_pf"].shape == (2, series["t"].size, 2)


def test_section_renders_from_the_jobs_files(cfg, study) -> None:
    text = idstudy.section(cfg, study, study / "none.png")
    assert "Positive control" in text
    assert any(v in text for v in ("identification helps", "identification hurts", "no detectable"))
    for name in cfg["identification"]["paths"]:
        assert f"<td>{name}</td>" in text
        assert f"<li>{name}: " in text
    # Answer first: the verdicts of both loops before the numbers, which the report folds.
    answer, numbers = text.split(idstudy.NUMBERS)
    assert "(open): " in answer and "(closed): " in answer and "<table" not in answer
    assert "<td>closed</td>" in numbers and "<td>oracle</td>" in numbers
    assert "joint_pf against kalman" in text and "straddling rows" in text
    # The evidence beside each verdict: the ratio and the a in use against the truth.
    assert "kalman/joint_pf " in answer and "Identified per segment: " in answer
    assert "at every selection step" in numbers and "<td>50 (1)</td>" in numbers


def test_a_study_of_a_wall_path_alone_runs(cfg, tmp_path) -> None:
    # No model path: no joins (a header-only joins.csv), and no stencil sentence.
    sec = cfg["identification"]
    small = {
        **cfg,
        "identification": {
            **sec,
            "closed": False,
            "strides": [1, 5],
            "control": {**sec["control"], "runs": 2, "lengths_s": [10]},
            "paths": {"paper": {"kind": "wall", "window_s": [0, 10], "rate_scale": 1}},
            "variants": {"kalman": {}, "rls_kf": {"method": "rls_kf"}},
            "stride_variants": [],
            "verdict": [["kalman", "rls_kf"]],
        },
    }
    idstudy.run(small, tmp_path)
    assert read_csv(tmp_path / "joins.csv") == []
    assert {r["tracker"] for r in read_csv(tmp_path / "params.csv")} == {"rls_kf"}
    assert read_csv(tmp_path / "strides.csv") == []  # the small study re-strides nothing
    text = idstudy.section(small, tmp_path, tmp_path / "none.png")
    assert "<li>paper: " in text and "Rows as long" not in text


def test_rows_as_long_as_the_segments_are_named(default_config) -> None:
    # The 1 s stride's rows span 5 s: the default jerk path's 2.5 s segments hold none whole,
    # the singer path's 12.5 s segments do.
    rows = {(r["tracker"], r["path"]): r for r in idstudy.stencil_rows(default_config)}
    assert rows[("rls_kf_bc", "jerk")]["span_s"] == pytest.approx(5.0)
    assert rows[("rls_pf", "singer")]["span_s"] == pytest.approx(0.1)
    text = idstudy._stencils(default_config)
    assert "rls_kf_bc on jerk" in text and "on singer" not in text and "rls_pf on" not in text


def test_identification_alone_is_what_the_tracker_uses(cfg) -> None:
    # Fed by the measurements, the identification does not depend on its filter on a series
    # without gaps or gated samples: the same (a, b) at every step as rls_kf_bc's own.
    from aptrack import configbase, experiment, trackers

    data = idstudy.path_measurements(cfg, "jerk")
    method, params = idstudy.tracker_options(cfg, idstudy.variants(cfg)["rls_kf_bc"])
    h = configbase.frame_period(cfg)
    res = trackers.track(data["z"], h, method, seed=experiment.tracker_seed(cfg), **params)
    alone = idstudy.identify_alone(data["z"], h, method, params)
    np.testing.assert_array_equal(alone, res.params)
    assert np.ptp(alone[..., 1]) > 0  # it identified something: b moved off its prior


def test_the_one_second_step_identifies_the_first_singer_segment(default_config) -> None:
    # The default singer path's 12.5 s segments at M = 50 (1 s): 375 rows inside each; bias
    # compensation returns a = -0.5 on the first segment, at M = 1 it does not (a far from
    # -0.5), and the second segment returns the join's a (its straddling rows in the memory).
    c = copy.deepcopy(default_config)
    c["identification"].update(runs=2, strides=[1, 50])
    data = idstudy.path_measurements(c, "singer")
    rows = {
        (r["stride"], r["segment"]): r
        for r in idstudy.stride_rows(c, "singer", data)
        if r["axis"] == "azimuth"
    }
    assert rows[(50, 0)]["rows_inside"] == 375 and rows[(1, 1)]["rows_inside"] == 620
    assert rows[(50, 0)]["a_median"] == pytest.approx(-0.5, abs=0.03)
    assert rows[(50, 0)]["a_p05"] > -0.6 and rows[(50, 0)]["a_p95"] < -0.4
    assert abs(rows[(1, 0)]["a_median"] + 0.5) > 0.3
    assert rows[(50, 1)]["a_median"] > -0.3


def test_every_variant_starts_from_the_studys_hand_over_prior(cfg) -> None:
    wide = cfg["identification"]["prior_std"]
    assert wide != cfg["trackers"]["prior_std"]
    for name, spec in idstudy.variants(cfg).items():
        _, params = idstudy.tracker_options(cfg, spec)
        assert params["prior_std"] == wide, name
    # A variant's own prior is kept; null leaves the trackers section's.
    _, own = idstudy.tracker_options(cfg, {"method": "joint_pf", "prior_std": [1.0, 1.0, 1.0]})
    assert own["prior_std"] == [1.0, 1.0, 1.0]
    plain = {**cfg, "identification": {**cfg["identification"], "prior_std": None}}
    _, params = idstudy.tracker_options(plain, {"method": "kalman"})
    assert params["prior_std"] == cfg["trackers"]["prior_std"]


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda s: s["variants"].update(nope={}), "identification.variants.nope"),
        (lambda s: s["variants"].update(x={"method": "kalman", "forgetting": 0.9}),
         "identification.variants.x.forgetting"),
        (lambda s: s["verdict"].append(["kalman", "nope"]), "identification.verdict[5]"),
        (lambda s: s["paths"]["singer"].update(segment_s=99), "identification.paths.singer"),
        (lambda s: s["paths"].update(p={"kind": "wall", "window_s": [100, 30], "rate_scale": 1}),
         "identification.paths.p.window_s"),
        (lambda s: s["paths"]["jerk"].update(tau_s=1.0), "identification.paths.jerk"),
        (lambda s: s.update(strides=[0]), "identification.strides[0]"),
        (lambda s: s.update(prior_std=[2e-4, 0.05]), "identification.prior_std"),
        (lambda s: s.update(stride_variants=["nope"]), "identification.stride_variants[0]"),
        (lambda s: s.update(stride_variants=["kalman"]), "identification.stride_variants[0]"),
        (lambda s: s.update(stride_variants=["joint_pf"]), "identification.stride_variants[0]"),
        (lambda s: s["variants"].update(f={"method": "rls_kf", "identify_from": "filtered"})
         or s.update(stride_variants=["f"]), "identification.stride_variants[0]"),
        (lambda s: s["control"].update(lengths_s=[10, 90]), "identification.control.lengths_s[1]"),
    ],
)
def test_bad_values_are_refused_naming_the_key(default_config, edit, key) -> None:
    c = copy.deepcopy(default_config)
    edit(c["identification"])
    with pytest.raises(config.ConfigError) as exc:
        config.validate(c)
    assert str(exc.value).startswith(f"config error: {key}"), str(exc.value)


def test_figure_draws_the_truth_black_and_on_top() -> None:
    from matplotlib.colors import to_hex

    from aptrack import plots_identification

    t = np.arange(50) * 0.02
    truth = np.zeros((2, 50, 2))
    rough = np.random.default_rng(0).normal(0, 1.0, (2, 50, 2))
    series = {"p/t": t, "p/params": truth, "p/smooth": truth + 0.01, "p/rough": rough}
    names = [f"v{i}" for i in range(12)] + ["smooth", "rough"]
    fig = plots_identification.params_figure(series, ["p"], names)
    for ax in fig.axes:
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert to_hex(lines["true"].get_color()) == "#000000"
        assert all(to_hex(lines[k].get_color()) != "#000000" for k in ("smooth", "rough"))
        assert lines["true"].get_zorder() > lines["smooth"].get_zorder()
        assert lines["smooth"].get_zorder() > lines["rough"].get_zorder()
