"""The report's section on the airborne terminal: the moving base, the servo's rejection, the link.

:func:`section` returns the section as Markdown (tables included) from the airborne study's
files (``data/airborne/<sweep>/<point>_{indicators,ratios,rejection}.csv``,
:mod:`aptrack.airborne_study`); the notebook displays it and the link figure. The words are
generated from the numbers; the claim row says whether the paper's comparison (Kalman / PF
RMSE) survives on the moving base, by the paired ratio's interval (:func:`claim_row` is that
row of the report's claims table). It also tabulates every tracker with the base still and
moving, with and without the coarse camera (``data/airborne/matrix.csv``), sets the two-stage
sensor's hand-backs side by side (``data/airborne/handover.csv``), tabulates the
``airborne.sweeps`` points (``data/airborne/<sweep>/<point>_*.csv``) and says, with the line of
sight's jitter above the camera loop's ceiling, why no fast steering mirror is built.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import report
from .config import frame_period
from .store import read_csv

LABELS = {
    "rmse": "RMSE / mrad",
    "lose_tracking": "lose tracking / s",
    "within_3db": "time within 3 dB / %",
    "longest_outage_s": "longest outage / s",
}
SCALE = {"within_3db": 100.0}


def _md_table(rows: Sequence[Mapping[str, str]], columns: Sequence[str]) -> str:
    head = "| " + " | ".join(columns) + " |\n| " + " | ".join("---" for _ in columns) + " |\n"
    return head + "".join("| " + " | ".join(str(r[c]) for c in columns) + " |\n" for r in rows)


def indicator_rows(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """One row per tracker and condition: RMSE, lose tracking, time within 3 dB, longest outage."""
    out: dict[tuple[str, str], dict[str, str]] = {}
    for r in rows:
        if r["indicator"] not in LABELS or r.get("sweep", "main") != "main":
            continue
        key = (r["tracker"], r["condition"])
        row = out.setdefault(key, {"tracker": r["tracker"], "condition": r["condition"]})
        k = SCALE.get(r["indicator"], 1.0)
        row[LABELS[r["indicator"]]] = report.with_ci(
            float(r["mean"]) * k, float(r["ci_low"]) * k, float(r["ci_high"]) * k
        )
    return sorted(out.values(), key=lambda r: r["tracker"])


def rejection_rows(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """The servo's rejection at the platform's frequencies (dB), per stabilisation mode."""
    return [
        {
            "where": r["where"],
            "f / Hz": report.fmt(float(r["f_hz"])),
            "sensitivity S / dB": report.fmt(float(r["sensitivity_db"]), 1),
            **{
                f"base to LOS, {m} / dB": report.fmt(float(r[f"los_{m}_db"]), 1)
                for m in ("inertial", "feedforward", "encoder")
            },
        }
        for r in rows
        if r.get("where")
    ]


def verdicts(ratios: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """The paper's comparison per condition: Kalman / PF on RMSE and lose tracking."""
    out = []
    for r in ratios:
        if r["numerator"] != "kalman" or r["denominator"] != "rls_pf":
            continue
        if r["indicator"] not in ("rmse", "lose_tracking") or r.get("sweep", "main") != "main":
            continue
        lo, hi = float(r["ci_low"]), float(r["ci_high"])
        out.append(
            {
                "condition": r["condition"],
                "indicator": r["indicator"],
                "Kalman/PF [95% CI]": report.with_ci(float(r["ratio"]), lo, hi),
                "verdict": report.ratio_verdict(lo, hi),
            }
        )
    return out


def claim_text(verdict_rows: Sequence[Mapping[str, str]]) -> str:
    """Whether the paper's RMSE comparison survives on the moving base, in one sentence each."""
    rmse = [r for r in verdict_rows if r["indicator"] == "rmse"]
    still = next((r for r in rmse if r["condition"] == "still"), None)
    parts = []
    for r in rmse:
        if r["condition"] == "still":
            continue
        same = still is not None and r["verdict"] == still["verdict"]
        parts.append(
            f"on `{r['condition']}` the Kalman / PF RMSE ratio is {r['Kalman/PF [95% CI]']} "
            f"({r['verdict']}; still base: "
            f"{still['verdict'] if still else 'not run'}): the verdict "
            f"{'is unchanged' if same else 'changes'} on the moving base"
        )
    return "; ".join(parts) + "." if parts else "No moving condition was run."


