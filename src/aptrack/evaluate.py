"""Tab. 1 and Fig. 4 from the tracks: tracking errors, indicators per run, Monte Carlo summaries.

The tracking error is the true angle minus the one-step-ahead predicted angle (where the
terminal pointed before the sample arrived), per axis (azimuth, elevation: the paper's
"pitch") and radial: the angular separation for small errors, sqrt((dA cos E)^2 + dE^2), the
error that decides whether the target is inside a circular field of view. Tab. 1 is reported on
the axis named by ``metrics.tab1_axis`` (radial by default); every axis is in
``data/indicators.csv``.

Every tracker ran on the same noise realisations (paired runs), so the Kalman / PF ratio of an
indicator gets a paired-bootstrap confidence interval: run indices are resampled jointly.
Indicators that are times (response time, lose-tracking time) can be 0 for a tracker that
never loses lock; their ratios use a floor of one sampling period on both means (so two trackers
that never lose lock compare as 1, not 0/0).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import metrics
from .configbase import frame_period

INDICATORS = ("error_margin", "rmse", "response_time", "lose_tracking")
#: After a blackout: the time to re-acquire, and whether the run re-acquired at all.
REACQUISITION = ("reacquisition_time", "reacquired")
UNITS = {
    "error_margin": "mrad",
    "rmse": "mrad",
    "response_time": "s",
    "lose_tracking": "s",
    "reacquisition_time": "s",
    "reacquired": "fraction",
}
SCALE = {
    "error_margin": 1e3,
    "rmse": 1e3,
    "response_time": 1.0,
    "lose_tracking": 1.0,
    "reacquisition_time": 1.0,
    "reacquired": 1.0,
}
AXES = ("azimuth", "elevation", "radial")


def tracking_errors(truth: np.ndarray, predicted: np.ndarray) -> dict[str, np.ndarray]:
    """Per-axis and radial tracking errors.

    Parameters
    ----------
    truth : (2, T) true azimuth and elevation, rad.
    predicted : (R, 2, T) one-step-ahead predictions of R runs, rad.

    Returns
    -------
    dict
        ``azimuth``, ``elevation`` (signed, truth minus prediction) and ``radial`` (>= 0), each
        (R, T), rad.
    """
    d = truth[None] - predicted
    return {
        "azimuth": d[:, 0],
        "elevation": d[:, 1],
        "radial": metrics.radial_error(d[:, 0], d[:, 1], truth[1][None]),
    }


def indicator_options(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword options of :func:`aptrack.metrics.indicators` from the ``metrics`` section."""
    m = cfg["metrics"]
    return {"hold": m["hold_s"], "settle_band": m["settle_band"], "rmse_from": m["rmse_from"]}


def run_indicators(
    errors: Mapping[str, np.ndarray], t: np.ndarray, cfg: Mapping[str, Any]
) -> dict[str, dict[str, np.ndarray]]:
    """The four indicators of every run on every axis: ``{axis: {indicator: (R,)}}`` in SI."""
    fov = cfg["metrics"]["fov_mrad"] * 1e-3
    opts = indicator_options(cfg)
    out = {}
    for axis, err in errors.items():
        ind = metrics.indicators(err, t, fov, **opts)
        out[axis] = {k: np.asarray(ind[k], dtype=float) for k in INDICATORS}
        out[axis]["acquired"] = np.asarray(ind["acquired"], dtype=float)
    return out


def mean_ci(x: np.ndarray, cfg: Mapping[str, Any]):
    """The mean over runs (axis 0) and its interval, at the config's settings.

    :func:`aptrack.metrics.mean_ci` with ``metrics.ci_level``, ``ci_method``, ``n_boot`` and
    the config's ``seed``: the one call every summary of per-run values makes.
    """
    m = cfg["metrics"]
    return metrics.mean_ci(
        x, m["ci_level"], method=m["ci_method"], seed=cfg["seed"], n_boot=m["n_boot"]
    )


def summarise(
    per_run: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
    cfg: Mapping[str, Any],
    extra: Mapping[str, Any] | None = None,
    indicators: Sequence[str] = INDICATORS,
) -> list[dict[str, Any]]:
    """Long-form summary rows: one per variant, axis and indicator, in Tab. 1's units.

    Parameters
    ----------
    per_run
        ``{variant: {axis: {indicator: (R,)}}}`` in SI.
    cfg
        The config (``metrics``: ``ci_level``, ``ci_method``, ``n_boot``; ``seed``).
    extra
        Columns added to every row (a sweep's setting, say).
    indicators
        The indicators summarised (keys of :data:`UNITS`): Tab. 1's four by default.
    """
    rows = []
    for variant, axes in per_run.items():
        for axis, values in axes.items():
            for ind in indicators:
                x = values[ind] * SCALE[ind]
                mean, lo, hi = mean_ci(x, cfg)
                rows.append(
                    {
                        **(extra or {}),
                        "tracker": variant,
                        "axis": axis,
                        "indicator": ind,
                        "unit": UNITS[ind],
                        "mean": float(mean),
                        "ci_low": float(lo),
                        "ci_high": float(hi),
                        "runs": int(x.size),
                    }
                )
    return rows


