"""The experiment: variants, the tuned rule, and one path from tracks to per-run indicators.

A *variant* is a named tracker setting of the config (``variants``, and the fault scenarios'
``faults.variants``): a ``method`` of the tracker registry and overrides of the flat ``trackers``
section. Each method takes the shared options and those it declares, so the section's other keys
do not reach it; an override it does not declare is refused when the config is validated.

A tuned-fair baseline (a variant with options set to ``tuned``: ``kalman_tuned``'s q, a
``cv_tuned``'s acceleration PSD, a ``cs_tuned``'s tau and a_max, ...) gets the values chosen by one
stated, tracker-blind rule on held-out runs (:func:`tune_grid`): every combination of its
``tuning.grids`` candidates is scored by its mean held-out RMSE, the smallest wins. Every tracker
runs on the same noise realisations (paired runs), with the config's tracker seed.

:func:`evaluate` is the one evaluation path the pipeline's Tab. 1, sweep and fault stages share:
truth and predictions to tracking errors (:func:`aptrack.evaluate.tracking_errors`), to Tab. 1's
indicators of every run on every axis, and after a measurement gap to the re-acquisition time.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from . import configbase, measure, trackers
from . import evaluate as evaluate_mod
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
        raise configbase.ConfigError(
            "variants", f"no variant named {variant!r}; defined: {sorted(cfg['variants'])}"
        )
    spec = dict(cfg["variants"][variant])
    method = spec.pop("method")
    return method, {**trackers.entry(method).select(cfg["trackers"]), **spec}


def tuned_options(spec: Mapping[str, Any]) -> list[str]:
    """The options a variant leaves to the tuning rule (set to ``"tuned"``), sorted."""
    return sorted(k for k, v in spec.items() if v == "tuned")


def tuned_values(path: str, variant: str) -> dict[str, float]:
    """The values the tuning stage chose for ``variant`` (``data/tuning.csv``).

    Raises
    ------
    ConfigError
        If the file holds no chosen point for the variant.
    """
    chosen = {
        r["option"]: float(r["value"])
        for r in read_csv(path)
        if r["variant"] == variant and r["chosen"] == "1"
    }
    if not chosen:
        raise configbase.ConfigError(
            f"variants.{variant}", f"the tuning file {path} holds no chosen setting for it"
        )
    return chosen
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
    tuned = tuned_options(params)
    if tuned:
        if not tuning:
            raise configbase.ConfigError(
                f"variants.{variant}.{tuned[0]}", "'tuned' needs the tuning stage's file"
            )
        params.update(tuned_values(tuning, variant))
    h = configbase.frame_period(cfg)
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


def held_out_rmse(
    data: Mapping[str, np.ndarray], cfg: Mapping[str, Any], method: str, params: dict
) -> float:
    """Mean ``metrics.tab1_axis`` RMSE over the held-out runs ``data`` (mrad) of one setting."""
    axis = cfg["metrics"]["tab1_axis"]
    res = trackers.track(data["z"], configbase.frame_period(cfg), method, **params)
    err = evaluate_mod.tracking_errors(data["truth"], res.predicted)
    ind = evaluate_mod.run_indicators({axis: err[axis]}, data["t"], cfg)[axis]
    return float(np.mean(ind["rmse"]) * 1e3)


def tune_grid(
    data: Mapping[str, np.ndarray],
    cfg: Mapping[str, Any],
    variant: str,
    grid: Mapping[str, list],
) -> list[dict[str, Any]]:
    """The tracker-blind tuning rule, for one variant: score every point of its grid.

    Every combination of the candidates in ``grid`` (option -> values; the variant's
    ``tuned`` options) runs the variant's tracker on the held-out measurements (``data``:
    ``t``, ``truth``, ``z``); its score is the mean ``metrics.tab1_axis`` RMSE over the runs
    (mrad), and the smallest wins (the first in grid order on a tie). No Tab. 1 run and no
    other tracker enters the choice. Rows, long form: one per point and option, ``variant``,
    ``point``, ``option``, ``value``, ``rmse_mrad``, ``chosen`` (1 on the winning point).
    """
    method, params = variant_spec(cfg, variant)
    names = sorted(grid)
    points = [dict(zip(names, combo, strict=True)) for combo in
              itertools.product(*(grid[n] for n in names))]
    scores = [held_out_rmse(data, cfg, method, {**params, **p}) for p in points]
    best = min(range(len(points)), key=lambda i: scores[i])
    return [
        {
            "variant": variant,
            "point": i,
            "option": name,
            "value": float(p[name]),
            "rmse_mrad": scores[i],
            "chosen": int(i == best),
        }
        for i, p in enumerate(points)
        for name in names
    ]


def tune(cfg: Mapping[str, Any], data: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """The tuning stage: every tuned variant's grid (``tuning.grids``) on held-out ``data``."""
    return [
        row
        for variant, grid in cfg["tuning"]["grids"].items()
        for row in tune_grid(data, cfg, variant, grid)
    ]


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
    h = configbase.frame_period(cfg)
    return [r for num, den in pairs for r in evaluate_mod.ratios(per_run, cfg, num, den, h, extra)]


