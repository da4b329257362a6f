"""The baselines' figures: the forest plot of paired ratios against the paper's PF, and the sweep.

:func:`forest`: one row per tracker, one panel per indicator (RMSE and error margin by
default): the paired ratio tracker / ``rls_pf`` with its paired-bootstrap CI
(:func:`aptrack.baselines.ratios_against`) on a log axis, 1 marked: right of 1, the paper's PF
is better. :func:`sweep_figure`: one row per sweep of the ``baselines`` section, one panel per
indicator: the mean and CI at each value of the swept parameter
(:func:`aptrack.baselines.sweep`), the paper's PF on the same runs as a band. Both draw what
they are given and compute nothing; the PNG and SVG go through :func:`aptrack.plots.save`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

LABELS = {"rmse": "RMSE", "error_margin": "error margin", "response_time": "response time",
          "lose_tracking": "lose-tracking time"}


def forest(
    rows: Sequence[Mapping[str, Any]],
    indicators: Sequence[str] = ("rmse", "error_margin"),
    reference: str = "rls_pf",
    axis: str | None = None,
    level: float = 0.95,
) -> Figure:
    """Forest plot of paired ratios ``numerator / reference`` with CIs, one panel per indicator.

    Parameters
    ----------
    rows : ratio rows (``numerator``, ``denominator``, ``axis``, ``indicator``, ``ratio``,
        ``ci_low``, ``ci_high``), as :func:`aptrack.baselines.ratios_against` or
        ``data/ratios.csv`` give them (strings or numbers).
    indicators : the panels.
    reference : the denominator shown.
    axis : keep only this error axis (default: whatever the rows hold, which must be one).
    level : the CIs' confidence level, for the label (``metrics.ci_level``).
    """
    keep = [
        r for r in rows if r["denominator"] == reference and (axis is None or r["axis"] == axis)
    ]
    trackers = list(dict.fromkeys(r["numerator"] for r in keep))
    fig, axes = plt.subplots(
        1, len(indicators), figsize=(3.2 * len(indicators) + 1.2, 0.36 * len(trackers) + 1.3),
        sharey=True, squeeze=False,
    )
    for ax, ind in zip(axes[0], indicators, strict=True):
        by = {r["numerator"]: r for r in keep if r["indicator"] == ind}
        for y, name in enumerate(trackers):
            if name not in by:
                continue
            r = by[name]
            ratio, lo, hi = float(r["ratio"]), float(r["ci_low"]), float(r["ci_high"])
            ax.errorbar(ratio, y, xerr=[[ratio - lo], [hi - ratio]], fmt="o", color="#0072B2",
                        ms=4, capsize=2, lw=1)
        ax.axvline(1.0, color="0.4", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_title(f"{LABELS.get(ind, ind)} / {reference}", fontsize=9)
        ax.grid(axis="x", color="0.9", lw=0.6)
    axes[0][0].set_yticks(range(len(trackers)), trackers, fontsize=8)
    axes[0][0].invert_yaxis()
    fig.supxlabel(f"paired ratio (above 1: {reference} is better), {level:.0%} CI", fontsize=8)
    fig.tight_layout()
    return fig


def sweep_figure(
    rows: Sequence[Mapping[str, Any]],
    indicators: Sequence[str] = ("rmse", "error_margin", "lose_tracking"),
    reference: str = "reference",
    level: float = 0.95,
) -> Figure:
    """Each baseline's indicators against its free parameter: one row per sweep, one column each.

    Parameters
    ----------
    rows : :func:`aptrack.baselines.sweep`'s rows (strings or numbers): ``sweep``, ``variant``,
        ``setting``, ``at_configured``, the swept options' columns, ``indicator``, ``unit``,
        ``mean``, ``ci_low``, ``ci_high``. The first option of a sweep's setting is the x axis
        (log where its values are positive and span more than a factor of 10); a sweep of more
        options draws one line per combination of the others. A dotted vertical line marks the
        variant's configured value.
    indicators : the columns (the open loop's response time is 0 by construction, so not drawn
        by default).
    reference : the sweep name of the rows holding the paper's PF on the same runs
        (:data:`aptrack.baselines.REFERENCE`), drawn as a grey line and band (its mean and CI).
    level : the CIs' confidence level, for the label.
    """

    def num(r: Mapping[str, Any], key: str) -> float:
        return float(r[key])

    ref = {r["indicator"]: r for r in rows if r["sweep"] == reference}
    names = list(dict.fromkeys(r["sweep"] for r in rows if r["sweep"] != reference))
    fig, axes = plt.subplots(
        len(names), len(indicators), figsize=(2.6 * len(indicators) + 0.6, 1.9 * len(names) + 0.7),
        squeeze=False,
    )
    units = {r["indicator"]: r["unit"] for r in rows}
    for i, name in enumerate(names):
        mine = [r for r in rows if r["sweep"] == name]
        options = [part.split("=")[0] for part in mine[0]["setting"].split(", ")]
        x_opt, others = options[0], options[1:]
        xs = sorted({num(r, x_opt) for r in mine})
        log = min(xs) > 0 and max(xs) / min(xs) > 10
        lines = list(dict.fromkeys(tuple(str(r[o]) for o in others) for r in mine))
        for j, ind in enumerate(indicators):
            ax = axes[i][j]
            if ind in ref:
                r = ref[ind]
                ax.axhspan(num(r, "ci_low"), num(r, "ci_high"), color="0.85", lw=0)
                ax.axhline(num(r, "mean"), color="0.5", lw=0.8)
            for k, line in enumerate(lines):
                pts = sorted(
                    (num(r, x_opt), num(r, "mean"), num(r, "ci_low"), num(r, "ci_high"))
                    for r in mine
                    if r["indicator"] == ind and tuple(str(r[o]) for o in others) == line
                )
                if not pts:
                    continue
                x, m, lo, hi = (list(c) for c in zip(*pts, strict=True))
                label = ", ".join(f"{o}={float(v):g}" for o, v in zip(others, line, strict=True))
                ax.errorbar(x, m, yerr=[[a - b for a, b in zip(m, lo, strict=True)],
                                        [b - a for a, b in zip(m, hi, strict=True)]],
                            fmt="o-", ms=3, lw=1, capsize=2, color=f"C{k}", label=label or None)
            for x_conf in {num(r, x_opt) for r in mine if str(r["at_configured"]) == "1"}:
                ax.axvline(x_conf, color="0.3", lw=0.8, ls=":")
            if log:
                ax.set_xscale("log")
            ax.ticklabel_format(axis="y", useOffset=False, style="plain")
            if max(abs(num(r, "ci_high")) for r in mine if r["indicator"] == ind) == 0:
                ax.set_ylim(-0.05, 1.0)  # 0 at every point: show it as 0, not as a 1e-17 axis
            ax.tick_params(labelsize=7)
            if i == 0:
                ax.set_title(f"{LABELS.get(ind, ind)} / {units.get(ind, '')}", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"{mine[0]['variant']}", fontsize=8)
            ax.set_xlabel(x_opt, fontsize=7)
            if others and j == len(indicators) - 1:
                ax.legend(fontsize=6, frameon=False)
            ax.grid(color="0.92", lw=0.6)
    fig.suptitle(
        f"mean and {level:.0%} CI per setting; grey: rls_pf on the same runs; dotted: configured",
        fontsize=8,
    )
    fig.tight_layout()
    return fig