def reacquisition(
    error: np.ndarray, t: np.ndarray, cfg: Mapping[str, Any], gap_end: float
) -> dict[str, np.ndarray]:
    """Re-acquisition after a measurement gap, per run.

    The rule: the re-acquisition time is the time from ``gap_end`` (the first sample after the
    gap) to the start of the first *settled lock* at or after it, the same rule as the response
    time (:mod:`aptrack.metrics`): the error within ``metrics.settle_band`` of the FOV for
    ``metrics.hold_s``. It is 0 when the lock holds across the gap's end. A run that never
    settles again before the end is not re-acquired and is charged the rest of the run (from
    ``gap_end`` to the end), as a failure to acquire is charged the whole run.

    Parameters
    ----------
    error
        ``(R, T)`` tracking errors, rad.
    t
        ``(T,)`` sample times, s.
    cfg
        The config (``metrics``).
    gap_end
        The end of the gap on the clock of ``t`` (:func:`aptrack.measure.gap_end`).

    Returns
    -------
    dict
        ``reacquisition_time`` (R,) in s and ``reacquired`` (R,) 1.0 or 0.0.
    """
    fov = cfg["metrics"]["fov_mrad"] * 1e-3
    ind = metrics.indicators(error, t, fov, **indicator_options(cfg), segment_starts=[gap_end])
    time = np.asarray(ind["segment_response_time"], dtype=float)[..., 0]
    dt = float(t[1] - t[0])
    rest = (t.size - np.searchsorted(t, gap_end - 1e-6 * dt)) * dt
    # A settled lock starts at least one sample before the end, so only a failure is charged
    # the whole rest.
    reacquired = time < rest - 0.5 * dt
    return {"reacquisition_time": time, "reacquired": reacquired.astype(float)}


