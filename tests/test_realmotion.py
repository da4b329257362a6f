"""Real motion in the pipeline: trajectories measured, tracked and scored into their own Tab. 1."""

from __future__ import annotations

import copy
import json
import re
import time
import tracemalloc
from collections import Counter

import numpy as np
import pytest
import yaml
from conftest import CONFIG, tiny_config

from aptrack import config, experiment, realmotion, trackers
from aptrack import trajectory as tr
from aptrack.config import ConfigError

H = 0.02
SHORT = {  # 10 s of a carrier aircraft: the smallest real trajectory that exercises every stage
    "source": "adsb",
    "sample": "military/aircraft_carrier",
    "station": [32.6991, -117.2153, 8.0],
    "window_s": [10830, 10],
}


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def test_noise_streams_are_the_names_own(cfg):
    data = realmotion.build({**cfg, "trajectories": {"short": SHORT}}, "short")
    a = realmotion.measurements(data, cfg, "short")
    b = realmotion.measurements(data, cfg, "short")
    c = realmotion.measurements(data, cfg, "other")
    np.testing.assert_array_equal(a["z"], b["z"])
    assert a["z"].shape == (cfg["real_motion"]["runs"], 2, data["t"].size)
    assert not np.allclose(a["z"], c["z"])
    # the noise is the sensor's: std meas_std_mrad per axis
    noise = (a["z"] - a["truth"][None]).ravel()
    assert abs(noise.std() / (cfg["measurement"]["meas_std_mrad"] * 1e-3) - 1) < 0.05
    # and from none of the paper's streams
    seeds = {tuple(realmotion.noise_seed(cfg["seed"], n).entropy) for n in ("a", "b", "paper")}
    assert len(seeds) == 3


def test_a_stages_trigger_holds_only_its_own_trajectory(cfg):
    one = realmotion.sections(cfg, "belevingsvlucht", "seed", "trackers", variant="kalman")
    more = {**cfg, "trajectories": {**cfg["trajectories"], "new": SHORT}}
    changed = copy.deepcopy(cfg)
    changed["trajectories"]["cbers2"]["pass"] = 1
    assert realmotion.sections(more, "belevingsvlucht", "seed", "trackers", variant="kalman") == one
    assert (
        realmotion.sections(changed, "belevingsvlucht", "seed", "trackers", variant="kalman") == one
    )
    assert "cbers2" not in one and "kalman" in one


@pytest.mark.parametrize(
    ("entry", "key", "problem"),
    [
        ({**SHORT, "sample": "military/no_such"}, "sample", "no sample"),
        ({**SHORT, "colour": "red"}, "colour", "unknown key"),
        ({**SHORT, "station": [32.7, -117.2]}, "station", ""),
        ({"source": "tle", "catalog": 1, "station": [0, 0, 0]}, "catalog", "verification"),
        ({"source": "moon"}, "source", ""),
    ],
)
def test_a_bad_entry_is_one_line_at_load(cfg, tmp_path, entry, key, problem):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**cfg, "trajectories": {"bad": entry}}, sort_keys=False))
    with pytest.raises(ConfigError) as err:
        config.load(path)
    line = str(err.value)
    assert "\n" not in line and line.startswith(f"config error: trajectories.bad.{key}: ")
    assert problem in line


def test_real_motion_variants_are_checked(cfg):
    bad = {**cfg, "real_motion": {"runs": 30, "variants": ["rls_pf", "nope"]}}
    with pytest.raises(ConfigError, match=r"real_motion.variants\[1\]"):
        config.validate(bad)
    bad = {**cfg, "real_motion": {"runs": 30, "variants": ["kalman_tuned"]}}
    with pytest.raises(ConfigError, match="tuned"):
        config.validate(bad)


