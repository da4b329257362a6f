"""Real motion's figure: a Fig. 4-style tracking error of every tracker on one trajectory.

Draws what :func:`aptrack.realmotion.metrics` computed (the error bands) and computes nothing of
its own; saved through :func:`aptrack.plots.save`, so a rebuild writes the same bytes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .plots import plt

COLOURS = ("#D55E00", "#0072B2", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
#: The y range of the signed panels, in FOVs: linear inside, logarithmic beyond (divergence).
LINEAR_FOV = 1.0


def error_figure(
    bands: Mapping[str, np.ndarray],
    variants: Sequence[str],
    fov: float,
    title: str,
    stats: Mapping[str, float] | None = None,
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

    Returns
    -------
    matplotlib.figure.Figure
        Three rows sharing the time axis; the signed errors on a symmetric-log scale (linear
        within one FOV), the radial error on a log scale, so a diverging tracker's radians and
        a locked one's tenths of a milliradian both show.
    """
    t = bands["t"]
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True, layout="constrained")
    fov_mrad = 1e3 * fov
    for ax, axis in zip(axes, ("azimuth", "elevation", "radial"), strict=True):
        for v, colour in zip(variants, COLOURS, strict=False):
            key = f"{v}__{axis}"
            if f"{key}__median" not in bands:
                continue
            ax.fill_between(
                t, 1e3 * bands[f"{key}__p05"], 1e3 * bands[f"{key}__p95"],
                color=colour, alpha=0.2, lw=0,
            )  # fmt: skip
            ax.plot(t, 1e3 * bands[f"{key}__median"], color=colour, lw=0.8, label=v)
        if axis == "radial":
            ax.set_yscale("log")
            ax.axhline(fov_mrad, color="k", lw=0.8, ls="--")
            ax.set_ylabel("radial error / mrad")
        else:
            ax.set_yscale("symlog", linthresh=LINEAR_FOV * fov_mrad)
            for sign in (-1, 1):
                ax.axhline(sign * fov_mrad, color="k", lw=0.8, ls="--")
            ax.set_ylabel(f"{'pitch' if axis == 'elevation' else axis} error / mrad")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t / s")
    axes[0].legend(fontsize=8, loc="upper right", ncol=len(variants))
    head = f"{title}: tracking error (truth - one-step prediction), median and 5-95% over runs"
    if stats:
        head += (
            f"\nsky rate up to {1e3 * stats['sky_rate_max']:.1f} mrad/s, acceleration up to "
            f"{1e3 * stats['sky_accel_max']:.1f} mrad/s^2; azimuth rate up to "
            f"{1e3 * stats['azimuth_rate_max']:.1f} mrad/s; dashed: the {fov_mrad:g} mrad FOV"
        )
    fig.suptitle(head, fontsize=10)
    return fig
