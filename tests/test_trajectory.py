"""Trajectory sources: the wall path, ADS-B samples, TLE passes and CSV files (no network)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aptrack import config, scenario
from aptrack import trajectory as tr
from aptrack.config import ConfigError

H = 0.02
LELYSTAD = [52.4603, 5.5272, -4.0]
NORTH_ISLAND = [32.6991, -117.2153, 8.0]
CACHOEIRA = [-22.6847, -44.9845, 570.0]
BELEVINGS = {
    "source": "adsb",
    "sample": "featured/belevingsvlucht",
    "station": LELYSTAD,
    "window_s": [5550, 120],
}
CARRIER = {
    "source": "adsb",
    "sample": "military/aircraft_carrier",
    "station": NORTH_ISLAND,
    "window_s": [10830, 120],
}
CBERS = {
    "source": "tle",
    "catalog": 28057,
    "station": CACHOEIRA,
    "min_elevation_deg": 10,
    "pass": 0,
}


def wgs84_aer(lat_deg, lon_deg, alt_m, station):
    """Independent geodetic -> ECEF -> ENU -> (az, el), WGS-84 (a, f), written from the formulas."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)

    def ecef(lat, lon, h):
        lat, lon = np.radians(lat), np.radians(lon)
        n = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
        return np.array(
            [
                (n + h) * np.cos(lat) * np.cos(lon),
                (n + h) * np.cos(lat) * np.sin(lon),
                (n * (1 - e2) + h) * np.sin(lat),
            ]
        )

    d = ecef(lat_deg, lon_deg, alt_m) - ecef(*station)[:, None]
    la, lo = np.radians(station[0]), np.radians(station[1])
    east = -np.sin(lo) * d[0] + np.cos(lo) * d[1]
    north = -np.sin(la) * np.cos(lo) * d[0] - np.sin(la) * np.sin(lo) * d[1] + np.cos(la) * d[2]
    up = np.cos(la) * np.cos(lo) * d[0] + np.cos(la) * np.sin(lo) * d[1] + np.sin(la) * d[2]
    return np.arctan2(east, north) % (2 * np.pi), np.arctan2(up, np.hypot(east, north))


@pytest.fixture(scope="module")
def wall_cfg():
    return config.load()["scenario"]


@pytest.fixture(scope="module")
def belevings():
    return tr.load(BELEVINGS, H, "belevingsvlucht")


@pytest.fixture(scope="module")
def cbers():
    return tr.load(CBERS, H, "cbers")


# ----------------------------------------------------------------------------- wall


def test_wall_is_scenario_build_bit_for_bit(wall_cfg):
    h = config.frame_period(config.load())
    scn = scenario.build(wall_cfg, h)
    traj = tr.load({"source": "wall", "scenario": wall_cfg}, h, "paper")
    assert np.array_equal(traj.azimuth, scn.azimuth) and np.array_equal(
        traj.elevation, scn.elevation
    )
    assert np.array_equal(traj.t, scn.t) and np.array_equal(traj.segment_starts, scn.segment_starts)
    assert traj.segment_labels == scn.labels and traj.source["source"] == "wall"


def test_wall_is_sampled_at_the_given_frame_period(wall_cfg):
    traj = tr.load({"source": "wall", "scenario": wall_cfg}, 0.01, "paper")
    assert traj.t.size == round(wall_cfg["duration_s"] / 0.01) and traj.h == pytest.approx(0.01)


def test_wall_refuses_a_scenario_section_with_its_own_period(wall_cfg):
    with pytest.raises(ConfigError, match=r"trajectories\.paper\.scenario\.h: .*frames\.period_s"):
        tr.load({"source": "wall", "scenario": {**wall_cfg, "h": 0.02}}, 0.02, "paper")


# ----------------------------------------------------------------------------- adsb


@pytest.mark.parametrize("spec", [BELEVINGS, CARRIER], ids=["belevingsvlucht", "aircraft_carrier"])
def test_adsb_gives_finite_smooth_angles_at_the_frame_rate(spec):
    traj = tr.load(spec, H, "a")
    assert traj.t.size == 6000 and np.allclose(np.diff(traj.t), H)
    assert np.all(np.isfinite(traj.azimuth)) and np.all(np.isfinite(traj.elevation))
    # smooth, and not the paper's model class: the jerk changes little from frame to frame (a cubic
    # spline's jumps at every knot: measured 0.93 of its largest value per frame, the quintic 0.06)
    jerk = np.diff(traj.azimuth, 3) / H**3
    assert np.max(np.abs(jerk)) < 1.0  # rad/s^3
    assert np.max(np.abs(np.diff(jerk))) < 0.2 * np.max(np.abs(jerk))
    stats = tr.statistics(traj)
    assert 1e-3 < stats["sky_rate_max"] < 0.2 and stats["sky_accel_max"] < 0.5
    assert traj.source["icao24"] and traj.source["n_fixes"] > 100