def test_metrics_and_diagnosis_on_a_short_trajectory(cfg):
    small = {
        **cfg,
        "trajectories": {"short": SHORT},
        "real_motion": {"runs": 3, "variants": ["rls_pf", "kalman"]},
    }
    small["trackers"] = {**cfg["trackers"], "n_particles": 200}
    data = realmotion.build(small, "short")
    meas = realmotion.measurements(data, small, "short")
    tracks = {v: realmotion.track(small, v, meas["z"]) for v in ("rls_pf", "kalman")}
    res = realmotion.metrics(small, "short", data, meas, tracks)
    assert len(res["indicators"]) == 2 * 3 * 4
    assert {r["trajectory"] for r in res["indicators"]} == {"short"}
    assert [r["numerator"] for r in res["ratios"]] == ["kalman"] * 12
    assert [d["tracker"] for d in res["diagnostics"]] == ["rls_pf", "kalman"]
    assert all(set(d) == set(realmotion.DIAGNOSTIC_COLUMNS) for d in res["diagnostics"])
    assert res["bands"]["kalman__radial__median"].shape == data["t"].shape


def test_closed_loop_job_trigger_holds_its_trajectory_and_the_loops_own_keys(cfg):
    one = realmotion.closed_sections(cfg, "belevingsvlucht", "kalman")
    more = {**cfg, "trajectories": {**cfg["trajectories"], "new": SHORT}}
    assert realmotion.closed_sections(more, "belevingsvlucht", "kalman") == one
    # Tab. 1's closed-loop variant list is the pipeline's, not the loop's: no rerun
    other = copy.deepcopy(cfg)
    other["loop"]["variants"] = ["kalman"]
    assert realmotion.closed_sections(other, "belevingsvlucht", "kalman") == one
    # the servo's bandwidth is the loop's: a rerun
    other["loop"]["bandwidth_hz"] = 2.0
    assert realmotion.closed_sections(other, "belevingsvlucht", "kalman") != one
    assert '"variant":"oracle"' in realmotion.closed_sections(cfg, "belevingsvlucht", "oracle")
    assert realmotion.closed_names(cfg) == [n for n in cfg["trajectories"] if n != "paper"]
    # an override of the trajectories' loop is the loop's: a rerun, and the loop it runs
    two = copy.deepcopy(cfg)
    two["real_motion"]["closed"]["overrides"] = {"loop.sensor": "two_stage"}
    assert realmotion.closed_sections(two, "belevingsvlucht", "kalman") != one
    assert realmotion.closed_config(two)["loop"]["sensor"] == "two_stage"
    assert realmotion.closed_config(cfg)["loop"]["sensor"] == cfg["loop"]["sensor"]


def test_closed_loop_on_a_trajectory_is_paired_and_scored(cfg):
    small = {
        **cfg,
        "trajectories": {"short": SHORT},
        "real_motion": {**cfg["real_motion"], "runs": 3, "variants": ["kalman"],
                        "closed": {"variants": ["kalman", "oracle"]}},
    }
    data = realmotion.build(small, "short")
    meas = realmotion.measurements(data, small, "short")
    closed = {v: realmotion.track_closed(small, v, meas) for v in ("kalman", "oracle")}
    assert closed["kalman"]["pointing"].shape == meas["z"].shape
    # paired: the camera's noise is the open loop's, run by run (experiment.run_closed's rule),
    # so the same runs reproduce the same pointing and other noise another
    again = realmotion.track_closed(small, "kalman", meas)
    np.testing.assert_array_equal(again["pointing"], closed["kalman"]["pointing"])
    shifted = {**meas, "z": meas["z"][[1, 2, 0]]}
    assert not np.allclose(
        realmotion.track_closed(small, "kalman", shifted)["pointing"][0], again["pointing"][0]
    )
    res = realmotion.metrics(
        small, "short", data, meas, {v: {"predicted": c["pointing"]} for v, c in closed.items()}
    )
    rmse = {r["tracker"]: r["mean"] for r in res["indicators"]
            if r["axis"] == "radial" and r["indicator"] == "rmse"}
    # the oracle commands the truth: only the servo's lag is left, below the tracker's error
    assert 0 < rmse["oracle"] < rmse["kalman"]
    assert [d["tracker"] for d in res["diagnostics"]] == ["kalman", "oracle"]
    assert res["diagnostics"][1]["process_noise"] == ""
    # no PF here: the ratios are over the first tracker
    assert {(r["numerator"], r["denominator"]) for r in res["ratios"]} == {("oracle", "kalman")}
    with pytest.raises(ConfigError, match=r"real_motion\.closed\.variants"):
        realmotion.track_closed(small, "rls_pf", meas)


