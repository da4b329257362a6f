"""Tab. 1 indicators and Monte Carlo summaries on hand-made series with known answers."""

import warnings

import numpy as np
import pytest
import scipy.stats

from aptrack.metrics import angular_separation, indicators, mean_ci, radial_error, ratio_ci

FOV = 3e-3
DT = 0.01
MRAD = 1e-3
KEYS = ("error_margin", "rmse", "response_time", "lose_tracking", "acquired")


def times(n, t0=0.0, dt=DT):
    return t0 + dt * np.arange(n)


def step_series(n=1000, t_switch=2.0, before=5 * MRAD, after=1 * MRAD, dt=DT):
    """``before`` for t < t_switch (t_switch / dt samples), ``after`` from then on."""
    e = np.full(n, after)
    e[: round(t_switch / dt)] = before
    return e


# --- indicators: exact answers ------------------------------------------------------------------


def test_zero_error_is_perfect():
    r = indicators(np.zeros(500), times(500), FOV)
    assert r["error_margin"] == 0 and r["rmse"] == 0
    assert r["response_time"] == 0 and r["lose_tracking"] == 0
    assert r["acquired"]


def test_step_acquires_at_first_in_band_sample():
    # 200 samples at 5 mrad (t = 0.00 ... 1.99 s), then 800 at 1 mrad from t = 2.00 s: the settled
    # lock starts at sample 200, so response = 200 dt = 2.0 s exactly; lost lock for 200 samples.
    e, t = step_series(), times(1000)
    r = indicators(e, t, FOV)
    assert r["response_time"] == pytest.approx(2.0, abs=1e-12)
    assert r["lose_tracking"] == pytest.approx(2.0, abs=1e-12)
    assert r["error_margin"] == pytest.approx(1 * MRAD, rel=1e-12)
    assert r["rmse"] == pytest.approx(1 * MRAD, rel=1e-12)
    whole = np.sqrt((200 * (5 * MRAD) ** 2 + 800 * (1 * MRAD) ** 2) / 1000)
    assert indicators(e, t, FOV, rmse_from="start")["rmse"] == pytest.approx(whole, rel=1e-12)
    # rmse_from does not change the other indicators
    assert indicators(e, t, FOV, rmse_from="start")["error_margin"] == r["error_margin"]


def test_error_exactly_at_fov_is_in_lock():
    e = np.full(300, FOV)
    r = indicators(e, times(300), FOV)
    assert r["lose_tracking"] == 0 and r["response_time"] == 0


def test_excursion_after_lock():
    # Locked from the start at 1 mrad; 0.5 s (50 samples) at 4 mrad from t = 10 s.
    e = np.full(2000, 1 * MRAD)
    e[1000:1050] = 4 * MRAD
    r = indicators(e, times(2000), FOV)
    assert r["lose_tracking"] == pytest.approx(0.5, abs=1e-12)
    assert r["error_margin"] == pytest.approx(4 * MRAD)
    assert r["response_time"] == 0
    assert r["acquired"]


def test_dip_shorter_than_hold_is_not_acquisition():
    # Out of lock for 5 s except a 0.3 s dip into the FOV at t = 1.0 s, locked from t = 5 s.
    e = step_series(n=1000, t_switch=5.0)
    e[100:130] = 1 * MRAD
    r = indicators(e, times(1000), FOV, hold=1.0)
    assert r["response_time"] == pytest.approx(5.0, abs=1e-12)
    assert r["lose_tracking"] == pytest.approx(4.7, abs=1e-12)
    # the margin is over the window after the real acquisition: the 5 mrad stretch is excluded
    assert r["error_margin"] == pytest.approx(1 * MRAD)
    # a hold shorter than the dip makes the dip the acquisition
    assert indicators(e, times(1000), FOV, hold=0.2)["response_time"] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("hold", "dip_samples", "acquired_at_dip"),
    [
        (1.0, 100, True),  # hold = 100 samples: a dip of exactly 100 samples settles ...
        (1.0, 99, False),  # ... one of 99 does not
        (0.995, 99, False),  # 0.99 s is less than the hold: round up to 100 samples
        (0.995, 100, True),
        (0.07, 7, True),  # 0.07 / 0.01 = 7.000000000000001 in floating point: still 7 samples
    ],
)
def test_hold_counts_whole_samples(hold, dip_samples, acquired_at_dip):
    e = step_series(n=1000, t_switch=5.0)
    e[100 : 100 + dip_samples] = 1 * MRAD
    r = indicators(e, times(1000), FOV, hold=hold)
    assert r["response_time"] == pytest.approx(1.0 if acquired_at_dip else 5.0, abs=1e-12)


