"""The sensor: a trajectory's angles as the tracking camera measures them; faults.

Each Monte Carlo run adds its own white Gaussian noise (``measurement.meas_std_mrad`` per axis)
to the true azimuth and elevation of a :class:`aptrack.trajectory.Trajectory`: the paper's wall
path (Sec. 3, eq. (15), converted by :func:`aptrack.trajectory.from_scenario`) or any other
source (an aircraft, a satellite pass, a user's recording). Run i draws from the i-th child of the
measurement stream of ``np.random.SeedSequence(seed)``, so every tracker sees the same
realisations (paired runs) and a run's noise does not depend on how many runs are made.

Measurement faults (``measurement.faults``, none by default) corrupt those
measurements. The paper assumes a clean sensor; these are the ways a real fine-tracking camera
fails:

dropout
    a missed frame: each sample is lost (NaN on both axes) independently with probability
    ``fraction``;
blackout
    no measurement at all for ``duration_s`` from ``start_s`` (the samples with
    ``start_s <= t - t[0] < start_s + duration_s``, both axes, every run): the beam is blocked;
outliers
    a false centroid (a reflection, a glint): each sample independently with probability
    ``fraction`` is displaced by ``sigma_multiple`` times the sensor's noise std on each axis,
    with an independent random sign per axis;
student_t
    heavy-tailed sensor noise: the Gaussian noise is replaced by Student-t noise with ``df``
    degrees of freedom, independent per axis, whose scale matches the Gaussian's by ``match``:
    ``std`` (the same standard deviation, scale ``sigma sqrt((df - 2) / df)``, so only the
    shape of the noise changes, not its power; needs df > 2) or ``scale`` (the same scale
    parameter ``sigma``, a noise 3 times the power at df = 3).

The faults are applied in that physical order: noise (Gaussian or Student-t), then outliers
added, then lost samples (dropouts, blackout) set to NaN, which the trackers coast through.

Pairing: a fault changes only what it must. The Student-t noise of a run is its own Gaussian
draw z times ``sqrt(df / v)`` with v ~ chi^2(df) (so z sqrt(df / v) ~ t(df) exactly), and every
fault's randomness comes from the run's child of a *separate* fault stream (one grandchild per
fault kind, so that adding one fault does not change another's draws). The data with no fault
are therefore byte-identical to the data of a config without the ``faults`` key, and a fault
scenario sees the same underlying noise as the no-fault reference.

Stream map of ``np.random.SeedSequence(seed)`` (spawn keys): (0,) measurement noise, (1,)
trackers, (2,) held-out tuning noise, (3,) faults of the Monte Carlo runs, (4,) faults of the
held-out runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .rng import Seed, run_seeds
from .scenario import Scenario
from .trajectory import Trajectory, from_scenario

AXES = ("azimuth", "elevation")
#: The fault models, in the order they are applied; each draws from its own grandchild stream.
FAULT_KINDS = ("student_t", "outliers", "dropout", "blackout")



def streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The two roots spawned from the config's seed: (measurement noise, trackers)."""
    meas, trackers = np.random.SeedSequence(seed).spawn(2)
    return meas, trackers


def tuning_stream(seed: int) -> np.random.SeedSequence:
    """A third root, for the held-out runs a baseline is tuned on (never used for Tab. 1)."""
    return np.random.SeedSequence(seed).spawn(3)[2]


def fault_stream(seed: int, held_out: bool = False) -> np.random.SeedSequence:
    """The root of the fault draws: spawn key (3,) for the Monte Carlo runs, (4,) held out.

    Distinct from every stream :func:`streams` and :func:`tuning_stream` spawn, so faults
    leave the noise they corrupt unchanged.
    """
    return np.random.SeedSequence(seed).spawn(5)[4 if held_out else 3]


def _kind_rngs(seed: Seed, runs: int, kind: str) -> list[np.random.Generator]:
    """One generator per run for one fault kind: the kind's child of each run's seed."""
    j = FAULT_KINDS.index(kind)
    return [np.random.default_rng(s.spawn(len(FAULT_KINDS))[j]) for s in run_seeds(seed, runs)]


def student_t_scale(sigma: float, df: float, match: str = "std") -> float:
    """The scale parameter of Student-t noise matched to a Gaussian of std ``sigma``.

    Parameters
    ----------
    sigma
        The Gaussian sensor noise std, rad.
    df
        Degrees of freedom (> 2 for ``match="std"``: the variance df / (df - 2) s^2 is finite
        only then).
    match
        ``"std"``: the same standard deviation, scale ``sigma sqrt((df - 2) / df)``;
        ``"scale"``: the same scale parameter, ``sigma``.
    """
    if not (np.isfinite(df) and df > 0):
        raise ValueError(f"df must be positive, got {df!r}")
    if match == "scale":
        return float(sigma)
    if match == "std":
        if df <= 2:
            raise ValueError(f"the std of Student-t noise is finite only for df > 2, got {df!r}")
        return float(sigma * np.sqrt((df - 2.0) / df))
    raise ValueError(f"match must be 'std' or 'scale', got {match!r}")


