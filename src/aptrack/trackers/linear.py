"""A batched linear-Gaussian Kalman filter over runs: the engine of the classical baselines.

The baselines a pointing engineer would set against the paper's method (constant velocity,
Singer, the current statistical model, and the modes of an IMM) are all Kalman filters on a
linear state-space model with the angle measured,

    x(k+1) = F x(k) + u(x(k)) + w(k),   w(k) ~ N(0, Q(x(k))),   z(k) = x1(k) + v(k),

v(k) ~ N(0, meas_std^2); a model is the triple (F, u, Q) (:class:`Model`), u and Q usually
constant, for the current statistical model functions of the filter's own acceleration estimate.
:class:`LinearFilter` runs any such model over S runs at once with the per-step interface of
:class:`~aptrack.trackers.base.Filter`: predict m = F m + u, P = F P F^T + Q; update with the
scalar innovation y = z - m1, s = P11 + R, K = P[:, 0] / s, m += K y, P -= s K K^T (for a scalar
measurement and the optimal gain this is the Joseph form (I - K H) P (I - K H)^T + K R K^T
expanded, with one outer product per run instead of two stacked matrix products).

Engines: ``numpy`` (all runs at once, the default) and ``filterpy`` (filterpy's
``KalmanFilter``, one run at a time, with ``predict(u, B, F, Q)`` and ``update(z)``: the
reference the batched filter is tested against).

The innovation gate and re-initiation are every tracker's (:class:`~.base.InnovationGate`, as
the ``kalman`` filter applies them): a measurement with |y| > ``innovation_gate`` sqrt(s) is not
used (the run coasts, as for a missing one), and ``reacquire_after`` such measurements in a row
re-initialise the run by two-point initiation, restricted to the model's n states.

:class:`BaselineEntry` is a registry entry that takes only some of the shared options: a
model without the jerk noise of eq. (2) does not take ``process_noise`` (whose unit is the jerk
PSD, rad^2/s^5), so the config's flat value never reaches a filter it would mean something else
to, and a call that sets it is refused.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .base import SHARED, Entry, Filter, InnovationGate, Option, prior

#: u(m), Q(m) of a state-dependent model: (S, n) means to (S, n) inputs and (S, n, n) covariances.
Drive = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


#: The shared options of the innovation gate and its re-initiation, which every tracker takes.
GATE = ("innovation_gate", "reacquire_after")


@dataclass(frozen=True)
class BaselineEntry(Entry):
    """An :class:`Entry` taking only the shared options named in ``shared``.

    A hook for base.Entry: ``shared`` lists the shared options (:data:`~.base.SHARED`) the
    tracker takes; the others are neither selected from the config's flat section nor accepted.
    """

    shared: tuple[str, ...] = (
        "meas_std", "process_noise", "process_noise_model", "prior_std", *GATE
    )

    def all_options(self) -> dict[str, Option]:
        """The shared options it takes and its own, by name."""
        own = [o for o in SHARED if o.name in self.shared]
        return {o.name: o for o in (*own, *self.options)}


@dataclass
class Model:
    """x(k+1) = F x(k) + u + w, w ~ N(0, Q): one linear-Gaussian motion model of n states.

    Attributes
    ----------
    F : (n, n) transition over one step h.
    u : (n,) constant input (zeros for none).
    Q : (n, n) process-noise covariance over one step.
    drive : optional ``m -> (u, Q)`` for a model whose input and noise depend on the state
        (the current statistical model); then ``u`` and ``Q`` above are unused.
    carry : ``(m, dt) -> m`` the deterministic part over dt (``extrapolate``).
    name : what the model is, for messages.
    """

    F: NDArray[np.float64]
    u: NDArray[np.float64]
    Q: NDArray[np.float64]
    carry: Callable[[NDArray[np.float64], float], NDArray[np.float64]]
    drive: Drive | None = None
    name: str = ""

    @property
    def n(self) -> int:
        """Number of states."""
        return self.F.shape[0]

    def step(self, m: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """(u, Q) for the means ``m`` (S, n): constant, or the model's drive."""
        if self.drive is None:
            return self.u, self.Q
        return self.drive(m)

    def embed(self, n: int) -> Model:
        """The same model on n >= self.n states, the extra states held at 0 with no noise.

        An IMM mixes modes in one state space (filterpy's ``IMMEstimator`` demands it too): a
        constant-velocity mode embedded in (angle, rate, acceleration) sets the acceleration to
        0 at every prediction, the usual augmentation (Bar-Shalom, Li & Kirubarajan, Sec. 11.6).
        """
        k = self.n
        if n == k:
            return self
        F = np.zeros((n, n))
        F[:k, :k] = self.F
        u = np.zeros(n)
        u[:k] = self.u
        Q = np.zeros((n, n))
        Q[:k, :k] = self.Q
        drive = None
        if self.drive is not None:
            inner = self.drive

            def drive(m: NDArray) -> tuple[NDArray, NDArray]:
                ui, Qi = inner(m[:, :k])
                uo = np.zeros((m.shape[0], n))
                uo[:, :k] = ui
                Qo = np.zeros((m.shape[0], n, n))
                Qo[:, :k, :k] = Qi
                return uo, Qo

        def carry(m: NDArray, dt: float) -> NDArray:
            out = np.zeros_like(m)
            out[:, :k] = self.carry(m[:, :k], dt)
            return out

        return Model(F, u, Q, carry, drive, self.name)


