"""The paper's experiment (Sec. 3, eq. (14)-(15), Fig. 3): a laser spot moving on a wall.

A laser on a two-axis turntable draws the target's path on a wall; the tracking system, beside
the turntable, sees the spot and must keep it in its field of view. The paper programs five
segments, "clockwise circular motion (6 deg/s) - uniform linear (0.2 m/s) - anticlockwise circular
motion (3 deg/s) - clockwise circular motion (6 deg/s) - uniformly accelerated rectilinear
(0.2 m/s^2), the total duration of 120 s", and gives neither the durations nor the radii.

Our reading (recorded in config/config.yaml): the spot moves at the line segment's speed
throughout, its heading turning at the given rate on the circles (radius = speed / rate), then it
accelerates along its heading. Position, speed and heading are continuous at every join, so the
velocity is continuous and only the acceleration jumps, which is the maneuver a tracker must follow.

Wall coordinates are (y, z) in metres: y horizontal along the wall, measured from the foot of the
perpendicular from the turntable (the paper's Z2), z the height above the turntable (the paper's
H); seen from the turntable facing the wall y points right and z up, so "clockwise" (as seen from
the turntable) is a negative turn rate in the (y, z) plane.

Eq. (14) gives the turntable's own angles, eq. (15) the angles the tracking system, offset by Z1
along the wall, sees. Both use the arctangent of L over the horizontal offset; we evaluate it as
``arctan2(L, offset)``, equal to the paper's arctan(L / offset) where the offset is positive and
continuous where the spot crosses the perpendicular (the printed form jumps by pi there).

This module is the ``wall`` source of trajectories and the only stage that knows the wall: the
stages after it (measurement, tracking, evaluation) take the angles of eq. (15) as an
:class:`aptrack.trajectory.Trajectory`, converted by :func:`aptrack.trajectory.from_scenario`;
the wall geometry (y, z and the turntable's eq. (14) angles) is drawn by Fig. 3 alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

SEGMENT_LABELS = {
    "circle": "circle {rate:+g} deg/s",
    "line": "line {speed:g} m/s",
    "accel": "accelerated line {accel:g} m/s²",
}


@dataclass(frozen=True)
class Segment:
    """One segment of the maneuver.

    Parameters
    ----------
    kind
        ``"circle"`` (constant speed, constant turn rate), ``"line"`` (constant speed and heading)
        or ``"accel"`` (constant heading, constant tangential acceleration).
    duration
        Duration in s.
    turn_rate
        Heading rate in rad/s (``"circle"`` only); negative is clockwise.
    accel
        Tangential acceleration in m/s^2 (``"accel"`` only).
    """

    kind: str
    duration: float
    turn_rate: float = 0.0
    accel: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """The sampled maneuver and the angles it produces.

    Attributes
    ----------
    t : (T,) sample times, s.
    y, z : (T,) wall coordinates of the spot, m.
    azimuth, elevation : (T,) angles seen by the tracking system, eq. (15), rad.
    turntable_azimuth, turntable_elevation : (T,) the turntable's angles, eq. (14), rad.
    segment : (T,) index of the segment each sample belongs to (0-based).
    segment_starts : (S,) start time of each segment, s.
    labels : tuple of S labels for figures.
    """

    t: np.ndarray
    y: np.ndarray
    z: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    turntable_azimuth: np.ndarray
    turntable_elevation: np.ndarray
    segment: np.ndarray
    segment_starts: np.ndarray
    labels: tuple[str, ...]

    COLUMNS = (
        "t",
        "y",
        "z",
        "azimuth",
        "elevation",
        "turntable_azimuth",
        "turntable_elevation",
        "segment",
    )


def turntable_angles(L: float, Z2: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (14): azimuth A' and elevation E' of the spot seen from the turntable.

    A' = arctan(L / Z2), E' = arctan(H / sqrt(L^2 + Z2^2)), with arctan(L / Z2) evaluated as
    ``arctan2(L, Z2)`` (see the module docstring). Angles in rad, lengths in m.
    """
    Z2 = np.asarray(Z2, dtype=float)
    H = np.asarray(H, dtype=float)
    return np.arctan2(L, Z2), np.arctan2(H, np.hypot(L, Z2))


