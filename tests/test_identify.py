"""Tests of aptrack.identify: the regression of eq. (5)-(6) and its solution, eq. (9)-(10).

Clean series of the model are generated here from scipy.linalg.expm of the augmented matrix, not
from aptrack.model, so that the two modules are tested independently.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.lib.stride_tricks import sliding_window_view
from scipy.linalg import expm

from aptrack.identify import ForgettingRLS, regressor_row, regressors, weighted_least_squares

EPS = np.finfo(float).eps


def augmented(a: float, b: float) -> np.ndarray:
    """[[A, B b], [0, 0]] of eq. (2): the state (x1, x2, x3, 1)."""
    M = np.zeros((4, 4))
    M[0, 1] = M[1, 2] = 1.0
    M[2, 2] = a
    M[2, 3] = b
    return M


def model_series(a: float, b: float, h: float, n: int, x0: tuple[float, float, float]):
    """Noiseless angle samples x1(k h), k = 0 ... n-1, of eq. (2), and the final state."""
    t = np.arange(n) * h
    X = expm(augmented(a, b)[None] * t[:, None, None]) @ np.r_[x0, 1.0]
    return X[:, 0], X[-1, :3]


def switching_series(p1, p2, h: float, n1: int, n2: int, x0) -> np.ndarray:
    """Samples 0 ... n1 under (a, b) = p1, then up to n1 + n2 - 1 under p2, state continuous."""
    x_first, state = model_series(*p1, h, n1 + 1, x0)
    x_second, _ = model_series(*p2, h, n2, tuple(state))
    return np.r_[x_first, x_second[1:]]


def kappa(z: float) -> float:
    """Exact factor of clean-data least squares, (a', b') = kappa(a h) (a, b) (module Notes)."""
    if z == 0:
        return 1.0
    # The stencil's coefficients sum to zero, so it may act on e^(d z) - 1: no 1 - 1 cancellation.
    p = np.expm1(3 * z) - 2 * np.expm1(z) + 9 * np.expm1(-z) - 4 * np.expm1(-2 * z)
    return float(p / (8 * z * 4 * np.sinh(z / 2) ** 2))


def scaled_rows(x: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows divided by 8h^3, so lambda = (~x'', 1): the same v, well scaled for RLS."""
    phi, lam = regressors(x, h)
    return phi / (8 * h**3), lam / (8 * h**3)


def wls_reference(phi, lam, forgetting, valid=None) -> np.ndarray:
    """Eq. (10) literally, through the normal equations, for well-conditioned test data."""
    m = phi.shape[-1] - 1
    w = forgetting ** (m - np.arange(m + 1.0))
    if valid is not None:
        w = np.where(valid, w, 0.0)
        phi = np.where(valid, phi, 0.0)
        lam = np.where(valid[:, None], lam, 0.0)
    return np.linalg.solve(lam.T @ (w[:, None] * lam), lam.T @ (w * phi))


# ---------------------------------------------------------------------------------------------
# regressors, eq. (5)-(6)


@pytest.mark.parametrize("h", [0.01, 0.1, 1.0])
def test_phi_annihilates_quadratics_and_measures_the_third_derivative(h: float) -> None:
    t = np.arange(40) * h
    for x in (np.full_like(t, 3.0), 2.0 - 0.5 * t, 1.0 + t - 0.7 * t**2):
        phi, _ = regressors(x, h)
        assert np.all(np.abs(phi) <= 20 * EPS * np.abs(x).max())
    # Rounding: Phi sums 19 |x| worth of samples, so its error is about 20 eps max|x|;
    # lambda1's is about 8h * 4 eps max|x|.
    phi, lam = regressors(t**3, h)
    np.testing.assert_allclose(phi, 48 * h**3, rtol=20 * EPS * t[-1] ** 3 / (48 * h**3))
    np.testing.assert_array_equal(lam[:, 1], 8 * h**3)
    _, lam = regressors(t**2, h)
    np.testing.assert_allclose(lam[:, 0], 16 * h**3, rtol=32 * h * EPS * t[-1] ** 2 / (16 * h**3))


