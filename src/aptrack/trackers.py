"""The trackers compared in Tab. 1, behind one interface: :func:`track`.

This is the one module that composes the paper's parts (Sec. 2, Fig. 1): the motion model of
eq. (2) (:mod:`aptrack.model`), its online identification by forgetting-factor least squares,
eq. (5)-(10) (:mod:`aptrack.identify`), and the particle filter of eq. (11)-(13)
(:mod:`aptrack.particle`).

Trackers (``method``):

``rls_pf``
    The paper's method. Each step the identified (a, b) set the particle filter's transition:
    x(k+1) = F(a) x(k) + g(a) (b + e_k), e_k ~ N(0, q/h) (DESIGN.md's process noise: n(t) held
    over the step, one normal draw per particle-step); the weights are the Gaussian measurement
    likelihood (bootstrap proposal, so eq. (11) reduces to w ∝ w p(z|x)).
``kalman``
    The baseline: a Kalman filter on eq. (2) with fixed (a, b), by default (0, 0), i.e. the
    constant-acceleration model with white jerk noise of the same PSD q. The batched numpy
    filter here runs every Monte Carlo run at once and is tested against filterpy's
    ``KalmanFilter`` (``engine="filterpy"`` runs filterpy itself, one run at a time).
``rls_kf``
    The same identification driving a Kalman filter: given (a, b) the model is linear-Gaussian
    and the Kalman filter is its exact filter, so ``rls_kf`` against ``rls_pf`` isolates what the
    particle filter brings, and ``rls_kf`` against ``kalman`` what the identification brings.

Every tracker starts from the same prior, N((z0, 0, 0), diag(prior_std^2)) with z0 the first
measurement (the hand-over from acquisition), and uses the same process noise and measurement
noise, built by the same functions from the same config keys. The output ``predicted`` is the
one-step-ahead prediction of the angle at each sample, made before that sample's measurement
arrives: where the terminal points. ``filtered`` is the posterior mean state (eq. 13).

Identification (``identify_from``, ``estimator``): the regressor rows of eq. (5)-(6) are
built from the last six samples of either the raw measurements (``"measurements"``, the paper's
literal reading) or the filter's own posterior-mean angles (``"filtered"``). A row that would use
a missing sample is skipped; before the first row (a, b) hold their prior ``rls_prior``. A
measurement farther than ``identify_gate`` predictive standard deviations from the filter's
prediction (sqrt(prediction variance + meas_std^2)) is not fed to the identification (it is
treated as missing there; the filter itself still weighs it): a validation gate, so that one
gross outlier cannot throw (a, b) off for the forgetting factor's whole memory. Rows are
divided by 8 h^3 (which leaves eq. (10)'s solution unchanged) so that the RLS works on
x''' = a x'' + b in units of rad/s^3, well scaled at any h. ``estimator="ls"`` is the paper's
weighted least squares (recursive, with forgetting); ``"iv"`` replaces it by instrumental
variables whose instrument is the regressor six samples earlier (disjoint from the current
stencil), which removes the errors-in-variables bias of raw samples in principle, at the cost of
variance. The (a, b) in use are bounded (``a_bounds``, ``b_bounds``): a is clipped into its
interval before it sets the transition, and b moved to its best value given that a.

Random numbers: run i of a batched call (leading axes flattened in C order) uses the i-th child
of ``np.random.SeedSequence(seed)``; a single-run call uses ``seed`` itself, so a batched call
and a single-run call given that child return the same numbers. Within a run, four streams
spawned from its seed draw the prior particles, the process noise (N normals at every step,
step 0's unused), the resampling uniforms (at each resampling event: one for systematic
resampling, N for the other schemes) and the regularisation jitter (N x 3 normals per event).

Engines: ``rls_pf`` runs on ``"numba"`` (:mod:`aptrack.fastpf`, the compiled kernel: one loop
per run, a few ns per particle-step) or ``"numpy"`` (the vectorised reference it is tested
against: same streams, same draws, outputs equal to rounding); the Kalman trackers on
``"numpy"`` (batched) or ``"filterpy"`` (the reference). ``"auto"`` picks the first of each.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import identify, model, particle

METHODS = ("rls_pf", "kalman", "rls_kf")
IDENTIFY_FROM = ("measurements", "filtered")
LIKELIHOODS = ("gaussian", "student_t")
#: Engines of each tracker, the default ("auto") first.
ENGINES = {
    "rls_pf": ("numba", "numpy"),
    "kalman": ("numpy", "filterpy"),
    "rls_kf": ("numpy", "filterpy"),
}
PF_ENGINES = ENGINES["rls_pf"]

#: Defaults of every tracker parameter; config/config.yaml's ``trackers`` section holds the same
#: values with their reasons (a test checks that they agree).
DEFAULTS: dict[str, Any] = {
    "meas_std": 2.0e-4,
    "process_noise": 1.0e-4,
    "process_noise_model": "held",
    "prior_std": (2.0e-4, 0.05, 0.01),
    "n_particles": 1000,
    "resampling": "systematic",
    "resample_threshold": 0.5,
    "forgetting": 0.99,
    "alpha": 1.0,
    "identify_from": "measurements",
    "estimator": "ls",
    "rls_prior": (0.0, 0.0),
    "rls_prior_std": (1.0, 0.01),
    "rls_windup_factor": 1.0,
    "a_bounds": (-20.0, 0.0),
    "b_bounds": None,
    "fixed_params": None,
    "kalman_params": (0.0, 0.0),
    "pf_process_noise": None,
    "regularisation": 1.0,
    "likelihood": "gaussian",
    "likelihood_df": 3.0,
    "identify_gate": 10.0,
}

# Draws per run are made in blocks of this many steps: fewer Generator calls, bounded memory.
_BLOCK_ELEMENTS = 1 << 21


@dataclass
class TrackResult:
    """What a tracker returns; leading axes are those of the measurements.

    Attributes
    ----------
    predicted : (..., T) one-step-ahead predicted angle, rad (where the terminal points).
    filtered : (..., T, 3) posterior mean state (angle, rate, acceleration).
    params : (..., T, 2) the (a, b) in use at each step (the prediction into step k used
        ``params[..., k, :]``), or None for a tracker that identifies nothing.
    info : diagnostics (e.g. the number of resampling events per run).
    """

    predicted: NDArray[np.float64]
    filtered: NDArray[np.float64]
    params: NDArray[np.float64] | None = None
    info: dict[str, Any] = field(default_factory=dict)


def _options(params: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(params) - set(DEFAULTS))
    if unknown:
        raise TypeError(f"unknown tracker parameter {unknown[0]!r}; known: {sorted(DEFAULTS)}")
    opts = {**DEFAULTS, **params}
    if opts["meas_std"] <= 0 or not np.isfinite(opts["meas_std"]):
        raise ValueError(f"meas_std must be positive, got {opts['meas_std']!r}")
    if opts["process_noise"] < 0 or not np.isfinite(opts["process_noise"]):
        raise ValueError(f"process_noise must be >= 0, got {opts['process_noise']!r}")
    if int(opts["n_particles"]) < 1:
        raise ValueError(f"n_particles must be >= 1, got {opts['n_particles']!r}")
    if opts["estimator"] not in ("ls", "iv"):
        raise ValueError(f"estimator must be 'ls' or 'iv', got {opts['estimator']!r}")
    if opts["likelihood"] not in LIKELIHOODS:
        raise ValueError(f"likelihood must be one of {LIKELIHOODS}, got {opts['likelihood']!r}")
    if not (np.isfinite(opts["likelihood_df"]) and opts["likelihood_df"] > 0):
        raise ValueError(f"likelihood_df must be positive, got {opts['likelihood_df']!r}")
    gate = opts["identify_gate"]
    if gate is not None and not (np.isfinite(gate) and gate > 0):
        raise ValueError(f"identify_gate must be positive or None, got {gate!r}")
    if opts["identify_from"] not in IDENTIFY_FROM:
        raise ValueError(
            f"identify_from must be one of {IDENTIFY_FROM}, got {opts['identify_from']!r}"
        )
    return opts


def _run_seeds(seed: Any, n_runs: int, batched: bool) -> list[np.random.SeedSequence]:
    """Per-run seed sequences: the seed itself for a single run, its children for a batch."""
    if isinstance(seed, np.random.Generator):
        return (
            seed.bit_generator.seed_seq.spawn(n_runs) if batched else [seed.bit_generator.seed_seq]
        )
    if isinstance(seed, np.random.SeedSequence):
        # A copy, so that spawning does not change the caller's sequence (spawn is stateful).
        root = np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key)
    else:
        root = np.random.SeedSequence(seed)
    return root.spawn(n_runs) if batched else [root]


def _first_finite(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """The first finite measurement of each run (0 where a run has none)."""
    finite = np.isfinite(z)
    first = np.argmax(finite, axis=-1)
    z0 = np.take_along_axis(z, first[:, None], axis=-1)[:, 0]
    return np.where(finite.any(axis=-1), z0, 0.0)


def prior(z: NDArray[np.float64], prior_std: Sequence[float]) -> tuple[NDArray, NDArray]:
    """The common initial state: mean (z0, 0, 0) and covariance diag(prior_std^2).

    Parameters
    ----------
    z : (S, T) measurements of S runs.
    prior_std : (3,) standard deviations of angle (rad), rate (rad/s), acceleration (rad/s^2).

    Returns
    -------
    mean : (S, 3), cov : (S, 3, 3)
    """
    std = np.asarray(prior_std, dtype=float)
    mean = np.zeros((z.shape[0], 3))
    mean[:, 0] = _first_finite(z)
    cov = np.broadcast_to(np.diag(std**2), (z.shape[0], 3, 3)).copy()
    return mean, cov


def transition(
    a: ArrayLike, b: ArrayLike, h: float, q: float, kind: str = "held"
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Eq. (2) over one step for every tracker: (F, u, g, Q).

    x(k+1) = F x(k) + u + w, u = g b, w ~ N(0, Q); with ``kind="held"`` (the default) Q = (q/h)
    g g^T is the noise n(t) held over the step, entering exactly like b; ``"exact"`` is the
    full-rank integral of white n(t) (Kalman filters only: the PF draws the rank-one form).
    """
    F, u = model.discretize(a, b, h)
    g = model.noise_gain(a, h)
    Q = model.process_noise_cov(a, h, q, kind=kind)
    return F, u, g, Q


