"""Speed of the trackers, each figure beside a baseline measured in the same run.

Run with ``make bench`` (or ``.venv/bin/python benchmarks/bench_trackers.py``); add ``--quick``
for a smoke run with fewer repeats. Prints a table and writes it to
``logs/benchmarks/trackers.json`` (benchmarks are measurements, not data: they never go under
data/), with the seconds each section took. Single-core figures: the kernel runs one thread.

The clock is this process's CPU time (``time.process_time``), not the wall clock: on a shared
machine the wall clock also counts the time the process waits for a core, which says nothing of
the code. What load still does (other processes' use of the shared caches and memory) it does to
a figure and to its baseline alike, so every figure that has a goal is a pair measured in
alternation, A B A B ..., and reported with the median of the per-repeat ratios. The figures
with a goal in ns per particle-step ((b), its fault scenarios, (f), (j)) are medians of
``--repeats`` timings (5), printed with the least of them: on this virtual machine one timing of
a second or two now and then reads a third higher than the next, idle (the host's other load,
which the guest's CPU clock cannot tell from its own), and a median of two or three follows such
outliers; the least is the cost with the least of that interference.

(a) ``rls_pf`` per step at N = 1000 on one series, identification included, beside filterpy's
    ``KalmanFilter`` predict + update on the same data and model (the baseline to beat).
(b) batched throughput, ns per particle-step, at R = 100 runs x N = 1000, beside the numpy
    reference engine on the same data; and on the azimuth of each of the config's fault
    scenarios (dropouts, outliers, blackout, ...), where the gate, the rescue and the
    re-initialisation run, each beside the no-fault series in alternation.
(c) the same at N = 100, 1 000, 10 000 (T = 2 000) and T = 1 000, 10 000, 100 000 (N = 1 000,
    R = 1), with least-squares fits cost = c0 + c1 N and cost = c0 + c1 T, and the per-unit cost
    at each point relative to the largest one.
(d) peak memory at T = 100 000 (N = 1000, one run): tracemalloc's peak of numpy's allocations
    and the growth of the process's resident set, against the size of the outputs.
(e) the compile cost: a fresh process with an empty numba cache, and one with the cache filled
    (each subprocess under a time limit, so that a stuck compile cannot hold the run).
(f) the compiled PF stepped frame by frame (``trackers.make``: update() and predict() over all
    runs of a frame per call, as the closed loop drives it) beside the whole-series kernel
    (``trackers.track``) on the same R = 100 x N = 1000 batch.
(g) the closed pointing loop (``aptrack.loop.simulate``, one axis, R = 100 runs, N = 1000): the
    cost per frame of ``rls_pf`` in the loop beside its open-loop whole-series cost on the same
    runs, and the loop's own cost per frame (camera, command, servo: the oracle's run).
(i) the airborne loop (``loop.platform`` = the config's aircraft, two axes, R = 100 runs,
    ``rls_pf``): its cost per frame beside the still platform's (goal: at most 1.3x).
(j) the PF on each of the config's trajectories (:func:`aptrack.speed.trajectory_costs`, the
    report's own figure), beside the paper's wall path in the same run.
(h) every other tracker (the Kalman family, imm, ghk; joint_pf, a numpy particle filter, on
    fewer steps) per step on one series and per run-step batched over 100 runs, beside
    filterpy's own KalmanFilter, 2-mode IMMEstimator and GHKFilter measured in the same run
    (goal: each Kalman-family tracker, imm included, at most 5 us per run-step batched).

(a), (b) and the N scaling run on the default scenario's azimuth with the default sensor noise,
so the resampling rate is the pipeline's own; the T scaling and the memory on a smooth angle of
any length with the same scale of motion (see `long_series`). Each figure is the median of
``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from aptrack import config as cfgmod
from aptrack import scenario, trackers

ROOT = Path(__file__).resolve().parents[1]


def series(T: int, runs: int, seed: int = 1) -> tuple[np.ndarray, float]:
    """The first T samples of the default scenario's azimuth, with the default sensor noise."""
    full = cfgmod.load(ROOT / "config" / "config.yaml")
    h = cfgmod.frame_period(full)
    truth = np.asarray(scenario.build(full["scenario"], h).azimuth, dtype=float)
    if truth.size < T:
        raise ValueError(f"the scenario has {truth.size} samples, {T} asked for")
    sigma = float(full["measurement"]["meas_std_mrad"]) * 1e-3
    rng = np.random.default_rng(seed)
    return truth[:T] + sigma * rng.standard_normal((runs, T)), h


