"""Numerical faults: every tracker, on every engine, keeps finite and sensible numbers.

Each case asserts values, not just the absence of an exception: an outlier whose likelihood
underflows for every particle, an identifier left without excitation for 10^4 steps (RLS
wind-up), a singular regression, a = 0 exactly, extreme but valid h and N, and missing data.

The rls_pf cases run on every engine in ``aptrack.trackers.PF_ENGINES`` (a compiled engine shows
up there and is picked up automatically). Cases where the package fails today are marked
``xfail(strict=True)`` with the reason: they pass, and so fail loudly, once the fault is fixed.
"""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import identify, model, particle, trackers

H = 0.02
SIGMA = 2e-4
PF_ENGINES = tuple(getattr(trackers, "PF_ENGINES", ("numpy",)))
KALMAN_ENGINE = "numpy"

# (method, engine) of every tracker: rls_pf on each PF engine, the Kalman trackers batched.
TRACKERS = [pytest.param("rls_pf", e, id=f"rls_pf-{e}") for e in PF_ENGINES] + [
    pytest.param("kalman", KALMAN_ENGINE, id="kalman"),
    pytest.param("rls_kf", KALMAN_ENGINE, id="rls_kf"),
]
IDENTIFYING = [p for p in TRACKERS if p.values[0] != "kalman"]

# Why cases fail today (see the xfail marks below).
PF_IMPOVERISHED = (
    "bootstrap PF with the Gaussian likelihood: a residual large enough to put all the weight on "
    "one particle (anything from ~20 sigma up to ~1e154 sigma, where r^2 overflows and the "
    "recovery rule applies) collapses the cloud; the regularisation jitter is scaled by the "
    "weighted covariance before resampling, which is then ~0, so the cloud never regains "
    "spread and the filter follows one deterministic trajectory off the measurements for good"
)
RLS_ABSURD_ROW = (
    "ForgettingRLS rejects a row only when the step overflows; a row whose Phi alone holds the "
    "1e200 outlier (it is x(k+1)) gives a finite gain and a finite theta of ~1e199 (so, with "
    "identify_gate = None, b ~ 1e199 rad/s^3 and the tracker is lost for good)"
)
#: The previous release's trackers: no innovation gate, re-initiation or collapse rescue, and
#: rows with a missing sample skipped. The cases above that used to fail (xfail) pass with the
#: defaults; with these settings the old failures are kept reachable.
UNGATED = {"innovation_gate": None, "reacquire_after": None}
LEGACY = {**UNGATED, "rescue_ess": None, "identify_fill": "skip"}


def smooth(T: int, runs: int, seed: int, h: float = H) -> tuple[np.ndarray, np.ndarray]:
    """A smooth angle (a slow sinusoid plus a drift) and its noisy measurements."""
    t = np.arange(T) * h
    truth = 0.3 + 0.02 * np.sin(0.5 * t) + 0.005 * t
    rng = np.random.default_rng(seed)
    return truth, truth + SIGMA * rng.standard_normal((runs, T))


def run(z, method, engine, h=H, seed=0, **params) -> trackers.TrackResult:
    """track() with the checks every case shares: shapes, and nothing NaN or infinite."""
    z = np.asarray(z, dtype=float)
    params = trackers.entry(method).select(params)
    res = trackers.track(z, h, method, seed=seed, engine=engine, **params)
    assert res.predicted.shape == z.shape
    assert res.filtered.shape == (*z.shape, 3)
    # Before a run's first finite measurement there is no estimate (NaN); after it, no NaN.
    handed = np.maximum.accumulate(np.isfinite(z), axis=-1)
    assert np.isnan(res.predicted[~handed]).all()
    assert np.isfinite(res.predicted[handed]).all(), "predicted holds NaN or inf"
    assert np.isfinite(res.filtered[handed]).all(), "filtered holds NaN or inf"
    if method == "kalman":
        assert res.params is None
    else:
        assert res.params.shape == (*z.shape, 2)
        assert np.isfinite(res.params).all(), "params hold NaN or inf"
    return res


