"""Real motion: Tab. 1 of every tracker on aircraft and satellite trajectories, open loop.

The paper's verdict rests on one path, a laser spot on a wall whose angular acceleration stays
under 2 mrad/s^2 but for its last 5 s (17 mrad/s^2). The trajectories of the config's
``trajectories`` section (:func:`aptrack.trajectory.load`: the wall path itself, recorded ADS-B
flights, satellite passes, a user's CSV) are each measured by the paper's sensor
(``measurement.meas_std_mrad`` per axis, ``real_motion.runs`` paired runs) and tracked by every
``real_motion`` variant, exactly as Tab. 1 is (:func:`aptrack.experiment.run_variant`, the same
tracker seed), and scored by the one evaluation path (:func:`aptrack.experiment.evaluate`).

Seeds. Trajectory ``name``'s noise comes from ``np.random.SeedSequence((seed, w0, w1, w2,
w3))``, the w the first four 32-bit words of SHA-256(name): a stream of its own, distinct from
every stream :mod:`aptrack.measure` spawns from ``seed``, so adding, removing or renaming one
trajectory leaves every other trajectory's data unchanged. Run i is the i-th child, as in
:func:`aptrack.measure.measurements`.

Divergence. A run *diverged* when its tracking error went beyond :data:`DIVERGED_FOV` fields of
view after its first lock, or it never locked: a fine-tracking loop does not pull in a target
ten FOVs away (it is back to acquisition). A run that only *lost lock* spent some time outside
one FOV and came back. For each tracker and trajectory :func:`diagnose` measures what the
trajectory was doing where the runs first left the FOV (angular rate and acceleration, the
azimuth rate of the keyhole, how far the acceleration changed within a second against what the
trackers' process noise lets it: sqrt(q x 1 s)) and what the identified (a, b) were, which is
what the report's words (:func:`verdict_text`) explain divergence with.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import evaluate as evaluate_mod
from . import experiment, trajectory
from .configbase import ConfigError, frame_period

#: Error beyond which a run counts as diverged, in fields of view (module docstring).
DIVERGED_FOV = 10.0
#: The span over which the acceleration change is compared with the process noise, s.
ACCEL_SPAN_S = 1.0
AXES = ("azimuth", "elevation")


# ----------------------------------------------------------------------------- config


def names(cfg: Mapping[str, Any]) -> list[str]:
    """The trajectories of the config, in its order."""
    return list(cfg.get("trajectories") or {})


def entry(cfg: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Trajectory ``name``'s entry, a ``wall`` source given the config's own scenario section."""
    if name not in (cfg.get("trajectories") or {}):
        raise ConfigError("trajectories", f"no trajectory named {name!r}; defined: {names(cfg)}")
    spec = dict(cfg["trajectories"][name])
    if spec.get("source") == "wall" and "scenario" not in spec:
        spec["scenario"] = cfg["scenario"]
    return spec


def sections(
    cfg: Mapping[str, Any], name: str | None, *keys: str, variant: str | None = None
) -> str:
    """What a stage of trajectory ``name`` reads, as canonical JSON: the rerun trigger.

    Its entry and the frame period, the config ``keys`` (dotted for a part of a section:
    ``real_motion.runs``) and a ``variant``'s definition. Another trajectory's entry is never
    in it, so changing or adding one reruns only its own jobs.
    """
    out: dict[str, Any] = {"h": frame_period(cfg)}
    if name is not None:
        out["trajectory"] = entry(cfg, name)
    for key in keys:
        node: Any = cfg
        for part in key.split("."):
            node = node[part]
        out[key] = node
    if variant is not None:
        out["variant"] = cfg["variants"][variant]
    return json.dumps(out, sort_keys=True, separators=(",", ":"))


def variants(cfg: Mapping[str, Any]) -> list[str]:
    """The variants run on every trajectory (``real_motion.variants``)."""
    return list(cfg["real_motion"]["variants"])


def tracked(cfg: Mapping[str, Any]) -> list[str]:
    """The trajectories the trackers run on: all but ``real_motion.untracked``.

    An untracked trajectory is still sampled and measured: its statistics stand beside the
    others' (the paper's path, whose Tab. 1 in both loops is the pipeline's own) and the cost
    section times the PF on its measurements. A name the section lacks is ignored.
    """
    skip = set((cfg.get("real_motion") or {}).get("untracked") or [])
    return [n for n in names(cfg) if n not in skip]


def closed_variants(cfg: Mapping[str, Any]) -> list[str]:
    """The variants run in the closed loop on the trajectories (``real_motion.closed``)."""
    return list(((cfg.get("real_motion") or {}).get("closed") or {}).get("variants") or [])


def closed_names(cfg: Mapping[str, Any]) -> list[str]:
    """The trajectories run in the closed loop: every tracked one, when it has variants."""
    return tracked(cfg) if closed_variants(cfg) else []


def interpolation_names(cfg: Mapping[str, Any]) -> list[str]:
    """The trajectories whose interpolation is compared with the second method: the ADS-B ones."""
    if not ((cfg.get("real_motion") or {}).get("interpolation") or {}).get("variants"):
        return []
    return [n for n in tracked(cfg) if cfg["trajectories"][n].get("source") == "adsb"]


#: The loop section's keys that are the pipeline's, not the loop's (a closed job's trigger
#: leaves them out: changing Tab. 1's closed-loop variants reruns no trajectory).
_PIPELINE_LOOP_KEYS = ("mode", "variants", "sweeps", "sweep_variants")


