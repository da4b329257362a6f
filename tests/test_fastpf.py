"""The compiled rls_pf (aptrack.fastpf) against the numpy reference (trackers, engine="numpy").

The contract (trackers' module docstring): both engines draw the same random numbers in the same
order, so for the same seed they return the same filter up to floating-point rounding (sums in a
different order, fused multiply-adds). The tolerance below, 1e-6 of the sensor's sigma (2e-10
rad), is above what rounding amplified over a few hundred steps gives (up to about 3e-11 rad
seen) and far below any statistical effect; the resampling counts must agree exactly, and the
identified (a, b) bit for bit (both engines run the same operations there).

Over longer runs that agreement cannot last: the regularised PF amplifies a perturbation of its
particles by roughly a factor 10 per second here (seen on a clean series: 1e-17 rad after 1 s,
1e-13 after 6 s), and once a difference reaches a resampling boundary the two runs draw
different offspring. So the sample-by-sample comparison is over 300 steps, and
`test_engines_are_statistically_equivalent` compares long runs by their error statistics.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from aptrack import fastpf, identify, trackers

H = 0.02
SIGMA = 2e-4
# Agreement between the engines, in units of the sensor sigma (see the module docstring).
TOL = 1e-6


def series(T: int, runs: int, seed: int) -> np.ndarray:
    t = np.arange(T) * H
    truth = 0.01 * np.sin(0.5 * t) + 0.002 * t
    return truth + SIGMA * np.random.default_rng(seed).standard_normal((runs, T))


# ------------------------------------------------------------------------------------------
# The random streams: SFC64 and numpy's ziggurat, inline
# ------------------------------------------------------------------------------------------


def test_inline_sfc64_normals_are_numpys():
    gen = np.random.Generator(np.random.SFC64(np.random.SeedSequence(5)))
    state = fastpf.sfc64_state(gen)
    # Enough draws to pass through the ziggurat's rare paths (tail and wedges) many times.
    out = np.empty(300_000)
    fastpf.normals(state, out, out.size)
    np.testing.assert_array_equal(out, gen.standard_normal(out.size))
    # The state advanced exactly as numpy's did.
    np.testing.assert_array_equal(state, fastpf.sfc64_state(gen))
    assert np.abs(out).max() > 4.0  # the tail path was taken


def test_inline_sfc64_uniforms_are_numpys():
    gen = np.random.Generator(np.random.SFC64(7))
    state = fastpf.sfc64_state(gen)
    out = np.empty(1000)
    fastpf.uniforms(state, out, 1000)
    np.testing.assert_array_equal(out, gen.random(1000))


def test_kernel_refuses_other_bit_generators():
    with pytest.raises(TypeError, match="SFC64"):
        fastpf.sfc64_state(np.random.default_rng(0))


def test_exp_within_two_ulp_of_libm():
    v = -np.concatenate([np.linspace(0.0, 707.9, 200_001), np.random.default_rng(1).random(1000)])
    got = fastpf.exp_nonpositive(v)
    want = np.exp(v)
    assert np.max(np.abs(got - want) / np.spacing(want)) <= 2.0
    assert got[0] == 1.0
    # From -708 down (exp < 3.3e-308, next to subnormal territory) the weight is 0, never NaN.
    below = np.array([-708.0, -708.5, -1e6, -np.inf])
    np.testing.assert_array_equal(fastpf.exp_nonpositive(below), 0.0)


# ------------------------------------------------------------------------------------------
# The wind-up guard's closed form, shared by both engines
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("h", [0.02, 0.03, 1e-3, 1.0 / 3])
@pytest.mark.parametrize("a_scale", [1e-9, 1.0, 20.0, 90.0])
def test_discretize_is_models_bit_for_bit(h, a_scale):
    """The closed loop's compiled discretize (series branch; model's beyond it) is model's."""
    from aptrack import model

    rng = np.random.default_rng(7)
    a = rng.uniform(-a_scale, a_scale * 0.1, 301)
    a[:4] = [0.0, -0.0, -1e-300, -1.999 / h] if a_scale < 90 else a[:4]
    b = rng.standard_normal(301) * 1e-3
    for got, want in zip(fastpf.discretize(a, b, h), model.discretize(a, b, h), strict=True):
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))