def on_track(res, truth, start, max_sigmas=6.0, rms_sigmas=2.0):
    """The prediction error from sample ``start`` on is at the clean-data level."""
    err = res.predicted[..., start:] - truth[start:]
    worst = np.max(np.abs(err))
    with np.errstate(over="ignore"):
        rms = np.sqrt(np.mean(err**2))
    assert worst < max_sigmas * SIGMA and rms < rms_sigmas * SIGMA, (worst / SIGMA, rms / SIGMA)


# --------------------------------------------------------------------------------------------
# Weight collapse: an outlier whose likelihood underflows for every particle
# --------------------------------------------------------------------------------------------

OUTLIER_AT = 300
T_OUTLIER = 1000


def with_outlier(value, runs=3, seed=11):
    truth, z = smooth(T_OUTLIER, runs, seed)
    z[:, OUTLIER_AT] = value
    return truth, z


@pytest.mark.parametrize(
    ("likelihood", "residual"),
    [
        pytest.param(
            "gaussian",
            1e3,
            marks=pytest.mark.xfail(
                strict=True,
                reason="log-space normalisation keeps the relative weights exp(-1.25e13 + ...): "
                "all the weight goes to the outermost particle (ESS = 1), not uniform",
            ),
        ),
        ("gaussian", 1e200),
        ("student_t", 1e3),
        ("student_t", 1e200),
    ],
)
def test_underflowing_likelihood_leaves_the_weights_uniform(likelihood, residual):
    # Every particle's likelihood underflows (exp(-r^2 / 2 sigma^2) = 0 in doubles): the
    # measurement carries no usable information and the weights must come back uniform.
    rng = np.random.default_rng(0)
    N = 1000
    angles = 0.3 + SIGMA * rng.standard_normal(N)
    loglik = trackers.log_likelihood(residual - angles, SIGMA, likelihood)
    if likelihood == "gaussian":
        assert np.all(np.exp(loglik) == 0.0)
    # From uniform weights (as after a resampling) the update must leave them uniform...
    new = particle.log_likelihood_update(np.full(N, -np.log(N)), loglik)
    assert not np.isnan(new).any()
    np.testing.assert_allclose(np.exp(new).sum(), 1.0, rtol=1e-12)
    # (Student-t's tails keep them nearly so, relative spread ~ 2 dx / r; the Gaussian's
    # recovery rule makes them exactly uniform.)
    assert particle.ess(new) > 0.99 * N
    # ...and from uneven ones, too, it must not concentrate them.
    prior = particle.normalise_log_weights(rng.normal(0.0, 0.3, N))
    after = particle.log_likelihood_update(prior, loglik)
    assert particle.ess(after) >= 0.99 * particle.ess(prior)


@pytest.mark.parametrize("engine", PF_ENGINES)
@pytest.mark.parametrize(
    ("likelihood", "outlier"),
    [
        ("gaussian", 1e3),
        ("gaussian", 1e200),
        ("student_t", 1e3),
        ("student_t", 1e200),
    ],
)
def test_pf_coasts_through_an_outlier_and_is_back_on_track(engine, likelihood, outlier):
    """The PF alone (identification off): an outlier the likelihood rejects is coasted through."""
    truth, z = with_outlier(outlier)
    res = run(z, "rls_pf", engine, fixed_params=(0.0, 0.0), likelihood=likelihood)
    assert np.all(res.params == 0.0)
    # Coasting: just after the outlier the prediction has not jumped towards it...
    assert np.max(np.abs(res.predicted[:, OUTLIER_AT + 1] - truth[OUTLIER_AT + 1])) < 10 * SIGMA
    # ...and from 300 samples (6 s) on the error is at the clean-data level again.
    on_track(res, truth, OUTLIER_AT + 300)