def ratios(
    per_run: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
    cfg: Mapping[str, Any],
    numerator: str,
    denominator: str,
    h: float,
    extra: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Paired ratios ``numerator / denominator`` of every indicator on every axis, with CIs."""
    m = cfg["metrics"]
    rows = []
    for axis in per_run[numerator]:
        for ind in INDICATORS:
            num = per_run[numerator][axis][ind] * SCALE[ind]
            den = per_run[denominator][axis][ind] * SCALE[ind]
            floor = h if UNITS[ind] == "s" else None
            r, lo, hi = metrics.ratio_ci(
                num, den, m["ci_level"], floor=floor, seed=cfg["seed"], n_boot=m["n_boot"]
            )
            rows.append(
                {
                    **(extra or {}),
                    "numerator": numerator,
                    "denominator": denominator,
                    "axis": axis,
                    "indicator": ind,
                    "ratio": float(r),
                    "ci_low": float(lo),
                    "ci_high": float(hi),
                    "runs": int(num.size),
                }
            )
    return rows


def tab1_rows(
    summary: list[dict[str, Any]], paper: list[dict[str, str]], axis: str
) -> list[dict[str, Any]]:
    """Tab. 1 side by side: the paper's value and ours for ``rls_pf`` and ``kalman``."""
    by = {(r["tracker"], r["axis"], r["indicator"]): r for r in summary}
    printed = {p["indicator"]: p for p in paper}
    rows = []
    for ind in INDICATORS:
        for tracker in ("rls_pf", "kalman"):
            ours = by[(tracker, axis, ind)]
            rows.append(
                {
                    "indicator": ind,
                    "tracker": tracker,
                    "paper": float(printed[ind][tracker]),
                    "mean": ours["mean"],
                    "ci_low": ours["ci_low"],
                    "ci_high": ours["ci_high"],
                    "runs": ours["runs"],
                }
            )
    return rows


def error_bands(errors: np.ndarray, per_run_rmse: np.ndarray) -> dict[str, np.ndarray]:
    """Fig. 4's data for one tracker and axis: a representative run and the band over runs.

    Parameters
    ----------
    errors : (R, T) signed tracking errors, rad.
    per_run_rmse : (R,) each run's RMSE; the representative run is the one with the median.

    Returns
    -------
    dict
        ``run`` (T,) the representative run's error, ``median``, ``p05``, ``p95`` (T,), and
        ``index`` the run's index.
    """
    order = np.argsort(per_run_rmse, kind="stable")
    index = int(order[(order.size - 1) // 2])
    p05, median, p95 = np.percentile(errors, [5, 50, 95], axis=0)
    return {"run": errors[index], "median": median, "p05": p05, "p95": p95, "index": index}


def fraction_below(
    errors: np.ndarray, t: np.ndarray, threshold: float, start: float = 0.0
) -> np.ndarray:
    """Per run, the fraction of samples from ``start`` (s) on with |error| below ``threshold``."""
    sel = t - t[0] >= start
    return np.mean(np.abs(errors[:, sel]) < threshold, axis=-1)


def join_max_error(
    errors: np.ndarray, t: np.ndarray, starts: np.ndarray, window: float
) -> np.ndarray:
    """Per run, the largest |error| within ``window`` s after any segment join (not the start)."""
    sel = np.zeros(t.shape, dtype=bool)
    for s in np.asarray(starts)[1:]:
        sel |= (t >= s) & (t < s + window)
    return np.max(np.abs(errors[:, sel]), axis=-1)


def identified_bands(params: np.ndarray) -> dict[str, np.ndarray]:
    """Median and 5-95% band over runs of the (a, b) in use, per axis: (2 axes, 2 params, T)."""
    p05, median, p95 = np.percentile(params, [5, 50, 95], axis=0)
    return {
        "p05": np.moveaxis(p05, -1, 1),
        "median": np.moveaxis(median, -1, 1),
        "p95": np.moveaxis(p95, -1, 1),
    }


def errors_in_variables(z: np.ndarray, truth: np.ndarray, h: float) -> dict[str, float]:
    """The raw-sample regression's bias: batch LS of eq. (10), no forgetting.

    The bias is derived in ``aptrack.identify``'s Notes (errors in variables).

    On the measurement noise alone (z - truth) and on the measurements themselves (signal plus
    noise), pooled over runs and both axes; the prediction is a = 5 / (16 h).
    """
    from . import identify

    out = {"predicted_a": 5.0 / (16.0 * h)}
    for name, series in (("noise_only", z - truth[None]), ("measurements", z)):
        phi, lam = identify.regressors(series, h)
        v = identify.weighted_least_squares(phi.reshape(-1), lam.reshape(-1, 2), 1.0)
        out[f"{name}_a"], out[f"{name}_b"] = float(v[0]), float(v[1])
        # Instrumental variables: the regressor six rows earlier, disjoint from the stencil.
        lag = 6
        zeta = lam[..., :-lag, :].reshape(-1, 2)
        lam_now, phi_now = lam[..., lag:, :].reshape(-1, 2), phi[..., lag:].reshape(-1)
        ok = np.all(np.isfinite(zeta), -1) & np.all(np.isfinite(lam_now), -1)
        ok &= np.isfinite(phi_now)
        v_iv = np.linalg.solve(zeta[ok].T @ lam_now[ok], zeta[ok].T @ phi_now[ok])
        out[f"{name}_iv_a"], out[f"{name}_iv_b"] = float(v_iv[0]), float(v_iv[1])
    clean_phi, clean_lam = identify.regressors(np.broadcast_to(truth, z.shape), h)
    v = identify.weighted_least_squares(clean_phi.reshape(-1), clean_lam.reshape(-1, 2), 1.0)
    out["clean_a"], out["clean_b"] = float(v[0]), float(v[1])
    return out


def ratios_against(
    per_run: Mapping[str, Any],
    cfg: Mapping[str, Any],
    reference: str = "rls_pf",
    variants: Sequence[str] | None = None,
    axis: str | None = None,
) -> list[dict[str, Any]]:
    """Paired ratios tracker / ``reference`` of every indicator, with paired-bootstrap CIs.

    ``per_run`` is ``{variant: {axis: {indicator: (R,)}}}`` (``data/indicators_runs.npz`` read
    by :func:`per_run_from_npz`); above 1, the reference is better. Only ``axis`` (default
    ``metrics.tab1_axis``) is kept.
    """
    axis = axis or cfg["metrics"]["tab1_axis"]
    variants = [v for v in (variants or per_run) if v != reference]
    h = frame_period(cfg)
    rows = []
    for v in variants:
        pair = {v: {axis: per_run[v][axis]}, reference: {axis: per_run[reference][axis]}}
        rows += ratios(pair, cfg, v, reference, h)
    return rows


def per_run_from_npz(runs: Mapping[str, np.ndarray]) -> dict[str, dict[str, dict[str, Any]]]:
    """``data/indicators_runs.npz`` (keys ``variant__axis__indicator``) back to nested form."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for key, values in runs.items():
        variant, axis, ind = key.split("__")
        out.setdefault(variant, {}).setdefault(axis, {})[ind] = np.asarray(values, dtype=float)
    return out
