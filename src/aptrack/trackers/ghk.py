"""``ghk``: the alpha-beta-gamma (g-h-k) fixed-gain tracker, the paper's other classical rival.

State (angle, rate, acceleration), carried by the constant-acceleration polynomial and corrected
with fixed gains [g, h, k] in filterpy's convention (``filterpy.gh.GHKFilter``; Brookner,
"Tracking and Kalman Filtering Made Easy", ch. 1):

    x_p = x + dx dt + ddx dt^2 / 2,   dx_p = dx + ddx dt,   ddx_p = ddx      (prediction)
    y = z - x_p,   x = x_p + g y,   dx = dx_p + h y / dt,   ddx = ddx_p + 2 k y / dt^2,

the predicted angle being filterpy's ``x_prediction``. A missing measurement leaves the
prediction in place (y = 0). The hand-over sets (z0, 0, 0), the mean of the shared prior; a
fixed-gain filter carries no covariance, so it takes no prior covariance.

The innovation gate and re-initiation are every tracker's (:class:`~.base.InnovationGate`): a
measurement with |y| > ``innovation_gate`` sqrt(s) is not used, and ``reacquire_after`` in a row
restart the filter at the two-point initiation's mean. For s a fixed-gain filter needs a model
of what it tracks: the constant-acceleration model its prediction is, with the shared jerk PSD
``process_noise`` and the sensor's ``meas_std`` (the ``kalman`` filter's model). Under it the
covariance of the error x - x_p follows the Kalman filter's equations with the gain held fixed,
K = [g, h/dt, 2 k/dt^2]^T (the Joseph form is valid for any gain):

    P = F P F^T + Q                                   (prediction)
    s = P[0, 0] + R,   P = (I - K H) P (I - K H)^T + K R K^T   (a measurement used),

from the shared prior at the hand-over and the initiation's covariance at a re-initiation; in
a gap or a gated frame P grows by the prediction alone, so the gate widens as the coast goes
on. The gains do not depend on P: the estimate is filterpy's ``GHKFilter``'s whatever P is.

The gains: ``ghk_gains`` [g, h, k] if given; by default (``null``) the critically damped
(fading-memory) filter of one parameter theta (filterpy's ``critical_damping_parameters(theta,
order=3)``): g = 1 - theta^3, h = 1.5 (1 - theta^2)(1 - theta), k = 0.5 (1 - theta)^3, which
discounts a residual i steps old by theta^i.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .base import Filter, InnovationGate, Option, _nullable, prior, transition
from .linear import BaselineEntry, SharedCovariance

GHK_GAINS = Option(
    "ghk_gains",
    None,
    _nullable({"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 3,
               "maxItems": 3}),
    "",
    "[g, h, k] of the ghk tracker in filterpy's convention; null = critically damped at ghk_theta",
)
GHK_THETA = Option(
    "ghk_theta",
    0.91,
    {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1},
    "",
    "critical-damping parameter theta of the ghk tracker's gains (used when ghk_gains is null)",
    tunable=True,
)


def critical_damping(theta: float) -> tuple[float, float, float]:
    """The critically damped g-h-k gains of theta (Brookner; filterpy's order-3 formula)."""
    return 1.0 - theta**3, 1.5 * (1.0 - theta**2) * (1.0 - theta), 0.5 * (1.0 - theta) ** 3


def gains(opts: dict[str, Any]) -> tuple[float, float, float]:
    """[g, h, k] from the options: ``ghk_gains``, or critical damping at ``ghk_theta``."""
    if opts.get("ghk_gains") is not None:
        g, h, k = (float(v) for v in opts["ghk_gains"])
        return g, h, k
    return critical_damping(float(opts["ghk_theta"]))


class GHKFilter(SharedCovariance, Filter):
    """The g-h-k tracker over S runs (see the module docstring)."""

    def __init__(self, h: float, runs: int, opts: dict[str, Any]):
        super().__init__(h, runs)
        self.opts = opts
        self.g, self.hg, self.k = gains(opts)
        self.m = np.full((runs, 3), np.nan)
        self.gate = InnovationGate(runs, opts["innovation_gate"], opts["reacquire_after"])
        self.K = np.array([self.g, self.hg / h, 2.0 * self.k / h**2])
        self.F, _, _, self.Q = transition(
            0.0, 0.0, h, float(opts["process_noise"]), opts["process_noise_model"]
        )
        self.R = float(opts["meas_std"]) ** 2
        # (I - K H) and K R K^T of the fixed-gain covariance update.
        self.IKH = np.eye(3) - np.outer(self.K, [1.0, 0.0, 0.0])
        self.KRK = self.R * np.outer(self.K, self.K)
        # The covariance of each run's prediction error under the CA model (module docstring),
        # the same for every run with the same frames used: held once while it is.
        self._P = np.full((runs, 3, 3), np.nan)
        # Without a gate nothing reads P: the filter keeps a fixed-gain filter's cost.
        self._covariance = opts["innovation_gate"] is not None

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        m0 = np.zeros((self.runs, 3))
        m0[:, 0] = z
        self.m = np.where(new[:, None], m0, self.m)
        _, P0 = prior(z, self.opts["prior_std"])
        self._hand_over_cov(new, P0, shareable=True)
        self.prediction = np.where(new, z, self.prediction)

    def _predict(self) -> None:
        dt = self.h
        x, dx, ddx = self.m[:, 0], self.m[:, 1], self.m[:, 2]
        # NaN rows (runs not handed over) stay NaN.
        self.m = np.stack([x + dx * dt + 0.5 * ddx * dt**2, dx + ddx * dt, ddx], axis=-1)
        if self._covariance:
            self._set_cov(self.live, _sandwich(self.F, self._P) + self.Q)
        self.prediction = self.m[:, 0].copy()

    def _update(self, z: NDArray[np.float64]) -> None:
        seen, reinit = self.gate.check(z, self.m[:, 0], self._P[:, 0, 0] + self.R, self.live)
        if seen.any():
            y = np.where(seen, z - self.m[:, 0], 0.0)
            self.m = self.m + y[:, None] * self.K
            if self._covariance:
                self._set_cov(seen, _sandwich(self.IKH, self._P) + self.KRK)
        if reinit.any():
            m0, P0 = self.gate.initiation(
                z, float(self.opts["meas_std"]), self.h, self.opts["prior_std"][2]
            )
            self.m = np.where(reinit[:, None], m0, self.m)
            self._set_cov(reinit, P0)
        self.gate.seen(z)

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: re-initialisations by the innovation gate."""
        return {"reinits": self.gate.reinits.copy()}

    def _mean(self) -> NDArray[np.float64]:
        return self.m.copy()

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        if not (np.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        x, dx, ddx = self.m[:, 0], self.m[:, 1], self.m[:, 2]
        return np.stack([x + dx * dt + 0.5 * ddx * dt**2, dx + ddx * dt, ddx], axis=-1)


def _sandwich(A: np.ndarray, P: np.ndarray) -> np.ndarray:
    """A P A^T for every run's P (S, 3, 3).

    Elementwise sums, so that a run's numbers do not depend on its batch (as
    :func:`~.linear.predict_moments`).
    """
    AP = (A[:, :, None] * P[:, None, :, :]).sum(axis=-2)  # P: (S, 3, 3), or (1, 3, 3) shared
    return (AP[:, :, None, :] * A[None, :, :]).sum(axis=-1)


def _ghk(h: float, seeds: list, opts: dict[str, Any], engine: str) -> GHKFilter:
    return GHKFilter(h, len(seeds), opts)


ENTRIES = (
    BaselineEntry(
        "ghk",
        _ghk,
        ("numpy",),
        (GHK_GAINS, GHK_THETA),
        "alpha-beta-gamma (g-h-k) fixed-gain tracker",
    ),
)
