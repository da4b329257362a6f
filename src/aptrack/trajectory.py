"""Trajectories: the angles a pointing terminal on the ground must follow (Sec. 3, eq. (14)-(15)).

The paper's experiment is one source of trajectories: a laser spot on a wall (eq. (14)-(15),
:mod:`aptrack.scenario`). The others are real motion as a ground station sees it:

``wall``
    The paper's path, :func:`aptrack.scenario.build` of a ``scenario`` section at the frame
    period, unchanged.
``adsb``
    An aircraft recorded by ADS-B, from the samples the ``traffic`` package ships as gzip JSON
    (found with :func:`importlib.util.find_spec`, never imported: it does not import with
    pandas 3). The barometric altitude (ft) times 0.3048 is taken as the height above the WGS-84
    ellipsoid, and the angles are geometric (no refraction): both are part of the recording's
    uncertainty (barometric and geometric heights differ by tens to hundreds of metres).
``tle``
    A satellite pass from two-line elements (sgp4's shipped verification file or given lines),
    propagated by skyfield at the frame rate from the rise through ``min_elevation_deg`` to the
    set through it. A pass near the zenith drives the azimuth gimbal through the keyhole, where
    the azimuth rate is the sky rate divided by cos(elevation): :func:`keyhole`.
``csv``
    A user's recording: (t, latitude, longitude, altitude) seen from a ``station``, or
    (t, azimuth, elevation), units in the column names.

Aircraft fixes come about once a second with a position resolution of about 5 m and a time
stamp good to about a second; the tracker runs at 1/h (50 Hz). The fixes are fitted in the
station's local east-north-up frame (metres) and converted to angles after, because the
aircraft's motion is smooth in metres (bounded accelerations, a resolution independent of the
range) while the angles are a nonlinear function of it whose curvature near the station or the
zenith is geometry, not noise, and is reproduced exactly by converting after the fit. The default
fit is a quintic smoothing spline (:class:`scipy.interpolate.UnivariateSpline`, k = 5) whose
residual at the fixes is a stated rms (``residual_m``): its jerk is piecewise quadratic, not
piecewise constant as a cubic spline's would be (a cubic spline is the paper's own model class
with a = 0, and would flatter it), and unlike an interpolating spline it does not turn the
fixes' quantisation into acceleration. The interpolating quintic (``interpolation:
quintic_interp``) is offered for comparison.

A window of a recording or a pass is either given (``window_s``: [start, duration]) or chosen by
a stated rule (``window_rule``, :func:`select_window`): among the windows of the given duration
that lie in one gap-free stretch of fixes (ADS-B: no gap over ``max_gap_s``, and ``MARGIN_S`` of
fixes on each side, so the fit's end effects never enter the choice) and whose elevation stays
inside ``elevation_deg``, the one whose ``statistic`` is the largest (or smallest). The
statistics are the rms or the largest value over the window of the line of sight's rate or
acceleration on the sky (:func:`sky_motion`) or of the azimuth gimbal's rate; the scan samples
the fitted path at ``SCAN_H`` (blocks of ``SCAN_BLOCK_S`` fitted as the window itself is), and
the chosen window is then fitted and sampled at the frame rate like a given one. The source
records the rule, what it selected and how it ranked among the candidates.

Every angle is in rad, every time in s; azimuth is measured from north towards east and
unwrapped (continuous through north), elevation above the local horizontal.
"""

from __future__ import annotations

import csv as _csv
import difflib
import functools
import gzip
import importlib.util
import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from aptrack.configbase import ConfigError