CLAIM = (
    "on a moving platform (the paper's airborne setting; its test bed held still) the PF still "
    "has a smaller RMSE than the Kalman filter"
)


def claim_row(
    cfg: Mapping[str, Any], loops: Sequence[str], lead: str, root: str | Path = "."
) -> dict[str, str]:
    """The claims table's moving-platform row, from ``data/airborne/main/0_ratios.csv``.

    The closed loop's verdict: ``reproduced`` where the Kalman / PF RMSE ratio's interval lies
    above 1 in every moving condition, ``partly`` in some, ``not reproduced (...)`` in none (the
    verdicts named); the still base of the same runs is given beside it. The open loop has no
    gimbal for the base to move: ``untestable``. Columns as :func:`aptrack.report.claims`.
    """
    row = {"claim": CLAIM, "paper": "the title's setting; not tested"}
    a = cfg.get("airborne")
    path = Path(root) / "data" / "airborne" / "main" / "0_ratios.csv"
    closed: tuple[str, str] = ("", "not run")
    if a and path.exists():
        rmse = [r for r in verdicts(read_csv(path)) if r["indicator"] == "rmse"]
        still = [r for r in rmse if r["condition"] == "still"]
        moving = [r for r in rmse if r["condition"] != "still"]
        if moving:
            evidence = "Kalman / PF RMSE " + "; ".join(
                f"{r['condition']} {r['Kalman/PF [95% CI]']}" for r in moving + still
            ) + f" ({a['runs']} paired runs)"
            won = sum(r["verdict"] == "PF better" for r in moving)
            if won == len(moving):
                verdict = "reproduced"
            elif won:
                verdict = "partly"
            else:
                seen = sorted({r["verdict"] for r in moving})
                verdict = f"not reproduced ({', '.join(seen)})"
            closed = (evidence, verdict)
    for loop in loops:
        if loop == "closed":
            row["closed evidence"], row["closed verdict"] = closed
        else:
            row[f"{loop} evidence"] = "the base moves the gimbal: the closed loop only"
            row[f"{loop} verdict"] = "untestable (no gimbal)"
    row["verdict"] = row[f"{lead} verdict"]
    return row


HANDOVER_LABELS = {
    "lose_tracking": "out of lock / s",
    "response_time": "response / s",
    "reacquisition_time": "re-acquisition / s",
    "handovers": "hand-overs to coarse",
    "coarse_s": "coarse drove / s",
}


def _sensor(r: Mapping[str, str]) -> str:
    """The sensor as the tables name it: ``single``, or ``two_stage`` with its hand-back."""
    back = r.get("handback", "-") or "-"
    return r["sensor"] if back == "-" else f"{r['sensor']}, {back}"


