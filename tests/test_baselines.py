"""The classical baselines (cv, singer, cs, imm, ghk), each against an independent reference.

References: filterpy's ``KalmanFilter`` with filterpy's own discretizations (cv, singer),
a plain per-run loop written from the textbook equations (cs, which no library has), filterpy's
``IMMEstimator`` with the predictive mean taken from its ``cbar`` and its filters (imm), and
filterpy's ``GHKFilter`` (ghk). Then what every tracker owes the interface: stepping equals
``track``, batched equals single runs, NaN coasts, the hand-over of base.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.common import Q_continuous_white_noise, van_loan_discretization
from filterpy.gh import GHKFilter, critical_damping_parameters
from filterpy.kalman import IMMEstimator, KalmanFilter

from aptrack import baselines, config, trackers
from aptrack.trackers import ghk, imm

H = 0.02
BASELINES = ("cv", "singer", "cs", "imm", "ghk")
PRIOR = np.asarray(trackers.DEFAULTS["prior_std"])
R = trackers.DEFAULTS["meas_std"] ** 2
UNGATED = {"innovation_gate": None, "reacquire_after": None}


def angles(runs: int = 3, T: int = 600, seed: int = 4) -> np.ndarray:
    """A maneuvering angle (two sinusoids and a late acceleration) seen with 0.2 mrad noise."""
    t = np.arange(T) * H
    truth = 0.3 + 0.05 * np.sin(0.6 * t) + 0.02 * np.sin(1.7 * t + 1.0)
    truth = truth + 0.01 * np.clip(t - 0.7 * t[-1], 0, None) ** 2
    rng = np.random.default_rng(seed)
    return truth + 2e-4 * rng.standard_normal((runs, T))


def filterpy_kf(z: np.ndarray, F: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """filterpy's KalmanFilter over one series from the shared prior: (predicted, filtered)."""
    n = F.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x = np.r_[z[0], np.zeros(n - 1)].reshape(n, 1)
    kf.P = np.diag(PRIOR[:n] ** 2)
    kf.F, kf.Q = F, Q
    kf.H = np.eye(1, n)
    kf.R = np.array([[R]])
    pred, filt = np.empty(z.size), np.zeros((z.size, 3))
    for k, zk in enumerate(z):
        if k:
            kf.predict()
        pred[k] = kf.x[0, 0]
        kf.update(None if np.isnan(zk) else zk)
        filt[k, :n] = kf.x[:, 0]
    return pred, filt


def assert_matches(res, ref_pred, ref_filt, atol_pred=1e-12, atol_filt=1e-9):
    np.testing.assert_allclose(res.predicted, ref_pred, rtol=0, atol=atol_pred)
    np.testing.assert_allclose(res.filtered, ref_filt, rtol=1e-9, atol=atol_filt)


@pytest.mark.parametrize("gap", [False, True], ids=["clean", "with-gaps"])
def test_cv_equals_filterpy_kalman_with_continuous_white_noise(gap):
    z = angles()
    if gap:
        z[:, 100:140] = np.nan
        z[1, 300] = np.nan
    q = 3e-5
    F = np.array([[1.0, H], [0.0, 1.0]])
    Q = Q_continuous_white_noise(2, H, q)
    res = trackers.track(z, H, "cv", cv_process_noise=q, process_noise_model="exact")
    refs = [filterpy_kf(zi, F, Q) for zi in z]
    assert_matches(res, np.array([r[0] for r in refs]), np.array([r[1] for r in refs]))


def test_singer_equals_filterpy_kalman_with_van_loan():
    z = angles()
    q, tau = 2e-4, 3.0
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    F, Q = van_loan_discretization(A, np.array([[0.0], [0.0], [math.sqrt(q)]]), H)
    res = trackers.track(z, H, "singer", tau=tau, process_noise=q, process_noise_model="exact")
    refs = [filterpy_kf(zi, F, Q) for zi in z]
    # van Loan's expm of a 6 x 6 block matrix is good to about 1e-13 relative.
    assert_matches(res, np.array([r[0] for r in refs]), np.array([r[1] for r in refs]),
                   atol_pred=1e-11, atol_filt=1e-8)