def test_adsb_angles_agree_with_an_independent_wgs84_conversion(belevings):
    import pymap3d

    fixes = tr._read_records(tr.samples_dir() / "featured/belevingsvlucht.json.gz")[5000:5010]
    lat = np.array([r["latitude"] for r in fixes])
    lon = np.array([r["longitude"] for r in fixes])
    alt = np.array([r["altitude"] for r in fixes]) * 0.3048
    az_ref, el_ref = wgs84_aer(lat, lon, alt, LELYSTAD)
    e, n, u = tr._enu(lat, lon, alt, tuple(LELYSTAD))
    az, el = tr.enu_to_angles(e, n, u)
    assert np.allclose(np.mod(az, 2 * np.pi), az_ref, atol=1e-9) and np.allclose(
        el, el_ref, atol=1e-9
    )
    # pymap3d's deg=False is radians in and out
    az_p, el_p, _ = pymap3d.geodetic2aer(
        np.radians(lat), np.radians(lon), alt, *np.radians(LELYSTAD[:2]), LELYSTAD[2], deg=False
    )
    assert np.allclose(az_p, az_ref, atol=1e-9) and np.allclose(el_p, el_ref, atol=1e-9)


def test_smoothing_meets_its_stated_residual_and_interpolation_passes_through(belevings):
    rms = np.array(belevings.source["residual_rms_m"])
    assert np.all(np.abs(rms - 5.0) < 0.01)  # FITPACK meets s = N r^2 to 0.1 %
    loose = tr.load({**BELEVINGS, "residual_m": [10.0, 10.0, 2.0]}, H, "a")
    assert np.allclose(loose.source["residual_rms_m"], [10.0, 10.0, 2.0], rtol=0.01)
    interp = tr.load({**BELEVINGS, "interpolation": "quintic_interp"}, H, "a")
    assert max(interp.source["residual_rms_m"]) < 1e-6 and interp.source["residual_m"] is None


def test_interpolating_spline_turns_fix_errors_into_acceleration(belevings):
    interp = tr.load({**BELEVINGS, "interpolation": "quintic_interp"}, H, "a")
    s, i = tr.statistics(belevings), tr.statistics(interp)
    assert i["sky_accel_p95"] > 1.05 * s["sky_accel_p95"]
    sep = np.hypot(
        (interp.azimuth - belevings.azimuth) * np.cos(belevings.elevation),
        interp.elevation - belevings.elevation,
    )
    # they differ by the fixes' errors over the range (metres over kilometres: mrad), not more
    assert 1e-4 < np.sqrt(np.mean(sep**2)) < 1e-2


def test_adsb_drops_repeated_positions(belevings):
    assert belevings.source["n_repeats_dropped"] > 100


def test_adsb_sample_with_several_aircraft_needs_a_flight():
    spec = {"source": "adsb", "sample": "featured/dreamliner_airfrance", "station": LELYSTAD}
    with pytest.raises(ConfigError, match=r"trajectories\.x\.flight: required.*2 aircraft"):
        tr.load(spec, H, "x")
    traj = tr.load({**spec, "flight": "39c424", "window_s": [3000, 10]}, H, "x")
    assert traj.source["icao24"] == "39c424" and traj.t.size == 500


# ----------------------------------------------------------------------------- tle


def test_tle_pass_spans_rise_to_set_through_the_minimum_elevation(cbers):
    floor = math.radians(10)
    el_rate = np.max(np.abs(np.gradient(cbers.elevation, H)))
    assert np.all(cbers.elevation >= floor - 1e-9)
    assert abs(cbers.elevation[0] - floor) < 1e-8  # the rise, refined to 0.1 us
    assert 0 <= cbers.elevation[-1] - floor <= H * el_rate  # the last frame before the set
    assert cbers.source["name"] == "CBERS 2" and cbers.source["rise_utc"].startswith(
        "2006-06-27T01:21"
    )
    assert (
        610 < cbers.source["set_s_after_rise"] < 625
        and cbers.t[-1] <= cbers.source["set_s_after_rise"]
    )


