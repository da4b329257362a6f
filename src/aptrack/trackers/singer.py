"""``singer`` and ``cs``: the classical maneuver models that eq. (2) generalises.

Eq. (2), x''' = a x'' + b + n(t), with a = -1/tau and b = 0 is Singer's model (Singer 1970):
the acceleration is a first-order Markov process of time constant tau, driven by white noise w
of PSD ``process_noise`` (rad^2/s^5, the jerk PSD of eq. 2; Singer writes it 2 sigma_m^2/tau).
Its exact discretization is eq. (2)'s (:func:`aptrack.trackers.base.transition`), so
``singer`` is the ``kalman`` filter with (a, b) = (-1/tau, 0) fixed.

The current statistical (CS) model (Zhou Hongren & Kumar 1984) keeps Singer's F but gives the
acceleration a non-zero mean a_bar, the filter's own current acceleration estimate:

    x3' = -(x3 - a_bar)/tau + w,    i.e. eq. (2) with a = -1/tau, b = a_bar/tau,

with the input held over the step (u = g a_bar/tau, g the b-column of eq. 2's discretization,
a_bar = the posterior acceleration estimate x3(k|k), so the prediction of the mean is the
constant-acceleration one), and an adaptive noise: the acceleration's distribution is a
modified Rayleigh about a_bar bounded by +-a_max, of variance

    sigma_a^2 = (4 - pi)/pi (a_max - |a_bar|)^2,

and w has PSD 2 sigma_a^2 / tau (Singer's scaling). As the textbook writes it, sigma_a^2 is not
clipped where |a_bar| exceeds a_max (it grows again: the filter opens up when the acceleration
leaves the assumed range); beyond |a_bar| = 2 a_max it is held at its largest in-range value,
(4 - pi)/pi a_max^2, so that a gross outlier cannot overflow it. Q is eq. (2)'s process noise
at that PSD (``process_noise_model``); the shared ``process_noise`` does not enter.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import Option, linear_extrapolate, transition
from .linear import GATE, BaselineEntry, Model, factory

TAU = Option(
    "tau",
    10.0,
    {"type": "number", "exclusiveMinimum": 0},
    "s",
    "maneuver time constant of the Singer and current-statistical models (a = -1/tau)",
    tunable=True,
)
A_MAX = Option(
    "a_max",
    0.05,
    {"type": "number", "exclusiveMinimum": 0},
    "rad/s^2",
    "largest angular acceleration the current statistical model expects",
    tunable=True,
)

#: The modified-Rayleigh variance factor of the current statistical model.
CS_FACTOR = (4.0 - math.pi) / math.pi


def singer_model(h: float, tau: float, q: float, kind: str = "held") -> Model:
    """Singer's model over one step h: eq. (2) with a = -1/tau, b = 0, jerk PSD q."""
    a = -1.0 / tau
    F, u, _, Q = transition(a, 0.0, h, q, kind)

    def carry(m: np.ndarray, dt: float) -> np.ndarray:
        return linear_extrapolate(m, np.full(m.shape[0], a), np.zeros(m.shape[0]), dt)

    return Model(F, u, Q, carry, name="singer")


def cs_model(h: float, tau: float, a_max: float, kind: str = "held") -> Model:
    """The current statistical model over one step h (see the module docstring)."""
    a = -1.0 / tau
    F, _, g, Q_unit = transition(a, 0.0, h, 1.0, kind)

    def drive(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a_bar = m[:, 2]
        # Capped at a_max^2 (its value at a_bar = 0), reached only beyond |a_bar| = 2 a_max,
        # so that a gross outlier cannot overflow the variance (capped before squaring: the same
        # numbers, and no overflow on the way).
        sigma2 = CS_FACTOR * np.minimum(np.abs(a_max - np.abs(a_bar)), a_max) ** 2
        u = g[None, :] * (a_bar / tau)[:, None]
        return u, (2.0 * sigma2 / tau)[:, None, None] * Q_unit

    def carry(m: np.ndarray, dt: float) -> np.ndarray:
        return linear_extrapolate(m, np.full(m.shape[0], a), m[:, 2] / tau, dt)

    return Model(F, np.zeros(3), Q_unit, carry, drive, name="cs")


def build_singer(h: float, opts: dict[str, Any]) -> Model:
    """The ``singer`` tracker's model from its options."""
    return singer_model(
        h, float(opts["tau"]), float(opts["process_noise"]), opts["process_noise_model"]
    )


def build_cs(h: float, opts: dict[str, Any]) -> Model:
    """The ``cs`` tracker's model from its options."""
    return cs_model(h, float(opts["tau"]), float(opts["a_max"]), opts["process_noise_model"])


ENTRIES = (
    BaselineEntry(
        "singer",
        factory(build_singer),
        ("numpy", "filterpy"),
        (TAU,),
        "Singer-model Kalman filter: eq. (2) with a = -1/tau, b = 0",
    ),
    BaselineEntry(
        "cs",
        factory(build_cs),
        ("numpy", "filterpy"),
        (TAU, A_MAX),
        "current statistical model: Singer's F, mean acceleration and noise adapted",
        shared=("meas_std", "process_noise_model", "prior_std", *GATE),
    ),
)
