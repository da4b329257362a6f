"""The metrics stage: tracking errors, summaries, Tab. 1 rows, Fig. 4 bands, the EIV check."""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import evaluate, report

CFG = {
    "seed": 1,
    "metrics": {
        "fov_mrad": 3.0,
        "hold_s": 1.0,
        "settle_band": 1.0,
        "rmse_from": "lock",
        "ci_level": 0.95,
        "ci_method": "t",
        "n_boot": 500,
    },
}


def test_tracking_errors_sign_and_radial():
    truth = np.array([[1.0, 1.0], [np.pi / 3, np.pi / 3]])
    pred = truth[None] - np.array([[[2e-3, 2e-3], [1e-3, 1e-3]]])
    err = evaluate.tracking_errors(truth, pred)
    np.testing.assert_allclose(err["azimuth"], 2e-3)
    np.testing.assert_allclose(err["elevation"], 1e-3)
    # cos 60 deg halves the azimuth error: sqrt(1e-3^2 + 1e-3^2).
    np.testing.assert_allclose(err["radial"], np.sqrt(2) * 1e-3)


def test_summaries_and_tab1_rows():
    t = np.arange(500) * 0.02
    errs = {"radial": np.full((4, 500), 1e-3)}
    errs["radial"][:, :100] = 5e-3  # 2 s out of lock, then 1 mrad
    per_run = {
        "rls_pf": evaluate.run_indicators(errs, t, CFG),
        "kalman": evaluate.run_indicators({"radial": 4 * errs["radial"]}, t, CFG),
    }
    rows = evaluate.summarise(per_run, CFG)
    by = {(r["tracker"], r["indicator"]): r for r in rows}
    assert by[("rls_pf", "rmse")]["mean"] == pytest.approx(1.0)  # mrad
    assert by[("rls_pf", "lose_tracking")]["mean"] == pytest.approx(2.0)
    assert by[("rls_pf", "response_time")]["mean"] == pytest.approx(2.0)
    assert by[("kalman", "lose_tracking")]["mean"] == pytest.approx(10.0)  # never in lock
    paper = report.paper_tab1()
    tab1 = evaluate.tab1_rows(rows, paper, "radial")
    assert [(r["indicator"], r["tracker"]) for r in tab1][:2] == [
        ("error_margin", "rls_pf"),
        ("error_margin", "kalman"),
    ]
    assert len(tab1) == 8 and tab1[1]["paper"] == 5.2
    ratio = {r["indicator"]: r for r in evaluate.ratios(per_run, CFG, "kalman", "rls_pf", 0.02)}
    assert ratio["lose_tracking"]["ratio"] == pytest.approx(5.0)
    # The Kalman never settles: its RMSE is over the whole run,
    # sqrt((100 * 20^2 + 400 * 4^2) / 500) mrad.
    assert ratio["rmse"]["ratio"] == pytest.approx(np.sqrt((100 * 400 + 400 * 16) / 500) / 1.0)


def test_time_ratios_floor_at_one_period():
    per_run = {
        name: {"radial": {k: np.zeros(5) for k in evaluate.INDICATORS}} for name in ("a", "b")
    }
    rows = evaluate.ratios(per_run, CFG, "a", "b", 0.02)
    by = {r["indicator"]: r for r in rows}
    assert by["lose_tracking"]["ratio"] == 1.0  # 0 / 0 floored: the same, not undefined


def test_error_bands_pick_the_median_run():
    errors = np.arange(5)[:, None] * np.ones((5, 10))
    bands = evaluate.error_bands(errors, np.array([3.0, 1.0, 2.0, 5.0, 4.0]))
    # RMSEs sorted: 1 (run 1), 2 (run 2), 3 (run 0), 4, 5: the median is run 0.
    assert bands["index"] == 0
    np.testing.assert_array_equal(bands["run"], errors[0])
    np.testing.assert_allclose(bands["median"], 2.0)


def test_errors_in_variables_limit():
    h = 0.02
    rng = np.random.default_rng(0)
    truth = np.zeros((2, 50000))
    z = 2e-4 * rng.standard_normal((2, 2, 50000))
    eiv = evaluate.errors_in_variables(z, truth, h)
    assert eiv["noise_only_a"] == pytest.approx(5 / (16 * h), rel=0.03)


def test_join_window_and_fraction():
    t = np.arange(100) * 0.1
    err = np.zeros((1, 100))
    err[0, 52] = 4e-3  # 0.2 s after the join at 5 s
    err[0, 10] = 9e-3  # before any join
    assert evaluate.join_max_error(err, t, np.array([0.0, 5.0]), 1.0)[0] == 4e-3
    assert evaluate.fraction_below(err, t, 2e-3)[0] == pytest.approx(0.98)