def test_near_zenith_pass_shows_the_keyhole(cbers):
    k = tr.keyhole(cbers)
    assert math.degrees(k["max_elevation"]) > 85
    # the gimbal's azimuth rate is the sky rate over cos(E) at culmination: 20x the sky rate here
    assert k["azimuth_rate_max"] == pytest.approx(k["azimuth_rate_predicted"], rel=1e-3)
    assert k["azimuth_rate_max"] > 15 * k["sky_rate_culmination"]
    assert abs(k["t_azimuth_rate_max"] - k["t_culmination"]) < 1.0


def test_tle_highest_pass_and_pass_list():
    spec = {"source": "tle", "catalog": 28057, "station": LELYSTAD, "search_days": 1.0}
    found = tr.passes(spec)
    assert len(found) >= 4 and all(p["rise_s"] < p["culmination_s"] < p["set_s"] for p in found)
    best = int(np.argmax([p["max_elevation"] for p in found]))
    assert best > 0 and found[best]["max_elevation"] > found[0]["max_elevation"]
    traj = tr.load({**spec, "pass": "highest"}, 0.5, "x")
    assert traj.source["pass"] == best
    # frames 0.5 s apart straddle the culmination: the elevation curves by 1.3 mrad/s^2 there
    assert np.max(traj.elevation) == pytest.approx(found[best]["max_elevation"], abs=1e-4)


def test_tle_lines_equal_catalogue_entry(cbers):
    _, l1, l2 = tr.verification_tles()[28057]
    traj = tr.load({**CBERS, "catalog": None, "lines": [l1, l2]}, H, "x")
    assert np.array_equal(traj.azimuth[:100], cbers.azimuth[:100])


# ----------------------------------------------------------------------------- csv


def test_csv_angles_round_trip_in_rad_and_deg(tmp_path, belevings):
    n = 500
    t, az, el = belevings.t[:n], belevings.azimuth[:n], belevings.elevation[:n]
    p = tmp_path / "angles.csv"
    np.savetxt(
        p,
        np.column_stack([t, az, el]),
        fmt="%.17g",
        delimiter=",",
        header="t,azimuth_rad,elevation_rad",
        comments="",
    )
    back = tr.load({"source": "csv", "path": str(p)}, H, "mine")
    assert np.array_equal(back.azimuth, az) and np.array_equal(back.elevation, el)
    q = tmp_path / "deg.csv"
    np.savetxt(
        q,
        np.column_stack([t, np.degrees(az), np.degrees(el)]),
        fmt="%.17g",
        delimiter=",",
        header="t,azimuth_deg,elevation_deg",
        comments="",
    )
    back = tr.load({"source": "csv", "path": str(q)}, H, "mine")
    assert np.allclose(back.azimuth, az, atol=1e-14) and back.source["interpolation"] == "as given"


def test_csv_geodetic_straight_flight_is_reproduced(tmp_path):
    import pymap3d

    # an aircraft flying a straight line at constant velocity: a polynomial the quintic fits exactly
    tf = np.arange(0.0, 121.0)
    e, n, u = 2000.0 + 0 * tf, -6000.0 + 100.0 * tf, 1500.0 + 2.0 * tf
    lat, lon, alt = pymap3d.enu2geodetic(e, n, u, *NORTH_ISLAND)
    p = tmp_path / "fixes.csv"
    np.savetxt(
        p,
        np.column_stack([tf, lat, lon, alt]),
        fmt="%.17g",
        delimiter=",",
        header="t,latitude_deg,longitude_deg,altitude_m",
        comments="",
    )
    traj = tr.load(
        {"source": "csv", "path": str(p), "station": NORTH_ISLAND, "window_s": [10, 100]}, H, "mine"
    )
    ts = 10 + traj.t
    az, el = tr.enu_to_angles(2000.0 + 0 * ts, -6000.0 + 100.0 * ts, 1500.0 + 2.0 * ts)
    assert np.max(np.abs(traj.azimuth - az)) < 1e-6 and np.max(np.abs(traj.elevation - el)) < 1e-6
    assert max(traj.source["residual_rms_m"]) < 1e-3  # exact fit, far inside the 5 m allowed


# ----------------------------------------------------------------------------- bad entries