@pytest.mark.parametrize(
    ("method", "engine", "outlier"),
    [
        pytest.param(
            "rls_pf",
            e,
            x,
            id=f"rls_pf-{e}-{x:g}",
        )
        for e in PF_ENGINES
        for x in (1e3, 1e200)
    ]
    + [
        pytest.param("rls_kf", KALMAN_ENGINE, 1e3, id="rls_kf-1e3"),
        pytest.param(
            "rls_kf",
            KALMAN_ENGINE,
            1e200,
            id="rls_kf-1e200",
        ),
    ],
)
def test_identifying_trackers_recover_from_an_outlier(method, engine, outlier):
    """The paper's coupling, defaults as in config (raw measurements feed the identification,
    through its validation gate where the tracker has one)."""
    truth, z = with_outlier(outlier)
    res = run(z, method, engine)
    clean = run(smooth(T_OUTLIER, 3, 11)[1], method, engine)
    # Three forgetting memories (1 / (1 - r) = 100 samples) on, b is back at the clean series'
    # level (b is noise-driven, so not equal to it) ...
    late = slice(OUTLIER_AT + 300, None)
    b, b_clean = res.params[:, late, 1], clean.params[:, late, 1]
    assert np.max(np.abs(b)) < 2 * np.max(np.abs(b_clean)), np.max(np.abs(b))
    # ... and so is the track.
    on_track(res, truth, OUTLIER_AT + 300)


@pytest.mark.xfail(strict=True, reason=RLS_ABSURD_ROW)
def test_rls_rejects_a_row_holding_a_1e200_outlier():
    """ForgettingRLS's promise: a finite row so extreme that the step overflows (an outlier of
    1e200, say) is rejected like a missing one. The trackers' identify_gate now keeps such a
    sample away from it by default; with identify_gate = None it reaches it."""
    rls, _ = tracker_rls()
    before = rls.theta
    scale = 1.0 / (8.0 * H**3)
    # The outlier as x(k+1) of the row: it enters Phi only, lambda1 is an ordinary value.
    theta = rls.update(1e200 * scale, np.array([0.002, 1.0]))
    np.testing.assert_array_equal(theta, before)


@pytest.mark.parametrize("outlier", [1e3, 1e200])
def test_kalman_takes_an_outlier_in_linearly(outlier):
    """A Kalman filter without its innovation gate is linear in z: output = clean output + step x
    impulse response, even at 1e200 (no overflow, nothing lost beyond rounding)."""
    _, clean_z = smooth(T_OUTLIER, 3, 11)
    _, z = with_outlier(outlier)
    res = run(z, "kalman", KALMAN_ENGINE, **UNGATED)
    clean = run(clean_z, "kalman", KALMAN_ENGINE, **UNGATED)
    unit = np.zeros_like(z)
    unit[:, OUTLIER_AT] = 1.0
    impulse = run(unit, "kalman", KALMAN_ENGINE, **UNGATED)
    step = outlier - clean_z[:, OUTLIER_AT]
    for got, base, resp in [
        (res.predicted, clean.predicted, impulse.predicted),
        (res.filtered, clean.filtered, impulse.filtered),
    ]:
        expected = base + step.reshape(-1, *([1] * (base.ndim - 1))) * resp
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    # The prediction into the outlier's sample is made before it arrives: untouched.
    np.testing.assert_array_equal(
        res.predicted[:, : OUTLIER_AT + 1], clean.predicted[:, : OUTLIER_AT + 1]
    )


@pytest.mark.parametrize(
    "outlier",
    [1e3, 1e200],
)
def test_kalman_is_back_on_track_after_an_outlier(outlier):
    truth, z = with_outlier(outlier)
    on_track(run(z, "kalman", KALMAN_ENGINE), truth, OUTLIER_AT + 300)


# --------------------------------------------------------------------------------------------
# RLS covariance wind-up: no excitation for 10^4 steps
# --------------------------------------------------------------------------------------------

T_WINDUP = 10_000


def constant_acceleration(T, h=H):
    """A noise-free constant-acceleration angle: x''' = 0, x'' = 2 mrad/s^2 throughout, so every
    regressor row is the same (lambda1 constant, collinear with lambda2): a and b are not
    separately identifiable, only 0.002 a + b = 0."""
    t = np.arange(T) * h
    return 0.1 + 0.01 * t + 0.5 * 0.002 * t**2


