"""``imm``: the interacting multiple model filter (Blom & Bar-Shalom 1988) over Kalman modes.

The paper dismisses IMM as too heavy for real time; this is the filter, batched over runs, so
that the claim can be measured. Each mode j is a Kalman filter of the family (``cv``,
``kalman``, ``singer``, ``cs``) embedded in (angle, rate, acceleration) (a constant-velocity
mode holds the acceleration at 0: :meth:`~.linear.Model.embed`). With M[i, j] = P(i -> j)
(``mode_transition``, row-stochastic, as filterpy's code uses it) and mu the posterior mode
probabilities, one frame is (Bar-Shalom, Li & Kirubarajan, Sec. 11.6.6):

    cbar_j = sum_i M[i, j] mu_i,   omega_ij = M[i, j] mu_i / cbar_j                (mixing)
    m0_j = sum_i omega_ij m_i,   P0_j = sum_i omega_ij (P_i + (m_i - m0_j)(m_i - m0_j)^T)
    m_j, P_j = mode j's Kalman prediction of (m0_j, P0_j)
    predicted angle = sum_j cbar_j m_j[0]                               (the predictive mean)
    update: each mode's Kalman update, likelihood L_j = N(y_j; 0, s_j),
    mu_j = cbar_j L_j / sum_k cbar_k L_k;  with no measurement mu = cbar (and a measurement
    whose likelihood underflows to 0 under every mode counts as none).

Two departures from filterpy's ``IMMEstimator``, both its traps: its ``x`` after ``predict()``
weights the modes by the previous mu, not cbar (the predictive mean above uses cbar), and its
``update(None)`` still re-weights the modes with stale likelihoods (here a missing measurement
leaves mu at cbar). The likelihoods are combined in logs (filterpy floors each at the smallest
float instead), which differs only where every mode's likelihood underflows.

The innovation gate and re-initiation are every tracker's (:class:`~.base.InnovationGate`), on
the mixture's predictive distribution of z: mean the predicted angle above, variance
sum_j cbar_j (s_j + (m_j[0] - predicted angle)^2), s_j = P_j[0, 0] + R. A gated measurement is
a missing one (mu = cbar); a re-initiation restarts every mode from the two-point initiation
and the mode probabilities from ``mode_prior``.

The hand-over: every mode starts from the shared prior; the first frame's update starts from
``mode_prior`` as cbar. A mode's options are the imm's (the config's flat ``trackers`` section:
``process_noise`` is the jerk PSD of a ``kalman`` or ``singer`` mode, ``cv_process_noise`` the
acceleration PSD of a ``cv`` mode), overridden by the mode's own spec; the sensor, the prior
and the gate are the imm's for every mode.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import cv, kalman, singer
from .base import (
    Entry,
    Filter,
    InnovationGate,
    Option,
    linear_extrapolate,
    prior,
    resolve_options,
    transition,
)
from .linear import GATE, BaselineEntry, Model, predict_moments, update_moments

#: The methods an imm mode may be, and their entries.
FAMILY: dict[str, Entry] = {
    e.name: e for e in (*cv.ENTRIES, *kalman.ENTRIES[:1], *singer.ENTRIES)
}
#: Set by the imm for all modes: one sensor, one hand-over, one innovation gate.
COMMON = ("meas_std", "prior_std", *GATE)

MODES = Option(
    "modes",
    ({"method": "cv"}, {"method": "kalman"}),
    {
        "type": "array",
        "minItems": 2,
        "items": {
            "type": "object",
            "required": ["method"],
            "properties": {"method": {"enum": sorted(FAMILY)}},
        },
    },
    "",
    "the imm's modes: tracker specs {method, ...options} of the Kalman family",
)
MODE_TRANSITION = Option(
    "mode_transition",
    ([0.99, 0.01], [0.01, 0.99]),
    {
        "type": "array",
        "minItems": 2,
        "items": {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1}},
    },
    "",
    "imm mode transition matrix per frame, row-stochastic: M[i][j] = P(mode i -> mode j)",
)
MODE_PRIOR = Option(
    "mode_prior",
    (0.5, 0.5),
    {"type": "array", "minItems": 2, "items": {"type": "number", "minimum": 0, "maximum": 1}},
    "",
    "imm mode probabilities the first frame's update starts from",
)

# The modes' own options, declared once where their trackers declare them.
_MODE_OPTIONS = (cv.CV_PROCESS_NOISE, *kalman.KALMAN_OPTIONS, singer.TAU, singer.A_MAX)


def mode_model(h: float, method: str, opts: dict[str, Any]) -> Model:
    """The (3-state) model of one mode from its resolved options."""
    kind = opts["process_noise_model"]
    if method == "cv":
        return cv.build(h, opts).embed(3)
    if method == "singer":
        return singer.build_singer(h, opts)
    if method == "cs":
        return singer.build_cs(h, opts)
    a, b = (float(v) for v in opts["kalman_params"])
    F, u, _, Q = transition(a, b, h, float(opts["process_noise"]), kind)

    def carry(m: np.ndarray, dt: float) -> np.ndarray:
        S = m.shape[0]
        return linear_extrapolate(m, np.full(S, a), np.full(S, b), dt)

    return Model(F, u, Q, carry, name="kalman")


def mode_options(opts: dict[str, Any], spec: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """A mode's method and resolved options: the imm's, overridden by the mode's spec."""
    spec = dict(spec)
    method = spec.pop("method")
    fixed = sorted(set(spec) & set(COMMON))
    if fixed:
        raise ValueError(f"modes: {fixed[0]!r} is the imm's for every mode, not a mode's")
    e = FAMILY[method]
    return method, resolve_options(e, {**e.select(opts), **spec})


