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
    scn = scenario.build(cfg["scenario"], config.frame_period(cfg))
    traj = trajectory.from_scenario(scn)
    assert traj.azimuth is scn.azimuth and traj.elevation is scn.elevation and traj.t is scn.t
    assert list(traj.segment_starts) == list(scn.segment_starts)
    assert traj.segment_labels == scn.labels and traj.source["source"] == "wall"
    by_scn, by_traj = measure.measurements(scn, cfg), measure.measurements(traj, cfg)
    assert all(by_scn[k].tobytes() == by_traj[k].tobytes() for k in ("t", "truth", "z"))


@pytest.mark.parametrize("variant", ["kalman", "rls_pf"])
def test_a_trajectory_that_is_not_the_wall_runs_measure_track_evaluate(cfg, variant):
    traj = _arc(config.frame_period(cfg))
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

    traj = _arc(config.frame_period(cfg))
    t, truth, starts, params = modelpaths.window(traj, (2.0, 5.0), 1.0)
    k = round(2.0 / traj.h)
    np.testing.assert_array_equal(truth[0], traj.azimuth[k : k + t.size])
    assert t[0] == 0.0 and t.size == round(5.0 / traj.h)
    assert list(starts) == [0.0] and params is None


def _bands(t: np.ndarray) -> dict:
    """Fig. 4's error bands for both of Tab. 1's trackers: flat, only their layout matters."""
    out = {"t": t}
    for tracker in ("rls_pf", "kalman"):
        for axis in ("azimuth", "elevation"):
            key = f"{tracker}_{axis}"
            out.update({f"{key}_run": 1e-4 * np.ones_like(t), f"{key}_index": np.array(0)})
            for band, level in (("median", 0.0), ("p05", -1e-4), ("p95", 1e-4)):
                out[f"{key}_{band}"] = level * np.ones_like(t)
    return out


def _joins(fig) -> list[float]:
    """The dotted vertical lines of a figure's first panel: the joins it marks."""
    return sorted(
        float(line.get_xdata()[0]) for line in fig.axes[0].lines if line.get_linestyle() == ":"
    )


def test_fig4_marks_the_joins_a_trajectory_that_is_not_the_wall_carries(
    cfg, tiny_config_file, tmp_path
):
    import json

    from aptrack import cli, plots, store

    arc = _arc(config.frame_period(cfg))
    marks = [0.0, 4.0, 9.5]  # not the tiny wall's joins (3, 5, 8, 11 s)
    path = tmp_path / "arc.npz"
    store.save_npz(path, t=arc.t, azimuth=arc.azimuth, elevation=arc.elevation,
                   segment_starts=np.array(marks), source=np.array(json.dumps(arc.source)))
    back = cli._read_trajectory(cfg, str(path))
    assert list(back.segment_starts) == marks and back.source == arc.source
    np.testing.assert_array_equal(back.azimuth, arc.azimuth)
    fig = plots.fig4_tracking_error(_bands(arc.t), back.segment_starts, 3e-3)
    assert _joins(fig) == marks[1:]
    # A trajectory without marks: no joins drawn, and the title does not promise them.
    unmarked = tmp_path / "unmarked.npz"
    store.save_npz(unmarked, t=arc.t, azimuth=arc.azimuth, elevation=arc.elevation)
    bare = plots.fig4_tracking_error(
        _bands(arc.t), cli._read_trajectory(cfg, str(unmarked)).segment_starts, 3e-3
    )
    assert _joins(bare) == [] and "joins" not in bare._suptitle.get_text()
    # The CLI's fig4 draws from the trajectory's file, whichever source made it.
    bands = tmp_path / "bands.npz"
    store.save_npz(bands, **_bands(arc.t))
    out = tmp_path / "fig4.png"
    argv = ["fig4", "--config", str(tiny_config_file), "--data", str(bands),
            "--trajectory", str(path), "--out", str(out)]
    assert cli.main(argv) == 0 and out.stat().st_size > 0 and out.with_suffix(".svg").exists()


def test_the_wall_trajectory_file_gives_fig4_the_wall_joins(cfg, tmp_path):
    from aptrack import cli

    scn = scenario.build(cfg["scenario"], config.frame_period(cfg))
    path = tmp_path / "scenario.csv"
    scenario.save(scn, path)
    marks = cli._read_trajectory(cfg, str(path)).segment_starts
    assert list(marks) == [0.0, 3.0, 5.0, 8.0, 11.0]
