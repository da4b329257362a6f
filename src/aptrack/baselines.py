"""The classical baselines studied: their free parameters swept, the paper's Kalman row explained.

Three questions of a pointing engineer (the report's baselines section):

1. How does each baseline's performance depend on its free parameters (q, tau, a_max, theta)?
   :func:`sweep` runs every point of each sweep of the config's ``baselines`` section (a
   variant and the values of some of its options, every combination) open loop on the first
   ``baselines.runs`` of Tab. 1's runs and gives Tab. 1's four indicators at each, with CIs; a
   point at the variant's configured setting is taken from Tab. 1's own per-run indicators
   (the same numbers: a run's track does not depend on its batch), not rerun.
2. Which baseline and setting did the paper most likely use? :func:`paper_row_search` is a
   **hypothesis test, never a tuning**: it ranks the swept settings by their distance to the
   paper's printed Kalman row,

       d = sqrt( (1/4) sum_i ln(x_i / p_i)^2 ),

   over the four indicators i (x_i our mean, p_i the paper's, the times floored at one sampling
   period on both sides as for the ratios), a scale-free distance in which a factor of 2 off
   costs the same on every indicator (d = 0.69 for all four a factor 2 off). Nothing chosen by it
   enters any tracker's setting.
3. Is IMM too heavy for real time? :func:`filterpy_step_costs` times filterpy's own filters on
   one series, the yardstick for :func:`aptrack.speed.cost_table`'s numbers.

:func:`ratios_against` gives each tracker's paired indicator ratios against ``rls_pf`` for the
forest plot (:func:`aptrack.plots_baselines.forest`).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import evaluate as evaluate_mod
from . import experiment, report, trackers
from .configbase import frame_period

#: The indicators the paper-row distance runs over: all four of Tab. 1.
ROW_INDICATORS = evaluate_mod.INDICATORS
HYPOTHESIS = "hypothesis test: the setting closest to the paper's Kalman row, not a tuning"


def grid_points(grid: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    """Every combination of a grid's candidates (options sorted by name, as the tuning rule)."""
    names = sorted(grid)
    return [
        dict(zip(names, combo, strict=True))
        for combo in itertools.product(*(grid[n] for n in names))
    ]


def _subset(data: Mapping[str, np.ndarray], runs: int | None) -> np.ndarray:
    z = np.asarray(data["z"])
    return z if runs is None else z[:runs]


#: The ``sweep`` name of the rows that hold the paper's PF on the same runs, for reference
#: (:func:`aptrack.plots_baselines.sweep_figure`'s default ``reference``).
REFERENCE = "reference"


def check(cfg: Mapping[str, Any]) -> None:
    """What the schema cannot say of the ``baselines`` section (one-line ConfigError).

    Each sweep's variant is defined and filters measurements; each swept option is one its
    tracker declares, every value within the option's schema; a variant's ``tuned`` options
    are all swept (the sweep runs no tuning). (``runs`` beyond Tab. 1's: all of Tab. 1's.)
    """
    from .configbase import ConfigError

    for name, spec in cfg["baselines"]["sweeps"].items():
        where = f"baselines.sweeps.{name}"
        variant = spec["variant"]
        if variant not in cfg["variants"]:
            raise ConfigError(f"{where}.variant", f"{variant!r} is not a defined variant")
        method = cfg["variants"][variant]["method"]
        entry = trackers.entry(method)
        if entry.needs_truth:
            raise ConfigError(f"{where}.variant", f"{method!r} needs the truth, not measurements")
        declared = entry.all_options()
        for key, values in spec["grid"].items():
            if key not in declared:
                raise ConfigError(f"{where}.grid.{key}", f"not an option of tracker {method!r}")
            for v in values:
                try:
                    trackers.base.resolve_options(entry, {key: v})
                except ValueError as err:
                    raise ConfigError(f"{where}.grid.{key}", str(err)) from None
        for key in experiment.tuned_options(cfg["variants"][variant]):
            if key not in spec["grid"]:
                raise ConfigError(
                    f"{where}.grid", f"{key!r} is tuned in {variant!r}: sweep it, or an untuned "
                    "variant (the sweep runs no tuning)"
                )