def track(
    z: ArrayLike, h: float, method: str, *, seed: Any = 0, engine: str = "auto", **params: Any
) -> TrackResult:
    """Track one angle series (or a batch of them) with one of the trackers.

    Parameters
    ----------
    z : array_like, shape (..., T)
        Measured angle, rad; leading axes are independent runs. NaN marks a missing sample:
        the tracker predicts through it.
    h : float
        Sampling period, s.
    method : {"rls_pf", "kalman", "rls_kf"}
        The tracker (see the module docstring).
    seed : int, SeedSequence or Generator
        Root of the random streams (see the module docstring); Kalman trackers draw nothing.
    engine : {"auto", "numba", "numpy", "filterpy"}
        How the tracker is computed (:data:`ENGINES`): ``rls_pf`` on ``"numba"`` (the compiled
        kernel, the default) or ``"numpy"`` (the reference); the Kalman trackers on ``"numpy"``
        (batched, the default) or ``"filterpy"`` (filterpy's ``KalmanFilter``, one run at a
        time: the reference).
    **params
        Tracker parameters, named as in config.yaml's ``trackers`` section; defaults in
        :data:`DEFAULTS`.

    Returns
    -------
    TrackResult
    """
    if method not in METHODS:
        raise ValueError(f"unknown tracker {method!r}; choose one of {METHODS}")
    if engine == "auto":
        engine = ENGINES[method][0]
    if engine not in ENGINES[method]:
        raise ValueError(
            f"engine {engine!r} does not run {method!r}; choose from {ENGINES[method]}"
        )
    opts = _options(params)
    z = np.asarray(z, dtype=float)
    if z.ndim == 0 or z.shape[-1] < 1:
        raise ValueError("z must have a time axis of length >= 1")
    if not np.all(np.isfinite(z) | np.isnan(z)):
        raise ValueError("z holds an infinite value; missing samples are NaN")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be positive, got {h!r}")
    lead, T = z.shape[:-1], z.shape[-1]
    z2 = z.reshape(-1, T)
    if method == "rls_pf":
        pf = _rls_pf_numba if engine == "numba" else _rls_pf
        out = pf(z2, h, seed, batched=z.ndim > 1, **opts)
    elif engine == "filterpy":
        out = _kalman_filterpy(z2, h, identify=method == "rls_kf", **opts)
    else:
        out = _kalman(z2, h, identify=method == "rls_kf", **opts)
    return TrackResult(
        out.predicted.reshape(*lead, T),
        out.filtered.reshape(*lead, T, 3),
        None if out.params is None else out.params.reshape(*lead, T, 2),
        {k: (v.reshape(lead) if isinstance(v, np.ndarray) else v) for k, v in out.info.items()},
    )


