"""The paper's tracker, ``rls_pf``: identified (a, b) driving a bootstrap particle filter.

Each step the identified (a, b) (:mod:`.identification`, eq. 5-10) set the particle filter's
transition, eq. (2): x(k+1) = F(a) x(k) + g(a) (b + e_k), e_k ~ N(0, q/h) (n(t) held over the
step, one normal draw per particle-step); the weights are the measurement likelihood (bootstrap
proposal, so eq. (11) reduces to w ∝ w p(z|x)); resampling when the effective sample size falls
below ``resample_threshold`` N (eq. 12), followed by a regularisation jitter; the estimate is the
weighted mean (eq. 13).

Engines: ``numba`` (:mod:`aptrack.fastpf`, the compiled kernel, a few ns per particle-step) or
``numpy`` (the vectorised reference it is tested against: same streams, same draws, outputs
equal to rounding). Both step frame by frame; for a whole series the numba engine runs each run
through the same per-frame kernel functions in one compiled loop (:func:`_series_numba`), which
saves the per-frame call from Python.

Random numbers: each run's seed spawns four SFC64 streams: the prior particles (N x 3 normals,
scaled at the hand-over), the process noise (N normals at every frame, the hand-over frame's
unused), the resampling uniforms (at each resampling event: one for systematic resampling, N
for the other schemes) and the regularisation jitter (N x 3 normals per event).
"""

from __future__ import annotations

from abc import ABC
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import particle
from . import identification
from .base import (
    Entry,
    Filter,
    InnovationGate,
    Option,
    TrackResult,
    _nullable,
    gate,
    linear_extrapolate,
    prior,
    transition,
)

LIKELIHOODS = ("gaussian", "student_t")

