"""What every tracker shares: typed options, the registry entry, the hand-over and the step loop.

A tracker is a filter over S independent runs with one per-step interface (filterpy's
``predict``/``update``): a new filter holds no estimate; its first ``update(z)`` with a finite
z is the hand-over from acquisition, prior N((z, 0, 0), diag(prior_std^2)) followed by the
update with that z; then per frame ``predict()`` (advance one frame h, return the predicted
angle) and ``update(z)`` (NaN: no measurement, coast). A run whose measurements begin with NaN
is not handed over until its first finite one: until then its prediction and state are NaN and
it draws no random numbers, so its numbers from the hand-over on are those of the same run
started there. :func:`track` is this loop over a whole series.

Options are declared once (:class:`Option`: name, default, JSON Schema, unit, reason); the
config's schema of the ``trackers`` section and the variants' method names follow from the
declarations (``python -m aptrack schema`` writes ``config/trackers.schema.yaml``; a test checks
that it agrees). Each tracker takes the shared options and those its entry declares; a call that
sets any other option is refused in one line.

The process noise of the third-order models (eq. 2): n(t) held constant over each step, as the
paper's own discretization does, so that x(k+1) = F x(k) + g (b + e_k) with e_k ~ N(0, q/h):
rank one, one normal draw per particle-step (``process_noise_model: held``); ``exact`` is the
full-rank integral of white n(t), for the Kalman filters. :func:`transition` builds it for all.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import model
from ..rng import Seed, root, run_seeds


@dataclass(frozen=True)
class Option:
    """One tracker option: its name as in config.yaml, default, allowed values, unit, reason.

    ``schema`` is a JSON Schema of the values (the config's check and the API's); ``tunable``
    options may be ``tuned`` in a variant (chosen by the tuning rule).
    """

    name: str
    default: Any
    schema: dict
    unit: str
    reason: str
    tunable: bool = False

    @cached_property
    def validator(self) -> Any:
        """The schema's validator, built once.

        ``jsonschema.validate`` checks the schema itself on every call, which cost the jobs
        seconds (every track call checks its options).
        """
        import jsonschema

        return jsonschema.Draft202012Validator(self.schema)


def _positive() -> dict:
    return {"type": "number", "exclusiveMinimum": 0}


def _pair() -> dict:
    return {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}


def _nullable(schema: dict) -> dict:
    return {"oneOf": [{"type": "null"}, schema]}


#: Options every tracker takes: the sensor, the process noise, the prior of the hand-over, and the
#: innovation gate with its re-initiation.
SHARED = (
    Option("meas_std", 2.0e-4, _positive(), "rad", "measurement noise std the tracker assumes"),
    Option(
        "process_noise",
        1.0e-4,
        {"type": "number", "minimum": 0},
        "rad^2/s^5",
        "PSD q of the jerk noise n(t) of the third-order model (eq. 2)",
        tunable=True,
    ),
    Option(
        "process_noise_model",
        "held",
        {"enum": ["held", "exact"]},
        "",
        "n(t) held over each step (rank one, as eq. 3 discretises) or the exact integral",
    ),
    Option(
        "prior_std",
        (2.0e-4, 0.05, 0.01),
        {"type": "array", "items": _positive(), "minItems": 3, "maxItems": 3},
        "rad, rad/s, rad/s^2",
        "std of the hand-over prior about (first measurement, 0, 0)",
    ),
    Option(
        "innovation_gate",
        10.0,
        _nullable(_positive()),
        "predictive std",
        "a measurement this far from the prediction is not used (the filter coasts); null: none",
    ),
    Option(
        "reacquire_after",
        5,
        _nullable({"type": "integer", "minimum": 1}),
        "frames",
        "that many gated measurements in a row re-initialise the filter on them; null: never",
    ),
)


@dataclass(frozen=True)
class Entry:
    """A tracker of the registry: its factory, engines (default first) and own options.

    ``factory(h, seeds, opts, engine)`` returns a :class:`Filter` over ``len(seeds)`` runs;
    ``series`` (optional) runs a whole (S, T) series faster than stepping, with the same
    numbers: ``series(z, h, seeds, opts, engine) -> TrackResult``.
    """

    name: str
    factory: Callable[..., Filter]
    engines: tuple[str, ...]
    options: tuple[Option, ...]
    summary: str
    series: Callable[..., TrackResult] | None = None
    n_state: int = 3
    identifies: bool = False
    #: Driven by the truth (the closed loop's oracle), not by measurements.
    needs_truth: bool = False
    #: ``refuses(engine, opts)``: why ``engine`` cannot run these options (one line), or None.
    #: ``engine="auto"`` picks the first engine that does not refuse them.
    refuses: Callable[[str, dict], str | None] | None = None

    def all_options(self) -> dict[str, Option]:
        """The shared options and the entry's own, by name."""
        return {o.name: o for o in (*SHARED, *self.options)}

    def select(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The part of ``params`` (say, the config's flat ``trackers`` section) it declares."""
        declared = self.all_options()
        return {k: v for k, v in params.items() if k in declared}


def _no_nan(value: Any) -> bool:
    # inf is allowed: for a limit or a gate it means none, as in the config's null.
    if isinstance(value, float):
        return not math.isnan(value)
    if isinstance(value, list | tuple):
        return all(_no_nan(v) for v in value)
    return True


def _schema_error(option: Option, value: Any) -> str | None:
    """The message of the value's best-matching schema error, or None if the value is valid."""
    import jsonschema

    err = jsonschema.exceptions.best_match(option.validator.iter_errors(value))
    return None if err is None else err.message


def resolve_options(entry: Entry, params: Mapping[str, Any]) -> dict[str, Any]:
    """The entry's options: defaults overridden by ``params``, each checked against its schema.

    Raises
    ------
    TypeError
        For an option the tracker does not declare.
    ValueError
        For a value outside the option's schema, or NaN, naming the option.
    """
    declared = entry.all_options()
    unknown = sorted(set(params) - set(declared))
    if unknown:
        raise TypeError(
            f"{unknown[0]!r} is not an option of tracker {entry.name!r}; "
            f"its options: {sorted(declared)}"
        )
    opts = {name: o.default for name, o in declared.items()}
    for name, value in params.items():
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        if not _no_nan(value):
            raise ValueError(f"{name}: NaN is not a value")
        err = _schema_error(declared[name], list(value) if isinstance(value, tuple) else value)
        if err is not None:
            raise ValueError(f"{name}: {err}")
        opts[name] = value
    return opts


@dataclass
class TrackResult:
    """What a tracker returns; leading axes are those of the measurements.

    Attributes
    ----------
    predicted : (..., T) one-step-ahead predicted angle, rad (where the terminal points); NaN
        before a run's hand-over (its first finite measurement).
    filtered : (..., T, n_state) posterior mean state (angle, rate, acceleration, ...).
    params : (..., T, 2) the (a, b) in use at each step (the prediction into step k used
        ``params[..., k, :]``), or None for a tracker that identifies nothing.
    info : diagnostics (e.g. the number of resampling events per run).
    """

    predicted: NDArray[np.float64]
    filtered: NDArray[np.float64]
    params: NDArray[np.float64] | None = None
    info: dict[str, Any] = field(default_factory=dict)


class Filter(ABC):
    """The per-step interface over S runs; a tracker family implements the underscored steps.

    Subclasses implement ``_handover(new, z)`` (set the prior of the runs flagged ``new``,
    centred on their z, and make the hand-over frame's prediction), ``_predict()`` (advance the
    live runs one frame; sets ``self.prediction``), ``_update(z)`` (the live runs' update),
    ``_mean()`` and ``_extrapolate(dt)``; and set ``self._used`` (S, 2) where they identify.
    """

    n_state = 3

    def __init__(self, h: float, runs: int):
        self.h = float(h)
        self.runs = int(runs)
        #: Runs handed over already.
        self.live = np.zeros(self.runs, dtype=bool)
        self._all_live = False
        #: The latest predicted angle of every run (NaN before its hand-over).
        self.prediction = np.full(self.runs, np.nan)
        self._used: NDArray[np.float64] | None = None

    def update(self, z: ArrayLike) -> None:
        """Take in one frame's measurements, shape (runs,); NaN: none (the run coasts).

        A run's first finite measurement is its hand-over.
        """
        self._update(self._receive(z))

    def _receive(self, z: ArrayLike) -> NDArray[np.float64]:
        """One frame's measurements checked, and the runs they hand over initialised."""
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self.runs,):
            raise ValueError(f"z must have shape ({self.runs},), got {z.shape}")
        finite = np.isfinite(z)
        # The checks in as few numpy calls as the usual frame allows (all finite, all live):
        # the closed loop makes them every frame, each slow after the kernel's sweep.
        if not finite.all() and np.isinf(z).any():
            raise ValueError("z holds an infinite value; missing samples are NaN")
        if not self._all_live:
            new = ~self.live & finite
            if new.any():
                self._handover(new, z)
                self.live |= new
                self._all_live = bool(self.live.all())
        return z

    def predict(self) -> NDArray[np.float64]:
        """Advance every handed-over run one frame; return its predicted angle (runs,), new."""
        self._predict()
        return self.prediction.copy()

    @property
    def mean(self) -> NDArray[np.float64]:
        """(runs, n_state) current mean state; NaN for runs not handed over yet."""
        return self._mean()

    @property
    def params(self) -> NDArray[np.float64] | None:
        """(runs, 2) the (a, b) the latest prediction used, or None if nothing is identified."""
        return None if self._used is None else self._used.copy()

    def extrapolate(self, dt: float) -> NDArray[np.float64]:
        """The mean carried ``dt`` s ahead by the tracker's own model; the filter is unchanged."""
        return self._extrapolate(float(dt))

    def restart(self, runs: ArrayLike) -> None:
        """Forget the state of the runs flagged in ``runs`` (runs,): a new hand-over follows.

        Their next finite z is a hand-over as the first was: the prior about it, then its update.

        What a filter has identified ((a, b) and its regressors) is kept: it describes the
        target's motion, not where the track went wrong (a joint PF, whose (a, b) are
        particles of its state, redraws them with it). The two-stage sensor's re-initialised
        hand-back (:mod:`aptrack.twostage`) calls it when the fine camera regains the spot.
        """
        runs = np.asarray(runs, dtype=bool).reshape(-1) & self.live
        if runs.any():
            self._restart(runs)
            self.live = self.live & ~runs
            self._all_live = False

    def _restart(self, runs: NDArray[np.bool_]) -> None:  # noqa: B027 (a hook, not abstract)
        """Reset what the hand-over does not set for the flagged runs (a PF's weights)."""

    @abstractmethod
    def _handover(self, new: NDArray[np.bool_], z: NDArray[np.float64]) -> None:
        """Set the prior of the runs flagged ``new`` about their z; make their prediction."""

    @abstractmethod
    def _predict(self) -> None:
        """Advance the live runs one frame; set ``self.prediction``."""

    @abstractmethod
    def _update(self, z: NDArray[np.float64]) -> None:
        """The live runs' measurement update (NaN: coast)."""

    @abstractmethod
    def _mean(self) -> NDArray[np.float64]:
        """(runs, n_state) current mean, NaN before the hand-over."""

    @abstractmethod
    def _extrapolate(self, dt: float) -> NDArray[np.float64]:
        """The mean carried dt ahead by the model."""


def step_series(f: Filter, z: NDArray[np.float64]) -> TrackResult:
    """Drive a filter over a whole (S, T) series: the one loop behind :func:`track`."""
    S, T = z.shape
    predicted = np.empty((S, T))
    filtered = np.empty((S, T, f.n_state))
    params = None if f.params is None else np.empty((S, T, 2))
    for k in range(T):
        if k > 0:
            f.predict()
        if params is not None:
            params[:, k] = f.params
        f.update(z[:, k])
        predicted[:, k] = f.prediction
        filtered[:, k] = f.mean
    return TrackResult(predicted, filtered, params, f.info() if hasattr(f, "info") else {})


def linear_extrapolate(
    mean: NDArray, a: NDArray, b: NDArray, dt: float, discretize: Callable = model.discretize
) -> NDArray:
    """Eq. (2)'s deterministic part over dt: F(a, dt) m + u(a, b, dt), per run.

    ``discretize``: model.discretize or a faster function giving the same numbers.
    """
    if not (np.isfinite(dt) and dt >= 0):
        raise ValueError(f"dt must be >= 0, got {dt!r}")
    if dt == 0:
        return np.array(mean, dtype=float)
    F, u = discretize(a, b, dt)
    return np.einsum("sij,sj->si", F, mean) + u


def prior(z0: NDArray[np.float64], prior_std: Sequence[float]) -> tuple[NDArray, NDArray]:
    """The hand-over prior: mean (z0, 0, 0) and covariance diag(prior_std^2).

    Parameters
    ----------
    z0 : (S,) the first measurement of each run (or an (S, T) series: its first finite sample,
        0 where a run has none).
    prior_std : (3,) standard deviations of angle (rad), rate (rad/s), acceleration (rad/s^2).

    Returns
    -------
    mean : (S, 3), cov : (S, 3, 3)
    """
    z0 = np.asarray(z0, dtype=float)
    if z0.ndim == 2:
        z0 = _first_finite(z0)
    std = np.asarray(prior_std, dtype=float)
    mean = np.zeros((z0.shape[0], 3))
    mean[:, 0] = z0
    cov = np.broadcast_to(np.diag(std**2), (z0.shape[0], 3, 3)).copy()
    return mean, cov


def _first_finite(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """The first finite measurement of each run (0 where a run has none)."""
    finite = np.isfinite(z)
    first = np.argmax(finite, axis=-1)
    z0 = np.take_along_axis(z, first[:, None], axis=-1)[:, 0]
    return np.where(finite.any(axis=-1), z0, 0.0)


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


def gate(z: NDArray, prediction: NDArray, variance: NDArray, limit: float | None) -> NDArray:
    """The measurements within ``limit`` predictive standard deviations; NaN elsewhere."""
    if limit is None:
        return z
    with np.errstate(invalid="ignore", over="ignore"):
        inside = np.abs(z - prediction) <= limit * np.sqrt(variance)
    return np.where(inside, z, np.nan)


def seeds_for(seed: Seed, runs: int, batched: bool) -> list[np.random.SeedSequence]:
    """Per-run seeds: ``seed``'s children for a batch, its own sequence for a single run."""
    return run_seeds(seed, runs) if batched else [root(seed)]


class InnovationGate:
    """The innovation gate and re-initiation every tracker applies, per run.

    A measurement farther than ``limit`` predictive standard deviations from the prediction,
    |z - x_pred| > limit sqrt(var), is not used: an outlier, or a target the filter has lost; the
    filter coasts. ``reacquire_after`` such measurements in a row mean the filter is wrong: it is
    re-initialised on the measurements, by two-point initiation (angle z, rate from the last two
    measurements, acceleration 0 with the prior's std). NaN measurements neither count nor reset.
    """

    def __init__(self, runs: int, limit: float | None, reacquire_after: int | None):
        self.limit = np.inf if limit is None else float(limit)
        self.every = reacquire_after
        self.misses = np.zeros(runs, dtype=np.int64)
        self.z_prev = np.full(runs, np.nan)
        self.z_age = np.ones(runs)
        self.reinits = np.zeros(runs, dtype=np.int64)

    def check(
        self, z: NDArray, prediction: NDArray, variance: NDArray, live: NDArray[np.bool_]
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """(use, reinit): the runs whose z updates the filter, and those to re-initialise."""
        finite = np.isfinite(z) & live
        with np.errstate(invalid="ignore"):
            gated = finite & (np.abs(z - prediction) > self.limit * np.sqrt(variance))
        self.misses = np.where(gated, self.misses + 1, np.where(finite, 0, self.misses))
        never = self.every is None
        reinit = np.zeros_like(gated) if never else gated & (self.misses >= self.every)
        self.misses = np.where(reinit, 0, self.misses)
        self.reinits += reinit
        return finite & ~gated, reinit

    def initiation(
        self, z: NDArray, sigma: float, h: float, accel_std: float
    ) -> tuple[NDArray, NDArray]:
        """Two-point initiation about z: mean (S, 3) and diagonal covariance (S, 3, 3)."""
        dt = self.z_age * h
        known = np.isfinite(self.z_prev)
        mean = np.zeros((z.shape[0], 3))
        mean[:, 0] = z
        mean[:, 1] = np.where(known, (z - np.where(known, self.z_prev, 0.0)) / dt, 0.0)
        var = np.zeros((z.shape[0], 3))
        var[:, 0] = sigma**2
        var[:, 1] = np.where(known, 2.0 * sigma**2 / dt**2, 0.0)
        var[:, 2] = accel_std**2
        return mean, var[:, :, None] * np.eye(3)

    def seen(self, z: NDArray) -> None:
        """Record this frame's measurements (after check and initiation)."""
        finite = np.isfinite(z)
        self.z_age = np.where(finite, 1.0, self.z_age + 1.0)
        self.z_prev = np.where(finite, z, self.z_prev)
