"""The trackers against independent answers: filterpy, the exact Kalman filter, known (a, b)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from aptrack import trackers
from aptrack.experiment import variant_spec as tracker_params

H = 0.02
SIGMA = 2e-4


def smooth_series(T: int, runs: int, seed: int, h: float = H) -> tuple[np.ndarray, np.ndarray]:
    """A smooth angle (a slow sinusoid) and its noisy measurements."""
    t = np.arange(T) * h
    truth = 0.3 + 0.02 * np.sin(0.5 * t) + 0.005 * t
    rng = np.random.default_rng(seed)
    return truth, truth + SIGMA * rng.standard_normal((runs, T))


def simulate_eq2(a: float, b: float, x0, h: float, T: int) -> np.ndarray:
    """Eq. (2) without noise, stepped with scipy's expm: independent of aptrack.model."""
    aug = np.zeros((4, 4))
    aug[0, 1] = aug[1, 2] = 1.0
    aug[2, 2] = a
    aug[2, 3] = b
    step = expm(aug * h)
    x = np.empty((T, 4))
    x[0] = [*x0, 1.0]
    for k in range(1, T):
        x[k] = step @ x[k - 1]
    return x[:, :3]


def test_defaults_match_config(default_config):
    assert set(trackers.DEFAULTS) == set(default_config["trackers"])
    for key, value in default_config["trackers"].items():
        default = trackers.DEFAULTS[key]
        if value is None:
            assert default is None, key
        elif isinstance(value, list):
            assert list(default) == value, key
        else:
            assert default == value, key
    # The trackers assume the sensor noise the measurements are made with.
    assert trackers.DEFAULTS["meas_std"] == default_config["measurement"]["meas_std_mrad"] * 1e-3


def test_variants_resolve(default_config):
    method, params = tracker_params(default_config, "rls_pf_fixed")
    assert method == "rls_pf" and params["fixed_params"] == [0.0, 0.0]
    assert params["n_particles"] == default_config["trackers"]["n_particles"]


def test_default_call_runs():
    _, z = smooth_series(50, 1, 0)
    for method in trackers.ESTIMATORS:
        res = trackers.track(z[0], H, method, seed=0)
        assert res.predicted.shape == (50,) and res.filtered.shape == (50, 3)
        assert np.all(np.isfinite(res.predicted))


@pytest.mark.parametrize("method", ["kalman", "rls_kf"])
@pytest.mark.parametrize("model", ["held", "exact"])
def test_batched_kalman_equals_filterpy(method, model):
    _, z = smooth_series(400, 3, 1)
    z[1, 100:130] = np.nan  # a gap: both coast through it
    kw = {"process_noise_model": model, "identify_from": "filtered"}
    kw = trackers.entry(method).select(kw)
    ours = trackers.track(z, H, method, **kw)
    ref = trackers.track(z, H, method, engine="filterpy", **kw)
    np.testing.assert_allclose(ours.predicted, ref.predicted, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours.filtered, ref.filtered, rtol=1e-9, atol=1e-12)
    if method == "rls_kf":
        # The identified (a, b) amplify rounding differences of the feed by 1 / (8 h^3).
        np.testing.assert_allclose(ours.params, ref.params, rtol=1e-6, atol=1e-9)


def test_kalman_is_a_real_filter():
    # The filtered angle is closer to the truth than the raw measurements are.
    truth, z = smooth_series(2000, 4, 2)
    res = trackers.track(z, H, "kalman")
    rmse_filter = np.sqrt(np.mean((res.filtered[:, 200:, 0] - truth[200:]) ** 2))
    rmse_meas = np.sqrt(np.mean((z[:, 200:] - truth[200:]) ** 2))
    assert rmse_filter < 0.6 * rmse_meas


PF300 = {"n_particles": 300}
PF200 = {"n_particles": 200}


def _pf_kf_distance(z, n, **kw):
    kf = trackers.track(z, H, "kalman", **trackers.entry("kalman").select(kw))
    pf = trackers.track(z, H, "rls_pf", seed=7, n_particles=n, **kw)
    return np.sqrt(np.mean((pf.filtered[..., 0] - kf.filtered[..., 0]) ** 2))