@pytest.mark.parametrize(
    ("spec", "key", "problem"),
    [
        ({"source": "laser"}, "source", "unknown source"),
        ({"sample": "x"}, "source", "required"),
        ({**BELEVINGS, "colour": 1}, "colour", "unknown key"),
        (
            {**BELEVINGS, "sample": "featured/belevingsvlucth"},
            "sample",
            "did you mean featured/belevingsvlucht",
        ),
        ({**BELEVINGS, "flight": "KLM1"}, "flight", "no aircraft 'KLM1'.*484506"),
        ({**BELEVINGS, "station": None}, "station", "required"),
        ({**BELEVINGS, "station": [95, 0, 0]}, "station", "out of range"),
        ({**BELEVINGS, "window_s": [18000, 600]}, "window_s", "outside the recording"),
        ({**BELEVINGS, "window_s": [-1, 10]}, "window_s", "outside the recording"),
        ({**BELEVINGS, "window_s": [3000, 60]}, "window_s", "gap of 6 s"),
        ({**BELEVINGS, "interpolation": "cubic"}, "interpolation", "unknown method"),
        ({**BELEVINGS, "residual_m": float("nan")}, "residual_m", "finite"),
        ({**CBERS, "catalog": 12345}, "catalog", "not in sgp4's verification file"),
        ({**CBERS, "lines": ["1 x", "2 y"]}, "catalog", "exactly one"),
        ({**CBERS, "min_elevation_deg": 89.9, "search_days": 0.5}, "pass", "no pass"),
        ({**CBERS, "pass": 99, "search_days": 0.5}, "pass", "pass 99 asked for"),
    ],
)
def test_bad_entry_raises_config_error_naming_its_key(spec, key, problem):
    with pytest.raises(ConfigError, match=rf"^config error: trajectories\.bad\.{key}: .*{problem}"):
        tr.load(spec, H, "bad")


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("t,azimuth_rad\n0,1\n", "missing columns"),
        (
            "t,azimuth_rad,elevation_rad\n"
            + "".join(f"{k * H},0.1,0.2\n" for k in (0, 1, 2, 4, 3, 5, 6)),
            "not strictly increasing at row 6",
        ),
        (
            "t,azimuth_rad,elevation_rad\n"
            + "".join(f"{k * H},{'nan' if k == 2 else 0.1},0.2\n" for k in range(7)),
            "non-finite azimuth_rad in row 4",
        ),
        ("t,azimuth_rad,elevation_rad\n0,0.1,x\n", "every row needs 3 numbers"),
    ],
)
def test_bad_csv_is_one_line_naming_the_path(tmp_path, text, problem):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(
        ConfigError, match=rf"^config error: trajectories\.mine\.path: .*{problem}"
    ) as err:
        tr.load({"source": "csv", "path": str(p)}, H, "mine")
    assert "\n" not in str(err.value)


# ----------------------------------------------------------------------------- window rule


def _stretch(accel, el_deg=30.0, t0=0.0):
    """A synthetic stretch at SCAN_H: the given sky acceleration, a constant elevation."""
    accel = np.asarray(accel, dtype=float)
    el = np.full(accel.size, math.radians(el_deg)) if np.ndim(el_deg) == 0 else np.radians(el_deg)
    zero = np.zeros(accel.size)
    return (t0, el, {"sky_accel": accel, "sky_rate": zero, "azimuth_rate": zero})


RULE = tr.window_rule({"duration_s": 10}, "trajectories.x")


def test_window_rule_selects_the_window_holding_the_largest_acceleration():
    n = round(100 / tr.SCAN_H)
    accel = np.full(n, 1e-3)
    accel[round(40 / tr.SCAN_H) : round(45 / tr.SCAN_H)] = 5e-2  # 5 s of hard manoeuvre at 40 s
    sel = tr.select_window([_stretch(accel, t0=7.0)], RULE)
    # every window holding the whole 5 s bump ties on its rms; the earliest is taken
    assert sel["start_s"] == pytest.approx(7.0 + 35.0)
    rms = math.sqrt((5 * 5e-2**2 + 5 * 1e-3**2) / 10)
    assert sel["value"] == pytest.approx(rms, rel=1e-9)
    assert sel["candidates"] == 91  # starts 0, 1, ..., 90 s
    assert sel["candidate_values"][0] == pytest.approx(1e-3)
    assert sel["candidate_values"][2] == pytest.approx(sel["value"], rel=1e-9)
    # the gentlest window is one without the bump
    low = tr.select_window([_stretch(accel)], {**RULE, "select": "smallest"})
    assert low["value"] == pytest.approx(1e-3) and not 30 < low["start_s"] < 45