def student_t_factors(shape: tuple[int, ...], df: float, seed: Seed) -> NDArray[np.float64]:
    """Per-sample factors ``sqrt(df / v)``, v ~ chi^2(df): a standard normal times one is t(df).

    Parameters
    ----------
    shape
        ``(R, ...)``: R runs, run i drawing from the ``student_t`` stream of the i-th child of
        ``seed``.
    df
        Degrees of freedom, > 0.
    seed
        The fault stream (:func:`fault_stream`), or any seed or generator.
    """
    if not (np.isfinite(df) and df > 0):
        raise ValueError(f"df must be positive, got {df!r}")
    rngs = _kind_rngs(seed, shape[0], "student_t")
    v = np.stack([g.chisquare(df, shape[1:]) for g in rngs])
    return np.sqrt(df / v)


def dropout_mask(shape: tuple[int, int], fraction: float, seed: Seed) -> NDArray[np.bool_]:
    """Lost frames: True where a sample is missing, independently with probability ``fraction``.

    Parameters
    ----------
    shape
        ``(R, T)``: runs and samples; run i draws from the ``dropout`` stream of the i-th
        child of ``seed``.
    fraction
        Probability of losing a frame, in [0, 1).
    seed
        The fault stream, or any seed or generator.
    """
    if not 0 <= fraction < 1:
        raise ValueError(f"dropout fraction must be in [0, 1), got {fraction!r}")
    rngs = _kind_rngs(seed, shape[0], "dropout")
    return np.stack([g.random(shape[1]) < fraction for g in rngs])


def blackout_mask(t: NDArray[np.float64], start_s: float, duration_s: float) -> NDArray[np.bool_]:
    """The blackout: True at the samples with ``start_s <= t - t[0] < start_s + duration_s``.

    Deterministic: every run loses the same samples. Times are compared with a tolerance of
    1e-9 of a sampling period, so that a start on a sample's time includes that sample.
    """
    if not (np.isfinite(start_s) and start_s >= 0):
        raise ValueError(f"blackout start must be a non-negative time, got {start_s!r}")
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"blackout duration must be positive, got {duration_s!r}")
    rel = np.asarray(t, dtype=float) - t[0]
    tol = 1e-9 * (float(t[1] - t[0]) if len(t) > 1 else 1.0)
    return (rel >= start_s - tol) & (rel < start_s + duration_s - tol)


def blackout_end(t: NDArray[np.float64], start_s: float, duration_s: float) -> float:
    """The time (on the clock of ``t``) of the first sample after the blackout."""
    return float(t[0] + start_s + duration_s)


def outlier_displacements(
    shape: tuple[int, int, int], fraction: float, size: float, seed: Seed
) -> NDArray[np.float64]:
    """False centroids: ``+-size`` on every axis of a hit frame, 0 elsewhere.

    Parameters
    ----------
    shape
        ``(R, A, T)``: runs, axes, samples. A frame (run, sample) is hit with probability
        ``fraction``, on all its axes at once; each axis gets its own random sign.
    fraction
        Probability of an outlier frame, in [0, 1).
    size
        The displacement, rad (``sigma_multiple`` times the sensor's std), >= 0.
    seed
        The fault stream, or any seed or generator; run i uses its ``outliers`` stream.
    """
    if not 0 <= fraction < 1:
        raise ValueError(f"outlier fraction must be in [0, 1), got {fraction!r}")
    if not (np.isfinite(size) and size >= 0):
        raise ValueError(f"outlier size must be non-negative, got {size!r}")
    R, A, T = shape
    out = np.empty(shape)
    for i, g in enumerate(_kind_rngs(seed, R, "outliers")):
        hit = g.random(T) < fraction
        sign = np.where(g.random((A, T)) < 0.5, -1.0, 1.0)
        out[i] = np.where(hit, sign * size, 0.0)
    return out