@pytest.mark.parametrize("method", ["cv", "singer", "cs"])
def test_numpy_engine_equals_filterpy_engine(method):
    z = angles()
    z[0, 50:60] = np.nan
    z[1, 200] = 1e200  # gated
    z[2, 300:] += 0.05  # gated five times, then re-initialised
    a = trackers.track(z, H, method)
    b = trackers.track(z, H, method, engine="filterpy")
    np.testing.assert_allclose(a.predicted, b.predicted, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.filtered, b.filtered, rtol=1e-9, atol=1e-9)


def cs_textbook(z: np.ndarray, T: float, tau: float, a_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Zhou's current statistical model filter, written from the textbook, one run, scalars.

    alpha = 1/tau; Phi and U as Zhou & Kumar (1984) give them, Q Singer's closed form times
    2 alpha sigma_a^2, sigma_a^2 = (4 - pi)/pi (a_max - |a_bar|)^2, a_bar the last filtered
    acceleration.
    """
    al = 1.0 / tau
    e = math.exp(-al * T)
    e2 = math.exp(-2 * al * T)
    Phi = np.array([[1, T, (al * T - 1 + e) / al**2], [0, 1, (1 - e) / al], [0, 0, e]])
    U = np.array([(-T + al * T**2 / 2 + (1 - e) / al) / al, T - (1 - e) / al, 1 - e])
    q11 = (1 - e2 + 2 * al * T + 2 * al**3 * T**3 / 3 - 2 * al**2 * T**2 - 4 * al * T * e) / (
        2 * al**5
    )
    q12 = (e2 + 1 - 2 * e + 2 * al * T * e - 2 * al * T + al**2 * T**2) / (2 * al**4)
    q13 = (1 - e2 - 2 * al * T * e) / (2 * al**3)
    q22 = (4 * e - 3 - e2 + 2 * al * T) / (2 * al**3)
    q23 = (e2 + 1 - 2 * e) / (2 * al**2)
    q33 = (1 - e2) / (2 * al)
    Qs = np.array([[q11, q12, q13], [q12, q22, q23], [q13, q23, q33]])
    x = np.array([z[0], 0.0, 0.0])
    P = np.diag(PRIOR**2)
    pred, filt = np.empty(z.size), np.empty((z.size, 3))
    for k, zk in enumerate(z):
        if k:
            a_bar = x[2]
            sigma2 = (4 - math.pi) / math.pi * (a_max - abs(a_bar)) ** 2
            x = Phi @ x + U * a_bar
            P = Phi @ P @ Phi.T + 2 * al * sigma2 * Qs
        pred[k] = x[0]
        if not np.isnan(zk):
            S = P[0, 0] + R
            K = P[:, 0] / S
            x = x + K * (zk - x[0])
            P = (np.eye(3) - np.outer(K, [1, 0, 0])) @ P
        filt[k] = x
    return pred, filt


def test_cs_equals_textbook_loop():
    z = angles()
    z[2, 200:230] = np.nan
    # |a_bar| passes a_max (the textbook's variance grows again) but not the 2 a_max cap.
    tau, a_max = 4.0, 0.06
    # The textbook has no innovation gate; and near |a_bar| = a_max the model's variance
    # vanishes, so the gate would fire here (the filter over-confident): off, as the reference.
    res = trackers.track(z, H, "cs", tau=tau, a_max=a_max, process_noise_model="exact", **UNGATED)
    refs = [cs_textbook(zi, H, tau, a_max) for zi in z]
    # Singer's closed-form Q cancels like eps / (alpha T)^5 in q11 at alpha T = 0.005: the
    # textbook's own formula is the less accurate side here (about 1e-7 relative in q11).
    assert_matches(res, np.array([r[0] for r in refs]), np.array([r[1] for r in refs]),
                   atol_pred=1e-10, atol_filt=1e-7)


def test_cs_adapts_its_noise_to_the_acceleration():
    # The same filter with a_max far above the path's acceleration opens its noise wide; at
    # a_max just above it, it is quieter: the two must differ, and the one at the edge lags less
    # in the noise-free late acceleration... as the formula says, only the variance changes.
    z = angles(runs=1)
    wide = trackers.track(z, H, "cs", a_max=1.0).predicted
    narrow = trackers.track(z, H, "cs", a_max=0.02).predicted
    assert np.max(np.abs(wide - narrow)) > 1e-6


def imm_reference(z, modes_F, modes_Q, M, mu0):
    """filterpy's IMMEstimator over one series; the predictive mean from its cbar and filters."""
    filters = []
    for F, Q in zip(modes_F, modes_Q, strict=True):
        kf = KalmanFilter(dim_x=3, dim_z=1)
        kf.x = np.array([[z[0]], [0.0], [0.0]])
        kf.P = np.diag(PRIOR**2)
        kf.F, kf.Q, kf.H, kf.R = F, Q, np.eye(1, 3), np.array([[R]])
        filters.append(kf)
    est = IMMEstimator(filters, mu0, M)
    # The first frame's update starts from the mode prior (filterpy would use mu0 @ M).
    est.cbar = np.array(mu0, dtype=float)
    pred, filt, mus = np.empty(z.size), np.empty((z.size, 3)), np.empty((z.size, len(mu0)))
    for k, zk in enumerate(z):
        if k:
            est.predict()
        pred[k] = sum(c * f.x[0, 0] for c, f in zip(est.cbar, est.filters, strict=True))
        if np.isnan(zk):
            # filterpy's update(None) re-weights the modes with stale likelihoods: coast by hand.
            est.mu = est.cbar.copy()
            est._compute_mixing_probabilities()
            est._compute_state_estimate()
        else:
            est.update(zk)
        filt[k] = est.x[:, 0]
        mus[k] = est.mu
    return pred, filt, mus


@pytest.mark.parametrize("gap", [False, True], ids=["clean", "with-gaps"])
def test_imm_equals_filterpy_imm_estimator(gap):
    z = angles()
    if gap:
        z[:, 150:170] = np.nan
    q_cv, q_ca = 2e-5, 1e-3
    M = np.array([[0.97, 0.03], [0.05, 0.95]])
    mu0 = np.array([0.3, 0.7])
    F_cv = np.array([[1.0, H, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    Q_cv = np.zeros((3, 3))
    Q_cv[:2, :2] = Q_continuous_white_noise(2, H, q_cv)
    F_ca = np.array([[1.0, H, H**2 / 2], [0.0, 1.0, H], [0.0, 0.0, 1.0]])
    Q_ca = Q_continuous_white_noise(3, H, q_ca)
    f = trackers.make(
        "imm", H, runs=z.shape[0], modes=[{"method": "cv"}, {"method": "kalman"}],
        mode_transition=M.tolist(), mode_prior=mu0.tolist(), cv_process_noise=q_cv,
        process_noise=q_ca, process_noise_model="exact",
    )
    pred, filt, mus = (np.empty(z.shape), np.empty((*z.shape, 3)), np.empty((*z.shape, 2)))
    for k in range(z.shape[1]):
        if k:
            f.predict()
        f.update(z[:, k])
        pred[:, k], filt[:, k], mus[:, k] = f.prediction, f.mean, f.mode_probabilities
    refs = [imm_reference(zi, (F_cv, F_ca), (Q_cv, Q_ca), M, mu0) for zi in z]
    np.testing.assert_allclose(pred, [r[0] for r in refs], rtol=0, atol=1e-12)
    np.testing.assert_allclose(filt, [r[1] for r in refs], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(mus, [r[2] for r in refs], rtol=0, atol=1e-9)
    # The modes must have mattered, or the test proves little.
    assert np.ptp(mus[..., 0]) > 0.5


def test_imm_of_one_model_twice_is_that_kalman_filter():
    z = angles()
    a = trackers.track(z, H, "imm", modes=[{"method": "kalman"}, {"method": "kalman"}])
    b = trackers.track(z, H, "kalman")
    np.testing.assert_allclose(a.predicted, b.predicted, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.filtered, b.filtered, rtol=1e-8, atol=1e-10)


def test_imm_missing_measurement_leaves_mode_probabilities_at_cbar():
    z = angles(runs=2)
    f = trackers.make("imm", H, runs=2)
    M = np.asarray(trackers.DEFAULTS["mode_transition"])
    for k in range(200):
        if k:
            f.predict()
        f.update(z[:, k])
    mu = f.mode_probabilities
    f.predict()
    f.update(np.full(2, np.nan))
    np.testing.assert_allclose(f.mode_probabilities, mu @ M, rtol=0, atol=1e-15)


def test_ghk_equals_filterpy_ghk_filter():
    z = angles()
    gains = (0.3, 0.05, 0.002)
    res = trackers.track(z, H, "ghk", ghk_gains=list(gains))
    for zi, pred, filt in zip(z, res.predicted, res.filtered, strict=True):
        ref = GHKFilter(x=zi[0], dx=0.0, ddx=0.0, dt=H, g=gains[0], h=gains[1], k=gains[2])
        ref_pred, ref_filt = [zi[0]], [[zi[0], 0.0, 0.0]]
        for zk in zi[1:]:
            ref.update(zk)
            ref_pred.append(ref.x_prediction)
            ref_filt.append([ref.x, ref.dx, ref.ddx])
        np.testing.assert_allclose(pred, ref_pred, rtol=0, atol=1e-12)
        np.testing.assert_allclose(filt, ref_filt, rtol=1e-9, atol=1e-9)


def test_ghk_default_gains_are_filterpy_critical_damping():
    theta = trackers.DEFAULTS["ghk_theta"]
    np.testing.assert_allclose(
        ghk.gains(trackers.DEFAULTS), critical_damping_parameters(theta, order=3), rtol=1e-14
    )


@pytest.mark.parametrize("method", BASELINES)
def test_stepping_equals_track_and_batched_equals_single(method):
    z = angles()
    z[0, :7] = np.nan  # a late hand-over
    z[1, 40:90] = np.nan  # a gap
    res = trackers.track(z, H, method)
    f = trackers.make(method, H, runs=z.shape[0])
    for k in range(z.shape[1]):
        if k:
            p = f.predict()
            live = np.isfinite(p)
            np.testing.assert_array_equal(p[live], res.predicted[live, k])
        f.update(z[:, k])
        np.testing.assert_array_equal(f.prediction, res.predicted[:, k])
        np.testing.assert_array_equal(f.mean, res.filtered[:, k])
    for i in range(z.shape[0]):
        one = trackers.track(z[i], H, method)
        np.testing.assert_array_equal(one.predicted, res.predicted[i])
        np.testing.assert_array_equal(one.filtered, res.filtered[i])


@pytest.mark.parametrize("method", BASELINES)
def test_late_hand_over_is_the_run_started_there(method):
    z = angles(runs=1)
    late = z.copy()
    late[:, :25] = np.nan
    a = trackers.track(late, H, method)
    b = trackers.track(z[:, 25:], H, method)
    assert np.isnan(a.predicted[:, :25]).all() and np.isnan(a.filtered[:, :25]).all()
    assert a.predicted[0, 25] == z[0, 25]  # the hand-over frame predicts its own measurement
    np.testing.assert_allclose(a.predicted[:, 25:], b.predicted, rtol=0, atol=1e-15)


@pytest.mark.parametrize("method", ["cv", "singer", "cs", "ghk"])
def test_missing_measurement_coasts_on_the_model(method):
    z = angles(runs=2)
    f = trackers.make(method, H, runs=2)
    for k in range(150):
        if k:
            f.predict()
        f.update(z[:, k])
    ahead = f.extrapolate(2 * H)
    f.predict()
    f.update(np.full(2, np.nan))
    np.testing.assert_allclose(f.predict(), ahead[:, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(f.mean, ahead, rtol=1e-9, atol=1e-12)


def test_hand_over_restricts_the_shared_prior_to_the_model_states():
    z = angles(runs=1, T=1)
    f = trackers.make("cv", H, runs=1)
    f.update(z[:, 0])
    P0 = np.diag(PRIOR[:2] ** 2)
    K = P0[:, 0] / (P0[0, 0] + R)
    np.testing.assert_allclose(f.P[0], P0 - np.outer(K, P0[:, 0]), rtol=1e-14)
    # The acceleration a constant-velocity model assumes, 0, completes the common state.
    np.testing.assert_array_equal(f.mean[0, 2], 0.0)


def test_singer_with_a_long_time_constant_is_the_constant_acceleration_kalman():
    z = angles()
    a = trackers.track(z, H, "singer", tau=1e9)
    b = trackers.track(z, H, "kalman")
    np.testing.assert_allclose(a.predicted, b.predicted, rtol=0, atol=1e-9)


def test_options_in_other_units_are_refused():
    z = angles(runs=1, T=20)
    with pytest.raises(TypeError, match="process_noise"):
        trackers.track(z, H, "cv", process_noise=1e-4)
    with pytest.raises(ValueError, match="meas_std"):
        trackers.track(z, H, "imm", modes=[{"method": "cv", "meas_std": 1.0}, {"method": "kalman"}])
    with pytest.raises(ValueError, match="innovation_gate"):
        trackers.track(z, H, "imm", modes=[{"method": "cv", "innovation_gate": 3.0},
                                           {"method": "kalman"}])
    with pytest.raises(TypeError, match="a_max"):
        trackers.track(z, H, "imm", modes=[{"method": "cv", "a_max": 1.0}, {"method": "kalman"}])


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"mode_transition": [[0.9, 0.2], [0.1, 0.9]]}, "sum to 1"),
        ({"mode_transition": [[1.0]]}, "mode_transition"),
        ({"mode_transition": [[0.5, 0.5, 0.0]] * 3}, "2 x 2"),
        ({"mode_prior": [0.2, 0.2]}, "mode_prior"),
        ({"modes": [{"method": "rls_pf"}, {"method": "cv"}]}, "modes"),
    ],
)
def test_bad_imm_settings_fail_in_one_line(params, match):
    with pytest.raises(ValueError, match=match) as err:
        trackers.make("imm", H, runs=1, **params)
    assert "\n" not in str(err.value)


def test_imm_family_is_the_kalman_family():
    assert set(imm.FAMILY) == {"cv", "kalman", "singer", "cs"}


# ---- the tuning rule, generalised to each baseline's free parameters ----


def tiny_data(cfg):
    from aptrack import measure, scenario

    scn = scenario.build(cfg["scenario"], config.frame_period(cfg))
    return measure.measurements(scn, cfg, held_out=True)


@pytest.fixture
def tiny(default_config):
    from conftest import tiny_config

    return tiny_config(default_config)


def test_tuning_scores_every_grid_point_and_chooses_the_smallest_rmse(tiny):
    from aptrack import experiment

    data = tiny_data(tiny)
    grid = {"tau": [1.0, 30.0], "a_max": [0.005, 0.05, 0.5]}
    rows = experiment.tune_grid(data, tiny, "cs_tuned", grid)
    points = {r["point"]: r for r in rows}
    assert len(points) == 6 and len(rows) == 12
    # Each score is the held-out RMSE of that setting, recomputed here independently.
    method, params = experiment.variant_spec(tiny, "cs_tuned")
    for p in (0, 5):
        setting = {r["option"]: r["value"] for r in rows if r["point"] == p}
        assert experiment.held_out_rmse(data, tiny, method, {**params, **setting}) == pytest.approx(
            points[p]["rmse_mrad"], rel=1e-12
        )
    best = min(points.values(), key=lambda r: r["rmse_mrad"])
    assert {r["point"] for r in rows if r["chosen"] == 1} == {best["point"]}


def test_tuned_values_reach_the_variant(tiny, tmp_path):
    from aptrack import experiment, store

    data = tiny_data(tiny)
    rows = experiment.tune(tiny, data)
    assert {r["variant"] for r in rows} == set(tiny["tuning"]["grids"])
    path = tmp_path / "tuning.csv"
    store.save_csv(path, rows)
    chosen = experiment.tuned_values(str(path), "cs_tuned")
    assert set(chosen) == {"tau", "a_max"}
    _, res = experiment.run_variant(tiny, "cs_tuned", data["z"], str(path))
    method, params = experiment.variant_spec(tiny, "cs_tuned")
    direct = trackers.track(
        data["z"], config.frame_period(tiny), method, seed=experiment.tracker_seed(tiny),
        **{**params, **chosen},
    )
    np.testing.assert_array_equal(res.predicted, direct.predicted)


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda c: c["tuning"]["grids"].pop("cs_tuned"), "variants.cs_tuned"),
        (lambda c: c["tuning"]["grids"]["cs_tuned"].pop("tau"), "tuning.grids.cs_tuned.tau"),
        (lambda c: c["tuning"]["grids"]["cv_tuned"].update(tau=[1.0]), "tuning.grids.cv_tuned.tau"),
        (lambda c: c["tuning"]["grids"].update(nope={"tau": [1.0]}), "tuning.grids.nope"),
        (lambda c: c["trackers"].update(tau="tuned"), "trackers.tau"),
    ],
)
def test_a_tuning_section_out_of_step_with_the_variants_is_refused(default_config, mutate, key):
    import copy

    from aptrack import config

    cfg = copy.deepcopy(default_config)
    mutate(cfg)
    with pytest.raises(config.ConfigError, match=f"^config error: {key.replace('.', '[.]')}"):
        config.validate(cfg)