SOURCES = ("wall", "adsb", "tle", "csv")
INTERPOLATIONS = ("quintic_smoothing", "quintic_interp")
FT = 0.3048  # m per ft: ADS-B altitudes are barometric, in feet
MARGIN_S = 30.0  # fixes fitted beyond each end of a window, s: keeps the spline's end effects out
_KEYS = {
    "wall": {"source", "scenario"},
    "adsb": {
        "source",
        "sample",
        "flight",
        "station",
        "window_s",
        "window_rule",
        "interpolation",
        "residual_m",
        "max_gap_s",
        "outlier_m",
    },
    "tle": {
        "source",
        "catalog",
        "lines",
        "station",
        "min_elevation_deg",
        "pass",
        "search_days",
        "window_s",
        "window_rule",
    },
    "csv": {
        "source",
        "path",
        "station",
        "window_s",
        "window_rule",
        "interpolation",
        "residual_m",
        "max_gap_s",
        "outlier_m",
    },
}
_DEFAULTS = {
    "interpolation": "quintic_smoothing",  # see the module docstring
    "residual_m": 5.0,  # rms residual of the fit at the fixes, m: ADS-B's ~5 m position resolution
    "max_gap_s": 5.0,  # longest gap between fixes a window may hold, s: a few missed 1 s fixes
    "outlier_m": 500.0,  # a fix this far off the chord of its neighbours is dropped, m
    "min_elevation_deg": 10.0,  # the part of a pass a ground terminal can use above its horizon
    "pass": 0,
    "search_days": 3.0,  # how far after the epoch passes are searched, days
}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Angles of the line of sight from a ground terminal, sampled at the tracker's period.

    Attributes
    ----------
    t : (T,) ndarray
        Sample times, s from the trajectory's start (t[0] = 0, spacing h).
    azimuth : (T,) ndarray
        Azimuth, rad, unwrapped (for ``wall``: the paper's eq. (15) angle).
    elevation : (T,) ndarray
        Elevation, rad (the paper's "pitch").
    segment_starts : (S,) ndarray or None
        Start times of the marked segments, s (the wall path's maneuvers), or None.
    segment_labels : tuple of str
        One label per segment start, for figures.
    source : dict
        Where the trajectory came from: the source kind and what identifies the data (sample,
        aircraft, UTC start, station, TLE, fit and its measured residual), JSON-serialisable.
    """

    t: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    segment_starts: np.ndarray | None = None
    segment_labels: tuple[str, ...] = ()
    source: dict[str, Any] = field(default_factory=dict)

    @property
    def h(self) -> float:
        """Sampling period, s."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else math.nan

    @property
    def duration(self) -> float:
        """Duration covered by the samples, s (T h)."""
        return self.t.size * self.h


# ----------------------------------------------------------------------------- entry point


def load(spec: Mapping[str, Any], h: float, name: str | None = None) -> Trajectory:
    """One entry of the config's ``trajectories`` section to a :class:`Trajectory`.

    Parameters
    ----------
    spec
        The entry: ``source`` (``wall``, ``adsb``, ``tle`` or ``csv``) and that source's keys (the
        module docstring and the config's comments list them).
    h
        Sampling period, s: the trajectory is sampled at t = 0, h, 2h, ...
    name
        The entry's name in the section, for error messages (``trajectories.<name>.<key>``).

    Returns
    -------
    Trajectory

    Raises
    ------
    ConfigError
        For an unknown source or key, a missing key, a sample, flight or catalogue number that does
        not exist, a window outside the recording, a bad CSV or a TLE without the pass asked for.
    """
    where = f"trajectories.{name if name is not None else '<entry>'}"
    if not isinstance(spec, Mapping):
        raise ConfigError(where, "must be a mapping with a 'source' key")
    kind = spec.get("source")
    if kind is None:
        raise ConfigError(
            f"{where}.source", f"required key is missing (one of {', '.join(SOURCES)})"
        )
    if kind not in SOURCES:
        raise ConfigError(
            f"{where}.source", f"unknown source {kind!r} (one of {', '.join(SOURCES)})"
        )
    for key in spec:
        if key not in _KEYS[kind]:
            raise ConfigError(f"{where}.{key}", f"unknown key for source {kind!r}")
    h = float(h)
    if not (math.isfinite(h) and h > 0):
        raise ConfigError(f"{where}.h", f"sampling period must be positive and finite, got {h!r}")
    opts = {**{k: v for k, v in _DEFAULTS.items() if k in _KEYS[kind]}, **spec}
    return {"wall": _wall, "adsb": _adsb, "tle": _tle, "csv": _csv_source}[kind](opts, h, where)


def check(spec: Mapping[str, Any], name: str | None = None) -> None:
    """What can be checked of an entry without loading its data: a cheap check at config load.

    The source and its keys, a station's shape, the sample's name among the shipped samples and
    the catalogue number among the verification TLEs (each a directory listing or a small file).
    What needs the data (the window inside the recording, the flight in a sample holding several,
    a pass within the search span, a CSV's columns) is checked by :func:`load`.

    Raises
    ------
    ConfigError
        On the first problem, as ``trajectories.<name>.<key>: <problem>``.
    """
    where = f"trajectories.{name if name is not None else '<entry>'}"
    if not isinstance(spec, Mapping):
        raise ConfigError(where, "must be a mapping with a 'source' key")
    kind = spec.get("source")
    if kind not in SOURCES:
        raise ConfigError(
            f"{where}.source",
            f"{'unknown source ' + repr(kind) if kind is not None else 'required key is missing'}"
            f" (one of {', '.join(SOURCES)})",
        )
    for key in spec:
        if key not in _KEYS[kind]:
            raise ConfigError(f"{where}.{key}", f"unknown key for source {kind!r}")
    opts = {**{k: v for k, v in _DEFAULTS.items() if k in _KEYS[kind]}, **spec}
    if kind in ("adsb", "tle") or opts.get("station") is not None:
        _station(opts, where)
    if opts.get("window_rule") is not None:
        if opts.get("window_s") is not None:
            raise ConfigError(f"{where}.window_rule", "give window_s or window_rule, not both")
        window_rule(opts["window_rule"], where)
    if kind == "adsb":
        sample = _need(opts, "sample", where)
        try:
            names = samples()
        except ModuleNotFoundError as err:
            raise ConfigError(f"{where}.sample", str(err)) from None
        if sample not in names:
            close = difflib.get_close_matches(str(sample), names, n=4, cutoff=0.4)
            hint = f"; did you mean {', '.join(close)}" if close else ""
            raise ConfigError(
                f"{where}.sample",
                f"no sample {sample!r} among the {len(names)} shipped "
                f"(e.g. featured/belevingsvlucht){hint}",
            )
    elif kind == "tle":
        if (opts.get("catalog") is None) == (opts.get("lines") is None):
            raise ConfigError(
                f"{where}.catalog",
                "give exactly one of catalog (a number in sgp4's verification file) or lines",
            )
        if opts.get("catalog") is not None:
            tles = verification_tles()
            if opts["catalog"] not in tles:
                raise ConfigError(
                    f"{where}.catalog",
                    f"{opts['catalog']!r} is not in sgp4's verification file "
                    f"({', '.join(f'{k:05d}' for k in sorted(tles))})",
                )
    elif kind == "csv":
        _need(opts, "path", where)
    elif kind == "wall" and opts.get("scenario") is not None:
        _wall_section(opts["scenario"], where)


def _need(opts: Mapping[str, Any], key: str, where: str) -> Any:
    if opts.get(key) is None:
        raise ConfigError(f"{where}.{key}", "required key is missing")
    return opts[key]


def _number(value: Any, key: str, where: str, *, positive: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}.{key}", f"must be a number, got {value!r}") from None
    if not math.isfinite(x) or (positive and x <= 0):
        raise ConfigError(
            f"{where}.{key}",
            f"must be a {'positive ' if positive else ''}finite number, got {value!r}",
        )
    return x


def _station(opts: Mapping[str, Any], where: str) -> tuple[float, float, float]:
    st = _need(opts, "station", where)
    if not isinstance(st, Sequence) or isinstance(st, str) or len(st) != 3:
        raise ConfigError(f"{where}.station", "must be [latitude deg, longitude deg, altitude m]")
    lat, lon, alt = (_number(v, "station", where) for v in st)
    if not (-90 <= lat <= 90 and -180 <= lon <= 360):
        raise ConfigError(f"{where}.station", f"latitude {lat} or longitude {lon} out of range")
    return lat, lon, alt


# ----------------------------------------------------------------------------- wall


def _wall(opts: Mapping[str, Any], h: float, where: str) -> Trajectory:
    """The paper's path (eq. (14)-(15)): :func:`aptrack.scenario.build`, angles bit for bit."""
    from aptrack import scenario

    section = opts.get("scenario")
    if section is None:
        # The default config file's wall (the repository's own file, which its tests validate):
        # read with the config's plain parts, so that no import circle runs through the config.
        from aptrack import configbase

        section = configbase.read_file(configbase.DEFAULT_CONFIG)["scenario"]
    _wall_section(section, where)
    try:
        scn = scenario.build(section, h)
    except (KeyError, TypeError, ValueError) as err:
        raise ConfigError(f"{where}.scenario", f"not a valid scenario section ({err!r})") from None
    return from_scenario(scn)


def _wall_section(section: Any, where: str) -> None:
    """A wall entry's own scenario section: a mapping, without a frame period of its own."""
    if not isinstance(section, Mapping):
        raise ConfigError(f"{where}.scenario", "must be a scenario section (a mapping)")
    if "h" in section:
        raise ConfigError(
            f"{where}.scenario.h", "moved: the frame period is frames.period_s (the h argument), "
            "not the wall's",
        )


def from_scenario(scn: Any) -> Trajectory:
    """The trajectory of the paper's wall path: the one conversion from the ``wall`` source.

    Parameters
    ----------
    scn : aptrack.scenario.Scenario
        The sampled wall path (:func:`aptrack.scenario.build` or :func:`aptrack.scenario.load`
        of ``data/scenario.csv``).

    Returns
    -------
    Trajectory
        The tracking system's angles of eq. (15), the very arrays of ``scn`` (no copy, no
        arithmetic, so every file downstream is byte-identical to one made from the scenario),
        its segment starts and labels. The wall geometry (the spot's y, z and the turntable's
        own angles of eq. (14)) stays with the scenario: only Fig. 3 draws it.
    """
    return Trajectory(
        t=scn.t,
        azimuth=scn.azimuth,
        elevation=scn.elevation,
        segment_starts=scn.segment_starts,
        segment_labels=tuple(scn.labels),
        source={"source": "wall", "equation": "(15)"},
    )


def from_arrays(data: Mapping[str, Any]) -> Trajectory:
    """The trajectory a trajectory stage's file holds (:func:`aptrack.realmotion.build`'s arrays).

    Parameters
    ----------
    data
        ``t``, ``azimuth``, ``elevation``; optionally ``segment_starts`` (its marks) and
        ``source`` (its provenance as JSON).

    Returns
    -------
    Trajectory
        The same arrays, the marks (None when the file has none) and the source: what the stages
        that draw or score segments (Fig. 4, the join responses) read, whatever the source.
    """
    starts = data.get("segment_starts")
    return Trajectory(
        t=np.asarray(data["t"]),
        azimuth=np.asarray(data["azimuth"]),
        elevation=np.asarray(data["elevation"]),
        segment_starts=None if starts is None else np.asarray(starts, dtype=float),
        source=json.loads(str(data["source"])) if "source" in data else {},
    )


# ----------------------------------------------------------------------------- geometry


def _enu(lat_deg, lon_deg, alt_m, station: tuple[float, float, float]):
    """Geodetic (deg, deg, m above WGS-84) to the station's east-north-up frame, m."""
    import pymap3d

    lat0, lon0, alt0 = station
    # deg=False: pymap3d takes and gives radians (its default, deg=True, is degrees).
    return pymap3d.geodetic2enu(
        np.deg2rad(lat_deg), np.deg2rad(lon_deg), np.asarray(alt_m, float),
        math.radians(lat0), math.radians(lon0), alt0, deg=False,
    )  # fmt: skip


def enu_to_angles(e: np.ndarray, n: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth (from north towards east, unwrapped) and elevation of local ENU vectors, rad.

    The same formulas as ``pymap3d.enu2aer(..., deg=False)``, without its zeroing of components
    under 1 mm (done in place on its inputs), which would put a step into a path crossing an axis.
    """
    e, n, u = (np.asarray(x, dtype=float) for x in (e, n, u))
    return np.unwrap(np.arctan2(e, n)), np.arctan2(u, np.hypot(e, n))


def sky_motion(az: np.ndarray, el: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The line of sight's rate and acceleration on the sky, rad/s and rad/s^2, per sample.

    The rate is |du/dt| of the unit vector u (= sqrt((cos E dA/dt)^2 + (dE/dt)^2)); the
    acceleration is the part of d2u/dt2 across u (its part along u, -|du/dt|^2, only keeps u a
    unit vector). Central differences at period ``h`` (``numpy.gradient``). Both are what a
    gimbal-free pointing error sees, free of the azimuth keyhole.
    """
    u = _unit_vectors(az, el)
    du = np.gradient(u, h, axis=1)
    d2u = np.gradient(du, h, axis=1)
    across = d2u - np.sum(d2u * u, axis=0) * u
    return np.linalg.norm(du, axis=0), np.linalg.norm(across, axis=0)


# ----------------------------------------------------------------------------- window rule

#: Sampling period of the window rule's scan, s: the ranking needs the motion's seconds-long
#: shape, not the frame rate, and a tenth of a second keeps an hours-long recording cheap.
SCAN_H = 0.1
#: Length of the blocks the scan fits a long recording in, s: FITPACK's smoothing spline costs
#: grow faster than the fixes (an 18 000-fix recording: tens of seconds), 600 fixes cost ms.
SCAN_BLOCK_S = 600.0
WINDOW_QUANTITIES = ("sky_accel", "sky_rate", "azimuth_rate")
WINDOW_STATISTICS = tuple(f"{q}_{how}" for q in WINDOW_QUANTITIES for how in ("rms", "max"))
_RULE_KEYS = {"duration_s", "statistic", "select", "elevation_deg", "step_s"}
_RULE_DEFAULTS = {
    "statistic": "sky_accel_rms",
    "select": "largest",
    "elevation_deg": [-90.0, 90.0],
    "step_s": 1.0,
}


def window_rule(spec: Any, where: str) -> dict[str, Any]:
    """A ``window_rule`` entry checked and completed with its defaults.

    Keys: ``duration_s`` (required), ``statistic`` (one of :data:`WINDOW_STATISTICS`, default
    ``sky_accel_rms``), ``select`` (``largest`` or ``smallest``), ``elevation_deg`` ([low, high]:
    the window's elevation stays inside), ``step_s`` (the candidates' start spacing, s).

    Raises
    ------
    ConfigError
        As ``<where>.window_rule.<key>: <problem>``.
    """
    key = f"{where}.window_rule"
    if not isinstance(spec, Mapping):
        raise ConfigError(key, "must be a mapping with duration_s (and statistic, select, ...)")
    for k in spec:
        if k not in _RULE_KEYS:
            raise ConfigError(f"{key}.{k}", f"unknown key (one of {', '.join(sorted(_RULE_KEYS))})")
    rule = {**_RULE_DEFAULTS, **spec}
    if "duration_s" not in spec:
        raise ConfigError(f"{key}.duration_s", "required key is missing")
    rule["duration_s"] = _number(rule["duration_s"], "window_rule.duration_s", where, positive=True)
    rule["step_s"] = _number(rule["step_s"], "window_rule.step_s", where, positive=True)
    if rule["statistic"] not in WINDOW_STATISTICS:
        raise ConfigError(
            f"{key}.statistic",
            f"unknown {rule['statistic']!r} (one of {', '.join(WINDOW_STATISTICS)})",
        )
    if rule["select"] not in ("largest", "smallest"):
        raise ConfigError(f"{key}.select", f"must be largest or smallest, got {rule['select']!r}")
    band = rule["elevation_deg"]
    if not isinstance(band, Sequence) or isinstance(band, str) or len(band) != 2:
        raise ConfigError(f"{key}.elevation_deg", "must be [low deg, high deg]")
    lo, hi = (_number(b, "window_rule.elevation_deg", where) for b in band)
    if not -90 <= lo < hi <= 90:
        raise ConfigError(f"{key}.elevation_deg", f"needs -90 <= low < high <= 90, got {band}")
    rule["elevation_deg"] = [lo, hi]
    return rule


def _quantities(az: np.ndarray, el: np.ndarray, h: float) -> dict[str, np.ndarray]:
    """The window rule's per-sample quantities of one contiguous stretch of samples."""
    rate, accel = sky_motion(az, el, h)
    return {"sky_rate": rate, "sky_accel": accel, "azimuth_rate": np.abs(np.gradient(az, h))}


def select_window(
    stretches: Sequence[tuple[float, np.ndarray, dict[str, np.ndarray]]],
    rule: Mapping[str, Any],
    h: float = SCAN_H,
) -> dict[str, Any] | None:
    """The window a rule selects among contiguous sampled stretches (module docstring).

    Parameters
    ----------
    stretches
        Each ``(t0, elevation, quantities)``: the time of its first sample (s), the elevation
        (rad) and :func:`_quantities`' arrays, all sampled at ``h`` from ``t0``; a window never
        spans two stretches.
    rule
        A :func:`window_rule` (``duration_s``, ``statistic``, ``select``, ``elevation_deg``,
        ``step_s``).
    h
        The stretches' sampling period, s.

    Returns
    -------
    dict or None
        ``start_s`` (s, the time axis of ``t0``), ``value`` (the selected window's statistic, SI),
        ``candidates`` (how many windows were admissible), ``candidate_values`` ([min, median,
        max] of the statistic over them), ``elevation_deg`` ([min, max] in the window); None when
        no window is admissible. On a tie (to 1e-9 relative) the earliest window wins.
    """
    quantity, how = rule["statistic"].rsplit("_", 1)
    width = round(rule["duration_s"] / h)
    step = max(1, round(rule["step_s"] / h))
    lo, hi = (math.radians(b) for b in rule["elevation_deg"])
    starts, values, el_lo, el_hi = [], [], [], []
    from numpy.lib.stride_tricks import sliding_window_view

    for t0, el, q in stretches:
        if el.size < width:
            continue
        first = np.arange(0, el.size - width + 1, step)
        x = np.nan_to_num(q[quantity])  # unfitted samples: their windows fail the elevation test
        if how == "rms":
            c = np.concatenate([[0.0], np.cumsum(x * x)])
            v = np.sqrt(np.maximum(c[first + width] - c[first], 0.0) / width)
        else:
            v = sliding_window_view(x, width)[first].max(axis=1)
        view = sliding_window_view(el, width)[first]
        e_lo, e_hi = view.min(axis=1), view.max(axis=1)
        ok = (e_lo >= lo) & (e_hi <= hi)
        starts.append(t0 + first[ok] * h)
        values.append(v[ok])
        el_lo.append(e_lo[ok])
        el_hi.append(e_hi[ok])
    if not starts or not sum(v.size for v in values):
        return None
    starts, values = np.concatenate(starts), np.concatenate(values)
    el_lo, el_hi = np.concatenate(el_lo), np.concatenate(el_hi)
    # the earliest of the best, ties taken to 1e-9 relative (running sums' rounding)
    best = values.max() if rule["select"] == "largest" else values.min()
    near = np.abs(values - best) <= 1e-9 * abs(best)
    k = int(np.flatnonzero(near)[0])
    return {
        "start_s": float(starts[k]),
        "value": float(values[k]),
        "candidates": int(values.size),
        "candidate_values": [float(values.min()), float(np.median(values)), float(values.max())],
        "elevation_deg": [math.degrees(el_lo[k]), math.degrees(el_hi[k])],
    }


def _no_window(rule: Mapping[str, Any], where: str, what: str) -> ConfigError:
    return ConfigError(
        f"{where}.window_rule",
        f"no {rule['duration_s']:g} s window {what} keeps its elevation within "
        f"{rule['elevation_deg'][0]:g}-{rule['elevation_deg'][1]:g} deg",
    )


# ----------------------------------------------------------------------------- fixes -> frames


@dataclass(frozen=True)
class _Fit:
    enu: np.ndarray  # (3, T) positions at the frames, m
    residual_rms: tuple[float, float, float]  # rms residual at the fitted fixes per axis, m
    n_fixes: int


def _fit_fixes(
    tf: np.ndarray, enu: np.ndarray, frames: np.ndarray, method: str, residual: np.ndarray
) -> _Fit:
    """Fit the fixes (times tf, (3, N) ENU) and evaluate at the frame times, per axis."""
    from scipy.interpolate import UnivariateSpline, make_interp_spline

    out = np.empty((3, frames.size))
    rms = []
    for i in range(3):
        if method == "quintic_smoothing":
            # s bounds the sum of squared residuals: N r^2 for an rms residual r. FITPACK adds
            # knots until the residual meets s (to 0.1 %) or the spline interpolates.
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                spl = UnivariateSpline(tf, enu[i], k=5, s=tf.size * residual[i] ** 2)
        else:
            spl = make_interp_spline(tf, enu[i], k=5)
        out[i] = spl(frames)
        rms.append(float(np.sqrt(np.mean((spl(tf) - enu[i]) ** 2))))
    return _Fit(out, (rms[0], rms[1], rms[2]), tf.size)


def _scan_fixes(
    rel: np.ndarray, enu: np.ndarray, method: str, residual: np.ndarray, max_gap: float
) -> list[tuple[float, np.ndarray, dict[str, np.ndarray]]]:
    """The window rule's stretches of a recording: fitted as a window is, sampled at SCAN_H.

    The fixes (times ``rel``, (3, N) ENU) are split at gaps over ``max_gap``; each stretch keeps
    ``MARGIN_S`` of fixes at either end out of its samples and is fitted in blocks of
    ``SCAN_BLOCK_S`` with ``MARGIN_S`` of fixes beyond each block. The quantities are computed
    block by block (two blocks' fits differ by a fraction of the residual: differentiated
    across a join, that would be acceleration).
    """
    breaks = np.flatnonzero(np.diff(rel) > max_gap) + 1
    out = []
    for idx in np.split(np.arange(rel.size), breaks):
        lo, hi = rel[idx[0]] + MARGIN_S, rel[idx[-1]] - MARGIN_S
        if hi - lo < SCAN_H:
            continue
        grid = lo + np.arange(math.floor((hi - lo) / SCAN_H) + 1) * SCAN_H
        el = np.empty(grid.size)
        q = {k: np.empty(grid.size) for k in WINDOW_QUANTITIES}
        per = max(1, round(SCAN_BLOCK_S / SCAN_H))
        for b in range(0, grid.size, per):
            g = grid[b : b + per]
            near = idx[(rel[idx] >= g[0] - MARGIN_S) & (rel[idx] <= g[-1] + MARGIN_S)]
            if near.size < 6 or g.size < 3:  # too few fixes to fit: no admissible sample
                el[b : b + per] = np.nan
                for k in q:
                    q[k][b : b + per] = np.nan
                continue
            fit = _fit_fixes(rel[near], enu[:, near], g, method, residual)
            az, e = enu_to_angles(*fit.enu)
            el[b : b + g.size] = e
            for k, v in _quantities(az, e, SCAN_H).items():
                q[k][b : b + g.size] = v
        out.append((float(grid[0]), el, q))
    return out


def _drop_outliers(tf: np.ndarray, enu: np.ndarray, limit: float) -> np.ndarray:
    """Mask of the fixes kept: repeatedly drop the fix farthest from its neighbours' chord.

    Such a fix is a decoding error (altitude jumps of kilometres in some samples) or a fix whose
    time stamp is seconds off (in belevingsvlucht, 28 fixes sit ~700 m ahead of their neighbours,
    where the aircraft would be 4-5 s later); kept, it would pull the smoothing spline along with
    it, its residual budget spent on one point. Real motion departs from the chord by a dt^2 / 8:
    under 100 m for 3 g and 5 s between fixes.
    """
    keep = np.ones(tf.size, dtype=bool)
    while keep.sum() >= 3:
        idx = np.flatnonzero(keep)
        t, x = tf[idx], enu[:, idx]
        w = (t[1:-1] - t[:-2]) / (t[2:] - t[:-2])
        chord = x[:, :-2] + w * (x[:, 2:] - x[:, :-2])
        dev = np.hypot.reduce(np.abs(x[:, 1:-1] - chord), axis=0)
        worst = int(np.argmax(dev))
        if dev[worst] <= limit:
            break
        keep[idx[worst + 1]] = False
    return keep


def _fixes_to_trajectory(
    tf: np.ndarray,
    lat: np.ndarray,
    lon: np.ndarray,
    alt: np.ndarray,
    opts: Mapping[str, Any],
    h: float,
    where: str,
    provenance: dict[str, Any],
) -> Trajectory:
    """Clean geodetic fixes (s, deg, deg, m), cut the window, fit in ENU, convert to angles."""
    station = _station(opts, where)
    method = opts["interpolation"]
    if method not in INTERPOLATIONS:
        raise ConfigError(
            f"{where}.interpolation",
            f"unknown method {method!r} (one of {', '.join(INTERPOLATIONS)})",
        )
    res = opts["residual_m"]
    res = np.broadcast_to(
        [_number(r, "residual_m", where, positive=True) for r in np.atleast_1d(res)], (3,)
    ) if np.ndim(res) in (0, 1) and np.size(res) in (1, 3) else None  # fmt: skip
    if res is None:
        raise ConfigError(f"{where}.residual_m", "must be a number or [east, north, up], m")
    max_gap = _number(opts["max_gap_s"], "max_gap_s", where, positive=True)
    outlier = _number(opts["outlier_m"], "outlier_m", where, positive=True)

    e, n, u = _enu(lat, lon, alt, station)
    enu = np.stack([e, n, u])
    keep = _drop_outliers(tf, enu, outlier)
    tf, enu = tf[keep], enu[:, keep]
    if tf.size < 6:
        raise ConfigError(where, f"only {tf.size} usable fixes, a quintic needs at least 6")
    t_first = tf[0]
    rel = tf - t_first
    window = opts.get("window_s")
    selected = None
    if opts.get("window_rule") is not None:
        if window is not None:
            raise ConfigError(f"{where}.window_rule", "give window_s or window_rule, not both")
        rule = window_rule(opts["window_rule"], where)
        selected = select_window(_scan_fixes(rel, enu, method, res, max_gap), rule)
        if selected is None:
            raise _no_window(rule, where, f"with {MARGIN_S:g} s of gap-free fixes around it")
        selected["rule"] = rule
        start, dur = selected["start_s"], rule["duration_s"]
    elif window is None:
        start, dur = 0.0, float(rel[-1])
    else:
        if not isinstance(window, Sequence) or isinstance(window, str) or len(window) != 2:
            raise ConfigError(
                f"{where}.window_s", "must be [start s from the first fix, duration s]"
            )
        start = _number(window[0], "window_s", where)
        dur = _number(window[1], "window_s", where, positive=True)
    if start < 0 or start + dur > rel[-1] + 1e-9:
        raise ConfigError(
            f"{where}.window_s",
            f"[{start:g}, {start + dur:g}] s lies outside the recording "
            f"(fixes from 0 to {rel[-1]:g} s)",
        )
    nframes = round(dur / h)
    frames = start + np.arange(nframes) * h
    # the fixes spanning the window: the last at or before its start to the first at or after
    lo = max(int(np.searchsorted(rel, start, side="right")) - 1, 0)
    hi = min(int(np.searchsorted(rel, start + dur, side="left")), rel.size - 1)
    gaps = np.diff(rel[lo : hi + 1])
    if gaps.size and gaps.max() > max_gap:
        g = int(np.argmax(gaps))
        raise ConfigError(
            f"{where}.window_s",
            f"a gap of {gaps[g]:g} s between fixes at {rel[lo + g]:g} s (max_gap_s = {max_gap:g})",
        )
    sel = (rel >= start - MARGIN_S) & (rel <= start + dur + MARGIN_S)
    if sel.sum() < 6:
        raise ConfigError(f"{where}.window_s", f"only {int(sel.sum())} fixes in the window, need 6")
    fit = _fit_fixes(rel[sel] - start, enu[:, sel], frames - start, method, res)
    az, el = enu_to_angles(*fit.enu)
    source = {
        **provenance,
        "station": list(station),
        "window_s": [start, dur],
        **({"window_rule": selected} if selected is not None else {}),
        "start_unix_s": float(t_first + start),
        "interpolation": method,
        "residual_m": [float(r) for r in res] if method == "quintic_smoothing" else None,
        "residual_rms_m": list(fit.residual_rms),
        "n_fixes": fit.n_fixes,
        "n_outliers": int((~keep).sum()),
        "range_m": [
            float(np.min(np.linalg.norm(fit.enu, axis=0))),
            float(np.max(np.linalg.norm(fit.enu, axis=0))),
        ],
    }
    return Trajectory(np.arange(nframes) * h, az, el, source=source)


# ----------------------------------------------------------------------------- adsb


def samples_dir() -> Path:
    """The folder of ``traffic``'s recorded samples, found without importing ``traffic``."""
    spec = importlib.util.find_spec("traffic")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(
            "the 'traffic' package (data only) is not installed: "
            "pip install --no-deps -r environment-data.txt"
        )
    return Path(next(iter(spec.submodule_search_locations))) / "data" / "samples"


def samples() -> list[str]:
    """Names of the recorded samples (``featured/belevingsvlucht``, ...), sorted."""
    root = samples_dir()
    return sorted(
        p.relative_to(root).as_posix()[: -len(".json.gz")] for p in root.glob("**/*.json.gz")
    )


@functools.lru_cache(maxsize=2)
def _read_records(path: Path) -> list[dict[str, Any]]:
    """Rows of a sample: a JSON list of records, or pandas' column-oriented {column: {row: v}}."""
    with gzip.open(path, "rt", encoding="utf-8") as fh:
        data = json.load(fh)
    if isinstance(data, list):
        return data
    cols = list(data)
    index = list(data[cols[0]]) if cols else []
    return [{c: data[c].get(i) for c in cols} for i in index]


def _unix_s(stamp: Any) -> float:
    if isinstance(stamp, int | float):
        return float(stamp) / 1e3  # pandas writes datetimes as ms since 1970
    return datetime.fromisoformat(str(stamp)).timestamp()


def _value(x: Any) -> float:
    return math.nan if x is None else float(x)


def _adsb(opts: Mapping[str, Any], h: float, where: str) -> Trajectory:
    """An aircraft of one of ``traffic``'s samples (module docstring)."""
    sample = _need(opts, "sample", where)
    names = samples()
    if sample not in names:
        close = difflib.get_close_matches(str(sample), names, n=4, cutoff=0.4)
        hint = f"; did you mean {', '.join(close)}" if close else ""
        raise ConfigError(
            f"{where}.sample",
            f"no sample {sample!r} among the {len(names)} shipped "
            f"(e.g. featured/belevingsvlucht){hint}",
        )
    rows = _read_records(samples_dir() / f"{sample}.json.gz")
    aircraft: dict[str, set[str]] = {}
    for r in rows:
        aircraft.setdefault(str(r.get("icao24")), set()).add(str(r.get("callsign") or "").strip())
    flight = opts.get("flight")

    def choices() -> str:
        items = [
            f"{k} ({'/'.join(sorted(c for c in v if c)) or '-'})"
            for k, v in sorted(aircraft.items())
        ]
        more = f", ... {len(items) - 6} more" if len(items) > 6 else ""
        return ", ".join(items[:6]) + more

    if flight is None:
        if len(aircraft) > 1:
            raise ConfigError(
                f"{where}.flight", f"required: {sample} holds {len(aircraft)} aircraft: {choices()}"
            )
        icao = next(iter(aircraft))
    else:
        key = str(flight).strip().lower()
        match = [
            k for k, v in aircraft.items() if k.lower() == key or key in {c.lower() for c in v}
        ]
        if not match:
            raise ConfigError(f"{where}.flight", f"no aircraft {flight!r} in {sample}: {choices()}")
        if len(match) > 1:
            raise ConfigError(
                f"{where}.flight",
                f"callsign {flight!r} is flown by several aircraft: {', '.join(match)}",
            )
        icao = match[0]
    mine = [r for r in rows if str(r.get("icao24")) == icao]
    t = np.array([_unix_s(r["timestamp"]) for r in mine])
    lat = np.array([_value(r.get("latitude")) for r in mine])
    lon = np.array([_value(r.get("longitude")) for r in mine])
    alt = np.array([_value(r.get("altitude")) for r in mine]) * FT
    # fixes without position are dropped; some samples' records are not in time order
    ok = np.isfinite(t) & np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt)
    order = np.argsort(t[ok], kind="stable")
    t, lat, lon, alt = (x[ok][order] for x in (t, lat, lon, alt))
    # a state vector repeats the last position until a new one is decoded (forward fill): such a
    # repeat is no new fix, and keeping it would put a stop-and-go into the motion
    new = np.ones(t.size, dtype=bool)
    new[1:] = ((lat[1:] != lat[:-1]) | (lon[1:] != lon[:-1])) & (t[1:] > t[:-1])
    callsigns = sorted(c for c in aircraft[icao] if c)
    provenance = {
        "source": "adsb",
        "sample": sample,
        "icao24": icao,
        "callsign": callsigns[0] if callsigns else None,
        "altitude": "barometric ft x 0.3048 as height above WGS-84; geometric angles",
        "n_repeats_dropped": int((~new).sum()),
    }
    return _fixes_to_trajectory(t[new], lat[new], lon[new], alt[new], opts, h, where, provenance)


# ----------------------------------------------------------------------------- tle


def verification_tles() -> dict[int, tuple[str, str, str]]:
    """The TLEs of sgp4's shipped verification file (Vallado's SGP4-VER.TLE).

    Returns a mapping catalogue number -> (name, line 1, line 2).

    The file's second lines carry the test's start, stop and step after column 69; they are cut
    off. The name is the file's comment above the entry (without its test note). Where a number
    appears twice (20413) the first entry is kept.
    """
    spec = importlib.util.find_spec("sgp4")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("the 'sgp4' package is not installed")
    path = Path(next(iter(spec.submodule_search_locations))) / "SGP4-VER.TLE"
    out: dict[int, tuple[str, str, str]] = {}
    name, line1 = "", None
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            label = line[1:].split("#")[0].strip()
            if label:
                name = label
        elif line.startswith("1 "):
            line1 = line[:69]
        elif line.startswith("2 ") and line1 is not None:
            number = int(line[2:7])
            out.setdefault(number, (name, line1, line[:69]))
            name, line1 = "", None
    return out


def _satellite(opts: Mapping[str, Any], where: str):
    from skyfield.api import EarthSatellite, load

    # builtin: the leap-second and Delta T tables skyfield ships, so nothing is downloaded
    ts = load.timescale(builtin=True)
    if (opts.get("catalog") is None) == (opts.get("lines") is None):
        raise ConfigError(
            f"{where}.catalog",
            "give exactly one of catalog (a number in sgp4's verification file) or lines",
        )
    if opts.get("catalog") is not None:
        tles = verification_tles()
        try:
            number = int(opts["catalog"])
        except (TypeError, ValueError):
            number = -1
        if number not in tles:
            raise ConfigError(
                f"{where}.catalog",
                f"{opts['catalog']!r} is not in sgp4's verification file "
                f"({', '.join(f'{k:05d}' for k in sorted(tles))})",
            )
        name, l1, l2 = tles[number]
    else:
        lines = opts["lines"]
        if isinstance(lines, str):
            lines = lines.strip().splitlines()
        if len(lines) != 2 or not (
            str(lines[0]).startswith("1 ") and str(lines[1]).startswith("2 ")
        ):
            raise ConfigError(f"{where}.lines", "must be the two TLE lines, starting '1 ' and '2 '")
        name, l1, l2 = "", str(lines[0])[:69], str(lines[1])[:69]
    try:
        sat = EarthSatellite(l1, l2, name or None, ts)
    except (ValueError, IndexError) as err:
        raise ConfigError(
            f"{where}.{'catalog' if opts.get('catalog') is not None else 'lines'}",
            f"unreadable TLE ({err})",
        ) from None
    return ts, sat, name, l1, l2


def passes(spec: Mapping[str, Any], name: str | None = None) -> list[dict[str, float]]:
    """The passes of a ``tle`` entry over its station, in the search span after the epoch.

    Returns
    -------
    list of dict
        Per complete pass (a rise through ``min_elevation_deg`` followed by a set): ``rise_s``,
        ``culmination_s``, ``set_s`` (s after the epoch) and ``max_elevation`` (rad), in time order.
    """
    where = f"trajectories.{name if name is not None else '<entry>'}"
    opts = {**{k: v for k, v in _DEFAULTS.items() if k in _KEYS["tle"]}, **spec}
    return _passes(opts, where)[2]


def _passes(opts: Mapping[str, Any], where: str):
    from skyfield.api import wgs84

    ts, sat, name, l1, l2 = _satellite(opts, where)
    lat, lon, alt = _station(opts, where)
    min_el = _number(opts["min_elevation_deg"], "min_elevation_deg", where)
    days = _number(opts["search_days"], "search_days", where, positive=True)
    topos = wgs84.latlon(lat, lon, elevation_m=alt)
    epoch = sat.epoch
    with np.errstate(all="ignore"):
        times, events = sat.find_events(topos, epoch, epoch + days, altitude_degrees=min_el)
    sec = (times.tt - epoch.tt) * 86400.0
    rel = (sat - topos).at

    def elevation(s: np.ndarray | float) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        # two-part Julian date: one float of JD carries only ~40 us, which the frame-to-frame
        # second differences of the angles would turn into noise
        t = ts.tt_jd(epoch.whole, epoch.tt_fraction + s / 86400.0)
        return rel(t).altaz()[0].radians

    from scipy.optimize import brentq

    target = math.radians(min_el)

    def above(s: float) -> float:
        return float(elevation(s)[0]) - target

    def refine(s: float) -> float:
        # find_events resolves its times to about half a second: refine them to 0.1 us
        lo, hi = above(s - 2.0), above(s + 2.0)
        return brentq(above, s - 2.0, s + 2.0, xtol=1e-7) if lo * hi < 0 else s

    out = []
    ev = list(events)
    i = 0
    while i < len(ev):
        if ev[i] != 0:  # the satellite is already up at the epoch: not a pass rising after it
            i += 1
            continue
        j = i + 1  # a rise: find its set and the highest culmination in between
        while j < len(ev) and ev[j] != 2:
            j += 1
        if j >= len(ev):
            break
        culm = [k for k in range(i + 1, j) if ev[k] == 1]
        if culm:
            top = max(culm, key=lambda k: float(elevation(sec[k])[0]))
            out.append(
                {
                    "rise_s": refine(sec[i]),
                    "culmination_s": float(sec[top]),
                    "set_s": refine(sec[j]),
                    "max_elevation": float(elevation(sec[top])[0]),
                }
            )
        i = j + 1
    return ts, (name, l1, l2, epoch, rel), out


def _tle(opts: Mapping[str, Any], h: float, where: str) -> Trajectory:
    """A satellite pass (module docstring), sampled from rise to set through min_elevation_deg."""
    ts, (name, l1, l2, epoch, rel), found = _passes(opts, where)
    which = opts["pass"]
    if not found:
        raise ConfigError(
            f"{where}.pass",
            f"no pass above {opts['min_elevation_deg']} deg "
            f"within {opts['search_days']} days of the epoch",
        )
    if which == "highest":
        index = int(np.argmax([p["max_elevation"] for p in found]))
    else:
        try:
            index = int(which)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{where}.pass", f"must be a pass number (0 = first) or 'highest', got {which!r}"
            ) from None
        if not 0 <= index < len(found):
            raise ConfigError(
                f"{where}.pass",
                f"pass {index} asked for, {len(found)} found within {opts['search_days']} days",
            )
    p = found[index]
    n = math.floor((p["set_s"] - p["rise_s"]) / h) + 1
    start = 0.0
    window = opts.get("window_s")
    selected = None
    if opts.get("window_rule") is not None:
        if window is not None:
            raise ConfigError(f"{where}.window_rule", "give window_s or window_rule, not both")
        rule = window_rule(opts["window_rule"], where)
        grid = np.arange(math.floor((p["set_s"] - p["rise_s"]) / SCAN_H) + 1) * SCAN_H
        scan = rel(ts.tt_jd(epoch.whole, epoch.tt_fraction + (p["rise_s"] + grid) / 86400.0))
        el_s, az_s, _ = scan.altaz()
        az_r, el_r = np.unwrap(az_s.radians), el_s.radians
        selected = select_window([(0.0, el_r, _quantities(az_r, el_r, SCAN_H))], rule)
        if selected is None:
            raise _no_window(rule, where, f"of pass {index}")
        selected["rule"] = rule
        start = selected["start_s"]
        n = round(rule["duration_s"] / h)
    elif window is not None:
        # a part of the pass: [start s after the rise through min_elevation_deg, duration s]
        if not isinstance(window, Sequence) or isinstance(window, str) or len(window) != 2:
            raise ConfigError(f"{where}.window_s", "must be [start s after the rise, duration s]")
        start = _number(window[0], "window_s", where)
        dur = _number(window[1], "window_s", where, positive=True)
        if start < 0 or start + dur > p["set_s"] - p["rise_s"] + 1e-9:
            raise ConfigError(
                f"{where}.window_s",
                f"[{start:g}, {start + dur:g}] s lies outside the pass "
                f"(0 to {p['set_s'] - p['rise_s']:g} s after the rise)",
            )
        n = round(dur / h)
    s = p["rise_s"] + start + np.arange(n) * h
    t = ts.tt_jd(epoch.whole, epoch.tt_fraction + s / 86400.0)
    alt, az, dist = rel(t).altaz()  # geometric: no refraction
    source = {
        "source": "tle",
        "name": name,
        "line1": l1,
        "line2": l2,
        "station": list(_station(opts, where)),
        "min_elevation_deg": float(opts["min_elevation_deg"]),
        "pass": index,
        "rise_utc": ts.tt_jd(epoch.whole, epoch.tt_fraction + p["rise_s"] / 86400.0).utc_iso(
            places=3
        ),
        "rise_s_after_epoch": p["rise_s"],
        "set_s_after_rise": p["set_s"] - p["rise_s"],
        "culmination_s_after_rise": p["culmination_s"] - p["rise_s"],
        "window_s": [start, n * h],
        **({"window_rule": selected} if selected is not None else {}),
        "max_elevation": p["max_elevation"],
        "range_m": [float(dist.m.min()), float(dist.m.max())],
    }
    return Trajectory(np.arange(n) * h, np.unwrap(az.radians), alt.radians, source=source)


# ----------------------------------------------------------------------------- csv


_ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


def _csv_source(opts: Mapping[str, Any], h: float, where: str) -> Trajectory:
    """A user's CSV: (t, latitude_deg, longitude_deg, altitude_m) or (t, azimuth_*, elevation_*).

    Geodetic rows are fixes, treated as ADS-B fixes are (fit in ENU, ``station`` required).
    Angle rows whose times lie on the frame grid (t0 + k h) are taken as they are; otherwise they
    are interpolated in angle with an interpolating quintic (no geometry to fit in).
    """
    path = Path(str(_need(opts, "path", where)))
    key = f"{where}.path"
    try:
        with open(path, newline="") as fh:
            reader = _csv.reader(fh)
            header = [c.strip() for c in next(reader)]
            rows = [r for r in reader if r and any(c.strip() for c in r)]
    except (OSError, StopIteration, UnicodeDecodeError) as err:
        raise ConfigError(key, f"cannot read {path} ({err.__class__.__name__})") from None
    cols = {c: i for i, c in enumerate(header)}
    try:
        table = np.array([[float(x) for x in r] for r in rows], dtype=float).reshape(
            len(rows), len(header)
        )
    except ValueError:
        raise ConfigError(key, f"{path}: every row needs {len(header)} numbers") from None
    geodetic = ("t", "latitude_deg", "longitude_deg", "altitude_m")
    az_col = next((c for c in ("azimuth_rad", "azimuth_deg") if c in cols), None)
    el_col = next((c for c in ("elevation_rad", "elevation_deg") if c in cols), None)
    if all(c in cols for c in geodetic):
        kind = "geodetic"
        need = geodetic
    elif "t" in cols and az_col and el_col:
        kind = "angles"
        need = ("t", az_col, el_col)
    else:
        raise ConfigError(
            key,
            f"{path}: missing columns; need t, latitude_deg, longitude_deg, altitude_m or "
            f"t, azimuth_rad|azimuth_deg, elevation_rad|elevation_deg (has {', '.join(header)})",
        )
    if table.shape[0] < 6:
        raise ConfigError(key, f"{path}: {table.shape[0]} rows, need at least 6")
    data = {c: table[:, cols[c]] for c in need}
    for c in need:
        bad = np.flatnonzero(~np.isfinite(data[c]))
        if bad.size:
            raise ConfigError(key, f"{path}: non-finite {c} in row {bad[0] + 2}")
    t = data["t"]
    step = np.diff(t)
    if np.any(step <= 0):
        raise ConfigError(
            key, f"{path}: time not strictly increasing at row {int(np.argmax(step <= 0)) + 3}"
        )
    if kind == "geodetic":
        prov = {"source": "csv", "path": str(path), "columns": "geodetic"}
        return _fixes_to_trajectory(
            t, data["latitude_deg"], data["longitude_deg"], data["altitude_m"], opts, h, where, prov
        )
    for k in ("station", "window_s", "window_rule"):
        if opts.get(k) is not None:
            raise ConfigError(f"{where}.{k}", "applies only to geodetic columns")
    az = data[az_col] * _ANGLE_UNITS[az_col.rsplit("_", 1)[1]]
    el = data[el_col] * _ANGLE_UNITS[el_col.rsplit("_", 1)[1]]
    az = np.unwrap(az)
    rel = t - t[0]
    k = np.round(rel / h)
    if np.all(np.abs(rel - k * h) <= 1e-9 * max(1.0, rel[-1])) and np.array_equal(
        k, np.arange(k.size)
    ):
        tt, a_out, e_out, how = k * h, az, el, "as given"
    else:
        from scipy.interpolate import make_interp_spline

        n = round(rel[-1] / h) + 1
        tt = np.arange(n) * h
        tt = tt[tt <= rel[-1]]
        a_out = make_interp_spline(rel, az, k=5)(tt)
        e_out = make_interp_spline(rel, el, k=5)(tt)
        how = "quintic_interp"
    prov = {
        "source": "csv",
        "path": str(path),
        "columns": f"{az_col},{el_col}",
        "interpolation": how,
    }
    return Trajectory(tt, a_out, e_out, source=prov)


# ----------------------------------------------------------------------------- statistics


def _unit_vectors(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    ce = np.cos(el)
    return np.stack([ce * np.sin(az), ce * np.cos(az), np.sin(el)])


def statistics(traj: Trajectory) -> dict[str, float]:
    """Angular rate and acceleration statistics of a trajectory (rad/s, rad/s^2).

    Derivatives are central differences at the frame period (``numpy.gradient``, second order).
    Per axis (``azimuth``, ``elevation``): ``<axis>_rate_max``, ``<axis>_rate_p95``,
    ``<axis>_accel_max``, ``<axis>_accel_p95`` of the absolute values. On the sky (``sky``,
    :func:`sky_motion`): the line of sight's rate and its acceleration across it, what a
    gimbal-free pointing error sees, free of the azimuth keyhole. Also ``duration`` (s) and
    ``max_elevation`` (rad).
    """
    h = traj.h
    out: dict[str, float] = {
        "duration": traj.duration,
        "max_elevation": float(np.max(traj.elevation)),
    }
    for axis, x in (("azimuth", traj.azimuth), ("elevation", traj.elevation)):
        rate = np.gradient(x, h)
        accel = np.gradient(rate, h)
        for what, v in (("rate", rate), ("accel", accel)):
            a = np.abs(v)
            out[f"{axis}_{what}_max"] = float(a.max())
            out[f"{axis}_{what}_p95"] = float(np.percentile(a, 95))
    sky_rate, sky_accel = sky_motion(traj.azimuth, traj.elevation, h)
    for what, a in (("rate", sky_rate), ("accel", sky_accel)):
        out[f"sky_{what}_max"] = float(a.max())
        out[f"sky_{what}_p95"] = float(np.percentile(a, 95))
    return out


def keyhole(traj: Trajectory) -> dict[str, float]:
    """The azimuth gimbal's rate through the keyhole of a pass near the zenith.

    At culmination the line of sight moves purely in azimuth, so the gimbal's azimuth rate is the
    sky rate divided by cos(max elevation), unbounded as the pass nears the zenith.

    Returns
    -------
    dict
        ``max_elevation`` (rad) and its time ``t_culmination`` (s); ``azimuth_rate_max`` (rad/s,
        measured) and its time; ``sky_rate_culmination`` (rad/s) and ``azimuth_rate_predicted``
        = sky rate / cos(max elevation) at culmination (rad/s); ``azimuth_accel_max`` (rad/s^2).
    """
    h = traj.h
    rate = np.gradient(traj.azimuth, h)
    k = int(np.argmax(traj.elevation))
    sky = sky_motion(traj.azimuth, traj.elevation, h)[0]
    j = int(np.argmax(np.abs(rate)))
    emax = float(traj.elevation[k])
    return {
        "max_elevation": emax,
        "t_culmination": float(traj.t[k]),
        "azimuth_rate_max": float(abs(rate[j])),
        "t_azimuth_rate_max": float(traj.t[j]),
        "sky_rate_culmination": float(sky[k]),
        "azimuth_rate_predicted": float(sky[k] / math.cos(emax)),
        "azimuth_accel_max": float(np.max(np.abs(np.gradient(rate, h)))),
    }
