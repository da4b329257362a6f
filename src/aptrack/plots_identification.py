"""The identification study's figure: identified (a, b) against the true ones, on every path.

Draws what :func:`aptrack.idstudy.run_path` computed (the median over runs of each identifying
tracker's (a, b) in use, azimuth) and computes nothing of its own beyond picking the series.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .plots import plt

#: Okabe-Ito's colours and Tol's muted ones, without black: the truth is drawn black.
COLOURS = ("#D55E00", "#0072B2", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#882255",
           "#999933", "#44AA99", "#AA4499", "#888888", "#332288")
#: The b axis, rad/s^3: five times the model paths' largest jerk (10 mrad/s^3), so that the
#: literal eq. (10)'s swings (rad/s^3) do not flatten every other tracker's b.
B_LIMIT = 0.05


def params_figure(
    series: Mapping[str, np.ndarray], paths: Sequence[str], trackers: Sequence[str]
) -> Figure:
    """The a (top) and b (bottom) in use against time, one column per path, azimuth axis.

    ``series`` holds ``<path>/t``, ``<path>/<tracker>`` (2 axes, T, 2) and, on model paths,
    ``<path>/params`` (the truth, drawn black). The a axis is clipped to [-5, 20] 1/s, so that
    the errors-in-variables ceiling 5/(16 h) (15.6 1/s at 50 Hz) shows, the b axis to
    +-:data:`B_LIMIT`.
    """
    fig, axes = plt.subplots(2, len(paths), figsize=(3.4 * len(paths), 5.2), squeeze=False)
    for j, path in enumerate(paths):
        t = series[f"{path}/t"]
        for i, name in enumerate(("a (1/s)", "b (rad/s^3)")):
            ax = axes[i, j]
            if f"{path}/params" in series:
                ax.plot(t, series[f"{path}/params"][0, :, i], color="k", lw=2.0, label="true",
                        zorder=100)  # fmt: skip
            for c, tracker in enumerate(trackers):
                key = f"{path}/{tracker}"
                if key in series:
                    y = series[key][0, :, i]
                    # The roughest series beneath the smoother ones, which it would hide.
                    rough = float(np.nanstd(np.diff(y))) if y.size > 1 else 0.0
                    ax.plot(t, y, color=COLOURS[c % len(COLOURS)], lw=1.0, label=tracker,
                            zorder=-rough if np.isfinite(rough) else 0.0)  # fmt: skip
            if i == 0:
                ax.set_ylim(-5.0, 20.0)
                ax.set_title(path)
            else:
                ax.set_ylim(-B_LIMIT, B_LIMIT)
                ax.set_xlabel("t (s)")
            if j == 0:
                ax.set_ylabel(name)
    axes[0, 0].legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    return fig