def long_series(T: int, runs: int, seed: int = 1) -> tuple[np.ndarray, float]:
    """A smooth angle of any length with the scenario's scale of motion, and the sensor noise.

    Flying the scenario's segments again and again takes the spot far along the wall, where it
    sweeps past the perpendicular faster than any PF with this process noise follows (every
    seed loses it near t = 523 s; the Kalman filter holds): a test of the PF, not of its
    speed. So the T scaling runs on two slow sinusoids whose angular acceleration peaks near
    14 mrad/s^2, the order of the scenario's largest (17 mrad/s^2).
    """
    full = cfgmod.load(ROOT / "config" / "config.yaml")
    h = cfgmod.frame_period(full)
    t = np.arange(T) * h
    truth = 0.3 + 0.05 * np.sin(0.3 * t) + 0.02 * np.sin(0.7 * t + 1.0)
    sigma = float(full["measurement"]["meas_std_mrad"]) * 1e-3
    rng = np.random.default_rng(seed)
    return truth + sigma * rng.standard_normal((runs, T)), h


clock = time.process_time  # CPU time of this process (module docstring)


def clock_of(fn) -> float:
    """Seconds of one call of fn."""
    t0 = clock()
    fn()
    return clock() - t0


def median_time(fn, repeats: int) -> float:
    return float(np.median([clock_of(fn) for _ in range(repeats)]))


def paired_times(fns: dict, repeats: int) -> dict[str, list[float]]:
    """Seconds of each function per repeat, run in alternation (A B A B ...)."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for key, fn in fns.items():
            t0 = clock()
            fn()
            times[key].append(clock() - t0)
    return times


def median_ratio(times: dict[str, list[float]], num: str, den: str) -> float:
    """The median over repeats of num's time over den's in the same repeat."""
    return float(np.median(np.array(times[num]) / np.array(times[den])))


def filterpy_kf_per_step(z: np.ndarray, h: float, repeats: int) -> float:
    """filterpy's KalmanFilter predict + update per step, the same model as ``kalman``."""
    from filterpy.kalman import KalmanFilter

    opts = trackers.DEFAULTS
    F, _, _, Q = trackers.transition(0.0, 0.0, h, opts["process_noise"])
    m0, P0 = trackers.prior(z[None], opts["prior_std"])

    def loop() -> None:
        kf = KalmanFilter(dim_x=3, dim_z=1)
        kf.x = m0[0].reshape(3, 1)
        kf.P = P0[0].copy()
        kf.F, kf.Q = F, Q
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R = np.array([[opts["meas_std"] ** 2]])
        for zk in z:
            kf.predict()
            kf.update(zk)

    return median_time(loop, repeats) / z.size


def track_fn(z: np.ndarray, h: float, n: int = 1000, **kw):
    """The whole-series kernel on z, as a function to time."""
    return lambda: trackers.track(z, h, "rls_pf", seed=3, n_particles=n, **kw)


def per_particle_step(z: np.ndarray, h: float, n: int, repeats: int, **kw) -> float:
    return median_time(track_fn(z, h, n, **kw), repeats) / (z.size * n)


def fault_series(name: str, runs: int, full: dict | None = None) -> np.ndarray:
    """The azimuth under the config's fault scenario ``name``: (runs, T), the whole path."""
    from aptrack import measure

    full = cfgmod.load(ROOT / "config" / "config.yaml") if full is None else full
    point = cfgmod.fault_point(full, name)
    point["monte_carlo"] = {**point["monte_carlo"], "runs": runs}
    scn = scenario.build(point["scenario"], cfgmod.frame_period(point))
    z = measure.measurements(scn, point)["z"]
    return np.ascontiguousarray(z[:, 0])


