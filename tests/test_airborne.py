"""The moving base (aptrack.airborne), its hook in the loop, and the link's view (aptrack.link)."""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import airborne, config, link, loop

H = 0.02


def smooth(runs: int, frames: int):
    t = np.arange(frames) * H
    az = np.broadcast_to(0.3 + 0.02 * np.sin(0.5 * t), (runs, frames))
    el = np.broadcast_to(0.4 + 0.01 * np.cos(0.3 * t), (runs, frames))
    return az, el


def test_the_builtin_platforms_are_the_configs():
    cfg = config.load(config.DEFAULT_CONFIG)
    assert cfg["platforms"] == airborne.PLATFORMS
    assert cfg["loop"]["platform"] is None  # the lab test bed stays the default
    for key in ("stabilisation", "base_rate_bandwidth_hz"):
        assert cfg["loop"][key] == loop.DEFAULTS[key]


def test_the_synthesised_base_has_the_stated_rms():
    """Vibration only: the broadband part and the lines add their variances (normalised)."""
    p = {**airborne.PLATFORMS["aircraft"], "wander_mrad": 0.0}
    m = airborne.base_motion(p, H, 3000, 200, 2, seed=3)
    want = np.sqrt(p["vibration_urad"] ** 2 + sum(x["urad"] ** 2 for x in p["lines"])) * 1e-6
    assert np.sqrt(np.mean(m.base**2)) == pytest.approx(want, rel=0.03)


def test_the_loops_jitter_matches_the_disturbance_path():
    """The oracle on a moving base: its extra error is |H|^2 S_b integrated, for every mode
    whose servo frame is inertial (python-control's path against the loop's sub-steps)."""
    az, el = smooth(8, 3000)
    still = loop.simulate(az, H, "oracle", seed=5, elevation=el).error[..., 500:]
    for mode in ("inertial", "feedforward"):
        res = loop.simulate(
            az, H, "oracle", seed=5, elevation=el, platform="aircraft", stabilisation=mode
        )
        extra = res.error[..., 500:] - still
        want = airborne.los_rms("aircraft", H, 3000, mode)
        assert np.sqrt(np.mean(extra**2)) == pytest.approx(want, rel=0.15), mode


def test_inertial_sensing_rejects_what_the_encoder_servo_passes():
    rows = airborne.rejection_rows("aircraft", H)
    wander = rows[0]
    assert wander["los_encoder_db"] > -1.0  # the lab servo holds the angle to the aircraft
    assert wander["los_inertial_db"] < -30.0  # the load's gyro closes the loop in space
    assert all(r["los_feedforward_db"] <= r["los_inertial_db"] + 1e-9 for r in rows)


def test_the_platform_is_seeded_per_run_and_off_by_default():
    az, el = smooth(3, 200)
    a = loop.simulate(az, H, "oracle", seed=9, elevation=el, platform="aircraft")
    # Run i's motion is the i-th child's, whatever the batch:
    m3 = airborne.base_motion("aircraft", H, 200, 3, 2, seed=9)
    m1 = airborne.base_motion("aircraft", H, 200, 1, 2, seed=9)
    np.testing.assert_array_equal(m3.base[:, :2], m1.base)
    still = loop.simulate(az, H, "oracle", seed=9, elevation=el)
    none = loop.simulate(az, H, "oracle", seed=9, elevation=el, platform=None)
    np.testing.assert_array_equal(still.pointing, none.pointing)
    assert not np.allclose(a.pointing, still.pointing, rtol=0, atol=1e-7)


def test_encoder_mode_makes_the_tracker_follow_the_wander():
    """In the aircraft's frame the target moves by -b: the oracle (told the body-frame truth)
    follows it, so its error stays far below the wander's few mrad."""
    az, el = smooth(2, 1500)
    res = loop.simulate(
        az, H, "oracle", seed=2, elevation=el, platform="aircraft", stabilisation="encoder"
    )
    m = airborne.base_motion("aircraft", H, 1500, 2, 2, seed=loop._root_seed(2).spawn(3)[2])
    assert np.std(m.base) > 1e-3
    assert np.sqrt(np.mean(res.error[..., 500:] ** 2)) < 0.1 * np.std(m.base)


@pytest.mark.parametrize(
    "bad, key",
    [
        ({"wander_mrad": -1.0}, "wander_mrad"),
        ({"lines": [{"f_hz": 1.0}]}, "lines[0]"),
        ({"extra": 1}, "extra"),
        ({"vibration_band_hz": [10.0, 5.0]}, "vibration_band_hz"),
    ],
)
def test_bad_platforms_name_their_key(bad, key):
    with pytest.raises(ValueError, match=f"platform.{key}".replace("[", r"\[").replace("]", r"\]")):
        airborne.spec({**airborne.PLATFORMS["aircraft"], **bad})
    with pytest.raises(ValueError, match="no platform named"):
        airborne.spec("zeppelin")
    with pytest.raises(ValueError, match="stabilisation"):
        airborne.paths(H, "magnetic")


