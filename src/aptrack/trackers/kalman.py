"""The Kalman family on eq. (2): ``kalman`` (fixed (a, b)) and ``rls_kf`` (identified (a, b)).

``kalman`` is the paper's baseline: a Kalman filter on eq. (2) with fixed (a, b), by default
(0, 0), i.e. the constant-acceleration model with white jerk noise of PSD q. ``rls_kf`` is the
paper's identification (:mod:`.identification`) driving the same filter: given (a, b) the model
is linear-Gaussian and the Kalman filter is its exact filter, so ``rls_kf`` against ``rls_pf``
isolates what the particle filter brings, and ``rls_kf`` against ``kalman`` what the
identification brings.

Engines: ``numpy`` runs every run at once, the equations of filterpy's ``KalmanFilter``
(predict x = F x + B u, P = F P F' + Q; update in the Joseph form) written out because filterpy's
filter is one run at a time and the Monte Carlo runs hundreds; ``filterpy`` runs filterpy's own
``KalmanFilter`` per run, the reference the batched filter is tested against.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import identification
from .base import (
    Entry,
    Filter,
    InnovationGate,
    Option,
    _pair,
    gate,
    linear_extrapolate,
    prior,
    transition,
)

KALMAN_OPTIONS = (
    Option(
        "kalman_params",
        (0.0, 0.0),
        _pair(),
        "1/s, rad/s^3",
        "(a, b) of the Kalman baseline: (0, 0) is the constant-acceleration model",
    ),
)


class KalmanFilter(Filter):
    """A Kalman filter on eq. (2) over S runs, (a, b) fixed or identified."""

    def __init__(self, h: float, runs: int, opts: dict[str, Any], identify: bool, engine: str):
        super().__init__(h, runs)
        self.opts = opts
        self.q = opts["process_noise"]
        self.R = float(opts["meas_std"]) ** 2
        fixed = None if identify else opts["kalman_params"]
        self.ident = identification.identifier(runs, self.h, opts, fixed)
        self.identify = identify
        self.engine = engine
        self.m = np.full((runs, 3), np.nan)
        self.P = np.full((runs, 3, 3), np.nan)
        a, b = self.ident.params()
        self._used = np.stack([a, b], axis=-1)
        self._fixed_model = None
        if not self.ident.active:
            self._fixed_model = transition(a, b, self.h, self.q, opts["process_noise_model"])
        self._a_cached = None
        self.gate = InnovationGate(runs, opts["innovation_gate"], opts["reacquire_after"])
        self._filters: list | None = None
        if engine == "filterpy":
            from filterpy.kalman import KalmanFilter as FilterpyKF

            self._filters = []
            for _ in range(runs):
                kf = FilterpyKF(dim_x=3, dim_z=1)
                kf.H = np.array([[1.0, 0.0, 0.0]])
                kf.R = np.array([[self.R]])
                self._filters.append(kf)

    @property
    def params(self) -> NDArray[np.float64] | None:
        """(runs, 2) the (a, b) the latest prediction used (``rls_kf`` only)."""
        return self._used.copy() if self.identify else None

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        m0, P0 = prior(z, self.opts["prior_std"])
        self.m = np.where(new[:, None], m0, self.m)
        self.P = np.where(new[:, None, None], P0, self.P)
        self.prediction = np.where(new, self.m[:, 0], self.prediction)
        if self._filters is not None:
            for s in np.flatnonzero(new):
                self._filters[s].x = m0[s].reshape(3, 1)
                self._filters[s].P = P0[s].copy()

    def _model(self, a: NDArray, b: NDArray):
        if self._fixed_model is not None:
            F, u, _, Q = self._fixed_model
            return F, u, Q
        # The identified a sits on its bound for long stretches: F, g and Q depend on a only,
        # so they are rebuilt only when it moves (u = g b is model.discretize's).
        if self._a_cached is None or not np.array_equal(a, self._a_cached):
            F, _, g, Q = transition(a, b, self.h, self.q, self.opts["process_noise_model"])
            self._model_cache = (F, g, Q)
            self._a_cached = a.copy()
        F, g, Q = self._model_cache
        return F, g * b[..., None], Q

    def _predict(self) -> None:
        a, b = self.ident.params()
        self._used = np.stack([a, b], axis=-1)
        if self._filters is not None:
            F, _, g, Q = transition(a, b, self.h, self.q, self.opts["process_noise_model"])
            for s in np.flatnonzero(self.live):
                kf = self._filters[s]
                kf.predict(u=np.array([[b[s]]]), B=g[s].reshape(3, 1), F=F[s], Q=Q[s])
                self.m[s] = kf.x[:, 0]
                self.P[s] = kf.P
        else:
            F, u, Q = self._model(a, b)
            m = np.einsum("sij,sj->si", F, self.m) + u
            # Stacked matmul: half the time of the equivalent three-operand einsum here.
            P = F @ self.P @ np.swapaxes(F, -1, -2) + Q
            self.m = np.where(self.live[:, None], m, self.m)
            self.P = np.where(self.live[:, None, None], P, self.P)
        self.prediction = np.where(self.live, self.m[:, 0], np.nan)

    def _update(self, z: NDArray[np.float64]) -> None:
        innov_var = self.P[:, 0, 0] + self.R
        seen, reinit = self.gate.check(z, self.m[:, 0], innov_var, self.live)
        fed = gate(z, self.m[:, 0], innov_var, self.opts.get("identify_gate"))
        if self._filters is not None:
            for s in np.flatnonzero(self.live):
                kf = self._filters[s]
                kf.update(np.array([[z[s]]]) if seen[s] else None)
                self.m[s] = kf.x[:, 0]
                self.P[s] = kf.P
        elif seen.any():
            m, P, R = self.m, self.P, self.R
            K = P[:, :, 0] / innov_var[:, None]
            innov = np.where(seen, z, 0.0) - m[:, 0]
            m_new = m + K * innov[:, None]
            eye = np.eye(3)
            IKH = eye - K[:, :, None] * eye[0][None, None, :]
            P_new = IKH @ P @ np.swapaxes(IKH, -1, -2) + R * K[:, :, None] * K[:, None, :]
            self.m = np.where(seen[:, None], m_new, m)
            self.P = np.where(seen[:, None, None], P_new, P)
        if reinit.any():
            m0, P0 = self.gate.initiation(
                z, float(self.opts["meas_std"]), self.h, self.opts["prior_std"][2]
            )
            self.m = np.where(reinit[:, None], m0, self.m)
            self.P = np.where(reinit[:, None, None], P0, self.P)
            for s in np.flatnonzero(reinit) if self._filters is not None else ():
                self._filters[s].x = m0[s].reshape(3, 1)
                self._filters[s].P = P0[s].copy()
        self.gate.seen(z)
        if self.opts.get("identify_from", "measurements") == "filtered":
            fed = self.m[:, 0]
        self.ident.feed(np.where(self.live, fed, np.nan), self.prediction)

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: re-initialisations by the innovation gate."""
        return {"reinits": self.gate.reinits.copy()}

    def _mean(self) -> NDArray[np.float64]:
        return self.m.copy()

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        a, b = self.ident.params()
        return linear_extrapolate(self.m, a, b, dt)


def _kalman(h: float, seeds: list, opts: dict[str, Any], engine: str) -> KalmanFilter:
    return KalmanFilter(h, len(seeds), opts, identify=False, engine=engine)


def _rls_kf(h: float, seeds: list, opts: dict[str, Any], engine: str) -> KalmanFilter:
    return KalmanFilter(h, len(seeds), opts, identify=True, engine=engine)


ENTRIES = (
    Entry(
        "kalman",
        _kalman,
        ("numpy", "filterpy"),
        KALMAN_OPTIONS,
        "the paper's baseline: a constant-acceleration Kalman filter",
    ),
    Entry(
        "rls_kf",
        _rls_kf,
        ("numpy", "filterpy"),
        identification.OPTIONS,
        "the paper's identification driving a Kalman filter",
        identifies=True,
    ),
)
