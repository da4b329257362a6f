"""Tests of aptrack.model: eq. (2), its exact discretization and its process noise.

References are independent of the module: scipy.linalg.expm of the augmented matrix,
python-control's c2d, scipy.integrate.quad_vec, and exact rational arithmetic (fractions) for the
phi functions near the series/closed-form crossover.
"""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction
from math import factorial

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec
from scipy.linalg import expm

from aptrack import model

A_GRID = (-50.0, -1.0, -1e-3, -1e-9, -1e-12, 0.0, 1e-12, 1e-6, 0.5, 5.0, 20.0)
B_GRID = (0.0, 0.2, -3.0)
H_GRID = (1e-4, 0.02, 1.0)
GRID = list(itertools.product(A_GRID, B_GRID, H_GRID))


def continuous(a: float) -> np.ndarray:
    return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, a]])


def expm_reference(a: float, b: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretization from the augmented matrix [[A, B b], [0, 0]] h."""
    M = np.zeros((4, 4))
    M[:3, :3] = continuous(a)
    M[2, 3] = b
    E = expm(M * h)
    return E[:3, :3], E[:3, 3]


def rel_err(x: np.ndarray, ref: np.ndarray, floor: float = 1e-300) -> float:
    return float(np.linalg.norm(x - ref) / max(np.linalg.norm(ref), floor))


def exact_phi(k: int, z: float, terms: int = 80) -> float:
    """phi_k(z) = sum_j z^j / (j + k)! in exact rational arithmetic (z is taken exactly)."""
    zf = Fraction(z)
    return float(sum(zf**j / factorial(j + k) for j in range(terms)))


@functools.cache
def cov_coefficient(m: int, n: int, j: int) -> Fraction:
    c = sum(Fraction(1, factorial(p + m) * factorial(j - p + n)) for p in range(j + 1))
    return c / (m + n + j + 1)


def exact_cov_unit(m: int, n: int, z: float, terms: int = 100) -> float:
    """int_0^1 t^(m+n) phi_m(z t) phi_n(z t) dt (phi_0 = exp) by its exact Taylor series."""
    zf = Fraction(z)
    return float(sum(cov_coefficient(m, n, j) * zf**j for j in range(terms)))


# ---------------------------------------------------------------------------------------------
# discretize


@pytest.mark.parametrize(("a", "b", "h"), GRID)
def test_discretize_matches_expm_of_augmented_matrix(a: float, b: float, h: float) -> None:
    F, u = model.discretize(a, b, h)
    F_ref, u_ref = expm_reference(a, b, h)
    assert F.shape == (3, 3)
    assert u.shape == (3,)
    assert rel_err(F, F_ref) <= 1e-10
    assert rel_err(u, u_ref) <= 1e-10


@pytest.mark.parametrize(("a", "b", "h"), GRID)
def test_discretize_matches_control_c2d(a: float, b: float, h: float) -> None:
    sys = control.ss(continuous(a), np.array([[0.0], [0.0], [1.0]]), np.eye(3), np.zeros((3, 1)))
    sysd = control.c2d(sys, h, "zoh")
    F, u = model.discretize(a, b, h)
    assert rel_err(F, np.asarray(sysd.A)) <= 1e-10
    assert rel_err(u, np.asarray(sysd.B)[:, 0] * b) <= 1e-10


def test_discretize_closed_form_at_zero() -> None:
    h = 0.1
    F, u = model.discretize(0.0, 2.0, h)
    np.testing.assert_allclose(
        F, [[1.0, h, h**2 / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]], rtol=1e-15, atol=0
    )
    np.testing.assert_allclose(u, 2.0 * np.array([h**3 / 6, h**2 / 2, h]), rtol=1e-15, atol=0)


@pytest.mark.parametrize("z", [0.0, 1e-300, -1e-12, 1e-8, -1e-4, 0.01, -0.3, 1.0, -1.7, 1.99])
def test_phi_functions_exact_in_series_region(z: float) -> None:
    g = model.noise_gain(z, 1.0)
    terms = 8 if abs(z) < 1e-3 else 80
    ref = [exact_phi(3, z, terms), exact_phi(2, z, terms), exact_phi(1, z, terms)]
    np.testing.assert_allclose(g, ref, rtol=1e-15, atol=0)


@pytest.mark.parametrize("z", [-2.0, 2.0, -2.5, 3.0, -7.0, 10.0, -40.0])
def test_phi_functions_exact_in_closed_form_region(z: float) -> None:
    g = model.noise_gain(z, 1.0)
    ref = [exact_phi(3, z, 200), exact_phi(2, z, 200), exact_phi(1, z, 200)]
    np.testing.assert_allclose(g, ref, rtol=1e-15, atol=0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_continuity_across_series_crossover(sign: float) -> None:
    threshold = model._SERIES_THRESHOLD
    below = sign * np.nextafter(threshold, 0.0)
    above = sign * np.nextafter(threshold, np.inf)
    assert abs(below) < threshold <= abs(above)
    F_below, g_below = model.discretize(below, 1.0, 1.0)
    F_above, g_above = model.discretize(above, 1.0, 1.0)
    np.testing.assert_allclose(F_below, F_above, rtol=1e-14, atol=0)
    np.testing.assert_allclose(g_below, g_above, rtol=1e-14, atol=0)
    Q_below = model.process_noise_cov(below, 1.0, 1.0, kind="exact")
    Q_above = model.process_noise_cov(above, 1.0, 1.0, kind="exact")
    np.testing.assert_allclose(Q_below, Q_above, rtol=1e-14, atol=0)


def test_discretize_broadcasts_to_stacked_single_results() -> None:
    a = np.array([[-50.0, -1e-9, 0.0], [1e-6, 0.5, 20.0]])
    b = np.array([0.2, -3.0, 0.0])
    h = 0.02
    F, u = model.discretize(a, b, h)
    assert F.shape == (2, 3, 3, 3)
    assert u.shape == (2, 3, 3)
    for i, j in itertools.product(range(2), range(3)):
        F_ij, u_ij = model.discretize(a[i, j], b[j], h)
        np.testing.assert_array_equal(F[i, j], F_ij)
        np.testing.assert_array_equal(u[i, j], u_ij)
    g = model.noise_gain(a, h)
    assert g.shape == (2, 3, 3)
    np.testing.assert_array_equal(g * b[..., None], u)


@pytest.mark.parametrize("h", [0.0, -0.1, np.nan, np.inf, [0.1, 0.2]])
def test_bad_step_raises(h: object) -> None:
    with pytest.raises(ValueError, match="step h"):
        model.discretize(-1.0, 0.0, h)  # type: ignore[arg-type]


@settings(max_examples=200, deadline=None)
@given(
    a=st.floats(-20.0, 20.0, allow_nan=False),
    h1=st.floats(1e-3, 0.5),
    h2=st.floats(1e-3, 0.5),
)
def test_semigroup_property(a: float, h1: float, h2: float) -> None:
    F1, u1 = model.discretize(a, 1.0, h1)
    F2, u2 = model.discretize(a, 1.0, h2)
    F12, u12 = model.discretize(a, 1.0, h1 + h2)
    # Every entry of F and u (b > 0) is non-negative, so the products cancel nothing and agree to
    # a few ulp of the norm.
    assert rel_err(F2 @ F1, F12) <= 1e-13
    assert rel_err(F2 @ u1 + u2, u12) <= 1e-13


# ---------------------------------------------------------------------------------------------
# continuous_matrices


def test_continuous_matrices() -> None:
    A, B = model.continuous_matrices(-0.7)
    np.testing.assert_array_equal(A, continuous(-0.7))
    np.testing.assert_array_equal(B, [[0.0], [0.0], [1.0]])
    A, B = model.continuous_matrices([1.0, 2.0])
    assert A.shape == (2, 3, 3)
    assert B.shape == (2, 3, 1)
    np.testing.assert_array_equal(A[1], continuous(2.0))


@pytest.mark.parametrize(("a", "h"), [(-3.0, 0.02), (0.0, 0.5), (4.0, 0.1)])
def test_discretize_is_expm_of_continuous_matrices(a: float, h: float) -> None:
    A, _ = model.continuous_matrices(a)
    F, _ = model.discretize(a, 0.0, h)
    assert rel_err(F, expm(A * h)) <= 1e-13


# ---------------------------------------------------------------------------------------------
# process noise


@pytest.mark.parametrize(("a", "h"), [(-50.0, 1.0), (-1.0, 0.02), (0.0, 1e-4), (1e-9, 0.5)])
def test_held_process_noise_is_rank_one(a: float, h: float) -> None:
    q = 2.5e-3
    Q = model.process_noise_cov(a, h, q)
    g = model.noise_gain(a, h)
    np.testing.assert_allclose(Q, (q / h) * np.outer(g, g), rtol=1e-15, atol=0)
    # Scaled so that every entry is of order one before judging the rank.
    D = np.diag([h**-2, h**-1, 1.0])
    singular = np.linalg.svd(D @ Q @ D / (q * h), compute_uv=False)
    assert singular[1] <= 1e-14 * singular[0]


@pytest.mark.parametrize("a", [-50.0, -3.0, -1e-3, -1e-12, 0.0, 1e-9, 0.5, 5.0, 20.0])
@pytest.mark.parametrize("h", [0.02, 1.0])
def test_exact_process_noise_matches_quadrature(a: float, h: float) -> None:
    q = 1.7
    # The integrand in the time scale t = s / h and the state scale diag(h^2, h, 1) keeps every
    # entry of order one, so quad_vec's max-norm tolerance is a relative one for each entry.
    A = continuous(a)
    D_inv = np.diag([h**-2, h**-1, 1.0])

    def integrand(t: float) -> np.ndarray:
        c = D_inv @ expm(A * h * t)[:, 2]
        return np.outer(c, c)

    unit, _ = quad_vec(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, norm="max", limit=2000)
    D = np.diag([h**2, h, 1.0])
    Q_ref = q * h * D @ unit @ D
    Q = model.process_noise_cov(a, h, q, kind="exact")
    np.testing.assert_allclose(Q, Q_ref, rtol=1e-10, atol=0)
    np.testing.assert_array_equal(Q, Q.T)
    # Positive semidefinite up to rounding (for large a h it is nearly rank one).
    eig = np.linalg.eigvalsh(D_inv @ Q @ D_inv)
    assert eig.min() >= -1e-14 * eig.max()


@pytest.mark.parametrize("z", [-1.9, -0.5, -1e-7, 0.3, 1.999, 2.0, -2.0, 3.0, -6.0, 12.0])
def test_exact_process_noise_against_rational_series(z: float) -> None:
    Q = model.process_noise_cov(z, 1.0, 1.0, kind="exact")
    for i, j in itertools.product(range(3), range(3)):
        m, n = sorted((2 - i, 2 - j))
        terms = 100 if abs(z) < 8 else 140
        assert Q[i, j] == pytest.approx(exact_cov_unit(m, n, z, terms), rel=3e-15, abs=0)


@pytest.mark.parametrize("h", [1e-4, 0.02, 1.0])
def test_exact_process_noise_at_zero(h: float) -> None:
    q = 0.3
    expected = q * np.array(
        [
            [h**5 / 20, h**4 / 8, h**3 / 6],
            [h**4 / 8, h**3 / 3, h**2 / 2],
            [h**3 / 6, h**2 / 2, h],
        ]
    )
    np.testing.assert_allclose(
        model.process_noise_cov(0.0, h, q, kind="exact"), expected, rtol=1e-15, atol=0
    )
    np.testing.assert_allclose(
        model.process_noise_cov(1e-13, h, q, kind="exact"), expected, rtol=1e-12, atol=0
    )


def test_process_noise_broadcasts() -> None:
    a = np.array([-2.0, 0.0, 3.0])
    q = np.array([[1.0], [2.0]])
    for kind in ("held", "exact"):
        Q = model.process_noise_cov(a, 0.05, q, kind=kind)
        assert Q.shape == (2, 3, 3, 3)
        np.testing.assert_array_equal(Q[1, 2], model.process_noise_cov(3.0, 0.05, 2.0, kind=kind))


def test_process_noise_bad_kind_raises() -> None:
    with pytest.raises(ValueError, match="'bogus'"):
        model.process_noise_cov(-1.0, 0.02, 1.0, kind="bogus")


@pytest.mark.parametrize("q", [-1.0, np.nan, np.inf])
def test_process_noise_bad_density_raises(q: float) -> None:
    with pytest.raises(ValueError, match="q"):
        model.process_noise_cov(-1.0, 0.02, q)


# ---------------------------------------------------------------------------------------------
# simulate


def test_simulate_noiseless_matches_expm() -> None:
    a, b, h, n = -0.8, 0.3, 0.05, 200
    x0 = np.array([0.1, -0.2, 1.5])
    x = model.simulate(a, b, h, n, x0)
    assert x.shape == (n, 3)
    M = np.zeros((4, 4))
    M[:3, :3] = continuous(a)
    M[2, 3] = b
    t = np.arange(n) * h
    x_ref = (expm(M[None] * t[:, None, None]) @ np.r_[x0, 1.0])[:, :3]
    np.testing.assert_allclose(x, x_ref, rtol=1e-12, atol=1e-14)


def test_simulate_runs_broadcast_and_seed() -> None:
    a = np.array([-1.0, 0.0, 0.5])
    x0 = np.zeros((3, 3))
    x = model.simulate(a, 0.1, 0.02, 50, x0, q=1e-2, seed=7)
    assert x.shape == (3, 50, 3)
    np.testing.assert_array_equal(x, model.simulate(a, 0.1, 0.02, 50, x0, q=1e-2, seed=7))
    np.testing.assert_array_equal(
        x, model.simulate(a, 0.1, 0.02, 50, x0, q=1e-2, seed=np.random.default_rng(7))
    )
    assert not np.array_equal(x, model.simulate(a, 0.1, 0.02, 50, x0, q=1e-2, seed=8))
    np.testing.assert_array_equal(model.simulate(a, 0.1, 0.02, 1, x0)[..., 0, :], x0)


def test_simulate_noise_has_the_held_covariance() -> None:
    a, b, h, q, runs = -2.0, 0.5, 0.1, 0.4, 200_000
    x0 = np.array([1.0, 0.5, -0.3])
    x = model.simulate(np.full(runs, a), b, h, 2, np.broadcast_to(x0, (runs, 3)), q=q, seed=1)
    F, u = model.discretize(a, b, h)
    increment = x[:, 1, :] - (F @ x0 + u)
    Q = model.process_noise_cov(a, h, q)
    D = np.diag([h**-3, h**-2, h**-1])
    # Sample covariance of the scaled increments: standard error about sqrt(2 / runs) = 0.3 %.
    np.testing.assert_allclose(D @ np.cov(increment.T) @ D, D @ Q @ D, rtol=0.02)
    z_scores = increment.mean(axis=0) / np.sqrt(np.diag(Q) / runs)
    assert np.all(np.abs(z_scores) < 5)
