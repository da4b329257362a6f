"""The airborne terminal's moving base: attitude wander, vibration, and how the gimbal meets them.

On an aircraft the gimbal's base turns with the airframe: slow attitude wander (the autopilot
holding attitude in turbulence) and vibration (engines, propellers, airframe modes). Per axis the
base angle b(t) is a stationary Gaussian process with the one-sided power spectral density
(rad^2/Hz)

    S_b(f) = 8 s_w^2 tau / (1 + (2 pi f tau)^2)^2                    attitude wander (second-order
                                                                      Gauss-Markov, rms s_w)
           + s_v^2 / (f_2 - f_1)        on [f_1, f_2]        broadband vibration (rms s_v)
           + sum_l s_l^2 N(f; f_l, w_l)                      lines (rms s_l at f_l, width w_l)

(the wander is white noise through 1 / (1 + tau s)^2: a smooth attitude whose rate has the
finite rms s_w / tau, where a first-order process would have an unbounded rate). A platform
entry of the config's ``platforms`` section gives s_w, tau, s_v, [f_1, f_2] and the lines; the
config states the levels with their sources.

How the base enters the pointing. The gimbal's plant (:mod:`aptrack.loop`) is a motor whose
drive command u is a speed relative to its base, with T the mechanical time constant; for the
load's angle phi in inertial space and the relative (encoder) angle theta = phi - b,

    T phi'' + (phi' - b') = u        (the motor's back-EMF and viscous drag act on the relative
                                       rate: the base drags the load along)

``stabilisation`` says what the servo's loops close on:

- ``inertial`` (what stabilised airborne gimbals use): a rate gyro on the load and an attitude
  reference give the servo the line of sight's own angle and rate, so the PD loop acts on phi and
  the base enters only through the drag, an input disturbance b':
  phi_d = s P S b = s / (T s^2 + (1 + Kv) s + Kp) b, P = 1 / (s (T s + 1)) the plant and
  S = 1 / (1 + C P) the sensitivity function of the PD loop C = Kp + Kv s. Low frequencies are
  rejected by the loop (|phi_d / b| ~ w / Kp), high ones by the load's inertia (~ 1 / (w T)).
- ``feedforward``: ``inertial`` plus the base's rate, measured by the airframe's own rate sensor
  (first-order, ``base_rate_bandwidth_hz``), fed forward to cancel the drag:
  phi_d = s P S (1 - 1 / (1 + s / w_g)) b; what is left is the rate sensor's lag.
- ``encoder``: the lab turntable's servo unchanged, on the encoder's relative angle and rate; it
  holds the angle relative to the aircraft, and the tracker, fed the encoder's pointing plus the
  camera's offset, tracks the target in the aircraft's frame, truth - b. The load's inertia
  resists the base's acceleration, theta_d = -T s^2 P S b, so the line of sight moves by
  b + theta_d = ((1 + Kv) s + Kp) / (T s^2 + (1 + Kv) s + Kp) b: every base motion inside the
  servo's bandwidth reaches the line of sight, for the tracker to follow.

The disturbance paths use the servo's continuous design (Kp = T wn^2, Kv = 2 zeta wn T - 1, the
poles the digital loop places at exp(p Delta)); the servo is linear outside its limits, so the
disturbance's response is superposed on the commanded motion, frame by frame (in a frame where a
rate or acceleration limit binds, the limits see only the commanded part: they bind in the
acquisition slew, where the disturbance is small against the slew).

Synthesis: over the run's duration D = T_frames h the process is a sum of sinusoids at
f_m = m / D (m = 1 ... M, up to ``f_max``) with complex Gaussian amplitudes
C_m ~ sqrt(S_b(f_m) / D) (N + i N'), so that E[b^2] = sum_m S_b(f_m) / D; the response at the
frames t_k = k h is Re sum_m H(i 2 pi f_m) C_m exp(i 2 pi m k / T_frames), which folds the bins
m mod T_frames and is one inverse FFT (exact at the frames, aliasing included: a camera at 50 Hz
sees 60 Hz vibration at 10 Hz). The realisation is periodic over D and has no power below 1 / D.
The broadband part and each line are normalised on the grid, so their stated rms holds for any
D; the wander keeps the part of its power above 1 / D.

Random numbers: run i of ``runs`` draws its amplitudes from the i-th child of ``seed``
((axes, 2, M) normals), so a run's motion does not depend on the batch.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import gimbal
from .rng import Seed, run_seeds

if TYPE_CHECKING:
    import control

# python-control is imported where it is used: the config's validation reads this module's
# platforms, and every job would otherwise pay for scipy.signal and matplotlib at start-up.

#: The stabilisation modes (module docstring), the first the default.
STABILISATION = ("inertial", "feedforward", "encoder")
#: The airframe rate sensor's bandwidth for stabilisation="feedforward" (the loop's
#: ``base_rate_bandwidth_hz``), Hz: an inertial unit's rate output is filtered to tens of Hz.
BASE_RATE_BANDWIDTH_HZ = 50.0

#: Built-in platforms, the same as the config's ``platforms`` section (a test checks they
#: agree); the reasons for the levels are in config/config.yaml.
PLATFORMS: dict[str, dict[str, Any]] = {
    "aircraft": {
        "wander_mrad": 3.0,
        "wander_tau_s": 2.0,
        "vibration_urad": 30.0,
        "vibration_band_hz": [5.0, 200.0],
        "lines": [
            {"f_hz": 12.0, "urad": 40.0, "width_hz": 0.5},
            {"f_hz": 60.0, "urad": 20.0, "width_hz": 1.0},
        ],
    },
}
PLATFORM_KEYS = ("wander_mrad", "wander_tau_s", "vibration_urad", "vibration_band_hz", "lines")
LINE_KEYS = ("f_hz", "urad", "width_hz")


def spec(platform: str | Mapping[str, Any]) -> dict[str, Any]:
    """A platform's spectrum: a name of :data:`PLATFORMS` or a mapping with its keys, checked.

    Raises
    ------
    ValueError
        Naming the key, for an unknown name, a missing or extra key or a value out of range.
    """
    if isinstance(platform, str):
        if platform not in PLATFORMS:
            raise ValueError(
                f"platform: no platform named {platform!r}; known: {sorted(PLATFORMS)}"
            )
        platform = PLATFORMS[platform]
    out = dict(platform)
    extra = sorted(set(out) - set(PLATFORM_KEYS))
    missing = [k for k in PLATFORM_KEYS if k not in out]
    if extra or missing:
        raise ValueError(
            f"platform.{(extra or missing)[0]}: {'unknown' if extra else 'missing'} key"
        )
    for key in ("wander_mrad", "vibration_urad"):
        if not (np.isfinite(float(out[key])) and float(out[key]) >= 0):
            raise ValueError(f"platform.{key}: must be finite and >= 0, got {out[key]!r}")
    if not (np.isfinite(float(out["wander_tau_s"])) and float(out["wander_tau_s"]) > 0):
        raise ValueError(f"platform.wander_tau_s: must be positive, got {out['wander_tau_s']!r}")
    f1, f2 = (float(f) for f in out["vibration_band_hz"])
    if not (0 <= f1 < f2 < np.inf):
        raise ValueError(f"platform.vibration_band_hz: need 0 <= f1 < f2, got {[f1, f2]}")
    for i, line in enumerate(out["lines"]):
        if sorted(line) != sorted(LINE_KEYS):
            raise ValueError(f"platform.lines[{i}]: keys must be {list(LINE_KEYS)}")
        if not all(np.isfinite(float(line[k])) and float(line[k]) > 0 for k in LINE_KEYS):
            raise ValueError(f"platform.lines[{i}]: f_hz, urad and width_hz must be positive")
    return out


def _grid_weights(f: NDArray, lo: float, hi: float) -> NDArray:
    w = ((f >= lo) & (f <= hi)).astype(float)
    return w / w.sum() if w.sum() > 0 else w


def bin_variance(platform: str | Mapping[str, Any], f: NDArray, df: float) -> NDArray:
    """The variance S_b(f_m) df of the base angle in each bin of the grid ``f`` (Hz), rad^2.

    The broadband part and each line are normalised on the grid to their stated variance
    (a line narrower than the grid falls in its nearest bin).
    """
    p = spec(platform)
    s_w, tau = float(p["wander_mrad"]) * 1e-3, float(p["wander_tau_s"])
    var = 8 * s_w**2 * tau / (1 + (2 * np.pi * f * tau) ** 2) ** 2 * df
    f1, f2 = (float(x) for x in p["vibration_band_hz"])
    var = var + (float(p["vibration_urad"]) * 1e-6) ** 2 * _grid_weights(f, f1, f2)
    for line in p["lines"]:
        f0, w = float(line["f_hz"]), float(line["width_hz"])
        shape = np.exp(-0.5 * ((f - f0) / w) ** 2)
        if shape.sum() < 1e-12:  # narrower than the grid: the nearest bin
            shape = (np.abs(f - f0) == np.abs(f - f0).min()).astype(float)
        var = var + (float(line["urad"]) * 1e-6) ** 2 * shape / shape.sum()
    return var


def psd(platform: str | Mapping[str, Any], f: NDArray) -> NDArray:
    """The one-sided PSD S_b(f) of the base angle, rad^2/Hz (module docstring), unnormalised."""
    p = spec(platform)
    f = np.asarray(f, dtype=float)
    s_w, tau = float(p["wander_mrad"]) * 1e-3, float(p["wander_tau_s"])
    out = 8 * s_w**2 * tau / (1 + (2 * np.pi * f * tau) ** 2) ** 2
    f1, f2 = (float(x) for x in p["vibration_band_hz"])
    out = out + np.where(
        (f >= f1) & (f <= f2), (float(p["vibration_urad"]) * 1e-6) ** 2 / (f2 - f1), 0
    )
    for line in p["lines"]:
        f0, w = float(line["f_hz"]), float(line["width_hz"])
        dens = np.exp(-0.5 * ((f - f0) / w) ** 2) / (w * np.sqrt(2 * np.pi))
        out = out + (float(line["urad"]) * 1e-6) ** 2 * dens
    return out


def f_max(platform: str | Mapping[str, Any], h: float, servo_rate_hz: float) -> float:
    """Highest frequency synthesised, Hz.

    The spectrum's top (band edge, lines + 5 widths), at most half the servo's rate (the digital
    servo sees nothing above its Nyquist frequency).
    """
    p = spec(platform)
    top = max(
        [float(p["vibration_band_hz"][1])]
        + [float(x["f_hz"]) + 5 * float(x["width_hz"]) for x in p["lines"]]
    )
    return float(min(top, 0.5 * max(servo_rate_hz, 1.0 / h)))


def paths(
    h: float, stabilisation: str = "inertial", **params: Any
) -> dict[str, control.TransferFunction]:
    """The servo's continuous transfer functions on a moving base (module docstring).

    Returns
    -------
    dict
        ``sensitivity``: S = 1 / (1 + C P); ``los``: base angle to the line of sight's
        disturbance (what the pointing error gets from b); ``frame``: 1 in ``encoder`` mode (the
        servo works in the aircraft's frame, the target moves by -b in it), else 0;
        ``jitter``: base angle to the servo's own pointing in the frame it works in
        (``los`` - ``frame``).
    """
    import control

    if stabilisation not in STABILISATION:
        raise ValueError(
            f"stabilisation must be one of {list(STABILISATION)}, got {stabilisation!r}"
        )
    d = gimbal.design(h, **{k: v for k, v in params.items() if k in gimbal.SERVO_KEYS})
    T, wn, zeta = d.time_constant_s, d.wn, d.damping
    kp, kv = T * wn**2, 2 * zeta * wn * T - 1
    s = control.tf("s")
    plant = 1 / (s * (T * s + 1))
    sens = control.minreal(1 / (1 + (kp + kv * s) * plant), verbose=False)
    drag = control.minreal(s * plant * sens, verbose=False)  # s / (T s^2 + (1 + Kv) s + Kp)
    if stabilisation == "encoder":
        jitter = control.minreal(-T * s**2 * plant * sens, verbose=False)
        frame = control.tf([1.0], [1.0])
    else:
        jitter = drag
        if stabilisation == "feedforward":
            bw = params.get("base_rate_bandwidth_hz", BASE_RATE_BANDWIDTH_HZ)
            wg = 2 * np.pi * float(bw)
            jitter = control.minreal(drag * (s / wg) / (1 + s / wg), verbose=False)
        frame = control.tf([0.0], [1.0])
    return {"sensitivity": sens, "los": jitter + frame, "frame": frame, "jitter": jitter}


def _response(tf: control.TransferFunction, f: NDArray) -> NDArray:
    num, den = (np.asarray(c, dtype=float).ravel() for c in (tf.num[0][0], tf.den[0][0]))
    s = 2j * np.pi * f
    return np.polyval(num, s) / np.polyval(den, s)


@dataclass(frozen=True)
class BaseMotion:
    """A moving base's effect on the loop, time-major (T, N) rows as :func:`aptrack.loop.simulate`.

    Attributes
    ----------
    base : the base angle b at the frames, rad.
    frame : what the servo's frame adds to the line of sight (b in ``encoder`` mode, else 0): the
        loop runs on truth - frame and reports pointing + frame.
    jitter : the servo's pointing response to the base, added to the servo's angle at each frame.
    """

    base: NDArray[np.float64]
    frame: NDArray[np.float64]
    jitter: NDArray[np.float64]


def base_motion(
    platform: str | Mapping[str, Any],
    h: float,
    n_frames: int,
    runs: int,
    axes: int,
    *,
    seed: Seed,
    stabilisation: str = "inertial",
    **params: Any,
) -> BaseMotion:
    """The base's motion and the servo's response at the frames, for ``runs`` x ``axes`` rows.

    Parameters
    ----------
    platform
        A name of :data:`PLATFORMS` or a spectrum mapping (:func:`spec`).
    h, n_frames
        Frame period (s) and count.
    runs, axes
        Rows are run i's axis a at i * axes + a, as in the loop.
    seed
        Run i draws from the i-th child (module docstring).
    stabilisation
        ``inertial``, ``feedforward`` or ``encoder`` (module docstring).
    **params
        The loop's servo keywords and ``base_rate_bandwidth_hz``; others are ignored.
    """
    p = spec(platform)
    tfs = paths(h, stabilisation, **params)
    duration = n_frames * h
    rate = float(params.get("servo_rate_hz", gimbal.DEFAULTS["servo_rate_hz"]))
    M = max(1, int(np.floor(f_max(p, h, rate) * duration)))
    f = np.arange(1, M + 1) / duration
    amp = np.sqrt(bin_variance(p, f, 1.0 / duration))
    h_jit = _response(tfs["jitter"], f)
    encoder = stabilisation == "encoder"
    n_pad = -(-(M + 1) // n_frames) * n_frames

    def fold(c: NDArray) -> NDArray:
        """(..., M) bin amplitudes to the real series at the frames, (..., n_frames)."""
        g = np.zeros((*c.shape[:-1], n_pad), dtype=complex)
        g[..., 1 : M + 1] = c
        g = g.reshape(*c.shape[:-1], -1, n_frames).sum(axis=-2)
        return np.real(np.fft.ifft(g, axis=-1)) * n_frames

    base = np.empty((runs, axes, n_frames))
    jitter = np.empty((runs, axes, n_frames))
    for i, s in enumerate(run_seeds(seed, runs)):
        z = np.random.default_rng(s).standard_normal((axes, 2, M))
        c = amp * (z[:, 0] + 1j * z[:, 1])
        base[i] = fold(c)
        jitter[i] = fold(h_jit * c)
    rows = runs * axes

    def tm(a: NDArray) -> NDArray:
        return np.ascontiguousarray(a.reshape(rows, n_frames).T)

    frame = tm(base) if encoder else np.zeros((n_frames, rows))
    return BaseMotion(base=tm(base), frame=frame, jitter=tm(jitter))


def los_rms(
    platform: str | Mapping[str, Any],
    h: float,
    n_frames: int,
    stabilisation: str = "inertial",
    f_min: float = 0.0,
    **params: Any,
) -> float:
    """The expected rms of the line of sight's disturbance per axis, rad.

    sqrt(sum |H|^2 S_b df) on the synthesis grid: what :func:`base_motion`'s ``jitter + frame``
    has on average; with ``f_min`` (Hz), the part of it at f > f_min only.
    """
    duration = n_frames * h
    rate = float(params.get("servo_rate_hz", gimbal.DEFAULTS["servo_rate_hz"]))
    M = max(1, int(np.floor(f_max(platform, h, rate) * duration)))
    f = np.arange(1, M + 1) / duration
    var = bin_variance(platform, f, 1.0 / duration)
    los = _response(paths(h, stabilisation, **params)["los"], f)
    return float(np.sqrt(np.sum(np.where(f > f_min, np.abs(los) ** 2 * var, 0.0))))


def rejection_rows(
    platform: str | Mapping[str, Any], h: float, **params: Any
) -> list[dict[str, float]]:
    """The servo's disturbance rejection at the platform's frequencies, in dB, per mode.

    One row per frequency: the wander's corner 1 / (2 pi tau), the vibration band's edges and
    each line; columns ``f_hz``, ``sensitivity_db`` (|S|) and ``los_<mode>_db`` (|base to line of
    sight| for each stabilisation mode).
    """
    p = spec(platform)
    freqs = [("wander corner", 1 / (2 * np.pi * float(p["wander_tau_s"])))]
    freqs += [
        ("vibration band low", float(p["vibration_band_hz"][0])),
        ("vibration band high", float(p["vibration_band_hz"][1])),
    ]
    freqs += [(f"line {float(x['f_hz']):g} Hz", float(x["f_hz"])) for x in p["lines"]]
    tfs = {m: paths(h, m, **params) for m in STABILISATION}
    rows = []
    for what, f in sorted(freqs, key=lambda x: x[1]):
        row = {
            "where": what,
            "f_hz": f,
            "sensitivity_db": 20
            * np.log10(abs(_response(tfs["inertial"]["sensitivity"], np.array([f]))[0])),
        }
        for m in STABILISATION:
            row[f"los_{m}_db"] = 20 * np.log10(abs(_response(tfs[m]["los"], np.array([f]))[0]))
        rows.append(row)
    return rows