def test_hold_zero_takes_first_in_band_sample():
    e = step_series(n=100, t_switch=0.5)
    e[10] = 0.0
    assert indicators(e, times(100), FOV, hold=0.0)["response_time"] == pytest.approx(0.10)


def test_never_locked():
    n = 600
    e = 5 * MRAD + np.linspace(0, 1, n) * MRAD  # always out of the FOV, maximum at the end
    e[200:230] = 1 * MRAD  # a dip shorter than hold
    r = indicators(e, times(n), FOV)
    assert not r["acquired"]
    assert r["response_time"] == pytest.approx(n * DT)  # the duration, not t[-1] - t[0]
    assert r["lose_tracking"] == pytest.approx((n - 30) * DT)
    assert r["error_margin"] == pytest.approx(6 * MRAD)
    assert r["rmse"] == pytest.approx(np.sqrt(np.mean(e**2)))  # whole run


def test_lock_cut_short_by_end_of_run_is_not_acquisition():
    e = step_series(n=500, t_switch=4.5)  # in the FOV for the last 0.5 s only
    r = indicators(e, times(500), FOV, hold=1.0)
    assert not r["acquired"] and r["error_margin"] == pytest.approx(5 * MRAD)


@pytest.mark.parametrize("amplitude", [2 * MRAD, 5 * MRAD])
def test_sinusoid_rmse(amplitude):
    # 5 whole periods of 2 s, 200 samples each: the sampled mean of sin^2 is exactly 1/2.
    t = times(1000)
    e = amplitude * np.sin(2 * np.pi * 0.5 * t)
    assert indicators(e, t, FOV, rmse_from="start")["rmse"] == pytest.approx(
        amplitude / np.sqrt(2), rel=1e-12
    )


def test_sinusoid_lose_tracking():
    # |5 mrad sin| > 3 mrad on a known set of samples: the count times dt.
    t = times(1000)
    e = 5 * MRAD * np.sin(2 * np.pi * 0.5 * t)
    expected = np.count_nonzero(np.abs(e) > FOV) * DT
    assert indicators(e, t, FOV)["lose_tracking"] == pytest.approx(expected)
    assert 0.4 * 10 < expected < 0.9 * 10  # a sanity check that the case is not trivial


def test_signed_error_is_used_by_magnitude():
    e = step_series()
    sign = np.where(np.arange(e.size) % 3 == 0, -1.0, 1.0)
    t = times(e.size)
    for rmse_from in ("lock", "start"):
        a = indicators(e, t, FOV, rmse_from=rmse_from)
        b = indicators(sign * e, t, FOV, rmse_from=rmse_from)
        c = indicators(-e, t, FOV, rmse_from=rmse_from)
        for key in KEYS:
            assert a[key] == b[key] == c[key]


def test_leading_axes_match_one_dimensional_calls():
    rng = np.random.default_rng(1)
    n = 800
    t = times(n, t0=3.0)
    e = rng.normal(0, 1 * MRAD, size=(2, 3, n))
    # different acquisition times and excursions per series, so a wrong axis shows
    for i, j in np.ndindex(2, 3):
        e[i, j, : 50 * (1 + i + 2 * j)] += 6 * MRAD
        e[i, j, 400 + 20 * j : 420 + 20 * j + 5 * i] = 4 * MRAD
    e[1, 2] += 5 * MRAD  # one series never locks
    segs = [3.0, 5.0, 8.0]
    r = indicators(e, t, FOV, hold=0.5, segment_starts=segs)
    for key in KEYS:
        assert np.shape(r[key]) == (2, 3)
    assert r["segment_rmse"].shape == (2, 3, 3)
    assert not r["acquired"][1, 2] and r["acquired"][0, 0]
    for i, j in np.ndindex(2, 3):
        one = indicators(e[i, j], t, FOV, hold=0.5, segment_starts=segs)
        for key, value in one.items():
            np.testing.assert_array_equal(r[key][i, j], value, err_msg=key)
    assert len({float(v) for v in r["response_time"].ravel()}) == 6


