"""Paths where the model of eq. (2) matters: segments of known (a, b), and a faster wall path.

On the paper's wall path an identification that works returns a close to 0 on every segment,
the constant-acceleration model the Kalman baseline already uses, so that path cannot show what
identifying (a, b) is for. These paths can, each built exactly from eq. (2) (zero-order-hold
discretization, :func:`aptrack.model.discretize`, state continuous across segments):

- ``singer``: at each segment's start the acceleration steps to +-A (a maneuver's onset, the
  sign alternating, the elevation's half the azimuth's), then decays as x3' = -x3 / tau: eq. (2)
  with a = -1/tau, b = 0 (Singer's model without its noise);
- ``jerk``: a = 0 and b = +-j per segment in the sign pattern +, -, -, + (so the acceleration
  is a triangle wave and the rate stays bounded): the constant-jerk model;
- ``wall``: the paper's path (:mod:`aptrack.scenario`) in a window, its angles scaled by
  ``rate_scale`` about their first sample: 1 is the paper's path, 5 reads the paper's 6 deg/s
  as the turntable's slew rate, about five times our angular rates, with five times the
  accelerations (the scaled elevation centred on :data:`ELEVATION0`, so that it stays a
  line of sight). Its (a, b) are not those of a model: the reference is the clean-data fit.

Each path is ``t`` (T,), ``truth`` (2, T) azimuth and elevation (rad), ``starts`` the segment
start times, and for the model paths ``params`` (2, T, 2): the true (a, b) of each axis.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import model, scenario, trajectory
from .configbase import frame_period

#: Elevation about which the model paths move, rad: a line of sight 0.3 rad above the horizon,
#: so cos(E) in the radial error is that of a typical tracking geometry, not 1.
ELEVATION0 = 0.3
#: The jerk's sign pattern over successive segments (module docstring).
JERK_SIGNS = (1.0, -1.0, -1.0, 1.0)


def _piecewise(
    a: np.ndarray, b: np.ndarray, h: float, x0: np.ndarray, jumps: np.ndarray | None = None
) -> np.ndarray:
    """Eq. (2) with per-sample (a, b) (S, T); ``jumps`` (S, T) sets x3 at the flagged samples."""
    S, T = a.shape
    x = np.empty((S, T, 3))
    state = np.array(x0, dtype=float)
    for k in range(T):
        if jumps is not None:
            state[:, 2] = np.where(np.isnan(jumps[:, k]), state[:, 2], jumps[:, k])
        x[:, k] = state
        F, u = model.discretize(a[:, k], b[:, k], h)
        state = np.einsum("sij,sj->si", F, state) + u
    return x


def singer_path(duration_s: float, segment_s: float, tau_s: float, accel: float, h: float):
    """Singer-like segments: acceleration +-``accel`` (rad/s^2) at each start, decay 1/tau."""
    T = round(duration_s / h)
    t = np.arange(T) * h
    seg = np.floor(t / segment_s + 1e-9).astype(int)
    first = np.r_[True, seg[1:] != seg[:-1]]
    sign = np.where(seg % 2 == 0, 1.0, -1.0)
    jumps = np.where(first, sign * accel, np.nan)
    jumps = np.stack([jumps, 0.5 * jumps])
    a = np.full((2, T), -1.0 / tau_s)
    b = np.zeros((2, T))
    x = _piecewise(a, b, h, np.array([[0.0, 0.0, 0.0], [ELEVATION0, 0.0, 0.0]]), jumps)
    return t, x[..., 0], t[first], np.stack([a, b], axis=-1)


def jerk_path(duration_s: float, segment_s: float, jerk: float, h: float):
    """Constant-jerk segments: b = +-``jerk`` (rad/s^3) in :data:`JERK_SIGNS`' pattern, a = 0."""
    T = round(duration_s / h)
    t = np.arange(T) * h
    seg = np.floor(t / segment_s + 1e-9).astype(int)
    first = np.r_[True, seg[1:] != seg[:-1]]
    sign = np.asarray(JERK_SIGNS)[seg % len(JERK_SIGNS)]
    b = np.stack([sign * jerk, -0.5 * sign * jerk])
    a = np.zeros((2, T))
    x = _piecewise(a, b, h, np.array([[0.0, 0.0, 0.0], [ELEVATION0, 0.0, 0.0]]))
    return t, x[..., 0], t[first], np.stack([a, b], axis=-1)


def wall_path(cfg: Mapping[str, Any], window_s: tuple[float, float], rate_scale: float):
    """The paper's path in ``window_s`` = (start, duration), angles scaled about the first."""
    wall = trajectory.from_scenario(scenario.build(cfg["scenario"], frame_period(cfg)))
    return window(wall, window_s, rate_scale)


def window(traj: trajectory.Trajectory, window_s: tuple[float, float], rate_scale: float):
    """A trajectory in ``window_s`` = (start, duration), its angles scaled about the first.

    Returns ``t`` (from the window's start), ``truth`` (2, T), the segment starts inside the
    window (0 first; only 0 for a trajectory without marks) and None (no true (a, b)).
    """
    start, length = window_s
    sel = (traj.t >= start - 1e-9) & (traj.t < start + length - 1e-9)
    if sel.sum() < 10:
        raise ValueError(f"window {list(window_s)} holds fewer than 10 samples of the path")
    truth = np.stack([traj.azimuth[sel], traj.elevation[sel]])
    truth = truth[:, :1] + rate_scale * (truth - truth[:, :1])
    if rate_scale != 1:
        # Scaled, the elevation would leave [-pi/2, pi/2]: centred on ELEVATION0 instead.
        truth[1] += ELEVATION0 - truth[1].mean()
    t = traj.t[sel] - traj.t[sel][0]
    marks = np.empty(0) if traj.segment_starts is None else np.asarray(traj.segment_starts)
    starts = marks[(marks > start) & (marks < start + length)]
    return t, truth, np.r_[0.0, starts - start], None


def build(cfg: Mapping[str, Any], spec: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """One path of the ``identification.paths`` section: ``t``, ``truth``, ``starts``, ``params``.

    ``params`` (the true (a, b) per axis and sample) is absent for a wall path.
    """
    h = frame_period(cfg)
    kind = spec["kind"]
    if kind == "singer":
        out = singer_path(
            spec["duration_s"], spec["segment_s"], spec["tau_s"], spec["accel_mrad_s2"] * 1e-3, h
        )
    elif kind == "jerk":
        out = jerk_path(spec["duration_s"], spec["segment_s"], spec["jerk_mrad_s3"] * 1e-3, h)
    elif kind == "wall":
        out = wall_path(cfg, tuple(spec["window_s"]), float(spec["rate_scale"]))
    else:
        raise ValueError(f"unknown path kind {kind!r}")
    t, truth, starts, params = out
    data = {"t": t, "truth": truth, "starts": np.asarray(starts, dtype=float)}
    if params is not None:
        data["params"] = params
    return data