def tracker_rls(max_cov_on=True):
    """ForgettingRLS exactly as the trackers build it from the defaults, and its rows' scale."""
    d = trackers.DEFAULTS
    P0 = trackers.rls_prior_cov(d["rls_prior_std"], d["meas_std"], H)
    max_cov = d["rls_windup_factor"] * float(np.max(np.diag(P0)))
    rls = identify.ForgettingRLS(
        d["forgetting"], prior=d["rls_prior"], prior_cov=P0, max_cov=max_cov if max_cov_on else None
    )
    return rls, max_cov


def unexcited_rows():
    phi, lam = identify.regressors(constant_acceleration(T_WINDUP), H)
    scale = 1.0 / (8.0 * H**3)  # as trackers._Identifier scales its rows
    return phi * scale, lam * scale


def test_rls_guard_bounds_the_covariance_on_unexcited_rows():
    rls, max_cov = tracker_rls(max_cov_on=True)
    phi, lam = unexcited_rows()
    top = np.empty(len(phi))
    for k in range(len(phi)):
        theta = rls.update(phi[k], lam[k])
        top[k] = np.linalg.eigvalsh(rls.P).max()
    assert np.isfinite(theta).all()
    assert top.max() <= max_cov * (1 + 1e-12)
    assert np.all(np.linalg.eigvalsh(rls.P) > 0)
    # The excited combination is identified and the unexcited one stays at the prior (0, 0).
    assert abs(lam[-1] @ theta - phi[-1]) < 1e-9
    np.testing.assert_allclose(theta, 0.0, atol=1e-9)


def test_rls_without_the_guard_winds_up():
    # Proof that the test above can fail: without the guard P grows like r^-k along the
    # unexcited direction (0.99^-10^4 ~ 1e43) and the estimate drifts along it on rounding alone.
    rls, max_cov = tracker_rls(max_cov_on=False)
    phi, lam = unexcited_rows()
    for k in range(len(phi)):
        theta = rls.update(phi[k], lam[k])
    assert np.linalg.eigvalsh(rls.P).max() > 1e20 * max_cov
    assert abs(theta[0]) > 1.0  # a far from the exact prior value 0, on noise-free data


@pytest.mark.xfail(
    strict=True,
    reason="the default guard (rls_windup_factor 1: every eigenvalue <= the prior's largest, "
    "8.7e-4 at h = 0.02) is below forgetting's steady state (1 - r) / |lambda|^2 = 0.01 in the "
    "excited direction too, so it caps that direction as well: the memory there is "
    "~1 / 8.7e-4 = 1150 rows (23 s) whatever r <= 0.999, not 1 / (1 - r) = 100",
)
def test_guard_leaves_the_excited_direction_alone():
    # ForgettingRLS's docstring: the eigenvalue cap touches only the unexcited directions, so
    # the excited ones keep forgetting at rate r. Along a row repeated forever, P's eigenvalue in
    # the row's direction settles where r + lambda^T P lambda = 1.
    rls, _ = tracker_rls()
    lam = np.array([0.002, 1.0])  # x'' = 2 mrad/s^2, as the trackers scale the rows
    for _ in range(3000):
        rls.update(-0.001, lam)
    unit = lam / np.linalg.norm(lam)
    along = unit @ rls.P @ unit
    r = trackers.DEFAULTS["forgetting"]
    assert along == pytest.approx((1 - r) / (lam @ lam), rel=0.05)