# --- the link ---------------------------------------------------------------------------------


def test_three_db_is_where_half_the_power_is_left():
    theta = 2e-3
    e3 = link.error_at(theta, 3.0)
    assert 10 * np.log10(link.relative_power(e3, theta)) == pytest.approx(-3.0)
    assert e3 == pytest.approx(0.5877 * theta, rel=1e-3)


def test_link_indicators_count_time_and_the_longest_outage():
    t = np.arange(10) * 0.1
    theta = 1.0
    e3 = link.error_at(theta)
    e = np.zeros(10)
    e[[2, 3, 4, 7]] = 2 * e3  # outages of 3 and 1 samples
    e[8] = np.nan  # no pointing known: an outage, joining the one before
    out = link.link_indicators(np.stack([e, np.zeros(10)]), t, theta)
    np.testing.assert_allclose(out["within"], [0.5, 1.0])
    np.testing.assert_allclose(out["longest_outage_s"], [0.3, 0.0])
    late = link.link_indicators(e, t, theta, start=0.45)
    assert late["within"] == pytest.approx(3 / 5) and late["longest_outage_s"] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="divergence"):
        link.link_indicators(e, t, 0.0)


# --- the config -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "mutate, key",
    [
        (lambda c: c["loop"].update(platform="zeppelin"), "loop.platform"),
        (lambda c: c["loop"].update(stabilisation="magnetic"), "loop.stabilisation"),
        (lambda c: c["platforms"]["aircraft"].update(vibration_band_hz=[50.0, 5.0]),
         "platforms.aircraft.vibration_band_hz"),
        (lambda c: c["platforms"]["aircraft"].update(wander_mrad=float("nan")),
         "platforms.aircraft.wander_mrad"),
        (lambda c: c["airborne"].update(variants=["rls_pf", "ghk"]), "airborne.variants[1]"),
        (lambda c: c["airborne"].update(runs=10**4), "airborne.runs"),
        (lambda c: c["airborne"]["sweeps"].update(x=[{"platforms.aircraft.nope": 1}]),
         "airborne.sweeps.x[0]"),
    ],
)
def test_bad_airborne_values_name_their_key(tmp_path, mutate, key):
    import copy
    import subprocess
    import sys

    import yaml

    cfg = copy.deepcopy(yaml.safe_load(config.DEFAULT_CONFIG.read_text()))
    mutate(cfg)
    with pytest.raises(config.ConfigError) as err:
        config.validate(cfg)
    assert err.value.key == key
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "ind.csv"
    res = subprocess.run(
        [sys.executable, "-m", "aptrack", "airborne", "--config", str(bad), "--measurements",
         "none.npz", "--indicators", str(out), "--ratios", str(tmp_path / "r.csv"),
         "--rejection", str(tmp_path / "j.csv")],
        capture_output=True, text=True,
    )
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert key in res.stderr and not out.exists()


def _ratio(condition, lo, hi, indicator="rmse"):
    return {
        "condition": condition, "numerator": "kalman", "denominator": "rls_pf",
        "indicator": indicator, "axis": "radial", "ratio": (lo + hi) / 2, "ci_low": lo,
        "ci_high": hi,
    }


@pytest.mark.parametrize(
    ("moving", "want"),
    [
        ([(1.1, 1.3), (1.05, 1.2)], "reproduced"),
        ([(1.1, 1.3), (0.9, 1.2)], "partly"),
        ([(0.7, 0.9), (0.9, 1.2)], "not reproduced (Kalman better, no significant difference)"),
    ],
)
def test_the_claims_row_says_whether_the_comparison_survives_the_moving_base(
    tmp_path, moving, want
):
    from aptrack import airborne_report, store

    cfg = config.load(config.DEFAULT_CONFIG)
    rows = [_ratio("still", 1.2, 1.4), _ratio("still", 0.1, 0.2, "lose_tracking")]
    rows += [_ratio(c, lo, hi) for c, (lo, hi) in zip(("air_a", "air_b"), moving, strict=True)]
    out = tmp_path / "data" / "airborne" / "main" / "0_ratios.csv"
    out.parent.mkdir(parents=True)
    store.save_csv(out, rows)
    row = airborne_report.claim_row(cfg, ["closed", "open"], "closed", tmp_path)
    assert row["closed verdict"] == row["verdict"] == want
    assert "air_a" in row["closed evidence"] and "still" in row["closed evidence"]
    assert row["open verdict"].startswith("untestable")
    missing = airborne_report.claim_row(cfg, ["closed", "open"], "closed", tmp_path / "none")
    assert missing["closed verdict"] == "not run"