def test_time_origin_does_not_matter():
    e = step_series()
    a = indicators(e, times(e.size), FOV)
    b = indicators(e, times(e.size, t0=1234.5), FOV)
    for key in KEYS:
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12)
    assert b["response_time"] == pytest.approx(2.0)


def test_other_time_step():
    # dt = 0.02 s: 2 s is 100 samples; hold = 1 s is 50 samples
    e = step_series(n=500, dt=0.02)
    r = indicators(e, times(500, dt=0.02), FOV)
    assert r["response_time"] == pytest.approx(2.0) and r["lose_tracking"] == pytest.approx(2.0)


def test_nan_is_out_of_lock_and_propagates_into_the_window():
    e = step_series()
    e[50] = np.nan  # before the acquisition: out of lock already, outside the window
    e[500] = np.nan  # after it: out of lock, and inside the window
    r = indicators(e, times(e.size), FOV, hold=0.5)
    assert r["lose_tracking"] == pytest.approx(2.01)
    assert r["response_time"] == pytest.approx(2.0)
    assert np.isnan(r["error_margin"]) and np.isnan(r["rmse"])
    # a NaN only before the window leaves margin and RMSE finite
    e[500] = 1 * MRAD
    r = indicators(e, times(e.size), FOV, hold=0.5)
    assert r["error_margin"] == pytest.approx(1 * MRAD) and r["rmse"] == pytest.approx(1 * MRAD)
    assert np.isnan(indicators(e, times(e.size), FOV, rmse_from="start")["rmse"])


def test_nan_breaks_a_settled_lock():
    e = np.full(500, 1 * MRAD)
    e[50] = np.nan
    assert indicators(e, times(500), FOV, hold=1.0)["response_time"] == pytest.approx(0.51)


def test_settle_band_tightens_acquisition_only():
    # 2.5 mrad until t = 3 s, then 1 mrad: in the FOV all along, within half of it from 3 s.
    e = step_series(t_switch=3.0, before=2.5 * MRAD)
    r = indicators(e, times(e.size), FOV, settle_band=0.5)
    assert r["response_time"] == pytest.approx(3.0)
    assert r["lose_tracking"] == 0
    assert r["error_margin"] == pytest.approx(1 * MRAD)
    assert indicators(e, times(e.size), FOV)["response_time"] == 0


def test_fixed_settle_window():
    e = step_series()  # acquires at 2 s
    t = times(e.size)
    early = indicators(e, t, FOV, settle=1.0)  # window from 1 s includes 5 mrad samples
    assert early["error_margin"] == pytest.approx(5 * MRAD)
    assert early["rmse"] == pytest.approx(np.sqrt((100 * 25 + 800 * 1) / 900) * MRAD)
    assert early["response_time"] == pytest.approx(2.0)  # unaffected
    late = indicators(e, t, FOV, settle=2.0)
    assert late["error_margin"] == pytest.approx(1 * MRAD)


