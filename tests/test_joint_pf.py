"""The joint state and (a, b) particle filter (aptrack.trackers.joint_pf).

Positive control: eq. (2) with known (a, b) = (-0.5, 0.01), runs started with the acceleration
at -50 mrad/s^2 (seven times the steady 20 mrad/s^2 it decays to with tau = 2 s, so that a and
b are separately identifiable), with the sensor's noise. The posterior mean of (a, b) over the
second half must lie near the truth in every run; without the kernel move (delta = 1) the
(a, b) cloud collapses onto a few copies, and with (a, b) not fed into the transition the
likelihood cannot tell the models apart: both must fail the same check.
"""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import model, particle, trackers
from aptrack.trackers import joint_pf

H, SIGMA = 0.02, 2e-4
A, B = -0.5, 0.01
#: The control's options: a wide acceleration prior (the transient starts at 5 std of the
#: default's), a small process noise (the data have none), no bounds, the prior centred on a = 0.
CONTROL = {
    "process_noise": 1e-6,
    "prior_std": [2e-4, 0.05, 0.1],
    "a_bounds": None,
    "n_particles": 500,
}


def control(runs: int = 8, n: int = 500) -> tuple[np.ndarray, np.ndarray]:
    x0 = np.zeros((runs, 3))
    x0[:, 2] = -0.05
    x = model.simulate(A, B, H, n, x0)[..., 0]
    return x, x + SIGMA * np.random.default_rng(2).standard_normal(x.shape)


