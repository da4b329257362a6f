"""The link figure of the airborne study (:mod:`aptrack.airborne_study`), beside Tab. 1.

For every tracker and condition (the base still, and moving under each stabilisation mode): the
fraction of the time the received power of the stated Gaussian beam falls beyond 3 dB of its
peak (100% minus the time within, on a symmetric-log axis: a good tracker is out for a fraction
of a percent, a lost one for most of the run, and both must be readable), and the longest
outage, means over the paired runs with their confidence intervals. The numbers are the study's
rows; nothing is computed here but that complement.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

plt.rcParams["svg.hashsalt"] = "aptrack"

PANELS = (
    ("within_3db", "time beyond 3 dB of the peak", 100.0, "%"),
    ("longest_outage_s", "longest outage", 1.0, "s"),
)
#: Below this (%) the outage axis is linear: a hundredth of a percent is 0.12 s of the 120 s path.
LINEAR_BELOW_PERCENT = 0.01


def link_figure(rows: Sequence[Mapping[str, str]], cfg: Mapping[str, Any]) -> Figure:
    """Time within 3 dB and longest outage per tracker and condition, main point only.

    Parameters
    ----------
    rows
        The study's indicator rows (``data/airborne/main_0_indicators.csv``).
    cfg
        The config (``airborne``: the beam, for the title).
    """
    rows = [r for r in rows if r.get("sweep", "main") == "main"]
    trackers = list(dict.fromkeys(r["tracker"] for r in rows))
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    a = cfg["airborne"]
    fig, axes = plt.subplots(
        1,
        2,
        figsize=(10, 0.5 * len(trackers) * len(conds) / 2 + 2.2),
        layout="constrained",
        sharey=True,
    )
    colours = plt.get_cmap("tab10")
    for ax, (ind, label, scale, unit) in zip(axes, PANELS, strict=True):
        for j, cond in enumerate(conds):
            for i, tr in enumerate(trackers):
                r = next(
                    (
                        x
                        for x in rows
                        if x["condition"] == cond and x["tracker"] == tr and x["indicator"] == ind
                    ),
                    None,
                )
                if r is None:
                    continue
                m, lo, hi = (float(r[k]) * scale for k in ("mean", "ci_low", "ci_high"))
                if ind == "within_3db":  # the complement: time beyond the threshold
                    m, lo, hi = scale - m, scale - hi, scale - lo
                y = i + (j - (len(conds) - 1) / 2) * 0.8 / max(len(conds), 1)
                err = [[max(m - lo, 0.0)], [max(hi - m, 0.0)]] if np.isfinite(lo + hi) else None
                ax.errorbar(
                    m,
                    y,
                    xerr=err,
                    fmt="o",
                    ms=4,
                    capsize=2,
                    lw=1,
                    color=colours(j),
                    label=cond if i == 0 else None,
                )
        # A t interval on few runs can leave the possible range: the axis shows what can happen.
        if ind == "within_3db":
            ax.set_xscale("symlog", linthresh=LINEAR_BELOW_PERCENT)
            ax.set_xlim(0, 100)
        else:
            ax.set_xlim(left=0)
        ax.set_xlabel(f"{label} ({unit})")
        ax.grid(axis="x", lw=0.4, alpha=0.5)
    axes[0].set_yticks(range(len(trackers)), trackers)
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(
        f"The link's view: Gaussian beam, 1/e\u00b2 half-angle {a['divergence_mrad']:g} "
        f"mrad, outage beyond {a['threshold_db']:g} dB ({rows[0]['runs']} paired runs)",
        fontsize=10,
    )
    return fig
