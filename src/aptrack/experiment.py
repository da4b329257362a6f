"""The experiment: variants, the tuned rule, and one path from tracks to per-run indicators.

A *variant* is a named tracker setting of the config (``variants``, and the fault scenarios'
``faults.variants``): a ``method`` of the tracker registry and overrides of the flat ``trackers``
section. Each method takes the shared options and those it declares, so the section's other keys
do not reach it; an override it does not declare is refused when the config is validated.

The tuned-fair baseline (``process_noise: tuned``) gets the q chosen by a stated, tracker-blind
rule on held-out runs (:func:`tune_process_noise`). Every tracker runs on the same noise
realisations (paired runs), with the config's tracker seed.

:func:`evaluate` is the one evaluation path the pipeline's Tab. 1, sweep and fault stages share:
truth and predictions to tracking errors (:func:`aptrack.evaluate.tracking_errors`), to Tab. 1's
indicators of every run on every axis, and after a measurement gap to the re-acquisition time.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from . import config as config_mod
from . import evaluate as evaluate_mod
from . import measure, trackers
from .rng import Runs
from .store import read_csv


def variant_spec(cfg: Mapping[str, Any], variant: str) -> tuple[str, dict[str, Any]]:
    """The method and options of a variant: the method's share of ``trackers``, overridden.

    Raises
    ------
    ConfigError
        If the config defines no such variant.
    """
    if variant not in cfg["variants"]:
        raise config_mod.ConfigError(
            "variants", f"no variant named {variant!r}; defined: {sorted(cfg['variants'])}"
        )
    spec = dict(cfg["variants"][variant])
    method = spec.pop("method")
    return method, {**trackers.entry(method).select(cfg["trackers"]), **spec}


def tuned_process_noise(path: str) -> float:
    """The q chosen by the tuning stage (``data/tuning.csv``)."""
    return next(float(r["process_noise"]) for r in read_csv(path) if r["chosen"] == "1")


def tracker_seed(cfg: Mapping[str, Any]) -> np.random.SeedSequence:
    """The root of every tracker's random streams (paired runs: the same for all)."""
    return measure.streams(int(cfg["seed"]))[1]


def run_variant(
    cfg: Mapping[str, Any],
    variant: str,
    z: np.ndarray,
    tuning: str | None = None,
    *,
    chunks: int = 1,
    progress: Callable[[str], Any] | None = None,
    start: int = 0,
) -> tuple[str, trackers.TrackResult]:
    """Run one variant on measurements ``z`` with the config's tracker seed: (method, result).

    ``tuning`` is the tuning stage's CSV, needed by a variant whose process noise is "tuned".
    With ``chunks`` > 1 the runs (``z``'s first axis) go through the tracker in that many
    batches, each given its own runs' seeds (:class:`aptrack.rng.Runs`), so the result is the
    one of a single call; ``progress`` is then called with a line after each batch (a job's log
    shows how far a long run has got). ``start`` is the index of ``z``'s first series in a
    larger batch (the first of its seeds).
    """
    if chunks > 1 and z.ndim > 1 and z.shape[0] > 1:
        return _run_in_chunks(cfg, variant, z, tuning, chunks, progress or print)
    method, params = variant_spec(cfg, variant)
    if params.get("process_noise") == "tuned":
        if not tuning:
            raise config_mod.ConfigError(
                f"variants.{variant}.process_noise", "'tuned' needs the tuning stage's file"
            )
        params["process_noise"] = tuned_process_noise(tuning)
    h = float(cfg["scenario"]["h"])
    seed = tracker_seed(cfg) if start == 0 else Runs(tracker_seed(cfg), start)
    return method, trackers.track(z, h, method, seed=seed, **params)