def test_every_tuned_variant_has_a_grid_of_its_tuned_options(default_config):
    grids = default_config["tuning"]["grids"]
    for name, spec in default_config["variants"].items():
        tuned = {k for k, v in spec.items() if v == "tuned"}
        assert tuned == set(grids.get(name, {})), name
        for key in tuned:
            assert trackers.options()[key].tunable, key


def test_paper_row_search_ranks_the_row_that_matches_the_paper_first():
    """A tracker whose means are the paper's Kalman row is at distance 0 and ranked first; one
    with every indicator a factor of 2 off is at ln 2; the PF and the oracle are left out."""
    cfg = {"frames": {"period_s": 0.02}, "metrics": {"tab1_axis": "radial"}}
    paper = baselines.paper_row("kalman")

    def rows(tracker, scale, axis="radial"):
        return [{"tracker": tracker, "axis": axis, "indicator": k, "mean": str(v * scale)}
                for k, v in paper.items()]

    summary = [*rows("twice", 2.0), *rows("paper_like", 1.0), *rows("rls_pf", 1.0),
               *rows("oracle", 1.0), *rows("other_axis", 1.0, axis="azimuth")]
    ranked = baselines.closed_paper_row_table(summary, cfg)
    assert [r["variant"] for r in ranked] == ["paper_like", "twice"]
    assert ranked[0]["distance"] == "0.00"
    assert float(ranked[1]["distance"]) == pytest.approx(np.log(2), abs=0.01)