def test_interpolation_comparison_measures_the_second_fit(cfg):
    small = {
        **cfg,
        "trajectories": {"short": SHORT},
        "real_motion": {**cfg["real_motion"], "runs": 3, "variants": ["kalman"],
                        "interpolation": {"runs": 2, "variants": ["kalman"]}},
    }
    data = realmotion.build(small, "short")
    meas = realmotion.measurements(data, small, "short")
    tracks = {"kalman": realmotion.track(small, "kalman", meas["z"])}
    (row,) = realmotion.interpolation_comparison(small, "short", data, meas, tracks)
    assert (row["main"], row["second"], row["runs"]) == ("quintic_smoothing", "quintic_interp", 2)
    alt = realmotion.second_method(small, "short", data)
    assert alt.source["window_s"] == json.loads(str(data["source"]))["window_s"]
    d_el = alt.elevation - data["elevation"]
    assert row["elevation_diff_max"] == pytest.approx(np.abs(d_el).max())
    # two fits of the same fixes: apart, but by less than the fixes' 5 m at 4 km and more
    assert 0 < row["sky_diff_rms"] <= row["sky_diff_max"] < 5.0 / 4000
    # the interpolating fit turns the fixes' errors into acceleration
    assert row["sky_accel_max_second"] > row["sky_accel_max_main"]
    assert row["rmse_main_low_mrad"] <= row["rmse_main_mrad"] <= row["rmse_main_high_mrad"]
    assert row["ratio_low"] <= row["ratio"] <= row["ratio_high"] and row["ratio"] > 0
    # the first fit's side is the open loop's own tracks on those runs
    per_run, _ = experiment.evaluate(
        meas["truth"], meas["t"], {"k": tracks["kalman"]["predicted"][:2]}, small
    )
    assert row["rmse_main_mrad"] == pytest.approx(1e3 * per_run["k"]["radial"]["rmse"].mean())


@pytest.mark.parametrize(
    ("study", "key"),
    [
        ({"closed": {"variants": ["nope"]}}, r"real_motion.closed.variants\[0\]"),
        ({"closed": {"variants": ["kalman_tuned"]}}, r"real_motion.closed.variants\[0\]: .*tuned"),
        ({"interpolation": {"runs": 2, "variants": ["rls_kf"]}},
         r"real_motion.interpolation.variants\[0\]"),
        ({"interpolation": {"runs": 31, "variants": ["kalman"]}}, "real_motion.interpolation.runs"),
        ({"closed": {"variants": ["kalman"], "overrides": {"trackers.forgetting": 0.9}}},
         r"real_motion\.closed\.overrides\.trackers\.forgetting: only the loop's own"),
        ({"closed": {"variants": ["kalman"], "overrides": {"loop.colour": 1}}},
         "no config key 'loop.colour'"),
        ({"closed": {"variants": ["kalman"], "overrides": {"loop.sensor": "three"}}},
         r"real_motion\.closed\.overrides: loop\.sensor"),
    ],
)
def test_the_closed_and_interpolation_studies_are_checked(cfg, study, key):
    bad = {**cfg, "real_motion": {**cfg["real_motion"], **study}}
    with pytest.raises(ConfigError, match=key):
        config.validate(bad)