def check_modes(opts: dict[str, Any]) -> tuple[NDArray, NDArray]:
    """The transition matrix and mode prior, checked against the modes: one-line errors."""
    n = len(opts["modes"])
    M = np.asarray(opts["mode_transition"], dtype=float)
    if M.shape != (n, n):
        raise ValueError(f"mode_transition must be {n} x {n} for {n} modes, got {M.shape}")
    if not np.allclose(M.sum(axis=1), 1.0, atol=1e-9):
        raise ValueError(f"mode_transition rows must sum to 1, got {M.sum(axis=1).tolist()}")
    mu0 = np.asarray(opts["mode_prior"], dtype=float)
    if mu0.shape != (n,) or not np.isclose(mu0.sum(), 1.0, atol=1e-9):
        raise ValueError(f"mode_prior must be {n} probabilities summing to 1, got {mu0.tolist()}")
    return M, mu0


class IMMFilter(Filter):
    """The IMM over S runs and M Kalman modes (see the module docstring)."""

    def __init__(self, h: float, runs: int, opts: dict[str, Any]):
        super().__init__(h, runs)
        self.opts = opts
        self.M, self.mu0 = check_modes(opts)
        self.models = [mode_model(h, *mode_options(opts, spec)) for spec in opts["modes"]]
        self.n_modes = len(self.models)
        self._stacked = None
        if all(md.drive is None for md in self.models):
            self._stacked = tuple(
                np.stack([getattr(md, k) for md in self.models]) for k in ("F", "u", "Q")
            )
        self.R = float(opts["meas_std"]) ** 2
        S, M, n = runs, self.n_modes, 3
        self.m = np.full((S, M, n), np.nan)
        self.P = np.full((S, M, n, n), np.nan)
        self.mu = np.full((S, M), np.nan)
        self.cbar = np.full((S, M), np.nan)
        #: The mode weights of the current mean: cbar after a prediction, mu after an update.
        self.weights = np.full((S, M), np.nan)
        self.gate = InnovationGate(runs, opts["innovation_gate"], opts["reacquire_after"])

    @property
    def mode_probabilities(self) -> NDArray[np.float64]:
        """(runs, modes) the posterior mode probabilities mu of the latest update."""
        return self.mu.copy()

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        m0, P0 = prior(z, self.opts["prior_std"])
        self.m = np.where(new[:, None, None], m0[:, None], self.m)
        self.P = np.where(new[:, None, None, None], P0[:, None], self.P)
        self.cbar = np.where(new[:, None], self.mu0, self.cbar)
        self.weights = np.where(new[:, None], self.mu0, self.weights)
        self.prediction = np.where(new, z, self.prediction)

    def _predict(self) -> None:
        mu, m, P = self.mu, self.m, self.P
        # Elementwise products and sums over the short mode axis, not matmul or einsum: BLAS
        # may round a product differently with the batch size, and a run's numbers must not
        # depend on its batch.
        cbar = (mu[:, :, None] * self.M).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            omega = self.M[None] * mu[:, :, None] / cbar[:, None, :]
        # A mode no run can enter (cbar_j = 0) keeps its own moments.
        if not (cbar > 0).all():
            omega = np.where(cbar[:, None, :] > 0, omega, np.eye(self.n_modes))
        m0 = (omega[..., None] * m[:, :, None, :]).sum(axis=1)
        d = m[:, :, None, :] - m0[:, None, :, :]
        spread = P[:, :, None] + d[..., :, None] * d[..., None, :]
        P0 = (omega[..., None, None] * spread).sum(axis=1)
        if self._stacked is not None:
            # Every mode fixed: all modes' predictions at once, F of shape (M, n, n).
            F, u, Q = self._stacked
            m_new = (F * m0[..., None, :]).sum(axis=-1) + u
            FP = (F[:, :, :, None] * P0[:, :, None, :, :]).sum(axis=-2)
            P_new = (FP[..., :, None, :] * F[:, None, :, :]).sum(axis=-1) + Q
        else:
            m_new = np.empty_like(m)
            P_new = np.empty_like(P)
            for j, model in enumerate(self.models):
                m_new[:, j], P_new[:, j] = predict_moments(model, m0[:, j], P0[:, j])
        live = self.live
        if live.all():
            self.m, self.P, self.cbar = m_new, P_new, cbar
        else:
            self.m = np.where(live[:, None, None], m_new, m)
            self.P = np.where(live[:, None, None, None], P_new, P)
            self.cbar = np.where(live[:, None], cbar, self.cbar)
        self.weights = self.cbar
        self.prediction = (self.cbar * self.m[:, :, 0]).sum(axis=1)

    def _update(self, z: NDArray[np.float64]) -> None:
        seen, reinit = self.gate.check(z, self.prediction, self._predictive_variance(), self.live)
        # No measurement: the modes coast and mu stays at cbar.
        mu = self.cbar.copy()
        if seen.any():
            zz = np.where(seen, z, 0.0)[:, None]
            m, P, y, s = update_moments(self.m, self.P, zz, self.R)
            with np.errstate(over="ignore", invalid="ignore"):
                loglik = -0.5 * (np.log(2.0 * np.pi * s) + y**2 / s)
                top = loglik.max(axis=1, keepdims=True)
                w = self.cbar * np.exp(loglik - top)
                post = w / w.sum(axis=1, keepdims=True)
            # A measurement so far out that every mode's likelihood is 0 in floating point (an
            # outlier of 1e200 rad, say) is impossible under every mode: it is treated as
            # missing (taken in, it would overflow the mixing's spread of the modes' means).
            seen = seen & np.isfinite(top[:, 0])
            if seen.all():
                self.m, self.P, mu = m, P, post
            else:
                self.m = np.where(seen[:, None, None], m, self.m)
                self.P = np.where(seen[:, None, None, None], P, self.P)
                mu = np.where(seen[:, None], post, mu)
        self.mu = mu if self.live.all() else np.where(self.live[:, None], mu, self.mu)
        if reinit.any():
            # Every mode restarts from the two-point initiation, the modes from mode_prior.
            m0, P0 = self.gate.initiation(
                z, float(self.opts["meas_std"]), self.h, self.opts["prior_std"][2]
            )
            self.m = np.where(reinit[:, None, None], m0[:, None], self.m)
            self.P = np.where(reinit[:, None, None, None], P0[:, None], self.P)
            self.mu = np.where(reinit[:, None], self.mu0, self.mu)
        self.gate.seen(z)
        self.weights = self.mu

    def _predictive_variance(self) -> NDArray[np.float64]:
        """Var(z) under the mixture: sum_j cbar_j (s_j + (m_j[0] - predicted angle)^2)."""
        d = self.m[:, :, 0] - self.prediction[:, None]
        return (self.cbar * (self.P[:, :, 0, 0] + self.R + d * d)).sum(axis=1)

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: re-initialisations by the innovation gate."""
        return {"reinits": self.gate.reinits.copy()}

    def _mean(self) -> NDArray[np.float64]:
        return (self.weights[:, :, None] * self.m).sum(axis=1)

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        if not (np.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        carried = np.stack([md.carry(self.m[:, j], dt) for j, md in enumerate(self.models)], 1)
        return (self.weights[:, :, None] * carried).sum(axis=1)


def _imm(h: float, seeds: list, opts: dict[str, Any], engine: str) -> IMMFilter:
    return IMMFilter(h, len(seeds), opts)


ENTRIES = (
    BaselineEntry(
        "imm",
        _imm,
        ("numpy",),
        (MODES, MODE_TRANSITION, MODE_PRIOR, *_MODE_OPTIONS),
        "interacting multiple models over Kalman modes (default: cv + kalman)",
    ),
)