def handover_rows(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """One row per case, condition, tracker and sensor: the hand-over study's indicators."""
    out: dict[tuple[str, ...], dict[str, str]] = {}
    for r in rows:
        if r["indicator"] not in HANDOVER_LABELS:
            continue
        key = (r["case"], r["condition"], r["tracker"], _sensor(r))
        names = ("case", "condition", "tracker", "sensor")
        row = out.setdefault(key, dict(zip(names, key, strict=True)))
        row[HANDOVER_LABELS[r["indicator"]]] = report.with_ci(
            float(r["mean"]), float(r["ci_low"]), float(r["ci_high"])
        )
    return [{c: r.get(c, "") for c in ("case", "condition", "tracker", "sensor",
                                       *HANDOVER_LABELS.values())} for r in out.values()]


HANDBACK_WORDS = {
    "reinit": "re-initialised on those frames (`loop.handback: reinit`: it forgets its state at "
    "the count's first frame and hands over afresh at the next; the coarse camera took over "
    "because the line of sight left the spot by more than the fine field, so the coasted state "
    "was wrong by more than its covariance allowed; what it identified is kept)",
    "resume": "which resumes its state (`loop.handback: resume`; its innovation gate "
    "re-initialises it if the coasted state is stale)",
}
HANDBACK_INDICATORS = {"lose_tracking": "out of lock / s", "rmse": "RMSE / mrad"}
COAST_WORDS = {
    "rate": " (`loop.coast: rate`): its filter with a current fix; without one (a blackout, or "
    "the spot outside the coarse field too) the tracker's set-point of that frame carried at its "
    "rate, the rate memory of a tracking radar, until a centroid arrives. Over seconds a constant "
    "rate predicts the path better than any tracker's model with an acceleration state, whose "
    "acceleration noise grows as t^2 and an identified jerk as t^3 (aptrack.twostage gives the "
    "measurement); a model's coast with no camera on the spot never ends",
    "model": ", if the coarse camera has a current fix (`loop.coast: model`: without one the "
    "tracker keeps the gimbal and coasts on its own model for as long as no camera sees the spot)",
}


def handback_rows(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """The two-stage sensor's hand-backs side by side, per case, condition and tracker.

    Time out of lock and RMSE with each, and the difference of means (re-initialised minus
    resumed); empty unless both hand-backs ran.
    """
    by = {
        (r["case"], r["condition"], r["tracker"], r.get("handback"), r["indicator"]): r
        for r in rows
        if r["sensor"] == "two_stage" and r["indicator"] in HANDBACK_INDICATORS
        and r["tracker"] != "oracle"  # no filter to hand back to: the true angle
    }
    out = []
    for case, cond, v in dict.fromkeys(k[:3] for k in by):
        row = {"case": case, "condition": cond, "tracker": v}
        for ind, label in HANDBACK_INDICATORS.items():
            got = {b: by.get((case, cond, v, b, ind)) for b in ("reinit", "resume")}
            if None in got.values():
                return []  # one hand-back run: nothing to set beside it
            for b, r in got.items():
                row[f"{label}, {b}"] = report.with_ci(
                    float(r["mean"]), float(r["ci_low"]), float(r["ci_high"])
                )
            diff = float(got["reinit"]["mean"]) - float(got["resume"]["mean"])
            row[f"{label}, difference"] = f"{diff:+.3g}"
        out.append(row)
    return out


def handback_text(rows: Sequence[Mapping[str, str]]) -> str:
    """The paragraph on the hand-back, from :func:`handback_rows`: the largest difference."""
    table = handback_rows(rows)
    if not table:
        return ""
    diffs = {
        label: max(table, key=lambda r: abs(float(r[f"{label}, difference"])))
        for label in HANDBACK_INDICATORS.values()
    }
    largest = "; ".join(
        f"{label} {r[label + ', difference']} ({r['case']}, {r['condition']}, {r['tracker']})"
        for label, r in diffs.items()
    )
    handed = {
        (r["case"], r["condition"], r["tracker"]): float(r["mean"])
        for r in rows
        if r["sensor"] == "two_stage" and r["indicator"] == "handovers"
    }
    return f"""
**The hand-back, re-initialised against resumed** (`loop.handback`; the same runs, noise and
seeds; the oracle has no filter to hand back to). The coarse camera took the gimbal from the
tracker {report.fmt(min(handed.values()))} to {report.fmt(max(handed.values()))} times per run
on average across the points. The largest difference of means, re-initialised minus resumed:
{largest}. A resumed filter whose coast has widened its covariance weighs the count's fine
frames nearly as a fresh prior does, so the two can part only where the coast was short or the
covariance overconfident (its innovation gate then re-initialises it after `reacquire_after`
frames, inside the count).

{_md_table(table, list(table[0]))}"""


def handover_text(cfg: Mapping[str, Any], rows: Sequence[Mapping[str, str]]) -> str:
    """The two-stage sensor's paragraph and table, from ``data/airborne/handover.csv``."""
    from . import twostage

    loop = {**twostage.DEFAULTS, **cfg["loop"]}
    study = cfg["airborne"]["handover"]
    mean = {
        (r["case"], r["condition"], r["tracker"], _sensor(r), r["indicator"]): float(r["mean"])
        for r in rows
    }
    back = loop["handback"]  # the loop's own hand-back is the one set beside the single camera
    parts = []
    for case in study["cases"]:
        for cond in sorted({r["condition"] for r in rows}):
            for v in study["variants"]:
                one = mean.get((case, cond, v, "single", "lose_tracking"))
                two = mean.get((case, cond, v, f"two_stage, {back}", "lose_tracking"))
                if one is not None and two is not None:
                    parts.append(f"{case}, {cond}, {v}: {report.fmt(one)} s -> {report.fmt(two)} s")
    every = max(1, round(1.0 / (frame_period(cfg) * loop["coarse_rate_hz"])))
    alpha, beta = twostage.alpha_beta(
        every * frame_period(cfg), loop["coarse_meas_std"], loop["coarse_process_noise"]
    )
    table = handover_rows(rows)
    coast = COAST_WORDS[loop["coast"]]
    return f"""
**The two-stage sensor** (`loop.sensor: two_stage`, aptrack.twostage; the default is the single
fine camera). A coarse camera of {loop["coarse_fov"] * 1e3:g} mrad half-angle,
{loop["coarse_meas_std"] * 1e3:g} mrad noise, {loop["coarse_rate_hz"]:g} Hz and
{loop["coarse_latency_frames"]} coarse frame of latency sits beside the fine camera
({cfg["loop"]["fov_camera"] * 1e3:g} mrad). The tracker is fed by the fine camera only; the coarse
camera feeds an alpha-beta filter (the steady-state Kalman gains of white acceleration,
alpha {alpha:.2f}, beta {beta:.2f}), which drives the gimbal, with its rate fed forward, only
while the fine camera has lost the spot. The rule, per run: the run starts on the coarse camera;
{loop["regain_frames"]} frames in a row with a fine measurement hand the gimbal to the tracker,
{HANDBACK_WORDS[back]};
{loop["lose_frames"]} frames in a row without one hand it to the coarse stage{coast}.
The two counts are the hysteresis. Each case on the first
{study["duration_s"]:g} s of Tab. 1's closed loop, {table and rows[0]["runs"]} paired runs, radial
error (out of lock: the time beyond the {cfg["metrics"]["fov_mrad"]:g} mrad zone, start-up
included; a single camera that never acquires is charged the whole window):

{_md_table(table, list(table[0]) if table else ["case"])}
Time out of lock, single camera -> two-stage: {"; ".join(parts)}.
{handback_text(rows)}"""


MATRIX_LABELS = {"rmse": "RMSE / mrad", "within_3db": "within 3 dB / %",
                 "lose_tracking": "out of lock / s"}


def _cell(r: Mapping[str, str]) -> str:
    return f"{r['condition']}, {'two-stage' if r['sensor'] == 'two_stage' else 'single'}"


def matrix_rows(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    """One row per tracker: each of :data:`MATRIX_LABELS` in each condition and sensor (CI)."""
    out: dict[str, dict[str, str]] = {}
    for r in rows:
        if r["indicator"] not in MATRIX_LABELS:
            continue
        row = out.setdefault(r["tracker"], {"tracker": r["tracker"]})
        k = SCALE.get(r["indicator"], 1.0)
        row[f"{MATRIX_LABELS[r['indicator']]}, {_cell(r)}"] = report.with_ci(
            float(r["mean"]) * k, float(r["ci_low"]) * k, float(r["ci_high"]) * k
        )
    columns = list(dict.fromkeys(c for row in out.values() for c in row))
    return [{c: row.get(c, "") for c in columns} for row in out.values()]


def matrix_text(cfg: Mapping[str, Any], rows: Sequence[Mapping[str, str]]) -> str:
    """The every-tracker matrix's paragraph and table (``data/airborne/matrix.csv``)."""
    m = (cfg.get("airborne") or {}).get("matrix")
    if not m or not rows:
        return ("\n**Every tracker, still and moving, with and without the coarse camera**: "
                "not in this config (`airborne.matrix`).\n")
    rmse = {(r["tracker"], _cell(r)): r for r in rows if r["indicator"] == "rmse"}
    cells = list(dict.fromkeys(c for _, c in rmse))
    parts = []
    for c in cells:
        by = {v: float(r["mean"]) for (v, cc), r in rmse.items() if cc == c and v != "oracle"}
        best = min(by, key=by.get)
        pair = ""
        if ("kalman", c) in rmse and ("rls_pf", c) in rmse:
            k, p = rmse[("kalman", c)], rmse[("rls_pf", c)]
            apart = float(k["ci_high"]) < float(p["ci_low"]) or float(p["ci_high"]) < float(
                k["ci_low"])
            pair = (f", Kalman / PF {report.fmt(float(k['mean']) / float(p['mean']))}"
                    f" ({'intervals apart' if apart else 'intervals overlap'})")
        parts.append(f"{c}: lowest {best} {report.fmt(by[best])} mrad{pair}")
    table = matrix_rows(rows)
    return f"""
**Every tracker, still and moving, with and without the coarse camera** (`airborne.matrix`:
{len(table)} variants, the oracle included, on the first {rows[0]["runs"]} runs and
{m["duration_s"]:g} s of Tab. 1's closed loop, from its own start; the two-stage sensor at the
loop's hand-back; the platform moving as `{cfg["airborne"]["platform"]}`; radial error, the
indicators from the first settled lock as Tab. 1's). RMSE per cell: {"; ".join(parts)}.

{_md_table(table, list(table[0]))}"""


def section(cfg: Mapping[str, Any], root: str | Path = ".") -> str:
    """The report's airborne section as Markdown, from the study's files under ``root``."""
    a = cfg.get("airborne")
    if not a:
        return "## The airborne terminal\nThe config has no `airborne` section: not run.\n"
    base = Path(root) / "data" / "airborne" / "main"
    ind = read_csv(base / "0_indicators.csv")
    ratios = read_csv(base / "0_ratios.csv")
    rej = read_csv(base / "0_rejection.csv")
    p = cfg["platforms"][a["platform"]]
    lines = ", ".join(f"{x['urad']:g} urad at {x['f_hz']:g} Hz" for x in p["lines"])
    los = {r["stabilisation"]: float(r["los_rms_urad"]) for r in rej if r.get("stabilisation")}
    verdict_rows = verdicts(ratios)
    runs = ind[0]["runs"] if ind else "0"
    path = Path(root) / "data" / "airborne" / "handover.csv"
    handover = handover_text(cfg, read_csv(path)) if a.get("handover") else ""
    matrix_path = Path(root) / "data" / "airborne" / "matrix.csv"
    matrix = matrix_text(cfg, read_csv(matrix_path) if matrix_path.exists() else [])
    sweeps = sweeps_text(cfg, root)
    text = f"""## The airborne terminal
The paper's terminal is airborne; its test bed, and our closed loop, hold it still. Here the
gimbal's base moves as the `{a["platform"]}` platform (`platforms` section): per axis, attitude
wander of {p["wander_mrad"]:g} mrad rms (second-order Gauss-Markov, tau {p["wander_tau_s"]:g} s)
plus broadband vibration of {p["vibration_urad"]:g} urad rms over
{p["vibration_band_hz"][0]:g}-{p["vibration_band_hz"][1]:g} Hz and lines of {lines}. The levels
are assumed, of the order the terminal literature reports, not one aircraft's measurement
(Arnon & Kopeika 1997, Proc. IEEE 85(10) 1646; Wittig et al. 1990, Proc. SPIE 1218 205, behind
ESA's SILEX platform model; MIL-STD-810H Method 514.8 for aircraft vibration's broadband and
line structure). The base drags the load through the motor's back-EMF and viscous drag
(aptrack.airborne). A stabilised gimbal (`inertial`: a rate gyro on the load) meets it with the
servo's loop, an input disturbance rejected by s P S; `feedforward` adds the airframe's measured
rate ({cfg["loop"].get("base_rate_bandwidth_hz", 50.0):g} Hz sensor) against the drag; the lab's
`encoder` servo holds the angle relative to the aircraft, so the tracker must follow the
aircraft's attitude as target motion. The base's motion at the line of sight before any tracker
acts (rms per axis): {", ".join(f"{m} {report.fmt(v)} urad" for m, v in los.items())} (in `encoder`
mode most of it is the attitude wander, for the tracker to follow).

**The servo's disturbance rejection** at the platform's frequencies (python-control, the servo's
continuous design; S = 1 / (1 + C P) is the PD loop's sensitivity function):

{_md_table(rejection_rows(rej), list(rejection_rows(rej)[0]) if rej else ["where"])}
**Every tracker and the oracle, base still and moving** ({runs} paired runs: the first of
Tab. 1's closed loop, the same camera noise and tracker seeds; radial error; the link for a
Gaussian beam of 1/e^2 half-angle {a["divergence_mrad"]:g} mrad, an outage being a fade beyond
{a["threshold_db"]:g} dB, counted from the end of the start-up):

{_md_table(indicator_rows(ind), ["tracker", "condition", *LABELS.values()])}
**Does the paper's comparison survive on a moving platform?** {claim_text(verdict_rows)}

{_md_table(verdict_rows, ["condition", "indicator", "Kalman/PF [95% CI]", "verdict"])}
{matrix}
{handover}
{sweeps}
{mirror_text(cfg, rej)}"""
    return text


def mirror_text(cfg: Mapping[str, Any], rej: Sequence[Mapping[str, str]]) -> str:
    """Why the fast steering mirror is not built, with the jitter it would be for (from data)."""
    h = frame_period(cfg)
    above = {
        r["stabilisation"]: (float(r["above_camera_urad"]), float(r["los_rms_urad"]),
                             float(r["camera_ceiling_hz"]))
        for r in rej
        if r.get("stabilisation") and r.get("above_camera_urad") not in (None, "")
    }
    share = ""
    if "inertial" in above:
        hi, total, ceiling = above["inertial"]
        share = (
            f" On the stabilised (`inertial`) gimbal, {report.fmt(hi)} urad rms of the line of "
            f"sight's {report.fmt(total)} urad lies above {ceiling:g} Hz (expected, per axis, "
            f"before any tracker acts): that is what a mirror with a sensor of its own could "
            f"take, against the {cfg['airborne']['divergence_mrad']:g} mrad beam of this study."
        )
    return f"""
**Not built: a fast steering mirror.** A mirror's job is the jitter above the gimbal's
bandwidth. Driven by the only fine sensor here, the {1 / h:g} Hz camera, its loop could reach no
higher than the gimbal's own ({cfg["loop"]["bandwidth_hz"]:g} Hz, already at the sampled
loop's ceiling of a tenth of the frame rate; the camera's Nyquist frequency is {0.5 / h:g} Hz),
so it would add a second actuator with nothing new to act on. A mirror that helps needs a fine
sensor of its own at kHz rates (a quadrant detector on the beacon), a loop element this
repository does not model; that is why it is left out rather than added as an option that
could only reproduce the gimbal.{share}
"""


def sweep_rows(cfg: Mapping[str, Any], root: str | Path = ".") -> list[dict[str, str]]:
    """The ``airborne.sweeps`` points, from ``data/airborne/<sweep>/<point>_*.csv``.

    Per point and condition: the Kalman / PF RMSE ratio, its verdict and each tracker's time
    within 3 dB.
    """
    out = []
    for sweep, points in (cfg["airborne"].get("sweeps") or {}).items():
        for i, setting in enumerate(points):
            base = Path(root) / "data" / "airborne" / sweep
            ratios = verdicts([{**r, "sweep": "main"} for r in read_csv(
                base / f"{i}_ratios.csv")])
            within = {
                (r["condition"], r["tracker"]): r
                for r in read_csv(base / f"{i}_indicators.csv")
                if r["indicator"] == "within_3db"
            }
            for r in ratios:
                if r["indicator"] != "rmse":
                    continue
                row = {
                    "sweep": sweep,
                    "setting": ", ".join(f"{k.split('.')[-1]} {v}" for k, v in setting.items()
                                         if not isinstance(v, list)),
                    "condition": r["condition"],
                    "Kalman/PF RMSE [95% CI]": r["Kalman/PF [95% CI]"],
                    "verdict": r["verdict"],
                }
                for v in ("rls_pf", "kalman"):
                    w = within.get((r["condition"], v))
                    row[f"{v} within 3 dB / %"] = "" if w is None else report.with_ci(
                        100 * float(w["mean"]), 100 * float(w["ci_low"]),
                        100 * float(w["ci_high"]))
                out.append(row)
    return out


def sweeps_text(cfg: Mapping[str, Any], root: str | Path = ".") -> str:
    """The sweeps' paragraph and table; what runs them when the config has none."""
    table = sweep_rows(cfg, root)
    if not table:
        return (
            "\n**Sweeps over the vibration level, the attitude wander and the servo bandwidth**: "
            "none in this config (`airborne.sweeps`; config/large.yaml runs them).\n"
        )
    changed = sum(r["verdict"] != "PF better" for r in table)
    return f"""
**Sweeps** (`airborne.sweeps`: each point reruns the study, still and moving, on the same runs;
the vibration's lines scale with its broadband level). The PF's RMSE is the smaller one (the
ratio's interval above 1) in {len(table) - changed} of the {len(table)} points and conditions:

{_md_table(table, list(table[0]))}"""
