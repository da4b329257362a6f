"""The airborne study: the closed loop's trackers with the terminal's base still and moving.

The config's ``airborne`` section names a platform (``platforms``), the stabilisation modes to
run it with (:mod:`aptrack.airborne`), the variants, the run count and the beam
(:mod:`aptrack.link`). Each variant runs on the first ``runs`` runs of Tab. 1's closed loop, the
same camera noise and tracker seed, once per mode with the base moving; the still condition is
those runs of Tab. 1's closed loop itself (run i of a batch is run i alone, so they pair), and
at a sweep point (``airborne.sweeps``, dotted overrides as the loop's sweeps) it is rerun at the
point's settings. Every tracker sees the same base motion in a condition (paired).

Rows: per condition, variant and indicator on the radial error (Tab. 1's four and the link's
``within_3db`` fraction and ``longest_outage_s``), mean and CI over runs; the paired ratios of
the sweep variants against the first; and the servo's disturbance rejection at the platform's
frequencies (:func:`aptrack.airborne.rejection_rows`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import airborne, evaluate, experiment, link, loop
from . import config as config_mod

LINK_INDICATORS = ("within_3db", "longest_outage_s")
STILL = "still"


def point_config(cfg: Mapping[str, Any], sweep: str | None, point: int) -> dict:
    """The config of the study's main point (``sweep`` None) or of an ``airborne.sweeps`` point."""
    if sweep is None:
        return dict(cfg)
    return config_mod.apply_overrides(cfg, cfg["airborne"]["sweeps"][sweep][point])


def conditions(cfg: Mapping[str, Any]) -> list[str]:
    """The still condition, then ``<platform>_<mode>`` for each stabilisation mode."""
    a = cfg["airborne"]
    return [STILL] + [f"{a['platform']}_{m}" for m in a["stabilisation"]]


