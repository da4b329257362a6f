"""The identification study: the bias of eq. (10), its unbiased variants, and model paths.

Three parts, one pipeline job (``python -m aptrack identification``), from the config's
``identification`` section:

1. **The bias** (:func:`bias_rows`): positive controls, eq. (2) with the known (a, b) of
   ``control``, ``control.runs`` transients (rate and acceleration drawn at t = 0, so that a and
   b are separately identifiable), clean and with the noise levels of ``control.noise_mrad``,
   on their first ``control.lengths_s`` seconds; batch least squares (eq. 10 with r = 1),
   bias-compensated least squares (eq. 5-6's noise moments removed) and the errors-in-variables
   ceiling 5 / (16 M h) at every selection step M of ``strides``.
2. **Tab. 1 on each path** (:func:`run_path`): the paths of ``paths`` (:mod:`aptrack.modelpaths`),
   measured by the paper's sensor on their own noise streams (``runs`` paired runs), tracked by
   every variant of ``variants`` (the identification's variants and the baselines) with the
   config's tracker seed, in the open loop (the estimator's prediction error) and, with
   ``closed``, in the closed pointing loop too (:func:`closed_pointing`: camera, tracker and
   servo of the ``loop`` section, the same runs' noise, the pointing error, with the oracle's
   floor), scored by the one evaluation path (:func:`aptrack.experiment.evaluate`) with CIs;
   the ``verdict`` pairs (a baseline, an identifying tracker) as paired ratios, per loop. Every
   tracker starts from the study's hand-over prior ``prior_std`` (:func:`tracker_options`).
3. **Identified against true (a, b)** per path, variant, axis and segment (the median over runs
   of the (a, b) in use over each segment's second half, where the identification has had time),
   against the path's true (a, b) or, on the wall paths, the clean-data fit: eq. (10) on the
   noise-free angles of the segment.
4. **The online identification at every selection step** (:func:`stride_rows`): each variant of
   ``stride_variants`` (an RLS of eq. (9)-(10) fed by the measurements) re-run at every M of
   ``strides`` on the same runs, the identification alone (:func:`identify_alone`: the (a, b) it
   would hand its filter, which does not feed back into it), scored as in 3., with the number of
   rows (eq. 5-6 at step M, 5M + 1 samples each) that lie wholly inside each segment.

:func:`section` writes the report's identification section from the job's files.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import evaluate as evaluate_mod
from . import experiment, identify, model, modelpaths, realmotion, trackers, unbiased
from .configbase import ConfigError, frame_period
from .store import read_csv, save_csv, save_npz
from .trackers import identification

#: Where :func:`section`'s answer (figure and verdict) ends and its numbers begin.
NUMBERS = "<!-- the numbers -->"
#: The columns of ``joins.csv`` (:func:`join_rows`) and ``params.csv`` (:func:`run_path`).
JOIN_COLUMNS = ["path", "stride", "segment", "a_true", "rows_inside", "rows_straddling",
                "a_inside", "a_with_joins"]
_AB_COLUMNS = [f"{p}_{k}" for p in "ab" for k in ("true", "median", "p05", "p95")]
PARAM_COLUMNS = ["path", "tracker", "axis", "segment", *_AB_COLUMNS]
#: The columns of ``strides.csv`` (:func:`stride_rows`).
STRIDE_COLUMNS = ["path", "tracker", "stride", "step_s", "rows_inside", "axis", "segment",
                  *_AB_COLUMNS]
#: Where the job writes, and the figure.
FOLDER = "data/identification"
FIGURE = "figures/identification.png"


# ----------------------------------------------------------------------------- config


def variants(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The study's trackers: each ``identification.variants`` entry over its namesake.

    As ``faults.variants``: an entry named after a variant of ``variants`` overrides it (``{}``
    keeps it); any other entry names its ``method``.
    """
    return {
        name: {**cfg["variants"].get(name, {}), **spec}
        for name, spec in cfg["identification"]["variants"].items()
    }


def tracker_options(cfg: Mapping[str, Any], spec: Mapping[str, Any]) -> tuple[str, dict]:
    """A study variant's method and its options: the ``trackers`` section's, then its own.

    ``identification.prior_std`` (unless null) replaces the ``trackers`` section's hand-over
    prior for every variant alike; a variant that sets ``prior_std`` keeps its own.
    """
    spec = dict(spec)
    method = spec.pop("method")
    shared = dict(cfg["trackers"])
    if cfg["identification"].get("prior_std") is not None:
        shared["prior_std"] = cfg["identification"]["prior_std"]
    return method, {**trackers.entry(method).select(shared), **spec}


