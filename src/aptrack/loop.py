"""The closed pointing loop of Sec. 3's test bed: camera, tracker and gimbal servo, frame by frame.

The paper's tracking system follows a laser spot with a camera of "3 mrad field of view in fine
tracking"; nothing in the text says what sits between the estimate and the beam. This module
supplies the loop, per axis, so that the tracker's error becomes a pointing error with a servo's
lag, a camera's latency and field of view, and an acquisition at the start.

Gimbal (per axis): motor and load, with the drive's command u scaled as the no-load speed it gives
(rad/s) and T the mechanical time constant,

    T theta'' + theta' = u,        G(s) = theta(s) / u(s) = 1 / (s (T s + 1)).

Controller: a two-degree-of-freedom PD run digitally at the servo rate (period Delta = h / n, n
updates per camera frame h), on the encoder angle theta and the gyro rate omega = theta':

    u_j = Kp (r - theta_j) + Kv (r' - omega_j) + r'            (feed-forward on)
    u_j = Kp (r - theta_j) - Kv omega_j                        (position only: r' = 0)

r and r' are the position and rate set-points from the tracker, held over each frame. The rate
set-point enters twice: into the rate loop (Kv (r' - omega)) and through the plant's inverse at
constant speed (+r', the u that holds theta' = r' in the steady state), so that a constant-rate
target is followed with no steady error (the position-only loop lags it by r' (1 + Kv) / Kp).
The closed loop from r is the second-order system

    theta / r = Kp / (T s^2 + (1 + Kv) s + Kp) = wn^2 / (s^2 + 2 zeta wn s + wn^2),
    Kp = T wn^2,  Kv = 2 zeta wn T - 1,

whose -3 dB bandwidth is wb = wn sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2 + 2)); wn follows
from the stated ``bandwidth_hz`` and ``damping``. The digital gains K = (Kp, Kv) are placed by
Ackermann's formula (as ``control.acker``) on the plant discretised over Delta with the drive's
command held (zoh, as ``control.c2d``), so that the digital loop's poles are exactly exp(p Delta)
for the continuous design's poles p. One frame of the loop is n sub-steps,

    x_(j+1) = (Phi - Gamma K) x_j + Gamma K_c c,   x = (theta, omega),  c = (r, r'),

K_c = (Kp, 1 + Kv) (feed-forward) or (Kp) (position only), and the frame-rate system
(:func:`servo`, dt = h, the command c held over each frame) is its n-fold product,
A = (Phi - Gamma K)^n, B = sum_(i<n) (Phi - Gamma K)^i Gamma K_c, y = theta. Margins are those of
the loop broken at the drive's command, L(z) = K (zI - Phi)^-1 Gamma.

Limits: the drive's command is clipped to [omega_j - T a_max, omega_j + T a_max] (the
acceleration theta'' = (u - omega) / T, a current limit) and to [-omega_max, omega_max] (the
speed u tends to, a voltage limit). With u held over a sub-step theta'' decays and theta' moves
monotonically from omega_j toward u, so |theta''| <= a_max and |theta'| <= omega_max hold at every
instant, not only at the samples.

Camera (fixed to the gimbal): at frame k it sees the spot's offset from the boresight,
o_k = truth_k - p_k (p the pointing), while |o_k| <= ``fov_camera`` (two axes: the radial offset
sqrt((dA cos E_p)^2 + dE^2), E_p the boresight's elevation), and measures it with white noise
v_k ~ N(0, meas_std^2) per axis (on the angles, as the open loop's sensor). The measurement reaches
the tracker ``latency_frames`` = L frames later. The tracker tracks the *target* angle, so it is
fed the encoder's pointing at the exposure plus the measured offset, y_k = p_k + o_k + v_k (the
encoder taken as exact against the camera); outside the field of view it is fed NaN and coasts,
and it re-acquires when the spot comes back.

Command: at frame k the tracker has just been given y_(k-L); the set-point is its state carried by
its own model to the time the command acts, c_k = extrapolate((L + 1/2) h)[angle, rate]: the
centre of the frame over which c_k is held (a held set-point equal to the target at mid-frame
leaves no sampled lag on a ramp; one at the frame's start lags it by h / 2). With
``latency_compensation`` off the set-point is the tracker's stale one-step prediction (the angle
``predict()`` returns, with the predicted rate). Before the tracker's hand-over (its first
measurement) and before ``startup_s`` the gimbal holds its initial pointing, truth_0 +
``initial_offset``. ``method="oracle"`` commands the true angle and rate at mid-frame (from the
truth's samples: (truth_k + truth_(k+1)) / 2 and (truth_(k+1) - truth_k) / h, exact to O(h^2)),
with no latency but the same start-up hold and servo: the floor the servo's own lag sets.

Random numbers: ``np.random.SeedSequence(seed)`` spawns (camera, tracker); run i (leading axes of
``truth`` flattened in C order; a (T,) truth is run 0) draws its camera noise from the i-th child
of the camera stream ((axes, T) normals, azimuth first), and the tracker is made with the tracker
stream for all rows (run i's axis a is row i * axes + a). So a run's numbers do not depend on how
many runs are batched with it, and a single run is run 0 of a batch. With a moving base
(``platform``, :mod:`aptrack.airborne`) a third child draws the base's motion, run by run.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from . import airborne, gimbal, twostage
from .gimbal import Plant, ServoDesign, design, natural_frequency  # noqa: F401 (loop's API)

if TYPE_CHECKING:
    import control

Seed = int | np.random.SeedSequence | np.random.Generator

#: The loop's defaults (the config's ``loop`` section), SI units, each with its reason.
DEFAULTS: dict[str, Any] = {
    **gimbal.DEFAULTS,  # the servo's five keys, each with its reason there
    "latency_frames": 1,  # the camera reads out and centroids a frame during the next
    "latency_compensation": True,  # command = the tracker's state at the time it acts
    "fov_camera": 5.0e-3,  # half-angle: wider than the 3 mrad lock zone (Tab. 1's FOV)
    "startup_s": 0.2,  # ten frames of software start-up before the first command
    "initial_offset": 1.0e-3,  # coarse-to-fine hand-over error, a third of the 3 mrad FOV
    "rate_limit": 1.0,  # 57 deg/s, ten times the path's fastest angular rate
    "accel_limit": 5.0,  # 290 deg/s^2: binds only in an acquisition slew
    "meas_std": 2.0e-4,  # the camera's noise: the open loop's sensor (0.2 mrad)
    "platform": None,  # the lab's still base; a name or spectrum of aptrack.airborne on an aircraft
    "stabilisation": "inertial",  # on a moving base: a gyro on the load, as stabilised gimbals
    "base_rate_bandwidth_hz": airborne.BASE_RATE_BANDWIDTH_HZ,  # its reason: aptrack.airborne
}
#: The keywords that shape the servo (the rest of :data:`DEFAULTS` act in :func:`simulate`).
SERVO_KEYS = gimbal.SERVO_KEYS
#: Keywords of :func:`simulate` that are not passed to the tracker.
LOOP_KEYS = (*DEFAULTS, *twostage.DEFAULTS, "tracker_meas_std", "camera_noise")
ORACLE = "oracle"


def servo(h: float, **params: Any) -> control.StateSpace:
    """The gimbal servo of one axis as a discrete system at the frame rate (dt = h).

    Parameters
    ----------
    h
        Frame period, s. The command is held over each frame (the servo integrates at
        ``servo_rate_hz`` inside it).
    **params
        The loop's keywords (:data:`DEFAULTS`); those that do not shape the servo are ignored:
        ``bandwidth_hz`` (closed-loop -3 dB bandwidth of the position channel, Hz), ``damping``,
        ``time_constant_s`` (the plant's mechanical time constant T, s), ``servo_rate_hz``,
        ``feedforward``.

    Returns
    -------
    control.StateSpace
        Inputs: the position set-point r (rad) and, with ``feedforward``, the rate set-point r'
        (rad/s); output: the pointing angle (rad); state (angle, rate), from rest at 0. The
        rate set-point enters the rate loop and the plant's inverse (module docstring).
    """
    import control

    d = design(h, **params)
    inputs = ["position", "rate"] if d.feedforward else ["position"]
    return control.ss(
        d.A,
        d.B,
        [[1.0, 0.0]],
        np.zeros((1, d.B.shape[1])),
        d.h,
        inputs=inputs,
        outputs=["pointing"],
        states=["angle", "rate"],
        name="servo",
    )


def discrete_bandwidth(sys: control.StateSpace, dbdrop: float = -3.0) -> float:
    """First frequency (rad/s) where a discrete SISO system's gain is ``dbdrop`` below its DC gain.

    ``control.bandwidth`` (0.10.2) evaluates a discrete system at z = j w instead of
    z = exp(j w dt), so it is wrong (or fails) for discrete systems; this bisects |H(exp(j w dt))|.
    Returns inf if the gain never drops that far below the Nyquist frequency.
    """
    from scipy import optimize  # the analysis only: the loop's jobs need not import it

    dt = float(sys.dt)
    level = abs(float(np.real(sys.dcgain()))) * 10.0 ** (dbdrop / 20.0)

    def excess(w: float) -> float:
        return float(abs(complex(sys(np.exp(1j * w * dt))))) - level

    w = np.geomspace(1e-4, 1.0, 400) * np.pi / dt
    gain = np.array([excess(x) for x in w])
    below = np.flatnonzero(gain < 0)
    if below.size == 0:
        return float("inf")
    i = below[0]
    return float(optimize.brentq(excess, w[i - 1], w[i], xtol=1e-12))


def loop_margins(loop_gain: control.StateSpace) -> tuple[float, float, float, float]:
    """Gain margin (ratio), phase margin (deg) and their crossovers (rad/s) of a discrete loop.

    ``control.margin``'s default ("poly") method misses, or invents, crossings of a sampled loop
    near the Nyquist frequency, so the margins are found on its frequency response up to Nyquist
    (``control.stability_margins`` of an FRD), with the Nyquist point itself added: L(-1) is real,
    and where it is negative the loop's gain can rise by 1 / |L(-1)| before a closed-loop pole
    reaches z = -1.
    """
    import control

    dt = float(loop_gain.dt)
    nyquist = np.pi / dt
    w = np.geomspace(1e-4 * nyquist, 0.9999 * nyquist, 4000)
    gm, pm, _, wcg, wcp, _ = control.stability_margins(control.frd(loop_gain, w))
    at_nyquist = complex(loop_gain(-1.0))
    if at_nyquist.real < 0 and 1.0 / abs(at_nyquist) < gm:
        gm, wcg = 1.0 / abs(at_nyquist), nyquist
    return float(gm), float(pm), float(wcg), float(wcp)


def _damping_from_overshoot(overshoot_pct: float) -> float:
    """Damping of the second-order step with that overshoot: -ln(OS) / sqrt(pi^2 + ln(OS)^2)."""
    if overshoot_pct <= 0:
        return float("nan")
    log_os = np.log(overshoot_pct / 100.0)
    return float(-log_os / np.hypot(np.pi, log_os))


def servo_summary(h: float, **params: Any) -> dict[str, float]:
    """The servo's design and its measured bandwidth, margins and step response (position channel).

    Parameters
    ----------
    h
        Frame period, s.
    **params
        As :func:`servo`.

    Returns
    -------
    dict
        ``design_bandwidth_hz``, ``design_damping``, ``natural_frequency_hz``, ``time_constant_s``,
        ``servo_rate_hz`` (actual: n / h), ``kp`` (1/s), ``kv``; measured on the frame-rate
        system from the position set-point: ``bandwidth_hz`` (-3 dB), ``damping`` (of the
        frame-rate poles, log(z) / h), ``damping_from_overshoot`` (the second-order zeta with
        that step overshoot), ``overshoot_pct``, ``rise_time_s`` (10-90 %),
        ``settling_time_s`` (2 %), ``peak_time_s``; of the loop broken at the drive's command:
        ``gain_margin_db``, ``phase_margin_deg``, ``phase_crossover_hz``, ``gain_crossover_hz``,
        ``delay_margin_s`` (the pure delay that would use up the phase margin, PM / w_c;
        :func:`loop_margins`);
        ``ramp_lag_s``: the steady error on a constant-rate target per unit rate, commanded
        at mid-frame as :func:`simulate` does (with feed-forward, the rate set-point too).
    """
    import control

    d = design(h, **params)
    sys = servo(h, **params)
    pos = sys[0, 0]
    loop_gain = control.ss(d.plant.A, d.plant.B, d.gains.reshape(1, 2), [[0.0]], d.plant.dt)
    gm, pm, wcg, wcp = loop_margins(loop_gain)
    poles = np.log(control.poles(sys).astype(complex)) / h
    dominant = poles[np.argmax(poles.real)]
    t_end = max(10.0 / (d.damping * d.wn), 40 * h)
    steps = int(np.ceil(t_end / h))
    t = np.arange(steps) * h
    info = control.step_info(pos, T=t)
    # Ramp of unit rate commanded at mid-frame; steady error at the samples per unit rate.
    c = np.vstack([t + h / 2, np.ones_like(t)]) if d.feedforward else (t + h / 2)[None]
    ramp = np.ravel(control.forced_response(sys, t, c).outputs)
    return {
        "design_bandwidth_hz": float(params.get("bandwidth_hz", DEFAULTS["bandwidth_hz"])),
        "design_damping": d.damping,
        "natural_frequency_hz": d.wn / (2 * np.pi),
        "time_constant_s": d.time_constant_s,
        "servo_rate_hz": d.substeps / h,
        "kp": float(d.gains[0]),
        "kv": float(d.gains[1]),
        "bandwidth_hz": discrete_bandwidth(pos) / (2 * np.pi),
        "damping": float(-dominant.real / abs(dominant)),
        "damping_from_overshoot": _damping_from_overshoot(float(info["Overshoot"])),
        "overshoot_pct": float(info["Overshoot"]),
        "rise_time_s": float(info["RiseTime"]),
        "settling_time_s": float(info["SettlingTime"]),
        "peak_time_s": float(info["PeakTime"]),
        "gain_margin_db": float(20 * np.log10(gm)) if np.isfinite(gm) else float("inf"),
        "phase_margin_deg": float(pm),
        "phase_crossover_hz": float(wcg / (2 * np.pi)),
        "gain_crossover_hz": float(wcp / (2 * np.pi)),
        "delay_margin_s": float(np.deg2rad(pm) / wcp),
        "ramp_lag_s": float(t[-1] - ramp[-1]),
    }


@dataclass
class LoopResult:
    """One closed-loop simulation.

    Attributes
    ----------
    truth : the true angles, shaped as ``pointing``, rad.
    pointing : (..., T) or, with two axes, (..., 2, T): the gimbal's angle at each frame, rad.
    error : truth - pointing, same shape, rad.
    visible : (..., T) bool: frames at which the spot was inside the camera's field of view.
    command : (..., inputs, T) or (..., 2, inputs, T): the servo's input (position set-point,
        rad, and with feed-forward the rate set-point, rad/s), held over each frame.
    seconds : wall-clock time spent in the tracker's calls (``tracker``) and in the rest of the
        loop (``loop``: camera, command, servo), for the cost per frame; not data.
    coarse : (..., T) bool, with ``sensor="two_stage"``: the frames the coarse camera's loop
        drove the gimbal (False: the tracker did); None with the single camera.
    """

    truth: NDArray[np.float64]
    pointing: NDArray[np.float64]
    error: NDArray[np.float64]
    visible: NDArray[np.bool_]
    command: NDArray[np.float64]
    seconds: dict[str, float] = field(default_factory=dict)
    coarse: NDArray[np.bool_] | None = None

    @property
    def radial(self) -> NDArray[np.float64]:
        """(..., T) radial error sqrt((dA cos E)^2 + dE^2), E the true elevation (two axes only)."""
        if self.truth.ndim < 2 or self.truth.shape[-2] != 2 or self.visible.ndim == self.truth.ndim:
            raise ValueError("the radial error needs a two-axis simulation")
        cos_e = np.cos(self.truth[..., 1, :])
        return np.hypot(self.error[..., 0, :] * cos_e, self.error[..., 1, :])


def _root_seed(seed: Seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.Generator):
        seed = seed.bit_generator.seed_seq
    if isinstance(seed, np.random.SeedSequence):
        # A copy, so that spawning does not change the caller's sequence (spawn is stateful).
        return np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key)
    return np.random.SeedSequence(seed)


def _takes_meas_std(method: str, make: Callable[..., Any] | None) -> bool:
    if make is not None:
        return True  # a stand-in factory (the tests') takes it
    from . import trackers

    return "meas_std" in trackers.entry(method).all_options()


def _default_make(method: str, h: float, **kwargs: Any):
    from . import trackers

    return trackers.make(method, h, **kwargs)


def _rows(M: NDArray, x: NDArray) -> NDArray:
    """Rows x (N, m) times a small M (p, m) transposed, x @ M.T, summed in a fixed order.

    Written out column by column (elementwise numpy, no BLAS), so that a row's result does not
    depend on how many rows are computed with it: a batched run equals the same run alone.
    """
    out = x[:, :1] * M[:, 0]
    for j in range(1, M.shape[1]):
        out = out + x[:, j : j + 1] * M[:, j]
    return out


@njit(cache=True, error_model="numpy")
def _camera_one_axis(p, truth_k, noise_k, fov, visible_k, measured_k) -> None:
    """One axis's frame of the camera, numpy's operations compiled (as :func:`_affine_rows`).

    Visible where |truth - p| <= fov; measured there p + offset + noise, elsewhere NaN.
    """
    for i in range(p.shape[0]):
        off = truth_k[i] - p[i]
        seen = abs(off) <= fov
        visible_k[i] = seen
        measured_k[i] = (p[i] + off) + noise_k[i] if seen else np.nan


@njit(cache=True, error_model="numpy")
def _camera_two_axes(p, truth_k, noise_k, fov, visible_k, measured_k) -> None:
    """Both axes' frame of the camera (rows azimuth, elevation per run), compiled.

    numpy's operations per element: visible where hypot(dA cos E_p, dE) <= fov (E_p the
    boresight's elevation), measured there p + offset + noise on both axes, elsewhere NaN.
    """
    for i in range(visible_k.shape[0]):
        ra, re = 2 * i, 2 * i + 1
        off_a = truth_k[ra] - p[ra]
        off_e = truth_k[re] - p[re]
        seen = math.hypot(off_a * math.cos(p[re]), off_e) <= fov
        visible_k[i] = seen
        measured_k[ra] = (p[ra] + off_a) + noise_k[ra] if seen else np.nan
        measured_k[re] = (p[re] + off_e) + noise_k[re] if seen else np.nan


@njit(cache=True, error_model="numpy")
def _held_command(angle, rate, hold, started, c) -> None:
    """The frame's command c: (angle, rate) where known and ``started``, else (hold, 0)."""
    for i in range(c.shape[0]):
        act = np.isfinite(angle[i]) and started
        c[i, 0] = angle[i] if act else hold[i]
        if c.shape[1] == 2:
            c[i, 1] = rate[i] if act else 0.0