def link_per_run(radial: np.ndarray, t: np.ndarray, cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The link's indicators of each run's radial error, from the end of the start-up on."""
    a = cfg["airborne"]
    out = link.link_indicators(
        radial,
        t,
        float(a["divergence_mrad"]) * 1e-3,
        float(a["threshold_db"]),
        start=float(cfg["loop"]["startup_s"]),
    )
    return {"within_3db": out["within"], "longest_outage_s": out["longest_outage_s"]}


def run(
    cfg: Mapping[str, Any],
    data: Mapping[str, np.ndarray],
    still: Mapping[str, np.ndarray] | None = None,
    tuning: str | None = None,
) -> dict[str, dict[str, np.ndarray]]:
    """Pointing of every variant in every condition: ``{condition: {variant: (runs, 2, T)}}``.

    ``data`` are Tab. 1's measurements; ``still`` the closed loop's pointing of the variants on
    all Tab. 1 runs (None: rerun still at these settings).
    """
    a = cfg["airborne"]
    runs = int(a["runs"])
    sub = {k: (v[:runs] if k == "z" else v) for k, v in data.items()}
    out: dict[str, dict[str, np.ndarray]] = {STILL: {}}
    for v in a["variants"]:
        if still is not None:
            out[STILL][v] = np.asarray(still[v])[:runs]
        else:
            out[STILL][v] = experiment.run_closed(cfg, v, sub, tuning).pointing
    for mode, name in zip(a["stabilisation"], conditions(cfg)[1:], strict=True):
        moving = config_mod.apply_overrides(
            cfg, {"loop.platform": a["platform"], "loop.stabilisation": mode}
        )
        out[name] = {
            v: experiment.run_closed(moving, v, sub, tuning).pointing for v in a["variants"]
        }
    return out


def rows(
    cfg: Mapping[str, Any],
    data: Mapping[str, np.ndarray],
    pointing: Mapping[str, Mapping[str, np.ndarray]],
    extra: Mapping[str, Any] | None = None,
) -> tuple[list[dict], list[dict]]:
    """Indicator rows and paired-ratio rows of :func:`run`'s pointing (radial error)."""
    t, truth = data["t"], data["truth"]
    axis = "radial"
    ind_rows, ratio_rows = [], []
    first, *rest = cfg["airborne"]["variants"]
    for cond, by_variant in pointing.items():
        per_run, errors = experiment.evaluate(truth, t, by_variant, cfg)
        for v in by_variant:
            per_run[v][axis].update(link_per_run(errors[v][axis], t, cfg))
        for v, axes in per_run.items():
            for ind in (*evaluate.INDICATORS, *LINK_INDICATORS):
                x = np.asarray(axes[axis][ind], dtype=float)
                x = x * evaluate.SCALE[ind] if ind in evaluate.SCALE else x
                mean, lo, hi = evaluate.mean_ci(x, cfg)
                ind_rows.append(
                    {
                        **(extra or {}),
                        "condition": cond,
                        "tracker": v,
                        "indicator": ind,
                        "mean": mean,
                        "ci_low": lo,
                        "ci_high": hi,
                        "runs": x.size,
                    }
                )
        for other in rest:
            for r in evaluate.ratios(per_run, cfg, other, first, config_mod.frame_period(cfg)):
                if r["axis"] == axis:
                    ratio_rows.append({**(extra or {}), "condition": cond, **r})
    return ind_rows, ratio_rows


def _servo_options(cfg: Mapping[str, Any]) -> dict[str, Any]:
    keep = (*loop.SERVO_KEYS, "base_rate_bandwidth_hz")
    return {k: v for k, v in experiment.loop_options(cfg).items() if k in keep}


def rejection(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The servo's disturbance rejection at the study platform's frequencies (dB)."""
    name = cfg["airborne"]["platform"]
    opts = _servo_options(cfg)
    return airborne.rejection_rows(cfg["platforms"][name], config_mod.frame_period(cfg), **opts)


#: The highest bandwidth a loop closed on the fine camera can have, as a fraction of its frame
#: rate: the config's ceiling for a sampled loop (loop.bandwidth_hz's reason), which the
#: gimbal's servo sits at already. A fast steering mirror driven by the same camera could not
#: go beyond it; what lies above it is what a mirror with a sensor of its own would be for.
CAMERA_LOOP_CEILING = 0.1


def los_rms_rows(cfg: Mapping[str, Any], n_frames: int) -> list[dict[str, Any]]:
    """The expected line-of-sight disturbance rms per mode (urad), before any tracker acts.

    ``los_rms_urad``: all of it; ``above_camera_urad``: its part above
    :data:`CAMERA_LOOP_CEILING` times the frame rate (column ``camera_ceiling_hz``).
    """
    name = cfg["airborne"]["platform"]
    opts = _servo_options(cfg)
    h = config_mod.frame_period(cfg)
    ceiling = CAMERA_LOOP_CEILING / h
    p = cfg["platforms"][name]
    return [
        {
            "stabilisation": mode,
            "los_rms_urad": 1e6 * airborne.los_rms(p, h, n_frames, mode, **opts),
            "above_camera_urad": 1e6
            * airborne.los_rms(p, h, n_frames, mode, f_min=ceiling, **opts),
            "camera_ceiling_hz": ceiling,
        }
        for mode in airborne.STABILISATION
    ]


#: The hand-over study's indicators besides Tab. 1's: re-acquisition after a blackout, how often
#: the coarse camera took the gimbal from the tracker, and how long it drove.
HANDOVER_INDICATORS = (
    "lose_tracking",
    "response_time",
    "reacquisition_time",
    "rmse",
    "handovers",
    "coarse_s",
)
SENSORS = ("single", "two_stage")


NO_HANDBACK = "-"


def handbacks(cfg: Mapping[str, Any], study: Mapping[str, Any] | None = None) -> list[str]:
    """The two-stage sensor's hand-backs a study runs.

    ``study``'s ``handbacks`` (default study: ``airborne.handover``), or the loop's own
    (``loop.handback``).
    """
    from . import twostage

    own = cfg["loop"].get("handback", twostage.DEFAULTS["handback"])
    study = cfg["airborne"]["handover"] if study is None else study
    return list(study.get("handbacks") or [own])


def handover_points(
    cfg: Mapping[str, Any], study: Mapping[str, Any] | None = None
) -> list[tuple[str, str, str, str, dict]]:
    """(case, condition, sensor, hand-back, config) of every point of a study.

    ``study``: ``airborne.handover`` (None) or :func:`matrix_study`. The single camera has no
    hand-back (``-``); the two-stage sensor runs each of :func:`handbacks`.
    """
    a = cfg["airborne"]
    study = a["handover"] if study is None else study
    out = []
    for case, overrides in study["cases"].items():
        for cond in study["conditions"]:
            base = {} if cond == STILL else {"loop.platform": a["platform"]}
            base.update({} if cond == STILL else {"loop.stabilisation": cond})
            name = STILL if cond == STILL else f"{a['platform']}_{cond}"
            for sensor in SENSORS:
                for back in [NO_HANDBACK] if sensor == "single" else handbacks(cfg, study):
                    point = {**base, **overrides, "loop.sensor": sensor}
                    point.update({} if back == NO_HANDBACK else {"loop.handback": back})
                    pcfg = config_mod.apply_overrides(cfg, point)
                    out.append((case, name, sensor, back, pcfg))
    return out


#: The every-tracker matrix's indicators: Tab. 1's four, the link's two, and the hand-over's.
MATRIX_INDICATORS = (*evaluate.INDICATORS, *LINK_INDICATORS, "handovers", "coarse_s")
#: The matrix's one case: Tab. 1's own start (its initial offset, no blackout).
MATRIX_CASE = "plain"


def matrix_study(cfg: Mapping[str, Any]) -> dict[str, Any] | None:
    """``airborne.matrix`` as a hand-over study of one case (None: no matrix).

    Every variant of ``airborne.matrix.variants`` in each of its conditions, with the fine
    camera alone and with the two-stage sensor at the loop's own hand-back, on Tab. 1's start.
    """
    m = (cfg.get("airborne") or {}).get("matrix")
    if not m:
        return None
    return {**m, "cases": {MATRIX_CASE: {}}, "handbacks": None}


def run_matrix(
    cfg: Mapping[str, Any], data: Mapping[str, np.ndarray], tuning: str | None = None
) -> list[dict[str, Any]]:
    """Every tracker with the platform still and moving, single camera and two-stage.

    Rows as :func:`run_handover`'s (case ``plain``), with :data:`MATRIX_INDICATORS`; none
    without ``airborne.matrix``.
    """
    study = matrix_study(cfg)
    if study is None:
        return []
    return run_handover(cfg, data, tuning, study, MATRIX_INDICATORS)


def run_handover(
    cfg: Mapping[str, Any],
    data: Mapping[str, np.ndarray],
    tuning: str | None = None,
    study: Mapping[str, Any] | None = None,
    indicators: tuple[str, ...] = HANDOVER_INDICATORS,
) -> list[dict[str, Any]]:
    """The hand-over study's rows: mean and CI per point, variant and indicator.

    A point is a case, condition, sensor and hand-back (:func:`handover_points`); ``study``:
    ``airborne.handover`` (None) or :func:`matrix_study`'s.

    Each point runs the variants on the first ``runs`` runs over the first ``duration_s`` of
    Tab. 1's closed loop (radial error). ``handovers``: times the coarse camera took the gimbal
    from the tracker (0 with the single camera); ``coarse_s``: the time it drove, the initial
    acquisition included; ``reacquisition_time`` after a case's blackout
    (:func:`aptrack.evaluate.reacquisition`); the link's indicators (:func:`link_per_run`).
    """
    study = cfg["airborne"]["handover"] if study is None else study
    h = config_mod.frame_period(cfg)
    n = min(data["t"].size, round(float(study["duration_s"]) / h))
    runs = int(study["runs"])
    sub = {
        "t": data["t"][:n],
        "truth": data["truth"][..., :n],
        "z": data["z"][:runs, ..., :n],
    }
    out = []
    link_wanted = any(name in LINK_INDICATORS for name in indicators)
    for case, cond, sensor, back, pcfg in handover_points(cfg, study):
        blackout = pcfg["loop"].get("blackout_s")
        gap_end = None if blackout is None else float(blackout[1])
        results = {v: experiment.run_closed(pcfg, v, sub, tuning) for v in study["variants"]}
        pointing = {v: r.pointing for v, r in results.items()}
        per_run, errors = experiment.evaluate(sub["truth"], sub["t"], pointing, pcfg, gap_end)
        for v, r in results.items():
            ind = per_run[v]["radial"]
            if link_wanted:
                ind.update(link_per_run(errors[v]["radial"], sub["t"], pcfg))
            coarse = np.zeros_like(r.visible) if r.coarse is None else r.coarse
            ind["handovers"] = (np.diff(coarse.astype(int), axis=-1) == 1).sum(axis=-1) * 1.0
            ind["coarse_s"] = coarse.sum(axis=-1) * h
            for name in indicators:
                if name not in ind:
                    continue
                x = np.asarray(ind[name], dtype=float) * evaluate.SCALE.get(name, 1.0)
                mean, lo, hi = evaluate.mean_ci(x, cfg)
                out.append(
                    {
                        "case": case,
                        "condition": cond,
                        "sensor": sensor,
                        "handback": back,
                        "tracker": v,
                        "indicator": name,
                        "mean": mean,
                        "ci_low": lo,
                        "ci_high": hi,
                        "runs": x.size,
                    }
                )
    return out