@pytest.mark.parametrize(
    ("method", "engine"),
    # 10^4 steps of the per-step numpy identifier (rls_kf, the numpy PF) take 7-14 s each.
    [
        pytest.param(*p.values, id=p.id, marks=pytest.mark.slow)
        if p.values in (("rls_pf", "numpy"), ("rls_kf", KALMAN_ENGINE))
        else p
        for p in TRACKERS
    ],
)
def test_tracker_stays_bounded_without_excitation(method, engine):
    truth = constant_acceleration(T_WINDUP)
    kw = {"n_particles": 200} if method == "rls_pf" else {}
    res = run(truth, method, engine, **kw)
    if method != "kalman":
        a, b = res.params[..., 0], res.params[..., 1]
        lo, hi = trackers.DEFAULTS["a_bounds"]
        assert np.all((lo <= a) & (a <= hi))
        # Noise-free rows fit (0, 0) exactly; the guard keeps the estimate there.
        assert np.max(np.abs(b)) < 1e-6 and np.max(np.abs(a)) < 1e-6
    # Noise-free data: tracked to well under the sensor noise over the last 10^3 steps.
    err = np.abs(res.predicted[-1000:] - truth[-1000:])
    assert err.max() < 0.5 * SIGMA, err.max() / SIGMA


@pytest.mark.parametrize(("method", "engine"), IDENTIFYING)
def test_guard_switched_off_through_the_api(method, engine):
    """rls_windup_factor = inf switches the guard off (ForgettingRLS: max_cov None or inf)."""
    truth = constant_acceleration(3000)
    kw = {"n_particles": 200} if method == "rls_pf" else {}
    res = run(truth, method, engine, rls_windup_factor=np.inf, **kw)
    lo, hi = trackers.DEFAULTS["a_bounds"]
    assert np.all((lo <= res.params[..., 0]) & (res.params[..., 0] <= hi))
    assert np.abs(res.predicted[-500:] - truth[-500:]).max() < 0.5 * SIGMA


# --------------------------------------------------------------------------------------------
# Singular regression: every regressor row identical
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam1", [0.0, 0.002], ids=["lambda1=0", "lambda1=const"])
def test_identical_rows(lam1):
    rows = 500
    phi = np.full(rows, -0.001 if lam1 else 0.0)
    lam = np.tile([lam1, 1.0], (rows, 1))
    # Batch least squares: the rows do not determine v, and it says so (NaN, documented).
    assert np.isnan(identify.weighted_least_squares(phi, lam, 0.99)).all()
    # The recursive form stays finite, fits the excited combination and, along the unexcited
    # direction, keeps the prior's value. (A generic prior: the trackers' own is so tight on b
    # that this fit takes thousands of rows, see test_guard_leaves_the_excited_direction_alone.)
    max_cov = 10.0
    rls = identify.ForgettingRLS(0.99, prior_cov=1.0, max_cov=max_cov)
    for k in range(rows):
        theta = rls.update(phi[k], lam[k])
    assert np.isfinite(theta).all() and np.isfinite(rls.P).all()
    assert abs(lam[0] @ theta - phi[0]) < 1e-3 * abs(phi[0]) + 1e-15
    unexcited = np.array([1.0, -lam1]) / np.hypot(1.0, lam1)
    assert abs(unexcited @ theta) < 1e-12
    assert np.linalg.eigvalsh(rls.P).max() <= max_cov * (1 + 1e-12)
    if lam1 == 0.0:
        assert theta[0] == 0.0  # a is never excited: not moved at all


