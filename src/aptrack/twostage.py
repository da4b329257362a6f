"""The two-stage sensor: a wide coarse camera acquires and re-acquires, a fine camera tracks.

Pointing, acquisition and tracking terminals see the beacon with two cameras on the same gimbal:
a coarse camera with a wide field (tens of mrad), noisier and slower, that finds the spot
wherever the initial pointing or a loss left it, and the fine camera of the closed loop
(:mod:`aptrack.loop`: narrow field, the sensor's noise, the loop's frame rate) that tracks it.
With ``sensor="two_stage"`` this module adds the coarse camera and the hand-over between them to
:func:`aptrack.loop.simulate`; ``sensor="single"`` (the default) is the fine camera alone, the
loop unchanged.

What feeds what. The tracker (the paper's filter, a baseline, or the oracle's command) is fed by
the fine camera only, exactly as in the single-camera loop: y_k = p_k + o_k + v_k while the
spot is inside the fine field, NaN (it coasts) outside. So the tracker needs no per-update
measurement noise: it always sees the one sensor it was built for. The coarse camera feeds its
own estimator, which only ever drives the gimbal.

Coarse camera: it exposes every m = round(1 / (h coarse_rate_hz)) fine frames (frames k with
k mod m = 0), sees the spot while the radial offset |o_k| <= ``coarse_fov`` (the fine camera's
gate, wider), measures y^c = p_k + o_k + v^c with v^c ~ N(0, coarse_meas_std^2) per axis, and its
centroid reaches the estimator ``coarse_latency_frames`` coarse frames (L_c m fine frames) later.

Coarse estimator: a steady-state Kalman filter on a constant-velocity model per axis, i.e. an
alpha-beta filter, x = (angle, rate), over the coarse period T_c = m h:

    predict  x^- = x + v T_c,  v^- = v,
    update   r = y^c - x^-,  x = x^- + alpha r,  v = v^- + (beta / T_c) r      (no centroid: coast)

with (alpha, beta) the steady-state gains of white acceleration of PSD ``coarse_process_noise``
(rad^2/s^3) against the coarse noise (the discrete Riccati equation, ``scipy.linalg``). Why this
and not the fine tracker or a plain centroid command: the coarse loop must hand the spot to a
field of a few mrad while the target moves at up to 0.1 rad/s; a position-only command from a
centroid 100 ms old lags by rate x latency (10 mrad), so the command needs a rate, and a rate
from 10 Hz centroids of mrad noise needs smoothing; fixed gains keep the coarse loop a stated
linear filter (its lag on an acceleration a is a T_c^2 (1 - alpha) / beta) that needs no
per-update noise and no identification, which is the fine tracker's job. The estimator starts by
two-point initiation (angle the first centroid, rate the difference of the first two), restarts
its angle on the centroid after a gap of more than two coarse periods (keeping its rate), and runs
from frame 0 whatever drives the gimbal, so it has converged when it is needed. Its command at
frame k is its state carried to mid-frame, angle x + v ((k + 1/2) h - t_e) and rate v (t_e the
latest centroid's exposure), as the fine tracker's latency-compensated command.

The hand-over rule (per run, both axes together: the gate is radial). A frame is *fed* when the
tracker is given a fine measurement at it (the fine camera saw the spot L frames earlier).

- The run starts on the coarse camera (acquisition is its job).
- Coarse to fine: ``regain_frames`` fed frames in a row; the fine tracker commands from that
  frame on. It has been fed the fine frames of the count; ``handback`` says from what state:

  * ``reinit`` (the default): at the first fed frame of the count (that frame's update went into
    the old state) the tracker forgets its state (:meth:`aptrack.trackers.base.Filter.restart`)
    and the next fed frame is a new hand-over, the prior about it as at acquisition, so the
    gimbal is handed to a filter of ``regain_frames - 1`` fine frames (hence at least 2). Not
    at the acquisition's first hand-over, which is a start already. Why the default: the
    coarse camera takes the gimbal only once the fine camera has gone ``lose_frames`` frames
    without the spot while the coarse camera sees it, that is once the line of sight has left
    the spot by more than the fine field (5 mrad, 25 fine sensor std, against the fraction of a
    mrad the tracker's predictive spread claims in track), or the spot came back outside it
    after a blackout the tracker coasted through. Either way the tracker's state has just been
    shown wrong by more than its own covariance allowed, and it has coasted, never corrected,
    through the coarse phase since. A fresh prior costs little: the tracker takes the gimbal
    only after the count, so the prior's wide rate never reaches the servo. What the filter
    identified ((a, b)) is kept: it describes the target, not the lost track.
  * ``resume``: the tracker keeps its coasted state, which the fine frames of the count
    update; its own innovation gate re-initialises it only if they fall beyond
    ``innovation_gate`` predictive std ``reacquire_after`` times in a row (``regain_frames``
    exceeds ``reacquire_after`` plus the latency, so it has done so by then). Right when a
    filter's coasted covariance is honest; the report measures both.
- Fine to coarse: ``lose_frames`` frames in a row without a fine measurement; the coarse stage
  commands from that frame on and the tracker coasts on NaN. What it commands (``coast``):

  * ``rate`` (the default): with a current fix (the latest exposure whose centroid has arrived
    held the spot) the coarse estimator; without one (neither camera sees the spot: a blackout,
    or the spot outside the coarse field too) the tracker's set-point of the switching frame
    carried at its rate, c_k = (r_s + r'_s (k - s) h, r'_s) (rate memory, the coast of a
    tracking radar that has lost its target), until the coarse estimator has a centroid exposed
    after the switch. Why not the tracker's own model: over seconds its extrapolation is worse
    than a constant rate on this path, for every tracker with an acceleration state. Its
    acceleration estimate (1.4 mrad/s^2 rms of noise in track) enters the coast as e t^2 / 2,
    and an identified b (``rls_pf``, ``rls_kf``: noise-dominated, +-20 mrad/s^3 across runs
    where the path's jerk is about 0) as b t^3 / 6. Over 3 s of coast (13 start times on the
    path, 10 runs, open loop) the model's coast errs by a median 7.4 mrad for ``kalman`` and
    19.9 for ``rls_pf`` (36% of its coasts beyond the 25 mrad coarse field, so the spot is never
    found again), the rate memory by 3.7 for both (at most 11.4). And a coast with no end
    carries the line of sight away by the model's polynomial for as long as no camera sees the
    spot (1.5 rad in 10 s after a 3 s blackout on the moving base), where the rate memory
    drifts linearly. The tracker takes the gimbal back by the coarse-to-fine rule above.
  * ``model``: the coarse stage takes the gimbal only with a current fix; without one the fine
    tracker keeps it and coasts on its own model for as long as neither camera sees the spot
    (the previous rule).

  The oracle follows ``model`` either way: its set-point is the truth at every frame, so it has
  no model to coast on and its coast is exact (it stays the servo's floor).

The two counts make the rule hysteretic: a spot grazing the fine field's edge, in and out from
frame to frame, neither counts up, so it does not make the gimbal chatter between the cameras.

A blackout (``blackout_s``, [start, end) in s): the beacon is hidden from both cameras (a cloud,
the airframe's own shadow); it applies with either sensor.

Random numbers: the coarse camera's noise of run i is the i-th child of the loop's fourth
stream (child 3 of the loop's root, whether or not the base moves), (axes, frames) normals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

SENSORS = ("single", "two_stage")
HANDBACKS = ("reinit", "resume")
COASTS = ("rate", "model")
#: The sensor's defaults (the config's ``loop`` section), SI units, each with its reason.
DEFAULTS: dict[str, Any] = {
    "sensor": "single",  # the fine camera alone: the closed loop of Tab. 1
    "coarse_fov": 2.5e-2,  # half-angle, rad: 5x the fine field, several times the base's wander
    "coarse_meas_std": 1.0e-3,  # rad: 5x the fine camera's noise, its pixels 5x larger
    "coarse_rate_hz": 10.0,  # longer exposures for a dim beacon in a wide field
    "coarse_latency_frames": 1,  # coarse frames: read out and centroided during the next
    "coarse_process_noise": 1.0e-4,  # rad^2/s^3: sqrt(q) = 10 mrad/s^2, the path's largest order
    "lose_frames": 5,  # 0.1 s without the fine spot: one coarse frame, past a short fade
    "regain_frames": 10,  # 0.2 s of fine spot: past the trackers' re-initiation (5 frames)
    "handback": "reinit",  # the tracker restarts on the fine spot: its state lost the spot
    "coast": "rate",  # with neither camera on the spot: the set-point's rate memory, not the model
    "blackout_s": None,  # [start, end) s with the beacon hidden from both cameras; None = none
}
COUNT_KEYS = ("coarse_latency_frames", "lose_frames", "regain_frames")


def options(params: dict[str, Any]) -> dict[str, Any]:
    """The sensor's keywords checked, in SI: refused in one line naming the key."""
    opts = {k: params.get(k, v) for k, v in DEFAULTS.items()}
    if opts["sensor"] not in SENSORS:
        raise ValueError(f"sensor must be one of {SENSORS}, got {opts['sensor']!r}")
    if opts["handback"] not in HANDBACKS:
        raise ValueError(f"handback must be one of {HANDBACKS}, got {opts['handback']!r}")
    if opts["coast"] not in COASTS:
        raise ValueError(f"coast must be one of {COASTS}, got {opts['coast']!r}")
    for key in ("coarse_fov", "coarse_meas_std", "coarse_rate_hz", "coarse_process_noise"):
        value = float(opts[key])
        if not (np.isfinite(value) or key == "coarse_fov") or not value > 0:
            raise ValueError(f"{key} must be positive (and finite), got {opts[key]!r}")
        opts[key] = value
    for key in COUNT_KEYS:
        value = opts[key]
        low = 0 if key == "coarse_latency_frames" else 1
        if isinstance(value, bool) or int(value) != value or value < low:
            raise ValueError(f"{key} must be a whole number >= {low}, got {value!r}")
        opts[key] = int(value)
    if opts["sensor"] == "two_stage" and opts["handback"] == "reinit" and opts["regain_frames"] < 2:
        # The restart discards the count's first frame: the count must leave the new filter one.
        raise ValueError("regain_frames must be >= 2 with handback reinit, got 1")
    if opts["blackout_s"] is not None:
        b = np.asarray(opts["blackout_s"], dtype=float)
        if b.shape != (2,) or not np.all(np.isfinite(b)) or not b[0] < b[1]:
            raise ValueError(f"blackout_s must be [start, end] with start < end, got {b.tolist()}")
        opts["blackout_s"] = (float(b[0]), float(b[1]))
    return opts