PF_OPTIONS = (
    Option(
        "n_particles",
        1000,
        {"type": "integer", "minimum": 1, "maximum": 10_000_000},
        "",
        "particles of the PF",
    ),
    Option(
        "resampling",
        "systematic",
        {"enum": ["systematic", "stratified", "residual", "multinomial"]},
        "",
        "resampling scheme",
    ),
    Option(
        "resample_threshold",
        0.5,
        {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "fraction of N",
        "resample when ESS < this times N",
    ),
    Option(
        "regularisation",
        1.0,
        {"type": "number", "minimum": 0, "maximum": 10},
        "optimal bandwidths",
        "Gaussian-kernel jitter after each resampling; 0: none",
    ),
    Option(
        "likelihood",
        "gaussian",
        {"enum": list(LIKELIHOODS)},
        "",
        "the measurement likelihood: the sensor's Gaussian or a robust Student-t",
    ),
    Option(
        "likelihood_df",
        3.0,
        {"type": "number", "exclusiveMinimum": 0},
        "",
        "degrees of freedom of the Student-t likelihood",
    ),
    Option(
        "pf_process_noise",
        None,
        {"oneOf": [{"type": "null"}, {"type": "number", "minimum": 0}]},
        "rad^2/s^5",
        "the PF's own process noise PSD; null: process_noise",
    ),
    Option(
        "rescue_ess",
        0.02,
        _nullable({"type": "number", "exclusiveMinimum": 0, "maximum": 1}),
        "fraction of N",
        "an update leaving ESS below this N is redone as the Gaussian update of the predicted "
        "cloud's moments, and the cloud redrawn; null: never",
    ),
)


def log_likelihood(
    residual: ArrayLike, sigma: float, kind: str = "gaussian", df: float = 3.0
) -> NDArray[np.float64]:
    """The PF's log-likelihood log p(z | x), up to a constant, of the residual r = z - x_angle.

    ``"gaussian"``: -r^2 / (2 sigma^2), the sensor model. ``"student_t"``: the Student-t density
    with ``df`` degrees of freedom and scale sigma, -(df + 1)/2 log(1 + r^2 / (df sigma^2)): its
    tails fall like |r|^-(df + 1) instead of exp(-r^2), so one outlier cannot put all the weight
    on the particles nearest to it. An absurd residual overflows to -inf for every particle: the
    weights then recover to uniform (particle.normalise_log_weights) and the PF coasts.
    """
    d = np.asarray(residual, dtype=float) / sigma
    with np.errstate(over="ignore"):
        if kind == "gaussian":
            return -0.5 * d**2
        if kind == "student_t":
            return -0.5 * (df + 1.0) * np.log1p(d**2 / df)
    raise ValueError(f"likelihood must be one of {LIKELIHOODS}, got {kind!r}")


def reweigh(
    logw: NDArray, angle: NDArray, z: NDArray, seen: NDArray, sigma: float, opts: dict[str, Any]
) -> NDArray[np.float64]:
    """Eq. (11)-(12) for the runs flagged ``seen``: log-weights times the likelihood, normalised.

    ``logw`` and ``angle`` are (S, N): each particle's log-weight and angle; the other runs'
    log-weights are returned as they are.
    """
    loglik = log_likelihood(
        np.where(seen, z, 0.0)[:, None] - angle, sigma, opts["likelihood"], opts["likelihood_df"]
    )
    return np.where(seen[:, None], particle.log_likelihood_update(logw, loglik), logw)


def process_noise(opts: dict[str, Any]) -> float:
    """The PF's process-noise PSD: its own, or the shared ``process_noise``."""
    return opts["process_noise"] if opts["pf_process_noise"] is None else opts["pf_process_noise"]


class _PFBase(Filter, ABC):
    """What both engines share: the streams, the prior offsets and the identification."""

    def __init__(self, h: float, seeds: list, opts: dict[str, Any]):
        super().__init__(h, len(seeds))
        S, N = self.runs, int(opts["n_particles"])
        self.opts, self.N = opts, N
        # SFC64: numpy's fastest bit generator (PractRand-clean), simple enough for the compiled
        # kernel to run inline on the same state (aptrack.fastpf).
        self.streams = [
            [np.random.Generator(np.random.SFC64(s)) for s in ss.spawn(4)] for ss in seeds
        ]
        # The prior's offsets from its mean, drawn now, centred at the hand-over: the same
        # numbers (and operations) as mean + chol e.
        _, cov0 = prior(np.zeros(S), opts["prior_std"])
        chol = np.linalg.cholesky(cov0)
        self._offsets = np.einsum(
            "sij,snj->sni", chol, np.stack([g[0].standard_normal((N, 3)) for g in self.streams])
        )
        self.ident = identification.identifier(S, self.h, opts)
        a, b = self.ident.params()
        self._used = np.stack([a, b], axis=-1)

    def _prior_particles(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> NDArray:
        mean0 = np.zeros((self.runs, 3))
        mean0[:, 0] = np.where(new, z, 0.0)
        return mean0[:, None, :] + self._offsets

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        a, b = self.ident.params()
        return linear_extrapolate(self._mean(), a, b, dt)


class NumpyPF(_PFBase):
    """``rls_pf`` in vectorised numpy over runs: the reference engine."""

    def __init__(self, h: float, seeds: list, opts: dict[str, Any]):
        super().__init__(h, seeds, opts)
        S, N = self.runs, self.N
        # Runs not handed over yet hold zeros (never NaN, which the weight update refuses); their
        # outputs are masked to NaN.
        self.x = np.zeros((S, N, 3))
        self.logw = np.full((S, N), -np.log(N))
        self.m = np.full((S, 3), np.nan)
        self.spread = np.zeros(S)
        self.resamples = np.zeros(S, dtype=np.int64)
        self.rescues = np.zeros(S, dtype=np.int64)
        self.gate = InnovationGate(S, opts["innovation_gate"], opts["reacquire_after"])
        self.noise_scale = np.sqrt(process_noise(opts) / self.h)
        # Systematic resampling needs one uniform; the others one per particle.
        self.n_uniforms = 1 if opts["resampling"] == "systematic" else N

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: resampling events, collapse rescues, re-initialisations."""
        return {
            "resamples": self.resamples.copy(),
            "rescues": self.rescues.copy(),
            "reinits": self.gate.reinits.copy(),
        }

    def _moments(self, runs: NDArray[np.bool_]) -> None:
        angle_moments(self, runs)

    def _restart(self, runs: NDArray[np.bool_]) -> None:
        self.logw = np.where(runs[:, None], -np.log(self.N), self.logw)

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        self.x = np.where(new[:, None, None], self._prior_particles(new, z), self.x)
        for s in np.flatnonzero(new):
            self.streams[s][1].standard_normal(self.N)  # the hand-over frame's unused row
        self._moments(new)

    def _predict(self) -> None:
        a, b = self.ident.params()
        self._used = np.stack([a, b], axis=-1)
        live = self.live
        e = np.zeros((self.runs, self.N))
        for s in np.flatnonzero(live):
            e[s] = self.streams[s][1].standard_normal(self.N)
        F, u, g, _ = transition(a, b, self.h, 0.0)
        x = _propagate(self.x, F, u, g, e * self.noise_scale)
        self.x = np.where(live[:, None, None], x, self.x)
        self._moments(live)
        self.prediction = np.where(live, self.prediction, np.nan)

    def _update(self, z: NDArray[np.float64]) -> None:
        opts, live = self.opts, self.live
        sigma = float(opts["meas_std"])
        # The innovation gate and re-initiation (the kernel's: fastpf._update_one).
        seen, reinit = self.gate.check(z, self.prediction, self.spread + sigma**2, live)
        w_pred = np.exp(self.logw)
        if reinit.any():
            self._reinitialise(reinit, z, sigma)
        if seen.any():
            self.logw = reweigh(self.logw, self.x[..., 0], z, seen, sigma, opts)
        if opts["rescue_ess"] is not None and seen.any():
            collapsed = seen & (particle.ess(self.logw) < opts["rescue_ess"] * self.N)
            if collapsed.any():
                self._rescue(collapsed, z, sigma, w_pred)
        self.gate.seen(np.where(live, z, np.nan))
        w = np.exp(self.logw)
        # A batched BLAS product: several times faster than the equivalent einsum here.
        self.m = np.where(live[:, None], (w[:, None, :] @ self.x)[:, 0], np.nan)
        x_before, logw_before = self.x, self.logw
        threshold = opts["resample_threshold"]
        N = self.N
        due = (
            np.ones(self.runs, dtype=bool)
            if threshold >= 1.0
            else particle.ess(self.logw) < (threshold * N)
        )
        due &= live
        uniforms = np.zeros((self.runs, N))
        for s in np.flatnonzero(due):
            uniforms[s, : self.n_uniforms] = self.streams[s][2].random(self.n_uniforms)
        x, logw, did = particle.resample_if_needed(
            self.x, self.logw, uniforms, opts["resampling"], threshold
        )
        did &= due
        self.x = np.where(did[:, None, None], x, self.x)
        self.logw = np.where(did[:, None], logw, self.logw)
        self.resamples += did
        if opts["regularisation"] > 0 and did.any():
            self.x = _regularise(
                x_before,
                logw_before,
                self.x,
                did,
                opts["regularisation"],
                [g[3] for g in self.streams],
            )
        if opts["identify_from"] == "measurements":
            fed = gate(z, self.prediction, self.spread + sigma**2, opts["identify_gate"])
        else:
            fed = self.m[:, 0]
        self.ident.feed(np.where(live, fed, np.nan), self.prediction)

    def _mean(self) -> NDArray[np.float64]:
        return self.m.copy()

    def _reinitialise(self, runs: NDArray[np.bool_], z: NDArray, sigma: float) -> None:
        """Two-point initiation of the flagged runs' clouds on their measurements."""
        mean, cov = self.gate.initiation(z, sigma, self.h, self.opts["prior_std"][2])
        std = np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))
        for s in np.flatnonzero(runs):
            e = self.streams[s][3].standard_normal((self.N, 3))
            self.x[s] = mean[s] + std[s] * e
            self.logw[s] = -np.log(self.N)

    def _rescue(self, runs: NDArray[np.bool_], z: NDArray, sigma: float, w_pred: NDArray) -> None:
        """The collapsed runs' update redone as the Gaussian update of the predicted moments."""
        self.rescues += runs
        for s in np.flatnonzero(runs):
            self.x[s] = gaussian_rescue(self.x[s], w_pred[s], z[s], sigma, self.streams[s][3])
            self.logw[s] = -np.log(self.N)


