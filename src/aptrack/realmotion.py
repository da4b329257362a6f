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
from .config import ConfigError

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
    out: dict[str, Any] = {"h": cfg["scenario"]["h"]}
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


# ----------------------------------------------------------------------------- stages


def build(cfg: Mapping[str, Any], name: str) -> dict[str, np.ndarray]:
    """The trajectory stage: the angles at the frame period and their statistics, as arrays.

    Returns
    -------
    dict
        ``t``, ``azimuth``, ``elevation`` (T,), rad and s; ``statistics`` (K,) and
        ``statistics_names`` (K,) (:func:`aptrack.trajectory.statistics`, plus the keyhole's
        for a pass); ``source`` the provenance as JSON; ``segment_starts`` where marked.
    """
    traj = trajectory.load(entry(cfg, name), float(cfg["scenario"]["h"]), name)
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
        ``rls_pf`` where it runs (paired bootstrap); ``bands``: the figure's data (median and
        5-95% band of every variant's error per axis, rad); ``diagnostics``: :func:`diagnose`'s
        rows.
    """
    t, truth = meas["t"], meas["truth"]
    predictions = {v: tracks[v]["predicted"] for v in tracks}
    per_run, errors = experiment.evaluate(truth, t, predictions, cfg)
    extra = {"trajectory": name}
    rows = evaluate_mod.summarise(per_run, cfg, extra)
    ratio_rows = []
    if "rls_pf" in per_run:
        pairs = [(v, "rls_pf") for v in per_run if v != "rls_pf"]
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

    Under the trackers' white-jerk model of PSD q the acceleration changes over ``span`` by a
    normal amount of std sqrt(q span): the ratio of the two says how far a trajectory's
    acceleration moved beyond what the process noise allows.
    """
    acc = np.gradient(np.gradient(x, h), h)
    k = max(1, round(span / (2 * h)))
    out = np.zeros_like(acc)
    if acc.size > 2 * k:
        out[k:-k] = np.abs(acc[2 * k :] - acc[: -2 * k])
    return out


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
    ``azimuth_rate`` (rad/s), ``accel`` (the larger axis' |x''|, rad/s^2), ``accel_change_q``
    (the larger axis' acceleration change within a second over sqrt(q x 1 s), q the variant's
    process noise) and ``elevation`` (rad); for identifying variants ``a`` (1/s) and ``b``
    (rad/s^3) in use on the axis that accelerated more; the counters of re-initialisations and
    collapse rescues summed over runs. Also the trajectory's own ``accel_change_q_max`` and
    ``jerk_max`` (the larger axis' largest |third derivative|, rad/s^3, central differences).
    """
    h = float(cfg["scenario"]["h"])
    fov = float(cfg["metrics"]["fov_mrad"]) * 1e-3
    t = data["t"]
    truth = {"azimuth": data["azimuth"], "elevation": data["elevation"]}
    rate_az = np.gradient(truth["azimuth"], h)
    acc = {a: np.abs(np.gradient(np.gradient(truth[a], h), h)) for a in AXES}
    change = {a: accel_change(truth[a], h) for a in AXES}
    jerk = max(
        float(np.max(np.abs(np.gradient(np.gradient(np.gradient(truth[a], h), h), h))))
        for a in AXES
    )
    rows = []
    for v in errors:
        method, params = experiment.variant_spec(cfg, v)
        q = params.get("pf_process_noise") if method == "rls_pf" else None
        q = float(q if q is not None else params["process_noise"])
        allow = math.sqrt(q * ACCEL_SPAN_S)
        radial = errors[v]["radial"]
        ind = per_run[v]["radial"]
        lost = ind["lose_tracking"] > 0
        diverged = (ind["error_margin"] > DIVERGED_FOV * fov) | ~np.isfinite(ind["error_margin"])
        diverged |= ind["acquired"] < 0.5
        first = []
        for r in np.flatnonzero(lost):
            inside = np.flatnonzero(radial[r] <= fov)
            if inside.size == 0:
                continue
            out = np.flatnonzero((radial[r] > fov) | ~np.isfinite(radial[r]))
            out = out[out > inside[0]]
            if out.size:
                first.append((int(r), int(out[0])))
        row: dict[str, Any] = {
            "trajectory": name,
            "tracker": v,
            "runs": int(radial.shape[0]),
            "runs_lost": int(lost.sum()),
            "runs_diverged": int(diverged.sum()),
            "process_noise": q,
            "accel_change_q_max": float(max(change[a].max() for a in AXES) / allow),
            "jerk_max": jerk,
        }
        pairs = np.array(first, dtype=int).reshape(-1, 2)
        at = pairs[:, 1]
        if at.size:
            worse = np.where(change["azimuth"][at] >= change["elevation"][at], 0, 1)
            row.update(
                first_loss_s=float(np.median(t[at])),
                azimuth_rate=float(np.median(np.abs(rate_az[at]))),
                accel=float(np.median(np.maximum(acc["azimuth"][at], acc["elevation"][at]))),
                accel_change_q=float(
                    np.median(np.maximum(change["azimuth"][at], change["elevation"][at])) / allow
                ),
                elevation=float(np.median(truth["elevation"][at])),
            )
            p = tracks[v].get("params")
            if p is not None:
                used = p[pairs[:, 0], worse, at].astype(float)
                row["a"] = float(np.median(used[:, 0]))
                row["b"] = float(np.median(used[:, 1]))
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
    "accel",
    "accel_change_q",
    "elevation",
    "a",
    "b",
    "reinits",
    "rescues",
]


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
    return {
        k: read_csv(root / f"{k}.csv")
        for k in ("statistics", "indicators", "ratios", "diagnostics")
    }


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
                f"{src['window_s'][0]:g} s + {src['window_s'][1]:g} s, from "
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
                f"{src['name'] or 'TLE'} pass {src['pass']} rising {src['rise_utc']}, above "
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
    rescue).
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
    elif pf and not fixed:
        out.append("with identification off the PF keeps lock: the identified model broke")
    if pf and rkf == 0 and kf == 0 and not (pf and fixed):
        out.append("the identification inside a Kalman filter keeps lock: the PF is the cause")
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
) -> str:
    """The report's paragraph: whether the paper's verdict (the PF beats the Kalman) holds.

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
            if d.get("first_loss_s"):
                what += (
                    f", first leaving the {fov_mrad:g} mrad FOV at {float(d['first_loss_s']):.1f} s"
                    f" (median), where the azimuth rate was "
                    f"{1e3 * float(d['azimuth_rate']):.1f} mrad/s and the angular acceleration "
                    f"{1e3 * float(d['accel']):.1f} mrad/s^2, changing within a second by "
                    f"{float(d['accel_change_q']):.1f} times the sqrt(q x 1 s) the process noise "
                    f"allows (q = {float(d['process_noise']):.0e} rad^2/s^5)"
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
        f"The paper's verdict, the PF's error smaller than the Kalman filter's, holds on "
        f"{len(kept)} of the {len(real)} real trajectories"
        + (f" ({', '.join(kept)})" if kept else "")
        + ". "
    )
    return head + " ".join(parts)