#: The loop's keys whose ``null`` is None (off) in the API, not ``inf``.
NONE_KEYS = ("blackout_s",)


def loop_options(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The keywords of :func:`aptrack.loop.simulate` from the config's ``loop`` section.

    ``null`` limits are ``inf`` in the API (``blackout_s``: None, no blackout); ``platform`` is
    the named entry of ``platforms`` (null: the still base); ``mode``, ``variants`` and
    ``sweeps`` are the pipeline's, not the loop's.
    """
    out = {}
    for key, value in cfg["loop"].items():
        if key in ("mode", "variants", "sweeps", "sweep_variants"):
            continue
        if key == "platform":  # null: the still base; a name: its spectrum in ``platforms``
            out[key] = None if value is None else cfg["platforms"][value]
            continue
        out[key] = np.inf if value is None and key not in NONE_KEYS else value
    return out


def run_closed(
    cfg: Mapping[str, Any], variant: str, data: Mapping[str, np.ndarray], tuning: str | None = None
):
    """One variant in the closed pointing loop on every Monte Carlo run, both axes.

    The camera's noise is the open loop's measurement noise of the same runs (``data``: ``z``
    minus ``truth``), so that the two loops are paired run by run; ``oracle`` needs no tracker
    options. Returns :class:`aptrack.loop.LoopResult` with (runs, 2, T) arrays.
    """
    from . import loop

    if variant == loop.ORACLE:
        method, params = loop.ORACLE, {}
    else:
        method, params = variant_spec(cfg, variant)
        tuned = tuned_options(params)
        if tuned:
            if not tuning:
                raise configbase.ConfigError(
                    f"variants.{variant}.{tuned[0]}", "'tuned' needs the tuning stage's file"
                )
            params.update(tuned_values(tuning, variant))
    return closed_loop(cfg, method, params, data)


def closed_loop(
    cfg: Mapping[str, Any], method: str, params: Mapping[str, Any], data: Mapping[str, np.ndarray]
):
    """Tracker ``method`` with options ``params`` in the closed loop on ``data``'s runs.

    ``data``: ``truth`` (2, T) and ``z`` (runs, 2, T); the camera's noise is ``z - truth``, so
    the closed loop is paired run by run with the open loop on ``z``. The loop's keywords are
    the config's ``loop`` section (:func:`loop_options`). Returns :class:`aptrack.loop.LoopResult`.
    """
    from . import loop

    truth, z = data["truth"], data["z"]
    runs = z.shape[0]
    az = np.broadcast_to(truth[0], (runs, truth.shape[-1]))
    el = np.broadcast_to(truth[1], (runs, truth.shape[-1]))
    params = dict(params)
    # The tracker is told the noise it assumes; the camera's noise is the sensor's.
    if "meas_std" in params:
        params["tracker_meas_std"] = params.pop("meas_std")
    noise = np.where(np.isfinite(z), z - truth[None], np.nan)
    return loop.simulate(
        az,
        configbase.frame_period(cfg),
        method,
        seed=tracker_seed(cfg),
        elevation=el,
        camera_noise=noise,
        meas_std=float(cfg["measurement"]["meas_std_mrad"]) * 1e-3,
        **loop_options(cfg),
        **params,
    )