def _diag(tracker, lost, diverged, **extra):
    row = dict.fromkeys(realmotion.DIAGNOSTIC_COLUMNS, "")
    row.update(trajectory="x", tracker=tracker, runs="30", runs_lost=str(lost),
               runs_diverged=str(diverged), **extra)
    return row


def test_the_words_say_what_the_closed_loops_oracle_shows():
    ind = [
        {"trajectory": "x", "tracker": t, "axis": "radial", "indicator": "rmse", "mean": m,
         "ci_low": m, "ci_high": m}
        for t, m in (("rls_pf", "5.0"), ("kalman", "1.0"))
    ]
    ratios = [{"trajectory": "x", "numerator": "kalman", "indicator": "rmse", "axis": "radial",
               "ratio": "0.2", "ci_low": "0.1", "ci_high": "0.3"}]
    where = {"first_loss_s": "0.02", "azimuth_rate": "0.01", "sky_rate": "0.1", "accel": "0.01"}
    final = {"final_loss_s": "14.0", "final_sky_rate": "0.03", "final_accel": "0.097"}
    diag = [_diag("rls_pf", 30, 28, process_noise="0.0001", accel_change_q="0.5", **where,
                  **final),
            _diag("kalman", 30, 9, process_noise="0.0001", accel_change_q="0.5", **where),
            _diag("oracle", 30, 0, **where)]
    text = realmotion.verdict_text(ind, ratios, diag, 3.0, loop="closed")
    assert text.startswith("In the closed loop the paper's verdict") and "on 0 of the 1" in text
    assert "`rls_pf` diverged in 28 of 30 runs" in text and "`kalman` diverged in 9" in text
    assert "leaving the FOV for good at 14.0 s" in text and "97.0 mrad/s^2" in text
    assert "the oracle, commanding the true angle and rate, lost the spot too, in 30" in text
    assert "re-acquired in every run" in text and "100.0 mrad/s on the sky" in text
    # identification-off not run: nothing said of it
    assert "identification off" not in text
    # no oracle loss, no such words
    diag[2] = _diag("oracle", 0, 0)
    assert "oracle" not in realmotion.verdict_text(ind, ratios, diag, 3.0, loop="closed")


def test_accel_change_measures_a_step_in_acceleration():
    t = np.arange(1000) * H
    x = 0.5 * 0.01 * np.clip(t - 10, 0, None) ** 2  # acceleration steps from 0 to 10 mrad/s^2
    change = realmotion.accel_change(x, H)
    assert abs(change.max() - 0.01) < 1e-6
    assert change[:400].max() < 1e-9


