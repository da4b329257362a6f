"""Tests of aptrack.particle: log-weights (eq. 11-13), ESS and the resampling schemes."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.monte_carlo import resampling as fp_resampling
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aptrack import particle
from aptrack.particle import (
    SCHEMES,
    BootstrapFilter,
    ess,
    get_scheme,
    log_likelihood_update,
    normalise_log_weights,
    resample,
    resample_if_needed,
    weighted_cov,
    weighted_mean,
)

NAMES = list(SCHEMES)

# A fixed non-uniform weight vector with a dominant weight (N w = 6) and a tiny one (N w = 0.01).
W10 = np.array([0.6, 0.001, 0.15, 0.05, 0.08, 0.03, 0.04, 0.025, 0.0225, 0.0015])
W10 = W10 / W10.sum()


def offspring(idx: np.ndarray, n: int) -> np.ndarray:
    """Offspring count of each particle, (..., N) indices -> (..., N) counts."""
    return (idx[..., :, None] == np.arange(n)).sum(axis=-2)


def random_weights(rng: np.random.Generator, n: int, zero_fraction: float = 0.2) -> np.ndarray:
    """Dirichlet weights with some exact zeros sprinkled in (at least one positive weight)."""
    w = rng.dirichlet(np.full(n, 0.5))
    w[rng.random(n) < zero_fraction] = 0.0
    if w.sum() == 0.0:
        w[rng.integers(n)] = 1.0
    return w / w.sum()


@pytest.fixture(scope="module")
def draws() -> dict[str, np.ndarray]:
    """Offspring counts of W10 under each scheme over 20 000 independent draws, shape (D, N)."""
    u = np.random.default_rng(20150101).random((20_000, W10.size))
    # Batched weights exercise the vectorised (merge) path, not the 1-D searchsorted one.
    w = np.broadcast_to(W10, u.shape)
    return {name: offspring(SCHEMES[name](w, u), W10.size) for name in NAMES}


# --------------------------------------------------------------------------------------------
# Unbiasedness and variance
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_scheme_is_unbiased(draws: dict[str, np.ndarray], name: str) -> None:
    counts = draws[name]
    n_draws, n = counts.shape
    mean = counts.mean(axis=0)
    se = counts.std(axis=0, ddof=1) / np.sqrt(n_draws)
    # Bound: 5 standard errors of the mean (estimated from the sample variance; a two-sided
    # false alarm per particle of about 6e-7), plus an absolute floor of 1e-9 for counts whose
    # variance is exactly zero (systematic gives particle 0 exactly 6 offspring every time, and
    # N w_0 is 6 only up to rounding).
    assert np.all(np.abs(mean - n * W10) <= 5 * se + 1e-9), (mean, n * W10, se)
    assert np.all(counts.sum(axis=1) == n)


def test_low_variance_schemes_beat_multinomial(draws: dict[str, np.ndarray]) -> None:
    # Total offspring-count variance: multinomial's is sum_i N w_i (1 - w_i), about 4.9 here;
    # systematic and stratified (and residual) are known to be below it. Summed over particles
    # because for the tiny weight the per-particle variances differ by only 1e-4.
    var = {name: draws[name].var(axis=0, ddof=1).sum() for name in NAMES}
    multinomial_theory = (W10.size * W10 * (1 - W10)).sum()
    assert var["multinomial"] == pytest.approx(multinomial_theory, rel=0.05)
    for name in ("systematic", "stratified", "residual"):
        assert var[name] < 0.5 * var["multinomial"], var


# --------------------------------------------------------------------------------------------
# Against filterpy's resamplers
# --------------------------------------------------------------------------------------------


def feed_filterpy(monkeypatch: pytest.MonkeyPatch, u: np.ndarray) -> None:
    """Make filterpy's resamplers draw exactly the uniforms u.

    filterpy's resampling module does ``from numpy.random import random`` and calls ``random()``
    (systematic: one uniform) or ``random(k)`` (the others: the first k uniforms), so the name
    to patch is the module's own ``random``, not ``np.random.random``.
    """

    def fake_random(size: int | None = None) -> float | np.ndarray:
        return float(u[0]) if size is None else u[:size].copy()

    monkeypatch.setattr(fp_resampling, "random", fake_random)


@pytest.mark.parametrize("name", ["systematic", "stratified", "multinomial"])
def test_matches_filterpy(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    # Identical indices for the same uniforms. (filterpy's multinomial searches with side="left",
    # ours with side="right"; they differ only if a uniform equals a cdf value exactly, which
    # random doubles do not. Ours also normalises the cdf by its total, which changes nothing
    # when the weights sum to exactly 1 and moves cdf entries by an ulp otherwise.)
    fp = getattr(fp_resampling, f"{name}_resample")
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(1, 60))
        w = random_weights(rng, n)
        u = rng.random(n)
        feed_filterpy(monkeypatch, u)
        np.testing.assert_array_equal(SCHEMES[name](w, u), fp(w))


def test_residual_matches_filterpy_where_filterpy_is_right(monkeypatch: pytest.MonkeyPatch) -> None:
    # filterpy 2.0.0's residual_resample computes the residual as `weights - num_copies` instead
    # of `N * weights - num_copies` (filterpy issue #290), so its random part cannot be matched.
    # What it gets right is matched exactly: the floor(N w_i) deterministic copies, in the same
    # order, and the consumption of uniforms, random(R) for the R remaining slots. The random
    # part is checked against filterpy's multinomial_resample on the *correct* residual weights
    # fed the same uniforms.
    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(1, 60))
        w = random_weights(rng, n)
        u = rng.random(n)
        ours = particle.residual(w, u)
        k = int(np.floor(n * w).sum())
        feed_filterpy(monkeypatch, u)
        with np.errstate(all="ignore"):  # filterpy's wrong residual may sum to zero
            theirs = fp_resampling.residual_resample(w)
        np.testing.assert_array_equal(ours[:k], theirs[:k])
        if k < n:
            rest = n * w - np.floor(n * w)
            feed_filterpy(monkeypatch, u)
            drawn = fp_resampling.multinomial_resample(rest / rest.sum())
            np.testing.assert_array_equal(ours[k:], drawn[: n - k])


def test_filterpy_residual_is_biased_and_ours_is_not(monkeypatch: pytest.MonkeyPatch) -> None:
    # Documents why residual is not compared index for index: with w = (0.4, 0.3, 0.2, 0.1),
    # filterpy's negative "residual" never lets particles 2 and 3 into the random part, so their
    # mean offspring is 0 instead of N w = (0.8, 0.4).
    w = np.array([0.4, 0.3, 0.2, 0.1])
    u = np.random.default_rng(3).random((2000, 4))
    theirs = []
    with np.errstate(all="ignore"):
        for row in u:
            feed_filterpy(monkeypatch, row)
            theirs.append(fp_resampling.residual_resample(w))
    assert offspring(np.array(theirs), 4).mean(axis=0)[2:].max() == 0.0
    ours = offspring(particle.residual(w, u), 4).mean(axis=0)
    np.testing.assert_allclose(ours, 4 * w, atol=0.05)  # about 5 standard errors


def test_weights_summing_to_one_only_up_to_rounding(monkeypatch: pytest.MonkeyPatch) -> None:
    # The known trap: filterpy's systematic loop walks past the end of a cumsum that stops short
    # of the last position, raising IndexError; ours clamps the cdf to end at exactly 1.
    w = np.array([0.5, 0.5 - 1e-12])
    u = np.array([1.0 - 1e-13, 0.5])  # last position (u + 1) / 2 > 1 - 1e-12 = sum(w)
    feed_filterpy(monkeypatch, u)
    with pytest.raises(IndexError):
        fp_resampling.systematic_resample(w)
    for name in NAMES:
        idx = SCHEMES[name](w, u)
        assert idx.min() >= 0 and idx.max() < 2
    np.testing.assert_array_equal(particle.systematic(w, u), [0, 1])


@pytest.mark.parametrize("name", NAMES)
def test_uniform_next_to_one_and_trailing_zero_weights(name: str) -> None:
    # (u + N - 1) / N rounds to exactly 1.0 for u within an ulp of 1; a position of 1.0 must not
    # select index N, nor the trailing zero-weight particle. u = 1.0 itself (outside [0, 1)) is
    # clipped the same way.
    w = np.array([0.25, 0.75, 0.0])
    for top in (np.nextafter(1.0, 0.0), 1.0):
        idx = SCHEMES[name](w, np.full(3, top))
        assert idx.min() >= 0 and idx.max() <= 1, idx


# --------------------------------------------------------------------------------------------
# Vectorisation and randomness
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [10, 200])  # 10: the batched merge; 200: the per-row loop path
@pytest.mark.parametrize("name", NAMES)
def test_batched_equals_per_row(name: str, n: int) -> None:
    rng = np.random.default_rng(5)
    w = rng.dirichlet(np.full(n, 0.3), size=(3, 4))
    w[0, 0, : n // 2] = 0.0  # a row with many zero weights
    w[0, 0] /= w[0, 0].sum()
    u = rng.random((3, 4, n))
    batched = SCHEMES[name](w, u)
    assert batched.shape == (3, 4, n) and batched.dtype == np.intp
    per_row = np.array([[SCHEMES[name](w[i, j], u[i, j]) for j in range(4)] for i in range(3)])
    np.testing.assert_array_equal(batched, per_row)
    # One weight vector shared by many rows of uniforms broadcasts the same way.
    shared = SCHEMES[name](w[1, 2], u)
    np.testing.assert_array_equal(shared[2, 3], SCHEMES[name](w[1, 2], u[2, 3]))


@pytest.mark.parametrize("name", NAMES)
def test_draws_come_only_from_the_generator_passed_in(name: str) -> None:
    w = np.broadcast_to(W10, (5, W10.size))
    # The legacy global RNG is only read here, to check that nothing drew from it.
    before = np.random.get_state()  # noqa: NPY002
    a = resample(w, name, np.random.default_rng(123))
    b = resample(w, name, np.random.default_rng(123))
    c = resample(w, name, 123)  # a seed means default_rng(seed)
    after = np.random.get_state()  # noqa: NPY002
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    assert before[0] == after[0] and before[2:] == after[2:]
    np.testing.assert_array_equal(before[1], after[1])
    # ... and the uniforms are the Generator's next draws of shape (..., N).
    u = np.random.default_rng(123).random(w.shape)
    np.testing.assert_array_equal(a, SCHEMES[name](w, u))


def test_get_scheme() -> None:
    for name, fn in SCHEMES.items():
        assert get_scheme(name) is fn
    assert get_scheme(particle.systematic) is particle.systematic  # callables pass through
    with pytest.raises(ValueError, match=r"unknown resampling scheme 'x'; choose one of"):
        get_scheme("x")
    with pytest.raises(ValueError, match="unknown resampling scheme"):
        resample(W10, "Systematic", 0)


def test_mismatched_shapes_are_rejected() -> None:
    with pytest.raises(ValueError, match="same non-empty last axis"):
        particle.systematic(W10, np.zeros(3))


# --------------------------------------------------------------------------------------------
# Log-weights, ESS, eq. (13)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "logw",
    [
        [-np.inf] * 4,  # every likelihood underflowed: the recovery rule gives uniform weights
        [-1e308] * 4,
        [1e308, -1e308, 0.0, 1.7e308],
        [-1.7e308, 1.7e308, -np.inf, 1.7e308],
        [np.inf, 0.0, np.inf, -np.inf],  # +inf shares the weight equally
        [-800.0, -801.0, -1e4, -745.5],  # each exp() underflows, their ratios do not
    ],
)
def test_normalise_extreme_log_weights(logw: list[float]) -> None:
    out = normalise_log_weights(logw)
    w = np.exp(out)
    assert not np.isnan(out).any() and np.isfinite(w).all()
    assert w.sum() == pytest.approx(1.0, abs=1e-12)


def test_normalise_values_and_recovery() -> None:
    np.testing.assert_allclose(np.exp(normalise_log_weights([-np.inf] * 4)), 0.25)
    np.testing.assert_allclose(np.exp(normalise_log_weights([np.inf, 0, np.inf])), [0.5, 0, 0.5])
    lw = np.log([1.0, 3.0]) - 900.0
    np.testing.assert_allclose(np.exp(normalise_log_weights(lw)), [0.25, 0.75])
    # Per run: a dead run recovers while its neighbour is normalised as usual.
    out = np.exp(normalise_log_weights([[-np.inf, -np.inf], [0.0, np.log(3.0)]]))
    np.testing.assert_allclose(out, [[0.5, 0.5], [0.25, 0.75]])
    with pytest.raises(ValueError, match="NaN"):
        normalise_log_weights([0.0, np.nan])


def test_log_likelihood_update() -> None:
    rng = np.random.default_rng(0)
    logw, loglik = rng.normal(size=(2, 3, 6))
    np.testing.assert_allclose(
        log_likelihood_update(logw, loglik), normalise_log_weights(logw + loglik)
    )
    # A zero-weight particle stays at zero weight even where its likelihood is infinite.
    out = log_likelihood_update([-np.inf, 0.0, 0.0], [np.inf, 0.0, 0.0])
    np.testing.assert_allclose(np.exp(out), [0.0, 0.5, 0.5])
    # Every likelihood zero: the recovery rule.
    np.testing.assert_allclose(np.exp(log_likelihood_update([0.0, -5.0], [-np.inf] * 2)), 0.5)


def test_ess() -> None:
    assert ess(np.zeros(7)) == pytest.approx(7.0, rel=1e-12)
    assert ess([0.0, -np.inf, -np.inf]) == 1.0
    assert ess([0.0, 0.0, -np.inf, -np.inf]) == pytest.approx(2.0)
    # Unnormalised, batched: ESS is invariant to a constant shift of the log-weights.
    lw = np.random.default_rng(1).normal(size=(4, 9))
    np.testing.assert_allclose(ess(lw + 1000.0), ess(lw))
    w = np.exp(normalise_log_weights(lw))
    np.testing.assert_allclose(ess(lw), 1.0 / (w**2).sum(axis=-1))


def test_weighted_mean_and_cov() -> None:
    rng = np.random.default_rng(2)
    x = rng.normal(size=(2, 3, 50, 4))
    lw = rng.normal(size=(2, 3, 50)) - 500.0  # unnormalised
    w = np.exp(normalise_log_weights(lw))
    mean, cov = weighted_mean(x, lw), weighted_cov(x, lw)
    assert mean.shape == (2, 3, 4) and cov.shape == (2, 3, 4, 4)
    for i in range(2):
        for j in range(3):
            np.testing.assert_allclose(mean[i, j], np.average(x[i, j], axis=0, weights=w[i, j]))
            expected = np.cov(x[i, j], rowvar=False, aweights=w[i, j], bias=True)
            np.testing.assert_allclose(cov[i, j], expected, atol=1e-12)


# --------------------------------------------------------------------------------------------
# ESS-triggered resampling
# --------------------------------------------------------------------------------------------


def test_resample_if_needed_only_resamples_runs_below_threshold() -> None:
    n, d = 8, 2
    rng = np.random.default_rng(4)
    x = rng.normal(size=(3, n, d))
    logw = np.stack(
        [
            np.zeros(n),  # ESS = N: kept
            np.log(np.r_[0.93, np.full(n - 1, 0.01)]),  # ESS about 1.2: resampled
            np.log(np.r_[np.full(n // 2, 0.2), np.full(n // 2, 0.05)]),  # ESS = 0.735 N: kept
        ]
    )
    u = rng.random((3, n))
    x_before, logw_before = x.copy(), logw.copy()
    new_x, new_logw, mask = resample_if_needed(x, logw, u, "systematic", 0.5)
    np.testing.assert_array_equal(mask, [False, True, False])
    np.testing.assert_array_equal(x, x_before)  # inputs untouched
    np.testing.assert_array_equal(logw, logw_before)
    np.testing.assert_array_equal(new_x[[0, 2]], x[[0, 2]])
    np.testing.assert_allclose(new_logw[[0, 2]], normalise_log_weights(logw[[0, 2]]))
    idx = particle.systematic(np.exp(normalise_log_weights(logw[1])), u[1])
    np.testing.assert_array_equal(new_x[1], x[1][idx])
    np.testing.assert_allclose(new_logw[1], -np.log(n))

    # threshold 1.0 means always, even for uniform weights.
    _, _, mask = resample_if_needed(x, logw, u, "residual", 1.0)
    assert mask.all()
    # A single run (no leading axes) works too.
    one_x, _, one_mask = resample_if_needed(x[1], logw[1], u[1], "systematic", 0.5)
    assert one_mask.shape == () and one_mask
    np.testing.assert_array_equal(one_x, new_x[1])
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ValueError, match="threshold"):
            resample_if_needed(x, logw, u, "systematic", bad)


def test_bootstrap_filter_conjugate_step() -> None:
    # Prior N(0, 1), z = 1 with unit measurement variance: posterior N(0.5, 0.5). Two runs.
    rng = np.random.default_rng(9)
    n = 40_000
    prior = rng.normal(size=(2, n, 1))
    pf = BootstrapFilter(prior, scheme="stratified", threshold=0.5)
    assert pf.n_particles == n and pf.logw.shape == (2, n)
    pf.predict(lambda x: x)  # identity transition: the prior is the proposal
    pf.update(lambda x: -0.5 * (1.0 - x[..., 0]) ** 2)
    np.testing.assert_allclose(pf.mean()[..., 0], 0.5, atol=0.02)
    np.testing.assert_allclose(pf.cov()[..., 0, 0], 0.5, atol=0.02)
    # Theory: ESS / N = E[l]^2 / E[l^2] = 0.5507^2 / 0.4137 = 0.733 for this likelihood l.
    np.testing.assert_allclose(pf.ess() / n, 0.733, atol=0.01)
    assert not pf.resample(rng.random((2, n))).any()  # 0.733 N is above 0.5 N
    pf = BootstrapFilter(prior, threshold=0.9)
    pf.update(-0.5 * (1.0 - prior[..., 0]) ** 2)  # an array works as well as a callable
    mean_before = pf.mean()
    assert pf.resample(rng.random((2, n))).all()  # 0.733 N is below 0.9 N
    np.testing.assert_allclose(pf.logw, -np.log(n))
    np.testing.assert_allclose(pf.mean(), mean_before, atol=0.02)
    with pytest.raises(ValueError, match="shape"):
        pf.predict(lambda x: x[..., :1, :])


# --------------------------------------------------------------------------------------------
# Properties on random weights and uniforms
# --------------------------------------------------------------------------------------------

# Weights: nonnegative, some exactly zero, some tiny; uniforms anywhere in [0, 1), including 0
# and the largest double below 1.
_weight = st.one_of(st.just(0.0), st.floats(0.0, 1.0), st.floats(1e-300, 1e-10))
_uniform = st.floats(0.0, 1.0, exclude_max=True)


@st.composite
def weights_and_uniforms(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    n = draw(st.integers(1, 40))
    w = draw(arrays(np.float64, n, elements=_weight))
    if not w.sum() > 0.0:
        w[draw(st.integers(0, n - 1))] = 1.0
    u = draw(arrays(np.float64, n, elements=_uniform))
    return w / w.sum(), u


# Rounding allowance: the floor/ceil bounds below hold exactly in exact arithmetic; cumulative
# sums are only exact to about N ulps, so where N w_i is within rounding of an integer a count
# may land on the other side of it.
EPS = 1e-9


@settings(max_examples=300, deadline=None)
@given(weights_and_uniforms())
def test_properties_of_every_scheme(wu: tuple[np.ndarray, np.ndarray]) -> None:
    w, u = wu
    n = w.size
    for name, scheme in SCHEMES.items():
        idx = scheme(w, u)
        assert idx.shape == (n,) and idx.dtype == np.intp, name
        assert idx.min() >= 0 and idx.max() < n, name
        counts = np.bincount(idx, minlength=n)
        assert counts.sum() == n, name
        assert np.all(counts[w == 0.0] == 0), name  # a zero-weight particle is never chosen
        # The batched path (a leading axis of 2 rows) gives the same answer.
        np.testing.assert_array_equal(scheme(np.stack([w, w]), np.stack([u, u]))[1], idx)

    nw = n * w
    sys_counts = np.bincount(particle.systematic(w, u), minlength=n)
    # Systematic: each count is floor(N w_i) or ceil(N w_i), i.e. |count - N w_i| < 1.
    assert np.all(sys_counts >= np.floor(nw - EPS)) and np.all(sys_counts <= np.ceil(nw + EPS))
    assert np.all(np.diff(particle.systematic(w, u)) >= 0)
    # Stratified: the interval of particle i may catch one stratum more or less at each end,
    # so |count - N w_i| < 2 (floor - 1 .. ceil + 1).
    str_counts = np.bincount(particle.stratified(w, u), minlength=n)
    assert np.all(str_counts >= np.floor(nw - EPS) - 1)
    assert np.all(str_counts <= np.ceil(nw + EPS) + 1)
    # Residual: at least the floor(N w_i) deterministic copies (exact: the same floor), and at
    # most those plus the R random draws.
    res_counts = np.bincount(particle.residual(w, u), minlength=n)
    copies = np.floor(nw)
    assert np.all(res_counts >= copies)
    assert np.all(res_counts <= copies + (n - copies.sum()))


@settings(max_examples=200, deadline=None)
@given(
    arrays(
        np.float64,
        st.integers(1, 30),
        elements=st.one_of(st.floats(-1e308, 1e308), st.just(-np.inf)),
    )
)
def test_normalise_never_returns_nan(logw: np.ndarray) -> None:
    out = normalise_log_weights(logw)
    assert not np.isnan(out).any()
    assert np.exp(out).sum() == pytest.approx(1.0, abs=1e-12)
    assert 1.0 - 1e-9 <= ess(logw) <= logw.size * (1 + 1e-9)