def test_segments():
    # segments from 0, 4 and 7 s on a 10 s run; lock lost at 0-2 s and 7.0-7.5 s
    e = step_series()
    e[700:750] = 4 * MRAD
    r = indicators(e, times(1000, t0=0.0), FOV, segment_starts=[0.0, 4.0, 7.0])
    np.testing.assert_allclose(r["segment_lose_tracking"], [2.0, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(r["segment_response_time"], [2.0, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(r["segment_error_margin"], [5, 1, 4] * np.array(MRAD))
    np.testing.assert_allclose(
        r["segment_rmse"],
        np.sqrt([(200 * 25 + 200) / 400, 1.0, (50 * 16 + 250) / 300]) * MRAD,
    )
    # a NaN stays in its own segment: NaN margin and RMSE there, one sample out of lock
    e[500] = np.nan
    r = indicators(e, times(1000), FOV, segment_starts=[0.0, 4.0, 7.0])
    assert np.isnan(r["segment_error_margin"][1]) and np.isnan(r["segment_rmse"][1])
    assert np.all(np.isfinite(r["segment_rmse"][[0, 2]]))
    np.testing.assert_allclose(r["segment_lose_tracking"], [2.0, 0.01, 0.5], atol=1e-12)
    e[500] = 1 * MRAD
    # segment starts on the clock of t, not relative to t[0]
    shifted = indicators(e, times(1000, t0=50.0), FOV, segment_starts=[50.0, 54.0, 57.0])
    np.testing.assert_allclose(shifted["segment_lose_tracking"], [2.0, 0.0, 0.5], atol=1e-9)


def test_segment_without_settled_lock_gets_its_duration():
    e = step_series(t_switch=6.0)
    r = indicators(e, times(1000), FOV, segment_starts=[0.0, 3.0, 6.0])
    np.testing.assert_allclose(r["segment_response_time"], [3.0, 3.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "t"),
    [
        ({"fov": 0.0}, times(100)),
        ({"fov": -1e-3}, times(100)),
        ({"fov": FOV, "hold": -1.0}, times(100)),
        ({"fov": FOV, "settle_band": 0.0}, times(100)),
        ({"fov": FOV, "rmse_from": "end"}, times(100)),
        ({"fov": FOV, "settle": 1.0}, times(100)),  # the run lasts exactly 1 s
        ({"fov": FOV, "segment_starts": [0.0, 0.0]}, times(100)),
        ({"fov": FOV, "segment_starts": [0.0, 0.002, 0.005]}, times(100)),  # no sample in 2nd
        ({"fov": FOV, "segment_starts": [0.0, 5.0]}, times(100)),  # starts after the run
        ({"fov": FOV}, times(99)),
        ({"fov": FOV}, np.r_[times(50), 10 + times(50)]),
    ],
)
def test_bad_arguments_raise(kwargs, t):
    with pytest.raises(ValueError):
        indicators(np.zeros(100), t, **kwargs)


# --- radial error ------------------------------------------------------------------------------


def test_radial_error_scales_azimuth_by_cos_elevation():
    el = np.deg2rad(60.0)
    assert radial_error(2e-3, 0.0, el) == pytest.approx(1e-3)
    assert radial_error(0.0, 2e-3, el) == pytest.approx(2e-3)
    assert radial_error(-8e-3, 3e-3, el) == pytest.approx(5e-3)  # 4-3-5 after halving
    np.testing.assert_allclose(radial_error([2e-3, 4e-3], 0.0, [0.0, el]), [2e-3, 2e-3])


def test_angular_separation_exact_cases():
    assert angular_separation(0.3, 0.2, 0.3, 0.2) == 0
    assert angular_separation(0.3, 0.2, 0.3, 0.2 + 1e-9) == pytest.approx(1e-9, rel=1e-6)
    assert angular_separation(0.0, 0.0, 1.0, 0.0) == pytest.approx(1.0)
    assert angular_separation(0.0, 0.0, np.pi, 0.0) == pytest.approx(np.pi)
    assert angular_separation(0.0, np.pi / 2, 1.0, np.pi / 2) == pytest.approx(0.0, abs=1e-12)
    # 60 deg elevation: small azimuth step is halved on the sky
    el = np.deg2rad(60)
    assert angular_separation(0.0, el, 1e-8, el) == pytest.approx(5e-9, rel=1e-6)


def test_small_error_form_agrees_to_second_order():
    az, el = 0.7, np.deg2rad(35)
    direction = np.array([0.6, -0.8])
    gaps = []
    for eps in (1e-2, 1e-3, 1e-4):
        d_az, d_el = eps * direction
        exact = angular_separation(az, el, az + d_az, el + d_el)
        gaps.append(abs(exact - radial_error(d_az, d_el, el)))
        assert gaps[-1] < eps**2
    # the gap falls as eps^2: a factor 100 per decade
    assert 50 < gaps[0] / gaps[1] < 200 and 50 < gaps[1] / gaps[2] < 200


# --- Monte Carlo summaries ---------------------------------------------------------------------


def test_mean_ci_t_interval_by_hand():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    mean, lo, hi = mean_ci(x)
    # t_{0.975, 4} = 2.7764451051977934; s / sqrt(n) = sqrt(2.5 / 5)
    half = 2.7764451051977934 * np.sqrt(0.5)
    assert mean == 3.0
    assert (lo, hi) == pytest.approx((3 - half, 3 + half), rel=1e-12)
    ref = scipy.stats.t.interval(0.9, 4, loc=3.0, scale=scipy.stats.sem(x))
    assert mean_ci(x, level=0.9)[1:] == pytest.approx(ref, rel=1e-12)


def test_mean_ci_run_axis():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(4, 20))
    m, lo, hi = mean_ci(x, axis=1)
    assert m.shape == lo.shape == (4,)
    for i in range(4):
        assert (m[i], lo[i], hi[i]) == pytest.approx(mean_ci(x[i]))
    np.testing.assert_allclose(mean_ci(x.T)[1], lo)  # axis 0 by default


@pytest.mark.parametrize("method", ["t", "bootstrap"])
def test_mean_ci_constant_sample(method):
    x = np.full((7, 2), 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m, lo, hi = mean_ci(x, method=method, seed=0)
    np.testing.assert_array_equal(lo, m)
    np.testing.assert_array_equal(hi, m)


@pytest.mark.parametrize("method", ["t", "bootstrap"])
def test_mean_ci_single_run(method):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m, lo, hi = mean_ci([2.5], method=method, seed=0)
    assert m == 2.5 and np.isnan(lo) and np.isnan(hi)


def test_mean_ci_bootstrap_reproducible_and_sensible():
    x = np.random.default_rng(7).normal(10.0, 2.0, size=200)
    a = mean_ci(x, method="bootstrap", seed=42)
    assert a == mean_ci(x, method="bootstrap", seed=42)
    assert a != mean_ci(x, method="bootstrap", seed=43)
    assert mean_ci(x, method="bootstrap", seed=np.random.default_rng(42)) == a
    t_interval = mean_ci(x)
    assert a[1] < a[0] < a[2]
    # for 200 normal values the percentile interval is close to the t interval
    assert a[1:] == pytest.approx(t_interval[1:], abs=0.1 * (t_interval[2] - t_interval[1]))


def test_ratio_ci_exact_ratio():
    den = np.random.default_rng(5).uniform(1.0, 3.0, size=30)
    r, lo, hi = ratio_ci(2 * den, den, seed=0)
    assert (r, lo, hi) == pytest.approx((2.0, 2.0, 2.0), rel=1e-14)


def test_ratio_ci_is_paired():
    # num and den share a large run-to-run variation; the ratio of paired means barely varies.
    rng = np.random.default_rng(11)
    common = rng.uniform(1.0, 10.0, size=50)
    num, den = 2 * common + rng.normal(0, 0.01, 50), common
    r, lo, hi = ratio_ci(num, den, seed=1)
    assert lo < r < hi
    assert hi - lo < 0.01  # resampling num and den independently gives a width of about 0.8


def test_ratio_ci_zero_denominator():
    num = np.array([13.0, 14.0, 14.1])
    den = np.zeros(3)
    dt = 0.01
    r, lo, hi = ratio_ci(num, den, floor=dt, seed=0)
    assert r == pytest.approx(np.mean(num) / dt)
    assert np.isfinite(lo) and np.isfinite(hi) and lo <= r <= hi
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r, lo, hi = ratio_ci(num, den, seed=0)
        assert r == np.inf and lo == np.inf and hi == np.inf
        r, lo, hi = ratio_ci(np.zeros(3), den, seed=0)
        assert np.isnan(r)
    assert ratio_ci(np.zeros(3), den, floor=dt, seed=0) == (1.0, 1.0, 1.0)


def test_ratio_ci_some_replicates_with_zero_denominator():
    # den is zero in most runs: some bootstrap replicates have a zero mean and are floored too.
    num = np.array([1.0, 2.0, 1.5, 1.2, 0.8, 1.1])
    den = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.06])
    r, lo, hi = ratio_ci(num, den, floor=0.01, seed=2)
    assert r == pytest.approx(np.mean(num) / 0.01)
    # replicates without run 5 are floored: at most max(num) / floor, and none is inf
    assert lo < r < hi <= np.max(num) / 0.01
    r_inf, lo_inf, hi_inf = ratio_ci(num, den, seed=2)
    assert np.isfinite(r_inf) and hi_inf == np.inf and np.isfinite(lo_inf)


def test_ratio_ci_reproducible_axis_and_single_run():
    rng = np.random.default_rng(9)
    num, den = rng.uniform(1, 2, size=(3, 40)), rng.uniform(1, 2, size=(3, 40))
    a = ratio_ci(num, den, axis=1, seed=4)
    b = ratio_ci(num, den, axis=1, seed=4)
    assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))
    assert a[0].shape == (3,)
    np.testing.assert_allclose(a[0], num.mean(axis=1) / den.mean(axis=1))
    r, lo, hi = ratio_ci([3.0], [1.5])
    assert r == 2.0 and np.isnan(lo) and np.isnan(hi)
    with pytest.raises(ValueError):
        ratio_ci(num, den[:, :-1])