# ------------------------------------------------------------------------------------------
# Scale: an hour at 50 Hz through every tracker, memory flat in the length
# ------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("method", [m for m in trackers.METHODS if m != "oracle"])
def test_an_hour_runs_with_memory_flat_in_its_length(method):
    """180 000 frames of a recorded flight through every tracker; the working set beyond the
    outputs does not grow with the length.

    The compiled PF is traced over the whole hour against a tenth of it. The Kalman family
    steps in Python, where tracemalloc's per-allocation cost makes a traced hour take minutes:
    it is traced over 18 000 frames against 4 500 (the numpy joint_pf over 6 000 against
    1 500), and the hour is run untraced.
    """
    hour = tr.load(
        {
            **SHORT,
            "sample": "featured/belevingsvlucht",
            "station": [52.4603, 5.5272, -4.0],
            "window_s": [9000, 3600],
            "max_gap_s": 10.0,
        },
        H,
        "hour",
    )
    assert hour.t.size == 180_000
    z = hour.azimuth + 2e-4 * np.random.default_rng(3).standard_normal((1, hour.t.size))
    trackers.track(z[:, :20], H, method, seed=0)  # compiled already

    def extra_bytes(T: int) -> int:
        tracemalloc.start()
        res = trackers.track(z[:, :T], H, method, seed=0)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert np.all(np.isfinite(res.predicted)), T
        outputs = res.predicted.nbytes + res.filtered.nbytes
        outputs += res.params.nbytes if res.params is not None else 0
        return peak - outputs

    # The whole hour through the compiled PF and the Kalman filter: every other tracker steps
    # through the same loop as the Kalman filter (its own state is what the traced lengths
    # below check), at tens of microseconds a frame, minutes for an hour.
    # joint_pf is a numpy particle filter, milliseconds a frame under tracemalloc: a quarter of
    # the lengths, the same fourfold ratio.
    short, long = {"rls_pf": (18_000, 180_000), "joint_pf": (1_500, 6_000)}.get(
        method, (4_500, 18_000)
    )
    full = z.shape[1] if method in ("rls_pf", "kalman") else long
    start = time.perf_counter()
    if full > long:
        res = trackers.track(z[:, :full], H, method, seed=0)
        assert np.all(np.isfinite(res.predicted))
    elapsed = time.perf_counter() - start
    small, large = extra_bytes(short), extra_bytes(long)
    print(f"{method}: {full} frames in {elapsed:.1f} s; beyond the outputs "
          f"{small / 1e6:.2f} MB at {short} frames, {large / 1e6:.2f} MB at {long}")
    # Longer by 4-10 times: beyond its outputs the working set grows by less than a copy of
    # the measurements (8 bytes per frame) plus 1 MB.
    assert large - small < 8 * long + 1_000_000, (small, large)


# ------------------------------------------------------------------------------------------
# Through the Snakefile
# ------------------------------------------------------------------------------------------


def snakemake(workdir, configfile, *extra):
    """Snakemake on ``configfile`` in ``workdir``; targets and flags before ``--config``, which
    takes every word after it."""
    from test_pipeline import REPO, run

    args = ["snakemake", "-s", str(REPO / "Snakefile"), "-d", str(workdir), "--cores", "2"]
    return run([*args, *extra, "--config", f"configfile={configfile}"], cwd=workdir)


def rm_config() -> dict:
    """The tiny config of tests/test_pipeline.py with two trajectories, 2 runs."""
    cfg = tiny_config(yaml.safe_load(CONFIG.read_text()))
    cfg["trajectories"] = {"paper": {"source": "wall"}, "short": SHORT}
    cfg["real_motion"] = {
        "runs": 2,
        "variants": ["rls_pf", "kalman", "rls_kf", "rls_pf_plain"],
        # the paper's path sampled and measured only; the closed loop's jobs on the Kalman
        # filter and the oracle (the PF's closed loop is Tab. 1's, run by the tiny pipeline),
        # the interpolation's on the Kalman filter
        "untracked": ["paper"],
        "closed": {"variants": ["kalman", "oracle"]},
        "interpolation": {"runs": 2, "variants": ["kalman"]},
    }
    return cfg


TARGETS = ["data/trajectories/indicators.csv", "figures/trajectories/short_error.png"]
CLOSED_JOBS = {"trajectory_closed": 2, "trajectory_closed_metrics": 1}


@pytest.fixture(scope="module")
def rm_built(tmp_path_factory):
    work = tmp_path_factory.mktemp("realmotion")
    cfg = rm_config()
    path = work / "rm.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    res = snakemake(work, path, *TARGETS)
    assert res.returncode == 0, res.stdout + res.stderr
    return work, path, cfg