@pytest.mark.parametrize("dt", [0.03, 1e-3, 0.5])
@pytest.mark.parametrize("a_scale", [1.0, 20.0, 200.0])
def test_extrapolate_is_linear_extrapolates_bit_for_bit(dt, a_scale):
    """The closed loop's compiled extrapolation (F m + u) is base.linear_extrapolate's.

    The means span many magnitudes and signs, so that a sum formed in another order than
    numpy's einsum would show in the last bits; a = 200 takes numpy's branch.
    """
    from aptrack.trackers.base import linear_extrapolate

    rng = np.random.default_rng(3)
    S = 500
    a = rng.uniform(-a_scale, 0.0, S)
    b = rng.standard_normal(S) * 1e-2
    mean = rng.standard_normal((S, 3)) * np.exp(rng.uniform(-12.0, 3.0, (S, 3)))
    mean[0] = np.nan  # a run not handed over
    got = fastpf.extrapolate(mean, a, b, dt)
    want = linear_extrapolate(mean, a, b, dt)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
    np.testing.assert_array_equal(fastpf.extrapolate(mean, a, b, 0.0), mean)
    with pytest.raises(ValueError, match="dt must be"):
        fastpf.extrapolate(mean, a, b, -1.0)


def test_bounded_params_clip_a_and_move_b_along_the_covariance():
    theta = np.array([[-30.0, 1.0], [-5.0, 2.0], [3.0, -1.0]])
    P = np.array([[[2.0, 0.5], [0.5, 1.0]]] * 3)
    a, b = fastpf.bounded_params(theta, P, np.array([-20.0, 0.0]), np.array([-0.5, 10.0]))
    np.testing.assert_array_equal(a, [-20.0, -5.0, 0.0])
    # b + P01 / P00 (a_clipped - a), then b clipped to its bounds.
    np.testing.assert_array_equal(b, [1.0 + 0.25 * 10.0, 2.0, -0.5])
    a, b = fastpf.bounded_params(theta, P, np.empty(0), np.empty(0))
    np.testing.assert_array_equal(np.stack([a, b], axis=-1), theta)
def test_cap_eigenvalues_matches_eigh_and_keeps_the_excited_direction():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((500, 2, 2))
    P = A @ np.swapaxes(A, -1, -2) * rng.uniform(0.1, 10.0, (500, 1, 1))
    cap = 2.0
    got = identify.cap_eigenvalues(P, cap)
    values, vectors = np.linalg.eigh(P)
    want = np.einsum("...ik,...k,...jk->...ij", vectors, np.minimum(values, cap), vectors)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(P).max())
    assert np.all(np.linalg.eigvalsh(got) <= cap * (1 + 1e-12))
    within = values[:, -1] <= cap
    np.testing.assert_array_equal(got[within], P[within])
    # A badly conditioned P: the small eigenvalue survives to full relative precision.
    small = identify.cap_eigenvalues(np.diag([1e6, 1e-9])[None], 1.0)[0]
    assert small[1, 1] == 1e-9 and small[0, 0] == pytest.approx(1.0, rel=1e-9)


# ------------------------------------------------------------------------------------------
# Engine equivalence
# ------------------------------------------------------------------------------------------