# ---- the innovation gate and re-initiation, every tracker's (base.InnovationGate) ----


@pytest.mark.parametrize("outlier", [0.05, 1e200], ids=["250-sigma", "1e200"])
@pytest.mark.parametrize("method", BASELINES)
def test_a_gross_outlier_is_gated_like_a_missing_sample(method, outlier):
    """A gross outlier does not enter the state: the run coasts through it exactly as through a
    missing sample (and without the gate, it does enter)."""
    z = angles()
    bad, gap = z.copy(), z.copy()
    bad[:, 300] += outlier
    gap[:, 300] = np.nan
    res = trackers.track(bad, H, method)
    np.testing.assert_array_equal(res.predicted, trackers.track(gap, H, method).predicted)
    assert np.all(np.isfinite(res.filtered)) and res.info["reinits"].sum() == 0
    ungated = trackers.track(bad, H, method, **UNGATED).predicted
    if method != "imm" or outlier < 1e100:  # the imm's likelihood underflows: a missing sample
        assert not np.allclose(ungated[:, 301:], res.predicted[:, 301:], rtol=0, atol=1e-3)


@pytest.mark.parametrize("method", BASELINES)
def test_five_gated_frames_in_a_row_reinitialise_on_the_measurements(method):
    """A target that jumps by 250 sigma and stays: five gated frames coast, the fifth
    re-initialises by two-point initiation on the measurements (angle z, rate from the last
    two), and the filter tracks the new level; with reacquire_after null it stays lost."""
    z = angles()
    k0, every = 300, trackers.DEFAULTS["reacquire_after"]
    z[:, k0:] += 0.05
    res = trackers.track(z, H, method)
    coast = z.copy()
    coast[:, k0:] = np.nan
    ref = trackers.track(coast, H, method)
    k = k0 + every - 1  # the frame of the re-initiation
    np.testing.assert_array_equal(res.predicted[:, : k + 1], ref.predicted[:, : k + 1])
    np.testing.assert_array_equal(res.info["reinits"], 1)
    expected = np.stack([z[:, k], (z[:, k] - z[:, k - 1]) / H, np.zeros(3)], axis=-1)
    np.testing.assert_allclose(res.filtered[:, k], expected, rtol=1e-12, atol=1e-12)
    t = np.arange(z.shape[1]) * H
    truth = 0.3 + 0.05 * np.sin(0.6 * t) + 0.02 * np.sin(1.7 * t + 1.0)
    truth = truth + 0.01 * np.clip(t - 0.7 * t[-1], 0, None) ** 2 + 0.05 * (t >= k0 * H)
    err = np.abs(res.predicted[:, k + 50 :] - truth[k + 50 :])
    assert err.max() < 3e-3  # back within the 3 mrad field of view a second after the jump
    # Without re-initiation the filter goes on coasting where it was gated (until, for a filter
    # whose predictive variance grows fast enough while coasting, the gate takes the new level).
    lost = trackers.track(z, H, method, reacquire_after=None)
    assert np.all(np.abs(lost.predicted[:, k + 10] - truth[k + 10]) > 1e-2)