@pytest.mark.parametrize(("method", "engine"), TRACKERS)
def test_constant_input(method, engine):
    # A constant angle, no noise: every row is (Phi, lambda1) = (~0, 0), lambda2 = 8 h^3.
    z = np.full((2, 400), 0.3)
    res = run(z, method, engine)
    if method != "kalman":
        assert np.all(res.params[..., 0] == 0.0)  # lambda1 = 0 exactly: a never moves
        assert np.max(np.abs(res.params[..., 1])) < 1e-9
    if method == "rls_pf":
        np.testing.assert_allclose(res.predicted[:, -100:], 0.3, atol=0.5 * SIGMA)
    else:
        np.testing.assert_allclose(res.predicted, 0.3, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# a = 0 exactly
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("a", [0.0, -0.0, 5e-324, -5e-324, 1e-300])
@pytest.mark.parametrize("h", [1e-4, 0.02, 1.0])
def test_discretize_at_zero_is_the_constant_jerk_polynomial(a, h):
    b, q = 0.7, 1e-4
    F, u = model.discretize(a, b, h)
    np.testing.assert_array_equal(F, [[1, h, h**2 / 2], [0, 1, h], [0, 0, 1]])
    g = np.array([h**3 / 6, h**2 / 2, h])
    np.testing.assert_allclose(u, b * g, rtol=4e-16, atol=0)
    F2, u2, g2, Q = trackers.transition(a, b, h, q)
    np.testing.assert_array_equal(F2, F)
    np.testing.assert_array_equal(u2, u)
    np.testing.assert_allclose(g2, g, rtol=4e-16, atol=0)
    np.testing.assert_allclose(Q, q / h * np.outer(g, g), rtol=1e-15, atol=0)
    assert np.isfinite(model.process_noise_cov(a, h, q, kind="exact")).all()


@pytest.mark.parametrize(("method", "engine"), TRACKERS)
def test_fixed_params_zero(method, engine):
    truth, z = smooth(600, 2, 3)
    res = run(z, method, engine, fixed_params=(0.0, 0.0), kalman_params=(0.0, 0.0))
    kalman = run(z, "kalman", KALMAN_ENGINE)
    if method != "kalman":
        assert np.all(res.params == 0.0)
    if method == "rls_kf":
        # Identification off, (a, b) = (0, 0): the very same filter as the baseline.
        np.testing.assert_array_equal(res.predicted, kalman.predicted)
        np.testing.assert_array_equal(res.filtered, kalman.filtered)
    on_track(res, truth, 200)
    if method == "rls_pf":
        # Same model as the Kalman filter: close to it, at 1000 particles.
        assert np.sqrt(np.mean((res.filtered[:, 200:, 0] - kalman.filtered[:, 200:, 0]) ** 2)) < (
            0.2 * SIGMA
        )


@pytest.mark.parametrize(("method", "engine"), IDENTIFYING)
def test_identified_a_clipped_exactly_to_zero(method, engine):
    # White noise about a constant: the raw-sample regression heads for a = 5 / (16 h) > 0
    # (identify.py's Notes), which the bound a <= 0 clips to exactly 0, b following it.
    rng = np.random.default_rng(1)
    z = 0.3 + SIGMA * rng.standard_normal((2, 1000))
    res = run(z, method, engine)
    a = res.params[..., 0]
    assert np.mean(a[:, 500:] == 0.0) > 0.95 and np.all(a <= 0.0)
    # It really was clipped: unbounded, the same rows (raw measurements, whatever the filter)
    # put a far above 0.
    unbounded = run(z, "rls_kf", KALMAN_ENGINE, a_bounds=(-20.0, 100.0))
    assert np.median(unbounded.params[:, 500:, 0]) > 5.0
    assert np.max(np.abs(res.params[..., 1])) < 1.0
    err = res.predicted[:, 500:] - 0.3
    assert np.sqrt(np.mean(err**2)) < 1.5 * SIGMA


# --------------------------------------------------------------------------------------------
# Extreme but valid values: h, N
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("h", "T"), [(1e-4, 2000), (1.0, 200)], ids=["h=1e-4", "h=1"])
@pytest.mark.parametrize(("method", "engine"), TRACKERS)
def test_extreme_sampling_periods(method, engine, h, T):
    truth, z = smooth(T, 2, 1, h=h)
    res = run(z, method, engine, h=h)
    kalman = run(z, "kalman", KALMAN_ENGINE, h=h)

    def rms(pred):
        return np.sqrt(np.mean((pred[:, T // 2 :] - truth[T // 2 :]) ** 2))

    if h < 1e-3:
        # 10 kHz: the prediction a step ahead is far better than one measurement.
        assert rms(kalman.predicted) < 0.2 * SIGMA
    else:
        # 1 s steps: the model's extrapolation still beats holding the last measurement.
        hold = np.concatenate([z[:, :1], z[:, :-1]], axis=1)  # predict z(k-1) for sample k
        assert rms(kalman.predicted) < 0.5 * rms(hold)
    assert rms(res.predicted) < 1.5 * rms(kalman.predicted)


@pytest.mark.parametrize("engine", PF_ENGINES)
def test_one_particle(engine):
    # One particle: its weight is always 1, so it never resamples, the measurements never move
    # it, and with identification off it is an open-loop run of the model from its prior draw.
    _, z = smooth(300, 2, 1)
    # (Without the gate: it would re-initialise the particle on the measurements.)
    res = run(z, "rls_pf", engine, n_particles=1, fixed_params=(0.0, 0.0), **LEGACY)
    np.testing.assert_allclose(res.predicted, res.filtered[..., 0], rtol=1e-15, atol=0)
    assert np.all(res.info["resamples"] == 0)
    shifted = z.copy()
    shifted[:, 1:] += 0.01
    other = run(shifted, "rls_pf", engine, n_particles=1, fixed_params=(0.0, 0.0), **LEGACY)
    np.testing.assert_allclose(other.predicted, res.predicted, rtol=1e-15, atol=0)
    identified = run(z, "rls_pf", engine, n_particles=1, **LEGACY)
    np.testing.assert_allclose(identified.predicted, identified.filtered[..., 0], rtol=1e-15)


@pytest.mark.parametrize("engine", PF_ENGINES)
def test_a_million_particles_match_the_kalman_filter(engine):
    # Same linear-Gaussian model as the Kalman filter: 10^6 particles reproduce its posterior
    # mean to a few hundredths of the sensor noise (x: 24 MB per copy).
    _, z = smooth(20, 1, 2)
    kalman = run(z, "kalman", KALMAN_ENGINE)
    res = run(z, "rls_pf", engine, n_particles=10**6, fixed_params=(0.0, 0.0))
    assert np.max(np.abs(res.filtered[..., 0] - kalman.filtered[..., 0])) < 0.1 * SIGMA
    assert np.max(np.abs(res.predicted - kalman.predicted)) < 0.1 * SIGMA


# --------------------------------------------------------------------------------------------
# Missing data
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("method", "engine"), TRACKERS)
def test_all_missing(method, engine):
    z = np.full((2, 200), np.nan)
    res = run(z, method, engine)
    if method != "kalman":
        # No row is ever built: (a, b) keep their prior values.
        np.testing.assert_array_equal(
            res.params, np.broadcast_to(trackers.DEFAULTS["rls_prior"], res.params.shape)
        )
    # No measurement, no hand-over: no estimate at all, and nothing drawn or resampled.
    assert np.isnan(res.predicted).all() and np.isnan(res.filtered).all()
    if method == "rls_pf":
        assert np.all(res.info["resamples"] == 0)


@pytest.mark.parametrize(("method", "engine"), TRACKERS)
def test_first_sample_missing(method, engine):
    truth, z = smooth(400, 2, 3)
    z[:, 0] = np.nan
    res = run(z, method, engine)
    # The hand-over is at the first measurement there is, z[1]: no estimate before it, and the
    # prior's angle there.
    assert np.isnan(res.predicted[:, 0]).all()
    prior_angle_std = trackers.DEFAULTS["prior_std"][0]
    tol = (
        0 if method != "rls_pf" else 5 * prior_angle_std / np.sqrt(trackers.DEFAULTS["n_particles"])
    )
    np.testing.assert_allclose(res.predicted[:, 1], z[:, 1], rtol=0, atol=tol)
    on_track(res, truth, 200)


GAP = (600, 1100)  # 500 samples, 10 s without a measurement


@pytest.mark.parametrize(
    ("method", "engine"),
    TRACKERS,
)
def test_long_gap(method, engine):
    truth, z = smooth(1600, 3, 3)
    z[:, GAP[0] : GAP[1]] = np.nan
    res = run(z, method, engine)
    if method == "kalman":
        # Coasting: through the gap the prediction is the constant-acceleration extrapolation
        # of the last filtered state.
        x = res.filtered[:, GAP[0] - 1]
        t = (np.arange(GAP[0], GAP[1]) - (GAP[0] - 1)) * H
        extrapolated = x[:, :1] + x[:, 1:2] * t + 0.5 * x[:, 2:3] * t**2
        np.testing.assert_allclose(res.predicted[:, GAP[0] : GAP[1]], extrapolated, rtol=1e-9)
    # Back on the measurements 300 samples after the gap.
    on_track(res, truth, GAP[1] + 300)


# --------------------------------------------------------------------------------------------
# Fast motion: slews a pointing loop must survive
# --------------------------------------------------------------------------------------------


def slew_path(duration_s: float, h: float, every_s: float = 300.0, size: float = 0.3,
              accel: float = 0.45) -> tuple[np.ndarray, np.ndarray]:
    """A smooth angle with the paper's scale of motion plus a fast slew every ``every_s``.

    Each slew moves ``size`` rad with a trapezoidal rate profile at ``accel`` rad/s^2: 0.3 rad
    at 0.45 rad/s^2 take 2 s (0.42 s of acceleration, 1.15 s at 0.19 rad/s, 0.42 s of
    deceleration); their directions alternate.
    """
    t = np.arange(round(duration_s / h)) * h
    base = 0.3 + 0.05 * np.sin(0.3 * t) + 0.02 * np.sin(0.7 * t + 1.0)
    ramp = 1.0 - np.sqrt(1.0 - size / accel)  # the acceleration phase, s (T = 2 s)
    peak = accel * ramp
    offset = np.zeros_like(t)
    for i, start in enumerate(np.arange(every_s, duration_s - 5.0, every_s)):
        u = t - start
        a = np.where(u < 0, 0.0, np.where(u < ramp, 0.5 * accel * u**2,
             np.where(u < 2.0 - ramp, 0.5 * accel * ramp**2 + peak * (u - ramp),
             np.where(u < 2.0, size - 0.5 * accel * (2.0 - u) ** 2, size))))
        offset += (-1) ** i * a
    return t, base + offset


@pytest.mark.slow
def test_a_fast_slew_every_five_minutes():
    """30 minutes with a 0.3 rad, 0.45 rad/s^2 slew every 5 minutes, 10 paired runs: the
    identifying trackers are out of the 3 mrad field at most 1 s longer than the Kalman
    filter in every run, and finite throughout."""
    from aptrack import metrics

    t, truth = slew_path(1800.0, H)
    z = truth + SIGMA * np.random.default_rng(30).standard_normal((10, t.size))
    out = {}
    for method in ("kalman", "rls_kf", "rls_pf"):
        res = trackers.track(z, H, method, seed=4)
        assert np.isfinite(res.predicted).all(), method
        err = truth[None] - res.predicted
        out[method] = metrics.indicators(err, t, 3e-3, hold=1.0, settle_band=1.0)["lose_tracking"]
    for method in ("rls_kf", "rls_pf"):
        assert np.all(out[method] <= out["kalman"] + 1.0), (method, out[method], out["kalman"])


def test_dropouts_no_longer_make_b_drift():
    """The cause of the PF's loss under 10% dropouts: skipping every regressor row that would
    use a missing sample inflates the identified b's spread about tenfold, on white noise alone
    (no motion to identify). Filling short gaps with the filter's prediction keeps it as it is
    without dropouts."""
    rng = np.random.default_rng(0)
    z = 0.3 + SIGMA * rng.standard_normal((8, 4000))
    dropped = np.where(rng.random(z.shape) < 0.1, np.nan, z)

    def spread(zz, fill):
        res = run(zz, "rls_kf", KALMAN_ENGINE, identify_fill=fill)
        return np.percentile(np.abs(res.params[..., 1000:, 1]), 95)

    clean = spread(z, "prediction")
    assert spread(dropped, "skip") > 5 * clean
    assert spread(dropped, "prediction") < 1.5 * clean