def check(cfg: Mapping[str, Any]) -> None:
    """What the schema cannot say of the ``identification`` section (one-line ConfigError)."""
    from .configbase import check_bounds, check_declared

    sec = cfg["identification"]
    h = frame_period(cfg)
    for name, spec in variants(cfg).items():
        where = f"identification.variants.{name}"
        if "method" not in spec:
            raise ConfigError(where, f"{name!r} is not a defined variant, so it needs a method")
        check_declared(where, spec, trackers.entry(spec["method"]).all_options())
        for key in sorted(k for k, v in spec.items() if v == "tuned"):
            raise ConfigError(f"{where}.{key}", "'tuned' is not available in this study")
        if trackers.entry(spec["method"]).needs_truth:
            raise ConfigError(where, f"{spec['method']!r} needs the truth, not measurements")
        check_bounds(cfg, where, spec)
    for i, name in enumerate(sec.get("stride_variants", [])):
        where = f"identification.stride_variants[{i}]"
        if name not in sec["variants"]:
            raise ConfigError(where, f"{name!r} is not in identification.variants")
        method, params = tracker_options(cfg, variants(cfg)[name])
        opts = trackers.resolve_options(trackers.entry(method), params)
        if "identify_stride" not in opts or opts.get("fixed_params") is not None:
            raise ConfigError(where, f"{name!r} runs no regression of eq. (5)-(10) to re-stride")
        if opts["identify_from"] != "measurements":
            # Fed by its filter's estimates, the identification cannot run without the filter.
            raise ConfigError(where, f"{name!r} is fed by its filter, not by the measurements")
    for i, pair in enumerate(sec["verdict"]):
        for name in pair:
            if name not in sec["variants"]:
                raise ConfigError(
                    f"identification.verdict[{i}]", f"{name!r} is not in identification.variants"
                )
    for name, spec in sec["paths"].items():
        where = f"identification.paths.{name}"
        if spec["kind"] == "wall":
            start, length = spec["window_s"]
            if start + length > float(cfg["scenario"]["duration_s"]) + 1e-9:
                raise ConfigError(
                    f"{where}.window_s",
                    f"ends at {start + length:g} s, after the path's "
                    f"{cfg['scenario']['duration_s']:g} s",
                )
            length_s = length
        else:
            length_s = spec["duration_s"]
            if spec["segment_s"] > length_s:
                raise ConfigError(f"{where}.segment_s", "longer than the path's duration_s")
        if length_s / h < 10 * max(sec["strides"]):
            raise ConfigError(
                where, f"{length_s:g} s holds fewer than 10 rows' span at the largest stride"
            )
    c = sec["control"]
    for i, length in enumerate(c["lengths_s"]):
        if length > c["duration_s"] + 1e-9:
            raise ConfigError(
                f"identification.control.lengths_s[{i}]",
                f"{length:g} s is longer than control.duration_s ({c['duration_s']:g} s)",
            )
        if length / h < 10 * max(sec["strides"]):
            raise ConfigError(
                f"identification.control.lengths_s[{i}]", "too short for the largest of strides"
            )


# ----------------------------------------------------------------------------- 1. the bias


def control_series(cfg: Mapping[str, Any], seed: np.random.SeedSequence) -> dict[str, np.ndarray]:
    """The positive control: ``control.runs`` transients of eq. (2), clean, and unit noise.

    Rate and acceleration at t = 0 are N(0, 0.02) (rad/s, rad/s^2), of the paths' order. ``noise``
    is standard normal, drawn from ``seed``'s second child; every noise level of ``noise_mrad``
    scales the same draws, so that the levels are paired.
    """
    c = cfg["identification"]["control"]
    h = frame_period(cfg)
    n = round(c["duration_s"] / h)
    runs = int(c["runs"])
    init, noise = seed.spawn(2)
    rng = np.random.default_rng(init)
    x0 = np.stack([np.zeros(runs), *rng.normal(0.0, 0.02, (2, runs))], axis=-1)
    x = model.simulate(c["a"], c["b"], h, n, x0)[..., 0]
    return {"clean": x, "noise": np.random.default_rng(noise).standard_normal(x.shape)}


def control_noise_levels(cfg: Mapping[str, Any]) -> list[float]:
    """The control's noise levels, mrad: 0 (clean) and those of ``control.noise_mrad``."""
    return [0.0, *(float(s) for s in cfg["identification"]["control"]["noise_mrad"])]


def _spread(values: np.ndarray) -> np.ndarray:
    """5%, 50% and 95% of the solved runs' values; NaN where no run was solved."""
    ok = values[np.isfinite(values)]
    return np.percentile(ok, [5, 50, 95]) if ok.size else np.full(3, np.nan)


