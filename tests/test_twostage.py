"""The two-stage sensor: the hand-over rule, the coarse loop, which camera drives, config errors."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from aptrack import config, loop, twostage

H = 0.02


def _seq(text: str) -> np.ndarray:
    """A fed sequence from a string: '1' = the tracker was given a fine measurement."""
    return np.array([c == "1" for c in text])


# A hand-made sequence and the drivers worked out by hand for lose 2, regain 3 ('c' = coarse):
# start coarse; 2 fed then a miss are not enough, 3 fed in a row hand to fine at the third; 1 miss
# does not hand back; 2 misses do, at the second; 2 fed then a miss are not enough to come back;
# 3 are; 2 misses hand to coarse again.
FED = "0110111011001101110000"
WANT = "ccccccfffffccccccffccc"


def test_the_rule_hands_over_with_its_hysteresis_on_a_hand_made_sequence():
    got = twostage.drivers(_seq(FED)[None], lose_frames=2, regain_frames=3)[0]
    assert "".join("c" if c else "f" for c in got) == WANT


@pytest.mark.parametrize(("lose", "regain"), [(1, 1), (1, 3), (2, 1), (3, 3), (2, 2)])
def test_a_wrong_rule_does_not_give_the_hand_made_drivers(lose, regain):
    got = twostage.drivers(_seq(FED)[None], lose_frames=lose, regain_frames=regain)[0]
    assert "".join("c" if c else "f" for c in got) != WANT


def test_a_rule_that_does_not_reset_its_count_fails_the_sequence():
    class NoReset(twostage.HandOver):
        def step(self, fed, fix=None):
            counting = np.where(self.coarse, fed, ~fed)
            self.count = np.where(counting, self.count + 1, self.count)  # never reset: wrong
            switch = self.count >= np.where(self.coarse, self.regain, self.lose)
            self.coarse = self.coarse ^ switch
            self.count = np.where(switch, 0, self.count)
            return self.coarse.copy()

    rule = NoReset(1, 2, 3)
    got = "".join("c" if rule.step(np.array([f]))[0] else "f" for f in _seq(FED))
    assert got != WANT


def test_the_coarse_camera_takes_the_gimbal_only_with_a_fix():
    fed = _seq("1111" + "0" * 8)[None]
    fix = _seq("1111" + "0000" + "1111")[None]
    got = twostage.drivers(fed, lose_frames=2, regain_frames=2, fix=fix)[0]
    # Fine from the second frame; the misses reach 2 at frame 5 but the coarse has no fix until
    # frame 8: the tracker keeps the gimbal (coasting) until then.
    assert "".join("c" if c else "f" for c in got) == "cfff" + "ffff" + "cccc"


def test_alpha_beta_is_the_kalman_filters_steady_state():
    T, r, q = 0.1, 1e-3, 1e-4
    F = np.array([[1.0, T], [0.0, 1.0]])
    Q = q * np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
    P = np.eye(2)
    for _ in range(2000):  # the Riccati recursion by hand: predict, update
        P = F @ P @ F.T + Q
        K = P[:, 0] / (P[0, 0] + r**2)
        P = P - np.outer(K, P[0])
    alpha, beta = twostage.alpha_beta(T, r, q)
    assert alpha == pytest.approx(K[0], rel=1e-6)
    assert beta == pytest.approx(K[1] * T, rel=1e-6)


def test_the_coarse_estimator_follows_a_ramp_exactly_without_noise():
    est = twostage.CoarseEstimator(3, 0.1, *twostage.alpha_beta(0.1, 1e-3, 1e-4))
    rate = np.array([0.05, -0.02, 0.0])
    for j in range(20):
        est.update(0.3 + rate * 0.1 * j, 0.1 * j)
    angle, r = est.command(2.05)
    np.testing.assert_allclose(r, rate, atol=1e-12)
    np.testing.assert_allclose(angle, 0.3 + rate * 2.05, atol=1e-12)


def _path(runs=2, frames=300):
    t = np.arange(frames) * H
    az = np.broadcast_to(0.3 + 0.02 * np.sin(0.5 * t), (runs, frames))
    el = np.broadcast_to(0.4 + 0.01 * np.cos(0.3 * t), (runs, frames))
    return az, el


def test_the_single_camera_is_the_default_and_two_stage_changes_nothing_without_a_loss():
    az, el = _path()
    base = loop.simulate(az, H, "kalman", seed=3, elevation=el)
    single = loop.simulate(az, H, "kalman", seed=3, elevation=el, sensor="single")
    two = loop.simulate(az, H, "kalman", seed=3, elevation=el, sensor="two_stage")
    assert base.coarse is None and single.coarse is None
    np.testing.assert_array_equal(base.pointing, single.pointing)
    # The default 1 mrad offset: the fine camera holds the spot throughout; the coarse camera
    # drives only the start-up frames, while the gimbal holds anyway.
    np.testing.assert_array_equal(base.pointing, two.pointing)
    assert two.coarse[:, :10].all() and not two.coarse[:, 10:].any()


def test_the_coarse_camera_drives_until_the_hand_over_then_the_tracker_does():
    """A 15 mrad offset per axis: outside the fine field, inside the coarse one."""
    az, el = _path()
    single = loop.simulate(az, H, "oracle", seed=1, elevation=el, initial_offset=0.015)
    r = loop.simulate(
        az, H, "oracle", seed=1, elevation=el, initial_offset=0.015, sensor="two_stage"
    )
    # Which camera drives: the rule on the frames the tracker was fed (latency 1).
    fed = np.concatenate([np.zeros((2, 1), dtype=bool), r.visible[:, :-1]], axis=1)
    np.testing.assert_array_equal(r.coarse, twostage.drivers(fed, 5, 10))
    assert r.coarse[:, 0].all() and not r.coarse[:, -1].any()
    # Fine frames are commanded by the tracker (here the oracle, as in the single-camera loop),
    # coarse frames after the start-up by the coarse camera's loop, which differs.
    start = 10
    fine = ~r.coarse
    fine[:, :start] = False
    cmd, cmd_oracle = r.command[:, :, 0], single.command[:, :, 0]
    on_fine = np.repeat(fine[:, None], 2, 1)
    np.testing.assert_array_equal(cmd[on_fine], cmd_oracle[on_fine])
    coarse = r.coarse.copy()
    coarse[:, :start] = False
    assert coarse.any()
    on_coarse = np.repeat(coarse[:, None], 2, 1)
    assert not np.allclose(cmd[on_coarse], cmd_oracle[on_coarse])
    # A tracker on the single camera never finds the spot; on the two-stage sensor it ends in lock.
    kw = {"seed": 1, "elevation": el, "initial_offset": 0.015}
    assert not loop.simulate(az, H, "kalman", **kw).visible.any()
    two = loop.simulate(az, H, "kalman", **kw, sensor="two_stage")
    assert two.visible[:, -50:].all() and not two.coarse[:, -50:].any()


def test_a_blackout_hides_the_spot_from_the_fine_camera():
    az, el = _path(frames=200)
    r = loop.simulate(az, H, "kalman", seed=0, elevation=el, blackout_s=[1.0, 1.5])
    t = np.arange(200) * H
    inside = (t >= 1.0 - 1e-9) & (t < 1.5 - 1e-9)
    assert not r.visible[:, inside].any()
    assert r.visible[:, ~inside & (t > 0.1)].all()


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda c: c["loop"].update(sensor="three"), "loop.sensor"),
        (lambda c: c["loop"].update(lose_frames=0), "loop.lose_frames"),
        (lambda c: c["loop"].update(regain_frames=2.5), "loop.regain_frames"),
        (lambda c: c["loop"].update(handback="restart"), "loop.handback"),
        (lambda c: c["loop"].update(sensor="two_stage", regain_frames=1), "loop.regain_frames"),
        (
            lambda c: c["airborne"]["handover"].update(handbacks=["reinit", "reinit"]),
            "airborne.handover.handbacks",
        ),
        (lambda c: c["loop"].update(coarse_fov=-1.0), "loop.coarse_fov"),
        (lambda c: c["loop"].update(blackout_s=[6.0, 5.0]), "loop.blackout_s"),
        (lambda c: c["loop"].update(unknown_key=1), "loop.unknown_key"),
        (
            lambda c: c["airborne"]["handover"].update(conditions=["still", "feedforward"]),
            "airborne.handover.conditions[1]",
        ),
        (
            lambda c: c["airborne"]["handover"].update(variants=["rls_pf", "singer"]),
            "airborne.handover.variants[1]",
        ),
        (
            lambda c: c["airborne"]["handover"]["cases"].update(x={"loop.nothing": 1}),
            "airborne.handover.cases.x",
        ),
        (
            lambda c: c["airborne"]["handover"]["cases"].update(x={"loop.blackout_s": [2, 1]}),
            "airborne.handover.cases.x",
        ),
    ],
)
def test_bad_sensor_values_name_their_key(mutate, key):
    cfg = copy.deepcopy(config.load(config.DEFAULT_CONFIG))
    mutate(cfg)
    with pytest.raises(config.ConfigError) as err:
        config.validate(cfg)
    assert err.value.key == key, str(err.value)
    assert "\n" not in str(err.value)


def _fed_with_gap(S=3, T=200, jump=5e-3):
    """A smooth path seen with noise, a 30-frame gap, then 5 mrad from where a coast goes."""
    rng = np.random.default_rng(0)
    t = np.arange(T) * H
    truth = 0.3 + 0.05 * t + 0.01 * t**2 + np.zeros((S, 1))
    z = truth + 2e-4 * rng.standard_normal((S, T))
    z[:, 100:130] = np.nan
    z[:, 130:] += jump
    return z


def _stepped(f, z, restart_at=None, which=None):
    out = []
    for k in range(z.shape[1]):
        if k == restart_at:
            f.restart(which)
        f.update(z[:, k])
        out.append(f.predict())
    return np.array(out).T


def test_a_restarted_kalman_run_is_a_new_hand_over_and_the_others_are_untouched():
    from aptrack import trackers

    z = _fed_with_gap()
    which = np.array([True, False, True])
    kw = {"runs": 3, "seed": 0, "meas_std": 2e-4}
    restarted = _stepped(trackers.make("kalman", H, **kw), z, 130, which)
    resumed = _stepped(trackers.make("kalman", H, **kw), z, None)
    late = z.copy()
    late[:, :130] = np.nan  # a filter that first sees the spot at frame 130
    fresh = _stepped(trackers.make("kalman", H, **kw), late)
    np.testing.assert_array_equal(restarted[which, 130:], fresh[which, 130:])
    np.testing.assert_array_equal(restarted[~which], resumed[~which])
    assert not np.allclose(restarted[which, 130:140], resumed[which, 130:140])


def test_both_pf_engines_restart_alike_weights_included():
    """The compiled PF keeps its weights in a pool with their sum: a restart that left them
    (or the numpy engine's log-weights) as they were would part the engines."""
    from aptrack import trackers

    z = _fed_with_gap()
    which = np.array([True, False, True])
    out = {
        engine: _stepped(
            trackers.make("rls_pf", H, runs=3, seed=1, engine=engine, meas_std=2e-4), z, 130, which
        )
        for engine in ("numpy", "numba")
    }
    np.testing.assert_allclose(out["numpy"], out["numba"], rtol=0, atol=1e-9)
    resumed = _stepped(trackers.make("rls_pf", H, runs=3, seed=1, meas_std=2e-4), z)
    assert not np.allclose(out["numba"][which, 130:135], resumed[which, 130:135])
    # The restarted runs track the spot where it reappeared from their first frames.
    assert np.abs(out["numba"][which, 131:140] - z[which, 132:141]).max() < 2e-3


def _jump_path(runs=2, frames=300, at=150, jump=8e-3):
    az, el = _path(runs, frames)
    az = az.copy()
    az[:, at:] += jump  # the target steps out of the 5 mrad fine field, inside the coarse one
    return az, el


def _recording_make(calls):
    from aptrack import trackers

    def make(method, h, **kw):
        f = trackers.make(method, h, **kw)
        restart = f.restart

        def recorded(runs):
            calls.append(np.asarray(runs).copy())
            restart(runs)

        f.restart = recorded
        return f

    return make


@pytest.mark.parametrize("handback", ["reinit", "resume"])
def test_the_hand_back_restarts_the_tracker_only_when_reinit_and_after_a_lost_track(handback):
    az, el = _jump_path()
    calls = []
    r = loop.simulate(
        az, H, "kalman", seed=2, elevation=el, sensor="two_stage", handback=handback,
        _make=_recording_make(calls),
    )
    # The coarse camera drove at the start (acquisition) and once more after the step.
    to_coarse = (np.diff(r.coarse.astype(int), axis=-1) == 1).sum(axis=-1)
    np.testing.assert_array_equal(to_coarse, [1, 1])
    assert not r.coarse[:, -20:].any()
    if handback == "resume":
        assert calls == []
        return
    # One restart per run (both axes' rows), not at the acquisition's first hand-over.
    assert len(calls) >= 1
    rows = np.sum(calls, axis=0)
    np.testing.assert_array_equal(rows, np.ones(4))


def _blind_coast(coast, frames=400):
    """A 2 s blackout from 2 s, bridged by a tracker whose model carries a wrong jerk.

    ``kalman_params`` (0, 0.05) is a Kalman filter with b = 50 mrad/s^3 where the path has
    none (an identified b as noisy as rls_pf's can be): in track the fine camera corrects it;
    its own coast over the 2 s errs by b t^3 / 6 = 67 mrad, beyond the 25 mrad coarse field.
    """
    az, el = _path(frames=frames)
    return loop.simulate(
        az, H, "kalman", seed=4, elevation=el, sensor="two_stage", blackout_s=[2.0, 4.0],
        coast=coast, kalman_params=[0.0, 0.05],
    )


def test_the_rate_memory_bridges_a_blackout_that_the_models_coast_never_recovers_from():
    model, rate = _blind_coast("model"), _blind_coast("rate")
    after = slice(round(4.0 / H), None)
    # The previous rule: the model's coast carries the line of sight out of the coarse field,
    # and with no camera on the spot it runs on (the error grows to the end).
    assert not model.visible[:, -50:].any()
    assert np.hypot(*np.moveaxis(model.error, 1, 0))[:, after].min() > 25e-3
    # The rate memory: the spot is inside the coarse field when the blackout ends (the wrong
    # model biases the tracker's rate in track too, so not the fine one), re-acquired, and the
    # tracker has the gimbal again.
    radial = np.hypot(*np.moveaxis(rate.error, 1, 0))
    assert radial[:, after].max() < 25e-3
    assert rate.visible[:, -50:].all() and not rate.coarse[:, -50:].any()


def test_the_rate_memory_carries_the_switching_frames_set_point_at_its_rate():
    r = _blind_coast("rate")
    t = np.arange(r.coarse.shape[-1]) * H
    dark = (t >= 2.0) & (t < 4.0)
    # The coarse stage takes the gimbal, without a fix, lose_frames after the last fed frame
    # (with latency 1, frame 101 is the first not fed): frame 105, and keeps it to the end.
    switch = round(2.0 / H) + 5
    assert r.coarse[:, switch : round(4.0 / H)].all()
    assert not r.coarse[:, switch - 1].any()
    held = dark & (np.arange(t.size) >= switch)
    angle, rate_cmd = r.command[:, :, 0], r.command[:, :, 1]  # (runs, axes, T)
    # The rate set-point is constant and the angle moves at it, frame to frame, exactly.
    first = rate_cmd[..., [switch]].repeat(held.sum(), -1)
    np.testing.assert_array_equal(rate_cmd[..., held], first)
    step = np.diff(angle[..., held], axis=-1)
    np.testing.assert_allclose(step, rate_cmd[..., held][..., 1:] * H, rtol=1e-9, atol=1e-15)


def test_the_coast_option_is_checked():
    with pytest.raises(ValueError, match="coast"):
        twostage.options({"coast": "hold"})


def test_the_oracle_keeps_the_truth_through_a_blind_coast():
    az, el = _path(frames=400)
    kw = {"seed": 4, "elevation": el, "sensor": "two_stage", "blackout_s": [2.0, 4.0]}
    rate, model = (loop.simulate(az, H, "oracle", coast=c, **kw) for c in ("rate", "model"))
    np.testing.assert_array_equal(rate.pointing, model.pointing)
    # Neither camera has the spot: the oracle keeps the gimbal (the coarse stage never drives
    # after the acquisition) and its error stays the servo's own.
    assert not rate.coarse[:, 20:].any()
    assert np.abs(rate.error[..., 20:]).max() < 1e-3
