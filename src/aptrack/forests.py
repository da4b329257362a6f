"""The report's forest plots: which paired ratios each one shows, read from the pipeline's CSVs.

Each forest is a kind (:data:`KINDS`): the key comparison (Kalman / PF in both loops, beside the
paper's printed ratio), the closed loop's sweeps, the open loop's sensitivity sweeps, the
measurement faults, the classical baselines and the real-motion trajectories. :func:`rows`
picks a kind's ratios out of the ratio CSVs (``data/main/ratios.csv``,
``data/closed/ratios.csv``, ``data/ratios.csv``, ``data/baselines/ratios.csv``,
``data/trajectories/ratios.csv``) as :func:`aptrack.plots.forest` draws them; :func:`figure`
draws one. Nothing here computes a ratio: the CIs are the paired-bootstrap intervals of those
files.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.figure import Figure

from . import plots
from .store import read_csv

ALL = ("error_margin", "rmse", "response_time", "lose_tracking")
#: Each kind: the ratio files it reads (by role) and the indicators it draws.
KINDS: dict[str, dict[str, Any]] = {
    "comparison": {"inputs": ("open", "closed"), "indicators": ALL},
    "loop_sweeps": {"inputs": ("sweeps", "closed"), "indicators": ALL},
    "sweeps": {"inputs": ("sweeps",), "indicators": ("rmse", "error_margin", "lose_tracking")},
    "faults": {"inputs": ("sweeps",), "indicators": ("rmse", "error_margin", "lose_tracking")},
    "baselines": {"inputs": ("baselines",), "indicators": ("rmse", "error_margin")},
    "trajectories": {"inputs": ("trajectories", "trajectories_closed"),
                     "indicators": ("rmse", "error_margin", "lose_tracking")},
}
PAIR = ("kalman", "rls_pf")


def _pick(rows, axis, numerator=PAIR[0], denominator=PAIR[1], **match):
    return [
        r
        for r in rows
        if r["axis"] == axis
        and r["numerator"] == numerator
        and r["denominator"] == denominator
        and all(r.get(k) == v for k, v in match.items())
    ]


def setting_label(setting: str) -> str:
    """A sweep point's overrides (JSON, as the ratio CSVs hold them) as ``key=value`` text."""
    try:
        point = json.loads(setting)
    except ValueError:
        return setting
    if not isinstance(point, dict):
        return setting
    return ", ".join(
        f"{k.rsplit('.', 1)[-1]}={v:g}" if isinstance(v, float) else f"{k.rsplit('.', 1)[-1]}={v}"
        for k, v in point.items()
    ) or "default"


def paper_ratios(paper: Sequence[Mapping[str, str]]) -> dict[str, float]:
    """The paper's Kalman / PF ratio of each indicator, from its printed Tab. 1."""
    return {p["indicator"]: float(p["kalman"]) / float(p["rls_pf"]) for p in paper}


def rows(
    kind: str, files: Mapping[str, list[dict[str, str]]], cfg: Mapping[str, Any]
) -> list[dict]:
    """A kind's forest rows: ``label``, ``series``, ``indicator``, ``ratio`` and its CI.

    ``files`` maps each of the kind's inputs (``KINDS[kind]["inputs"]``) to its CSV rows.
    """
    axis = cfg["metrics"]["tab1_axis"]
    out: list[dict] = []
    if kind == "comparison":
        for loop in sorted(("open", "closed"), key=lambda m: m != cfg["loop"]["mode"]):
            out += [{**r, "label": f"{loop} loop"} for r in _pick(files[loop], axis)]
    elif kind == "loop_sweeps":
        first = cfg["loop"]["sweep_variants"]
        num, den = first[1], first[0]
        runs = next((r["runs"] for r in files["closed"]), "?")
        out += [
            {**r, "label": f"as Tab. 1 ({runs} runs)"}
            for r in _pick(files["closed"], axis, num, den)
        ]
        out += [
            {**r, "label": f"{r['sweep'].removeprefix('loop_')}: {setting_label(r['setting'])}"}
            for r in _pick(files["sweeps"], axis, num, den)
            if r["sweep"].startswith("loop_")
        ]
    elif kind == "sweeps":
        out += [
            {**r, "label": f"{r['sweep']}: {setting_label(r['setting'])}"}
            for r in _pick(files["sweeps"], axis)
            if r["sweep"] not in ("main", "faults") and not r["sweep"].startswith("loop_")
        ]
    elif kind == "faults":
        names = list(cfg["faults"]["scenarios"])
        for num, den in cfg["faults"]["ratios"]:
            out += [
                {**r, "label": names[int(r["point"])], "series": f"{num} / {den}"}
                for r in _pick(files["sweeps"], axis, num, den, sweep="faults")
                if int(r["point"]) < len(names)
            ]
    elif kind == "baselines":
        out += [
            {**r, "label": r["numerator"]}
            for r in files["baselines"]
            if r["axis"] == axis and r["denominator"] == "rls_pf"
        ]
    elif kind == "trajectories":  # each trajectory in both loops, side by side
        for loop, role in (("open", "trajectories"), ("closed", "trajectories_closed")):
            out += [
                {**r, "label": r["trajectory"], "series": f"{loop} loop"}
                for r in _pick(files[role], axis)
            ]
    else:
        raise ValueError(f"unknown forest {kind!r}; one of {sorted(KINDS)}")
    return out


def xlabel(kind: str, cfg: Mapping[str, Any]) -> str:
    """What a kind's ratios are, and which side of 1 is better."""
    level = f"{cfg['metrics']['ci_level']:.0%} CI"
    axis = cfg["metrics"]["tab1_axis"]
    if kind == "loop_sweeps":
        den, num = cfg["loop"]["sweep_variants"][:2]
        return f"paired ratio {num} / {den}, {axis} error, {level} (above 1: {den} better)"
    if kind == "faults":
        return f"paired ratio, {axis} error, {level} (above 1: the denominator better)"
    if kind == "baselines":
        return f"paired ratio tracker / rls_pf, {axis} error, {level} (above 1: rls_pf better)"
    return f"paired ratio kalman / rls_pf, {axis} error, {level} (above 1: the PF better)"


def figure(
    kind: str,
    paths: Mapping[str, str],
    cfg: Mapping[str, Any],
    paper: Sequence[Mapping[str, str]] = (),
) -> Figure:
    """A kind's forest plot from its ratio files (``paths``: input role to CSV path)."""
    files = {role: read_csv(paths[role]) for role in KINDS[kind]["inputs"]}
    picked = rows(kind, files, cfg)
    if not picked:
        raise ValueError(f"forest {kind!r}: no ratio rows in {sorted(paths.values())}")
    refs = paper_ratios(paper) if kind == "comparison" and paper else None
    return plots.forest(
        picked, KINDS[kind]["indicators"], xlabel=xlabel(kind, cfg), references=refs,
        reference_label="the paper's Kalman / PF",
    )