def test_stencil_moments() -> None:
    # Around t_c = t(k-2): Phi = 8h^3 x''' + h^4 x'''' + 3h^5 x^(5) + ..., and
    # lambda1 = 8h^3 x'' + (2/3) h^5 x'''' + ...; both exact for x = t^4 (the series stops).
    h = 0.5
    t = np.arange(30) * h
    phi, lam = regressors(t**4, h)
    t_c = t[2:-3]
    np.testing.assert_allclose(phi, 8 * h**3 * 24 * t_c + 24 * h**4, rtol=1e-12)
    np.testing.assert_allclose(lam[:, 0], 8 * h**3 * 12 * t_c**2 + 16 * h**5, rtol=1e-12)


def test_regressor_shapes_and_leading_axes() -> None:
    rng = np.random.default_rng(0)
    x = rng.standard_normal((2, 3, 20))
    phi, lam = regressors(x, 0.02)
    assert phi.shape == (2, 3, 15)
    assert lam.shape == (2, 3, 15, 2)
    phi_1, lam_1 = regressors(x[1, 2], 0.02)
    np.testing.assert_array_equal(phi[1, 2], phi_1)
    np.testing.assert_array_equal(lam[1, 2], lam_1)
    phi, lam = regressors(x[..., :5], 0.02)
    assert phi.shape == (2, 3, 0)
    assert lam.shape == (2, 3, 0, 2)


def test_regressor_row_equals_regressors() -> None:
    rng = np.random.default_rng(1)
    h = 0.02
    x = np.cumsum(rng.standard_normal((4, 60)), axis=-1)
    phi, lam = regressors(x, h)
    windows = sliding_window_view(x, 6, axis=-1)
    phi_row, lam_row = regressor_row(windows, h)
    np.testing.assert_array_equal(phi_row, phi)
    np.testing.assert_array_equal(lam_row, lam)
    for k in (4, 30, 58):
        p, lk = regressor_row(x[0, k - 4 : k + 2], h)
        assert p == phi[0, k - 4]
        np.testing.assert_array_equal(lk, lam[0, k - 4])
    with pytest.raises(ValueError, match="6 samples"):
        regressor_row(x[0, :5], h)


def test_nan_propagates_to_the_rows_that_use_it() -> None:
    x = np.linspace(0.0, 1.0, 30) ** 3
    i = 15
    x[i] = np.nan
    phi, lam = regressors(x, 0.05)
    # Row j (k = j + 4) uses samples j ... j + 5, except x(k) = sample j + 4 (coefficient 0).
    uses = {i - d for d in (0, 1, 2, 3, 5)}
    for j in range(phi.size):
        assert np.isnan(phi[j]) == (j in uses)
        assert np.isnan(lam[j, 0]) == (j in {i - 1, i - 2, i - 3})
    assert np.all(np.isfinite(lam[:, 1]))


# ---------------------------------------------------------------------------------------------
# weighted_least_squares, eq. (9)-(10), on clean data of the model

CLEAN_CASES = [(-0.5, 0.2), (0.0, 0.3), (0.4, -0.1), (-3.0, 1.0), (2.0, 0.5)]


def test_kappa_expansion() -> None:
    # kappa(z) = 1 + z/8 + 7 z^2/24 + 7 z^3/96 + O(z^4), from the stencil moments.
    for z in (-0.1, -0.05, 0.05, 0.1):
        assert abs(kappa(z) - (1 + z / 8 + 7 * z**2 / 24 + 7 * z**3 / 96)) <= z**4


@pytest.mark.parametrize("h", [0.01, 0.05])
@pytest.mark.parametrize(("a", "b"), CLEAN_CASES)
def test_batch_on_clean_data_returns_kappa_times_parameters(a: float, b: float, h: float) -> None:
    # Acceleration starts at 1, far from its equilibrium -b/a: the transient makes lambda1 vary,
    # so a and b are separately identifiable. 5 s of data.
    x, _ = model_series(a, b, h, round(5.0 / h) + 1, (0.0, 0.0, 1.0))
    phi, lam = regressors(x, h)
    v = weighted_least_squares(phi, lam, forgetting=1.0)
    p = np.array([a, b])
    z = a * h

    def err(target: np.ndarray) -> float:
        return float(np.linalg.norm(v - target) / np.linalg.norm(p))

    # Exact relation: limited by rounding only. The samples carry about eps |x| of error, and
    # Phi ~ 8h^3 x''' amplifies it by |x| / (8h^3 |x'''|), up to 1e-9 here (|x| up to 7e3).
    assert err(kappa(z) * p) <= 1e-7
    # First order (identify.py's Notes): (a, b) (1 + a h / 8), not divided by it, with the
    # next-order term 7 z^2 / 24 (1 + O(z)) as the tolerance.
    assert err((1 + z / 8) * p) <= 7 / 24 * z**2 * (1 + abs(z)) + 1e-7
    if a != 0:
        # ... and not (a, b) / (1 + a h / 8): that differs by about |z| / 4.
        assert err(p / (1 + z / 8)) >= 0.2 * abs(z)


