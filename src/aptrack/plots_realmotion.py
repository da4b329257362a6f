"""Real motion's figure: a Fig. 4-style tracking error of every tracker on one trajectory.

The open loop's error (truth - one-step prediction) and, where the trajectory runs in the closed
loop, the pointing error (truth - the gimbal's pointing) beside it, on the same scales. Draws
what :func:`aptrack.realmotion.metrics` computed (the error bands) and computes nothing of its
own; saved through :func:`aptrack.plots.save`, so a rebuild writes the same bytes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .plots import mark_segments, plt

COLOURS = ("#D55E00", "#0072B2", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
#: The y range of the signed panels, in FOVs: linear inside, logarithmic beyond (divergence).
LINEAR_FOV = 1.0


def error_figure(
    bands: Mapping[str, np.ndarray],
    variants: Sequence[str],
    fov: float,
    title: str,
    stats: Mapping[str, float] | None = None,
    closed: Mapping[str, np.ndarray] | None = None,
    closed_variants: Sequence[str] = (),
    segment_starts: Sequence[float] | None = None,
) -> Figure:
    """Tracking error against time on one trajectory: azimuth, elevation and radial.

    Parameters
    ----------
    bands
        ``t`` and ``{variant}__{axis}__median``, ``__p05``, ``__p95`` (rad), for ``axis`` in
        azimuth, elevation, radial.
    variants
        The trackers drawn, in order.
    fov
        Field of view (lock radius), rad: dashed.
    title
        The trajectory's name (and what it is).
    stats
        Its :func:`aptrack.trajectory.statistics`, shown in the title when given.
    closed, closed_variants
        The closed loop's bands (the pointing error) and its trackers: a second column.
    segment_starts
        The trajectory's segment marks, s (its joins are drawn dotted), or None for none.

    Returns
    -------
    matplotlib.figure.Figure
        Three rows sharing the time axis (one column per loop, rows sharing their scale); the
        signed errors on a symmetric-log scale (linear within one FOV), the radial error on a
        log scale, so a diverging tracker's radians and a locked one's tenths of a milliradian
        both show.
    """
    loops = [("open loop: truth - one-step prediction", bands, variants)]
    if closed is not None:
        loops.append(("closed loop: truth - pointing", closed, closed_variants))
    fig, grid = plt.subplots(
        3, len(loops), figsize=(11 if len(loops) == 1 else 15, 8), sharex=True, sharey="row",
        layout="constrained", squeeze=False,
    )  # fmt: skip
    fov_mrad = 1e3 * fov
    # one colour per tracker across both columns
    names_all = list(dict.fromkeys([*variants, *closed_variants]))
    colours = {v: COLOURS[i % len(COLOURS)] for i, v in enumerate(names_all)}
    for col, (label, data, names) in enumerate(loops):
        t = data["t"]
        axes = grid[:, col]
        for ax, axis in zip(axes, ("azimuth", "elevation", "radial"), strict=True):
            for v in names:
                key = f"{v}__{axis}"
                if f"{key}__median" not in data:
                    continue
                ax.fill_between(
                    t, 1e3 * data[f"{key}__p05"], 1e3 * data[f"{key}__p95"],
                    color=colours[v], alpha=0.2, lw=0,
                )  # fmt: skip
                ax.plot(t, 1e3 * data[f"{key}__median"], color=colours[v], lw=0.8, label=v)
            if axis == "radial":
                ax.set_yscale("log")
                ax.axhline(fov_mrad, color="k", lw=0.8, ls="--")
                ax.set_ylabel("radial error / mrad")
            else:
                ax.set_yscale("symlog", linthresh=LINEAR_FOV * fov_mrad)
                for sign in (-1, 1):
                    ax.axhline(sign * fov_mrad, color="k", lw=0.8, ls="--")
                ax.set_ylabel(f"{'pitch' if axis == 'elevation' else axis} error / mrad")
            mark_segments(ax, segment_starts)
            ax.grid(alpha=0.3)
        axes[0].set_title(label, fontsize=9)
        axes[-1].set_xlabel("t / s")
        axes[0].legend(fontsize=8, loc="upper right", ncol=len(names))
    head = f"{title}: tracking error, median and 5-95% over runs"
    if stats:
        head += (
            f"\nsky rate up to {1e3 * stats['sky_rate_max']:.1f} mrad/s, acceleration up to "
            f"{1e3 * stats['sky_accel_max']:.1f} mrad/s^2; azimuth rate up to "
            f"{1e3 * stats['azimuth_rate_max']:.1f} mrad/s; dashed: the {fov_mrad:g} mrad FOV"
        )
    fig.suptitle(head, fontsize=10)
    return fig