def angle_moments(pf: Filter, runs: NDArray[np.bool_]) -> None:
    """Set ``pf.prediction`` and ``pf.spread`` of ``runs`` from the particles' angle.

    The weighted mean and variance of ``pf.x[..., 0]`` with weights ``exp(pf.logw)`` (logw is
    normalised at every point of the loop): how both numpy PFs (this one, joint_pf) read their
    cloud.
    """
    w = np.exp(pf.logw)
    pred = np.einsum("sn,sn->s", w, pf.x[..., 0])
    spread = np.einsum("sn,sn->s", w, (pf.x[..., 0] - pred[:, None]) ** 2)
    pf.prediction = np.where(runs, pred, pf.prediction)
    pf.spread = np.where(runs, spread, pf.spread)


def gaussian_rescue(
    x: NDArray[np.float64], w_pred: NDArray[np.float64], z: float, sigma: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """One run's cloud redrawn from the Gaussian (Kalman) update of its predicted moments.

    ``x`` (N, d) particles whose first column is the measured angle, ``w_pred`` (N,) their
    weights before the update: mean m and covariance P of the predicted cloud, the gain
    K = P[:, 0] / (P[0, 0] + sigma^2), and N new equally weighted particles from
    N(m + K (z - m[0]), P - K K^T (P[0, 0] + sigma^2)). Every column moves by its covariance
    with the angle, so that the joint PF's (a, b) columns are updated too.
    """
    N, d = x.shape
    w = w_pred / w_pred.sum()
    mp = w @ x
    dev = x - mp
    P = (w[:, None] * dev).T @ dev
    S = P[0, 0] + sigma**2
    K = P[:, 0] / S
    m = mp + K * (z - mp[0])
    P = P - np.outer(K, K) * S
    P += (1e-30 + 1e-12 * np.trace(P)) * np.eye(d)
    L = np.linalg.cholesky(P)
    return m + rng.standard_normal((N, d)) @ L.T


class NumbaPF(_PFBase):
    """``rls_pf`` on the compiled kernel, all runs of one frame per call.

    An ``update(z)`` is held until something reads the filter (``predict``, ``mean``,
    ``extrapolate``, ``info``, the next ``update``): a ``predict`` then runs the update and the
    prediction in one kernel pass per run (:meth:`update_predict`), one sweep of the runs'
    particles per frame instead of two. The numbers are those of the two calls (a test checks).
    """

    def __init__(self, h: float, seeds: list, opts: dict[str, Any]):
        from .. import fastpf

        super().__init__(h, seeds, opts)
        self._k = fastpf
        self.fp, self.ip = _kernel_options(self.ident, opts, self.h)
        rng = np.stack([[fastpf.sfc64_state(g) for g in gens[1:]] for gens in self.streams])
        self.state = fastpf.State(self.runs, self.N, self.ident.theta, self.ident.rls.P[0], rng)
        self._first = np.zeros(self.runs, dtype=bool)
        self._pending: NDArray[np.float64] | None = None  # an update not run yet
        active = bool(self.ident.active)
        self._a_bounds = np.array(self.ident.a_bounds if active and self.ident.a_bounds is not
                                  None else [], dtype=float)
        self._b_bounds = np.array(self.ident.b_bounds if active and self.ident.b_bounds is not
                                  None else [], dtype=float)

    def _flush(self) -> None:
        """Run the held update, if any."""
        if self._pending is not None:
            z, self._pending = self._pending, None
            self.state.update(self.live, z, self.fp, self.ip)

    def info(self) -> dict[str, Any]:
        """Diagnostics per run: resampling events, underflow fallbacks, rescues, re-inits."""
        self._flush()
        return _counters(self.state.counts)

    def _restart(self, runs: NDArray[np.bool_]) -> None:
        # The hand-over sets the particles; the weights (kept with their sum) start uniform.
        # A held update belongs to the state before the restart: it runs first.
        self._flush()
        st = self.state
        for s in np.flatnonzero(runs):
            st.W[st.wc[s]] = 1.0 / self.N
            st.st[s, self._k.S_WSUM] = 1.0

    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        self._flush()
        st = self.state
        x = self._prior_particles(new, z)
        for s in np.flatnonzero(new):
            st.X[st.cur[s]] = x[s].T
        # The hand-over frame's prediction (the prior mean); the (a, b) it reports are the
        # prior's, which _used holds already.
        out, used = self.prediction.copy(), self._used.copy()
        st.predict(new, new, self.fp, self.ip, self._k.PHI_COEFFICIENTS, out, used)
        self.prediction = np.where(new, out, self.prediction)

    def _predict(self) -> None:
        # One kernel call: NaN for the runs not handed over, the (a, b) used by the others.
        if self._pending is not None:
            z, self._pending = self._pending, None
            self.state.update_predict(
                self.live, z, self.fp, self.ip, self._k.PHI_COEFFICIENTS, self.prediction,
                self._used,
            )
            return
        self.state.predict(
            self.live, self._first, self.fp, self.ip, self._k.PHI_COEFFICIENTS,
            self.prediction, self._used,
        )

    def _update(self, z: NDArray[np.float64]) -> None:
        self._flush()
        # A copy: the caller may reuse its array before the update runs.
        self._pending = np.array(z, dtype=float, order="C")

    def update_predict(self, z: ArrayLike) -> NDArray[np.float64]:
        """update(z) then predict(), in one kernel pass per run; returns the prediction.

        The same numbers as the two calls (the closed loop's order: what it reads in between,
        the mean and extrapolate, depends only on the posterior, which the prediction leaves
        alone), at one sweep of the runs' particles per frame instead of two.
        """
        self._flush()
        z = self._receive(z)
        self.state.update_predict(
            self.live, np.ascontiguousarray(z), self.fp, self.ip, self._k.PHI_COEFFICIENTS,
            self.prediction, self._used,
        )
        return self.prediction.copy()

    def _mean(self) -> NDArray[np.float64]:
        self._flush()
        if self._all_live:  # the usual frame: one numpy call fewer
            return self.state.m.copy()
        return np.where(self.live[:, None], self.state.m, np.nan)

    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        # Compiled (fastpf.bounded_params, fastpf.extrapolate): the closed loop's every frame.
        # Read in place when every run is live (the usual frame): it is left unchanged.
        self._flush()
        mean = self.state.m if self._all_live else self._mean()
        a, b = self._k.bounded_params(
            self.state.theta, self.state.P, self._a_bounds, self._b_bounds
        )
        return self._k.extrapolate(mean, a, b, dt)


def _kernel_options(ident, opts: dict[str, Any], h: float) -> tuple[NDArray, NDArray]:
    from .. import fastpf

    fp, ip = fastpf.options(opts, h, ident.rls.max_cov)
    ip[fastpf.I_ACTIVE] = bool(ident.active)
    return fp, ip


def _series_numba(
    z: NDArray[np.float64], h: float, seeds: list, opts: dict[str, Any], engine: str
) -> TrackResult:
    """A whole (S, T) series on the compiled kernel, one run at a time in one compiled loop."""
    from .. import fastpf

    # Its streams, prior offsets and identifier; the stepping state it allocates goes unused.
    pf = NumbaPF(h, seeds, opts)
    fp, ip = _kernel_options(pf.ident, opts, pf.h)
    S, T = z.shape
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, 3))
    used = np.empty((S, T, 2))
    counts = np.zeros((S, fastpf.N_COUNTS), dtype=np.int64)
    p0 = np.ascontiguousarray(pf.ident.rls.P[0])
    theta0 = np.ascontiguousarray(pf.ident.theta[0])
    for s in range(S):
        rng = np.stack([fastpf.sfc64_state(g) for g in pf.streams[s][1:]])
        counts[s] = fastpf.run(
            np.ascontiguousarray(z[s]),
            np.ascontiguousarray(pf._offsets[s]),
            rng,
            theta0,
            p0,
            fp,
            ip,
            fastpf.PHI_COEFFICIENTS,
            predicted[s],
            filtered[s],
            used[s],
        )
    return TrackResult(predicted, filtered, used, _counters(counts))