def _ho(case, tracker, back, indicator, mean):
    return {
        "case": case, "condition": "still", "sensor": "two_stage", "handback": back,
        "tracker": tracker, "indicator": indicator, "mean": mean, "ci_low": mean - 0.1,
        "ci_high": mean + 0.1, "runs": 4,
    }


def test_the_hand_back_table_sets_reinit_beside_resume_without_the_oracle():
    from aptrack import airborne_report

    rows = [
        _ho("gap", v, b, ind, m)
        for v in ("rls_pf", "oracle")
        for b, ind, m in [
            ("reinit", "lose_tracking", 0.5), ("resume", "lose_tracking", 0.8),
            ("reinit", "rmse", 1.0), ("resume", "rmse", 1.25), ("reinit", "handovers", 1.0),
            ("resume", "handovers", 1.0),
        ]
    ]
    table = airborne_report.handback_rows(rows)
    assert [r["tracker"] for r in table] == ["rls_pf"]
    assert table[0]["out of lock / s, difference"] == "-0.3"
    assert table[0]["RMSE / mrad, difference"] == "-0.25"
    assert "out of lock / s -0.3 (gap, still, rls_pf)" in airborne_report.handback_text(rows)
    only = [r for r in rows if r["handback"] == "reinit"]
    assert airborne_report.handback_rows(only) == [] and airborne_report.handback_text(only) == ""


def test_the_line_of_sights_jitter_above_a_frequency_is_the_spectrums_part_above_it():
    p = {**airborne.PLATFORMS["aircraft"], "wander_mrad": 0.0, "lines": []}
    total = airborne.los_rms(p, H, 3000, "encoder")
    # Encoder mode passes the base below the servo's bandwidth: 30 urad broadband on 5-200 Hz,
    # of which the servo's 1 kHz Nyquist keeps all; above 100 Hz about half the band's power
    # (the load's inertia rejects little at 5 Hz and more above).
    above = airborne.los_rms(p, H, 3000, "encoder", f_min=100.0)
    assert airborne.los_rms(p, H, 3000, "encoder", f_min=0.0) == total
    assert airborne.los_rms(p, H, 3000, "encoder", f_min=250.0) == 0.0
    assert 0.0 < above < total
    below = np.sqrt(total**2 - above**2)
    assert below == pytest.approx(airborne.los_rms(
        {**p, "vibration_band_hz": [5.0, 100.0], "vibration_urad": 30.0 * np.sqrt(95 / 195)},
        H, 3000, "encoder"), rel=0.05)


def test_the_sweep_table_reads_every_point(tmp_path):
    from aptrack import airborne_report, store

    cfg = config.load(config.DEFAULT_CONFIG)
    assert "none in this config" in airborne_report.sweeps_text(cfg, tmp_path)
    cfg["airborne"]["sweeps"] = {"bandwidth": [{"loop.bandwidth_hz": 2.0},
                                               {"loop.bandwidth_hz": 10.0}]}
    for i, (lo, hi) in enumerate([(1.1, 1.2), (0.8, 0.9)]):
        base = tmp_path / "data" / "airborne" / "bandwidth"
        base.mkdir(parents=True, exist_ok=True)
        store.save_csv(base / f"{i}_ratios.csv", [_ratio("air", lo, hi)])
        store.save_csv(base / f"{i}_indicators.csv", [
            {"condition": "air", "tracker": "rls_pf", "indicator": "within_3db", "mean": 0.9,
             "ci_low": 0.8, "ci_high": 1.0}])
    table = airborne_report.sweep_rows(cfg, tmp_path)
    assert [r["setting"] for r in table] == ["bandwidth_hz 2.0", "bandwidth_hz 10.0"]
    assert [r["verdict"] for r in table] == ["PF better", "Kalman better"]
    assert table[0]["rls_pf within 3 dB / %"].startswith("90")
    assert table[0]["kalman within 3 dB / %"] == ""
    assert "in 1 of the 2 points" in airborne_report.sweeps_text(cfg, tmp_path)


# --- the every-tracker matrix (airborne.matrix) -----------------------------------------------


def _default_cfg():
    import copy

    import yaml

    return copy.deepcopy(yaml.safe_load(config.DEFAULT_CONFIG.read_text()))


@pytest.mark.parametrize(
    "mutate, key",
    [
        (lambda m: m.update(variants=["kalman", "nope"]), "airborne.matrix.variants[1]"),
        (lambda m: m.update(conditions=["still", "feedforward"]), "airborne.matrix.conditions[1]"),
        (lambda m: m.update(runs=10**4), "airborne.matrix.runs"),
        (lambda m: m.update(duration_s=1000.0), "airborne.matrix.duration_s"),
    ],
)
def test_bad_matrix_values_name_their_key(mutate, key):
    cfg = _default_cfg()
    mutate(cfg["airborne"]["matrix"])
    with pytest.raises(config.ConfigError) as err:
        config.validate(cfg)
    assert err.value.key == key