@njit(cache=True, error_model="numpy")
def _over_limit(x: NDArray, c: NDArray, M: NDArray, bound: NDArray) -> NDArray:
    """The rows i with some |M [x_i, c_i]| > bound: the frames that need clipping, compiled.

    Its sums are not BLAS's, so a row within rounding of a limit may take the other path;
    both paths agree to rounding there (:func:`_command_frame`). The inner loop runs over the
    rows, so that it vectorises.
    """
    n = x.shape[0]
    over = np.zeros(n, dtype=np.bool_)
    two = c.shape[1] == 2
    for r in range(M.shape[0]):
        m0, m1, m2 = M[r, 0], M[r, 1], M[r, 2]
        m3 = M[r, 3] if two else 0.0
        lim = bound[r]
        for i in range(n):
            v = x[i, 0] * m0 + x[i, 1] * m1 + c[i, 0] * m2
            if two:
                v += c[i, 1] * m3
            over[i] |= abs(v) > lim
    return over


@njit(cache=True, error_model="numpy")
def _affine_rows(A: NDArray, x: NDArray, B: NDArray, c: NDArray, out: NDArray) -> None:
    """Into out: _rows(A, x) + _rows(B, c), the same operations per element, compiled.

    Why: the servo runs it every frame, and as numpy it is a dozen small calls, each several us
    in the closed loop, where the particle filter has just evicted numpy's working set.
    """
    for i in range(x.shape[0]):
        for r in range(A.shape[0]):
            p = x[i, 0] * A[r, 0]
            for j in range(1, A.shape[1]):
                p = p + x[i, j] * A[r, j]
            q = c[i, 0] * B[r, 0]
            for j in range(1, B.shape[1]):
                q = q + c[i, j] * B[r, j]
            out[i, r] = p + q


