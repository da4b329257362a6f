"""Every stage after the scenario's takes a Trajectory: a path that is not the wall runs through."""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import config, evaluate, experiment, measure, scenario, trajectory


def _arc(h: float, seconds: float = 12.0) -> trajectory.Trajectory:
    """A line of sight unlike the wall's: a slow azimuth sweep speeding up, a nodding elevation."""
    t = np.arange(round(seconds / h)) * h
    return trajectory.Trajectory(
        t=t,
        azimuth=1.0 + 0.02 * t + 5e-4 * t**2,
        elevation=0.6 + 0.01 * np.sin(0.5 * t),
        source={"source": "test", "what": "an arc"},
    )


@pytest.fixture
def cfg(tiny_config_file):
    return config.load(tiny_config_file)


def test_from_scenario_passes_the_wall_angles_through_unchanged(cfg):
    scn = scenario.build(cfg["scenario"])
    traj = trajectory.from_scenario(scn)
    assert traj.azimuth is scn.azimuth and traj.elevation is scn.elevation and traj.t is scn.t
    assert list(traj.segment_starts) == list(scn.segment_starts)
    assert traj.segment_labels == scn.labels and traj.source["source"] == "wall"
    by_scn, by_traj = measure.measurements(scn, cfg), measure.measurements(traj, cfg)
    assert all(by_scn[k].tobytes() == by_traj[k].tobytes() for k in ("t", "truth", "z"))


@pytest.mark.parametrize("variant", ["kalman", "rls_pf"])
def test_a_trajectory_that_is_not_the_wall_runs_measure_track_evaluate(cfg, variant):
    traj = _arc(float(cfg["scenario"]["h"]))
    data = measure.measurements(traj, cfg)
    # The sensor saw this trajectory, not the wall (whose azimuth starts near 0, not 1 rad).
    np.testing.assert_array_equal(data["truth"], np.stack([traj.azimuth, traj.elevation]))
    assert data["t"] is traj.t and data["z"].shape == (2, 2, traj.t.size)
    _, result = experiment.run_variant(cfg, variant, data["z"])
    errors = evaluate.tracking_errors(data["truth"], result.predicted)
    per_run = evaluate.run_indicators(errors, data["t"], cfg)
    rmse = per_run["radial"]["rmse"]
    sigma = cfg["measurement"]["meas_std_mrad"] * 1e-3
    # Tracked: the error is of the noise's order (a tracker fed the wall's angles, or scored
    # against them, would be off by the ~1 rad between the two paths).
    assert np.all(np.isfinite(rmse)) and np.all(rmse < 10 * sigma)
    assert np.all(per_run["radial"]["acquired"] == 1.0)


def test_a_window_of_a_trajectory_without_marks_starts_at_its_own_start(cfg):
    from aptrack import modelpaths

    traj = _arc(float(cfg["scenario"]["h"]))
    t, truth, starts, params = modelpaths.window(traj, (2.0, 5.0), 1.0)
    k = round(2.0 / traj.h)
    np.testing.assert_array_equal(truth[0], traj.azimuth[k : k + t.size])
    assert t[0] == 0.0 and t.size == round(5.0 / traj.h)
    assert list(starts) == [0.0] and params is None