def test_the_matrix_is_every_condition_with_and_without_the_coarse_camera_at_tab1s_start():
    from aptrack import airborne_study

    cfg = config.validate(_default_cfg())
    study = airborne_study.matrix_study(cfg)
    points = airborne_study.handover_points(cfg, study)
    m = cfg["airborne"]["matrix"]
    want = [(c, s) for c in m["conditions"] for s in ("single", "two_stage")]
    got = [(c if c == "still" else c.split("_", 1)[1], s) for _, c, s, _, _ in points]
    assert got == want
    for case, cond, sensor, back, pcfg in points:
        assert case == "plain"
        # Tab. 1's own start: the loop's offset, no blackout; the loop's own hand-back.
        assert pcfg["loop"]["initial_offset"] == cfg["loop"]["initial_offset"]
        assert pcfg["loop"]["blackout_s"] is None and pcfg["loop"]["sensor"] == sensor
        assert back == ("-" if sensor == "single" else cfg["loop"]["handback"])
        assert pcfg["loop"]["platform"] == (None if cond == "still" else "aircraft")
    del cfg["airborne"]["matrix"]
    assert airborne_study.matrix_study(cfg) is None
    assert airborne_study.run_matrix(cfg, {}) == []


def test_the_matrix_rows_are_the_closed_loops_own_indicators_and_the_links():
    from aptrack import airborne_study, evaluate, experiment

    cfg = config.validate(_default_cfg())
    cfg["airborne"]["matrix"] = {
        "runs": 2, "duration_s": 1.0, "conditions": ["still"], "variants": ["kalman"]
    }
    frames = 60
    az, el = smooth(1, frames)
    truth = np.stack([az[0], el[0]])
    rng = np.random.default_rng(0)
    data = {"t": np.arange(frames) * H, "truth": truth,
            "z": truth + 2e-4 * rng.standard_normal((3, 2, frames))}
    rows = airborne_study.run_matrix(cfg, data)
    got = {(r["sensor"], r["indicator"]): r for r in rows}
    assert {s for s, _ in got} == {"single", "two_stage"}
    assert {i for _, i in got} == set(airborne_study.MATRIX_INDICATORS)
    # The single camera's cell is the closed loop on the first runs over the window.
    n = round(1.0 / H)
    sub = {"t": data["t"][:n], "truth": truth[:, :n], "z": data["z"][:2, :, :n]}
    pointing = {"kalman": experiment.run_closed(cfg, "kalman", sub).pointing}
    per_run, errors = experiment.evaluate(sub["truth"], sub["t"], pointing, cfg)
    rmse = per_run["kalman"]["radial"]["rmse"] * evaluate.SCALE["rmse"]
    assert got[("single", "rmse")]["mean"] == pytest.approx(rmse.mean(), rel=1e-12)
    within = airborne_study.link_per_run(errors["kalman"]["radial"], sub["t"], cfg)["within_3db"]
    assert got[("single", "within_3db")]["mean"] == pytest.approx(within.mean(), rel=1e-12)
    assert got[("single", "handovers")]["mean"] == 0.0
    assert all(r["runs"] == 2 for r in rows)


def test_the_matrix_table_puts_every_cell_beside_each_tracker():
    from aptrack import airborne_report

    def row(tracker, cond, sensor, ind, mean):
        return {"case": "plain", "condition": cond, "sensor": sensor, "handback": "-",
                "tracker": tracker, "indicator": ind, "mean": str(mean),
                "ci_low": str(mean - 0.01), "ci_high": str(mean + 0.01), "runs": "4"}

    rows = [
        row(v, c, s, "rmse", m)
        for v, m in (("rls_pf", 0.2), ("kalman", 0.1), ("oracle", 0.05))
        for c in ("still", "aircraft_encoder") for s in ("single", "two_stage")
    ]
    table = airborne_report.matrix_rows(rows)
    assert [r["tracker"] for r in table] == ["rls_pf", "kalman", "oracle"]
    assert list(table[0])[1:] == [
        f"RMSE / mrad, {c}, {s}" for c in ("still", "aircraft_encoder")
        for s in ("single", "two-stage")
    ]
    cfg = config.validate(_default_cfg())
    text = airborne_report.matrix_text(cfg, rows)
    # The lowest tracker leaves the oracle out; the paper's pair by their intervals.
    assert "still, single: lowest kalman 0.100 mrad, Kalman / PF 0.500 (intervals apart)" in text
    assert "not in this config" in airborne_report.matrix_text(cfg, [])
