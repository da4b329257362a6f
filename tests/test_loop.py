"""The closed pointing loop: servo design, the loop against python-control, camera, command, seeds.

Until ``aptrack.trackers.make`` exists the loop is driven by a stand-in with its per-step
interface (``StandInKalman``: a batched constant-acceleration Kalman filter), injected through
``simulate``'s ``_make`` keyword. The tests marked ``real_make`` use the real factory and are
skipped while it is missing.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from aptrack import gimbal, loop

H = 0.02
FREE = {  # the loop with nothing nonlinear: no gate, no start-up, no offset, no limits
    "fov_camera": np.inf,
    "startup_s": 0.0,
    "initial_offset": 0.0,
    "rate_limit": np.inf,
    "accel_limit": np.inf,
}


class StandInKalman:
    """Batched constant-acceleration Kalman filter with the per-step tracker interface.

    State (angle, rate, acceleration), white-jerk noise of PSD ``process_noise`` (exact
    integral), hand-over at the first finite z: mean (z, 0, 0), covariance diag(prior_std^2).
    Its seed draws a tiny jitter of the prior rate (1e-9 rad/s) so that seeding is observable.
    """

    def __init__(
        self,
        h,
        *,
        runs,
        seed,
        meas_std=2e-4,
        process_noise=1e-4,
        prior_std=(2e-4, 0.05, 0.01),
        engine="auto",
    ):
        self.h, self.runs = h, runs
        self.r = meas_std**2
        self.prior = np.diag(np.asarray(prior_std, float) ** 2)
        self.q = process_noise
        root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        self.jitter = np.array(
            [np.random.default_rng(s).standard_normal() * 1e-9 for s in root.spawn(runs)]
        )
        self.F = self._F(h)
        q, h2 = process_noise, h
        self.Q = q * np.array(
            [
                [h2**5 / 20, h2**4 / 8, h2**3 / 6],
                [h2**4 / 8, h2**3 / 3, h2**2 / 2],
                [h2**3 / 6, h2**2 / 2, h2],
            ]
        )
        self.mean = np.full((runs, 3), np.nan)
        self.P = np.zeros((runs, 3, 3))
        self.handed = np.zeros(runs, bool)

    @staticmethod
    def _F(dt):
        return np.array([[1, dt, dt**2 / 2], [0, 1, dt], [0, 0, 1]])

    def update(self, z):
        z = np.asarray(z, float)
        finite = np.isfinite(z)
        new = finite & ~self.handed
        self.mean[new] = np.column_stack([z[new], self.jitter[new], np.zeros(new.sum())])
        self.P[new] = self.prior
        self.handed |= new
        upd = finite & ~new
        if upd.any():
            P = self.P[upd]
            s = P[:, 0, 0] + self.r
            gain = P[:, :, 0] / s[:, None]
            innov = z[upd] - self.mean[upd, 0]
            self.mean[upd] += gain * innov[:, None]
            self.P[upd] = P - gain[:, :, None] * P[:, 0, None, :]

    def predict(self):
        self.mean = loop._rows(self.F, self.mean)  # fixed-order sums: batch-independent
        self.P = self.F @ self.P @ self.F.T + self.Q
        return self.mean[:, 0].copy()

    def extrapolate(self, dt):
        return loop._rows(self._F(dt), self.mean)


def stand_in(method, h, *, runs, seed, **params):
    assert method == "standin"
    return StandInKalman(h, runs=runs, seed=seed, **params)


def run(truth, method="standin", seed=1, **params):
    return loop.simulate(truth, H, method, seed=seed, _make=stand_in, **params)


def smooth_truth(n=400, runs=None):
    """A path starting at 0 rad: a ramp with a slow sinusoid and a quadratic piece."""
    t = np.arange(n) * H
    x = 0.03 * t + 0.01 * np.sin(1.3 * t) + 0.002 * t**2
    return x if runs is None else np.tile(x, (runs, 1))


def real_make_available():
    try:
        from aptrack import trackers
    except ImportError:
        return False
    return hasattr(trackers, "make")


# --- the servo ----------------------------------------------------------------------------


@pytest.mark.parametrize(("bandwidth_hz", "damping"), [(5.0, 0.7071), (2.0, 0.5), (8.0, 1.0)])
def test_servo_bandwidth_and_damping_as_designed(bandwidth_hz, damping):
    s = loop.servo_summary(H, bandwidth_hz=bandwidth_hz, damping=damping)
    assert s["bandwidth_hz"] == pytest.approx(bandwidth_hz, rel=0.04)
    assert s["damping"] == pytest.approx(damping, rel=1e-6)  # the digital loop's poles, placed
    if damping < 1:  # the step's overshoot tells the damping independently of the pole placement
        assert s["damping_from_overshoot"] == pytest.approx(damping, rel=0.05)
    assert s["phase_margin_deg"] > 30
    assert s["gain_margin_db"] > 6
    assert s["delay_margin_s"] > 5e-3  # five servo periods (1 kHz)


@pytest.mark.parametrize(
    ("h", "bandwidth_hz", "damping"),
    [(0.02, 5.0, 0.7071), (0.01, 2.0, 0.5), (0.05, 8.0, 1.0), (0.1, 20.0, 0.3)],
)
def test_the_design_is_python_controls_bit_for_bit(h, bandwidth_hz, damping):
    """The hand-written zoh and Ackermann steps give control.c2d's and control.acker's numbers."""
    import control

    d = loop.design(h, bandwidth_hz=bandwidth_hz, damping=damping)
    T = d.time_constant_s
    plant = control.c2d(
        control.ss([[0.0, 1.0], [0.0, -1.0 / T]], [[0.0], [1.0 / T]], [[1.0, 0.0]], [[0.0]]),
        d.plant.dt, "zoh",
    )
    np.testing.assert_array_equal(d.plant.A, plant.A)
    np.testing.assert_array_equal(d.plant.B, plant.B)
    poles = np.exp(gimbal._continuous_poles(d.wn, d.damping) * d.plant.dt)
    K = np.real(np.asarray(control.acker(plant.A, plant.B, poles))).ravel()
    np.testing.assert_array_equal(d.gains, K)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(d.phi_cl)), np.sort_complex(poles))


@pytest.mark.parametrize(("bandwidth_hz", "damping"), [(5.0, 0.7071), (2.0, 0.5), (8.0, 1.0)])
def test_gain_margin_is_where_the_digital_loop_goes_unstable(bandwidth_hz, damping):
    """Scaling the PD gains by the gain margin puts a closed-loop pole on the unit circle."""
    d = loop.design(H, bandwidth_hz=bandwidth_hz, damping=damping)
    gm = 10 ** (
        loop.servo_summary(H, bandwidth_hz=bandwidth_hz, damping=damping)["gain_margin_db"] / 20
    )
    phi, gamma = np.asarray(d.plant.A), np.asarray(d.plant.B)

    def radius(k):
        return np.abs(np.linalg.eigvals(phi - k * gamma @ d.gains[None])).max()

    assert radius(0.99 * gm) < 1 < radius(1.01 * gm)


def test_servo_is_discrete_at_the_frame_rate_with_one_or_two_inputs():
    sys = loop.servo(H, feedforward=True)
    assert sys.dt == H and sys.ninputs == 2 and sys.noutputs == 1
    assert loop.servo(H, feedforward=False).ninputs == 1
    assert np.all(np.abs(control.poles(sys)) < 1)
    assert float(np.real(sys[0, 0].dcgain())) == pytest.approx(1.0, abs=1e-12)


def test_lifted_frame_equals_the_sub_steps():
    """The frame-rate matrices are the n sub-steps of the digital loop (unclipped)."""
    d = loop.design(H, feedforward=True)
    rng = np.random.default_rng(0)
    x, c = rng.normal(size=(5, 2)), rng.normal(size=(5, 2))
    lifted = x @ d.A.T + c @ d.B.T
    stepped = loop._clipped_substeps(d, x, c, np.inf, np.inf)
    np.testing.assert_allclose(stepped, lifted, rtol=0, atol=1e-12)


def test_feedforward_cancels_the_ramp_lag():
    lag_ff = loop.servo_summary(H, feedforward=True)["ramp_lag_s"]
    lag_pos = loop.servo_summary(H, feedforward=False)["ramp_lag_s"]
    d = loop.design(H, feedforward=False)
    assert lag_pos == pytest.approx((1 + d.gains[1]) / d.gains[0], rel=0.02)  # (1 + Kv) / Kp
    assert abs(lag_ff) < 0.05 * lag_pos


# --- the loop against python-control -------------------------------------------------------


@pytest.mark.parametrize("feedforward", [True, False])
@pytest.mark.parametrize("latency", [0, 2])
def test_pointing_equals_forced_response_of_the_servo(feedforward, latency):
    truth = smooth_truth(300, runs=3)
    res = run(truth, feedforward=feedforward, latency_frames=latency, **FREE)
    sys = loop.servo(H, feedforward=feedforward)
    t = np.arange(truth.shape[-1]) * H
    assert res.command.shape == (3, sys.ninputs, 300)
    for i in range(3):
        y = control.forced_response(sys, t, res.command[i]).outputs
        np.testing.assert_allclose(res.pointing[i], np.ravel(y), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(res.error, truth - res.pointing)
    assert res.visible.all()
    # The command is not trivial: the loop followed the path.
    assert np.abs(res.error[:, 100:]).max() < (1e-3 if feedforward else 5e-3) < np.abs(truth).max()


def test_two_axes_each_follow_the_forced_response():
    az = smooth_truth(200)
    el = 0.5 * smooth_truth(200)
    res = run(az, elevation=el, **FREE)
    assert res.pointing.shape == (2, 200) and res.command.shape == (2, 2, 200)
    sys = loop.servo(H)
    t = np.arange(200) * H
    for a in range(2):
        y = np.ravel(control.forced_response(sys, t, res.command[a]).outputs)
        np.testing.assert_allclose(res.pointing[a], y, rtol=0, atol=1e-9)
    assert res.radial.shape == (200,)


# --- the command ------------------------------------------------------------------------------


def steady_rms(res, start=150):
    return float(np.sqrt(np.mean(res.error[..., start:] ** 2)))


def test_feedforward_reduces_the_steady_error_on_a_constant_rate():
    t = np.arange(400) * H
    truth = np.tile(0.05 * t, (4, 1))
    for method in ("standin", "oracle"):
        ff = run(truth, method, feedforward=True, meas_std=1e-5, **FREE)
        pos = run(truth, method, feedforward=False, meas_std=1e-5, **FREE)
        lag = 0.05 * loop.servo_summary(H, feedforward=False)["ramp_lag_s"]
        assert np.mean(pos.error[:, 300:]) == pytest.approx(lag, rel=0.05)
        assert steady_rms(ff, 300) < 0.1 * steady_rms(pos, 300)


def test_latency_compensation_beats_the_stale_prediction():
    truth = smooth_truth(400, runs=4)
    kw = dict(FREE, latency_frames=3, meas_std=2e-5)
    comp = run(truth, latency_compensation=True, **kw)
    stale = run(truth, latency_compensation=False, **kw)
    assert steady_rms(comp) < 0.3 * steady_rms(stale)


def test_oracle_through_the_same_servo_is_the_floor():
    truth = smooth_truth(400, runs=6)
    kw = dict(FREE, latency_frames=1)
    oracle = run(truth, "oracle", **kw)
    tracked = run(truth, **kw)
    assert steady_rms(oracle) < 0.5 * steady_rms(tracked)
    # The oracle's error is the servo's own: with feed-forward, the path's acceleration / wn^2.
    wn = loop.design(H).wn
    assert steady_rms(oracle) < 0.03 / wn**2


def test_hold_before_hand_over_and_before_start_up():
    truth = smooth_truth(100, runs=2)
    res = run(truth, **dict(FREE, startup_s=0.2, initial_offset=5e-4))
    p0 = truth[:, 0] + 5e-4
    n_hold = round(0.2 / H)
    np.testing.assert_allclose(res.command[:, 0, :n_hold], p0[:, None].repeat(n_hold, 1))
    np.testing.assert_array_equal(res.command[:, 1, :n_hold], 0.0)
    np.testing.assert_allclose(res.pointing[:, : n_hold + 1], p0[:, None].repeat(n_hold + 1, 1))
    assert not np.allclose(res.command[:, 0, n_hold], p0)


# --- camera: field of view, acquisition, re-acquisition ------------------------------------


def test_fov_gate_acquires_a_spot_that_enters_the_field_of_view():
    """The pointing starts 4 mrad off with a 3 mrad FOV; the spot drifts in, is acquired, held."""
    t = np.arange(300) * H
    truth = np.tile(0.01 * t, (3, 1))
    res = run(truth, fov_camera=3e-3, initial_offset=4e-3, startup_s=0.0, meas_std=2e-5)
    assert not res.visible[:, 0].any()
    first = np.argmax(res.visible, axis=-1)
    assert np.all(first > 0)
    # Held while unseen, as no hand-over happened yet.
    np.testing.assert_allclose(res.pointing[:, : first.min() + 1], 4e-3, atol=1e-15)
    assert res.visible[:, first.max() :].all()
    assert np.abs(res.error[:, -50:]).max() < 2e-4


def test_fov_gate_coasts_through_a_loss_and_reacquires():
    """The spot jumps out of the FOV for 0.3 s and returns: the tracker coasts, re-acquires."""
    t = np.arange(400) * H
    base = 0.02 * t
    truth = base.copy()
    out = (t >= 3.0) & (t < 3.3)
    truth[out] += 0.02  # a 20 mrad excursion (a glint, the beam blocked): outside a 5 mrad FOV
    res = run(
        np.tile(truth, (2, 1)), fov_camera=5e-3, startup_s=0.0, initial_offset=0.0, meas_std=2e-5
    )
    assert res.visible[:, t < 3.0].all()
    assert not res.visible[:, (t >= 3.05) & (t < 3.3)].any()
    assert res.visible[:, t > 3.6].all()
    # While coasting the gimbal followed the tracker's prediction of the old path.
    coast = (t >= 3.05) & (t < 3.3)
    np.testing.assert_allclose(res.pointing[:, coast], np.tile(base[coast], (2, 1)), atol=2e-4)
    assert np.abs(res.error[:, t > 5.0]).max() < 3e-4


def test_two_axis_gate_is_the_radial_offset():
    """Offsets of 2.5 mrad on each axis: each under a 3 mrad FOV, the radial 3.5 mrad is not."""
    az = np.zeros(50)
    el = np.zeros(50)
    res = run(az, elevation=el, fov_camera=3e-3, initial_offset=2.5e-3, startup_s=0.0)
    assert not res.visible.any()
    one = run(az, fov_camera=3e-3, initial_offset=2.5e-3, startup_s=0.0)
    assert one.visible[0]


# --- limits ---------------------------------------------------------------------------------


def test_rate_and_acceleration_limits_hold_in_a_slew():
    """A 50 mrad initial offset with no gate: the slew is rate- and acceleration-limited."""
    truth = np.zeros((2, 200))
    kw = dict(FREE, initial_offset=0.05, meas_std=1e-5)
    free = run(truth, **kw)
    limited = run(truth, **dict(kw, rate_limit=0.2, accel_limit=3.0))
    rate = np.diff(limited.pointing, axis=-1) / H
    accel = np.diff(limited.pointing, 2, axis=-1) / H**2
    assert np.abs(rate).max() <= 0.2 * (1 + 1e-9)
    assert np.abs(accel).max() <= 3.0 * (1 + 1e-9)
    # The limits bind: the free slew is faster than both.
    assert np.abs(np.diff(free.pointing, axis=-1) / H).max() > 0.4
    assert np.abs(np.diff(free.pointing, 2, axis=-1) / H**2).max() > 6.0
    # And the limited loop still arrives.
    assert np.abs(limited.error[:, -20:]).max() < 1e-4


def test_limits_that_never_bind_change_nothing():
    truth = smooth_truth(200, runs=2)
    free = run(truth, **FREE)
    loose = run(truth, **dict(FREE, rate_limit=1e6, accel_limit=1e6))
    np.testing.assert_allclose(loose.pointing, free.pointing, rtol=0, atol=1e-12)


# --- seeds ----------------------------------------------------------------------------------


def test_a_run_does_not_depend_on_its_batch():
    truth = smooth_truth(150, runs=5)
    five = run(truth, seed=7, **FREE)
    two = run(truth[:2], seed=7, **FREE)
    one = run(truth[0], seed=7, **FREE)
    np.testing.assert_array_equal(two.pointing, five.pointing[:2])
    np.testing.assert_array_equal(one.pointing, five.pointing[0])
    np.testing.assert_array_equal(one.command, five.command[0])
    # Different runs and different seeds see different noise.
    assert not np.array_equal(five.pointing[0], five.pointing[1])
    assert not np.array_equal(run(truth[0], seed=8, **FREE).pointing, one.pointing)
    # A Generator seeds as its SeedSequence does, and is not consumed.
    g = np.random.default_rng(7)
    np.testing.assert_array_equal(run(truth[0], seed=g, **FREE).pointing, one.pointing)


def test_the_tracker_gets_its_own_stream_for_every_row():
    seen = {}

    def recording(method, h, *, runs, seed, **params):
        seen.update(method=method, runs=runs, seed=seed, params=params)
        return StandInKalman(h, runs=runs, seed=seed)

    loop.simulate(
        smooth_truth(10, runs=3),
        H,
        "mine",
        seed=11,
        elevation=smooth_truth(10, runs=3),
        _make=recording,
        meas_std=3e-4,
        process_noise=1e-3,
        **FREE,
    )
    tracker_stream = np.random.SeedSequence(11).spawn(2)[1]
    assert seen["method"] == "mine" and seen["runs"] == 6  # 3 runs x 2 axes
    assert seen["seed"].entropy == tracker_stream.entropy
    assert seen["seed"].spawn_key == tracker_stream.spawn_key
    # Tracker options pass through; the tracker is told the camera's noise.
    assert seen["params"] == {"meas_std": 3e-4, "process_noise": 1e-3}
    loop.simulate(smooth_truth(10), H, "mine", seed=11, _make=recording, tracker_meas_std=1e-4)
    assert seen["params"] == {"meas_std": 1e-4}


def test_leading_axes_are_runs():
    truth = smooth_truth(100, runs=6).reshape(2, 3, 100)
    res = run(truth, seed=3, **FREE)
    flat = run(truth.reshape(6, 100), seed=3, **FREE)
    assert res.pointing.shape == (2, 3, 100) and res.command.shape == (2, 3, 2, 100)
    np.testing.assert_array_equal(res.pointing.reshape(6, 100), flat.pointing)


def test_camera_noise_can_be_given_and_follows_the_stream_map():
    truth = smooth_truth(100, runs=2)
    drawn = run(truth, seed=4, **FREE)
    camera, _ = np.random.SeedSequence(4).spawn(2)
    noise = 2e-4 * np.stack(
        [np.random.default_rng(s).standard_normal(100) for s in camera.spawn(2)]
    )
    np.testing.assert_array_equal(
        run(truth, seed=4, camera_noise=noise, **FREE).pointing, drawn.pointing
    )
    other = run(truth, seed=4, camera_noise=np.zeros_like(truth), **FREE)
    assert not np.array_equal(other.pointing, drawn.pointing)


def test_bad_loop_keywords_are_rejected():
    truth = smooth_truth(20)
    for bad in (
        {"latency_frames": -1},
        {"latency_frames": 1.5},
        {"fov_camera": 0.0},
        {"rate_limit": -1.0},
        {"bandwidth_hz": np.nan},
        {"damping": 0.0},
        {"startup_s": -0.1},
        {"meas_std": np.nan},
        {"initial_offset": np.inf},
    ):
        with pytest.raises(ValueError, match=next(iter(bad))):
            run(truth, **bad)


# --- cost -----------------------------------------------------------------------------------


def test_the_loop_reports_its_own_time_beside_the_trackers():
    res = run(smooth_truth(50, runs=2))
    assert set(res.seconds) == {"tracker", "loop", "frames"}
    assert res.seconds["frames"] == 50 and res.seconds["loop"] > 0 and res.seconds["tracker"] > 0
    assert run(smooth_truth(50, runs=2), "oracle").seconds["tracker"] == 0
    assert loop.frame_cost(runs=3, frames=20) > 0


# --- the real trackers (once aptrack.trackers.make exists) --------------------------------


@pytest.mark.skipif(not real_make_available(), reason="aptrack.trackers.make not there yet")
@pytest.mark.slow
def test_real_kalman_in_the_loop_is_above_the_oracle_floor():
    truth = smooth_truth(500, runs=4)
    oracle = loop.simulate(truth, H, "oracle", seed=0, **FREE)
    kalman = loop.simulate(truth, H, "kalman", seed=0, **FREE)
    assert steady_rms(oracle) < steady_rms(kalman) < 1e-3


# --- figures --------------------------------------------------------------------------------


def test_servo_ignores_the_loop_keywords_that_do_not_shape_it():
    a = loop.servo(H, **loop.DEFAULTS)
    b = loop.servo(H)
    np.testing.assert_array_equal(a.A, b.A)
    np.testing.assert_array_equal(a.B, b.B)


@pytest.mark.parametrize("feedforward", [True, False])
def test_loop_figures_draw(feedforward):
    import matplotlib.pyplot as plt

    from aptrack import loop_plots

    fig = loop_plots.bode_and_step(H, feedforward=feedforward)
    assert len(fig.axes) == 5  # four panels and the loop phase's twin axis
    lines = fig.axes[0].get_lines()
    assert sum(1 for ln in lines if ln.get_label().startswith("from")) == (2 if feedforward else 1)
    plt.close(fig)
    fig = loop_plots.block_diagram(feedforward=feedforward, fov_camera=np.inf)
    assert any("no gate" in t.get_text() for t in fig.axes[0].texts)
    plt.close(fig)
