"""Figures of the closed pointing loop (:mod:`aptrack.loop`): servo Bode and step plots, the loop.

Each function returns a matplotlib Figure (Agg backend); the figures rule and the report notebook
save or show it. Only the servo's frequency and step responses are evaluated here, from the
system :func:`aptrack.loop.servo` returns; every number printed on a figure is
:func:`aptrack.loop.servo_summary`'s.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")

import control
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyBboxPatch

from . import loop

plt.rcParams["svg.hashsalt"] = "aptrack"


def bode_and_step(h: float, **params: Any) -> Figure:
    """The servo at the frame rate: closed-loop Bode, loop gain with its margins, step response.

    Parameters
    ----------
    h
        Frame period, s.
    **params
        The loop's keywords, as :func:`aptrack.loop.servo`.

    Returns
    -------
    matplotlib.figure.Figure
        Top left: closed-loop gain from the position set-point (and, with feed-forward, from a
        consistent command r, r' = dr/dt), the -3 dB level and the bandwidth. Bottom left: its
        phase. Top right: the loop gain broken at the drive's command (gain and phase), the
        crossover and the phase margin. Bottom right: the step response at the frame samples
        with rise time, overshoot and settling time.
    """
    d = loop.design(h, **params)
    sys = loop.servo(h, **params)
    s = loop.servo_summary(h, **params)
    f = np.geomspace(0.01, 0.5 / h, 600)  # Hz, up to the frame rate's Nyquist
    w = 2 * np.pi * f
    z = np.exp(1j * w * h)
    h_pos = np.array([complex(sys[0, 0](zi)) for zi in z])

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), layout="constrained")
    ax_mag, ax_loop = axes[0]
    ax_ph, ax_step = axes[1]
    ax_mag.semilogx(f, 20 * np.log10(np.abs(h_pos)), label="from the position set-point r")
    ax_ph.semilogx(f, np.rad2deg(np.unwrap(np.angle(h_pos))), label="from r")
    if d.feedforward:
        h_rate = np.array([complex(sys[0, 1](zi)) for zi in z])
        h_track = h_pos + 1j * w * h_rate
        ax_mag.semilogx(f, 20 * np.log10(np.abs(h_track)), label="from (r, r' = dr/dt)")
        ax_ph.semilogx(f, np.rad2deg(np.unwrap(np.angle(h_track))), label="from (r, r')")
    ax_mag.axhline(-3, color="0.5", lw=0.8, ls="--")
    ax_mag.axvline(s["bandwidth_hz"], color="0.5", lw=0.8, ls=":")
    ax_mag.set(
        ylabel="gain / dB",
        ylim=(-40, 10),
        title=(
            f"closed loop: bandwidth {s['bandwidth_hz']:.2f} Hz "
            f"(designed {s['design_bandwidth_hz']:.2f}), damping {s['damping']:.3f}"
        ),
    )
    ax_mag.title.set_fontsize(9)
    ax_mag.legend(fontsize=8)
    ax_ph.set(xlabel="frequency / Hz", ylabel="phase / deg")
    ax_ph.legend(fontsize=8)

    # Loop gain at the servo rate, L(z) = K (zI - Phi)^-1 Gamma.
    loop_gain = control.ss(d.plant.A, d.plant.B, d.gains.reshape(1, 2), [[0.0]], d.plant.dt)
    fl = np.geomspace(0.01, 0.5 / float(d.plant.dt), 800)
    zl = np.exp(2j * np.pi * fl * float(d.plant.dt))
    lg = np.array([complex(loop_gain(zi)) for zi in zl])
    ax_loop.semilogx(fl, 20 * np.log10(np.abs(lg)), color="C0")
    ax_loop.axhline(0, color="0.5", lw=0.8, ls="--")
    ax_loop.axvline(s["gain_crossover_hz"], color="0.5", lw=0.8, ls=":")
    ax_loop.set(ylabel="loop gain / dB", xlabel="frequency / Hz")
    ax_lp = ax_loop.twinx()
    ax_lp.semilogx(fl, np.rad2deg(np.unwrap(np.angle(lg))), color="C3")
    ax_lp.axhline(-180, color="C3", lw=0.8, ls="--")
    ax_lp.set_ylabel("loop phase / deg", color="C3")
    ax_loop.set_title(
        f"loop gain at the drive ({s['servo_rate_hz']:.0f} Hz): phase margin\n"
        f"{s['phase_margin_deg']:.1f} deg at {s['gain_crossover_hz']:.2f} Hz, "
        f"gain margin {s['gain_margin_db']:.1f} dB",
        fontsize=9,
    )

    t_end = max(10.0 / (d.damping * d.wn), 40 * h)
    t = np.arange(int(np.ceil(t_end / h))) * h
    step = np.ravel(control.forced_response(sys[0, 0], t, np.ones_like(t)).outputs)
    ax_step.step(t, step, where="post", color="0.7", lw=0.8)
    ax_step.plot(t, step, "o", ms=3, label="pointing at the frames")
    ax_step.axhline(1, color="0.5", lw=0.8, ls="--")
    ax_step.set(
        xlabel="time / s",
        ylabel="pointing / set-point step",
        title=(
            f"step: rise {1e3 * s['rise_time_s']:.0f} ms, overshoot {s['overshoot_pct']:.1f} %, "
            f"settling (2 %) {1e3 * s['settling_time_s']:.0f} ms"
        ),
    )
    ax_step.title.set_fontsize(9)
    ax_step.legend(fontsize=8)
    for ax in (ax_mag, ax_ph, ax_loop):
        ax.grid(True, which="both", lw=0.3)
    ax_step.grid(True, lw=0.3)
    return fig


def block_diagram(**params: Any) -> Figure:
    """The closed loop as a block diagram: camera, tracker, command, servo, gimbal.

    Parameters
    ----------
    **params
        The loop's keywords (:data:`aptrack.loop.DEFAULTS` where not given), printed in the
        blocks.

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = {**loop.DEFAULTS, **params}
    fig, ax = plt.subplots(figsize=(9.5, 3.6), layout="constrained")
    ax.set(xlim=(0, 9.4), ylim=(0, 3.6))
    ax.axis("off")
    fov = p["fov_camera"]
    fov_text = "no gate" if not np.isfinite(fov) else f"seen while |offset| <= {1e3 * fov:g} mrad"
    ff = "position + rate (feed-forward)" if p["feedforward"] else "position only"
    blocks = {
        "camera": (
            1.2,
            2.4,
            "camera\n" + fov_text + f"\nnoise {1e3 * p['meas_std']:g} mrad\ny = p + offset + noise",
        ),
        "delay": (3.5, 2.4, f"latency\n{p['latency_frames']} frame(s)"),
        "tracker": (5.6, 2.4, "tracker\nupdate(y): the target angle\nNaN outside the FOV: coast"),
        "command": (8.2, 2.4, f"command\nextrapolate((L + 1/2) h)\n{ff}"),
        "servo": (
            8.2,
            0.8,
            f"servo ({p['bandwidth_hz']:g} Hz, zeta {p['damping']:g})\n"
            "2-DOF PD + 1/(s (T s + 1))\nrate / accel limits",
        ),
        "gimbal": (3.5, 0.8, "gimbal pointing p\n(encoder)"),
    }
    for x, y, text in blocks.values():
        ax.add_patch(
            FancyBboxPatch(
                (x - 0.95, y - 0.45), 1.9, 0.9, boxstyle="round,pad=0.05", fc="#eef3fb", ec="0.3"
            )
        )
        ax.text(x, y, text, ha="center", va="center", fontsize=7.5)

    def arrow(a, b, label="", offset=(0.0, 0.12)):
        ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "->", "color": "0.2"})
        if label:
            mid = ((a[0] + b[0]) / 2 + offset[0], (a[1] + b[1]) / 2 + offset[1])
            ax.text(*mid, label, ha="center", va="bottom", fontsize=7)

    ax.text(0.05, 3.35, "target angle", fontsize=7.5)
    arrow((0.1, 3.2), (0.5, 2.75), "")
    arrow((2.15, 2.4), (2.55, 2.4), "y")
    arrow((4.45, 2.4), (4.65, 2.4))
    arrow((6.55, 2.4), (7.25, 2.4), "state")
    arrow((8.2, 1.95), (8.2, 1.25), "r, r' held per frame", offset=(0.75, -0.05))
    arrow((7.25, 0.8), (4.45, 0.8), "pointing p")
    arrow((2.55, 0.8), (1.2, 1.95), "p: offset = target - p", offset=(-0.45, -0.1))
    return fig