@njit(cache=True, error_model="numpy")
def _command_frame(angle, rate, hold, started, c, A, x, B, x_next, M, bound, over) -> bool:
    """:func:`_held_command`, :func:`_affine_rows` and :func:`_over_limit` in one call.

    One frame of the servo for rows x (N, 2) under the held commands c (N, inputs), unclipped:
    x_next = x A^T + c B^T. With limits, the rows whose drive command would leave a limit at
    some sub-step (:func:`_limit_check`) go to ``over`` (an empty ``M``: no limit), for the
    caller to re-run sub-step by sub-step with clipping; returns whether any does. Why one
    call: after the tracker's sweep each call into compiled code costs several us of cold
    dispatch, and the frame needs all three.
    """
    _held_command(angle, rate, hold, started, c)
    _affine_rows(A, x, B, c, x_next)
    if M.shape[0] == 0:
        return False
    over[:] = _over_limit(x, c, M, bound)
    return over.any()


def _clipped_substeps(
    d: ServoDesign, x: NDArray, c: NDArray, rate_limit: float, accel_limit: float
) -> NDArray:
    """One frame of n servo sub-steps with the drive's command clipped (rows of x: (theta, omega)).

    u_j = K_c c - K x_j, clipped to [omega_j - T a_max, omega_j + T a_max], then to
    [-omega_max, omega_max]; x_(j+1) = Phi x_j + Gamma u_j.
    """
    phi = np.asarray(d.plant.A)
    gamma = np.asarray(d.plant.B)[:, 0]
    K = np.array([d.gains[0], d.gains[1]])
    u_set = _rows(d.k_command, c)[:, 0]
    T = d.time_constant_s
    for _ in range(d.substeps):
        omega = x[:, 1]
        u = u_set - (x[:, 0] * K[0] + x[:, 1] * K[1])
        u = np.clip(u, omega - T * accel_limit, omega + T * accel_limit)
        u = np.clip(u, -rate_limit, rate_limit)
        x = _rows(phi, x) + u[:, None] * gamma
    return x


