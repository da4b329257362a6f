"""The baselines' figure: a forest plot of every tracker's paired ratios against the paper's PF.

One row per tracker, one panel per indicator (RMSE and error margin by default): the paired
ratio tracker / ``rls_pf`` with its paired-bootstrap CI (:func:`aptrack.baselines.ratios_against`)
on a log axis, 1 marked: right of 1, the paper's PF is better. Draws what it is given and
computes nothing; the PNG and SVG go through :func:`aptrack.plots.save`.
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