def alpha_beta(period: float, meas_std: float, process_noise: float) -> tuple[float, float]:
    """Steady-state gains (alpha, beta) of the constant-velocity Kalman filter over ``period``.

    White acceleration of PSD q: Q = q [[T^3/3, T^2/2], [T^2/2, T]]; the predicted covariance P
    solves the discrete Riccati equation; K = P H^T / (H P H^T + R), alpha = K_0, beta = K_1 T.
    """
    import scipy.linalg  # here, not at the top: the config's checks import this module, every job

    T, q = float(period), float(process_noise)
    F = np.array([[1.0, T], [0.0, 1.0]])
    Q = q * np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
    H = np.array([[1.0, 0.0]])
    R = np.array([[float(meas_std) ** 2]])
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    K = P @ H.T / (H @ P @ H.T + R)[0, 0]
    return float(K[0, 0]), float(K[1, 0] * T)


class HandOver:
    """The hand-over rule with its hysteresis, per run (module docstring).

    ``step(fed, fix)`` takes one frame's fed flags (runs,) and whether the coarse camera has a
    current fix of each run (None: every run has), and returns which runs the coarse camera
    drives at that frame (True) and which the fine tracker (False).
    """

    def __init__(self, runs: int, lose_frames: int, regain_frames: int):
        self.lose, self.regain = int(lose_frames), int(regain_frames)
        self.coarse = np.ones(runs, dtype=bool)  # acquisition starts on the coarse camera
        self.count = np.zeros(runs, dtype=np.int64)
        self.to_fine = np.zeros(runs, dtype=np.int64)
        self.to_coarse = np.zeros(runs, dtype=np.int64)

    def step(
        self, fed: NDArray[np.bool_], fix: NDArray[np.bool_] | None = None
    ) -> NDArray[np.bool_]:
        """One frame of the rule: (runs,) True where the coarse camera drives this frame."""
        # On the coarse camera count fed frames in a row; on the fine, frames without one.
        counting = np.where(self.coarse, fed, ~fed)
        self.count = np.where(counting, self.count + 1, 0)
        switch = self.count >= np.where(self.coarse, self.regain, self.lose)
        if fix is not None:  # the coarse camera takes the gimbal only with a fix to steer by
            switch &= self.coarse | fix
        self.to_fine += switch & self.coarse
        self.to_coarse += switch & ~self.coarse
        self.coarse = self.coarse ^ switch
        self.count = np.where(switch, 0, self.count)
        return self.coarse.copy()