# ---- the baselines' parameter sweep (the baselines section, open loop) ----


def tab1_data(cfg):
    from aptrack import measure, scenario

    return measure.measurements(scenario.build(cfg["scenario"], config.frame_period(cfg)), cfg)


def tab1_per_run(cfg, data, variants):
    """Tab. 1's per-run indicators of ``variants``, as the metrics stage computes them."""
    from aptrack import experiment

    predictions = {v: experiment.run_variant(cfg, v, data["z"])[1].predicted for v in variants}
    return experiment.evaluate(data["truth"], data["t"], predictions, cfg)[0]


def test_sweep_takes_the_configured_point_from_tab1_and_it_is_the_rerun_one(tiny):
    """A point at the variant's configured setting read from Tab. 1's per-run indicators equals
    the point rerun; every other point is tracked, one row per point and indicator, and its mean
    RMSE is the one recomputed here from a direct track."""
    from aptrack import evaluate, experiment

    cfg = {**tiny, "monte_carlo": {**tiny["monte_carlo"], "runs": 3}}
    data = tab1_data(cfg)
    sweeps = {"cv_q": {"variant": "cv", "grid": {"cv_process_noise": [1e-8, 1e-5]}},
              "ghk_theta": {"variant": "ghk", "grid": {"ghk_theta": [0.8, 0.91]}}}
    known = tab1_per_run(cfg, data, ["cv", "ghk"])
    known["rls_pf"] = known["ghk"]  # the reference's rows are copied, whoever they are
    read = baselines.sweep(cfg, data, sweeps=sweeps, runs=2, known=known)
    rerun = baselines.sweep(cfg, data, sweeps=sweeps, runs=2)
    assert len(rerun) == 4 * len(evaluate.INDICATORS)
    assert [r["from_tab1"] for r in read if r["indicator"] == "rmse"][:4] == [0, 1, 0, 1]
    assert [r["at_configured"] for r in rerun if r["indicator"] == "rmse"] == [0, 1, 0, 1]
    strip = ("from_tab1",)
    swept = [r for r in read if r["sweep"] != baselines.REFERENCE]
    assert [{k: v for k, v in r.items() if k not in strip} for r in swept] == [
        {k: v for k, v in r.items() if k not in strip} for r in rerun
    ]
    # The PF on the same (first two) runs, for reference.
    ref = {r["indicator"]: r for r in read if r["sweep"] == baselines.REFERENCE}
    assert ref["rmse"]["mean"] == pytest.approx(1e3 * known["ghk"]["radial"]["rmse"][:2].mean())
    # The first point, recomputed.
    method, params = experiment.variant_spec(cfg, "cv")
    res = trackers.track(data["z"][:2], config.frame_period(cfg), method,
                         **{**params, "cv_process_noise": 1e-8})
    per_run, _ = experiment.evaluate(data["truth"], data["t"], {"cv": res.predicted}, cfg)
    first = next(r for r in rerun if r["indicator"] == "rmse")
    assert first["point"] == 0 and first["runs"] == 2
    assert first["mean"] == pytest.approx(1e3 * per_run["cv"]["radial"]["rmse"].mean(), rel=1e-12)
    # The paper-row search ranks the rerun points, not the ones Tab. 1 ranks on all its runs.
    table = baselines.paper_row_table(known, cfg, read)
    settings = {r["setting"] for r in table}
    assert "cv_process_noise=1e-08" in settings and "cv_process_noise=1e-05" not in settings


