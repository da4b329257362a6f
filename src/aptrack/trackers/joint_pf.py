"""``joint_pf``: state and (a, b) estimated together, each particle carrying its own model.

A reading of the abstract's "particle filter ... introduced into parameter identification"
that needs no regression, hence has no errors-in-variables bias: every particle is
(x, x', x'', a, b) and moves by eq. (2) with its own (a, b),

    x(k+1) = F(a_i) x(k) + g(a_i) (b_i + e_k),   e_k ~ N(0, q/h)   (eq. 2 held over the step),

so the measurement likelihood weighs models and states at once, and the posterior mean of (a, b)
is the identification. The parameters have no dynamics of their own; left alone, resampling
would leave copies of a few (a, b) values and the cloud would collapse onto them (sample
impoverishment), and a random-walk jitter would inflate their spread without bound. They move
instead by the kernel shrinkage of Liu and West (2001, "Combined parameter and state estimation
in simulation-based filtering", in Doucet, de Freitas and Gordon (eds.), Sequential Monte Carlo
Methods in Practice, Springer, sec. 10.3.3): at every step, with theta the (a, b) particles,
theta_bar and V their weighted mean and covariance,

    theta_i <- s theta_i + (1 - s) theta_bar + sqrt(1 - s^2) chol(V) eps_i,
    s = (3 delta - 1) / (2 delta),

which keeps the cloud's weighted mean exactly and its covariance in expectation (the shrinkage
towards the mean offsets the kernel's spread), while every particle's value moves: the cloud
keeps its diversity without the unbounded widening of a random-walk jitter. ``joint_discount``
delta sets the move: each step a particle moves by sqrt(1 - s^2) (a tenth at delta = 0.99) of
the cloud's spread; 1 is no move, the plain joint bootstrap PF whose (a, b) collapse.
Then as the paper's PF (:mod:`.rls_pf`): the likelihood weighs (eq. 11 with the bootstrap
proposal), resampling of the whole particle (state and model) when the ESS falls below
``resample_threshold`` N (eq. 12) followed by the regularisation jitter on the state, the
weighted mean as the estimate (eq. 13), the collapse rescue (an update leaving the ESS below
``rescue_ess`` N redone as the Gaussian update of the predicted cloud's moments, all five
columns, the (a, b) moved by their covariance with the angle and bounded), and the innovation
gate with its re-initiation (which redraws the state, keeping the (a, b) cloud).

The (a, b) reported as in use (``params``) are the cloud's weighted mean after the step's move.
``a_bounds`` and ``b_bounds`` bound every particle's value (a clipped onto its interval), so
that no particle's model grows exponentially.

Numpy only, vectorised over runs and particles; each run draws from five SFC64 streams of its
own seed (prior, process noise, resampling uniforms, regularisation and re-initiation, kernel
moves), so a run's numbers do not depend on how runs are batched.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import model, particle
from . import identification
from .base import Entry, Filter, InnovationGate, Option, _positive
from .rls_pf import (
    PF_OPTIONS,
    _regularise,
    angle_moments,
    gaussian_rescue,
    process_noise,
    reweigh,
)

JOINT_OPTIONS = (
    Option(
        "joint_discount",
        0.99,
        {"type": "number", "exclusiveMinimum": 1 / 3, "maximum": 1},
        "",
        "Liu and West's discount factor delta of the (a, b) kernel: each step moves a particle "
        "by sqrt(1 - s^2), s = (3 delta - 1) / (2 delta), of the cloud's spread; 1: no move",
    ),
    Option(
        "joint_prior_std",
        (1.0, 0.01),
        {"type": "array", "items": _positive(), "minItems": 2, "maxItems": 2},
        "1/s, rad/s^3",
        "std of the (a, b) particles about rls_prior at the hand-over",
    ),
)

#: The paper's PF options it runs.
_PF = tuple(
    o
    for o in PF_OPTIONS
    if o.name
    in (
        "n_particles",
        "resampling",
        "resample_threshold",
        "regularisation",
        "likelihood",
        "likelihood_df",
        "pf_process_noise",
        "rescue_ess",
    )
)
#: The identification's options that mean the same here: the prior's mean and the bounds.
_IDENT = tuple(o for o in identification.OPTIONS if o.name in ("rls_prior", "a_bounds", "b_bounds"))


def shrinkage(discount: float) -> float:
    """Liu and West's shrinkage s = (3 delta - 1) / (2 delta) of the discount factor delta."""
    return (3.0 * discount - 1.0) / (2.0 * discount)