def bias_rows(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Batch LS and bias-compensated LS of the control at every stride, length and noise level.

    The error against the selection step M (``strides``), the number of samples N (the first
    ``lengths_s`` seconds of every run) and the noise (``noise_mrad``, 0 = clean). Per run (the
    spread is the runs'), the median and 5-95% of a and b, and the pooled estimate over all
    runs; the ceiling is 5 / (16 M h), where least squares on noise alone goes.
    """
    sec = cfg["identification"]
    c = sec["control"]
    h = frame_period(cfg)
    data = control_series(cfg, realmotion.noise_seed(int(cfg["seed"]), "identification/control"))
    rows = []
    for stride in sec["strides"]:
        H = stride * h
        for length in c["lengths_s"]:
            n = round(length / h)
            for noise_mrad in control_noise_levels(cfg):
                sd = noise_mrad * 1e-3
                x = data["clean"][:, :n] + sd * data["noise"][:, :n]
                phi, lam = unbiased.strided_regressors(x, h, stride)
                for estimator in ("ls", "bias_compensated"):
                    if estimator == "ls":
                        per_run = identify.weighted_least_squares(phi, lam, 1.0)
                        pooled = identify.weighted_least_squares(
                            phi.reshape(-1), lam.reshape(-1, 2), 1.0
                        )
                    else:
                        per_run = unbiased.bias_compensated_least_squares(phi, lam, 1.0, sd, H)
                        pooled = unbiased.bias_compensated_least_squares(
                            phi.reshape(-1), lam.reshape(-1, 2), 1.0, sd, H
                        )
                    a05, a50, a95 = _spread(per_run[:, 0])
                    b05, b50, b95 = _spread(per_run[:, 1])
                    rows.append(
                        {
                            "stride": stride,
                            "step_s": H,
                            "length_s": length,
                            "rows": phi.shape[-1],
                            "noise_mrad": noise_mrad,
                            "data": "clean" if noise_mrad == 0 else "noisy",
                            "estimator": estimator,
                            "a_true": c["a"],
                            "b_true": c["b"],
                            "ceiling_a": 5.0 / (16.0 * H),
                            "a_pooled": float(pooled[0]),
                            "b_pooled": float(pooled[1]),
                            "a_median": a50,
                            "a_p05": a05,
                            "a_p95": a95,
                            "b_median": b50,
                            "b_p05": b05,
                            "b_p95": b95,
                            "unsolved": int(np.sum(~np.isfinite(per_run[:, 0]))),
                        }
                    )
    return rows


# ----------------------------------------------------------------------------- the joins


def join_rows(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Eq. (10) on each model path's clean angles, per segment, with and without the joins.

    Per segment, batch least squares on the rows inside it, and on those with the rows whose
    stencil straddles its start. A row at selection step M spans 5M frames. A segment's start
    is a step of the acceleration (``singer``) or of the jerk (``jerk``) that eq. (2) with one
    (a, b) cannot produce (an impulse of n(t)), so the rows across it fit no (a, b); the first
    segment has none. Batch
    least squares (r = 1) on noise-free samples, azimuth, at every stride of ``strides``: the
    shrinkage an online identification shows on the later segments is there without noise,
    guard or bounds when, and only when, the straddling rows are in.
    """
    sec = cfg["identification"]
    h = frame_period(cfg)
    rows = []
    for name, spec in sec["paths"].items():
        if spec["kind"] == "wall":
            continue
        data = modelpaths.build(cfg, spec)
        t, x = data["t"], data["truth"][0]
        ends = np.r_[data["starts"][1:], t[-1] + h]
        for stride in sec["strides"]:
            phi, lam = unbiased.strided_regressors(x, h, stride)
            oldest, newest = t[: phi.size], t[5 * stride :]
            for j, (s0, s1) in enumerate(zip(data["starts"], ends, strict=True)):
                inside = (oldest >= s0 - 1e-9) & (newest < s1 - 1e-9)
                ending = (newest >= s0 - 1e-9) & (newest < s1 - 1e-9)
                fits = {}
                for key, sel in (("inside", inside), ("with_joins", ending)):
                    fits[key] = (
                        identify.weighted_least_squares(phi[sel], lam[sel], 1.0)[0]
                        if sel.sum() > 2
                        else np.nan
                    )
                rows.append(
                    {
                        "path": name,
                        "stride": stride,
                        "segment": j,
                        "a_true": data["params"][0, np.argmax(t >= s0 - 1e-9), 0],
                        "rows_inside": int(inside.sum()),
                        "rows_straddling": int((ending & ~inside).sum()),
                        "a_inside": fits["inside"],
                        "a_with_joins": fits["with_joins"],
                    }
                )
    return rows


# ----------------------------------------------------------------------------- 2.-3. paths


def path_measurements(cfg: Mapping[str, Any], name: str) -> dict[str, np.ndarray]:
    """Path ``name``: its data and ``runs`` noisy measurements ``z`` (R, 2, T) of its own stream."""
    data = modelpaths.build(cfg, cfg["identification"]["paths"][name])
    sigma = float(cfg["measurement"]["meas_std_mrad"]) * 1e-3
    runs = int(cfg["identification"]["runs"])
    seeds = realmotion.noise_seed(int(cfg["seed"]), f"identification/{name}").spawn(runs)
    noise = np.stack([np.random.default_rng(s).standard_normal(data["truth"].shape) for s in seeds])
    return {**data, "z": data["truth"][None] + sigma * noise}


def reference_params(data: Mapping[str, np.ndarray], h: float) -> np.ndarray:
    """(2, n_segments, 2): the true (a, b) per axis and segment, or the clean-data fit.

    The model paths' (a, b) are their own (the first sample of the segment); on a wall path,
    eq. (10) (r = 1) on the noise-free angles of each segment.
    """
    t, starts = data["t"], data["starts"]
    ends = np.r_[starts[1:], t[-1] + h]
    out = np.full((2, starts.size, 2), np.nan)
    for j, (s0, s1) in enumerate(zip(starts, ends, strict=True)):
        sel = (t >= s0 - 1e-9) & (t < s1 - 1e-9)
        if "params" in data:
            out[:, j] = data["params"][:, np.argmax(sel)]
        elif sel.sum() > 6:
            phi, lam = identify.regressors(data["truth"][:, sel], h)
            out[:, j] = identify.weighted_least_squares(phi, lam, 1.0)
    return out


def segment_rows(
    params: np.ndarray,
    data: Mapping[str, np.ndarray],
    ref: np.ndarray,
    extra: Mapping[str, Any],
    h: float,
) -> list[dict[str, Any]]:
    """Per axis and segment: the (a, b) in use against ``ref`` (:func:`reference_params`).

    ``params`` (R, 2, T, 2) the (a, b) in use per run, axis and step. Per run, the median over
    the segment's second half, where the identification has had half a segment to settle; then
    the median and 5-95% over runs. ``extra`` is copied into every row.
    """
    t = data["t"]
    ends = np.r_[data["starts"][1:], t[-1] + h]
    rows = []
    for j, (s0, s1) in enumerate(zip(data["starts"], ends, strict=True)):
        sel = (t >= 0.5 * (s0 + s1)) & (t < s1 - 1e-9)
        for i, axis in enumerate(realmotion.AXES):
            per_run = np.median(params[:, i, sel], axis=1)
            row = {**extra, "axis": axis, "segment": j}
            for k, p in enumerate("ab"):
                lo, med, hi = np.percentile(per_run[:, k], [5, 50, 95])
                row.update(
                    {f"{p}_true": ref[i, j, k], f"{p}_median": med, f"{p}_p05": lo,
                     f"{p}_p95": hi}
                )
            rows.append(row)
    return rows


def identify_alone(
    z: np.ndarray, h: float, method: str, params: Mapping[str, Any]
) -> np.ndarray:
    """The (a, b) a variant's identification would hand its filter, run on ``z`` alone.

    Parameters
    ----------
    z : (R, 2, T) measured angles, rad, no missing sample.
    h : frame period, s.
    method, params : the variant (:func:`tracker_options`); it identifies from the
        measurements (``identify_from: measurements``), so its filter only gates and fills
        its feed: on a series with no gap and no gated sample, what it identifies is this.

    Returns
    -------
    (R, 2, T, 2): at step k, the (a, b) after the samples before k (a tracker's ``params``).
    """
    opts = trackers.resolve_options(trackers.entry(method), params)
    R, A, T = z.shape
    flat = z.reshape(R * A, T)
    ident = identification.identifier(R * A, h, opts)
    out = np.empty((R * A, T, 2))
    for k in range(T):
        out[:, k] = np.stack(ident.params(), axis=-1)
        # The feed's fill (the filter's prediction for a missing sample) is never needed.
        ident.feed(flat[:, k], flat[:, k])
    return out.reshape(R, A, T, 2)


def stride_rows(
    cfg: Mapping[str, Any],
    name: str,
    data: Mapping[str, np.ndarray],
    own: Mapping[str, np.ndarray] | None = None,
) -> list[dict]:
    """Each ``stride_variants`` variant's identification at every M of ``strides`` on a path.

    ``data`` is :func:`path_measurements`' of path ``name``; ``own`` may hold a variant's
    ``params`` from its tracker run, used at the variant's own stride (the same numbers,
    :func:`identify_alone`, without the cost). ``rows_inside`` counts the rows whose 5M + 1
    samples lie inside the segment (the first segment's and, on the later ones, the rows after
    those that straddle its start).
    """
    own = own or {}
    sec = cfg["identification"]
    h = frame_period(cfg)
    ref = reference_params(data, h)
    n_frames = np.diff(np.r_[np.round(data["starts"] / h), data["t"].size])
    rows = []
    for variant in sec.get("stride_variants", []):
        method, params = tracker_options(cfg, variants(cfg)[variant])
        for stride in sec["strides"]:
            if variant in own and stride == params.get("identify_stride", 1):
                used = own[variant]
            else:
                used = identify_alone(data["z"], h, method, {**params, "identify_stride": stride})
            extra = {"path": name, "tracker": variant, "stride": stride, "step_s": stride * h}
            for row in segment_rows(used, data, ref, extra, h):
                row["rows_inside"] = int(max(0, n_frames[row["segment"]] - 5 * stride))
                rows.append(row)
    return rows


def run_path(
    cfg: Mapping[str, Any], name: str
) -> tuple[list[dict], list[dict], list[dict], dict[str, np.ndarray], list[dict]]:
    """Every study variant on path ``name``: (Tab. 1 rows, ratio rows, (a, b) rows, series).

    ``series`` holds the median over runs of every identifying variant's (a, b) in use
    (``<variant>`` (2, T, 2)), the path's ``t``, ``truth`` and, for model paths, ``params``;
    the last item is :func:`stride_rows`' on the path.
    """
    sec = cfg["identification"]
    h = frame_period(cfg)
    data = path_measurements(cfg, name)
    t, truth, z = data["t"], data["truth"], data["z"]
    predictions, series = {}, {"t": t, "truth": truth, "starts": data["starts"]}
    if "params" in data:
        series["params"] = data["params"]
    ref = reference_params(data, h)
    param_rows, own = [], {}
    for variant, spec in variants(cfg).items():
        method, params = tracker_options(cfg, spec)
        res = trackers.track(z, h, method, seed=experiment.tracker_seed(cfg), **params)
        predictions[variant] = res.predicted
        if res.params is None:
            continue
        own[variant] = res.params
        series[variant] = np.median(res.params, axis=0)
        param_rows += segment_rows(
            res.params, data, ref, {"path": name, "tracker": variant}, h
        )
    pointing = {"open": predictions}
    if sec["closed"]:
        pointing["closed"] = closed_pointing(cfg, data)
    tab1, ratios = [], []
    for loop_name, tracks in pointing.items():
        per_run, _ = experiment.evaluate(truth, t, tracks, cfg)
        extra = {"path": name, "loop": loop_name}
        tab1 += evaluate_mod.summarise(per_run, cfg, extra)
        ratios += experiment.ratio_rows(per_run, cfg, [tuple(p) for p in sec["verdict"]], extra)
    return tab1, ratios, param_rows, series, stride_rows(cfg, name, data, own)


def closed_pointing(cfg: Mapping[str, Any], data: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Every study variant, and the oracle, in the closed loop on the path's runs: the pointing.

    The loop is the config's ``loop`` section (:func:`aptrack.experiment.closed_loop`), its
    camera's noise the open loop's measurement noise of the same runs, so that the two loops
    are paired run by run. The oracle (the true angle and rate as the command) is the floor
    the servo's own lag sets, which separates it from what each tracker adds.
    """
    from . import loop

    out = {}
    for variant, spec in variants(cfg).items():
        method, params = tracker_options(cfg, spec)
        out[variant] = experiment.closed_loop(cfg, method, params, data).pointing
    out[loop.ORACLE] = experiment.closed_loop(cfg, loop.ORACLE, {}, data).pointing
    return out


def run(cfg: Mapping[str, Any], folder: str | Path = FOLDER) -> None:
    """The job's files.

    ``bias.csv``, ``joins.csv``, ``tab1.csv``, ``ratios.csv``, ``params.csv``, ``strides.csv``,
    ``series.npz``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    save_csv(folder / "bias.csv", bias_rows(cfg))
    # A study of wall paths alone has no joins, of baselines alone no (a, b): header-only files.
    save_csv(folder / "joins.csv", join_rows(cfg), JOIN_COLUMNS)
    tab1, ratios, params, arrays, strided = [], [], [], {}, []
    for name in cfg["identification"]["paths"]:
        t1, r, p, s, st = run_path(cfg, name)
        tab1 += t1
        ratios += r
        params += p
        strided += st
        arrays.update({f"{name}/{k}": v for k, v in s.items()})
    save_csv(folder / "tab1.csv", tab1)
    save_csv(folder / "ratios.csv", ratios)
    save_csv(folder / "params.csv", params, PARAM_COLUMNS)
    save_csv(folder / "strides.csv", strided, STRIDE_COLUMNS)
    save_npz(folder / "series.npz", **arrays)


# ----------------------------------------------------------------------------- report


def _f(x: str | float, digits: int = 3) -> str:
    v = float(x)
    return "n/a" if not np.isfinite(v) else f"{v:.{digits}g}"


def _table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(r[c]))}</td>" for c in columns) + "</tr>"
        for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def verdict(ratio: Mapping[str, str]) -> str:
    """A paired RMSE ratio baseline / identifying tracker, in words."""
    lo, hi = float(ratio["ci_low"]), float(ratio["ci_high"])
    if lo > 1:
        return f"{ratio['denominator']} better (identification helps)"
    if hi < 1:
        return f"{ratio['numerator']} better (identification hurts)"
    return "no detectable difference"


def _joins(rows: Sequence[Mapping[str, str]]) -> str:
    """The joins' paragraph and table: why a shrinks on the model paths' later segments."""
    if not rows:
        return ""
    summary = []
    for key in dict.fromkeys((r["path"], r["stride"]) for r in rows):
        sel = [r for r in rows if (r["path"], r["stride"]) == key]
        later = [r for r in sel if int(r["segment"]) > 0]

        def med(col: str, group: Sequence[Mapping[str, str]]) -> str:
            v = np.array([float(r[col]) for r in group])
            return _f(np.nanmedian(v)) if np.isfinite(v).any() else "n/a"

        summary.append(
            {
                "path": key[0],
                "M": key[1],
                "a true": _f(sel[0]["a_true"]),
                "first segment": med("a_inside", sel[:1]),
                "later: rows inside": med("a_inside", later),
                "later: with the straddling rows": med("a_with_joins", later),
                "straddling rows per join": max(
                    (int(r["rows_straddling"]) for r in later), default=0
                ),
            }
        )
    text = (
        "<p>Why the identified a shrinks towards 0 on the later segments of the model paths: "
        "each segment starts with a step of the acceleration (singer) or of the jerk (jerk), "
        "an impulse of n(t) that no (a, b) of eq. (2) produces, and every row whose stencil "
        "(5M frames) straddles a start fits no (a, b). Eq. (10) on the noise-free angles "
        "(r = 1, azimuth; median over the later segments) returns the truth from the rows "
        "inside a segment and a value near 0 once the straddling rows are in, with no noise, "
        "guard, bounds or forgetting involved: the shrinkage is the path's construction meeting "
        "a regression, not a fault of the estimator. The first segment has no start inside "
        "the data and shows the truth; n/a: no row fits inside a segment at that step. An "
        "identification with a memory longer than the straddling rows' 5M frames carries them "
        "into the rest of the segment.</p>"
    )
    return text + _table(summary, list(summary[0]))


def stencil_rows(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Each identifying variant's row span 5 M h against each model path's segment length.

    A variant whose rows span a segment or more has no row inside a later segment: what it
    identifies there is the join's (a, b), whatever its estimator.
    """
    h = frame_period(cfg)
    out = []
    for name, spec in variants(cfg).items():
        method, params = tracker_options(cfg, spec)
        if not trackers.entry(method).identifies or "identify_stride" not in params:
            continue
        span = 5 * int(params["identify_stride"]) * h
        for path, p in cfg["identification"]["paths"].items():
            if p["kind"] != "wall":
                out.append(
                    {"tracker": name, "path": path, "span_s": span, "segment_s": p["segment_s"]}
                )
    return out


def _stencils(cfg: Mapping[str, Any]) -> str:
    """A sentence naming the variants whose rows are as long as a path's segments."""
    long = [r for r in stencil_rows(cfg) if r["span_s"] >= r["segment_s"] - 1e-9]
    if not long:
        return ""
    items = "; ".join(
        f"{r['tracker']} on {r['path']} (rows of {r['span_s']:g} s, segments of "
        f"{r['segment_s']:g} s)"
        for r in long
    )
    return (
        "<p>Rows as long as the segments: " + html.escape(items) + ". Every row of these "
        "variants that ends after the first segment straddles a join, so there they identify "
        "the joins, not the segment's (a, b): a test of the estimator needs segments longer "
        "than its rows (the stride table below shows them on the paths that have them).</p>"
    )


def _used_a(params: Sequence[Mapping[str, str]]) -> dict[str, str]:
    """Per path, each identifying tracker's (a, b) in use per segment against the truth.

    Azimuth; b in mrad/s^3, the model paths' unit.
    """
    out: dict[str, list[str]] = {}
    rows = [r for r in params if r["axis"] == "azimuth"]

    def listed(sel: Sequence[Mapping[str, str]], col: str, scale: float) -> str:
        return ", ".join(_f(scale * float(r[col]), 2) for r in sel)

    for path, tracker in dict.fromkeys((r["path"], r["tracker"]) for r in rows):
        sel = [r for r in rows if (r["path"], r["tracker"]) == (path, tracker)]
        out.setdefault(path, []).append(
            f"{tracker} a {listed(sel, 'a_median', 1)} (true {listed(sel, 'a_true', 1)}), "
            f"b {listed(sel, 'b_median', 1e3)} (true {listed(sel, 'b_true', 1e3)})"
        )
    return {p: "; ".join(v) for p, v in out.items()}


def _strides(rows: Sequence[Mapping[str, str]]) -> str:
    """The online identification's table at every selection step (:func:`stride_rows`)."""
    rows = [r for r in rows if r["axis"] == "azimuth"]
    if not rows:
        return ""
    text = (
        "<p>The online identification alone at every selection step M (each variant of "
        "stride_variants re-run at that M on the same runs' measurements; what it would hand "
        "its filter): per segment, the rows of eq. (5)-(6) (5M + 1 samples each) wholly inside "
        "it, and the (a, b) in use over its second half (median over runs [5%, 95%], azimuth) "
        "against the truth. No row inside: every row of the segment straddles a join, and the "
        "estimate is the join's.</p>"
    )
    return text + _table(
        [
            {
                "path": r["path"],
                "tracker": r["tracker"],
                "M (step s)": f"{r['stride']} ({_f(r['step_s'])})",
                "segment": r["segment"],
                "rows inside": r["rows_inside"],
                "a true": _f(r["a_true"]),
                "a used [5-95%]": f"{_f(r['a_median'])} [{_f(r['a_p05'])}, {_f(r['a_p95'])}]",
                "b true": _f(r["b_true"]),
                "b used [5-95%]": f"{_f(r['b_median'])} [{_f(r['b_p05'])}, {_f(r['b_p95'])}]",
            }
            for r in rows
        ],
        ["path", "tracker", "M (step s)", "segment", "rows inside", "a true", "a used [5-95%]",
         "b true", "b used [5-95%]"],
    )


def section(
    cfg: Mapping[str, Any], folder: str | Path = FOLDER, figure: str | Path = FIGURE
) -> str:
    """The report's identification section (HTML), from the job's files."""
    folder = Path(folder)
    axis = cfg["metrics"]["tab1_axis"]
    h = frame_period(cfg)
    ratios = [
        r for r in read_csv(folder / "ratios.csv")
        if r["axis"] == axis and r["indicator"] == "rmse"
    ]
    # Answer first: the figure and the verdict per path; the numbers behind them follow.
    lead = ["<h2>Identification without the bias, and paths where the model matters</h2>"]
    if Path(figure).exists():
        data = base64.b64encode(Path(figure).read_bytes()).decode()
        lead.append(
            f'<p><img alt="identified (a, b) against the truth" '
            f'src="data:image/png;base64,{data}" style="max-width:100%"></p>'
            "<p>The (a, b) each identifying tracker uses (median over runs, azimuth, open loop) "
            "against the truth (black) on every path.</p>"
        )
    by_path: dict[str, list[str]] = {}
    for r in ratios:
        by_path.setdefault(r["path"], []).append(
            f"{r['denominator']} against {r['numerator']} ({r['loop']}): {verdict(r)}, "
            f"{r['numerator']}/{r['denominator']} {_f(r['ratio'], 4)} [{_f(r['ci_low'], 4)}, "
            f"{_f(r['ci_high'], 4)}]"
        )
    params = read_csv(folder / "params.csv")
    used = _used_a(params)
    lead.append(
        "<p>The verdict on \"identification improves tracking\" per path, with its evidence: "
        f"the paired RMSE ratio (baseline / identifying tracker, {axis}, 95% CI; above 1: "
        "identification helps), and the (a, b) each identifying tracker uses per segment "
        "(azimuth, median over runs of each segment's second half; b in mrad/s^3) against the "
        "truth. The tables below give every number.</p><ul>"
        + "".join(
            f"<li>{html.escape(p)}: {html.escape('; '.join(v))}."
            + (f" Identified per segment: {html.escape(used[p])}." if p in used else "")
            + "</li>"
            for p, v in by_path.items()
        )
        + "</ul>"
    )
    parts = [NUMBERS]
    c = cfg["identification"]["control"]
    bias = read_csv(folder / "bias.csv")
    parts.append(
        f"<p>Positive control: eq. (2) with a = {c['a']:g} 1/s, b = {c['b']:g} rad/s^3, "
        f"{c['runs']} transients at h = {h:g} s, their first "
        f"{', '.join(f'{x:g}' for x in c['lengths_s'])} s (N rows), clean and with white noise "
        f"of {', '.join(f'{x:g}' for x in c['noise_mrad'])} mrad (the same draws scaled). Batch "
        "least squares (eq. 10, r = 1) and bias-compensated least squares (told the noise's std) "
        "at each selection step M: per-run median [5%, 95%], and the errors-in-variables ceiling "
        "5/(16 M h) that least squares on noise alone tends to.</p>"
    )
    parts.append(
        _table(
            [
                {
                    "M (step s)": f"{r['stride']} ({_f(r['step_s'])})",
                    "N rows (s)": f"{r['rows']} ({_f(r['length_s'])})",
                    "noise (mrad)": _f(r["noise_mrad"]),
                    "estimator": r["estimator"],
                    "a median [5-95%]": f"{_f(r['a_median'])} [{_f(r['a_p05'])}, "
                    f"{_f(r['a_p95'])}]",
                    "b median": _f(r["b_median"]),
                    "a pooled": _f(r["a_pooled"]),
                    "ceiling 5/(16Mh)": _f(r["ceiling_a"]),
                    "runs unsolved": r["unsolved"],
                }
                for r in bias
            ],
            ["M (step s)", "N rows (s)", "noise (mrad)", "estimator", "a median [5-95%]",
             "b median", "a pooled", "ceiling 5/(16Mh)", "runs unsolved"],
        )
    )
    parts.append(_joins(read_csv(folder / "joins.csv")))
    parts.append(_stencils(cfg))
    parts.append(
        "<p>What each identifying tracker uses on each path (median over runs of the (a, b) in "
        "use over each segment's second half, azimuth), against the true (a, b) of the model "
        "paths or, on the wall paths, eq. (10) on the noise-free angles of the segment.</p>"
    )
    parts.append(
        _table(
            [
                {
                    "path": r["path"],
                    "tracker": r["tracker"],
                    "segment": r["segment"],
                    "a true": _f(r["a_true"]),
                    "a used [5-95%]": f"{_f(r['a_median'])} [{_f(r['a_p05'])}, "
                    f"{_f(r['a_p95'])}]",
                    "b true": _f(r["b_true"]),
                    "b used [5-95%]": f"{_f(r['b_median'])} [{_f(r['b_p05'])}, "
                    f"{_f(r['b_p95'])}]",
                }
                for r in params
                if r["axis"] == "azimuth"
            ],
            ["path", "tracker", "segment", "a true", "a used [5-95%]", "b true",
             "b used [5-95%]"],
        )
    )
    parts.append(_strides(read_csv(folder / "strides.csv")))
    tab1 = read_csv(folder / "tab1.csv")
    rows = [
        r for r in tab1 if r["axis"] == axis and r["indicator"] in ("rmse", "lose_tracking")
    ]
    by = {}
    for r in rows:
        key = (r["path"], r["loop"], r["tracker"])
        by.setdefault(key, {"path": r["path"], "loop": r["loop"], "tracker": r["tracker"]})
        by[key][r["indicator"]] = (
            f"{_f(r['mean'])} [{_f(r['ci_low'])}, {_f(r['ci_high'])}]"
        )
    runs = cfg["identification"]["runs"]
    closed = (
        "; closed: the pointing error of the closed loop (camera, tracker, servo) on the same "
        "runs' noise, the oracle the servo's own floor"
        if cfg["identification"]["closed"]
        else ""
    )
    prior = cfg["identification"]["prior_std"]
    prior = (
        f"the study's hand-over prior (acceleration std {1e3 * prior[2]:g} mrad/s^2)"
        if prior is not None
        else "the trackers section's hand-over prior"
    )
    parts.append(
        f"<p>Tab. 1 on each path ({axis} error, mean [95% CI] over {runs} paired runs): RMSE "
        "(mrad) and time out of the 3 mrad FOV (s). Open: the tracker's prediction error"
        f"{closed}. Every tracker starts from {prior}.</p>"
    )
    parts.append(
        _table(list(by.values()), ["path", "loop", "tracker", "rmse", "lose_tracking"])
    )
    parts.append(
        "<p>The verdict on \"identification improves tracking\", per path and loop: the "
        "paired RMSE ratio of a tracker that does not identify over one that does (above 1 with "
        "its CI: identification helps).</p>"
    )
    parts.append(
        _table(
            [
                {
                    "path": r["path"],
                    "loop": r["loop"],
                    "ratio": f"{r['numerator']} / {r['denominator']}",
                    "RMSE ratio [95% CI]": f"{_f(r['ratio'])} [{_f(r['ci_low'])}, "
                    f"{_f(r['ci_high'])}]",
                    "verdict": verdict(r),
                }
                for r in ratios
            ],
            ["path", "loop", "ratio", "RMSE ratio [95% CI]", "verdict"],
        )
    )
    return "\n".join([*lead, *parts])
