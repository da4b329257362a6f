"""The gimbal servo's digital design: the plant discretised, the PD gains placed, per axis.

The plant G(s) = 1 / (s (T s + 1)) (motor and load, the drive's command u as the no-load speed it
gives, T the mechanical time constant) is discretised over the servo period Delta = h / n with the
command held (zoh); the two-degree-of-freedom PD's gains K = (Kp, Kv) place the digital loop's
poles at exp(p Delta), p the poles of wn^2 / (s^2 + 2 zeta wn s + wn^2) with the stated -3 dB
bandwidth (Ackermann's formula); a camera frame is the n-fold product of the sub-step,
A = (Phi - Gamma K)^n, B = sum_(i<n) (Phi - Gamma K)^i Gamma K_c (:mod:`aptrack.loop`'s docstring
derives the loop). The closed loop (:mod:`aptrack.loop`) and the moving base's disturbance paths
(:mod:`aptrack.airborne`) both stand on this design; the servo's analysis (margins, responses)
is :func:`aptrack.loop.servo_summary`'s, in python-control.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: The servo's keywords (the config's ``loop`` section has them), SI units, each with its reason.
DEFAULTS: dict[str, Any] = {
    "bandwidth_hz": 5.0,  # a lab turntable of 2015: a few Hz; a tenth of the 50 Hz frame rate
    "damping": 0.7071,  # maximally flat (Butterworth): 4 % overshoot, the usual servo choice
    "time_constant_s": 0.1,  # mechanical time constant J R / (Kt Ke) of a loaded turntable
    "servo_rate_hz": 1000.0,  # digital servo at 1 kHz, 20 updates per camera frame
    "feedforward": True,  # rate feed-forward (composite control), usual in APT servos
}
#: The keywords that shape the servo.
SERVO_KEYS = tuple(DEFAULTS)


def _servo_options(params: dict[str, Any]) -> dict[str, Any]:
    opts = {k: params.get(k, DEFAULTS[k]) for k in SERVO_KEYS}
    for key in ("bandwidth_hz", "time_constant_s", "servo_rate_hz", "damping"):
        value = float(opts[key])
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{key} must be finite and positive, got {opts[key]!r}")
        opts[key] = value
    opts["feedforward"] = bool(opts["feedforward"])
    return opts


def natural_frequency(bandwidth_hz: float, damping: float) -> float:
    """Natural frequency wn (rad/s) of wn^2 / (s^2 + 2 zeta wn s + wn^2) with that -3 dB bandwidth.

    wb = wn sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2 + 2)), solved for wn.
    """
    z2 = damping**2
    ratio = np.sqrt(1.0 - 2.0 * z2 + np.sqrt(4.0 * z2**2 - 4.0 * z2 + 2.0))
    return float(2.0 * np.pi * bandwidth_hz / ratio)


def _continuous_poles(wn: float, damping: float) -> NDArray[np.complex128]:
    if damping < 1.0:
        wd = wn * np.sqrt(1.0 - damping**2)
        return np.array([-damping * wn + 1j * wd, -damping * wn - 1j * wd])
    root = wn * np.sqrt(damping**2 - 1.0)
    return np.array([-damping * wn + root, -damping * wn - root], dtype=complex)


@dataclass(frozen=True)
class ServoDesign:
    """The servo's design and its matrices.

    Attributes
    ----------
    h : frame period, s.
    substeps : servo updates per frame n; the servo period is h / n.
    time_constant_s : the plant's mechanical time constant T, s.
    wn : the design's natural frequency, rad/s.
    damping : the design's damping ratio zeta.
    gains : (Kp, Kv) of the digital loop (1/s, dimensionless).
    plant : the plant discretised over h / n, (theta, omega) state, the drive's command u input.
    phi_cl, gamma_cl : the sub-step closed loop, x_(j+1) = phi_cl x_j + gamma_cl c.
    k_command : K_c, the drive's command per unit set-point, u = K_c c - K x.
    A, B : the frame-rate closed loop, x_(k+1) = A x_k + B c_k.
    feedforward : whether c = (r, r') (True) or c = (r) (False).
    """

    h: float
    substeps: int
    time_constant_s: float
    wn: float
    damping: float
    gains: NDArray[np.float64]
    plant: Plant
    phi_cl: NDArray[np.float64]
    gamma_cl: NDArray[np.float64]
    k_command: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    feedforward: bool


@dataclass(frozen=True)
class Plant:
    """The plant discretised over the servo period: x_(j+1) = A x_j + B u, theta = x_0."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    dt: float


def _zoh(a: NDArray, b: NDArray, dt: float) -> tuple[NDArray, NDArray]:
    """(Phi, Gamma) of x' = a x + b u with u held over dt: ``control.c2d(sys, dt, "zoh")``.

    By hand, with scipy.signal.cont2discrete's own operations (the exponential of the block
    matrix [[a, b], [0, 0]] dt), so the same numbers bit for bit (a test checks against
    python-control): importing python-control (scipy.signal with it) costs about 0.8 s of
    CPU, which every closed-loop job paid for these two formulas. The servo's analysis
    (margins, responses) still uses python-control.
    """
    n, m = a.shape[0], b.shape[1]
    em = np.vstack((np.hstack((a, b)), np.zeros((m, n + m))))
    import scipy.linalg  # here, not at the top: every config check imports this module

    ms = scipy.linalg.expm(dt * em)[:n, :]
    return ms[:, :n], ms[:, n:]


def _acker(a: NDArray, b: NDArray, poles: NDArray) -> NDArray:
    """Ackermann's gains K (a - b K has ``poles``), as ``control.acker`` computes them.

    Its own steps (controllability matrix, desired characteristic polynomial by np.poly, the
    polynomial of a by matrix powers, one solve), for the reason of :func:`_zoh`.
    """
    n = a.shape[0]
    ct = np.hstack([np.linalg.matrix_power(a, i) @ b for i in range(n)])
    if np.linalg.matrix_rank(ct) != n:
        raise ValueError("plant not reachable: pole placement is not possible")
    p = np.real(np.poly(poles))
    k = np.size(p)
    pmat = p[k - 1] * np.linalg.matrix_power(a, 0)
    for i in range(1, k):
        pmat = pmat + p[k - i - 1] * np.linalg.matrix_power(a, i)
    return np.real(np.linalg.solve(ct, pmat)[-1, :])


def design(h: float, **params: Any) -> ServoDesign:
    """Design the per-axis servo for frame period ``h`` (keywords of :data:`SERVO_KEYS`).

    The plant G(s) = 1 / (s (T s + 1)) is discretised over the servo period Delta = h / n
    (n = max(1, round(h servo_rate_hz)), the drive's command held: ``control.c2d``, zoh); the PD
    gains place the digital loop's poles at exp(p Delta), p the poles of
    wn^2 / (s^2 + 2 zeta wn s + wn^2) with the stated bandwidth (``control.acker``); the frame-rate
    matrices are the n-fold product of the sub-step (module docstring).
    """
    opts = _servo_options(params)
    h = float(h)
    n = max(1, round(h * opts["servo_rate_hz"]))
    dt = h / n
    T = opts["time_constant_s"]
    zeta = opts["damping"]
    wn = natural_frequency(opts["bandwidth_hz"], zeta)
    # Plant: state (theta, omega), T omega' = u - omega.
    phi, gamma = _zoh(np.array([[0.0, 1.0], [0.0, -1.0 / T]]), np.array([[0.0], [1.0 / T]]), dt)
    plant = Plant(phi, gamma, dt)
    poles_d = np.exp(_continuous_poles(wn, zeta) * dt)
    K = _acker(phi, gamma, poles_d).reshape(1, 2)
    kp, kv = K[0]
    k_command = np.array([[kp, 1.0 + kv]]) if opts["feedforward"] else np.array([[kp]])
    phi_cl = phi - gamma @ K
    gamma_cl = gamma @ k_command
    A = np.eye(2)
    B = np.zeros_like(gamma_cl)
    for _ in range(n):  # A = phi_cl^n, B = sum_(i<n) phi_cl^i gamma_cl
        B = phi_cl @ B + gamma_cl
        A = phi_cl @ A
    return ServoDesign(
        h=h,
        substeps=n,
        time_constant_s=T,
        wn=wn,
        damping=zeta,
        gains=np.array([kp, kv]),
        plant=plant,
        phi_cl=phi_cl,
        gamma_cl=gamma_cl,
        k_command=k_command,
        A=A,
        B=B,
        feedforward=opts["feedforward"],
    )