def test_alpha_cancels_and_forgetting_matters() -> None:
    rng = np.random.default_rng(2)
    phi = rng.standard_normal(50)
    lam = np.c_[rng.standard_normal(50), np.ones(50)]
    v1 = weighted_least_squares(phi, lam, 0.9)
    np.testing.assert_allclose(weighted_least_squares(phi, lam, 0.9, alpha=37.0), v1, rtol=1e-13)
    np.testing.assert_allclose(v1, wls_reference(phi, lam, 0.9), rtol=1e-12)
    np.testing.assert_allclose(
        weighted_least_squares(phi, lam, 1.0), np.linalg.lstsq(lam, phi, rcond=None)[0], rtol=1e-12
    )
    assert not np.allclose(v1, weighted_least_squares(phi, lam, 1.0))


def test_wls_leading_axes() -> None:
    rng = np.random.default_rng(3)
    phi = rng.standard_normal((3, 2, 40))
    lam = np.concatenate([rng.standard_normal((3, 2, 40, 1)), np.ones((3, 2, 40, 1))], axis=-1)
    v = weighted_least_squares(phi, lam, 0.95)
    assert v.shape == (3, 2, 2)
    for i in range(3):
        for j in range(2):
            np.testing.assert_allclose(v[i, j], wls_reference(phi[i, j], lam[i, j], 0.95), 1e-12)


def test_wls_skips_nan_rows_but_keeps_their_age() -> None:
    rng = np.random.default_rng(4)
    phi = rng.standard_normal(30)
    lam = np.c_[rng.standard_normal(30), np.ones(30)]
    phi[[3, 17]] = np.nan
    lam[25, 0] = np.nan
    valid = np.isfinite(phi) & np.isfinite(lam).all(axis=1)
    v = weighted_least_squares(phi, lam, 0.9)
    np.testing.assert_allclose(v, wls_reference(phi, lam, 0.9, valid), rtol=1e-12)
    # With r = 1 ages do not matter: the same as dropping the rows.
    np.testing.assert_allclose(
        weighted_least_squares(phi, lam, 1.0),
        np.linalg.lstsq(lam[valid], phi[valid], rcond=None)[0],
        rtol=1e-12,
    )