def test_pf_converges_to_the_kalman_filter():
    """With fixed (a, b) = (0, 0) rls_pf is a particle filter on the linear-Gaussian model that
    kalman solves exactly: the distance between their posterior means shrinks as N grows.

    The default (regularised) PF: its kernel jitter adds a bias that shrinks like h_opt^2, i.e.
    N^(-2/7) (a factor 0.52 per decade) on top of the N^(-1/2) Monte Carlo error; ask for 0.7.
    """
    _, z = smooth_series(300, 2, 3)
    kw = {"fixed_params": (0.0, 0.0)}
    diffs = [_pf_kf_distance(z, n, **kw) for n in (500, 5000, 50000)]
    assert diffs[1] < 0.7 * diffs[0] and diffs[2] < 0.7 * diffs[1], diffs
    assert diffs[2] < 0.05 * SIGMA, diffs


def test_plain_bootstrap_pf_converges_at_the_monte_carlo_rate():
    # Without regularisation the error is Monte Carlo only, N^(-1/2): 3.2 per decade; ask for 2.
    # (From 5000 particles: at 500 the plain filter can collapse, see trackers._regularise.)
    _, z = smooth_series(150, 2, 3)
    kw = {"fixed_params": (0.0, 0.0), "process_noise": 1e-2, "regularisation": 0.0}
    diffs = [_pf_kf_distance(z, n, **kw) for n in (5000, 50000)]
    assert diffs[1] < diffs[0] / 2 and diffs[1] < 0.05 * SIGMA, diffs


def test_batched_pf_equals_single_runs_given_the_children():
    _, z = smooth_series(120, 3, 4)
    batched = trackers.track(z, H, "rls_pf", seed=11, n_particles=200)
    children = np.random.SeedSequence(11).spawn(3)
    for i, child in enumerate(children):
        single = trackers.track(z[i], H, "rls_pf", seed=child, n_particles=200)
        np.testing.assert_array_equal(single.predicted, batched.predicted[i])
        np.testing.assert_array_equal(single.filtered, batched.filtered[i])


def test_pf_seeding():
    _, z = smooth_series(100, 1, 5)
    a = trackers.track(z, H, "rls_pf", seed=1, n_particles=100)
    b = trackers.track(z, H, "rls_pf", seed=1, n_particles=100)
    c = trackers.track(z, H, "rls_pf", seed=2, n_particles=100)
    np.testing.assert_array_equal(a.filtered, b.filtered)
    assert not np.array_equal(a.filtered, c.filtered)
    # The global RNG must be untouched: reading its state is the point here.
    state = np.random.get_state()[1].copy()  # noqa: NPY002
    trackers.track(z, H, "rls_pf", seed=1, n_particles=100)
    np.testing.assert_array_equal(np.random.get_state()[1], state)  # noqa: NPY002


@pytest.mark.parametrize(
    ("method", "feed"),
    [("rls_pf", "measurements"), ("rls_kf", "measurements"), ("rls_kf", "filtered")],
)
def test_positive_control_identifies_a_and_b(method, feed):
    """On a series of eq. (2) itself with a transient in the acceleration, sampled slowly
    (h = 50 ms) and measured almost without noise (1 nrad: the regime where the raw-sample
    regression is not biased towards 5/(16 h), identify.py's Notes), the identification inside
    the tracker recovers (a, b) up to the stencil's own factor kappa(a h) on clean data.

    The PF's filtered feed is left out: a bootstrap PF cannot follow a 1 nrad likelihood (its
    estimates, and so that feed, are poor), which is a finding, not the identification's fault.
    """
    a, b, h = -0.5, 0.2, 0.05
    x = simulate_eq2(a, b, (0.0, 0.0, 2.0), h, 240)
    rng = np.random.default_rng(0)
    sigma = 1e-9
    z = x[:, 0] + sigma * rng.standard_normal(x.shape[0])
    pf = {"n_particles": 500} if method == "rls_pf" else {}
    res = trackers.track(
        z,
        h,
        method,
        seed=0,
        meas_std=sigma,
        **pf,
        forgetting=0.99,
        identify_from=feed,
        rls_prior_std=(10.0, 10.0),
        process_noise=1e-12,
        prior_std=(sigma, 0.1, 1.0),
        # Before (a, b) are learnt, a filter with q = 1e-12 is far off and far too sure of
        # itself: its validation gates would starve the identification it waits for.
        identify_gate=None,
        innovation_gate=None,
        reacquire_after=None,
    )
    z_ = a * h
    kappa = 1 + z_ / 8 + 7 * z_**2 / 24  # the stencil's factor on clean data (identify.py)
    a_hat, b_hat = res.params[-1]
    assert a_hat == pytest.approx(kappa * a, rel=0.005)
    assert b_hat == pytest.approx(kappa * b, rel=0.005)