def _limit_check(
    d: ServoDesign, rate_limit: float, accel_limit: float
) -> tuple[NDArray, NDArray] | None:
    """The drive's commands of a frame's unclipped sub-steps as a linear map of (x, c), and bounds.

    Unclipped, x_j = Phi_cl^j x + sum_(i<j) Phi_cl^i Gamma_cl c, so u_j = K_c c - K x_j and
    u_j - omega_j are rows M of [x, c]; a frame needs clipping iff some |M [x, c]| exceeds its
    bound (omega_max for u_j, T a_max for u_j - omega_j). None when there is no limit.
    """
    rows, bounds = [], []
    K = d.gains
    e2 = np.array([0.0, 1.0])
    P, G = np.eye(2), np.zeros_like(d.gamma_cl)
    for _ in range(d.substeps):
        if np.isfinite(rate_limit):
            rows.append(np.concatenate([-K @ P, d.k_command[0] - K @ G]))
            bounds.append(rate_limit)
        if np.isfinite(accel_limit):
            rows.append(np.concatenate([-(K + e2) @ P, d.k_command[0] - (K + e2) @ G]))
            bounds.append(d.time_constant_s * accel_limit)
        P, G = d.phi_cl @ P, d.phi_cl @ G + d.gamma_cl
    if not rows:
        return None
    return np.array(rows), np.array(bounds)