CASES = {
    "default": {},
    "stratified": {"resampling": "stratified"},
    "multinomial": {"resampling": "multinomial"},
    "residual": {"resampling": "residual"},
    "always_resample": {"resample_threshold": 1.0},
    "iv": {"estimator": "iv"},
    "filtered_feed": {"identify_from": "filtered"},
    "fixed_params": {"fixed_params": (0.0, 0.0)},
    "student_t": {"likelihood": "student_t", "likelihood_df": 3.0},  # odd df: the power form
    "student_t_df4": {"likelihood": "student_t", "likelihood_df": 4.0},  # log1p and exp
    "b_bounds": {"b_bounds": (-1e-3, 1e-3)},
    "wide_a_bounds": {"a_bounds": (-50.0, -1.0)},
    "pf_process_noise": {"pf_process_noise": 1e-3},
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_engines_agree(case):
    z = series(300, 3, 3)
    z[1, 50:60] = np.nan
    z[2, ::9] = np.nan
    opts = {"n_particles": 500, **CASES[case]}
    ref = trackers.track(z, H, "rls_pf", seed=7, engine="numpy", **opts)
    fast = trackers.track(z, H, "rls_pf", seed=7, engine="numba", **opts)
    np.testing.assert_array_equal(fast.info["resamples"], ref.info["resamples"])
    exact = trackers.track(z, H, "rls_pf", seed=7, engine="numpy", identify_fill="skip", **opts)
    fast_skip = trackers.track(z, H, "rls_pf", seed=7, engine="numba", identify_fill="skip", **opts)
    if opts.get("identify_from") == "filtered":
        # Fed the filters' own estimates, which agree to rounding, the identification does too.
        np.testing.assert_allclose(fast.params, ref.params, rtol=1e-9, atol=1e-12)
    else:
        # Fed the measurements alone (missing ones skipped), both engines run the same
        # operations: bit for bit. Missing samples filled with each engine's prediction (the
        # default) agree to the predictions' rounding.
        np.testing.assert_array_equal(fast_skip.params, exact.params)
        np.testing.assert_allclose(fast.params, ref.params, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(fast.predicted, ref.predicted, rtol=0, atol=TOL * SIGMA)
    np.testing.assert_allclose(fast.filtered[..., 0], ref.filtered[..., 0], atol=TOL * SIGMA)
    # The rate and acceleration are derivatives: TOL sigma per step and per step squared.
    np.testing.assert_allclose(fast.filtered[..., 1], ref.filtered[..., 1], atol=TOL * SIGMA / H)
    np.testing.assert_allclose(
        fast.filtered[..., 2], ref.filtered[..., 2], atol=TOL * SIGMA / H**2
    )


@pytest.mark.parametrize("likelihood", trackers.LIKELIHOODS)
def test_engines_agree_through_weight_collapse(likelihood):
    """An outlier of 1 rad underflows every particle's likelihood (the kernel's log-domain
    fallback), one of 1e200 overflows the residual (the recovery rule to uniform weights).

    With the Gaussian likelihood the 1 rad outlier puts all the weight on the one particle
    nearest to it (the exact Bayes update of a misspecified model), resampling leaves N copies of
    one point, and the PF never recovers: a finding, reported, not hidden here. From such a
    degenerate cloud rounding differences grow like any perturbation, so the engines are
    compared up to the outlier only. The Student-t likelihood is not fooled, and there the
    engines agree to the end.
    """
    t = np.arange(600) * H
    truth = 0.01 * np.sin(0.5 * t) + 0.002 * t
    z = truth + SIGMA * np.random.default_rng(4).standard_normal((2, t.size))
    z[0, 100] = 1.0
    z[1, 120] = 1e200
    # The defaults' innovation gate, rescue and re-initiation off: the weight update's own paths.
    kw = {"n_particles": 300, "likelihood": likelihood, **LEGACY}
    ref = trackers.track(z, H, "rls_pf", seed=3, engine="numpy", **kw)
    fast = trackers.track(z, H, "rls_pf", seed=3, engine="numba", **kw)
    for res in (ref, fast):
        assert np.all(np.isfinite(res.predicted)) and np.all(np.isfinite(res.filtered))
    # The 1e200 outlier is coasted through by both likelihoods.
    late = np.sqrt(np.mean((fast.filtered[1, 300:, 0] - truth[300:]) ** 2))
    assert late < 3 * SIGMA, late
    if likelihood == "gaussian":
        assert fast.info["log_fallbacks"][0] >= 1
        early = slice(0, 100)
        np.testing.assert_allclose(
            fast.predicted[:, early], ref.predicted[:, early], atol=TOL * SIGMA
        )
        lost = np.abs(fast.filtered[0, 300:, 0] - truth[300:]).min()
        assert lost > 5 * SIGMA, lost  # the finding: never back within 5 sigma
    else:
        np.testing.assert_allclose(
            fast.predicted[:, :300], ref.predicted[:, :300], rtol=0, atol=TOL * SIGMA
        )
        for res in (ref, fast):
            late = np.sqrt(np.mean((res.filtered[:, 300:, 0] - truth[300:]) ** 2))
            assert late < 3 * SIGMA, late


LEGACY = {"innovation_gate": None, "rescue_ess": None, "reacquire_after": None}


def faulty(fault: str, T: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(T) * H
    truth = 0.01 * np.sin(0.5 * t) + 0.002 * t
    if fault == "jump":
        truth = truth + 0.02 * (t >= 2.0)  # a 20 mrad step at frame 100
    z = truth + SIGMA * np.random.default_rng(8).standard_normal((2, t.size))
    if fault == "outlier":
        z[:, 100] = 1.0
    elif fault == "long_gap":
        z[:, 40:240] = np.nan  # 4 s: the predicted cloud grows to ~70 mrad, 350 sigma
    return truth, z


@pytest.mark.parametrize("fault", ["outlier", "long_gap", "jump"])
def test_engines_agree_through_gate_rescue_and_reinitiation(fault):
    """The defaults' robustness steps, identical in both engines over 300 steps: a 1 rad outlier
    is gated, a 4 s gap ends in a collapse rescued by the Gaussian update, a 20 mrad step of the
    target is gated five times and re-initiated on: the same counts and the same numbers.
    """
    _, z = faulty(fault, 300)
    kw = {"n_particles": 300}
    ref = trackers.track(z, H, "rls_pf", seed=3, engine="numpy", **kw)
    fast = trackers.track(z, H, "rls_pf", seed=3, engine="numba", **kw)
    for key in ("resamples", "rescues", "reinits"):
        np.testing.assert_array_equal(fast.info[key], ref.info[key])
    expected = {"outlier": ("rescues", 0), "long_gap": ("rescues", 1), "jump": ("reinits", 1)}
    key, least = expected[fault]
    assert np.all(fast.info[key] >= least), fast.info
    if fault == "outlier":
        assert np.all(fast.info["reinits"] == 0) and np.all(fast.info["rescues"] == 0)
    np.testing.assert_allclose(fast.predicted, ref.predicted, rtol=0, atol=TOL * SIGMA)


@pytest.mark.parametrize("fault", ["outlier", "long_gap", "jump"])
def test_pf_is_back_on_track_after_each_fault(fault):
    truth, z = faulty(fault, 1000)
    res = trackers.track(z, H, "rls_pf", seed=3, n_particles=300)
    late = np.sqrt(np.mean((res.filtered[:, 500:, 0] - truth[500:]) ** 2, axis=-1))
    assert np.all(late < 3 * SIGMA), (fault, late)


def test_engines_are_statistically_equivalent():
    """Long runs: the per-run RMSE of the two engines, paired on the same measurements and seeds.

    Stated test: the mean paired difference lies within 3 standard errors of zero and the two
    mean RMSEs within 5% of each other. For scale, measured on these data with the reference:
    mean RMSE 0.491 sigma; 0.475 at half the regularisation bandwidth; about 7000 (divergence)
    with no regularisation.
    """
    t = np.arange(2000) * H
    truth = 0.01 * np.sin(0.5 * t) + 0.002 * t
    z = truth + SIGMA * np.random.default_rng(12).standard_normal((24, t.size))
    rmse = {}
    for engine in trackers.PF_ENGINES:
        res = trackers.track(z, H, "rls_pf", seed=5, engine=engine, n_particles=300)
        rmse[engine] = np.sqrt(np.mean((res.filtered[:, 100:, 0] - truth[100:]) ** 2, axis=1))
    diff = rmse["numba"] - rmse["numpy"]
    se = diff.std(ddof=1) / np.sqrt(diff.size)
    assert abs(diff.mean()) <= 3 * se + 1e-15, (diff.mean(), se)
    assert abs(rmse["numba"].mean() / rmse["numpy"].mean() - 1) < 0.05


@pytest.mark.parametrize("engine", trackers.PF_ENGINES)
def test_batched_equals_single_runs_on_each_engine(engine):
    z = series(150, 3, 5)
    batched = trackers.track(z, H, "rls_pf", seed=11, engine=engine, n_particles=200)
    for i, child in enumerate(np.random.SeedSequence(11).spawn(3)):
        single = trackers.track(z[i], H, "rls_pf", seed=child, engine=engine, n_particles=200)
        np.testing.assert_array_equal(single.predicted, batched.predicted[i])
        np.testing.assert_array_equal(single.filtered, batched.filtered[i])


def test_engine_choice_is_checked():
    z = series(20, 1, 0)
    with pytest.raises(ValueError, match="does not run 'kalman'"):
        trackers.track(z, H, "kalman", engine="numba")
    with pytest.raises(ValueError, match="does not run 'rls_pf'"):
        trackers.track(z, H, "rls_pf", engine="filterpy")


def test_student_t_likelihood_resists_outliers():
    # 1% of samples displaced by 50 sigma: the Gaussian PF chases them, the Student-t PF does not
    # (with the innovation gate off: the default gate rejects them for both likelihoods).
    rng = np.random.default_rng(8)
    t = np.arange(3000) * H
    truth = 0.01 * np.sin(0.5 * t)
    z = truth + SIGMA * rng.standard_normal((4, t.size))
    hit = rng.random(z.shape) < 0.01
    z[hit] += 50 * SIGMA * rng.choice([-1.0, 1.0], hit.sum())
    err = {}
    for kind in ("gaussian", "student_t"):
        res = trackers.track(z, H, "rls_pf", seed=1, likelihood=kind, **LEGACY)
        err[kind] = np.sqrt(np.mean((res.filtered[:, 100:, 0] - truth[100:]) ** 2))
    assert err["student_t"] < 0.8 * err["gaussian"], err


# ------------------------------------------------------------------------------------------
# Memory: nothing per step is kept beyond the outputs
# ------------------------------------------------------------------------------------------


def test_memory_does_not_grow_with_T_beyond_the_outputs():
    def extra_bytes(T: int) -> int:
        z = series(T, 1, 9)
        trackers.track(z[:, :10], H, "rls_pf", seed=0, n_particles=1000)  # compiled already
        tracemalloc.start()
        res = trackers.track(z, H, "rls_pf", seed=0, n_particles=1000)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        outputs = res.predicted.nbytes + res.filtered.nbytes + res.params.nbytes
        return peak - outputs

    small, large = extra_bytes(1_000), extra_bytes(100_000)
    # 100x the steps: the working set beyond the outputs (particles, streams, a copy of z)
    # grows by less than a copy of the measurements would (8 bytes per step) plus 1 MB.
    assert large - small < 8 * 100_000 + 1_000_000, (small, large)