def test_raw_feed_is_biased_as_notes_predict():
    # Pure white noise through the identification: a heads for 5 / (16 h).
    rng = np.random.default_rng(1)
    z = SIGMA * rng.standard_normal((4, 3000))
    res = trackers.track(
        z,
        H,
        "rls_kf",
        a_bounds=(-100.0, 49.0),
        rls_prior_std=(1e3, 1e3),
        forgetting=0.999,
        # The regression alone is under test: with a -> 15.6 1/s the filter's predictions run
        # away from the data, and the gate would stop feeding it.
        identify_gate=None,
    )
    assert np.median(res.params[:, 1000:, 0]) == pytest.approx(5 / (16 * H), rel=0.1)


# Coasting 2 s within 3 mrad needs the acceleration carried: cv has none, the imm weights its
# cv mode by half when coasting, ghk's fixed gains estimate it less well; tests/test_baselines.py
# checks that each coasts on its own model.
@pytest.mark.parametrize(
    "method", [m for m in trackers.ESTIMATORS if m not in ("cv", "imm", "ghk")]
)
def test_missing_samples_are_coasted_through(method):
    truth, z = smooth_series(600, 2, 6)
    z[:, 200:300] = np.nan
    z[0, ::7] = np.nan
    res = trackers.track(z, H, method, seed=0, **trackers.entry(method).select(PF300))
    # Run 0's first sample is missing: its hand-over is at the second.
    assert np.isnan(res.predicted[0, 0]) and np.isnan(res.filtered[0, 0]).all()
    assert np.all(np.isfinite(res.predicted[:, 1:])) and np.all(np.isfinite(res.filtered[:, 1:]))
    # Coasting on a smooth path keeps the prediction near the truth through the gap...
    assert np.max(np.abs(res.predicted[1, 200:300] - truth[200:300])) < 3e-3
    # ...and the tracker is back on the measurements after it.
    assert np.sqrt(np.mean((res.predicted[:, 400:] - truth[400:]) ** 2)) < 2 * SIGMA


@pytest.mark.parametrize("method", trackers.ESTIMATORS)
@pytest.mark.parametrize("outlier", [1.0, 1e200])
def test_likelihood_underflow_gives_finite_output(method, outlier):
    # A measurement far outside the cloud: every particle's likelihood underflows.
    _, z = smooth_series(300, 1, 7)
    z[0, 150] = outlier
    res = trackers.track(z, H, method, seed=0, **trackers.entry(method).select(PF200))
    assert np.all(np.isfinite(res.predicted)) and np.all(np.isfinite(res.filtered))


def test_bad_arguments():
    z = np.zeros(20)
    with pytest.raises(ValueError, match="unknown tracker"):
        trackers.track(z, H, "no_such_tracker")
    with pytest.raises(TypeError, match="'particles' is not an option of tracker 'kalman'"):
        trackers.track(z, H, "kalman", particles=5)
    with pytest.raises(ValueError, match="infinite"):
        trackers.track(np.array([0.0, np.inf, 0.0]), H, "kalman")