def kernel_move(
    theta: NDArray[np.float64], logw: NDArray[np.float64], discount: float, eps: NDArray
) -> NDArray[np.float64]:
    """Liu and West's kernel move of the parameter particles, per run.

    Parameters
    ----------
    theta : (S, N, d) parameter particles.
    logw : (S, N) normalised log-weights.
    discount : delta in (1/3, 1]; 1 leaves theta unchanged.
    eps : (S, N, d) standard normals.

    Returns
    -------
    (S, N, d): s theta + (1 - s) mean + sqrt(1 - s^2) L eps, L the Cholesky factor of the
    weighted covariance. The weighted mean is kept exactly by the shrinkage, the covariance in
    expectation.
    """
    s = shrinkage(discount)
    if s >= 1.0:
        return theta.copy()
    d = theta.shape[-1]
    mean = particle.weighted_mean(theta, logw)
    cov = particle.weighted_cov(theta, logw)
    # A cloud collapsed in some direction (a on its bound) has a singular covariance.
    floor = 1e-30 + 1e-12 * np.trace(cov, axis1=-2, axis2=-1)
    L = np.linalg.cholesky(cov + floor[:, None, None] * np.eye(d))
    jitter = np.einsum("sij,snj->sni", L, eps)
    return s * theta + (1.0 - s) * mean[:, None, :] + np.sqrt(1.0 - s * s) * jitter