def closed_config(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The config the trajectories' closed loop runs on: ``real_motion.closed.overrides`` applied.

    The overrides are dotted ``loop.*`` keys (``{loop.sensor: two_stage}``): the trajectories'
    loop may differ from Tab. 1's, its trackers may not.
    """
    from .configbase import apply_overrides

    overrides = ((cfg.get("real_motion") or {}).get("closed") or {}).get("overrides") or {}
    return apply_overrides(cfg, overrides) if overrides else dict(cfg)


def closed_sections(cfg: Mapping[str, Any], name: str, variant: str) -> str:
    """What a closed-loop job on trajectory ``name`` reads, as canonical JSON (its trigger).

    Its trajectory's entry, the noise (seed, sensor, runs), the loop's own keys (with
    ``real_motion.closed.overrides``) and the platform they name, the shared tracker options and
    the variant's definition (``oracle``: none).
    """
    cfg = closed_config(cfg)
    loop = {k: v for k, v in cfg["loop"].items() if k not in _PIPELINE_LOOP_KEYS}
    platform = loop.get("platform")
    out = json.loads(
        sections(cfg, name, "seed", "measurement.meas_std_mrad", "trackers")
    )
    out.update(
        loop=loop,
        platform=None if platform is None else cfg["platforms"][platform],
        variant=cfg["variants"].get(variant, variant),
    )
    return json.dumps(out, sort_keys=True, separators=(",", ":"))


# ----------------------------------------------------------------------------- stages


def build(cfg: Mapping[str, Any], name: str) -> dict[str, np.ndarray]:
    """The trajectory stage: the angles at the frame period and their statistics, as arrays.

    Returns
    -------
    dict
        ``t``, ``azimuth``, ``elevation`` (T,), rad and s; ``statistics`` (K,) and
        ``statistics_names`` (K,) (:func:`aptrack.trajectory.statistics`, plus the keyhole's
        for a pass); ``source`` the provenance as JSON; ``segment_starts`` where marked
        (:func:`aptrack.trajectory.from_arrays` reads the trajectory back).
    """
    traj = trajectory.load(entry(cfg, name), frame_period(cfg), name)
    stats = trajectory.statistics(traj)
    for key, value in trajectory.keyhole(traj).items():
        stats.setdefault(f"keyhole_{key}", value)
    out = {
        "t": traj.t,
        "azimuth": traj.azimuth,
        "elevation": traj.elevation,
        "statistics_names": np.array(list(stats)),
        "statistics": np.array(list(stats.values()), dtype=float),
        "source": np.array(json.dumps(traj.source, sort_keys=True)),
    }
    if traj.segment_starts is not None:
        out["segment_starts"] = np.asarray(traj.segment_starts, dtype=float)
    return out


def statistics(data: Mapping[str, np.ndarray]) -> dict[str, float]:
    """The statistics a trajectory file holds, by name."""
    return {
        str(k): float(v) for k, v in zip(data["statistics_names"], data["statistics"], strict=True)
    }


def noise_seed(seed: int, name: str) -> np.random.SeedSequence:
    """The root of trajectory ``name``'s measurement noise (module docstring)."""
    digest = hashlib.sha256(name.encode()).digest()
    words = [int.from_bytes(digest[4 * i : 4 * i + 4], "little") for i in range(4)]
    return np.random.SeedSequence([int(seed), *words])


def measurements(
    data: Mapping[str, np.ndarray], cfg: Mapping[str, Any], name: str
) -> dict[str, np.ndarray]:
    """``real_motion.runs`` noisy measurements of a trajectory: ``t``, ``truth`` (2, T), ``z``.

    The sensor of :func:`aptrack.measure.measurements` (white Gaussian noise of
    ``measurement.meas_std_mrad`` per axis, no faults), on the trajectory's own stream.
    """
    truth = np.stack([data["azimuth"], data["elevation"]])
    sigma = float(cfg["measurement"]["meas_std_mrad"]) * 1e-3
    runs = int(cfg["real_motion"]["runs"])
    noise = np.stack(
        [
            np.random.default_rng(s).standard_normal(truth.shape)
            for s in noise_seed(int(cfg["seed"]), name).spawn(runs)
        ]
    )
    return {"t": data["t"], "truth": truth, "z": truth[None] + sigma * noise}


def track(cfg: Mapping[str, Any], variant: str, z: np.ndarray) -> dict[str, np.ndarray]:
    """One variant on a trajectory's measurements, with the config's tracker seed.

    Returns ``predicted``, for an identifying variant ``params`` (float32), and its diagnostic
    counters as ``info_<name>``.
    """
    if variant not in variants(cfg):
        raise ConfigError("real_motion.variants", f"{variant!r} is not among them")
    _, res = experiment.run_variant(cfg, variant, z)
    out = {"predicted": res.predicted}
    if res.params is not None:
        out["params"] = res.params.astype(np.float32)
    for key, value in res.info.items():
        out[f"info_{key}"] = np.asarray(value)
    return out


def track_closed(
    cfg: Mapping[str, Any], variant: str, meas: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """One variant in the closed pointing loop on a trajectory's runs: ``pointing``, ``visible``.

    :func:`aptrack.experiment.run_closed`, as Tab. 1's closed loop runs the paper's path: the
    camera's noise of run i is the open loop's measurement noise of run i (paired), the tracker
    seed the config's, the servo, camera and start-up the ``loop`` section's
    (:func:`closed_config`: with ``real_motion.closed.overrides``).
    """
    if variant not in closed_variants(cfg):
        raise ConfigError("real_motion.closed.variants", f"{variant!r} is not among them")
    res = experiment.run_closed(closed_config(cfg), variant, meas)
    return {"pointing": res.pointing, "visible": res.visible}


# ----------------------------------------------------------------------------- metrics


def metrics(
    cfg: Mapping[str, Any],
    name: str,
    data: Mapping[str, np.ndarray],
    meas: Mapping[str, np.ndarray],
    tracks: Mapping[str, Mapping[str, np.ndarray]],
) -> dict[str, Any]:
    """Tab. 1 of a trajectory: indicators, paired ratios, error bands and the diagnosis.

    Returns
    -------
    dict
        ``indicators``: summary rows (:func:`aptrack.evaluate.summarise`, every variant, axis
        and indicator, 95% CIs) with a ``trajectory`` column; ``ratios``: each variant over
        ``rls_pf`` (over the first variant where ``rls_pf`` did not run; paired bootstrap);
        ``bands``: the figure's data (median and 5-95% band of every variant's error per axis,
        rad); ``diagnostics``: :func:`diagnose`'s rows.
    """
    t, truth = meas["t"], meas["truth"]
    predictions = {v: tracks[v]["predicted"] for v in tracks}
    per_run, errors = experiment.evaluate(truth, t, predictions, cfg)
    extra = {"trajectory": name}
    rows = evaluate_mod.summarise(per_run, cfg, extra)
    # each tracker over the paper's PF, or over the first tracker where the PF did not run
    den = "rls_pf" if "rls_pf" in per_run else next(iter(per_run))
    pairs = [(v, den) for v in per_run if v != den]
    ratio_rows = experiment.ratio_rows(per_run, cfg, pairs, extra)
    bands: dict[str, np.ndarray] = {"t": t}
    for v, err in errors.items():
        for axis, e in err.items():
            # a diverged run's errors may be inf or NaN: they belong in the band's tails
            p05, med, p95 = np.percentile(
                np.nan_to_num(e, nan=np.inf), [5, 50, 95], axis=0, method="nearest"
            )
            bands[f"{v}__{axis}__median"] = med
            bands[f"{v}__{axis}__p05"] = p05
            bands[f"{v}__{axis}__p95"] = p95
    diag = diagnose(cfg, name, data, per_run, errors, tracks)
    return {"indicators": rows, "ratios": ratio_rows, "bands": bands, "diagnostics": diag}


def accel_change(x: np.ndarray, h: float, span: float = ACCEL_SPAN_S) -> np.ndarray:
    """|x''(t + span/2) - x''(t - span/2)| of a sampled angle (central differences), rad/s^2.

    Within span / 2 of either end the span stops at the end.

    Under the trackers' white-jerk model of PSD q the acceleration changes over ``span`` by a
    normal amount of std sqrt(q span): the ratio of the two says how far a trajectory's
    acceleration moved beyond what the process noise allows.
    """
    acc = np.gradient(np.gradient(x, h), h)
    k = max(1, round(span / (2 * h)))
    # within span / 2 of an end the span is cut short at the end (a lower bound of the change)
    i = np.arange(acc.size)
    return np.abs(acc[np.minimum(i + k, acc.size - 1)] - acc[np.maximum(i - k, 0)])


def diverged_runs(ind: Mapping[str, np.ndarray], fov: float) -> np.ndarray:
    """Which runs diverged (module docstring), from one axis' per-run indicators; ``fov`` rad."""
    margin = ind["error_margin"]
    return (margin > DIVERGED_FOV * fov) | ~np.isfinite(margin) | (ind["acquired"] < 0.5)


def diagnose(
    cfg: Mapping[str, Any],
    name: str,
    data: Mapping[str, np.ndarray],
    per_run: Mapping[str, Any],
    errors: Mapping[str, Mapping[str, np.ndarray]],
    tracks: Mapping[str, Mapping[str, np.ndarray]],
) -> list[dict[str, Any]]:
    """Per variant: how many runs lost lock and diverged, where, and what the motion did there.

    Each row: ``runs_lost`` (lose-tracking time > 0), ``runs_diverged`` (module docstring),
    ``first_loss_s`` (median over the runs that lost lock of the first time the radial error
    left the FOV after the first lock), and at that time (median over those runs): the true
    ``azimuth_rate`` and the line of sight's ``sky_rate`` (rad/s), ``accel`` (the larger axis'
    |x''|, rad/s^2), ``accel_change_q`` (the larger axis' acceleration change within a second
    over sqrt(q x 1 s), q the variant's process noise; empty for the oracle, which has none)
    and ``elevation`` (rad); for identifying variants ``a`` (1/s) and ``b``
    (rad/s^3) in use on the axis that accelerated more; for the diverged runs that end out of
    the FOV, the median time they left it for good (``final_loss_s``, after their last frame
    inside) and the ``final_sky_rate`` (rad/s) and ``final_accel`` (rad/s^2) there; the
    counters of re-initialisations and collapse rescues summed over runs. Also the
    trajectory's own ``accel_change_q_max`` and ``jerk_max`` (the larger axis' largest |third
    derivative|, rad/s^3, central differences).
    """
    h = frame_period(cfg)
    fov = float(cfg["metrics"]["fov_mrad"]) * 1e-3
    t = data["t"]
    truth = {"azimuth": data["azimuth"], "elevation": data["elevation"]}
    rate_az = np.gradient(truth["azimuth"], h)
    sky_rate = trajectory.sky_motion(truth["azimuth"], truth["elevation"], h)[0]
    acc = {a: np.abs(np.gradient(np.gradient(truth[a], h), h)) for a in AXES}
    change = {a: accel_change(truth[a], h) for a in AXES}
    jerk = max(
        float(np.max(np.abs(np.gradient(np.gradient(np.gradient(truth[a], h), h), h))))
        for a in AXES
    )
    rows = []
    for v in errors:
        if v in cfg["variants"]:
            method, params = experiment.variant_spec(cfg, v)
            q = params.get("pf_process_noise") if method == "rls_pf" else None
            q = float(q if q is not None else params["process_noise"])
        else:  # the closed loop's oracle: no tracker, no process noise
            q = math.nan
        allow = math.sqrt(q * ACCEL_SPAN_S)
        radial = errors[v]["radial"]
        ind = per_run[v]["radial"]
        lost = ind["lose_tracking"] > 0
        diverged = diverged_runs(ind, fov)
        first = []
        for r in np.flatnonzero(lost):
            inside = np.flatnonzero(radial[r] <= fov)
            if inside.size == 0:
                continue
            out = np.flatnonzero((radial[r] > fov) | ~np.isfinite(radial[r]))
            out = out[out > inside[0]]
            if out.size:
                first.append((int(r), int(out[0])))
        # a diverged run that ends out of the FOV: where it left for good (after its last
        # frame inside), which in the closed loop can be long after a first loss at hand-over
        final = []
        for r in np.flatnonzero(diverged):
            inside = np.flatnonzero(radial[r] <= fov)
            if inside.size and inside[-1] < radial.shape[1] - 1:
                final.append(int(inside[-1]) + 1)
        row: dict[str, Any] = {
            "trajectory": name,
            "tracker": v,
            "runs": int(radial.shape[0]),
            "runs_lost": int(lost.sum()),
            "runs_diverged": int(diverged.sum()),
            "process_noise": q if math.isfinite(q) else "",
            "accel_change_q_max": float(max(change[a].max() for a in AXES) / allow)
            if math.isfinite(q)
            else "",
            "jerk_max": jerk,
        }
        pairs = np.array(first, dtype=int).reshape(-1, 2)
        at = pairs[:, 1]
        if at.size:
            worse = np.where(change["azimuth"][at] >= change["elevation"][at], 0, 1)
            row.update(
                first_loss_s=float(np.median(t[at])),
                azimuth_rate=float(np.median(np.abs(rate_az[at]))),
                sky_rate=float(np.median(sky_rate[at])),
                accel=float(np.median(np.maximum(acc["azimuth"][at], acc["elevation"][at]))),
                accel_change_q=float(
                    np.median(np.maximum(change["azimuth"][at], change["elevation"][at])) / allow
                )
                if math.isfinite(q)
                else "",
                elevation=float(np.median(truth["elevation"][at])),
            )
            p = tracks[v].get("params")
            if p is not None:
                used = p[pairs[:, 0], worse, at].astype(float)
                row["a"] = float(np.median(used[:, 0]))
                row["b"] = float(np.median(used[:, 1]))
        if final:
            row.update(
                final_loss_s=float(np.median(t[final])),
                final_sky_rate=float(np.median(sky_rate[final])),
                final_accel=float(
                    np.median(np.maximum(acc["azimuth"][final], acc["elevation"][final]))
                ),
            )
        for key in ("reinits", "rescues"):
            counts = tracks[v].get(f"info_{key}")
            row[key] = int(np.sum(counts)) if counts is not None else ""
        rows.append({c: row.get(c, "") for c in DIAGNOSTIC_COLUMNS})
    return rows


DIAGNOSTIC_COLUMNS = [
    "trajectory",
    "tracker",
    "runs",
    "runs_lost",
    "runs_diverged",
    "process_noise",
    "accel_change_q_max",
    "jerk_max",
    "first_loss_s",
    "azimuth_rate",
    "sky_rate",
    "accel",
    "accel_change_q",
    "elevation",
    "final_loss_s",
    "final_sky_rate",
    "final_accel",
    "a",
    "b",
    "reinits",
    "rescues",
]


INTERPOLATION_COLUMNS = [
    "trajectory",
    "tracker",
    "main",
    "second",
    "runs",
    "azimuth_diff_max",
    "azimuth_diff_rms",
    "elevation_diff_max",
    "elevation_diff_rms",
    "sky_diff_max",
    "sky_diff_rms",
    "sky_accel_max_main",
    "sky_accel_max_second",
    "rmse_main_mrad",
    "rmse_main_low_mrad",
    "rmse_main_high_mrad",
    "rmse_second_mrad",
    "rmse_second_low_mrad",
    "rmse_second_high_mrad",
    "ratio",
    "ratio_low",
    "ratio_high",
    "diverged_main",
    "diverged_second",
]


def second_method(cfg: Mapping[str, Any], name: str, data: Mapping[str, np.ndarray]):
    """Trajectory ``name`` fitted by the other of :data:`aptrack.trajectory.INTERPOLATIONS`.

    The same fixes and the same window (the one ``data`` holds, whether given or chosen by its
    rule), so the two differ by the fit alone.
    """
    src = json.loads(str(data["source"]))
    second = next(m for m in trajectory.INTERPOLATIONS if m != src["interpolation"])
    spec = {k: v for k, v in entry(cfg, name).items() if k != "window_rule"}
    spec.update(interpolation=second, window_s=[float(x) for x in src["window_s"]])
    return trajectory.load(spec, frame_period(cfg), name)


def interpolation_comparison(
    cfg: Mapping[str, Any],
    name: str,
    data: Mapping[str, np.ndarray],
    meas: Mapping[str, np.ndarray],
    tracks: Mapping[str, Mapping[str, np.ndarray]],
) -> list[dict[str, Any]]:
    """The interpolation against the second method: the angles' difference and the RMSEs'.

    The second method's angles (:func:`second_method`) against the trajectory's: azimuth,
    elevation and on-sky separation (the angle between the two lines of sight), largest and rms
    (rad), and the largest on-sky acceleration of each (rad/s^2). Then each
    ``real_motion.interpolation.variants`` tracker on the second method's truth with the same
    noise as its open-loop runs (the first ``real_motion.interpolation.runs``: z - truth +
    truth'), against its own tracks of the trajectory (``tracks``) on those runs: the mean
    ``metrics.tab1_axis`` RMSE of each with its CI, the paired ratio second / main with its
    paired-bootstrap CI, and the runs diverged under each. One row per tracker.
    """
    section = cfg["real_motion"]["interpolation"]
    runs = int(section["runs"])
    axis = cfg["metrics"]["tab1_axis"]
    fov = float(cfg["metrics"]["fov_mrad"]) * 1e-3
    h = frame_period(cfg)
    alt = second_method(cfg, name, data)
    truth = meas["truth"]
    other = np.stack([alt.azimuth, alt.elevation])
    u1 = trajectory._unit_vectors(truth[0], truth[1])
    u2 = trajectory._unit_vectors(other[0], other[1])
    sky = 2 * np.arcsin(np.clip(np.linalg.norm(u1 - u2, axis=0) / 2, 0, 1))
    diff = {"azimuth": other[0] - truth[0], "elevation": other[1] - truth[1], "sky": sky}
    src = json.loads(str(data["source"]))
    base: dict[str, Any] = {
        "trajectory": name,
        "main": src["interpolation"],
        "second": alt.source["interpolation"],
        "runs": runs,
        **{f"{k}_diff_max": float(np.max(np.abs(d))) for k, d in diff.items()},
        **{f"{k}_diff_rms": float(np.sqrt(np.mean(d * d))) for k, d in diff.items()},
        "sky_accel_max_main": float(trajectory.sky_motion(truth[0], truth[1], h)[1].max()),
        "sky_accel_max_second": float(trajectory.sky_motion(other[0], other[1], h)[1].max()),
    }
    z = meas["z"][:runs] - truth[None] + other[None]
    rows = []
    for v in section["variants"]:
        if v not in tracks:
            raise ConfigError(
                "real_motion.interpolation.variants", f"{v!r} is not in real_motion.variants"
            )
        second = track(cfg, v, z)["predicted"]
        per_main, _ = experiment.evaluate(truth, meas["t"], {v: tracks[v]["predicted"][:runs]}, cfg)
        per_second, _ = experiment.evaluate(other, meas["t"], {v: second}, cfg)
        per_run = {"main": per_main[v], "second": per_second[v]}
        summary = {
            r["tracker"]: r
            for r in evaluate_mod.summarise(per_run, cfg)
            if r["axis"] == axis and r["indicator"] == "rmse"
        }
        (ratio,) = [
            r
            for r in experiment.ratio_rows(per_run, cfg, [("second", "main")])
            if r["axis"] == axis and r["indicator"] == "rmse"
        ]
        row = {**base, "tracker": v}
        for which in ("main", "second"):
            s_ = summary[which]
            row[f"rmse_{which}_mrad"] = float(s_["mean"])
            row[f"rmse_{which}_low_mrad"] = float(s_["ci_low"])
            row[f"rmse_{which}_high_mrad"] = float(s_["ci_high"])
            row[f"diverged_{which}"] = int(diverged_runs(per_run[which][axis], fov).sum())
        row.update(ratio=ratio["ratio"], ratio_low=ratio["ci_low"], ratio_high=ratio["ci_high"])
        rows.append({c: row[c] for c in INTERPOLATION_COLUMNS})
    return rows


def statistics_row(name: str, data: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """One row of the trajectories' statistics table (SI), with the source's kind."""
    src = json.loads(str(data["source"]))
    return {"trajectory": name, "source": src.get("source", ""), **statistics(data)}


# ----------------------------------------------------------------------------- the report


def results(folder: str = "data/trajectories") -> dict[str, list[dict[str, str]]] | None:
    """The collected tables (statistics, indicators, ratios, diagnostics), or None without."""
    from pathlib import Path

    from .store import read_csv

    root = Path(folder)
    if not (root / "indicators.csv").exists():
        return None
    out = {
        k: read_csv(root / f"{k}.csv")
        for k in ("statistics", "indicators", "ratios", "diagnostics")
    }
    # the closed loop's tables and the interpolation comparison (empty where the config has none)
    for k in ("indicators", "ratios", "diagnostics"):
        path = root / "closed" / f"{k}.csv"
        out[f"closed_{k}"] = read_csv(path) if path.exists() else []
    path = root / "interpolation.csv"
    out["interpolation"] = read_csv(path) if path.exists() else []
    return out


def window_text(folder: str, trajectories: Sequence[str]) -> str:
    """What each trajectory's window rule selected, in words (empty without a rule)."""
    from pathlib import Path

    from .store import load_npz

    parts = []
    for name in trajectories:
        src = json.loads(str(load_npz(Path(folder) / f"{name}.npz")["source"]))
        sel = src.get("window_rule")
        if not sel:
            continue
        rule = sel["rule"]
        quantity, how = rule["statistic"].rsplit("_", 1)
        unit = "mrad/s^2" if quantity.endswith("accel") else "mrad/s"
        what = {"sky_accel": "the line of sight's acceleration on the sky",
                "sky_rate": "the line of sight's rate on the sky",
                "azimuth_rate": "the azimuth gimbal's rate"}[quantity]
        lo, med, hi = (1e3 * v for v in sel["candidate_values"])
        start = src["window_s"][0]
        where_ = "after the rise" if src.get("source") == "tle" else "after the first fix"
        parts.append(
            f"**{name}**: the {rule['duration_s']:g} s with the {rule['select']} "
            f"{'rms' if how == 'rms' else 'peak'} of {what} among the {sel['candidates']} "
            f"admissible windows (starts every {rule['step_s']:g} s, elevation within "
            f"{rule['elevation_deg'][0]:g}-{rule['elevation_deg'][1]:g} deg) selected the "
            f"window from {start:g} s {where_}: {1e3 * sel['value']:.3g} {unit}, against a "
            f"median of {med:.3g} (range {lo:.3g}-{hi:.3g}) over the candidates; its elevation "
            f"runs {sel['elevation_deg'][0]:.1f}-{sel['elevation_deg'][1]:.1f} deg."
        )
    return " ".join(parts)


def interpolation_text(rows: Sequence[Mapping[str, str]]) -> str:
    """The interpolation comparison in words: the angles' difference and each RMSE's change."""
    parts = []
    for name in dict.fromkeys(r["trajectory"] for r in rows):
        mine = [r for r in rows if r["trajectory"] == name]
        r0 = mine[0]
        trackers_ = "; ".join(
            f"`{r['tracker']}` {float(r['rmse_main_mrad']):.3g} against "
            f"{float(r['rmse_second_mrad']):.3g} mrad, ratio {float(r['ratio']):.3g} "
            f"[{float(r['ratio_low']):.3g}, {float(r['ratio_high']):.3g}]"
            + (
                f" (diverged in {r['diverged_main']} and {r['diverged_second']} of {r['runs']})"
                if int(r["diverged_main"]) or int(r["diverged_second"])
                else ""
            )
            for r in mine
        )
        parts.append(
            f"**{name}**: the {r0['second']} fit departs from the {r0['main']} one by at most "
            f"{1e3 * float(r0['sky_diff_max']):.3g} mrad on the sky (rms "
            f"{1e3 * float(r0['sky_diff_rms']):.3g} mrad; azimuth at most "
            f"{1e3 * float(r0['azimuth_diff_max']):.3g}, elevation "
            f"{1e3 * float(r0['elevation_diff_max']):.3g} mrad), and its largest acceleration on "
            f"the sky is {1e3 * float(r0['sky_accel_max_second']):.4g} mrad/s^2 against "
            f"{1e3 * float(r0['sky_accel_max_main']):.4g}. The RMSE on the first "
            f"{r0['runs']} runs, {r0['main']} against {r0['second']}, second / first: "
            f"{trackers_}."
        )
    return " ".join(parts)


def interpolation_table(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """The interpolation comparison's rows for the report: mrad, mrad/s^2."""
    out = []
    for r in rows:
        out.append({
            "trajectory": r["trajectory"],
            "tracker": r["tracker"],
            "fits": f"{r['main']} / {r['second']}",
            "sky difference max / rms": f"{1e3 * float(r['sky_diff_max']):.3g} / "
            f"{1e3 * float(r['sky_diff_rms']):.3g}",
            "azimuth / elevation difference max": f"{1e3 * float(r['azimuth_diff_max']):.3g} / "
            f"{1e3 * float(r['elevation_diff_max']):.3g}",
            "sky accel max": f"{1e3 * float(r['sky_accel_max_main']):.4g} / "
            f"{1e3 * float(r['sky_accel_max_second']):.4g}",
            "RMSE first": f"{float(r['rmse_main_mrad']):.3g} [{float(r['rmse_main_low_mrad']):.3g}"
            f", {float(r['rmse_main_high_mrad']):.3g}]",
            "RMSE second": f"{float(r['rmse_second_mrad']):.3g} "
            f"[{float(r['rmse_second_low_mrad']):.3g}, {float(r['rmse_second_high_mrad']):.3g}]",
            "second / first": f"{float(r['ratio']):.3g} [{float(r['ratio_low']):.3g}, "
            f"{float(r['ratio_high']):.3g}]",
            "runs diverged": f"{r['diverged_main']} / {r['diverged_second']} of {r['runs']}",
        })
    return out


def source_rows(folder: str, trajectories: Sequence[str]) -> list[dict[str, str]]:
    """Where each trajectory comes from, for the report: source, identity, geometry, fit."""
    from pathlib import Path

    from .store import load_npz

    rows = []
    for name in trajectories:
        src = json.loads(str(load_npz(Path(folder) / f"{name}.npz")["source"]))
        kind = src.get("source", "")
        if kind == "wall":
            what, fit = "the paper's wall path, eq. (15)", "exact"
        elif kind == "adsb":
            what = (
                f"{src['sample']} ({src.get('callsign') or src['icao24']}), window "
                f"{src['window_s'][0]:g} s + {src['window_s'][1]:g} s"
                f"{' (by its rule)' if src.get('window_rule') else ''}, from "
                f"{src['station']}, range {src['range_m'][0] / 1e3:.1f}-"
                f"{src['range_m'][1] / 1e3:.1f} km"
            )
            fit = (
                f"{src['interpolation']}, rms residual "
                f"{'/'.join(f'{r:.1f}' for r in src['residual_rms_m'])} m (e/n/u) at "
                f"{src['n_fixes']} fixes, {src['n_outliers']} off-chord fixes dropped"
            )
        elif kind == "tle":
            what = (
                f"{src['name'] or 'TLE'} pass {src['pass']} rising {src['rise_utc']}, "
                f"window {src['window_s'][0]:g} s + {src['window_s'][1]:g} s after the rise"
                f"{' (by its rule)' if src.get('window_rule') else ''}, above "
                f"{src['min_elevation_deg']:g} deg from {src['station']}, max elevation "
                f"{math.degrees(src['max_elevation']):.1f} deg, range "
                f"{src['range_m'][0] / 1e3:.0f}-{src['range_m'][1] / 1e3:.0f} km"
            )
            fit = "SGP4 propagation at the frame rate (skyfield), geometric"
        else:
            what, fit = json.dumps(src, sort_keys=True), src.get("interpolation", "")
        rows.append({"trajectory": name, "source": kind, "what": what, "sampling": fit})
    return rows


def _by(rows: Sequence[Mapping[str, str]], *keys: str) -> dict[tuple, Mapping[str, str]]:
    return {tuple(r[k] for k in keys): r for r in rows}


def stats_table(stats: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """The statistics table's rows: rates in mrad/s, accelerations in mrad/s^2."""
    out = []
    for r in stats:
        f = {k: float(v) for k, v in r.items() if k not in ("trajectory", "source") and v != ""}
        out.append(
            {
                "trajectory": r["trajectory"],
                "source": r["source"],
                "duration / s": f"{f['duration']:.0f}",
                "max elevation / deg": f"{math.degrees(f['max_elevation']):.1f}",
                "sky rate p95 / max": f"{1e3 * f['sky_rate_p95']:.1f} / "
                f"{1e3 * f['sky_rate_max']:.1f}",
                "sky accel p95 / max": f"{1e3 * f['sky_accel_p95']:.1f} / "
                f"{1e3 * f['sky_accel_max']:.1f}",
                "azimuth rate max": f"{1e3 * f['azimuth_rate_max']:.1f}",
                "azimuth accel max": f"{1e3 * f['azimuth_accel_max']:.1f}",
                "elevation accel max": f"{1e3 * f['elevation_accel_max']:.1f}",
            }
        )
    return out


def tab1_table(
    rows: Sequence[Mapping[str, str]], name: str, axis: str = "radial"
) -> list[dict[str, str]]:
    """A trajectory's Tab. 1: one row per tracker, mean [95% CI] of the four indicators."""
    from .report import with_ci

    mine = [r for r in rows if r["trajectory"] == name and r["axis"] == axis]
    by = _by(mine, "tracker", "indicator")
    out = []
    for tracker in dict.fromkeys(r["tracker"] for r in mine):
        row = {"tracker": tracker}
        for ind in evaluate_mod.INDICATORS:
            r = by[(tracker, ind)]
            row[ind] = with_ci(float(r["mean"]), float(r["ci_low"]), float(r["ci_high"]), 3)
        out.append(row)
    return out


def _ratio(ratios: Sequence[Mapping[str, str]], name: str, num: str, ind: str, axis: str):
    for r in ratios:
        if (r["trajectory"], r["numerator"], r["indicator"], r["axis"]) == (name, num, ind, axis):
            return float(r["ratio"]), float(r["ci_low"]), float(r["ci_high"])
    return None


def _causes(diag: Mapping[tuple, Mapping[str, str]], name: str) -> list[str]:
    """Which assumption broke, from the paired variants' diagnoses on one trajectory.

    Each variant differs from ``rls_pf`` in one step, so comparing their failures on the same
    runs isolates it: ``rls_pf_fixed`` (identification off), ``rls_kf`` (the identification in
    a Kalman filter), ``kalman`` (neither), ``rls_pf_plain`` (no gate, re-initiation or
    rescue); in the closed loop ``oracle`` (the truth commanded) separates the loop's own
    losses from the trackers'.
    """

    def bad(v: str) -> int | None:
        d = diag.get((name, v))
        return None if d is None else int(d["runs_lost"]) + int(d["runs_diverged"])

    out = []
    pf, fixed, kf, rkf = bad("rls_pf"), bad("rls_pf_fixed"), bad("kalman"), bad("rls_kf")
    if pf and fixed and kf == 0:
        d = diag[(name, "rls_pf_fixed")]
        out.append(
            "with identification off the PF fails on the same runs while the Kalman filter on "
            "the same model and process noise does not: not the identification but the particle "
            "approximation broke, its cloud too narrow for an acceleration that changed by "
            f"{float(d['accel_change_q'] or 0):.1f} sqrt(q x 1 s) where the runs left the FOV "
            f"({float(d['accel_change_q_max']):.1f} at most on the trajectory): the Kalman "
            "filter's Gaussian reaches that far, a thousand particles do not"
        )
    elif pf and fixed == 0:  # run, and kept lock (None: not run, which says nothing)
        out.append("with identification off the PF keeps lock: the identified model broke")
    if pf and rkf == 0 and kf == 0 and not (pf and fixed):
        out.append("the identification inside a Kalman filter keeps lock: the PF is the cause")
    oracle = diag.get((name, "oracle"))
    if oracle and int(oracle["runs_lost"]) and oracle.get("first_loss_s"):
        # the oracle commands the truth: what loses it is the loop (hold, lag, limits)
        out.append(
            f"the oracle, commanding the true angle and rate, lost the spot too, in "
            f"{oracle['runs_lost']} of {oracle['runs']} runs, first at "
            f"{float(oracle['first_loss_s']):.2f} s (median), the line of sight then moving "
            f"at {1e3 * float(oracle['sky_rate']):.1f} mrad/s on the sky: the loop (its "
            "start-up hold, lag and limits), not a tracker, lost it first there"
            + (f", and {oracle['runs_diverged']} of its runs diverged"
               if int(oracle["runs_diverged"]) else ", and it re-acquired in every run")
        )
    plain = diag.get((name, "rls_pf_plain"))
    mine = diag.get((name, "rls_pf"))
    if plain and mine and int(plain["runs_diverged"]) > int(mine["runs_diverged"]):
        out.append(
            f"without the innovation gate, re-initiation and collapse rescue the PF diverged in "
            f"{plain['runs_diverged']} runs against {mine['runs_diverged']}: {mine['reinits']} "
            f"re-initialisations and {mine['rescues']} rescues over the runs brought it back"
        )
    return out


def verdict_text(
    indicators: Sequence[Mapping[str, str]],
    ratios: Sequence[Mapping[str, str]],
    diagnostics: Sequence[Mapping[str, str]],
    fov_mrad: float,
    axis: str = "radial",
    loop: str = "open",
) -> str:
    """The report's paragraph: whether the paper's verdict (the PF beats the Kalman) holds.

    ``loop`` names the loop the tables come from (``open`` or ``closed``), for the words.

    Per trajectory, from the data: the Kalman / PF RMSE ratio with its CI (the paper's
    comparison), which trackers diverged or lost lock in how many runs, and for each that
    did, what the motion did where the runs first left the FOV.
    """
    names_ = list(dict.fromkeys(r["trajectory"] for r in indicators))
    by = _by([r for r in indicators if r["axis"] == axis], "trajectory", "tracker", "indicator")
    diag = _by(diagnostics, "trajectory", "tracker")
    parts = []
    holds = []
    for name in names_:
        words = []
        rk = _ratio(ratios, name, "kalman", "rmse", axis)
        pf = by.get((name, "rls_pf", "rmse"))
        kf = by.get((name, "kalman", "rmse"))
        if rk is not None and pf is not None and kf is not None:
            r, lo, hi = rk
            if lo > 1:
                say, ok = "the PF's RMSE is smaller", True
            elif hi < 1:
                say, ok = "the Kalman filter's RMSE is smaller", False
            else:
                say, ok = "neither RMSE is distinguishably smaller", False
            holds.append((name, ok))
            words.append(
                f"RMSE PF {float(pf['mean']):.3g} mrad, Kalman {float(kf['mean']):.3g} mrad, "
                f"Kalman / PF {r:.3g} [{lo:.3g}, {hi:.3g}]: {say}"
            )
        for (n, tracker), d in diag.items():
            if n != name:
                continue
            runs, lost, div = int(d["runs"]), int(d["runs_lost"]), int(d["runs_diverged"])
            if lost == 0 and div == 0:
                continue
            what = (
                f"`{tracker}` diverged in {div} of {runs} runs"
                if div
                else (f"`{tracker}` lost lock in {lost} of {runs} runs")
            )
            if div and lost > div:
                what += f" (and lost lock in {lost})"
            if d.get("final_loss_s") and d.get("first_loss_s") and (
                float(d["final_loss_s"]) > float(d["first_loss_s"]) + 1.0
            ):
                what += (
                    f", the diverged runs leaving the FOV for good at "
                    f"{float(d['final_loss_s']):.1f} s (median; the line of sight at "
                    f"{1e3 * float(d['final_sky_rate']):.1f} mrad/s, accelerating at "
                    f"{1e3 * float(d['final_accel']):.1f} mrad/s^2)"
                )
            if d.get("first_loss_s"):
                what += (
                    f", first leaving the {fov_mrad:g} mrad FOV at {float(d['first_loss_s']):.2f} s"
                    f" (median), where the line of sight moved at "
                    f"{1e3 * float(d['sky_rate']):.1f} mrad/s on the sky (azimuth "
                    f"{1e3 * float(d['azimuth_rate']):.1f} mrad/s) and the angular acceleration "
                    f"{1e3 * float(d['accel']):.1f} mrad/s^2"
                )
                if d.get("process_noise"):
                    what += (
                        f", changing within a second by {float(d['accel_change_q']):.1f} times "
                        f"the sqrt(q x 1 s) the process noise allows "
                        f"(q = {float(d['process_noise']):.0e} rad^2/s^5)"
                    )
                if d.get("a"):
                    what += (
                        f"; the identified model there had a = {float(d['a']):.3g} 1/s, "
                        f"b = {1e3 * float(d['b']):.3g} mrad/s^3 against a true jerk of at most "
                        f"{1e3 * float(d['jerk_max']):.3g} mrad/s^3"
                    )
                    if abs(float(d["b"])) > 3 * float(d["jerk_max"]):
                        what += (
                            " (the identification, fed the raw noisy samples, drove b far beyond "
                            "the motion's own jerk: the identified model, not the motion, broke)"
                        )
            words.append(what)
        words += _causes(diag, name)
        parts.append(f"**{name}**: " + "; ".join(words) + ".")
    real = [(n, ok) for n, ok in holds if n != "paper"]
    kept = [n for n, ok in real if ok]
    head = (
        f"In the {loop} loop the paper's verdict, the PF's error smaller than the Kalman "
        f"filter's, holds on {len(kept)} of the {len(real)} real trajectories"
        + (f" ({', '.join(kept)})" if kept else "")
        + ". "
    )
    return head + " ".join(parts)