class _Identifier:
    """The paper's coupling (Fig. 1): identified (a, b) handed to the transition.

    Eq. (5)-(6) rows are built from the feed, eq. (10) is solved by RLS, in lockstep with a
    filter over S runs.
    """

    def __init__(self, S: int, h: float, opts: dict[str, Any], active: bool):
        self.h = h
        self.active = active
        # Six samples make a row; the IV instrument is the row's lambda six samples earlier.
        self.window = np.full((S, 12), np.nan)
        self.iv = opts["estimator"] == "iv"
        prior_cov = rls_prior_cov(opts["rls_prior_std"], opts["meas_std"], h)
        estimator = identify.ForgettingIV if self.iv else identify.ForgettingRLS
        self.rls = estimator(
            opts["forgetting"],
            prior=opts["rls_prior"],
            prior_cov=prior_cov,
            # The guard caps every eigenvalue of P at this multiple of the prior's largest.
            max_cov=opts["rls_windup_factor"] * float(np.max(np.diag(prior_cov))),
            shape=(S,),
        )
        fixed = opts["fixed_params"]
        base = opts["rls_prior"] if active else fixed
        self.theta = np.broadcast_to(np.asarray(base, dtype=float), (S, 2)).copy()
        self.a_bounds = opts["a_bounds"]
        self.b_bounds = opts["b_bounds"]
        self.scale = 1.0 / (8.0 * h**3)

    def feed(self, sample: NDArray[np.float64]) -> None:
        """Take in the newest feed sample of every run and update (a, b)."""
        if not self.active:
            return
        self.window = np.roll(self.window, -1, axis=1)
        self.window[:, -1] = sample
        phi, lam = identify.regressor_row(self.window[:, 6:], self.h)
        # Rows that use a missing sample are NaN and skipped by the RLS.
        if self.iv:
            _, zeta = identify.regressor_row(self.window[:, :6], self.h)
            self.theta = self.rls.update(phi * self.scale, lam * self.scale, zeta * self.scale)
        else:
            self.theta = self.rls.update(phi * self.scale, lam * self.scale)

    def params(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The (a, b) that set the next transition, within the bounds.

        Where the estimate of a lies outside ``a_bounds``, a is put on the bound and b moved to
        the best b given that a: the RLS cost is the quadratic (v - theta)^T P^-1 (v - theta), so
        b = theta_b + (P_ab / P_aa) (a - theta_a). Clipping a alone would keep a b fitted
        together with the rejected a. (With instrumental variables P is not a covariance and the
        same correction is only an approximation.)
        """
        a, b = self.theta[:, 0], self.theta[:, 1]
        if self.active and self.a_bounds is not None:
            clipped = np.clip(a, *self.a_bounds)
            P = self.rls.P
            b = b + P[:, 0, 1] / P[:, 0, 0] * (clipped - a)
            a = clipped
        if self.active and self.b_bounds is not None:
            b = np.clip(b, *self.b_bounds)
        return a, b


def rls_prior_cov(prior_std: Sequence[float], meas_std: float, h: float) -> NDArray:
    """The RLS prior covariance P0 in the units of its rows, from a prior std of (a, b).

    RLS's P is the parameter covariance divided by the residual variance. With rows divided by
    8 h^3, the residual of a row built from raw samples with white noise of std ``meas_std`` has
    variance 118 meas_std^2 / (8 h^3)^2 (the Phi stencil's gain on white noise is sqrt(118)), so
    a prior std (s_a, s_b) of (a, b) is P0 = diag(s_a^2, s_b^2) / that variance.
    """
    residual_var = 118.0 * meas_std**2 / (8.0 * h**3) ** 2
    return np.diag(np.asarray(prior_std, dtype=float) ** 2) / residual_var


def _identifier(S: int, h: float, opts: dict[str, Any], identify_on: bool) -> _Identifier:
    active = identify_on and opts["fixed_params"] is None
    if not identify_on and opts["fixed_params"] is None:
        opts = {**opts, "fixed_params": opts["kalman_params"]}
    return _Identifier(S, h, opts, active)


def _rls_pf(
    z: NDArray[np.float64], h: float, seed: Any, *, batched: bool, **opts: Any
) -> TrackResult:
    S, T = z.shape
    N = int(opts["n_particles"])
    q = opts["process_noise"] if opts["pf_process_noise"] is None else opts["pf_process_noise"]
    sigma = float(opts["meas_std"])
    streams, x = _pf_setup(z, seed, batched, opts)
    logw = np.full((S, N), -np.log(N))
    ident = _identifier(S, h, opts, identify_on=True)
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, 3))
    used = np.empty((S, T, 2))
    resamples = np.zeros(S, dtype=np.int64)
    block = max(1, min(T, _BLOCK_ELEMENTS // max(1, S * N)))
    noise_scale = np.sqrt(q / h)
    # Systematic resampling needs one uniform; the others one per particle.
    n_uniforms = 1 if opts["resampling"] == "systematic" else N
    for k in range(T):
        if k % block == 0:
            n = min(block, T - k)
            noise = np.stack([g[1].standard_normal((n, N)) for g in streams], axis=1)
        a, b = ident.params()
        used[:, k, 0], used[:, k, 1] = a, b
        if k > 0:
            F, u, g, _ = transition(a, b, h, 0.0)
            e = noise[k % block] * noise_scale
            x = _propagate(x, F, u, g, e)
        # logw is normalised at every point of the loop: the weights are its exponential.
        w = np.exp(logw)
        predicted[:, k] = np.einsum("sn,sn->s", w, x[..., 0])
        spread = np.einsum("sn,sn->s", w, (x[..., 0] - predicted[:, k, None]) ** 2)
        zk = z[:, k]
        seen = np.isfinite(zk)
        if seen.any():
            loglik = log_likelihood(
                np.where(seen, zk, 0.0)[:, None] - x[..., 0],
                sigma,
                opts["likelihood"],
                opts["likelihood_df"],
            )
            logw = np.where(seen[:, None], particle.log_likelihood_update(logw, loglik), logw)
        w = np.exp(logw)
        # A batched BLAS product: several times faster than the equivalent einsum here.
        filtered[:, k] = (w[:, None, :] @ x)[:, 0]
        x_before, logw_before = x, logw
        threshold = opts["resample_threshold"]
        due = np.ones(S, dtype=bool) if threshold >= 1.0 else particle.ess(logw) < threshold * N
        uniforms = np.zeros((S, N))
        for s in np.flatnonzero(due):
            uniforms[s, :n_uniforms] = streams[s][2].random(n_uniforms)
        x, logw, did = particle.resample_if_needed(
            x, logw, uniforms, opts["resampling"], threshold
        )
        resamples += did
        if opts["regularisation"] > 0 and did.any():
            x = _regularise(
                x_before, logw_before, x, did, opts["regularisation"], [g[3] for g in streams]
            )
        if opts["identify_from"] == "measurements":
            fed = _gate(zk, predicted[:, k], spread + sigma**2, opts["identify_gate"])
        else:
            fed = filtered[:, k, 0]
        ident.feed(fed)
    return TrackResult(predicted, filtered, used, {"resamples": resamples})


def _gate(z: NDArray, prediction: NDArray, variance: NDArray, gate: float | None) -> NDArray:
    """The measurements within ``gate`` predictive standard deviations; NaN elsewhere."""
    if gate is None:
        return z
    with np.errstate(invalid="ignore", over="ignore"):
        inside = np.abs(z - prediction) <= gate * np.sqrt(variance)
    return np.where(inside, z, np.nan)


def log_likelihood(
    residual: ArrayLike, sigma: float, kind: str = "gaussian", df: float = 3.0
) -> NDArray[np.float64]:
    """The PF's log-likelihood log p(z | x), up to a constant, of the residual r = z - x_angle.

    ``"gaussian"``: -r^2 / (2 sigma^2), the sensor model. ``"student_t"``: the Student-t density
    with ``df`` degrees of freedom and scale sigma, -(df + 1)/2 log(1 + r^2 / (df sigma^2)): its
    tails fall like |r|^-(df + 1) instead of exp(-r^2), so one outlier cannot put all the weight
    on the particles nearest to it (the robust likelihood of issue 6; the Kalman filters have
    no such option). An absurd residual overflows to -inf for every particle: the weights then
    recover to uniform (particle.normalise_log_weights) and the PF coasts.
    """
    d = np.asarray(residual, dtype=float) / sigma
    with np.errstate(over="ignore"):
        if kind == "gaussian":
            return -0.5 * d**2
        if kind == "student_t":
            return -0.5 * (df + 1.0) * np.log1p(d**2 / df)
    raise ValueError(f"likelihood must be one of {LIKELIHOODS}, got {kind!r}")


def _pf_setup(z: NDArray[np.float64], seed: Any, batched: bool, opts: dict[str, Any]):
    """The per-run streams and the prior particles, common to both engines."""
    S = z.shape[0]
    N = int(opts["n_particles"])
    seeds = _run_seeds(seed, S, batched)
    # SFC64: numpy's fastest bit generator (PractRand-clean), simple enough for the compiled
    # kernel to run inline on the same state (aptrack.fastpf).
    streams = [[np.random.Generator(np.random.SFC64(s)) for s in ss.spawn(4)] for ss in seeds]
    mean0, cov0 = prior(z, opts["prior_std"])
    chol = np.linalg.cholesky(cov0)
    x = mean0[:, None, :] + np.einsum(
        "sij,snj->sni", chol, np.stack([g[0].standard_normal((N, 3)) for g in streams])
    )
    return streams, x


def _rls_pf_numba(
    z: NDArray[np.float64], h: float, seed: Any, *, batched: bool, **opts: Any
) -> TrackResult:
    """rls_pf on the compiled kernel (aptrack.fastpf), one run at a time."""
    from . import fastpf

    S, T = z.shape
    q = opts["process_noise"] if opts["pf_process_noise"] is None else opts["pf_process_noise"]
    streams, x = _pf_setup(z, seed, batched, opts)
    ident = _identifier(S, h, opts, identify_on=True)
    prior_cov = rls_prior_cov(opts["rls_prior_std"], opts["meas_std"], h)
    fixed = np.asarray(ident.theta[0] if not ident.active else (0.0, 0.0), dtype=float)
    a_lo, a_hi = opts["a_bounds"] if opts["a_bounds"] is not None else (-np.inf, np.inf)
    b_lo, b_hi = opts["b_bounds"] if opts["b_bounds"] is not None else (-np.inf, np.inf)
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, 3))
    used = np.empty((S, T, 2))
    resamples = np.zeros(S, dtype=np.int64)
    fallbacks = np.zeros(S, dtype=np.int64)
    for s in range(S):
        resamples[s], fallbacks[s] = fastpf.run(
            np.ascontiguousarray(z[s]),
            float(h),
            np.ascontiguousarray(x[s]),
            fastpf.sfc64_state(streams[s][1]),
            fastpf.sfc64_state(streams[s][2]),
            fastpf.sfc64_state(streams[s][3]),
            float(np.sqrt(q / h)),
            float(opts["meas_std"]),
            fastpf.LIKELIHOOD_CODES[opts["likelihood"]],
            float(opts["likelihood_df"]),
            fastpf.SCHEME_CODES[opts["resampling"]],
            float(opts["resample_threshold"]),
            float(opts["regularisation"]),
            bool(ident.active),
            float(fixed[0]),
            float(fixed[1]),
            np.asarray(opts["rls_prior"], dtype=float),
            np.ascontiguousarray(prior_cov, dtype=float),
            float(opts["forgetting"]),
            -1.0 if ident.rls.max_cov is None else float(ident.rls.max_cov),  # -1: no guard
            opts["estimator"] == "iv",
            opts["identify_from"] == "filtered",
            np.inf if opts["identify_gate"] is None else float(opts["identify_gate"]),
            float(a_lo),
            float(a_hi),
            float(b_lo),
            float(b_hi),
            fastpf.PHI_COEFFICIENTS,
            predicted[s],
            filtered[s],
            used[s],
        )
    return TrackResult(
        predicted, filtered, used, {"resamples": resamples, "log_fallbacks": fallbacks}
    )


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


def _kalman(z: NDArray[np.float64], h: float, *, identify: bool, **opts: Any) -> TrackResult:
    """A Kalman filter on eq. (2), batched over runs.

    The equations of filterpy's KalmanFilter (predict x = F x + B u, P = F P F' + Q; update in
    the Joseph form), written out because filterpy's filter is one run at a time and the Monte
    Carlo runs hundreds; ``engine="filterpy"`` is the reference it is tested against.
    """
    S, T = z.shape
    q = opts["process_noise"]
    R = float(opts["meas_std"]) ** 2
    m, P = prior(z, opts["prior_std"])
    ident = _identifier(S, h, opts, identify_on=identify)
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, 3))
    used = np.empty((S, T, 2))
    eye = np.eye(3)
    fixed_model = None
    if not ident.active:
        a, b = ident.params()
        fixed_model = transition(a, b, h, q, opts["process_noise_model"])
    a_cached = None
    for k in range(T):
        a, b = ident.params()
        used[:, k, 0], used[:, k, 1] = a, b
        if k > 0:
            if fixed_model:
                F, u, _, Q = fixed_model
            else:
                # The identified a sits on its bound for long stretches: F, g and Q depend on a
                # only, so they are rebuilt only when it moves (u = g b is model.discretize's).
                if a_cached is None or not np.array_equal(a, a_cached):
                    F, _, g, Q = transition(a, b, h, q, opts["process_noise_model"])
                    a_cached = a.copy()
                u = g * b[..., None]
            m = np.einsum("sij,sj->si", F, m) + u
            # Stacked matmul: half the time of the equivalent three-operand einsum here.
            P = F @ P @ np.swapaxes(F, -1, -2) + Q
        predicted[:, k] = m[:, 0]
        zk = z[:, k]
        seen = np.isfinite(zk)
        innov_var = P[:, 0, 0] + R
        fed = _gate(zk, m[:, 0], innov_var, opts["identify_gate"])
        if seen.any():
            K = P[:, :, 0] / innov_var[:, None]
            innov = np.where(seen, zk, 0.0) - m[:, 0]
            m_new = m + K * innov[:, None]
            IKH = eye - K[:, :, None] * eye[0][None, None, :]
            P_new = IKH @ P @ np.swapaxes(IKH, -1, -2) + R * K[:, :, None] * K[:, None, :]
            m = np.where(seen[:, None], m_new, m)
            P = np.where(seen[:, None, None], P_new, P)
        filtered[:, k] = m
        ident.feed(fed if opts["identify_from"] == "measurements" else m[:, 0])
    return TrackResult(predicted, filtered, used if identify else None)


def _kalman_filterpy(
    z: NDArray[np.float64], h: float, *, identify: bool, **opts: Any
) -> TrackResult:
    """The same filter on filterpy's KalmanFilter, one run at a time: the reference."""
    from filterpy.kalman import KalmanFilter

    S, T = z.shape
    q = opts["process_noise"]
    m0, P0 = prior(z, opts["prior_std"])
    ident = _identifier(S, h, opts, identify_on=identify)
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, 3))
    used = np.empty((S, T, 2))
    filters = []
    innov_var = np.empty(S)
    for s in range(S):
        kf = KalmanFilter(dim_x=3, dim_z=1)
        kf.x = m0[s].reshape(3, 1)
        kf.P = P0[s].copy()
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R = np.array([[float(opts["meas_std"]) ** 2]])
        filters.append(kf)
    for k in range(T):
        a, b = ident.params()
        used[:, k, 0], used[:, k, 1] = a, b
        F, _, g, Q = transition(a, b, h, q, opts["process_noise_model"])
        for s, kf in enumerate(filters):
            if k > 0:
                kf.predict(u=np.array([[b[s]]]), B=g[s].reshape(3, 1), F=F[s], Q=Q[s])
            predicted[s, k] = kf.x[0, 0]
            innov_var[s] = kf.P[0, 0] + kf.R[0, 0]
            kf.update(None if np.isnan(z[s, k]) else np.array([[z[s, k]]]))
            filtered[s, k] = kf.x[:, 0]
        if opts["identify_from"] == "measurements":
            fed = _gate(z[:, k], predicted[:, k], innov_var, opts["identify_gate"])
        else:
            fed = filtered[:, k, 0]
        ident.feed(fed)
    return TrackResult(predicted, filtered, used if identify else None)