def drivers(
    fed: NDArray[np.bool_],
    lose_frames: int,
    regain_frames: int,
    fix: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """The rule over a whole (runs, T) fed sequence: (runs, T), True where the coarse drives.

    ``fix``: whether the coarse camera has a current fix, the shape of ``fed`` (None: always).
    """
    fed = np.atleast_2d(np.asarray(fed, dtype=bool))
    fix = None if fix is None else np.broadcast_to(np.asarray(fix, dtype=bool), fed.shape)
    rule = HandOver(fed.shape[0], lose_frames, regain_frames)
    return np.stack(
        [rule.step(fed[:, k], None if fix is None else fix[:, k]) for k in range(fed.shape[1])],
        axis=-1,
    )


class CoarseEstimator:
    """The alpha-beta filter on the coarse centroids, rows (runs x axes) independent."""

    def __init__(self, rows: int, period: float, alpha: float, beta: float):
        self.T, self.alpha, self.beta = float(period), float(alpha), float(beta)
        self.x = np.full(rows, np.nan)
        self.v = np.full(rows, np.nan)
        self.t = np.full(rows, np.nan)  # exposure time of the state
        self.z_prev = np.full(rows, np.nan)  # the first centroid, until the second initiates v
        self.t_prev = np.full(rows, np.nan)

    def update(self, z: NDArray[np.float64], t: float) -> None:
        """Take the centroids exposed at t (NaN: none; the row coasts on its state)."""
        seen = np.isfinite(z)
        started = np.isfinite(self.v)
        run = started & seen
        xp = self.x + self.v * (t - self.t)
        r = z - xp
        # After a gap of more than two periods the coasted angle is stale: restart it on the
        # centroid, keeping the rate (the steady-state gains are for an unbroken sequence).
        gap = t - self.t > 2.5 * self.T
        x = np.where(run, np.where(gap, z, xp + self.alpha * r), self.x)
        v = np.where(run & ~gap, self.v + (self.beta / self.T) * r, self.v)
        at = np.where(run, t, self.t)
        # Two-point initiation: the first centroid, then the rate from the first two.
        second = ~started & seen & np.isfinite(self.z_prev)
        first = ~started & seen & ~second
        v = np.where(second, (z - self.z_prev) / np.where(second, t - self.t_prev, 1.0), v)
        x = np.where(second, z, x)
        self.x, self.v, self.t = x, v, np.where(second, t, at)
        self.z_prev = np.where(first, z, self.z_prev)
        self.t_prev = np.where(first, t, self.t_prev)

    def fresh(self, t: float) -> NDArray[np.bool_]:
        """Rows whose state rests on a centroid exposed after t (their fix is current)."""
        return np.isfinite(self.v) & (self.t >= t)

    def command(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Angle and rate carried to time t (NaN before the estimator has a rate)."""
        return self.x + self.v * (t - self.t), self.v.copy()


@dataclass
class Sensor:
    """The per-frame hooks :func:`aptrack.loop.simulate` calls: the blackout and the hand-over.

    Built by :func:`make`; ``driver`` (T, runs) records which camera drove each frame;
    ``tracker`` is the loop's filter (None: the oracle), which ``handback: reinit`` restarts;
    ``restarts`` (runs,) counts the restarts.
    """

    opts: dict[str, Any]
    h: float
    runs: int
    axes: int
    noise: NDArray[np.float64]  # (T, rows) the coarse camera's noise, rad
    blackout: NDArray[np.bool_]  # (T,) frames with the beacon hidden
    rule: HandOver | None
    estimator: CoarseEstimator | None
    every: int
    delay: int
    driver: NDArray[np.bool_] | None
    _centroids: dict[int, NDArray[np.float64]]
    tracker: Any = None
    restarts: NDArray[np.int64] | None = None
    # The rate memory (``coast: rate``) per row: the set-point, its rate and the frame it holds
    # from (NaN: none).
    _memory: NDArray[np.float64] | None = None
    _memory_rate: NDArray[np.float64] | None = None
    _memory_k: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        rows = self.runs * self.axes
        self._memory = np.full(rows, np.nan)
        self._memory_rate = np.full(rows, np.nan)
        self._memory_k = np.full(rows, np.nan)

    def fine_seen(self, k: int, seen: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """The fine camera's gate (runs,) at frame k, with the blackout."""
        return seen & ~self.blackout[k] if self.blackout[k] else seen

    def command(
        self,
        k: int,
        p: NDArray[np.float64],
        off: NDArray[np.float64],
        fed_z: NDArray[np.float64] | None,
        angle: NDArray[np.float64],
        rate: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The set-point of frame k: the tracker's (``angle``, ``rate``) or the coarse loop's.

        ``p`` and ``off`` are the rows' pointing and the spot's true offset at frame k;
        ``fed_z`` the fine measurement the tracker was given at frame k (None: none yet).
        """
        if self.rule is None:
            return angle, rate
        A = self.axes
        if k % self.every == 0:  # a coarse exposure
            two = A == 2
            radial = np.hypot(off[0::2] * np.cos(p[1::2]), off[1::2]) if two else np.abs(off)
            seen = (radial <= self.opts["coarse_fov"]) & ~self.blackout[k]
            self._centroids[k] = np.where(np.repeat(seen, A), p + off + self.noise[k], np.nan)
        e = k - self.delay
        if e >= 0 and e % self.every == 0:  # a centroid arrives
            self.estimator.update(self._centroids.pop(e), e * self.h)
        fed = np.zeros(self.runs, dtype=bool)
        if fed_z is not None:
            fed = np.isfinite(fed_z).reshape(self.runs, A).all(axis=1)
        # A current fix: the latest exposure to have arrived held the spot.
        latest = (k - self.delay) // self.every * self.every
        fix = self.estimator.fresh((latest - 0.5) * self.h)
        rule = self.rule
        # The first fed frame of a count on the coarse camera, after a track the tracker held
        # (not the acquisition's first hand-over, which is a start already).
        first = rule.coarse & fed & (rule.count == 0) & (rule.to_fine > 0)
        fix_runs = fix.reshape(self.runs, A).all(axis=1)
        was_coarse = rule.coarse.copy()
        # The oracle (no tracker) commands the truth at every frame: it has no model to coast
        # on, so its coast is exact and the rate memory is not for it.
        memory = self.opts["coast"] == "rate" and self.tracker is not None
        coarse = rule.step(fed, None if memory else fix_runs)
        if memory:
            # A switch without a fix: the rows' set-point of this frame, carried at its rate
            # until the coarse estimator has a centroid exposed after the switch.
            blind = np.repeat(coarse & ~was_coarse & ~fix_runs, A)
            if blind.any():
                self._memory = np.where(blind, angle, self._memory)
                self._memory_rate = np.where(blind, rate, self._memory_rate)
                self._memory_k = np.where(blind, k, self._memory_k)
        if self.opts["handback"] == "reinit" and self.tracker is not None and first.any():
            # This frame's update went into the stale state: the restarted filter hands over
            # at the next fed frame, regain_frames - 1 fine frames before it takes the gimbal.
            self.tracker.restart(np.repeat(first, A))
            self.restarts += first
        self.driver[k] = coarse
        if not coarse.any():
            return angle, rate
        c_angle, c_rate = self.estimator.command((k + 0.5) * self.h)
        if memory:
            # Rate memory where the estimator's state is older than the switch (or unset).
            mem = np.isfinite(self._memory) & ~(self.estimator.t >= self._memory_k * self.h)
            if mem.any():
                carried = self._memory + self._memory_rate * (k - self._memory_k) * self.h
                c_angle = np.where(mem, carried, c_angle)
                c_rate = np.where(mem, self._memory_rate, c_rate)
        rows = np.repeat(coarse, A)
        return np.where(rows, c_angle, angle), np.where(rows, c_rate, rate)


def make(
    params: dict[str, Any],
    h: float,
    n_frames: int,
    runs: int,
    axes: int,
    root: np.random.SeedSequence,
) -> Sensor | None:
    """The sensor of :func:`aptrack.loop.simulate`'s keywords; None for the single camera alone."""
    opts = options(params)
    if opts["sensor"] == "single" and opts["blackout_s"] is None:
        return None
    t = np.arange(n_frames) * h
    blackout = np.zeros(n_frames, dtype=bool)
    if opts["blackout_s"] is not None:
        start, end = opts["blackout_s"]
        blackout = (t >= start - 1e-9 * h) & (t < end - 1e-9 * h)
    rows = runs * axes
    every = max(1, round(1.0 / (h * opts["coarse_rate_hz"])))
    two = opts["sensor"] == "two_stage"
    if two:
        stream = np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, 3))
        noise = np.stack(
            [np.random.default_rng(s).standard_normal((axes, n_frames)) for s in stream.spawn(runs)]
        ) * opts["coarse_meas_std"]
        noise = np.ascontiguousarray(noise.reshape(rows, n_frames).T)
        alpha, beta = alpha_beta(every * h, opts["coarse_meas_std"], opts["coarse_process_noise"])
    else:
        noise = np.zeros((0, rows))
    return Sensor(
        opts=opts,
        h=float(h),
        runs=runs,
        axes=axes,
        noise=noise,
        blackout=blackout,
        rule=HandOver(runs, opts["lose_frames"], opts["regain_frames"]) if two else None,
        estimator=CoarseEstimator(rows, every * h, alpha, beta) if two else None,
        every=every,
        delay=opts["coarse_latency_frames"] * every,
        driver=np.zeros((n_frames, runs), dtype=bool) if two else None,
        _centroids={},
        restarts=np.zeros(runs, dtype=np.int64),
    )