def sweep(
    cfg: Mapping[str, Any],
    data: Mapping[str, np.ndarray],
    *,
    sweeps: Mapping[str, Mapping[str, Any]] | None = None,
    runs: int | None = None,
    axis: str | None = None,
    known: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Tab. 1's indicators of each baseline at every point of its sweeps' grids, open loop.

    Parameters
    ----------
    cfg : the validated config (``variants``, ``trackers``, ``metrics``, ``scenario``).
    data : the Monte Carlo measurements (``t``, ``truth``, ``z`` of shape (R, 2, T)).
    sweeps : ``{name: {"variant": v, "grid": {option: values}}}``; default
        ``baselines.sweeps``. Every combination of a grid's values is a point, the variant's
        other options as configured.
    runs : use only the first ``runs`` runs (paired: the same runs at every point); default
        ``baselines.runs`` (all of the data's where it holds fewer, as a small test config's).
    axis : the error axis; default ``metrics.tab1_axis``.
    known : Tab. 1's per-run indicators (:func:`per_run_from_npz` of
        ``data/indicators_runs.npz``), or None. With them a point at its variant's configured
        setting is read from them (``from_tab1`` 1) rather than rerun, and ``rls_pf``'s rows on
        the same runs are added under the sweep name :data:`REFERENCE`.
    progress : called with a line after each point (a job's log).

    Returns
    -------
    list of dict
        Long form, one row per sweep, grid point and indicator: one column per option swept
        in any sweep (empty where the row's does not set it), ``sweep``, ``variant``,
        ``method``, ``point``, ``setting`` (``option=value`` pairs), ``at_configured`` (1 at
        the variant's configured setting), ``from_tab1``, and
        :func:`aptrack.evaluate.summarise`'s ``indicator``, ``unit``, ``mean``, ``ci_low``,
        ``ci_high``, ``runs``.
    """
    sweeps = cfg["baselines"]["sweeps"] if sweeps is None else sweeps
    runs = cfg["baselines"]["runs"] if runs is None and "baselines" in cfg else runs
    axis = axis or cfg["metrics"]["tab1_axis"]
    h = frame_period(cfg)
    z = _subset(data, runs)
    R = z.shape[0]
    rows = []

    def summary(per_run: Mapping[str, Any], extra: dict[str, Any]) -> None:
        name = extra["variant"]
        for row in evaluate_mod.summarise({name: {axis: per_run[axis]}}, cfg):
            row.pop("tracker")
            rows.append({**extra, **row})

    for name, spec in sweeps.items():
        variant = spec["variant"]
        method, params = experiment.variant_spec(cfg, variant)
        for i, point in enumerate(grid_points(spec["grid"])):
            setting = ", ".join(f"{k}={v:g}" for k, v in point.items())
            extra = {"sweep": name, "variant": variant, "method": method, "point": i,
                     "setting": setting}
            configured = all(params.get(k) == v for k, v in point.items())
            extra["at_configured"] = int(configured)
            if known is not None and configured and variant in known:
                per_run = {axis: {k: v[:R] for k, v in known[variant][axis].items()}}
                summary(per_run, {**extra, "from_tab1": 1, **point})
                continue
            res = trackers.track(
                z, h, method, seed=experiment.tracker_seed(cfg), **{**params, **point}
            )
            per_run, _ = experiment.evaluate(
                data["truth"], data["t"], {variant: res.predicted}, cfg
            )
            summary(per_run[variant], {**extra, "from_tab1": 0, **point})
            if progress is not None:
                progress(f"{name} {setting}: done")
    if known is not None and "rls_pf" in known:
        per_run = {axis: {k: v[:R] for k, v in known["rls_pf"][axis].items()}}
        summary(per_run, {"sweep": REFERENCE, "variant": "rls_pf", "method": "rls_pf",
                          "point": 0, "setting": "as configured", "at_configured": 1,
                          "from_tab1": 1})
    # One column per option swept anywhere, empty where a row's sweep does not set it.
    options = list(dict.fromkeys(k for spec in sweeps.values() for k in spec["grid"]))
    return [{**dict.fromkeys(options, ""), **r} for r in rows]


def row_distance(means: Mapping[str, float], paper: Mapping[str, float], h: float) -> float:
    """D = sqrt(mean_i ln(x_i / p_i)^2) over Tab. 1's indicators (times floored at h)."""
    terms = []
    for ind in ROW_INDICATORS:
        x, p = float(means[ind]), float(paper[ind])
        if evaluate_mod.UNITS[ind] == "s":
            x, p = max(x, h), max(p, h)
        terms.append(math.log(x / p) ** 2)
    return math.sqrt(sum(terms) / len(terms))


def paper_row(tracker: str = "kalman") -> dict[str, float]:
    """The paper's printed Tab. 1 row of ``tracker`` (mrad, s), by indicator."""
    return {r["indicator"]: float(r[tracker]) for r in report.paper_tab1()}


def paper_row_search(
    sweep_rows: Sequence[Mapping[str, Any]],
    cfg: Mapping[str, Any],
    *,
    tracker: str = "kalman",
    extra: Sequence[Mapping[str, Any]] = (),
) -> list[dict[str, Any]]:
    """Rank every swept setting by its distance to the paper's ``tracker`` row (a hypothesis test).

    Parameters
    ----------
    sweep_rows : :func:`sweep`'s rows (every indicator of every point).
    cfg : the config (``frames.period_s`` floors the times).
    tracker : the paper's row matched: ``kalman`` (the question), or ``rls_pf``.
    extra : more rows in :func:`sweep`'s form (say, the default variants' own Tab. 1 rows
        from ``data/indicators.csv``, with ``variant`` and ``setting``), ranked alongside.

    Returns
    -------
    list of dict
        One row per setting, closest first: ``rank``, ``variant``, ``setting``, ``distance``,
        each indicator's mean and its ratio to the paper's value, and ``kind`` (:data:`HYPOTHESIS`).
    """
    h = frame_period(cfg)
    paper = paper_row(tracker)
    points: dict[tuple[str, str], dict[str, float]] = {}
    for r in (*sweep_rows, *extra):
        points.setdefault((r["variant"], r["setting"]), {})[r["indicator"]] = float(r["mean"])
    out = []
    for (variant, setting), means in points.items():
        if not all(ind in means for ind in ROW_INDICATORS):
            continue
        row: dict[str, Any] = {"variant": variant, "setting": setting}
        row["distance"] = row_distance(means, paper, h)
        for ind in ROW_INDICATORS:
            row[ind] = means[ind]
            row[f"{ind}_vs_paper"] = means[ind] / paper[ind]
        row["kind"] = HYPOTHESIS
        out.append(row)
    out.sort(key=lambda r: r["distance"])
    for i, r in enumerate(out):
        r["rank"] = i + 1
    return out


# Read by the baselines' forest plot; they live in evaluate, which imports no tracker, so that the
# pipeline's ratio stage does not wait for the compiled kernels.
ratios_against = evaluate_mod.ratios_against
per_run_from_npz = evaluate_mod.per_run_from_npz


def filterpy_step_costs(h: float, *, steps: int = 1000, repeats: int = 3) -> dict[str, float]:
    """Seconds per step of filterpy's own filters on one series: the yardstick for ours.

    ``KalmanFilter`` on the constant-acceleration model (``kalman``), a 2-mode
    ``IMMEstimator`` (cv + ca, as the default ``imm``) and ``GHKFilter`` (``ghk``), each
    predict + update per step on a smooth angle with 0.2 mrad noise, median of ``repeats``.
    """
    from filterpy.common import Q_continuous_white_noise
    from filterpy.gh import GHKFilter
    from filterpy.kalman import IMMEstimator, KalmanFilter

    d = trackers.DEFAULTS
    t = np.arange(steps) * h
    z = 0.3 + 0.05 * np.sin(0.3 * t) + 2e-4 * np.random.default_rng(0).standard_normal(steps)
    R = np.array([[d["meas_std"] ** 2]])
    F_ca, _, _, Q_ca = trackers.transition(0.0, 0.0, h, d["process_noise"])

    def kf(F: np.ndarray, Q: np.ndarray) -> KalmanFilter:
        f = KalmanFilter(dim_x=3, dim_z=1)
        f.x = np.array([[z[0]], [0.0], [0.0]])
        f.P = np.diag(np.asarray(d["prior_std"]) ** 2)
        f.F, f.Q, f.H, f.R = F, Q, np.eye(1, 3), R
        return f

    def run_kf() -> None:
        f = kf(F_ca, Q_ca)
        for zk in z:
            f.predict()
            f.update(zk)

    F_cv = np.array([[1.0, h, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    Q_cv = np.zeros((3, 3))
    Q_cv[:2, :2] = Q_continuous_white_noise(2, h, d["cv_process_noise"])

    def run_imm() -> None:
        est = IMMEstimator([kf(F_cv, Q_cv), kf(F_ca, Q_ca)], np.array(d["mode_prior"]),
                           np.array(d["mode_transition"]))
        for zk in z:
            est.predict()
            est.update(zk)

    def run_ghk() -> None:
        g, hh, k = trackers.ghk.gains(d)
        f = GHKFilter(x=z[0], dx=0.0, ddx=0.0, dt=h, g=g, h=hh, k=k)
        for zk in z:
            f.update(zk)

    out = {}
    for name, fn in (("KalmanFilter", run_kf), ("IMMEstimator", run_imm), ("GHKFilter", run_ghk)):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        out[name] = float(np.median(times)) / steps
    return out


def indicator_rows(
    per_run: Mapping[str, Any], cfg: Mapping[str, Any], axis: str | None = None
) -> list[dict[str, Any]]:
    """Tab. 1's indicators of every tracker on ``axis``, ``mean [CI]`` strings, one row each."""
    axis = axis or cfg["metrics"]["tab1_axis"]
    summary = evaluate_mod.summarise({v: {axis: a[axis]} for v, a in per_run.items()}, cfg)
    rows: dict[str, dict[str, Any]] = {}
    for r in summary:
        row = rows.setdefault(r["tracker"], {"tracker": r["tracker"], "runs": r["runs"]})
        digits = 2 if r["unit"] == "mrad" else 1
        row[f"{r['indicator']} / {r['unit']}"] = report.with_ci(
            r["mean"], r["ci_low"], r["ci_high"], digits
        )
    return list(rows.values())


def variant_rows(per_run: Mapping[str, Any], cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every Tab. 1 variant's own means, in :func:`sweep`'s form (setting ``as configured``)."""
    axis = cfg["metrics"]["tab1_axis"]
    summary = evaluate_mod.summarise({v: {axis: a[axis]} for v, a in per_run.items()}, cfg)
    return [{**r, "variant": r["tracker"], "setting": "as configured"} for r in summary]


def paper_row_table(
    per_run: Mapping[str, Any], cfg: Mapping[str, Any], sweep_rows: Sequence[Mapping] = ()
) -> list[dict[str, Any]]:
    """The paper-row search over the Tab. 1 variants and the swept settings, as table rows.

    ``sweep_rows``: :func:`sweep`'s rows (read back from its CSV) if the sweep has been run.
    The Tab. 1 variant ``rls_pf`` is left out: the question is which *baseline* the paper ran.
    """
    extra = [r for r in variant_rows(per_run, cfg) if r["variant"] != "rls_pf"]
    # The sweep's points read from Tab. 1 are ranked already, on all of its runs.
    swept = [r for r in sweep_rows if str(r.get("from_tab1", 0)) != "1"]
    return _ranked_table(paper_row_search(swept, cfg, extra=extra))


def closed_paper_row_table(
    summary: Sequence[Mapping[str, str]], cfg: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """The paper-row search repeated in the closed loop, over its variants (a hypothesis test).

    ``summary``: the closed loop's indicator rows (``data/closed/indicators.csv``: ``tracker``,
    ``axis``, ``indicator``, ``mean``). In the closed loop response time and time out of lock
    are measured, so all four of the paper's numbers enter the distance for real. ``rls_pf``
    (the paper's own PF) and the oracle (no tracker) are left out.
    """
    axis = cfg["metrics"]["tab1_axis"]
    rows = [
        {**r, "variant": r["tracker"], "setting": "closed loop, as configured"}
        for r in summary
        if r["axis"] == axis and r["tracker"] not in ("rls_pf", "oracle")
    ]
    return _ranked_table(paper_row_search((), cfg, extra=rows))


def _ranked_table(ranked: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [
        {
            "rank": r["rank"],
            "variant": r["variant"],
            "setting": r["setting"],
            "distance": f"{r['distance']:.2f}",
            **{f"{ind} (x paper)": f"{r[ind]:.2f} ({r[f'{ind}_vs_paper']:.2f})"
               for ind in ROW_INDICATORS},
        }
        for r in ranked
    ]


def saved_sweep(path: str) -> list[dict[str, str]]:
    """:func:`sweep`'s rows from their CSV, or no rows if the sweep stage has not written it."""
    from pathlib import Path

    return report.read_csv(path) if Path(path).exists() else []