class JointPF(Filter):
    """The joint state and (a, b) particle filter over S runs (numpy)."""

    def __init__(self, h: float, seeds: list, opts: dict[str, Any]):
        super().__init__(h, len(seeds))
        S, N = self.runs, int(opts["n_particles"])
        self.opts, self.N = opts, N
        self.streams = [
            [np.random.Generator(np.random.SFC64(s)) for s in ss.spawn(5)] for ss in seeds
        ]
        # The prior's offsets (state) and the (a, b) draws, made now, placed at the hand-over.
        std = np.r_[np.asarray(opts["prior_std"], float), np.asarray(opts["joint_prior_std"])]
        draws = np.stack([g[0].standard_normal((N, 5)) for g in self.streams]) * std
        draws[..., 3:] += np.asarray(opts["rls_prior"], dtype=float)
        self._prior = draws
        self._prior[..., 3:] = self._bounded(draws[..., 3:])
        # Runs not handed over hold zeros, (a, b) = (0, 0), never NaN; their outputs are NaN.
        self.x = np.zeros((S, N, 5))
        self.logw = np.full((S, N), -np.log(N))
        self.m = np.full((S, 3), np.nan)
        self.spread = np.zeros(S)
        self.resamples = np.zeros(S, dtype=np.int64)
        self.rescues = np.zeros(S, dtype=np.int64)
        self.gate = InnovationGate(S, opts["innovation_gate"], opts["reacquire_after"])
        self.noise_scale = np.sqrt(process_noise(opts) / self.h)
        self.n_uniforms = 1 if opts["resampling"] == "systematic" else N
        self._used = np.broadcast_to(np.asarray(opts["rls_prior"], float), (S, 2)).copy()

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: resampling events, collapse rescues and re-initialisations."""
        return {
            "resamples": self.resamples.copy(),
            "rescues": self.rescues.copy(),
            "reinits": self.gate.reinits.copy(),
        }

    def _bounded(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        theta = theta.copy()
        for k, key in enumerate(("a_bounds", "b_bounds")):
            if self.opts[key] is not None:
                theta[..., k] = np.clip(theta[..., k], *self.opts[key])
        return theta

    def _moments(self, runs: NDArray[np.bool_]) -> None:
        angle_moments(self, runs)

    def _restart(self, runs: NDArray[np.bool_]) -> None:
        # The hand-over redraws the whole particle, (a, b) included: here they are state.
        self.logw = np.where(runs[:, None], -np.log(self.N), self.logw)

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        x0 = self._prior.copy()
        x0[..., 0] += np.where(new, z, 0.0)[:, None]
        self.x = np.where(new[:, None, None], x0, self.x)
        self._moments(new)

    def _predict(self) -> None:
        live = self.live
        S, N = self.runs, self.N
        eps = np.zeros((S, N, 2))
        e = np.zeros((S, N))
        for s in np.flatnonzero(live):
            eps[s] = self.streams[s][4].standard_normal((N, 2))
            e[s] = self.streams[s][1].standard_normal(N)
        theta = kernel_move(self.x[..., 3:], self.logw, self.opts["joint_discount"], eps)
        theta = np.where(live[:, None, None], self._bounded(theta), self.x[..., 3:])
        out = _propagate(self.x, theta, e * self.noise_scale, self.h)
        self.x = np.where(live[:, None, None], out, self.x)
        used = np.einsum("sn,snk->sk", np.exp(self.logw), theta)
        self._used = np.where(live[:, None], used, self._used)
        self._moments(live)
        self.prediction = np.where(live, self.prediction, np.nan)

    def _update(self, z: NDArray[np.float64]) -> None:
        opts, live, N = self.opts, self.live, self.N
        sigma = float(opts["meas_std"])
        seen, reinit = self.gate.check(z, self.prediction, self.spread + sigma**2, live)
        w_pred = np.exp(self.logw)
        if reinit.any():
            mean, cov = self.gate.initiation(z, sigma, self.h, opts["prior_std"][2])
            std = np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))
            for s in np.flatnonzero(reinit):
                self.x[s, :, :3] = mean[s] + std[s] * self.streams[s][3].standard_normal((N, 3))
                self.logw[s] = -np.log(N)
        if seen.any():
            self.logw = reweigh(self.logw, self.x[..., 0], z, seen, sigma, opts)
        if opts["rescue_ess"] is not None and seen.any():
            # As the paper's PF (rls_pf): a measurement in the cloud's tail (an acceleration
            # step the process noise cannot reach) redone as the Gaussian update, here of all
            # five columns, so that the (a, b) move with their covariance with the angle.
            collapsed = seen & (particle.ess(self.logw) < opts["rescue_ess"] * N)
            for s in np.flatnonzero(collapsed):
                x = gaussian_rescue(self.x[s], w_pred[s], z[s], sigma, self.streams[s][3])
                x[:, 3:] = self._bounded(x[:, 3:])
                self.x[s] = x
                self.logw[s] = -np.log(N)
            self.rescues += collapsed
        self.gate.seen(np.where(live, z, np.nan))
        w = np.exp(self.logw)
        self.m = np.where(live[:, None], np.einsum("sn,snk->sk", w, self.x[..., :3]), np.nan)
        threshold = opts["resample_threshold"]
        due = live & (
            np.ones(self.runs, dtype=bool)
            if threshold >= 1.0
            else particle.ess(self.logw) < threshold * N
        )
        if not due.any():
            return
        uniforms = np.zeros((self.runs, N))
        for s in np.flatnonzero(due):
            uniforms[s, : self.n_uniforms] = self.streams[s][2].random(self.n_uniforms)
        x_before, logw_before = self.x, self.logw
        x, logw, did = particle.resample_if_needed(
            self.x, self.logw, uniforms, opts["resampling"], threshold
        )
        did &= due
        self.x = np.where(did[:, None, None], x, self.x)
        self.logw = np.where(did[:, None], logw, self.logw)
        self.resamples += did
        if opts["regularisation"] > 0 and did.any():
            # The state's jitter only: the kernel move is the parameters' regularisation.
            self.x[..., :3] = _regularise(
                x_before[..., :3],
                logw_before,
                self.x[..., :3],
                did,
                opts["regularisation"],
                [g[3] for g in self.streams],
            )

    def _mean(self) -> NDArray[np.float64]:
        return self.m.copy()

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        """The weighted mean of every particle carried dt ahead by its own (a, b)."""
        if not (np.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        if dt == 0:
            return self._mean()
        F, u = model.discretize(self.x[..., 3], self.x[..., 4], dt)
        ahead = np.einsum("snij,snj->sni", F, self.x[..., :3]) + u
        mean = np.einsum("sn,sni->si", np.exp(self.logw), ahead)
        return np.where(self.live[:, None], mean, np.nan)


def _propagate(
    x: NDArray[np.float64], theta: NDArray[np.float64], e: NDArray[np.float64], h: float
) -> NDArray[np.float64]:
    """Eq. (2) over one step, each particle by its own (a, b): F(a) x + g(a) (b + e).

    ``x`` (S, N, 5) particles (their (a, b) columns are replaced by ``theta`` (S, N, 2)), ``e``
    (S, N) the held jerk noise. g = (h^3 phi3, h^2 phi2, h phi1)(a h) is also F's upper part
    (F[0, 2] = h^2 phi2, F[1, 2] = h phi1; F[0, 1] = h) and F[2, 2] = e^(a h) (aptrack.model),
    so one call of noise_gain builds the N transitions.
    """
    a, b = theta[..., 0], theta[..., 1]
    g = model.noise_gain(a, h)
    jerk = b + e
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    out = np.empty_like(x)
    out[..., 0] = x0 + h * x1 + g[..., 1] * x2 + g[..., 0] * jerk
    out[..., 1] = x1 + g[..., 2] * x2 + g[..., 1] * jerk
    out[..., 2] = np.exp(a * h) * x2 + g[..., 2] * jerk
    out[..., 3:] = theta
    return out


def _factory(h: float, seeds: list, opts: dict[str, Any], engine: str) -> Filter:
    return JointPF(h, seeds, opts)


ENTRIES = (
    Entry(
        "joint_pf",
        _factory,
        ("numpy",),
        (*_IDENT, *_PF, *JOINT_OPTIONS),
        "state and (a, b) in one particle filter, (a, b) moved by Liu and West's kernel",
        identifies=True,
    ),
)
