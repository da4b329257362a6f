"""Eq. (11)-(13): a generic bootstrap particle filter with log-weights, ESS and resampling.

Cao & Guo's particle filter (Sec. 2) carries N particles x_k^j with weights w_k^j. Eq. (11)
updates the weights by the likelihood times the transition density over the proposal,

    w_k^j ∝ w_{k-1}^j p(z_k | x_k^j) p(x_k^j | x_{k-1}^j) / q(x_k^j | x_{k-1}^j, z_k).

With the prior as proposal, q = p(x_k | x_{k-1}) (the *bootstrap* filter, which is what this
module implements), the ratio cancels and eq. (11) reduces to

    w_k^j ∝ w_{k-1}^j p(z_k | x_k^j).

Eq. (12) normalises the weights to sum to one, and eq. (13) estimates the state by the weighted
mean sum_j w_k^j x_k^j (the paper calls it the "predicted state").

Weights are kept as log-weights and normalised with logsumexp, so that likelihoods far in the
tails never underflow to a 0/0 (as in Stone Soup, and N. Chopin's ``particles``). The effective
sample size ESS = 1 / sum_j w_j^2 decides when to resample, and resampling schemes are plain
functions chosen by name (:data:`SCHEMES`), each deterministic given its uniforms, so a caller can
draw the uniforms itself (per run, in blocks) and results do not depend on how runs are batched.

The module is generic: it moves particles with whatever transition it is handed and weighs them
with whatever log-likelihood it is handed; it knows nothing of the paper's (a, b).

Shapes: particles are (..., N, d), log-weights and weights (..., N), uniforms (..., N); leading
axes are independent runs and every function is vectorised over them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "SCHEMES",
    "BootstrapFilter",
    "Scheme",
    "ess",
    "get_scheme",
    "log_likelihood_update",
    "multinomial",
    "normalise_log_weights",
    "resample",
    "resample_if_needed",
    "residual",
    "stratified",
    "systematic",
    "weighted_cov",
    "weighted_mean",
]

Scheme: TypeAlias = Callable[[ArrayLike, ArrayLike], NDArray[np.intp]]
"""A resampling scheme: ``scheme(weights, u) -> indices``, deterministic given ``u``."""

# The largest double below 1. Positions are clipped to it: (u + N - 1) / N rounds to exactly 1.0
# when u is within N ulps of 1, and a position of 1.0 would select index N (filterpy raises
# IndexError there).
_BELOW_ONE = np.nextafter(1.0, 0.0)

# Rows at least this long are searched one np.searchsorted call per row, shorter ones by one
# batched merge (see _searchsorted_right); both give identical answers, this only sets speed.
_LOOP_MIN_N = 64


# --------------------------------------------------------------------------------------------
# Log-weights: eq. (11)-(12), ESS, eq. (13)
# --------------------------------------------------------------------------------------------


def normalise_log_weights(logw: ArrayLike) -> NDArray[np.float64]:
    """Eq. (12) in log space: normalise log-weights over the last axis with logsumexp.

    Returns ``logw - logsumexp(logw)``, computed as ``(logw - max) - log(sum(exp(logw - max)))``
    so that neither huge nor tiny log-weights overflow or underflow.

    Recovery rule: a run whose log-weights are all ``-inf`` (every particle's likelihood
    underflowed to zero, so eq. (12) would be 0/0) gets uniform weights ``-log(N)``: the update
    carries no usable information, and the particles are kept as equally likely. A run with some
    ``+inf`` log-weights shares its weight equally among those particles. So NaN never comes out.

    Parameters
    ----------
    logw : array_like, shape (..., N)
        Unnormalised log-weights; ``-inf`` (zero weight) and ``+inf`` are allowed.

    Returns
    -------
    ndarray, shape (..., N)
        Normalised log-weights: ``exp`` of each row sums to 1 up to rounding. Always finite
        or ``-inf``.

    Raises
    ------
    ValueError
        If ``logw`` contains NaN (a NaN likelihood is a bug upstream, not a zero weight) or has
        no particle axis.
    """
    logw = np.asarray(logw, dtype=np.float64)
    if logw.ndim == 0 or logw.shape[-1] == 0:
        raise ValueError("log-weights need a non-empty last (particle) axis")
    if np.isnan(logw).any():
        raise ValueError("log-weights contain NaN")
    n = logw.shape[-1]
    posinf = np.isposinf(logw)
    if posinf.any():
        # Infinite weights dominate every finite one: share the weight among them equally.
        logw = np.where(posinf.any(axis=-1, keepdims=True), np.where(posinf, 0.0, -np.inf), logw)
    peak = logw.max(axis=-1, keepdims=True)
    dead = np.isneginf(peak)  # every weight is zero: the recovery rule applies
    with np.errstate(over="ignore"):  # e.g. -1.7e308 - 1.7e308 = -inf: rightly zero weight
        shifted = logw - np.where(dead, 0.0, peak)  # max is 0, so the sum below is in [1, N]
    total = np.exp(shifted).sum(axis=-1, keepdims=True)
    out = shifted - np.log(np.where(dead, 1.0, total))
    return np.where(dead, -np.log(n), out)


def log_likelihood_update(logw: ArrayLike, loglik: ArrayLike) -> NDArray[np.float64]:
    """Eq. (11)-(12), bootstrap form: add the log-likelihood and renormalise.

    With the prior as proposal, eq. (11) is w_k ∝ w_{k-1} p(z_k | x_k), i.e.
    ``logw + loglik``; eq. (12) is then :func:`normalise_log_weights` (with its recovery rule
    when every particle's likelihood is zero).

    Parameters
    ----------
    logw : array_like, shape (..., N)
        Log-weights before the measurement (normalised or not).
    loglik : array_like, shape (..., N)
        ``log p(z_k | x_k^j)`` for each particle; broadcast against ``logw``.

    Returns
    -------
    ndarray, shape (..., N)
        Normalised log-weights after the measurement.
    """
    logw = np.asarray(logw, dtype=np.float64)
    loglik = np.asarray(loglik, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        # A particle of zero prior weight stays at zero weight even if loglik is +inf there
        # (-inf + inf would be NaN).
        summed = np.where(np.isneginf(logw), -np.inf, logw + loglik)
    return normalise_log_weights(summed)


def ess(logw: ArrayLike) -> NDArray[np.float64]:
    """Effective sample size ``1 / sum_j w_j^2`` of (possibly unnormalised) log-weights.

    It is N for uniform weights and 1 when one particle carries all the weight.

    Parameters
    ----------
    logw : array_like, shape (..., N)
        Log-weights; normalised here first.

    Returns
    -------
    ndarray, shape (...)
        The effective sample size of each run, in [1, N].
    """
    w = np.exp(normalise_log_weights(logw))
    return 1.0 / np.sum(w * w, axis=-1)


def weighted_mean(particles: ArrayLike, logw: ArrayLike) -> NDArray[np.float64]:
    """Eq. (13): the weighted mean ``sum_j w_j x^j`` (the paper's "predicted state").

    Parameters
    ----------
    particles : array_like, shape (..., N, d)
        Particle states.
    logw : array_like, shape (..., N)
        Log-weights; normalised here first.

    Returns
    -------
    ndarray, shape (..., d)
        The weighted mean of each run.
    """
    x = np.asarray(particles, dtype=np.float64)
    w = np.exp(normalise_log_weights(logw))
    return np.einsum("...n,...nd->...d", w, x)


def weighted_cov(particles: ArrayLike, logw: ArrayLike) -> NDArray[np.float64]:
    """Weighted covariance ``sum_j w_j (x^j - m)(x^j - m)^T`` about the eq. (13) mean m.

    This is the covariance of the weighted particle approximation of the posterior itself, so no
    small-sample correction is applied.

    Parameters
    ----------
    particles : array_like, shape (..., N, d)
        Particle states.
    logw : array_like, shape (..., N)
        Log-weights; normalised here first.

    Returns
    -------
    ndarray, shape (..., d, d)
        The weighted covariance of each run (symmetric positive semi-definite).
    """
    x = np.asarray(particles, dtype=np.float64)
    w = np.exp(normalise_log_weights(logw))
    centred = x - np.einsum("...n,...nd->...d", w, x)[..., None, :]
    # (centred * w)^T centred as a batched BLAS product; a three-operand einsum is far slower.
    return np.swapaxes(centred * w[..., None], -1, -2) @ centred


# --------------------------------------------------------------------------------------------
# Resampling schemes
# --------------------------------------------------------------------------------------------


def _broadcast(weights: ArrayLike, u: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Broadcast uniforms (..., N) (and weights, unless 1-D) to a common shape; check N."""
    w = np.asarray(weights, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    if w.ndim == 0 or u.ndim == 0 or w.shape[-1] != u.shape[-1] or w.shape[-1] == 0:
        raise ValueError(
            f"weights {w.shape} and uniforms {u.shape} need the same non-empty last axis N"
        )
    shape = np.broadcast_shapes(w.shape, u.shape)
    # One weight vector shared by many rows of uniforms stays 1-D: np.searchsorted handles it
    # directly, without the batched merge.
    if w.ndim > 1:
        w = np.broadcast_to(w, shape)
    return w, np.broadcast_to(u, shape)


def _cdf(weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cumulative weights along the last axis, ending at exactly 1.

    Dividing by the total (x / x is exactly 1 in IEEE arithmetic) keeps the cdf monotone when the
    weights sum to 1 only up to rounding, and gives trailing zero-weight particles the same value
    1.0 as the last positive one, so they can never be selected; the explicit clamp of the last
    entry is then belt and braces.
    """
    cdf = np.cumsum(weights, axis=-1)
    cdf = cdf / cdf[..., -1:]
    cdf[..., -1] = 1.0
    return cdf


def _searchsorted_right(
    cdf: NDArray[np.float64], pos: NDArray[np.float64], *, sorted_pos: bool = False
) -> NDArray[np.intp]:
    """Row-wise ``np.searchsorted(cdf, pos, side="right")`` over any leading axes, exactly.

    ``side="right"`` gives the first j with ``pos < cdf[j]``, the rule filterpy's loops use, and
    never selects a zero-weight particle (its cdf equals its predecessor's).

    ``np.searchsorted`` is 1-D only. Offsetting row r's cdf and positions by r and searching once
    would cost log2(rows) bits of every cdf entry, so batched results could differ from per-row
    ones for tiny weights; both paths here compare exactly the doubles a per-row call would:

    - short rows (N < ``_LOOP_MIN_N``): each row's cdf and (sorted) positions are merged with one
      stable ``argsort`` along the last axis. A position's sorted slot is the number of cdf
      entries before it (stability puts a cdf entry equal to a position first: ``side="right"``)
      plus its rank among the positions. Unsorted positions are sorted first and the answers put
      back in their order.
    - long rows: a loop of ``np.searchsorted`` over the rows. Measured here, from N of about 100
      its binary search (which reuses the previous answer for sorted keys) beats the merge sort,
      and the per-call overhead of the loop is then a small fraction of each call.
    """
    if cdf.ndim == 1:
        return np.searchsorted(cdf, pos, side="right").astype(np.intp, copy=False)
    n, m = cdf.shape[-1], pos.shape[-1]
    if n >= _LOOP_MIN_N:
        cdf_rows, pos_rows = cdf.reshape(-1, n), pos.reshape(-1, m)
        out = np.empty(pos_rows.shape, dtype=np.intp)
        for r in range(out.shape[0]):
            out[r] = np.searchsorted(cdf_rows[r], pos_rows[r], side="right")
        return out.reshape(pos.shape)
    if not sorted_pos:
        perm = np.argsort(pos, axis=-1, kind="stable")
        out = np.empty(pos.shape, dtype=np.intp)
        found = _searchsorted_right(cdf, np.take_along_axis(pos, perm, axis=-1), sorted_pos=True)
        np.put_along_axis(out, perm, found, axis=-1)
        return out
    order = np.argsort(np.concatenate([cdf, pos], axis=-1), axis=-1, kind="stable")
    slot = np.empty_like(order)  # the inverse permutation: where each entry was sorted to
    np.put_along_axis(slot, order, np.broadcast_to(np.arange(n + m), order.shape), axis=-1)
    return slot[..., n:] - np.arange(m)


def systematic(weights: ArrayLike, u: ArrayLike) -> NDArray[np.intp]:
    """Systematic resampling: one uniform, N evenly spaced positions ``(u_0 + j) / N``.

    Particle i gets ``floor(N w_i)`` or ``ceil(N w_i)`` offspring (up to rounding), usually the
    lowest variance of the four schemes (though not always below stratified). Identical to
    ``filterpy.monte_carlo.systematic_resample`` given ``random() = u[..., 0]``, except that it
    never raises IndexError when the weights sum to 1 only up to rounding.

    Parameters
    ----------
    weights : array_like, shape (..., N)
        Normalised weights (summing to 1 up to rounding).
    u : array_like, shape (..., N)
        Uniforms in [0, 1); only ``u[..., 0]`` is used (all schemes take the same shape).

    Returns
    -------
    ndarray of intp, shape (..., N)
        Sorted indices of the selected particles, each in [0, N).
    """
    w, u = _broadcast(weights, u)
    n = w.shape[-1]
    pos = np.minimum((u[..., :1] + np.arange(n)) / n, _BELOW_ONE)
    return _searchsorted_right(_cdf(w), pos, sorted_pos=True)


def stratified(weights: ArrayLike, u: ArrayLike) -> NDArray[np.intp]:
    """Stratified resampling: one uniform per stratum, positions ``(u_j + j) / N``.

    Particle i gets within one of ``floor(N w_i)`` .. ``ceil(N w_i)`` offspring (strictly
    ``|count - N w_i| < 2``). Identical to ``filterpy.monte_carlo.stratified_resample`` given
    ``random(N) = u``.

    Parameters
    ----------
    weights : array_like, shape (..., N)
        Normalised weights (summing to 1 up to rounding).
    u : array_like, shape (..., N)
        Uniforms in [0, 1), one per stratum.

    Returns
    -------
    ndarray of intp, shape (..., N)
        Sorted indices of the selected particles, each in [0, N).
    """
    w, u = _broadcast(weights, u)
    n = w.shape[-1]
    pos = np.minimum((u + np.arange(n)) / n, _BELOW_ONE)
    return _searchsorted_right(_cdf(w), pos, sorted_pos=True)


def multinomial(weights: ArrayLike, u: ArrayLike) -> NDArray[np.intp]:
    """Multinomial resampling: N independent draws by inverting the cdf at each ``u_j``.

    The uniforms are used in the order given (not sorted into order statistics), so the indices
    are not sorted; this is identical to ``filterpy.monte_carlo.multinomial_resample`` given
    ``random(N) = u`` (filterpy searches with ``side="left"``, which differs only when a uniform
    equals a cdf value exactly).

    Parameters
    ----------
    weights : array_like, shape (..., N)
        Normalised weights (summing to 1 up to rounding).
    u : array_like, shape (..., N)
        Uniforms in [0, 1), one per draw.

    Returns
    -------
    ndarray of intp, shape (..., N)
        Indices of the selected particles, each in [0, N), in the order of ``u``.
    """
    w, u = _broadcast(weights, u)
    return _searchsorted_right(_cdf(w), np.minimum(u, _BELOW_ONE))


def residual(weights: ArrayLike, u: ArrayLike) -> NDArray[np.intp]:
    """Residual resampling: ``floor(N w_i)`` deterministic copies, then multinomial on the rest.

    The R = N - sum_i floor(N w_i) remaining offspring are drawn by *multinomial* resampling (as
    filterpy and Liu & Chen, 1998, do) on the residual weights ``N w_i - floor(N w_i)``,
    normalised, using the first R uniforms of each row, ``u[..., :R]``. So every particle gets at
    least ``floor(N w_i)`` offspring. The output lists the deterministic copies first (sorted),
    then the R residual draws in the order of ``u``, as filterpy's does.

    filterpy 2.0.0's ``residual_resample`` takes ``weights - num_copies`` as the residual instead
    of ``N * weights - num_copies`` (filterpy issue #290), which makes its residual weights
    negative and its draws biased; the deterministic copies and the consumption of uniforms
    (``random(R)``) are the same as here.

    Parameters
    ----------
    weights : array_like, shape (..., N)
        Normalised weights (summing to 1 up to rounding).
    u : array_like, shape (..., N)
        Uniforms in [0, 1); the first R of each row are used.

    Returns
    -------
    ndarray of intp, shape (..., N)
        Indices of the selected particles, each in [0, N).
    """
    w, u = _broadcast(weights, u)
    n = w.shape[-1]
    scaled = n * w
    copies = np.floor(scaled)
    cum_copies = np.cumsum(copies, axis=-1)  # integer-valued doubles: exact
    n_copies = cum_copies[..., -1:]
    slots = np.broadcast_to(np.arange(n, dtype=np.float64), w.shape)  # output slot numbers
    # Slot s < n_copies holds particle i with cum_copies[i-1] <= s < cum_copies[i].
    deterministic = _searchsorted_right(cum_copies, slots, sorted_pos=True)
    rest = scaled - copies  # in [0, 1)
    # A row with no residual (every N w_i an integer) draws nothing; give it a harmless cdf.
    rest = np.where(n_copies >= n, 1.0, rest)
    drawn = _searchsorted_right(_cdf(rest), np.minimum(u, _BELOW_ONE))
    # Slot s >= n_copies holds residual draw number s - n_copies, which used u[..., s - n_copies].
    which_draw = np.clip(slots - n_copies, 0, n - 1).astype(np.intp)
    drawn = np.take_along_axis(drawn, np.broadcast_to(which_draw, drawn.shape), axis=-1)
    return np.where(slots < n_copies, deterministic, drawn)


SCHEMES: dict[str, Scheme] = {
    "systematic": systematic,
    "stratified": stratified,
    "residual": residual,
    "multinomial": multinomial,
}
"""The resampling schemes by name; each is ``scheme(weights, u) -> indices``."""


def get_scheme(name: str | Scheme) -> Scheme:
    """Look up a resampling scheme by name (a callable is returned unchanged).

    Parameters
    ----------
    name : str or callable
        One of the keys of :data:`SCHEMES`, or a scheme ``f(weights, u) -> indices``.

    Returns
    -------
    callable
        The scheme ``f(weights, u) -> indices``.

    Raises
    ------
    ValueError
        If ``name`` is not a known scheme.
    """
    if callable(name):
        return name
    try:
        return SCHEMES[name]
    except (KeyError, TypeError):
        choices = ", ".join(repr(k) for k in SCHEMES)
        raise ValueError(f"unknown resampling scheme {name!r}; choose one of {choices}") from None


def resample(
    weights: ArrayLike,
    scheme: str | Scheme = "systematic",
    rng: np.random.Generator | int | None = None,
) -> NDArray[np.intp]:
    """Resample indices with a named scheme, drawing the uniforms from ``rng``.

    Parameters
    ----------
    weights : array_like, shape (..., N)
        Normalised weights.
    scheme : str or callable, default "systematic"
        A key of :data:`SCHEMES` or a scheme callable.
    rng : numpy.random.Generator or int or None
        The Generator to draw from, or a seed for ``np.random.default_rng``. The global numpy
        RNG is never used.

    Returns
    -------
    ndarray of intp, shape (..., N)
        Indices of the selected particles.
    """
    fn = get_scheme(scheme)
    w = np.asarray(weights, dtype=np.float64)
    u = np.random.default_rng(rng).random(w.shape)
    return fn(w, u)


def resample_if_needed(
    particles: ArrayLike,
    logw: ArrayLike,
    u: ArrayLike,
    scheme: str | Scheme = "systematic",
    threshold: float = 0.5,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Resample the runs whose ESS has fallen below ``threshold * N``; leave the others.

    Parameters
    ----------
    particles : array_like, shape (..., N, d)
        Particle states.
    logw : array_like, shape (..., N)
        Log-weights (normalised here).
    u : array_like, shape (..., N)
        Uniforms in [0, 1) for the scheme, one row per run (rows of runs that are not
        resampled are ignored, so a caller can pre-draw them per run).
    scheme : str or callable, default "systematic"
        A key of :data:`SCHEMES` or a scheme callable.
    threshold : float, default 0.5
        ESS fraction in (0, 1]; a run is resampled when ``ESS < threshold * N``. 1.0 means
        always (uniform weights have ESS = N only up to rounding, so it is special-cased).

    Returns
    -------
    particles : ndarray, shape (..., N, d)
        The particles, gathered by the indices in resampled runs (a new array).
    logw : ndarray, shape (..., N)
        Normalised log-weights, reset to ``-log(N)`` in resampled runs.
    resampled : ndarray of bool, shape (...)
        Which runs were resampled.

    Raises
    ------
    ValueError
        If ``threshold`` is not in (0, 1] or the shapes disagree.
    """
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold!r}")
    fn = get_scheme(scheme)
    x = np.array(particles, dtype=np.float64)  # a copy: the caller's array is not modified
    logw = normalise_log_weights(logw)
    u = np.asarray(u, dtype=np.float64)
    if x.ndim < 2 or x.shape[:-1] != logw.shape or u.shape != logw.shape:
        raise ValueError(
            f"particles {x.shape} must be (..., N, d) with logw and u of shape (..., N); "
            f"got logw {logw.shape}, u {u.shape}"
        )
    n = logw.shape[-1]
    # threshold 1.0 means always: uniform weights have ESS = N only up to rounding.
    always = threshold >= 1.0
    mask = np.ones(logw.shape[:-1], dtype=bool) if always else ess(logw) < threshold * n
    if mask.any():
        # Boolean indexing stacks the runs to resample into one (M, N) batch, so the scheme
        # runs vectorised over exactly those runs.
        idx = fn(np.exp(logw[mask]), u[mask])
        x[mask] = np.take_along_axis(x[mask], idx[..., None], axis=-2)
        logw[mask] = -np.log(n)
    return x, logw, mask


# --------------------------------------------------------------------------------------------
# A small bootstrap filter composing the above
# --------------------------------------------------------------------------------------------


class BootstrapFilter:
    """A bootstrap particle filter over independent runs: predict, update (eq. 11-12), resample.

    It holds particles (..., N, d) and normalised log-weights (..., N). It knows no model: the
    caller hands :meth:`predict` a transition (which draws its own noise) and :meth:`update` the
    log-likelihood of each particle, and hands :meth:`resample` its uniforms.

    Parameters
    ----------
    particles : array_like, shape (..., N, d)
        Initial particles, drawn by the caller from the prior.
    logw : array_like, shape (..., N), optional
        Initial log-weights; uniform (the paper's 1/N) by default.
    scheme : str or callable, default "systematic"
        Resampling scheme, a key of :data:`SCHEMES` or a callable.
    threshold : float, default 0.5
        Resample a run when its ESS < ``threshold * N``; 1.0 resamples at every call.
    """

    def __init__(
        self,
        particles: ArrayLike,
        logw: ArrayLike | None = None,
        *,
        scheme: str | Scheme = "systematic",
        threshold: float = 0.5,
    ) -> None:
        self.particles = np.array(particles, dtype=np.float64)
        if self.particles.ndim < 2:
            raise ValueError(f"particles must be (..., N, d), got {self.particles.shape}")
        shape = self.particles.shape[:-1]
        if logw is None:
            self.logw = np.full(shape, -np.log(shape[-1]))
        else:
            self.logw = normalise_log_weights(np.broadcast_to(logw, shape))
        self.scheme = get_scheme(scheme)
        if not 0.0 < threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {threshold!r}")
        self.threshold = threshold

    @property
    def n_particles(self) -> int:
        """Number of particles N per run."""
        return self.particles.shape[-2]

    def predict(self, transition: Callable[[NDArray[np.float64]], ArrayLike]) -> None:
        """Move the particles: ``particles <- transition(particles)`` (the bootstrap proposal).

        Parameters
        ----------
        transition : callable
            Maps particles (..., N, d) to particles of the same shape, drawing its own noise.
        """
        moved = np.asarray(transition(self.particles), dtype=np.float64)
        if moved.shape != self.particles.shape:
            raise ValueError(
                f"transition changed the shape {self.particles.shape} -> {moved.shape}"
            )
        self.particles = moved

    def update(self, loglik: ArrayLike | Callable[[NDArray[np.float64]], ArrayLike]) -> None:
        """Eq. (11)-(12): weigh the particles by their likelihood and renormalise.

        Parameters
        ----------
        loglik : array_like of shape (..., N), or callable
            ``log p(z_k | x_k^j)`` per particle, or a function of the particles returning it.
        """
        values = loglik(self.particles) if callable(loglik) else loglik
        self.logw = log_likelihood_update(self.logw, values)

    def ess(self) -> NDArray[np.float64]:
        """Effective sample size of each run, shape (...)."""
        return ess(self.logw)

    def resample(self, u: ArrayLike) -> NDArray[np.bool_]:
        """Resample the runs whose ESS is below ``threshold * N``.

        Parameters
        ----------
        u : array_like, shape (..., N)
            Uniforms in [0, 1), drawn by the caller.

        Returns
        -------
        ndarray of bool, shape (...)
            Which runs were resampled.
        """
        self.particles, self.logw, mask = resample_if_needed(
            self.particles, self.logw, u, self.scheme, self.threshold
        )
        return mask

    def mean(self) -> NDArray[np.float64]:
        """Eq. (13): the weighted mean state of each run, shape (..., d)."""
        return weighted_mean(self.particles, self.logw)

    def cov(self) -> NDArray[np.float64]:
        """Weighted covariance of each run, shape (..., d, d)."""
        return weighted_cov(self.particles, self.logw)