def _counters(counts: NDArray[np.int64]) -> dict[str, NDArray[np.int64]]:
    from .. import fastpf

    return {
        "resamples": counts[:, fastpf.C_RESAMPLES].copy(),
        "log_fallbacks": counts[:, fastpf.C_FALLBACKS].copy(),
        "rescues": counts[:, fastpf.C_RESCUES].copy(),
        "reinits": counts[:, fastpf.C_REINITS].copy(),
    }


def _propagate(
    x: NDArray[np.float64], F: NDArray, u: NDArray, g: NDArray, e: NDArray
) -> NDArray[np.float64]:
    """Eq. (2) discretized, per particle: F x + g (b + e), e the held jerk noise.

    Written out on the three components because F is upper triangular with ones on the first
    two diagonal entries; a general (S, 3, 3) x (S, N, 3) einsum costs several times as much.
    """
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    out = np.empty_like(x)
    col = (slice(None), None)
    out[..., 0] = x0 + F[:, 0, 1][col] * x1 + F[:, 0, 2][col] * x2 + u[:, 0][col] + g[:, 0][col] * e
    out[..., 1] = x1 + F[:, 1, 2][col] * x2 + u[:, 1][col] + g[:, 1][col] * e
    out[..., 2] = F[:, 2, 2][col] * x2 + u[:, 2][col] + g[:, 2][col] * e
    return out