def apply_faults(
    truth: NDArray[np.float64],
    noise: NDArray[np.float64],
    t: NDArray[np.float64],
    sigma: float,
    faults: Mapping[str, Mapping[str, Any]],
    seed: Seed,
) -> NDArray[np.float64]:
    """The measurements with faults: ``truth + noise``, corrupted as ``faults`` say.

    Parameters
    ----------
    truth
        ``(A, T)`` true angles, rad.
    noise
        ``(R, A, T)`` standard normal draws of the runs (the no-fault measurements are
        ``truth + sigma * noise``).
    t
        ``(T,)`` sample times, s.
    sigma
        The sensor's Gaussian noise std, rad.
    faults
        The ``measurement.faults`` mapping: any of ``student_t`` (``df``, ``match``),
        ``outliers`` (``fraction``, ``sigma_multiple``), ``dropout`` (``fraction``),
        ``blackout`` (``start_s``, ``duration_s``). Empty: no fault.
    seed
        The fault stream (:func:`fault_stream`); run i uses its i-th child.

    Returns
    -------
    ndarray
        ``(R, A, T)`` measurements, rad; NaN where a sample is lost.
    """
    unknown = sorted(set(faults) - set(FAULT_KINDS))
    if unknown:
        raise ValueError(f"unknown fault {unknown[0]!r}; known: {FAULT_KINDS}")
    noise = np.asarray(noise, dtype=float)
    R, A, T = noise.shape
    if "student_t" in faults:
        f = faults["student_t"]
        df = float(f["df"])
        scale = student_t_scale(sigma, df, f.get("match", "std"))
        z = truth[None] + scale * noise * student_t_factors(noise.shape, df, seed)
    else:
        z = truth[None] + sigma * noise
    if "outliers" in faults:
        f = faults["outliers"]
        z = z + outlier_displacements(
            (R, A, T), float(f["fraction"]), float(f["sigma_multiple"]) * sigma, seed
        )
    lost = np.zeros((R, T), dtype=bool)
    if "dropout" in faults:
        lost |= dropout_mask((R, T), float(faults["dropout"]["fraction"]), seed)
    if "blackout" in faults:
        f = faults["blackout"]
        lost |= blackout_mask(t, float(f["start_s"]), float(f["duration_s"]))[None]
    return np.where(lost[:, None, :], np.nan, z)


def gap_end(cfg: Mapping[str, Any], t: NDArray[np.float64]) -> float | None:
    """The end of the configured blackout on the clock of ``t``, or None without one."""
    blackout = (cfg["measurement"].get("faults") or {}).get("blackout")
    if blackout is None:
        return None
    return blackout_end(t, float(blackout["start_s"]), float(blackout["duration_s"]))


def measurements(
    traj: Trajectory, cfg: Mapping[str, Any], held_out: bool = False
) -> dict[str, np.ndarray]:
    """Noisy measurements of both axes for every Monte Carlo run, with any configured faults.

    Parameters
    ----------
    traj
        The true angles: any :class:`~aptrack.trajectory.Trajectory`. A
        :class:`~aptrack.scenario.Scenario` (the wall path itself, as earlier releases took) is
        converted by :func:`~aptrack.trajectory.from_scenario`, to the same arrays.
    cfg
        The whole validated config (``seed``, ``measurement``, ``monte_carlo``, ``tuning``).
    held_out
        Draw the tuning runs (``tuning.runs`` of them, from :func:`tuning_stream`) instead.

    Returns
    -------
    dict
        ``t`` (T,), ``truth`` (2, T), ``z`` (R, 2, T) in rad, axes in :data:`AXES` order; NaN in
        ``z`` where a fault lost the sample.
    """
    if isinstance(traj, Scenario):
        traj = from_scenario(traj)
    truth = np.stack([traj.azimuth, traj.elevation])
    runs = int(cfg["tuning"]["runs"] if held_out else cfg["monte_carlo"]["runs"])
    sigma = float(cfg["measurement"]["meas_std_mrad"]) * 1e-3
    seed = int(cfg["seed"])
    meas_root = tuning_stream(seed) if held_out else streams(seed)[0]
    noise = np.stack(
        [np.random.default_rng(s).standard_normal(truth.shape) for s in meas_root.spawn(runs)]
    )
    faults = cfg["measurement"].get("faults") or {}
    if not faults:
        return {"t": traj.t, "truth": truth, "z": truth[None] + sigma * noise}
    z = apply_faults(truth, noise, traj.t, sigma, faults, fault_stream(seed, held_out))
    return {"t": traj.t, "truth": truth, "z": z}


def describe(faults: Mapping[str, Mapping[str, Any]]) -> str:
    """A short label of a ``measurement.faults`` mapping (``"no fault"`` if empty)."""
    parts = []
    for kind in FAULT_KINDS:
        f = faults.get(kind)
        if f is None:
            continue
        if kind == "dropout":
            parts.append(f"dropouts {100 * float(f['fraction']):g}%")
        elif kind == "blackout":
            parts.append(f"blackout {f['duration_s']:g} s from {f['start_s']:g} s")
        elif kind == "outliers":
            parts.append(
                f"outliers {100 * float(f['fraction']):g}% at {f['sigma_multiple']:g} sigma"
            )
        else:
            parts.append(f"Student-t noise, df {f['df']:g} (same {f.get('match', 'std')})")
    return ", ".join(parts) or "no fault"