@pytest.mark.parametrize(
    ("sweep", "key"),
    [
        ({"variant": "nope", "grid": {"tau": [1.0]}}, "baselines.sweeps.s.variant"),
        ({"variant": "cv", "grid": {"process_noise": [1e-4]}},
         "baselines.sweeps.s.grid.process_noise"),
        ({"variant": "cv", "grid": {"cv_process_noise": [-1.0]}},
         "baselines.sweeps.s.grid.cv_process_noise"),
        ({"variant": "cs_tuned", "grid": {"tau": [1.0]}}, "baselines.sweeps.s.grid"),
    ],
)
def test_a_bad_baseline_sweep_is_refused_in_one_line(default_config, sweep, key):
    import copy

    from aptrack import config

    # The section's own check, which config.validate calls.
    cfg = copy.deepcopy(default_config)
    cfg["baselines"]["sweeps"] = {"s": sweep}
    with pytest.raises(config.ConfigError, match=f"^config error: {key.replace('.', '[.]')}: "):
        baselines.check(cfg)


def test_the_config_checks_the_baselines_section(default_config):
    import copy

    from aptrack import config

    cfg = copy.deepcopy(default_config)
    cfg["baselines"]["sweeps"]["cv_q"]["variant"] = "nope"
    with pytest.raises(config.ConfigError, match=r"^config error: baselines\.sweeps\.cv_q\.var"):
        config.validate(cfg)