def fault_window(full: dict, frames: int) -> slice:
    """The ``frames`` frames the fault costs are timed on: centred on the config's blackouts
    (the one fault at a fixed time; the others act everywhere), the path's start without one."""
    h = cfgmod.frame_period(full)
    mids = [
        (f["blackout"]["start_s"] + f["blackout"]["duration_s"] / 2) / h
        for f in full["faults"]["scenarios"].values() if "blackout" in f
    ]
    lo = max(0, int(np.mean(mids)) - frames // 2) if mids else 0
    return slice(lo, lo + frames)


def fault_costs(h: float, runs: int, repeats: int, frames: int = 1000) -> dict:
    """(b) on every fault scenario of the config, ns per particle-step (R x N = 1000).

    Every scenario on the same ``frames`` frames (:func:`fault_window`), all in alternation,
    and each one's median ratio to the no-fault series (``none``) of the same repeat; the series
    are built once, before anything is timed.
    """
    full = cfgmod.load(ROOT / "config" / "config.yaml")
    window = fault_window(full, frames)
    names = list(full["faults"]["scenarios"])
    z = {name: np.ascontiguousarray(fault_series(name, runs, full)[:, window]) for name in names}
    ref = "none" if "none" in z else names[0]
    trackers.track(z[ref][:2, :20], h, "rls_pf", seed=0)  # compiled before timing
    t = paired_times({name: track_fn(z[name], h) for name in names}, repeats)
    out: dict = {"frames": [window.start, window.stop]}
    for name in names:
        out[name] = {"ns": float(np.median(t[name])) / (z[name].size * 1000) * 1e9,
                     "ratio_to_none": median_ratio(t, name, ref),
                     "missing": float(np.isnan(z[name]).mean())}
    return out


def stepping_fn(z: np.ndarray, h: float, n: int = 1000):
    """The same filter as track_fn, driven frame by frame through trackers.make."""

    def run() -> None:
        f = trackers.make("rls_pf", h, runs=z.shape[0], seed=3, n_particles=n)
        f.update(z[:, 0])
        for k in range(1, z.shape[1]):
            f.predict()
            f.update(z[:, k])
        _ = f.mean  # the last update runs when something reads the filter

    return run


def stepped_costs(z: np.ndarray, h: float, repeats: int) -> dict[str, float]:
    """(f): stepped and whole-series in alternation, ns per particle-step and their ratio."""
    t = paired_times({"whole": track_fn(z, h), "stepped": stepping_fn(z, h)}, repeats)
    unit = z.size * 1000 / 1e9
    return {"runs": z.shape[0], "whole_series_ns": float(np.median(t["whole"])) / unit,
            "stepped_ns": float(np.median(t["stepped"])) / unit,
            "whole_series_least_ns": min(t["whole"]) / unit,
            "stepped_least_ns": min(t["stepped"]) / unit,
            "ratio_stepped_over_whole": median_ratio(t, "stepped", "whole")}


def closed_loop_costs(z: np.ndarray, h: float, repeats: int) -> dict[str, float]:
    """(g): seconds per frame of rls_pf in the closed loop, open loop, and the loop alone."""
    from aptrack import loop

    truth = z.mean(axis=0)  # a smooth angle of the scenario's scale (the runs' average)
    runs, frames = z.shape
    truth_r = np.broadcast_to(truth, z.shape)

    def closed(method):
        return lambda: loop.simulate(truth_r, h, method, seed=3, n_particles=1000)

    t = paired_times(
        {"closed": closed("rls_pf"), "open": track_fn(z, h), "loop": closed(loop.ORACLE)}, repeats
    )
    return {
        "closed_s_per_frame": float(np.median(t["closed"])) / frames,
        "open_s_per_frame": float(np.median(t["open"])) / frames,
        "loop_only_s_per_frame": float(np.median(t["loop"])) / frames,
        "ratio_closed_over_open": median_ratio(t, "closed", "open"),
        "runs": runs,
    }


def airborne_costs(h: float, runs: int, frames: int, repeats: int) -> dict[str, float]:
    """(i): the closed loop of rls_pf on the config's aircraft and on the still base, two axes.

    The paper's path (both axes) for ``frames`` frames, the same runs and seed; the moving base
    includes the synthesis of its motion (:func:`aptrack.airborne.base_motion`).
    """
    from aptrack import loop

    full = cfgmod.load(ROOT / "config" / "config.yaml")
    path = scenario.build(full["scenario"], cfgmod.frame_period(full))
    az = np.broadcast_to(np.asarray(path.azimuth, float)[:frames], (runs, frames))
    el = np.broadcast_to(np.asarray(path.elevation, float)[:frames], (runs, frames))
    platform = full["airborne"]["platform"]
    spectrum = full["platforms"][platform]

    def run(base):
        return lambda: loop.simulate(az, h, "rls_pf", seed=3, elevation=el, platform=base)

    loop.simulate(az[:2, :20], h, "rls_pf", seed=3, elevation=el[:2, :20], platform=spectrum)
    t = paired_times({"still": run(None), "moving": run(spectrum)}, repeats)
    return {"runs": runs, "frames": frames, "platform": platform,
            "still_s_per_frame": float(np.median(t["still"])) / frames,
            "moving_s_per_frame": float(np.median(t["moving"])) / frames,
            "ratio_moving_over_still": median_ratio(t, "moving", "still")}


def trajectory_costs(repeats: int) -> dict:
    """(j): the report's figure per trajectory (speed.trajectory_costs), repeated, medians."""
    from aptrack import realmotion, speed

    full = cfgmod.load(ROOT / "config" / "config.yaml")
    z = {}
    for name in realmotion.names(full):
        data = realmotion.build(full, name)
        z[name] = realmotion.measurements(data, full, name)["z"]
    rows: dict[str, list[float]] = {name: [] for name in z}
    for _ in range(repeats):
        for r in speed.trajectory_costs(full, z, repeats=1):
            rows[r["trajectory"]].append(r["ns_per_particle_step"])
    ref = next(iter(rows))
    return {name: {"ns": float(np.median(v)), "least_ns": min(v),
                   "ratio_to_first": float(np.median(np.array(v) / np.array(rows[ref])))}
            for name, v in rows.items()} | {"first": ref}


def fit_line(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    c1, c0 = np.polyfit(x, y, 1)
    return float(c0), float(c1)


def memory_at(T: int) -> dict[str, float]:
    """Peak memory of one run at N = 1000, in a fresh process (RSS is per process)."""
    code = f"""
import json, resource, tracemalloc, numpy as np, sys
sys.path.insert(0, {str(ROOT / "benchmarks")!r})
from bench_trackers import long_series
from aptrack import trackers
z, h = long_series({T}, 1)
trackers.track(z[:, :50], h, "rls_pf", seed=0)  # compile / load the cache first
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
res = trackers.track(z, h, "rls_pf", seed=0)
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = res.predicted.nbytes + res.filtered.nbytes + res.params.nbytes
print(json.dumps({{"T": {T}, "outputs_MB": out / 1e6, "tracemalloc_peak_MB": peak / 1e6,
                  "rss_growth_MB": (after - before) / 1e3, "input_MB": z.nbytes / 1e6}}))
"""
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


#: Seconds a compile-cost subprocess may take before it is stopped and reported as such.
COMPILE_TIMEOUT_S = 300


def compile_cost() -> dict[str, float]:
    """CPU seconds to import aptrack and track 50 steps: cold (empty numba cache) and warm.

    Each in a fresh process (its own CPU time, interpreter start included) under
    ``COMPILE_TIMEOUT_S``; a process that overruns counts as NaN and is named in ``timed_out``.
    """
    code = """
import time
import numpy as np
from aptrack import trackers
z = np.zeros((1, 50))
trackers.track(z, 0.02, "rls_pf", seed=0, n_particles=100)
print(time.process_time())
"""
    out: dict = {"timed_out": []}

    def cpu(name: str, src: str, env: dict | None = None) -> float:
        try:
            done = subprocess.run([sys.executable, "-c", src], env=env, capture_output=True,
                                  text=True, timeout=COMPILE_TIMEOUT_S, check=True)
        except subprocess.TimeoutExpired:
            out["timed_out"].append(name)
            return float("nan")
        return float(done.stdout.strip().splitlines()[-1])

    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out["cold_s"] = cpu("cold", code, env)
        out["warm_s"] = cpu("warm", code, env)
    out["kalman_only_s"] = cpu(
        "kalman", code.replace('"rls_pf", seed=0, n_particles=100', '"kalman"')
    )
    return out


#: Goal of the batched Kalman-family trackers, us per run-step over 100 runs.
BATCHED_GOAL_US = 5.0
#: Particle-steps per batched timing of a numpy particle filter in (h) (about 3 s each), on
#: runs of an eighth of the steps.
PF_WORK = 4_000_000


def baseline_costs(repeats: int, runs: int) -> dict:
    """(h): us per step of every non-PF estimator on one series and batched, beside filterpy's.

    A numpy particle filter (joint_pf, ~600 us per step at N = 1000) is timed on fewer steps and
    runs, about ``PF_WORK`` particle-steps: the full batch would take minutes per repeat.
    """
    from aptrack import baselines

    z, h = series(2000, runs)
    out = {"runs": runs, "steps": z.shape[1], "trackers": {}}
    for method in trackers.ESTIMATORS:
        if method == "rls_pf":
            continue
        n = int(trackers.DEFAULTS["n_particles"]) if method == "joint_pf" else 1
        steps = int(min(z.shape[1], max(50, PF_WORK // (8 * n))))
        rows = int(min(runs, max(1, PF_WORK // (n * steps))))
        zs = z[:rows, :steps]
        trackers.track(z[:2, :50], h, method)  # first call: imports, caches
        single = median_time(lambda m=method, zs=zs: trackers.track(zs[0], h, m), repeats)
        batched = median_time(lambda m=method, zs=zs: trackers.track(zs, h, m), repeats)
        out["trackers"][method] = {
            "steps": steps,
            "runs": rows,
            "us_per_step_single": single / steps * 1e6,
            "us_per_run_step_batched": batched / zs.size * 1e6,
        }
    fp = baselines.filterpy_step_costs(h, steps=z.shape[1], repeats=repeats)
    out["filterpy_us_per_step"] = {k: v * 1e6 for k, v in fp.items()}
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    parser.add_argument("--baselines", action="store_true", help="only (h), the baselines")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    if args.baselines:
        f = baseline_costs(repeats, 20 if args.quick else 100)
        report_baselines(f)
        return {"h": f}
    results: dict = {"machine": platform.processor() or platform.machine(), "repeats": repeats,
                     "clock": "process_time", "load_average": list(os.getloadavg())}
    sections: dict[str, float] = {}
    wall0 = time.perf_counter()
    mark = [wall0]

    def done(key: str) -> None:
        now = time.perf_counter()
        sections[key] = now - mark[0]
        mark[0] = now
        # Progress as it goes, so that a run stopped by a time limit shows where it was.
        print(f"[{key} done in {sections[key]:.0f} s]", file=sys.stderr, flush=True)

    # Warm up: compile (or load) the kernels before anything is timed (the whole-series one, the
    # stepping ones and the closed loop's, each compiled on first use after a source edit).
    z1, h = series(2000, 1)
    trackers.track(z1[:, :50], h, "rls_pf", seed=0)
    stepping_fn(z1[:, :50], h, 100)()
    closed_loop_costs(z1[:, :50], h, 1)
    done("warm-up")

    # (a) one series, per step.
    kf = filterpy_kf_per_step(z1[0], h, repeats)
    pf = per_particle_step(z1, h, 1000, repeats) * 1000
    results["a"] = {"filterpy_kf_us_per_step": kf * 1e6, "rls_pf_us_per_step": pf * 1e6,
                    "ratio_rls_pf_over_filterpy": pf / kf}
    done("a")

    # (b) batched, R = 100 x N = 1000.
    runs = 20 if args.quick else 100
    few = max(1, repeats // 2 + 1)
    zb, _ = series(2000, runs)
    t = paired_times({"numba": track_fn(zb, h), "numpy": track_fn(zb[:10], h, engine="numpy")},
                     1 if args.quick else 2)
    # The figure with a goal on more timings than its slow reference (see the docstring).
    more = [clock_of(track_fn(zb, h)) for _ in range(max(0, repeats - len(t["numba"])))]
    fast = float(np.median(t["numba"] + more)) / (zb.size * 1000)
    least = min(t["numba"] + more) / (zb.size * 1000)
    ref = float(np.median(t["numpy"])) / (zb[:10].size * 1000)
    results["b"] = {"runs": runs, "numba_ns": fast * 1e9, "numba_least_ns": least * 1e9,
                    "numpy_reference_ns": ref * 1e9,
                    "speedup": ref / fast}
    done("b")
    results["b"]["faults"] = fault_costs(h, runs, repeats)
    done("b faults")
    results["f"] = stepped_costs(zb, h, repeats)
    done("f")
    results["g"] = closed_loop_costs(zb, h, few)
    done("g")
    results["i"] = airborne_costs(h, runs, 200 if args.quick else 500, few)
    done("i")
    results["j"] = trajectory_costs(repeats)
    done("j")

    # (c) scaling in N and in T.
    Ns = [100, 1000, 10000]
    zc, _ = series(2000, 1 if args.quick else 2)
    costN = [per_particle_step(zc, h, n, repeats) * n * zc.size for n in Ns]
    c0, c1 = fit_line(np.array(Ns, float), np.array(costN))
    Ts = [1000, 10000, 100000]
    costT = []
    for T in Ts:
        zt, _ = long_series(T, 1)
        costT.append(per_particle_step(zt, h, 1000, repeats if T < 100000 else 1) * 1000 * T)
    d0, d1 = fit_line(np.array(Ts, float), np.array(costT))
    results["c"] = {
        "N": Ns,
        "seconds_N": costN,
        "ns_per_particle_step_N": [c / (n * zc.size) * 1e9 for c, n in zip(costN, Ns, strict=True)],
        "fit_N": {"c0_s": c0, "c1_s_per_particle": c1},
        "T": Ts,
        "seconds_T": costT,
        "ns_per_particle_step_T": [c / (t * 1000) * 1e9 for c, t in zip(costT, Ts, strict=True)],
        "fit_T": {"c0_s": d0, "c1_s_per_step": d1},
    }
    for key, xs, ys in (("N", Ns, costN), ("T", Ts, costT)):
        unit = [y / x for x, y in zip(xs, ys, strict=True)]
        # Per-unit cost relative to the largest size, from 1000 up (flat within 20% is the goal).
        results["c"][f"per_unit_rel_{key}"] = [u / unit[-1] for u in unit]
        exponent = np.polyfit(np.log(xs), np.log(ys), 1)[0]
        results["c"][f"loglog_exponent_{key}"] = float(exponent)
    done("c")

    # (d) memory, (e) compile cost, (h) the other trackers.
    results["d"] = memory_at(100_000)
    results["d_small"] = memory_at(1_000)
    done("d")
    results["e"] = compile_cost()
    done("e")
    results["h"] = baseline_costs(repeats, runs)
    done("h")
    results["sections_s"] = sections
    results["total_s"] = time.perf_counter() - wall0
    report(results)
    out = ROOT / "logs" / "benchmarks" / "trackers.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    return results


def report(r: dict) -> None:
    a, b, c, d, e = r["a"], r["b"], r["c"], r["d"], r["e"]
    print(f"(a) one series, N = 1000: rls_pf {a['rls_pf_us_per_step']:.1f} us/step, filterpy "
          f"KalmanFilter {a['filterpy_kf_us_per_step']:.1f} us/step: ratio "
          f"{a['ratio_rls_pf_over_filterpy']:.2f} (goal <= 1.0)")
    print(f"(b) batched R = {b['runs']} x N = 1000: {b['numba_ns']:.2f} ns/particle-step (least "
          f"{b['numba_least_ns']:.2f}; goal <= 10); numpy reference "
          f"{b['numpy_reference_ns']:.1f}: {b['speedup']:.1f}x")
    fl = {k: v for k, v in b["faults"].items() if k != "frames"}
    faults = ", ".join(f"{k} {v['ns']:.2f} ({v['ratio_to_none']:.2f})" for k, v in fl.items())
    print(f"    on the fault scenarios, frames {b['faults']['frames']}, ns/particle-step (goal "
          f"<= 10) and the ratio to the no-fault series in alternation: {faults}")
    for key, unit in (("N", "particles"), ("T", "steps")):
        sizes = c[key]
        ns = c[f"ns_per_particle_step_{key}"]
        rel = c[f"per_unit_rel_{key}"]
        rows = ", ".join(
            f"{s}: {v:.2f} ns ({q:.2f})" for s, v, q in zip(sizes, ns, rel, strict=True)
        )
        fit = c[f"fit_{key}"]
        c0, c1 = fit["c0_s"], next(v for k, v in fit.items() if k.startswith("c1"))
        print(f"(c) in {unit}: {rows}; fit c0 = {c0 * 1e3:.2f} ms, c1 = {c1 * 1e9:.1f} ns per "
              f"unit; log-log slope {c[f'loglog_exponent_{key}']:.3f}")
    print(f"(d) T = {d['T']}: outputs {d['outputs_MB']:.1f} MB, input {d['input_MB']:.1f} MB, "
          f"tracemalloc peak {d['tracemalloc_peak_MB']:.1f} MB, RSS growth "
          f"{d['rss_growth_MB']:.1f} MB (T = 1000: peak "
          f"{r['d_small']['tracemalloc_peak_MB']:.2f} MB)")
    late = f" (timed out after {COMPILE_TIMEOUT_S} s: {e['timed_out']})" if e["timed_out"] else ""
    print(f"(e) import + first rls_pf call, CPU s: cold cache {e['cold_s']:.1f}, warm cache "
          f"{e['warm_s']:.2f} (import + kalman only: {e['kalman_only_s']:.2f}){late}")
    f = r["f"]
    print(f"(f) R = {f['runs']} x N = 1000 stepped frame by frame: {f['stepped_ns']:.2f} "
          f"ns/particle-step against {f['whole_series_ns']:.2f} whole-series (least "
          f"{f['stepped_least_ns']:.2f} and {f['whole_series_least_ns']:.2f}): ratio "
          f"{f['ratio_stepped_over_whole']:.3f} (goal <= 10 ns for both)")
    g = r["g"]
    print(f"(g) closed loop, R = {g['runs']} x N = 1000, one axis: rls_pf "
          f"{g['closed_s_per_frame'] * 1e3:.2f} ms/frame in the loop against "
          f"{g['open_s_per_frame'] * 1e3:.2f} ms open: ratio {g['ratio_closed_over_open']:.2f} "
          f"(goal <= 1.3); the loop alone (oracle) {g['loop_only_s_per_frame'] * 1e6:.0f} us/frame")
    i = r["i"]
    print(f"(i) airborne loop ({i['platform']}), R = {i['runs']} x 2 axes, rls_pf: "
          f"{i['moving_s_per_frame'] * 1e3:.2f} ms/frame against {i['still_s_per_frame'] * 1e3:.2f}"
          f" still: ratio {i['ratio_moving_over_still']:.3f} (goal <= 1.3)")
    j = {k: v for k, v in r["j"].items() if k != "first"}
    rows = ", ".join(
        f"{k} {v['ns']:.2f} (least {v['least_ns']:.2f}; {v['ratio_to_first']:.2f})"
        for k, v in j.items()
    )
    print(f"(j) the PF on each trajectory (the report's figure), ns/particle-step (goal <= 10; "
          f"the least of the repeats; the ratio to {r['j']['first']}): {rows}")
    report_baselines(r["h"])
    secs = ", ".join(f"{k} {v:.0f}" for k, v in r["sections_s"].items())
    print(f"sections, wall s: {secs}; total {r['total_s']:.0f} s, load average at the start "
          f"{r['load_average'][0]:.1f}")


def report_baselines(f: dict) -> None:
    fp = f["filterpy_us_per_step"]
    print(f"(h) one series ({f['steps']} steps) and batched over {f['runs']} runs; filterpy "
          f"in the same run: KalmanFilter {fp['KalmanFilter']:.1f}, 2-mode IMMEstimator "
          f"{fp['IMMEstimator']:.1f}, GHKFilter {fp['GHKFilter']:.1f} us/step")
    for method, c in f["trackers"].items():
        # ghk (fixed gains) and joint_pf (a particle filter) are outside the Kalman family's goal.
        ok = "" if method in ("ghk", "joint_pf") else (
            " (goal <= 5)" if c["us_per_run_step_batched"] <= BATCHED_GOAL_US else " (ABOVE 5)"
        )
        full = (c["steps"], c["runs"]) == (f["steps"], f["runs"])
        size = "" if full else f" ({c['runs']} runs x {c['steps']} steps)"
        print(f"    {method:8s} {c['us_per_step_single']:7.1f} us/step single, "
              f"{c['us_per_run_step_batched']:6.2f} us/run-step batched{ok}{size}")


if __name__ == "__main__":
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    main()