def score(res: trackers.TrackResult, x: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Per run, the median a in use over the second half; the median b; the prediction's RMSE."""
    n = res.params.shape[-2]
    ab = np.median(res.params[:, n // 2 :], axis=1)
    rmse = float(np.sqrt(np.mean((res.predicted - x) ** 2)))
    return ab[:, 0], float(np.median(ab[:, 1])), rmse


def identified(a: np.ndarray, b: float, rmse: float) -> bool:
    """The control's check: every run's a within 0.3 of the truth, the median within 0.1, b
    within 3 mrad/s^3 and the prediction better than the sensor."""
    return (
        bool(np.all(np.abs(a - A) < 0.3))
        and abs(np.median(a) - A) < 0.1
        and abs(b - B) < 0.003
        and rmse < 0.75 * SIGMA
    )


def test_posterior_mean_of_a_reaches_the_truth() -> None:
    x, z = control()
    a, b, rmse = score(trackers.track(z, H, "joint_pf", seed=0, **CONTROL), x)
    assert identified(a, b, rmse), (a, b, rmse)


def test_a_hand_over_prior_that_misses_the_transient_fails_the_control() -> None:
    # The trackers section's acceleration std (10 mrad/s^2) puts the control's initial
    # -50 mrad/s^2 at 5 std: no particle starts near it, the cloud follows late, and the
    # prediction is worse than the sensor; the (a, b) learnt meanwhile miss the truth.
    # Hence the identification study's own, wider hand-over prior (its prior_std).
    x, z = control()
    narrow = {**CONTROL, "prior_std": [2e-4, 0.05, 0.01]}
    a, b, rmse = score(trackers.track(z, H, "joint_pf", seed=0, **narrow), x)
    assert not identified(a, b, rmse)
    assert rmse > SIGMA


def test_a_collapse_after_a_gap_is_rescued_not_reinitiated() -> None:
    # A 4 s gap: the predicted cloud grows far wider than the sensor, and the first measurement
    # after it leaves a few particles' weight. The rescue (as the paper's PF's) redraws all five
    # columns from the Gaussian update and the track goes on; without it the gate rejects the
    # measurements until it re-initiates, and the error after the gap is larger.
    x, z = control(runs=4, n=300)
    z[:, 40:240] = np.nan
    kw = {**CONTROL, "n_particles": 300}
    rescued = trackers.track(z, H, "joint_pf", seed=0, **kw)
    plain = trackers.track(z, H, "joint_pf", seed=0, **{**kw, "rescue_ess": None})
    assert np.all(rescued.info["rescues"] >= 1) and np.all(rescued.info["reinits"] == 0)
    assert np.all(plain.info["rescues"] == 0) and np.all(plain.info["reinits"] == 1)

    def after(res: trackers.TrackResult) -> float:
        return float(np.median(np.sqrt(np.mean((res.predicted - x)[:, 241:260] ** 2, axis=1))))

    assert after(rescued) < 0.5 * after(plain)


def test_without_the_kernel_move_the_parameters_collapse() -> None:
    x, z = control()
    a, b, rmse = score(trackers.track(z, H, "joint_pf", seed=0, joint_discount=1.0, **CONTROL), x)
    assert not identified(a, b, rmse), (a, b, rmse)


def test_parameters_not_fed_into_the_transition_are_not_identified(monkeypatch) -> None:
    # The wrong implementation: every particle moved by (0, 0) whatever (a, b) it carries.
    right = joint_pf._propagate

    def wrong(x, theta, e, h):
        out = right(x, np.zeros_like(theta), e, h)
        out[..., 3:] = theta
        return out

    monkeypatch.setattr(joint_pf, "_propagate", wrong)
    x, z = control()
    a, b, rmse = score(trackers.track(z, H, "joint_pf", seed=0, **CONTROL), x)
    assert not identified(a, b, rmse), (a, b, rmse)


def test_kernel_move_keeps_the_clouds_mean_and_spread() -> None:
    rng = np.random.default_rng(0)
    theta = rng.normal([-0.5, 0.01], [0.3, 0.002], (3, 20_000, 2))
    logw = particle.normalise_log_weights(rng.normal(0.0, 0.5, (3, 20_000)))
    moved = joint_pf.kernel_move(theta, logw, 0.95, rng.standard_normal(theta.shape))
    np.testing.assert_allclose(
        particle.weighted_mean(moved, logw), particle.weighted_mean(theta, logw), atol=0.01 * 0.3
    )
    np.testing.assert_allclose(
        particle.weighted_cov(moved, logw),
        particle.weighted_cov(theta, logw),
        rtol=0.05,
        atol=0.05 * 0.3 * 0.002,
    )
    # Every particle moved, by about sqrt(1 - s^2) of the spread; delta = 1 moves none.
    s = joint_pf.shrinkage(0.95)
    step = np.std((moved - theta)[..., 0])
    assert step == pytest.approx(np.sqrt((1 - s) ** 2 + 1 - s**2) * 0.3, rel=0.05)
    np.testing.assert_array_equal(joint_pf.kernel_move(theta, logw, 1.0, theta), theta)


def test_bounds_hold_every_particle() -> None:
    _, z = control(runs=2, n=100)
    f = trackers.make("joint_pf", H, runs=2, seed=1, n_particles=200, a_bounds=[-2.0, 0.0])
    f.update(z[:, 0])
    for k in range(1, 100):
        f.predict()
        f.update(z[:, k])
        assert f.x[..., 3].max() <= 0.0 and f.x[..., 3].min() >= -2.0
    assert np.all(f.params[:, 0] <= 0.0)


def test_extrapolate_carries_each_particle_by_its_own_model() -> None:
    _, z = control(runs=2, n=60)
    f = trackers.make("joint_pf", H, runs=2, seed=3, n_particles=100)
    f.update(z[:, 0])
    for k in range(1, 60):
        f.predict()
        f.update(z[:, k])
    dt = 0.4
    F, u = model.discretize(f.x[..., 3], f.x[..., 4], dt)
    ahead = np.einsum("snij,snj->sni", F, f.x[..., :3]) + u
    expected = np.einsum("sn,sni->si", np.exp(f.logw), ahead)
    np.testing.assert_allclose(f.extrapolate(dt), expected, rtol=1e-12)
    np.testing.assert_array_equal(f.extrapolate(0.0), f.mean)