def test_sweep_figure_draws_a_row_per_sweep_and_the_pf_band():
    from aptrack import plots_baselines

    def row(sweep, setting, ind, mean, conf="0"):
        opt, _, value = setting.partition("=")
        return {"sweep": sweep, "variant": sweep, "setting": setting, opt: value,
                "at_configured": conf, "indicator": ind, "unit": "mrad", "mean": mean,
                "ci_low": mean * 0.9, "ci_high": mean * 1.1}

    rows = [row(s, f"q={q}", ind, q * 10) for s in ("a", "b") for q in (1e-6, 1e-4)
            for ind in ("rmse", "error_margin", "lose_tracking")]
    rows += [row("reference", "as configured", "rmse", 0.5, "1")]
    fig = plots_baselines.sweep_figure(rows)
    axes = fig.axes
    assert len(axes) == 6
    assert axes[0].get_xscale() == "log"
    assert len(axes[0].patches) == 1 and len(axes[1].patches) == 0  # the PF's band: RMSE only


# ---- the response time's open choices (aptrack.metric_choices) ----


def test_metric_choices_rescore_the_settling_band_and_time_each_join(default_config):
    """An error of 2.5 mrad for 2 s, then 1 mrad, with 2 mrad for 1 s after the join at 6 s:
    in a 3 mrad FOV held 1 s, the response is 0 at a band of 1 and 2 s at a band of 1/2
    (1.5 mrad), and the join's response is 1 s at 1/2 and 0 at 1."""
    from aptrack import metric_choices

    cfg = {**default_config, "metrics": {**default_config["metrics"], "settle_band": 0.5,
                                         "settle_bands": [1.0], "tab1_axis": "azimuth"}}
    t = np.arange(120) * 0.1
    err = np.where(t < 2.0, 2.5e-3, 1e-3) + np.where((t >= 6.0) & (t < 7.0), 1e-3, 0.0)
    truth = np.zeros((2, t.size))
    pointing = np.zeros((3, 2, t.size))
    pointing[:, 0] = -err
    rows = metric_choices.rows(truth, t, {"x": pointing}, cfg, [0.0, 6.0])
    got = {(r["kind"], r["setting"], r["indicator"]): r["mean"] for r in rows}
    assert got[("settle_band", "0.5", "response_time")] == pytest.approx(2.0)
    assert got[("settle_band", "1", "response_time")] == pytest.approx(0.0)
    assert got[("segment_response", "join 1 (6 s)", "segment_response_time")] == pytest.approx(1.0)
    assert {r["configured"] for r in rows if r["setting"] == "0.5"} == {1}
    # The band moves the window the margin is taken over: all of the run at 1, from 2 s at 1/2.
    assert got[("settle_band", "1", "error_margin")] == pytest.approx(2.5)
    assert got[("settle_band", "0.5", "error_margin")] == pytest.approx(2.0)
