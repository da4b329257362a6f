"""What each tracker costs per step, and its real-time factor, measured on this machine.

A fine-tracking loop must finish a step before the next frame: the real-time factor
(processing time per second of data) of a tracker on one series at the config's sampling
period, 1 / h steps per second, must be well below 1. The report measures it when it is built
(it is a property of the machine, so it is never written under data/); ``make bench``
(benchmarks/bench_trackers.py) measures the same and more, against filterpy's KalmanFilter.

The clock is this process's CPU time (``time.process_time``): the report is built by parallel
jobs on a shared machine, where the wall clock would also count the time a job waits for a
core, which is the machine's load, not the tracker's cost.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from . import trackers
from .config import frame_period

_WORK = 20_000_000  # particle-steps per timing, at most (about 0.2 s)
#: The clock of every figure here (module docstring).
clock = time.process_time


def median_seconds(call: Callable[[], Any], repeats: int) -> float:
    """The median of ``repeats`` timings of ``call()``, s (:data:`clock`)."""
    times = []
    for _ in range(repeats):
        t0 = clock()
        call()
        times.append(clock() - t0)
    return float(np.median(times))


def step_cost(
    method: str,
    params: Mapping[str, Any],
    h: float,
    *,
    steps: int = 1000,
    runs: int = 1,
    repeats: int = 3,
    seed: int = 0,
    engine: str = "auto",
) -> float:
    """Median seconds per series-step of ``method`` on ``runs`` series of ``steps`` samples.

    The series is a smooth angle with 0.2 mrad noise; the first call (compilation, or loading
    the compiled kernel from its cache) is made before timing.
    """
    t = np.arange(steps) * h
    truth = 0.3 + 0.05 * np.sin(0.3 * t) + 0.02 * np.sin(0.7 * t + 1.0)
    z = truth + 2e-4 * np.random.default_rng(seed).standard_normal((runs, steps))
    trackers.track(z[:, :20], h, method, seed=seed, engine=engine, **params)
    seconds = median_seconds(
        lambda: trackers.track(z, h, method, seed=seed, engine=engine, **params), repeats
    )
    return seconds / (steps * runs)


def cost_table(
    cfg: Mapping[str, Any], variants: list[str], *, steps: int = 1000, batch: int = 20
) -> list[dict[str, Any]]:
    """Per-step cost and real-time factor of each variant at the config's h and N.

    Returns one row per variant: ``us_per_step`` on one series (the real-time loop),
    ``realtime_factor`` = that time times 1 / h, ``us_per_run_step`` per series-step when
    ``batch`` runs are filtered at once (the Monte Carlo path), and for particle filters
    ``ns_per_particle_step``. A last row times ``rls_pf`` on the numpy reference engine (one
    series only), for scale.
    """
    from .experiment import variant_spec as tracker_params

    h = frame_period(cfg)
    rows = []
    for variant in variants:
        method, params = tracker_params(cfg, variant)
        # A tuned option is timed at its default: the cost does not depend on the value.
        params.update({k: trackers.DEFAULTS[k] for k, v in params.items() if v == "tuned"})
        # A PF of many particles is timed on fewer steps and runs: about 2e7 particle-steps
        # (0.2 s) at most, whatever the config's N.
        n = int(params["n_particles"]) if method == "rls_pf" else 1
        n_steps = int(min(steps, max(20, _WORK // (10 * n))))
        runs = int(min(batch, max(1, _WORK // (n * n_steps))))
        single = step_cost(method, params, h, steps=n_steps)
        batched = step_cost(method, params, h, steps=n_steps, runs=runs, repeats=1)
        row = {
            "variant": variant,
            "us_per_step": single * 1e6,
            "realtime_factor": single / h,
            "us_per_run_step": batched * 1e6,
        }
        if method == "rls_pf":
            row["ns_per_particle_step"] = batched / int(params["n_particles"]) * 1e9
        rows.append(row)
    _, params = tracker_params(cfg, "rls_pf")
    single = step_cost("rls_pf", params, h, steps=steps // 4, repeats=1, engine="numpy")
    rows.append(
        {"variant": "rls_pf (numpy reference)", "us_per_step": single * 1e6,
         "realtime_factor": single / h}
    )
    return rows


def trajectory_costs(
    cfg: Mapping[str, Any],
    series: Mapping[str, np.ndarray],
    *,
    steps: int = 3000,
    runs: int = 10,
    variant: str = "rls_pf",
    repeats: int = 3,
) -> list[dict[str, Any]]:
    """The PF's batched cost per particle-step on each trajectory's own measurements.

    Parameters
    ----------
    cfg
        The config (the variant's options, ``frames.period_s``).
    series
        ``{trajectory: (R, 2, T) measurements}``.
    steps, runs
        The part timed: the first ``runs`` runs, both axes, over the ``steps`` frames centred on
        the frame of the largest change of the measured rate (the hardest stretch, where
        rescues and re-initialisations, if any, happen).
    repeats
        Timings of that part, of which the median is reported: a single half-second timing on
        this machine now and then reads up to half as much again as the next one.

    Returns
    -------
    list of dict
        One row per trajectory: ``trajectory``, ``steps``, ``series``, ``ns_per_particle_step``.
    """
    from .experiment import variant_spec

    method, params = variant_spec(cfg, variant)
    h = frame_period(cfg)
    n = int(params["n_particles"])
    rows = []
    for name, z in series.items():
        z = np.asarray(z)
        T = z.shape[-1]
        k = min(steps, T)
        mid = np.nanmean(z[:runs], axis=(0, 1))
        rate = np.convolve(np.gradient(mid, h), np.ones(50) / 50, mode="same")
        centre = int(np.argmax(np.abs(np.gradient(rate, h))))
        lo = int(min(max(centre - k // 2, 0), T - k))
        part = np.ascontiguousarray(z[:runs, :, lo : lo + k])
        trackers.track(part[..., :20], h, method, seed=0, **params)  # compiled before timing
        dt = median_seconds(
            lambda part=part: trackers.track(part, h, method, seed=0, **params), repeats
        )
        series_steps = part.shape[0] * part.shape[1] * k
        rows.append(
            {
                "trajectory": name,
                "steps": k,
                "series": part.shape[0] * part.shape[1],
                "ns_per_particle_step": dt / (series_steps * n) * 1e9,
            }
        )
    return rows
