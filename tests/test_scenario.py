"""Sec. 3's maneuver: each segment's kinematics measured from the samples, joins, eq. (14)-(15)."""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import config, scenario

H = 0.02


@pytest.fixture(scope="module")
def scn(default_config):
    return scenario.build(default_config["scenario"], config.frame_period(default_config))


def kinematics(scn, seg):
    """Speed, heading rate and tangential acceleration from central differences of the samples.

    Samples next to a join are dropped: a difference across it mixes two segments.
    """
    idx = np.flatnonzero(scn.segment == seg)[2:-2]
    y, z = scn.y, scn.z
    vy = (y[idx + 1] - y[idx - 1]) / (2 * H)
    vz = (z[idx + 1] - z[idx - 1]) / (2 * H)
    ay = (y[idx + 1] - 2 * y[idx] + y[idx - 1]) / H**2
    az = (z[idx + 1] - 2 * z[idx] + z[idx - 1]) / H**2
    speed = np.hypot(vy, vz)
    # Signed curvature times speed is the heading rate: (v x a) / |v|^2.
    turn = (vy * az - vz * ay) / speed**2
    tangential = (vy * ay + vz * az) / speed
    return speed, turn, tangential


def test_duration_and_sampling(scn):
    assert scn.t.size == 6000
    assert scn.t[0] == 0.0
    assert scn.t[-1] + H == pytest.approx(120.0)
    np.testing.assert_allclose(np.diff(scn.t), H, rtol=1e-9)
    np.testing.assert_array_equal(scn.segment_starts, [0, 30, 55, 85, 115])


@pytest.mark.parametrize(
    ("seg", "rate_deg_s"), [(0, -6.0), (2, 3.0), (3, -6.0)], ids=["cw6", "acw3", "cw6b"]
)
def test_circles_turn_at_the_paper_rates(scn, seg, rate_deg_s):
    speed, turn, tangential = kinematics(scn, seg)
    # Central differences of a circle underestimate the speed by (w h)^2 / 6 relative: 2e-6.
    np.testing.assert_allclose(speed, 0.2, rtol=1e-5)
    np.testing.assert_allclose(np.rad2deg(turn), rate_deg_s, rtol=1e-5)
    np.testing.assert_allclose(tangential, 0.0, atol=1e-9)
    # Clockwise (as seen from the turntable, y right and z up) is a negative turn.
    assert np.sign(turn).min() == np.sign(turn).max() == np.sign(rate_deg_s)


def test_line_is_uniform(scn):
    speed, turn, tangential = kinematics(scn, 1)
    np.testing.assert_allclose(speed, 0.2, rtol=1e-9)
    np.testing.assert_allclose(turn, 0.0, atol=1e-7)
    np.testing.assert_allclose(tangential, 0.0, atol=1e-7)


def test_last_segment_accelerates_uniformly(scn):
    speed, turn, tangential = kinematics(scn, 4)
    np.testing.assert_allclose(tangential, 0.2, rtol=1e-6)
    np.testing.assert_allclose(turn, 0.0, atol=1e-7)
    t = scn.t[np.flatnonzero(scn.segment == 4)[2:-2]]
    np.testing.assert_allclose(speed, 0.2 + 0.2 * (t - 115.0), rtol=1e-7)


def test_circle_radius_is_speed_over_rate(scn):
    idx = np.flatnonzero(scn.segment == 0)
    # A half turn: the diameter joins the segment's two ends.
    end = scenario.wall_path(
        scenario.segments_from_config(
            {"segments": [{"kind": "circle", "turn_rate_deg_s": -6, "duration_s": 30}]}
        ),
        np.array([30.0]),
        (scn.y[0], scn.z[0]),
        0.0,
        0.2,
    )[0][0]
    diameter = np.hypot(end[0] - scn.y[idx[0]], end[1] - scn.z[idx[0]])
    assert diameter == pytest.approx(2 * 0.2 / np.deg2rad(6.0), rel=1e-12)


def test_joins_are_continuous_in_position_and_velocity(scn):
    step = np.hypot(np.diff(scn.y), np.diff(scn.z))
    # Position: no jump anywhere, including the joins (the step is speed * h, up to 1.2 m/s).
    assert step.max() < 1.25 * H
    for start in scn.segment_starts[1:]:
        k = round(start / H)
        before = np.array([scn.y[k - 1] - scn.y[k - 2], scn.z[k - 1] - scn.z[k - 2]]) / H
        after = np.array([scn.y[k + 1] - scn.y[k], scn.z[k + 1] - scn.z[k]]) / H
        # Backward and forward differences two samples apart differ by about 2 h |a| at most,
        # |a| <= v w = 0.021 m/s^2 here; a velocity jump (heading or speed) would be >= 1e-2.
        assert np.linalg.norm(after - before) < 3 * H * 0.25


def test_segment_of_each_sample(scn):
    counts = np.bincount(scn.segment)
    np.testing.assert_array_equal(counts, [1500, 1250, 1500, 1500, 250])


def test_eq14_hand_worked_values():
    # A 3-4-5 triangle: spot 4 m along the wall, wall 3 m away, 5 m up.
    az, el = scenario.turntable_angles(3.0, 4.0, 5.0)
    assert az == pytest.approx(np.arctan(3 / 4))  # 36.87 deg
    assert el == pytest.approx(np.pi / 4)  # horizontal range 5 m, height 5 m
    az, el = scenario.turntable_angles(10.0, 0.0, 0.0)
    assert az == pytest.approx(np.pi / 2)
    assert el == 0.0


def test_eq15_hand_worked_values():
    # Tracker offset Z1 = 1 m: Z1 + Z2 = 4 m against L = 4 m gives 45 deg.
    az, el = scenario.tracker_angles(4.0, 1.0, 3.0, np.sqrt(32.0))
    assert az == pytest.approx(np.pi / 4)
    assert el == pytest.approx(np.pi / 4)
    # Below the turntable the elevation is negative.
    _, el = scenario.tracker_angles(4.0, 1.0, 3.0, -np.sqrt(32.0))
    assert el == pytest.approx(-np.pi / 4)


def test_azimuth_is_continuous_across_the_perpendicular():
    # The printed arctan(L / Z) jumps by pi where Z changes sign; arctan2 does not.
    az, _ = scenario.tracker_angles(10.0, 0.0, np.array([-1e-3, 0.0, 1e-3]), np.zeros(3))
    assert np.ptp(az) < 1e-3


def test_scenario_angles_follow_eq15(scn, default_config):
    geo = default_config["scenario"]["geometry"]
    k = 1234
    offset = geo["Z1_m"] + scn.y[k]
    assert scn.azimuth[k] == pytest.approx(np.arctan(geo["L_m"] / offset))
    assert scn.elevation[k] == pytest.approx(np.arctan(scn.z[k] / np.hypot(geo["L_m"], offset)))
    assert scn.turntable_azimuth[k] == pytest.approx(np.arctan(geo["L_m"] / scn.y[k]))


def test_save_load_round_trip(scn, default_config, tmp_path):
    path = tmp_path / "scenario.csv"
    scenario.save(scn, path)
    back = scenario.load(path, default_config["scenario"])
    for col in scenario.Scenario.COLUMNS:
        np.testing.assert_array_equal(getattr(back, col), getattr(scn, col))
    assert back.labels == scn.labels
    scenario.save(back, tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == path.read_bytes()