def predict_moments(
    model: Model, m: NDArray[np.float64], P: NDArray[np.float64]
) -> tuple[NDArray, NDArray]:
    """The Kalman prediction of every run: m' = F m + u, P' = F P F^T + Q (S runs, or S x M)."""
    u, Q = model.step(m.reshape(-1, model.n))
    F = model.F
    # Elementwise products summed over the short state axis rather than matmul: BLAS may round
    # a stacked product differently with the batch size, and a run's numbers must not depend on
    # the batch it is filtered in.
    m_new = (F * m[..., None, :]).sum(axis=-1) + (u.reshape(m.shape) if u.ndim > 1 else u)
    FP = (F[:, :, None] * P[..., None, :, :]).sum(axis=-2)
    P_new = (FP[..., :, None, :] * F[None, :, :]).sum(axis=-1)
    P_new = P_new + (Q.reshape(P.shape) if Q.ndim > 2 else Q)
    return m_new, P_new


def update_moments(
    m: NDArray[np.float64], P: NDArray[np.float64], z: NDArray[np.float64], R: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The Kalman update with the angle z measured (H = e1), for every run.

    Returns the updated (m, P), the innovation y = z - m1 and its variance s = P11 + R; the
    caller keeps the old moments where z is missing.
    """
    s = P[..., 0, 0] + R
    y = z - m[..., 0]
    p0 = P[..., :, 0]
    K = p0 / s[..., None]
    m_new = m + K * y[..., None]
    # Joseph form for the optimal gain and a scalar measurement: P - s K K^T = P - p0 p0^T / s,
    # exactly symmetric (a product of the same vector's entries).
    P_new = P - (p0[..., :, None] * K[..., None, :])
    return m_new, P_new, y, s


class SharedCovariance:
    """Covariances of S runs (``P``, (S, n, n)), held once while every run has the same one.

    A constant model's covariance does not depend on the measurements, only on when a run was
    handed over and which frames it used: runs handed over together that use every frame share
    it, the usual case of a Monte Carlo batch, so it is computed once ((1, n, n), broadcast)
    until a run departs (a late hand-over, a missing or gated frame, a re-initiation), and then
    per run. The arithmetic is the same elementwise either way, so a run's numbers do not
    depend on its batch. The class using it sets ``_P`` and calls :meth:`_hand_over_cov`.
    """

    runs: int
    live: NDArray[np.bool_]
    _P: NDArray[np.float64]
    _shared: bool = False

    @property
    def P(self) -> NDArray[np.float64]:
        """(runs, n, n) every run's covariance (read-only while shared)."""
        if self._shared:
            return np.broadcast_to(self._P, (self.runs, *self._P.shape[1:]))
        return self._P

    def _unshare(self) -> None:
        """From here on one covariance per run."""
        if self._shared:
            self._P = np.broadcast_to(self._P, (self.runs, *self._P.shape[1:])).copy()
            self._shared = False

    def _hand_over_cov(self, new: NDArray[np.bool_], P0: NDArray, shareable: bool) -> None:
        """The hand-over's covariance P0 (S, n, n) for the runs flagged ``new``."""
        if shareable and new.all() and not self.live.any():
            self._P, self._shared = P0[:1].copy(), True
        else:
            self._unshare()
            self._P = np.where(new[:, None, None], P0, self._P)

    def _set_cov(self, which: NDArray[np.bool_], P: NDArray) -> None:
        """``P`` (shared or per run) for the runs flagged ``which``; the others keep theirs."""
        if which.all():
            # (1, n, n): shared; (S, n, n): per run (with one run, the two are one).
            self._P, self._shared = P, P.shape[0] == 1
        else:
            self._unshare()
            self._P = np.where(which[:, None, None], P, self._P)


class LinearFilter(SharedCovariance, Filter):
    """A Kalman filter on one :class:`Model` over S runs (see the module docstring).

    The hand-over prior is the shared one, N((z0, 0, 0), diag(prior_std^2)), restricted to the
    model's n states (prior_std's first n entries). ``mean`` and ``extrapolate`` give (angle,
    rate, acceleration) as every tracker does: a model of fewer states (constant velocity)
    reports the acceleration it assumes, 0. The innovation gate's re-initiation also takes
    the first n states of :meth:`~.base.InnovationGate.initiation`'s (angle, rate, acceleration).
    """

    n_state = 3

    def __init__(self, h: float, runs: int, model: Model, opts: dict[str, Any], engine: str):
        super().__init__(h, runs)
        self.model = model
        self.opts = opts
        self.R = float(opts["meas_std"]) ** 2
        self.engine = engine
        n = model.n
        self.m = np.full((runs, n), np.nan)
        self._P = np.full((runs, n, n), np.nan)
        # A state-dependent model (cs) has a covariance per run; filterpy's filters hold theirs.
        self._shareable = model.drive is None and engine != "filterpy"
        self.gate = InnovationGate(runs, opts["innovation_gate"], opts["reacquire_after"])
        self._filters: list | None = None
        if engine == "filterpy":
            from filterpy.kalman import KalmanFilter as FilterpyKF

            self._filters = []
            for _ in range(runs):
                kf = FilterpyKF(dim_x=n, dim_z=1)
                kf.H = np.eye(1, n)
                kf.R = np.array([[self.R]])
                self._filters.append(kf)

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        n = self.model.n
        m0, P0 = prior(z, self.opts["prior_std"])
        m0, P0 = m0[:, :n], P0[:, :n, :n]
        self.m = np.where(new[:, None], m0, self.m)
        self._hand_over_cov(new, P0, self._shareable)
        self.prediction = np.where(new, self.m[:, 0], self.prediction)
        if self._filters is not None:
            for s in np.flatnonzero(new):
                self._filters[s].x = m0[s].reshape(n, 1)
                self._filters[s].P = P0[s].copy()

    def _predict(self) -> None:
        if self._filters is not None:
            n = self.model.n
            for s in np.flatnonzero(self.live):
                kf = self._filters[s]
                u, Q = self.model.step(self.m[s : s + 1])
                u = np.broadcast_to(u, (1, n))[0]
                Q = np.broadcast_to(Q, (1, n, n))[0]
                kf.predict(u=np.array([[1.0]]), B=u.reshape(n, 1), F=self.model.F, Q=Q)
                self.m[s] = kf.x[:, 0]
                self._P[s] = kf.P
        else:
            m, P = predict_moments(self.model, self.m, self._P)
            live = self.live
            self.m = m if live.all() else np.where(live[:, None], m, self.m)
            self._set_cov(live, P)
        self.prediction = self.m[:, 0].copy()

    def _update(self, z: NDArray[np.float64]) -> None:
        seen, reinit = self.gate.check(z, self.m[:, 0], self._P[:, 0, 0] + self.R, self.live)
        if self._filters is not None:
            for s in np.flatnonzero(self.live):
                kf = self._filters[s]
                kf.update(np.array([[z[s]]]) if seen[s] else None)
                self.m[s] = kf.x[:, 0]
                self._P[s] = kf.P
        elif seen.any():
            m, P, _, _ = update_moments(self.m, self._P, np.where(seen, z, 0.0), self.R)
            self.m = m if seen.all() else np.where(seen[:, None], m, self.m)
            self._set_cov(seen, P)
        if reinit.any():
            self._reinitialise(reinit, z)
        self.gate.seen(z)

    def _reinitialise(self, runs: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        """The runs flagged: two-point initiation on z (the gate's), in the model's n states."""
        n = self.model.n
        m0, P0 = self.gate.initiation(
            z, float(self.opts["meas_std"]), self.h, self.opts["prior_std"][2]
        )
        m0, P0 = m0[:, :n], P0[:, :n, :n]
        self.m = np.where(runs[:, None], m0, self.m)
        self._set_cov(runs, P0)
        for s in np.flatnonzero(runs) if self._filters is not None else ():
            self._filters[s].x = m0[s].reshape(n, 1)
            self._filters[s].P = P0[s].copy()

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: re-initialisations by the innovation gate."""
        return {"reinits": self.gate.reinits.copy()}

    def _full(self, m: NDArray[np.float64]) -> NDArray[np.float64]:
        # NaN stays NaN for runs not handed over; a missing state is the model's 0.
        out = np.where(np.isnan(m[:, :1]), np.nan, 0.0) * np.ones(self.n_state)
        out[:, : m.shape[1]] = m
        return out

    def _mean(self) -> NDArray[np.float64]:
        return self._full(self.m)

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        if not (np.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        return self._full(self.model.carry(self.m, dt))


def factory(build: Callable[[float, dict[str, Any]], Model]) -> Callable[..., LinearFilter]:
    """A registry factory ``(h, seeds, opts, engine) -> LinearFilter`` from a model builder."""

    def make(h: float, seeds: list, opts: dict[str, Any], engine: str) -> LinearFilter:
        return LinearFilter(h, len(seeds), build(h, opts), opts, engine)

    return make