def _oracle_commands(truth: NDArray, h: float) -> tuple[NDArray, NDArray]:
    """The true angle and rate at mid-frame, t_k + h/2, from the truth's samples (..., T)."""
    if truth.shape[-1] < 2:
        return truth.copy(), np.zeros_like(truth)
    rate = np.diff(truth, axis=-1) / h
    rate = np.concatenate([rate, rate[..., -1:]], axis=-1)
    angle = truth + rate * (h / 2)
    return angle, rate


def simulate(
    truth: ArrayLike,
    h: float,
    method: str,
    *,
    seed: Seed,
    elevation: ArrayLike | None = None,
    _make: Callable[..., Any] | None = None,
    **params: Any,
) -> LoopResult:
    """Run the closed pointing loop: camera, tracker and servo stepped together, frame by frame.

    Parameters
    ----------
    truth
        (T,) or (runs, T): the true angle of one axis (azimuth), rad, at frames t_k = k h.
    h
        Frame period, s.
    method
        A tracker of :func:`aptrack.trackers.make`, or ``"oracle"`` (the true angle and rate at
        the time the command acts, no latency).
    seed
        int, SeedSequence or Generator: the camera's noise and the tracker's draws (module
        docstring).
    elevation
        Same shape as ``truth``: the second axis (elevation), rad. Both axes are run and the
        camera's gate is the radial offset.
    _make
        Internal: the tracker factory, ``_make(method, h, runs=, seed=, **tracker options)``;
        None = :func:`aptrack.trackers.make` (tests inject a stand-in).
    **params
        The loop's keywords (:data:`DEFAULTS`; ``inf`` = no gate or limit):
        ``bandwidth_hz``, ``damping``, ``time_constant_s``, ``servo_rate_hz``, ``feedforward``
        (servo, :func:`servo`); ``latency_frames`` (int >= 0), ``latency_compensation`` (bool),
        ``fov_camera`` (half-angle, rad), ``startup_s`` (s), ``initial_offset`` (rad: pointing at
        t = 0 minus truth; a scalar for every axis or one value per axis), ``rate_limit``
        (rad/s), ``accel_limit`` (rad/s^2), ``meas_std`` (the camera's noise, rad; the tracker
        is told the same unless ``tracker_meas_std`` is given), ``camera_noise`` (the noise
        itself, rad, instead of drawing it: the shape of ``truth``, or with ``elevation`` that
        shape with an axis of 2 (azimuth, elevation) before time; e.g. the open loop's
        measurements minus the truth, to pair the two loops); ``platform`` (None = the lab's
        still base, or a name or spectrum of :mod:`aptrack.airborne`), ``stabilisation``
        (``inertial``, ``feedforward``, ``encoder``: what the servo closes on, on a moving
        base) and ``base_rate_bandwidth_hz`` (the airframe rate sensor of ``feedforward``);
        ``sensor`` (``single`` = the fine camera alone, ``two_stage`` = with a coarse camera
        and the hand-over between them) and its keywords (:data:`aptrack.twostage.DEFAULTS`).
        Every other keyword (and
        ``engine``) is passed to the tracker.

    Returns
    -------
    LoopResult
    """
    opts = {k: params.pop(k, v) for k, v in DEFAULTS.items()}
    tracker_meas_std = params.pop("tracker_meas_std", None)
    camera_noise = params.pop("camera_noise", None)
    sensor_opts = {k: params.pop(k) for k in twostage.DEFAULTS if k in params}
    tracker_opts = params
    if method == ORACLE or _takes_meas_std(method, _make):
        # The tracker assumes the camera's noise unless told otherwise (a fixed-gain tracker,
        # ghk, assumes none).
        tracker_opts["meas_std"] = float(
            opts["meas_std"] if tracker_meas_std is None else tracker_meas_std
        )
    h = float(h)
    L = int(opts["latency_frames"])
    if L < 0 or opts["latency_frames"] != L:
        raise ValueError(
            f"latency_frames must be a whole number >= 0, got {opts['latency_frames']!r}"
        )
    fov = float(opts["fov_camera"])
    rate_limit, accel_limit = float(opts["rate_limit"]), float(opts["accel_limit"])
    for key, value in (
        ("fov_camera", fov),
        ("rate_limit", rate_limit),
        ("accel_limit", accel_limit),
    ):
        if not value > 0:
            raise ValueError(f"{key} must be positive (inf = none), got {value!r}")
    for key in ("startup_s", "meas_std"):
        if not (np.isfinite(float(opts[key])) and float(opts[key]) >= 0):
            raise ValueError(f"{key} must be finite and >= 0, got {opts[key]!r}")
    if not np.all(np.isfinite(np.asarray(opts["initial_offset"], dtype=float))):
        raise ValueError(f"initial_offset must be finite, got {opts['initial_offset']!r}")

    # Shapes: Y (R, A, T) with R runs, A axes.
    truth = np.asarray(truth, dtype=float)
    two_axes = elevation is not None
    axes = [truth] + ([np.asarray(elevation, dtype=float)] if two_axes else [])
    if two_axes and axes[1].shape != truth.shape:
        raise ValueError(f"elevation {axes[1].shape} must have truth's shape {truth.shape}")
    lead = truth.shape[:-1]
    n_frames = truth.shape[-1]
    R = int(np.prod(lead, dtype=int))
    A = len(axes)
    Y = np.stack([a.reshape(R, n_frames) for a in axes], axis=1)  # (R, A, T)

    root = _root_seed(seed)
    camera_root, tracker_root = root.spawn(2)
    if camera_noise is None:
        noise = np.stack(
            [np.random.default_rng(s).standard_normal((A, n_frames)) for s in camera_root.spawn(R)]
        ) * float(opts["meas_std"])
    else:
        noise = np.asarray(camera_noise, dtype=float)
        noise = (noise if two_axes else noise[..., None, :]).reshape(R, A, n_frames)

    # A moving base (aptrack.airborne): the loop runs in the servo's frame, on truth - frame,
    # and the servo's response to the base is added to its angle at each frame.
    motion = None
    if opts["platform"] is not None:
        from . import airborne

        servo_opts = {k: opts[k] for k in (*SERVO_KEYS, "base_rate_bandwidth_hz")}
        motion = airborne.base_motion(
            opts["platform"],
            h,
            n_frames,
            R,
            A,
            seed=root.spawn(1)[0],
            stabilisation=opts["stabilisation"],
            **servo_opts,
        )
        Y_true, Y = Y, Y - np.moveaxis(motion.frame.reshape(n_frames, R, A), 0, -1)

    sensor = twostage.make(sensor_opts, h, n_frames, R, A, root)  # None: the single camera
    d = design(h, **opts)
    check = _limit_check(d, rate_limit, accel_limit)
    n_in = d.B.shape[1]
    N = R * A  # rows: run i's axis a is row i * A + a
    # Time-major copies, so that each frame reads and writes contiguous rows.
    truth_t = np.ascontiguousarray(Y.reshape(N, n_frames).T)  # (T, N)
    noise_t = np.ascontiguousarray(noise.reshape(N, n_frames).T)
    offset0 = np.broadcast_to(np.asarray(opts["initial_offset"], dtype=float), (A,))
    hold = (Y[:, :, 0] + offset0).ravel()  # (N,): the initial pointing, held until a command
    x = np.zeros((N, 2))
    x[:, 0] = hold
    start_frame = int(np.ceil(float(opts["startup_s"]) / h - 1e-9))

    oracle = method == ORACLE
    if oracle:
        o_angle, o_rate = _oracle_commands(truth_t.T, h)
        o_angle, o_rate = np.ascontiguousarray(o_angle.T), np.ascontiguousarray(o_rate.T)
        f = None
    else:
        make = _default_make if _make is None else _make
        f = make(method, h, runs=N, seed=tracker_root, **tracker_opts)
    if sensor is not None:  # the two-stage sensor's re-initialised hand-back restarts it
        sensor.tracker = f
    # A filter that can update and predict in one pass (the compiled PF) does, before the
    # extrapolation: what that reads, the posterior, the prediction leaves alone.
    fused = None if oracle else getattr(f, "update_predict", None)
    compensate = bool(opts["latency_compensation"])
    dt_command = (L + 0.5) * h
    unknown = np.full(N, np.nan)

    pointing = np.empty((n_frames, N))
    visible = np.empty((n_frames, R), dtype=bool)
    command = np.empty((n_frames, N, n_in))
    measured = np.empty((n_frames, N))
    # The servo's frame (_command_frame): the limit check's rows (none: no limit) and buffers.
    M_check, bound_check = check if check is not None else (np.empty((0, 2 + n_in)), np.empty(0))
    x_next = np.empty_like(x)
    over = np.zeros(N, dtype=bool)
    t_tracker = 0.0
    # The frame loop allocates a few small arrays per frame, which would start the cyclic
    # collector every few dozen frames to walk every tracked object; it frees no cycles.
    collecting = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for k in range(n_frames):
            pointing[k] = x[:, 0] if motion is None else x[:, 0] + motion.jitter[k]
            p = pointing[k]  # not a view of x, whose buffer the servo reuses
            # Camera: the spot's true offset gates; the tracker is fed pointing + measured offset.
            if A == 2:  # radial offset (dA cos E, dE), E the boresight's elevation
                _camera_two_axes(p, truth_t[k], noise_t[k], fov, visible[k], measured[k])
            else:
                _camera_one_axis(p, truth_t[k], noise_t[k], fov, visible[k], measured[k])
            if sensor is not None:  # a blackout hides the spot
                off = truth_t[k] - p
                seen = sensor.fine_seen(k, visible[k])
                visible[k] = seen
                measured[k] = np.where(np.repeat(seen, A), p + off + noise_t[k], np.nan)
            # Command for the frame [t_k, t_(k+1)).
            if oracle:
                angle, rate = o_angle[k], o_rate[k]
            elif k >= L:
                t1 = time.perf_counter()
                if fused is not None:
                    prediction = fused(measured[k - L])
                else:
                    f.update(measured[k - L])
                if compensate:
                    state = f.extrapolate(dt_command)
                    angle, rate = state[:, 0], state[:, 1]
                if fused is None:
                    prediction = f.predict()
                if not compensate:
                    angle, rate = prediction, f.mean[:, 1]
                t_tracker += time.perf_counter() - t1
            else:
                angle = rate = unknown
            if sensor is not None:  # the two-stage sensor: the coarse camera's loop may drive
                fed = measured[k - L] if k >= L else None
                angle, rate = sensor.command(k, p, off, fed, angle, rate)
            c = command[k]
            if _command_frame(angle, rate, hold, k >= start_frame, c, d.A, x, d.B, x_next,
                              M_check, bound_check, over):
                rows = np.flatnonzero(over)
                x_next[rows] = _clipped_substeps(d, x[rows], c[rows], rate_limit, accel_limit)
            x, x_next = x_next, x
        total = time.perf_counter() - t0
    finally:
        if collecting:
            gc.enable()
    if motion is not None:  # back from the servo's frame to the line of sight in inertial space
        pointing += motion.frame
        truth_t = np.ascontiguousarray(Y_true.reshape(N, n_frames).T)

    def shaped(a: NDArray) -> NDArray:
        """(T, N, ...) to (*lead, A, ..., T) with two axes, (*lead, ..., T) with one."""
        a = np.moveaxis(a, 0, -1).reshape(R, A, *a.shape[2:], n_frames)
        a = a if two_axes else a[:, 0]
        return np.ascontiguousarray(a.reshape(*lead, *a.shape[1:]))

    def shaped_runs(a: NDArray) -> NDArray:
        """(T, R) to (*lead, T)."""
        return np.ascontiguousarray(a.T).reshape(*lead, n_frames)

    return LoopResult(
        truth=shaped(truth_t),
        pointing=shaped(pointing),
        error=shaped(truth_t - pointing),
        visible=np.ascontiguousarray(visible.T).reshape(*lead, n_frames),
        command=shaped(command),
        seconds={"tracker": t_tracker, "loop": total - t_tracker, "frames": float(n_frames)},
        coarse=None if sensor is None or sensor.driver is None else shaped_runs(sensor.driver),
    )


def frame_cost(
    runs: int = 100, frames: int = 500, h: float = 0.02, *, two_axes: bool = True, **params: Any
) -> float:
    """The loop's own cost per frame (camera, command, servo; no tracker), s, for ``runs`` runs.

    Runs :func:`simulate` with ``method="oracle"`` on a smooth synthetic path and returns its
    wall-clock time per frame (the smallest of three repeats). Loop keywords as in
    :func:`simulate`; the limits and the gate are the defaults unless given.
    """
    t = np.arange(frames) * h
    truth = np.broadcast_to(0.3 + 0.02 * np.sin(0.5 * t), (runs, frames))
    elevation = np.broadcast_to(0.4 + 0.01 * np.cos(0.3 * t), (runs, frames)) if two_axes else None
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        simulate(truth, h, ORACLE, seed=0, elevation=elevation, **params)
        best = min(best, time.perf_counter() - t0)
    return best / frames