def tracker_angles(
    L: float, Z1: float, Z2: np.ndarray, H: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (15): azimuth A and elevation E of the spot seen by the tracking system.

    A = arctan(L / (Z1 + Z2)), E = arctan(H / sqrt(L^2 + (Z1 + Z2)^2)): the tracking system stands
    at the turntable's distance L from the wall, offset by Z1 along it.
    """
    return turntable_angles(L, Z1 + np.asarray(Z2, dtype=float), H)


def segments_from_config(cfg: Mapping[str, Any]) -> list[Segment]:
    """Build the segments from the ``scenario`` section of the config (units as named there)."""
    out = []
    for seg in cfg["segments"]:
        out.append(
            Segment(
                kind=seg["kind"],
                duration=float(seg["duration_s"]),
                turn_rate=np.deg2rad(float(seg.get("turn_rate_deg_s", 0.0))),
                accel=float(seg.get("accel_m_s2", 0.0)),
            )
        )
    return out


def _advance(
    p0: np.ndarray, heading: float, speed: float, seg: Segment, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form position, heading and speed a time ``tau`` into ``seg``.

    Closed forms, not a numerical integration, so that the samples are exact and the joins are
    continuous to rounding whatever the sampling period.
    """
    tau = np.asarray(tau, dtype=float)
    if seg.kind == "circle":
        w = seg.turn_rate
        th = heading + w * tau
        # The chord of a circle of radius speed / w, written with sin/cos differences.
        dy = (speed / w) * (np.sin(th) - np.sin(heading))
        dz = -(speed / w) * (np.cos(th) - np.cos(heading))
        v = np.full_like(tau, speed)
    else:
        acc = seg.accel if seg.kind == "accel" else 0.0
        s = speed * tau + 0.5 * acc * tau**2
        th = np.full_like(tau, heading)
        dy, dz = s * np.cos(heading), s * np.sin(heading)
        v = speed + acc * tau
    pos = np.stack([p0[0] + dy, p0[1] + dz], axis=-1)
    return pos, th, v


def wall_path(
    segments: Sequence[Segment],
    t: np.ndarray,
    start: Sequence[float],
    heading: float,
    speed: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The spot's path on the wall at times ``t`` (s from the start of the maneuver).

    Returns
    -------
    pos : (T, 2) wall coordinates (y, z), m.
    heading : (T,) direction of motion, rad from the +y axis.
    speed : (T,) m/s.
    segment : (T,) segment index of each sample; a sample on a join belongs to the later segment.
    starts : (S,) segment start times, s.
    """
    t = np.asarray(t, dtype=float)
    durations = np.array([s.duration for s in segments])
    starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    segment = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
    pos = np.empty((t.size, 2))
    head = np.empty(t.size)
    vel = np.empty(t.size)
    p0, th0, v0 = np.asarray(start, dtype=float), float(heading), float(speed)
    for i, seg in enumerate(segments):
        sel = segment == i
        pos[sel], head[sel], vel[sel] = _advance(p0, th0, v0, seg, t[sel] - starts[i])
        p_end, th_end, v_end = _advance(p0, th0, v0, seg, np.array([seg.duration]))
        p0, th0, v0 = p_end[0], float(th_end[0]), float(v_end[0])
    return pos, head, vel, segment, starts


def segment_starts(cfg: Mapping[str, Any]) -> np.ndarray:
    """Start time of each segment of the ``scenario`` config section, s."""
    durations = [float(s["duration_s"]) for s in cfg["segments"]]
    return np.concatenate([[0.0], np.cumsum(durations)[:-1]])


def segment_labels(cfg: Mapping[str, Any]) -> tuple[str, ...]:
    """Short labels of the segments for figures and tables."""
    speed = cfg["speed_m_s"]
    return tuple(
        SEGMENT_LABELS[s["kind"]].format(
            rate=s.get("turn_rate_deg_s", 0.0), speed=speed, accel=s.get("accel_m_s2", 0.0)
        )
        for s in cfg["segments"]
    )


def build(cfg: Mapping[str, Any], h: float) -> Scenario:
    """Sample the maneuver of the ``scenario`` config section at the frame period.

    Parameters
    ----------
    cfg
        The validated ``scenario`` section: ``duration_s``, ``speed_m_s``, ``start_m`` (y, z),
        ``heading_deg``, ``geometry`` (``L_m``, ``Z1_m``), ``segments``.
    h
        The frame period, s (the config's ``frames.period_s``: the camera's, not the wall's).

    Returns
    -------
    Scenario
        Samples at t = 0, h, ..., duration - h (T = duration / h samples).
    """
    h = float(h)
    n = round(float(cfg["duration_s"]) / h)
    t = np.arange(n) * h
    segments = segments_from_config(cfg)
    pos, _, _, segment, starts = wall_path(
        segments, t, cfg["start_m"], np.deg2rad(cfg["heading_deg"]), cfg["speed_m_s"]
    )
    geo = cfg["geometry"]
    y, z = pos[:, 0], pos[:, 1]
    az, el = tracker_angles(geo["L_m"], geo["Z1_m"], y, z)
    taz, tel = turntable_angles(geo["L_m"], y, z)
    return Scenario(t, y, z, az, el, taz, tel, segment, starts, segment_labels(cfg))


def save(scn: Scenario, path: str | Path) -> None:
    """Write the scenario as CSV, every float with 17 significant digits (round-trip exact)."""
    cols = [getattr(scn, c) for c in Scenario.COLUMNS]
    table = np.column_stack([c.astype(float) for c in cols])
    fmt = ["%.17g"] * (len(cols) - 1) + ["%d"]
    np.savetxt(path, table, fmt=fmt, delimiter=",", header=",".join(Scenario.COLUMNS), comments="")


def load(path: str | Path, cfg: Mapping[str, Any] | None = None) -> Scenario:
    """Read a scenario written by :func:`save`; ``cfg`` (the scenario section) adds labels."""
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    cols = dict(zip(Scenario.COLUMNS, table.T, strict=True))
    segment = cols["segment"].astype(int)
    t = cols["t"]
    if cfg is not None:
        starts = segment_starts(cfg)
        labels = segment_labels(cfg)
    else:
        first = np.flatnonzero(np.diff(segment, prepend=-1))
        starts = t[first]
        labels = tuple(f"segment {i + 1}" for i in range(len(first)))
    return Scenario(
        t,
        cols["y"],
        cols["z"],
        cols["azimuth"],
        cols["elevation"],
        cols["turntable_azimuth"],
        cols["turntable_elevation"],
        segment,
        starts,
        labels,
    )