@pytest.mark.slow
def test_every_trajectory_gets_its_tab1_and_figure(rm_built):
    import csv

    work, _, cfg = rm_built
    with open(work / "data" / "trajectories" / "indicators.csv") as fh:
        rows = list(csv.DictReader(fh))
    n = len(cfg["real_motion"]["variants"])
    assert Counter(r["trajectory"] for r in rows) == {"short": n * 12}  # paper: untracked
    assert all(int(r["runs"]) == 2 for r in rows)
    assert (work / "data" / "trajectories" / "short_indicators.csv").exists()
    for ext in ("png", "svg"):
        assert (work / "figures" / "trajectories" / f"short_error.{ext}").stat().st_size > 1000
    # the untracked paper's path: sampled (its statistics), no tracker run on it
    assert (work / "data" / "trajectories" / "paper.npz").exists()
    assert not (work / "data" / "trajectories" / "paper" / "tracks").exists()
    with open(work / "data" / "trajectories" / "statistics.csv") as fh:
        stats = list(csv.DictReader(fh))
    assert [s["trajectory"] for s in stats] == ["paper", "short"]
    # the closed loop on the tracked trajectory, its two trackers
    with open(work / "data" / "trajectories" / "closed" / "indicators.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert Counter((r["trajectory"], r["tracker"]) for r in rows) == {
        ("short", "kalman"): 12, ("short", "oracle"): 12,
    }
    with open(work / "data" / "trajectories" / "interpolation.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["trajectory"], r["tracker"], r["second"]) for r in rows] == [
        ("short", "kalman", "quintic_interp")
    ]


@pytest.mark.slow
def test_rerun_is_byte_identical(rm_built, tmp_path):
    work, path, _ = rm_built
    res = snakemake(tmp_path, path, *TARGETS)
    assert res.returncode == 0, res.stderr
    files = sorted(p.relative_to(work) for p in (work / "data").rglob("*") if p.is_file())
    assert len(files) >= 10
    for rel in files:
        assert (tmp_path / rel).read_bytes() == (work / rel).read_bytes(), rel


@pytest.mark.slow
def test_adding_a_trajectory_reruns_only_its_jobs(rm_built):
    work, _, cfg = rm_built
    more = copy.deepcopy(cfg)
    more["trajectories"]["later"] = {**SHORT, "window_s": [10900, 8]}
    path = work / "more.yaml"
    path.write_text(yaml.safe_dump(more, sort_keys=False))
    targets = [*TARGETS, "figures/trajectories/later_error.png"]
    res = snakemake(work, path, "-n", *targets)
    assert res.returncode == 0, res.stderr
    jobs = Counter(re.findall(r"^rule (\w+):", res.stdout + res.stderr, flags=re.M))
    assert jobs == {
        "trajectory": 1,
        "trajectory_measure": 1,
        "trajectory_track": len(cfg["real_motion"]["variants"]),
        "trajectory_metrics": 1,
        "trajectory_figure": 1,
        "trajectories_collect": 1,
        **CLOSED_JOBS,
        "trajectory_interpolation": 1,
    }, res.stdout
    before = {p: p.read_bytes() for p in (work / "data" / "trajectories").rglob("*") if p.is_file()}
    res = snakemake(work, path, *targets)
    assert res.returncode == 0, res.stderr
    for p, content in before.items():
        collected = ("indicators", "ratios", "diagnostics", "statistics", "interpolation")
        if p.parent.name not in ("trajectories", "closed") or not p.name.startswith(collected):
            assert p.read_bytes() == content, p


@pytest.mark.slow
def test_a_bad_entry_stops_snakemake_and_cli_with_nothing_written(tmp_path):
    import sys

    from test_pipeline import run

    cfg = rm_config()
    cfg["trajectories"]["short"] = {**SHORT, "sample": "military/no_such"}
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg, sort_keys=False))
    cli = run(
        [
            sys.executable,
            "-m",
            "aptrack",
            "trajectory",
            "--config",
            str(bad),
            "--name",
            "short",
            "--out",
            "data/trajectories/short.npz",
        ],
        tmp_path,
    )
    smk = snakemake(tmp_path, bad)
    for res in (cli, smk):
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert res.returncode == 2, res.stderr
        assert len(lines) == 1, res.stderr
        assert lines[0].startswith("config error: trajectories.short.sample: no sample")
    assert not any((tmp_path / d).exists() for d in ("data", "figures", "report"))