def _run_in_chunks(cfg, variant, z, tuning, chunks, progress):
    """:func:`run_variant` over batches of runs, with a progress line after each."""
    import time

    runs = z.shape[0]
    per_run = int(np.prod(z.shape[1:-1]))  # series per run (the axes): seeds are per series
    size = -(-runs // min(chunks, runs))
    parts, start = [], time.perf_counter()
    for first in range(0, runs, size):
        chunk = z[first : first + size]
        method, res = run_variant(cfg, variant, chunk, tuning, start=first * per_run)
        parts.append(res)
        done = min(first + size, runs)
        progress(
            f"{variant}: {done} of {runs} runs ({100 * done // runs}%), "
            f"{time.perf_counter() - start:.1f} s"
        )
    info = {
        k: np.concatenate([p.info[k] for p in parts])
        if isinstance(v, np.ndarray) and v.ndim
        else v
        for k, v in parts[0].info.items()
    }
    return method, trackers.TrackResult(
        np.concatenate([p.predicted for p in parts]),
        np.concatenate([p.filtered for p in parts]),
        None if parts[0].params is None else np.concatenate([p.params for p in parts]),
        info,
    )


def tune_process_noise(
    data: Mapping[str, np.ndarray], cfg: Mapping[str, Any], method: str, params: dict
) -> list[dict[str, Any]]:
    """The tracker-blind tuning rule of ``kalman_tuned``: RMSE of each grid q on held-out runs.

    Every q of ``tuning.process_noise_grid`` runs ``method`` on the held-out measurements
    (``data``: ``t``, ``truth``, ``z``); the rows give the mean ``metrics.tab1_axis`` RMSE over
    runs (mrad) and mark the q with the smallest as ``chosen``. No Tab. 1 run and no other
    tracker enters the choice.
    """
    axis = cfg["metrics"]["tab1_axis"]
    rows = []
    for q in cfg["tuning"]["process_noise_grid"]:
        res = trackers.track(
            data["z"], float(cfg["scenario"]["h"]), method, **{**params, "process_noise": q}
        )
        err = evaluate_mod.tracking_errors(data["truth"], res.predicted)
        ind = evaluate_mod.run_indicators({axis: err[axis]}, data["t"], cfg)[axis]
        rows.append({"process_noise": float(q), "rmse_mrad": float(np.mean(ind["rmse"]) * 1e3)})
    best = min(range(len(rows)), key=lambda i: rows[i]["rmse_mrad"])
    for i, row in enumerate(rows):
        row["chosen"] = int(i == best)
    return rows


def tune(cfg: Mapping[str, Any], data: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """The tuning stage: the tuned variant's grid scored on held-out measurements ``data``."""
    method, params = variant_spec(cfg, cfg["tuning"]["variant"])
    params = {k: v for k, v in params.items() if v != "tuned"}
    return tune_process_noise(data, cfg, method, params)


def evaluate(
    truth: np.ndarray,
    t: np.ndarray,
    predictions: Mapping[str, np.ndarray],
    cfg: Mapping[str, Any],
    gap_end: float | None = None,
) -> tuple[dict[str, dict[str, dict[str, np.ndarray]]], dict[str, dict[str, np.ndarray]]]:
    """Per-run indicators of every variant on every axis, from its predictions.

    Parameters
    ----------
    truth : (2, T) true azimuth and elevation, rad.
    t : (T,) sample times, s.
    predictions : ``{variant: (R, 2, T) predicted angles}``.
    cfg : the config (``metrics``).
    gap_end : the end of a measurement gap (:func:`aptrack.measure.gap_end`), or None; with it
        every axis also gets the re-acquisition indicators.

    Returns
    -------
    per_run : ``{variant: {axis: {indicator: (R,)}}}`` in SI.
    errors : ``{variant: {axis: (R, T)}}`` the tracking errors, rad.
    """
    per_run, errors = {}, {}
    for variant, predicted in predictions.items():
        err = evaluate_mod.tracking_errors(truth, predicted)
        per_run[variant] = evaluate_mod.run_indicators(err, t, cfg)
        if gap_end is not None:
            for axis, e in err.items():
                per_run[variant][axis].update(evaluate_mod.reacquisition(e, t, cfg, gap_end))
        errors[variant] = err
    return per_run, errors


def ratio_rows(
    per_run: Mapping[str, Any],
    cfg: Mapping[str, Any],
    pairs: list[tuple[str, str]],
    extra: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """The paired ratios numerator / denominator of every pair, every axis and indicator."""
    h = float(cfg["scenario"]["h"])
    return [r for num, den in pairs for r in evaluate_mod.ratios(per_run, cfg, num, den, h, extra)]