def test_wls_undetermined_gives_nan() -> None:
    phi = np.array([1.0, 2.0, 3.0])
    collinear = np.array([[2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    assert np.all(np.isnan(weighted_least_squares(phi, collinear, 0.9)))
    assert np.all(np.isnan(weighted_least_squares(phi[:1], collinear[:1], 0.9)))
    zero_column = np.c_[np.zeros(3), np.ones(3)]
    assert np.all(np.isnan(weighted_least_squares(phi, zero_column, 0.9)))


@pytest.mark.parametrize("forgetting", [0.0, -0.5, 1.01, np.nan])
def test_bad_forgetting_raises(forgetting: float) -> None:
    phi, lam = np.zeros(10), np.ones((10, 2))
    with pytest.raises(ValueError, match="forgetting"):
        weighted_least_squares(phi, lam, forgetting)
    with pytest.raises(ValueError, match="forgetting"):
        ForgettingRLS(forgetting)


@pytest.mark.parametrize("alpha", [0.0, -1.0, np.nan])
def test_bad_alpha_raises(alpha: float) -> None:
    with pytest.raises(ValueError, match="alpha"):
        weighted_least_squares(np.zeros(10), np.ones((10, 2)), 0.9, alpha=alpha)


def test_errors_in_variables_bias_on_white_noise() -> None:
    # identify.py's Notes: on pure white noise,
    # a -> cov(Phi, lambda1) / var(lambda1) = 120 h / (384 h^2).
    h, s = 0.02, 2e-4
    rng = np.random.default_rng(20150110)
    x = s * rng.standard_normal(200_000)
    phi, lam = regressors(x, h)
    a, _ = weighted_least_squares(phi, lam, 1.0)
    assert a == pytest.approx(5 / (16 * h), rel=0.02)
    # The same with a smooth signal added: the bias does not depend on it.
    t = np.arange(x.size) * h
    phi, lam = regressors(x + 0.01 * np.sin(0.3 * t), h)
    a, _ = weighted_least_squares(phi, lam, 1.0)
    assert a == pytest.approx(5 / (16 * h), rel=0.02)


# ---------------------------------------------------------------------------------------------
# ForgettingRLS, the recursive form


@pytest.mark.parametrize("forgetting", [1.0, 0.99, 0.95])
def test_rls_ends_at_the_batch_answer(forgetting: float) -> None:
    h = 0.02
    x, _ = model_series(-0.5, 0.2, h, 600, (0.1, 0.2, 2.0))
    x = x + 1e-6 * np.random.default_rng(5).standard_normal(x.size)
    phi, lam = scaled_rows(x, h)
    m = phi.size - 1
    w = forgetting ** (m - np.arange(m + 1.0))
    inverse_information = np.linalg.inv(lam.T @ (w[:, None] * lam))
    # The prior's pull is r^(m+1) P0^-1 against lambda^T W lambda, i.e. about 1/1e9 here; P0 much
    # larger still (1e12 x) loses about eps * 1e12 = 1e-4 of P to cancellation in the first
    # updates and about 1e-7 of the answer, so 1e9 is near the best achievable.
    prior_cov = 1e9 * np.linalg.norm(inverse_information, 2)
    rls = ForgettingRLS(forgetting, prior_cov=prior_cov)
    for j in range(m + 1):
        theta = rls.update(phi[j], lam[j])
    v = weighted_least_squares(phi, lam, forgetting)
    assert np.linalg.norm(theta - v) <= 1e-8 * np.linalg.norm(v)
    np.testing.assert_allclose(rls.theta, theta)
    np.testing.assert_allclose(rls.P, inverse_information, rtol=1e-6)


def test_rls_follows_a_parameter_step() -> None:
    # Singer-like motion, then constant jerk; 300 rows (6 s at h = 0.02 s) of each.
    # Criterion: after the first row that lies wholly after the switch, the norm-wise relative
    # error against the new kappa-scaled parameters falls below 1 % within 10 memory lengths
    # 1/(1-r) and stays there, and it keeps shrinking at the forgetting rate: from 1 % to 0.01 %
    # takes about ln(100) / (1 - r) = 4.6 memory lengths (between 3.5 and 6 accepted). Without
    # forgetting (r = 1) the estimate is still more than 10 % off at the end.
    # The offset at the switch (about 100 x the final error at 1 memory length) comes from the old
    # rows' inconsistency against the weak excitation of the new ones; it is what makes the 1 %
    # mark take ~9 memory lengths rather than ~5.
    h, n1, n2 = 0.02, 300, 300
    new = (0.0, 0.3)
    x = switching_series((-0.5, 0.2), new, h, n1, n2, (0.1, 0.2, 1.0))
    phi, lam = scaled_rows(x, h)
    target = kappa(new[0] * h) * np.array(new)
    first_clean = n1  # row j uses samples j ... j + 5; sample n1 is the switch

    def error_history(forgetting: float) -> np.ndarray:
        rls = ForgettingRLS(forgetting, prior_cov=1e6)
        theta = np.array([rls.update(phi[j], lam[j]) for j in range(phi.size)])
        return np.linalg.norm(theta - target, axis=1)[first_clean:] / np.linalg.norm(target)

    for forgetting in (0.9, 0.95):
        memory = 1 / (1 - forgetting)
        err = error_history(forgetting)

        def settled(tol: float, err: np.ndarray = err) -> int:
            above = np.nonzero(err > tol)[0]
            return int(above.max()) + 1 if above.size else 0

        assert settled(1e-2) <= 10 * memory
        assert 3.5 * memory <= settled(1e-4) - settled(1e-2) <= 6 * memory
    assert error_history(1.0)[-1] > 0.1


# Rows carrying no information in some direction: lambda = (0, 1) (a never excited),
# lambda = (0, 0) (no regressor at all), lambda = (2, 1) (a and b collinear, as once the
# acceleration has settled).
UNEXCITED_LAM = np.array([[0.0, 1.0], [0.0, 0.0], [2.0, 1.0]])
UNEXCITED_PHI = np.array([1.0, 0.0, 3.0])


def test_rls_winds_up_without_the_guard() -> None:
    # P grows like r^-k along the unexcited direction: past 1e10 within a few hundred rows at
    # r = 0.95 and to inf (then NaN) within about 14 000. This is the failure the guard prevents.
    rls = ForgettingRLS(0.95, prior_cov=1.0, shape=(3,))
    blew_up = np.zeros(3, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(100_000):
            rls.update(UNEXCITED_PHI, UNEXCITED_LAM)
            P = rls.P
            blew_up |= ~np.isfinite(P).all(axis=(-2, -1)) | (np.abs(P).max(axis=(-2, -1)) > 1e10)
            if blew_up.all():
                break
    assert blew_up.all()


@pytest.mark.parametrize("guard", ["eigenvalue", "trace"])
def test_rls_guard_bounds_the_covariance(guard: str) -> None:
    max_cov = 1e4
    rls = ForgettingRLS(0.95, prior_cov=1.0, max_cov=max_cov, shape=(3,), guard=guard)
    rows = 100_000
    history = np.empty((rows, 3, 2, 2))
    for k in range(rows):
        theta = rls.update(UNEXCITED_PHI, UNEXCITED_LAM)
        history[k] = rls.P
    assert np.isfinite(history).all()
    worst_trace = np.trace(history, axis1=-2, axis2=-1).max()
    worst_eigenvalue = np.linalg.eigvalsh(history).max()
    assert np.isfinite(theta).all()
    if guard == "trace":
        assert worst_trace <= max_cov * (1 + 1e-12)
    else:
        # P <= max_cov I, hence trace(P) <= 2 max_cov.
        assert worst_eigenvalue <= max_cov * (1 + 1e-12)
        assert worst_trace <= 2 * max_cov * (1 + 1e-12)
    # The excited combinations are identified all the same.
    np.testing.assert_allclose(theta[0, 1], 1.0, rtol=1e-6)
    np.testing.assert_allclose(UNEXCITED_LAM[2] @ theta[2], 3.0, rtol=1e-6)


def test_eigenvalue_guard_keeps_forgetting_trace_guard_does_not() -> None:
    # After 20 000 rows without excitation of a, b (the excited direction) steps from 1 to 2.
    # With the eigenvalue cap the error decays like r^k, as without any guard; trace scaling
    # has shrunk the excited direction's variance like 1/k, and the estimate barely moves.
    r, lam = 0.95, np.array([0.0, 1.0])
    errors = {}
    for guard in ("eigenvalue", "trace"):
        rls = ForgettingRLS(r, prior_cov=1.0, max_cov=1e4, guard=guard)
        for _ in range(20_000):
            rls.update(1.0, lam)
        for _ in range(60):
            theta = rls.update(2.0, lam)
        errors[guard] = abs(theta[1] - 2.0)
    assert errors["eigenvalue"] == pytest.approx(r**60, rel=1e-3)
    assert errors["trace"] > 0.99


def test_rls_guard_options() -> None:
    assert ForgettingRLS(0.9, max_cov=np.inf).max_cov is None
    assert ForgettingRLS(0.9, max_cov=None).max_cov is None
    with pytest.raises(ValueError, match="max_cov"):
        ForgettingRLS(0.9, max_cov=-1.0)
    with pytest.raises(ValueError, match="'bogus'"):
        ForgettingRLS(0.9, max_cov=1.0, guard="bogus")


def test_vectorised_rls_equals_scalar_runs() -> None:
    h = 0.02
    cases = [(-0.5, 0.2), (0.0, 0.3), (0.4, -0.1), (-3.0, 1.0), (1.0, 0.0)]
    rows = [scaled_rows(model_series(a, b, h, 200, (0.0, 0.1, 1.0))[0], h) for a, b in cases]
    phi = np.stack([r[0] for r in rows])
    lam = np.stack([r[1] for r in rows])
    prior = np.array([[0.0, 0.0], [1.0, -1.0], [0.5, 0.5], [0.0, 2.0], [-1.0, 0.0]])
    batch = ForgettingRLS(0.97, prior=prior, prior_cov=1e4, max_cov=1e3, shape=(5,))
    singles = [ForgettingRLS(0.97, prior=prior[i], prior_cov=1e4, max_cov=1e3) for i in range(5)]
    for j in range(phi.shape[1]):
        theta = batch.update(phi[:, j], lam[:, j])
        for i, single in enumerate(singles):
            np.testing.assert_allclose(theta[i], single.update(phi[i, j], lam[i, j]), rtol=1e-14)
    for i, single in enumerate(singles):
        np.testing.assert_allclose(batch.P[i], single.P, rtol=1e-13, atol=1e-300)


def test_rls_skips_nan_rows() -> None:
    rng = np.random.default_rng(6)
    phi = rng.standard_normal((2, 40))
    lam = np.concatenate([rng.standard_normal((2, 40, 1)), np.ones((2, 40, 1))], axis=-1)
    gap_phi, gap_lam = phi.copy(), lam.copy()
    gap_phi[0, 10] = np.nan  # run 0 misses row 10 ...
    gap_lam[1, 20, 0] = np.nan  # ... run 1 misses row 20
    rls = ForgettingRLS(0.9, shape=(2,))
    for j in range(40):
        before_theta, before_P = rls.theta, rls.P
        rls.update(gap_phi[:, j], gap_lam[:, j])
        if j == 10:
            np.testing.assert_array_equal(rls.theta[0], before_theta[0])
            np.testing.assert_array_equal(rls.P[0], before_P[0])
    # Skipping a row is the same as never having been given it (no forgetting over the gap).
    for run, missing in ((0, 10), (1, 20)):
        single = ForgettingRLS(0.9)
        for j in range(40):
            if j != missing:
                single.update(phi[run, j], lam[run, j])
        np.testing.assert_allclose(rls.theta[run], single.theta, rtol=1e-13)
        np.testing.assert_allclose(rls.P[run], single.P, rtol=1e-13)


def test_rls_prior_and_properties() -> None:
    rls = ForgettingRLS(0.9, prior=(1.0, 2.0), prior_cov=[[2.0, 0.5], [0.5, 1.0]], shape=(3,))
    assert rls.theta.shape == (3, 2)
    assert rls.P.shape == (3, 2, 2)
    np.testing.assert_array_equal(rls.theta, [[1.0, 2.0]] * 3)
    rls.theta[0, 0] = 99.0  # a copy: the estimator is not changed through it
    assert rls.theta[0, 0] == 1.0
    with pytest.raises(ValueError, match="prior_cov"):
        ForgettingRLS(0.9, prior_cov=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(ValueError, match="prior_cov"):
        ForgettingRLS(0.9, prior_cov=0.0)


def test_instrumental_variables_recover_clean_parameters():
    from aptrack.identify import ForgettingIV, regressors

    a, b, h = -0.5, 0.2, 0.05
    x = _iv_clean_series(a, b, h, 400)
    phi, lam = regressors(x, h)
    scale = 1.0 / (8.0 * h**3)
    iv = ForgettingIV(0.99, prior_cov=1e6)
    for k in range(6, phi.size):
        theta = iv.update(phi[k] * scale, lam[k] * scale, lam[k - 6] * scale)
    z = a * h
    kappa = 1 + z / 8 + 7 * z**2 / 24
    np.testing.assert_allclose(theta, [kappa * a, kappa * b], rtol=1e-4)


def test_recursive_iv_ends_at_the_batch_iv_estimate():
    from aptrack.identify import ForgettingIV, regressors

    h = 0.05
    x = _iv_clean_series(-0.5, 0.2, h, 300, x3=5.0)
    rng = np.random.default_rng(3)
    phi, lam = regressors(x + 1e-4 * rng.standard_normal(x.size), h)
    scale = 1.0 / (8.0 * h**3)
    phi, lam = phi * scale, lam * scale
    iv = ForgettingIV(1.0, prior_cov=1e12)
    for k in range(6, phi.size):
        theta = iv.update(phi[k], lam[k], lam[k - 6])
    zeta, lam_now = lam[:-6], lam[6:]
    batch = np.linalg.solve(zeta.T @ lam_now, zeta.T @ phi[6:])
    # The unsymmetric IV recursion loses a few more digits than RLS does: 1e-4, not 1e-8.
    np.testing.assert_allclose(theta, batch, rtol=1e-4)


def _iv_clean_series(a, b, h, n, x3=2.0):
    from scipy.linalg import expm

    aug = np.zeros((4, 4))
    aug[0, 1] = aug[1, 2] = 1.0
    aug[2, 2], aug[2, 3] = a, b
    step = expm(aug * h)
    out = np.empty(n)
    s = np.array([0.0, 0.0, x3, 1.0])
    for k in range(n):
        out[k] = s[0]
        s = step @ s
    return out