def _regularise(
    x_before: NDArray[np.float64],
    logw_before: NDArray[np.float64],
    x: NDArray[np.float64],
    runs: NDArray[np.bool_],
    scale: float,
    gens: list[np.random.Generator],
) -> NDArray[np.float64]:
    """The regularised PF's move after resampling: a Gaussian-kernel jitter.

    Musso, Oudjane & Le Gland (2001); Arulampalam et al. (2002), Algorithm 6. Every resampled
    particle gets ``scale * h_opt * L eps``, L the Cholesky factor of the weighted cloud's
    covariance before resampling and h_opt = (4 / (N (d + 2)))^(1 / (d + 4)) the optimal
    bandwidth of a Gaussian kernel.

    Why: resampling leaves copies of a few particles, and a process noise as small as this
    model's keeps the copies together, so the cloud collapses during the initial transient
    (sample impoverishment) and the filter diverges. The bandwidth shrinks with N, so the filter
    still converges to the exact answer as N grows. Only resampled runs are touched; each run
    draws from its own stream, so batching does not change the numbers.
    """
    N, d = x.shape[-2], x.shape[-1]
    h_opt = (4.0 / (N * (d + 2))) ** (1.0 / (d + 4))
    sel = np.flatnonzero(runs)
    cov = particle.weighted_cov(x_before[sel], logw_before[sel])
    # A cloud collapsed in some direction has a singular covariance: a floor keeps it factorable.
    floor = 1e-30 + 1e-12 * np.trace(cov, axis1=-2, axis2=-1)
    L = np.linalg.cholesky(cov + floor[:, None, None] * np.eye(d))
    x = x.copy()
    for i, s in enumerate(sel):
        x[s] += (scale * h_opt) * gens[s].standard_normal((N, d)) @ L[i].T
    return x


def _refuses(engine: str, opts: dict[str, Any]) -> str | None:
    """What the compiled engine cannot run (the numpy reference runs every option)."""
    return identification.kernel_refusal(opts) if engine == "numba" else None


def _factory(h: float, seeds: list, opts: dict[str, Any], engine: str) -> Filter:
    return NumbaPF(h, seeds, opts) if engine == "numba" else NumpyPF(h, seeds, opts)


def _series(z, h, seeds, opts, engine) -> TrackResult | None:
    return _series_numba(z, h, seeds, opts, engine) if engine == "numba" else None


ENTRIES = (
    Entry(
        "rls_pf",
        _factory,
        ("numba", "numpy"),
        (*identification.OPTIONS, *PF_OPTIONS),
        "the paper's method: identified (a, b) driving a bootstrap particle filter",
        series=_series,
        identifies=True,
        refuses=_refuses,
    ),
)