def test_window_rule_keeps_inside_the_elevation_band_and_one_stretch():
    n = round(100 / tr.SCAN_H)
    accel = np.full(n, 1e-3)
    accel[round(40 / tr.SCAN_H) : round(45 / tr.SCAN_H)] = 5e-2
    el = np.full(n, 30.0)
    el[round(42 / tr.SCAN_H)] = 70.0  # one sample above the band's top: no window may hold it
    sel = tr.select_window([_stretch(accel, el)], {**RULE, "elevation_deg": [5, 60]})
    assert not sel["start_s"] <= 42 < sel["start_s"] + 10
    assert sel["elevation_deg"][1] <= 60
    # two stretches of 6 s each: no 10 s window fits in one, none spans both
    short = [_stretch(np.ones(60), t0=0.0), _stretch(np.ones(60), t0=6.0)]
    assert tr.select_window(short, RULE) is None


def test_window_rule_on_adsb_selects_its_hardest_admissible_window():
    rule = {"duration_s": 120, "elevation_deg": [3, 60]}
    spec = {k: v for k, v in CARRIER.items() if k != "window_s"}
    chosen = tr.load({**spec, "window_rule": rule}, H, "carrier")
    sel = chosen.source["window_rule"]
    assert chosen.source["window_s"] == [sel["start_s"], 120.0] and chosen.t.size == 6000
    assert math.degrees(chosen.elevation.min()) >= 3
    assert math.degrees(chosen.elevation.max()) <= 60
    # measured at the frame rate, the chosen window accelerates more than the given one, itself
    # admissible (a steady turn seen at 3.5-6 deg)
    given = tr.load(CARRIER, H, "carrier")
    assert math.degrees(given.elevation.min()) >= 3
    assert math.degrees(given.elevation.max()) <= 60

    def rms(traj):
        return float(np.sqrt(np.mean(tr.sky_motion(traj.azimuth, traj.elevation, H)[1] ** 2)))

    assert rms(chosen) > rms(given)
    # the scan (blocks fitted, sampled at 10 Hz) ranks with the value the window has when fitted
    # alone at the frame rate, to 15%
    assert rms(chosen) == pytest.approx(sel["value"], rel=0.15)


def test_window_rule_on_a_pass_finds_the_keyhole(cbers):
    rule = {"duration_s": 120, "statistic": "azimuth_rate_rms"}
    traj = tr.load({**CBERS, "window_rule": rule}, H, "cbers")
    start = traj.source["window_s"][0]
    culmination = traj.source["culmination_s_after_rise"]
    assert start < culmination < start + 120
    # the whole pass's fastest azimuth is inside the window
    peak = cbers.t[np.argmax(np.abs(np.gradient(cbers.azimuth, H)))]
    assert start <= peak <= start + 120


@pytest.mark.parametrize(
    ("rule", "key", "problem"),
    [
        ({"statistic": "sky_accel_rms"}, "window_rule.duration_s", "required"),
        ({"duration_s": 120, "statistic": "jerk"}, "window_rule.statistic", "unknown 'jerk'"),
        ({"duration_s": 120, "select": "middle"}, "window_rule.select", "largest or smallest"),
        ({"duration_s": 120, "elevation_deg": [60, 5]}, "window_rule.elevation_deg", "low < high"),
        ({"duration_s": 120, "colour": 1}, "window_rule.colour", "unknown key"),
        ({"duration_s": 120, "elevation_deg": [80, 90]}, "window_rule", "no 120 s window"),
    ],
)
def test_a_bad_window_rule_is_one_line_naming_its_key(rule, key, problem):
    spec = {k: v for k, v in CARRIER.items() if k != "window_s"}
    with pytest.raises(ConfigError, match=rf"^config error: trajectories\.bad\.{key}: .*{problem}"):
        tr.load({**spec, "window_rule": rule}, H, "bad")


def test_window_s_and_window_rule_exclude_each_other():
    both = {**CARRIER, "window_rule": {"duration_s": 120}}
    for call in (lambda: tr.check(both, "bad"), lambda: tr.load(both, H, "bad")):
        with pytest.raises(ConfigError, match=r"trajectories\.bad\.window_rule: .*not both"):
            call()


# ----------------------------------------------------------------------------- scale


def test_one_hour_at_50_hz_builds():
    spec = {**BELEVINGS, "window_s": [9000, 3600], "max_gap_s": 10.0}
    traj = tr.load(spec, H, "hour")
    assert (
        traj.t.size == 180_000
        and traj.azimuth.dtype == np.float64
        and np.all(np.isfinite(traj.elevation))
    )
    assert traj.azimuth.nbytes == 1_440_000
    stats = tr.statistics(traj)
    assert stats["duration"] == pytest.approx(3600.0)
