"""The figures, one function each: Fig. 3, Fig. 4 and the forest plot of paired ratios.

Fig. 3 is the trajectory, Fig. 4 the tracking error; the forest plot (:func:`forest`) is what
the report's comparisons open with.

Each function draws what it is given and computes nothing of its own; the figures rule and the
report notebook call the same functions. Figures are saved as PNG and SVG with fixed metadata so
that a rebuild with the same inputs writes the same bytes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from .scenario import Scenario

# Reproducible SVG ids and no timestamps: figures rebuilt from the same data are identical.
plt.rcParams["svg.hashsalt"] = "aptrack"
SEGMENT_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442")


def mark_segments(ax, starts: Iterable[float] | None) -> None:
    """Dotted lines at the joins (every start but the first); None: an unmarked trajectory."""
    for s in list(starts if starts is not None else [])[1:]:
        ax.axvline(s, color="0.6", lw=0.8, ls=":", zorder=0)


def fig3_trajectory(scn: Scenario) -> Figure:
    """Fig. 3: the spot's path on the wall, and the azimuth and elevation it produces.

    The wall source's own figure: it takes the :class:`~aptrack.scenario.Scenario`, not a
    :class:`~aptrack.trajectory.Trajectory`, because the wall geometry it draws (the spot's
    y, z on the wall) belongs to that source alone; every other stage takes the trajectory
    (:func:`aptrack.trajectory.from_scenario`), the angles on the right.

    Parameters
    ----------
    scn
        The sampled wall path.

    Returns
    -------
    matplotlib.figure.Figure
        Left: the path on the wall, one colour and label per segment, start and end marked.
        Right: azimuth and elevation (eq. 15) against time, segment joins dotted.
    """
    fig = plt.figure(figsize=(11, 4.8), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1))
    ax_wall = fig.add_subplot(grid[:, 0])
    ax_az = fig.add_subplot(grid[0, 1])
    ax_el = fig.add_subplot(grid[1, 1], sharex=ax_az)
    for i, label in enumerate(scn.labels):
        sel = scn.segment == i
        # Include the next sample so the coloured pieces join without gaps.
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            continue
        idx = np.append(idx, min(idx[-1] + 1, scn.t.size - 1))
        colour = SEGMENT_COLOURS[i % len(SEGMENT_COLOURS)]
        ax_wall.plot(scn.y[idx], scn.z[idx], color=colour, lw=2, label=f"{i + 1}: {label}")
        mid = idx[idx.size // 2]
        ax_wall.annotate(
            str(i + 1),
            (scn.y[mid], scn.z[mid]),
            textcoords="offset points",
            xytext=(6, 6),
            color=colour,
            fontweight="bold",
        )
        for ax, series in ((ax_az, scn.azimuth), (ax_el, scn.elevation)):
            ax.plot(scn.t[idx], np.rad2deg(series[idx]), color=colour, lw=1.5)
    ax_wall.plot(scn.y[0], scn.z[0], "o", color="k", ms=7, label="start")
    ax_wall.plot(scn.y[-1], scn.z[-1], "s", color="k", ms=7, label="end")
    ax_wall.set_aspect("equal", adjustable="datalim")
    ax_wall.set_xlabel("y along the wall / m")
    ax_wall.set_ylabel("z height / m")
    ax_wall.set_title("spot on the wall")
    ax_wall.grid(alpha=0.3)
    ax_wall.legend(fontsize=8, loc="best")
    for ax, name in ((ax_az, "azimuth A"), (ax_el, "elevation E")):
        mark_segments(ax, scn.segment_starts)
        ax.set_ylabel(f"{name} / deg")
        ax.grid(alpha=0.3)
    ax_az.set_title("angles seen by the tracking system, eq. (15)")
    ax_az.tick_params(labelbottom=False)
    ax_el.set_xlabel("t / s")
    return fig


TRACKER_STYLE = {
    "rls_pf": ("#D55E00", "parameter identification with PF (rls_pf)"),
    "kalman": ("#0072B2", "Kalman (kalman)"),
}


def fig4_tracking_error(
    bands: dict, segment_starts: Iterable[float] | None, fov: float
) -> Figure:
    """Fig. 4: tracking error against time in azimuth and pitch, for both of Tab. 1's trackers.

    Parameters
    ----------
    bands
        As written by the metrics stage: ``t`` and, for each tracker in ``rls_pf``, ``kalman``
        and axis in ``azimuth``, ``elevation``, ``{tracker}_{axis}_run`` (the representative run,
        the one of median RMSE), ``_median``, ``_p05`` and ``_p95`` (over runs), rad.
    segment_starts
        The trajectory's segment start times, s (its joins are marked), or None for a
        trajectory without marks.
    fov
        Field of view (lock radius), rad; drawn as +-fov.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows (azimuth, pitch) by two columns (one representative run; median and 5-95%
        band over runs).
    """
    t = bands["t"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True, layout="constrained")
    for row, (axis, name) in enumerate((("azimuth", "azimuth"), ("elevation", "pitch"))):
        for col in range(2):
            ax = axes[row, col]
            for tracker, (colour, label) in TRACKER_STYLE.items():
                key = f"{tracker}_{axis}"
                if f"{key}_run" not in bands:
                    continue
                if col == 0:
                    index = int(bands[f"{key}_index"])
                    ax.plot(
                        t,
                        1e3 * bands[f"{key}_run"],
                        color=colour,
                        lw=0.7,
                        label=f"{label}, run {index}",
                    )
                else:
                    ax.fill_between(
                        t,
                        1e3 * bands[f"{key}_p05"],
                        1e3 * bands[f"{key}_p95"],
                        color=colour,
                        alpha=0.25,
                        lw=0,
                        label=f"{label}: 5-95%",
                    )
                    ax.plot(
                        t,
                        1e3 * bands[f"{key}_median"],
                        color=colour,
                        lw=0.9,
                        label=f"{label}: median",
                    )
            for sign in (-1, 1):
                ax.axhline(sign * 1e3 * fov, color="k", lw=0.8, ls="--")
            mark_segments(ax, segment_starts)
            ax.grid(alpha=0.3)
            ax.set_ylabel(f"{name} error / mrad")
            ax.set_title(
                f"{name}: {'one representative run' if col == 0 else 'over all runs'}",
                fontsize=10,
            )
    for ax in axes[-1]:
        ax.set_xlabel("t / s")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 1].legend(fontsize=8, loc="upper right")
    joins = segment_starts is not None and len(list(segment_starts)) > 1
    fig.suptitle(
        f"tracking error (truth - one-step prediction); dashed: the +-{1e3 * fov:g} mrad"
        f" field of view{'; dotted: segment joins' if joins else ''}",
        fontsize=10,
    )
    return fig


def fig_identification(
    t: np.ndarray, bands: dict, segment_starts: Iterable[float], a_bounds: Iterable[float]
) -> Figure:
    """The identified (a, b) in use against time: median and 5-95% band over runs, per axis.

    Parameters
    ----------
    t
        Sample times, s.
    bands
        ``median``, ``p05``, ``p95`` of shape (2 axes, 2 params, T) (see
        :func:`aptrack.evaluate.identified_bands`).
    segment_starts
        Segment start times, s.
    a_bounds
        The bounds a was held in, 1/s (drawn dashed).
    """
    fig, axes = plt.subplots(2, 2, figsize=(12, 5.5), sharex=True, layout="constrained")
    for row, param in enumerate(("a / (1/s)", "b / (rad/s$^3$)")):
        for col, axis in enumerate(("azimuth", "pitch")):
            ax = axes[row, col]
            ax.fill_between(
                t,
                bands["p05"][col, row],
                bands["p95"][col, row],
                color="#CC79A7",
                alpha=0.3,
                lw=0,
                label="5-95% over runs",
            )
            ax.plot(t, bands["median"][col, row], color="#CC79A7", lw=1, label="median")
            if row == 0:
                for bound in a_bounds:
                    ax.axhline(bound, color="k", lw=0.8, ls="--")
            mark_segments(ax, segment_starts)
            ax.set_ylabel(param)
            ax.set_title(f"{axis}: identified {param.split()[0]}", fontsize=10)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t / s")
    axes[0, 0].legend(fontsize=8)
    return fig


def png_bytes(fig: Figure, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (for the report, which embeds them), and close it."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def save(fig: Figure, stem: str | Path, dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``stem.png`` and ``stem.svg`` without timestamps; return the paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=dpi, metadata={"Software": None})
    fig.savefig(paths[1], metadata={"Date": None, "Creator": None})
    plt.close(fig)
    return paths


#: Panel titles of the forest plots, by indicator.
INDICATOR_LABELS = {
    "rmse": "RMSE",
    "error_margin": "error margin",
    "response_time": "response time",
    "lose_tracking": "lose-tracking time",
}
SERIES_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9")


def forest(
    rows: Sequence[Mapping[str, Any]],
    indicators: Sequence[str],
    *,
    xlabel: str,
    references: Mapping[str, float] | None = None,
    reference_label: str = "paper",
) -> Figure:
    """A forest plot: paired ratios with their CIs, one row per label, one panel per indicator.

    Parameters
    ----------
    rows : dicts with ``label`` (the row), ``indicator`` (the panel), ``ratio``, ``ci_low``,
        ``ci_high`` (strings or numbers) and optionally ``series`` (rows of one label in several
        series are drawn side by side, coloured, with a legend). Rows keep their order.
    indicators : the panels, left to right.
    xlabel : what the ratios are (which side of 1 is better).
    references : a value per indicator drawn as a dotted line (the paper's printed ratio).
    """
    labels = list(dict.fromkeys(str(r["label"]) for r in rows))
    series = list(dict.fromkeys(str(r.get("series", "")) for r in rows))
    fig, axes = plt.subplots(
        1, len(indicators), figsize=(2.6 * len(indicators) + 1.8,
                                           max(2.2, 0.3 * len(labels) * len(series) + 1.4)),
        sharey=True, squeeze=False,
    )
    step = 0.8 / len(series)
    for ax, ind in zip(axes[0], indicators, strict=True):
        for r in rows:
            if r["indicator"] != ind:
                continue
            ratio, lo, hi = (float(r[k]) for k in ("ratio", "ci_low", "ci_high"))
            if not np.isfinite([ratio, lo, hi]).all() or min(ratio, lo, hi) <= 0:
                continue  # a log axis has no place for it; the tables give the number
            s = series.index(str(r.get("series", "")))
            y = labels.index(str(r["label"])) + (s - (len(series) - 1) / 2) * step
            ax.errorbar(ratio, y, xerr=[[ratio - lo], [hi - ratio]], fmt="o", ms=4, capsize=2,
                        lw=1, color=SERIES_COLOURS[s % len(SERIES_COLOURS)],
                        label=series[s] or None)
        ax.axvline(1.0, color="0.4", lw=0.8, ls="--")
        if references and ind in references:
            ax.axvline(references[ind], color="#CC0000", lw=1.0, ls=":",
                       label=reference_label)
        ax.set_xscale("log")
        # Plain numbers at 1-2-5 steps: a ratio reads as "x 2", not as "2 x 10^0".
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(INDICATOR_LABELS.get(ind, ind), fontsize=9)
        ax.grid(axis="x", color="0.9", lw=0.6)
        ax.tick_params(axis="x", labelsize=7)
    axes[0][0].set_yticks(range(len(labels)), labels, fontsize=8)
    axes[0][0].set_ylim(len(labels) - 0.5, -0.5)
    handles: dict[str, Any] = {}
    for ax in axes[0]:
        for handle, name in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(name, handle)
    if len(handles) > 1 or references:
        fig.legend(handles.values(), handles.keys(), loc="upper right", fontsize=7,
                   ncol=len(handles), frameon=False)
    fig.supxlabel(xlabel, fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.93 if handles else 1))
    return fig
