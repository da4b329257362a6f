"""The command line the Snakefile calls: ``python -m aptrack <stage> --config FILE ...``.

Every subcommand validates the whole config first, so a bad value stops the run with one line
``config error: <key>: <problem>`` and exit status 2 before anything is written. Outputs are
written to a temporary name and renamed into place, so an interrupted stage leaves no partial
file behind.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import config as config_mod
from .store import atomic_path

#: The long stages run their Monte Carlo runs in up to this many batches, logging a line after
#: each (the numbers are those of one batch: each run keeps its own seed) ...
PROGRESS_CHUNKS = 10
#: ... of at least this many series each: the stepped trackers pay tens of microseconds of numpy
#: overhead per frame whatever the batch, so small batches would multiply a job's cost.
MIN_BATCH_SERIES = 100


def _chunks(z) -> int:
    """How many batches a job's (runs, ...) measurements go through the tracker in."""
    series = math.prod(z.shape[:-1])
    return max(1, min(PROGRESS_CHUNKS, series // MIN_BATCH_SERIES, z.shape[0]))


def _progress(line: str) -> None:
    print(line, flush=True)


def _cmd_validate(args: argparse.Namespace, cfg: dict) -> None:
    config_mod.validate(cfg)  # always: even where the workflow's stamp let load() skip it
    print(f"{args.config}: valid (sha256 {config_mod.config_hash(cfg)[:12]})")


def _cmd_scenario(args: argparse.Namespace, cfg: dict) -> None:
    from . import scenario

    scn = scenario.build(cfg["scenario"], config_mod.frame_period(cfg))
    with atomic_path(args.out) as tmp:
        scenario.save(scn, tmp)


def _wall_trajectory(cfg: dict, path: str | None = None):
    """The paper's wall path as a trajectory: read from ``path`` (the scenario's CSV) or built.

    Every stage after the scenario's takes a :class:`aptrack.trajectory.Trajectory`; the wall
    path is converted here, in one place, by :func:`aptrack.trajectory.from_scenario`.
    """
    from . import scenario, trajectory

    if path is None:
        scn = scenario.build(cfg["scenario"], config_mod.frame_period(cfg))
    else:
        scn = scenario.load(path, cfg["scenario"])
    return trajectory.from_scenario(scn)


def _read_trajectory(cfg: dict, path: str):
    """A trajectory stage's file as a trajectory: the wall's scenario CSV or a trajectory .npz.

    The stages that mark segments (Fig. 4, the join responses) read the marks from here, so
    they work for any trajectory whose source marks segments, not only the wall's config.
    """
    if Path(path).suffix == ".csv":
        return _wall_trajectory(cfg, path)
    from . import store, trajectory

    return trajectory.from_arrays(store.load_npz(path))


def _cmd_measure(args: argparse.Namespace, cfg: dict) -> None:
    from . import measure, store

    traj = _wall_trajectory(cfg, args.scenario)
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **measure.measurements(traj, cfg))


def _cmd_tune(args: argparse.Namespace, cfg: dict) -> None:
    from . import experiment, measure, store

    traj = _wall_trajectory(cfg, args.scenario)
    rows = experiment.tune(cfg, measure.measurements(traj, cfg, held_out=True))
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, rows)


def _cmd_track(args: argparse.Namespace, cfg: dict) -> None:
    import time

    import numpy as np

    from . import experiment, store

    data = store.load_npz(args.measurements)
    start = time.process_time()
    method, res = experiment.run_variant(
        cfg, args.variant, data["z"], args.tuning, chunks=_chunks(data["z"]), progress=_progress
    )
    cpu = time.process_time() - start
    out = {"predicted": res.predicted, "filtered": res.filtered.astype(np.float32)}
    if res.params is not None:
        out["params"] = res.params.astype(np.float32)
    for key, value in res.info.items():
        out[f"info_{key}"] = np.asarray(value)
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **out)
    series = int(np.prod(data["z"].shape[:-1]))
    steps = series * data["z"].shape[-1]
    # Timings go to the log, never into data/: the data must be byte-identical between runs.
    print(
        f"{args.variant} ({method}): {series} series x {data['z'].shape[-1]} steps, "
        f"{cpu:.2f} s CPU, {1e6 * cpu / steps:.2f} us per series-step"
    )


def _fig4_bands(per_run: dict, errors: dict) -> dict:
    """Fig. 4's error bands of the paper's pair on both axes (evaluate.error_bands)."""
    import numpy as np

    from . import evaluate

    bands = {}
    for variant in ("rls_pf", "kalman"):
        for axis in ("azimuth", "elevation"):
            rmse = per_run[variant][axis]["rmse"]
            for key, value in evaluate.error_bands(errors[variant][axis], rmse).items():
                bands[f"{variant}_{axis}_{key}"] = np.asarray(value)
    return bands


def _cmd_metrics(args: argparse.Namespace, cfg: dict) -> None:

    from . import evaluate, experiment, report, store

    data = store.load_npz(args.measurements)
    t, truth = data["t"], data["truth"]
    predictions = {Path(p).stem: store.load_npz(p)["predicted"] for p in args.tracks}
    per_run, errors = experiment.evaluate(truth, t, predictions, cfg)
    bands = _fig4_bands(per_run, errors)
    summary = evaluate.summarise(per_run, cfg)
    ratio_rows = experiment.ratio_rows(per_run, cfg, cfg["metrics"]["ratios"])
    tab1 = evaluate.tab1_rows(summary, report.paper_tab1(), cfg["metrics"]["tab1_axis"])
    runs = {
        f"{v}__{axis}__{ind}": vals
        for v, axes in per_run.items()
        for axis, inds in axes.items()
        for ind, vals in inds.items()
    }
    outputs = {
        args.indicators: lambda p: store.save_csv(p, summary),
        args.tab1: lambda p: store.save_csv(p, tab1),
        args.ratios: lambda p: store.save_csv(p, ratio_rows),
        args.runs: lambda p: store.save_npz(p, **runs),
        args.fig4_data: lambda p: store.save_npz(p, t=t, **bands),
    }
    for path, write in outputs.items():
        with atomic_path(path) as tmp:
            write(tmp)


def _point_data(cfg: dict, sweep: str, point: int) -> tuple[dict, dict]:
    """A sweep point's config and its measurements (regenerated: cheap and deterministic)."""
    from . import measure

    pcfg = config_mod.sweep_point(cfg, sweep, point)
    return pcfg, measure.measurements(_wall_trajectory(pcfg), pcfg)


def _fault_data(cfg: dict, fault: str) -> tuple[dict, dict]:
    """A fault scenario's config and its faulty measurements (regenerated, as a sweep point's)."""
    from . import measure

    if fault not in cfg["faults"]["scenarios"]:
        raise config_mod.ConfigError(
            "faults.scenarios",
            f"no fault scenario named {fault!r}; defined: {sorted(cfg['faults']['scenarios'])}",
        )
    pcfg = config_mod.fault_point(cfg, fault)
    return pcfg, measure.measurements(_wall_trajectory(pcfg), pcfg)


def _cmd_sweep_track(args: argparse.Namespace, cfg: dict) -> None:
    from . import store

    if args.fault is not None:
        pcfg, data = _fault_data(cfg, args.fault)
    elif args.sweep is not None and args.point is not None:
        pcfg, data = _point_data(cfg, args.sweep, args.point)
    else:
        raise SystemExit("aptrack sweep-track: give --sweep and --point, or --fault")
    from . import experiment

    _, res = experiment.run_variant(
        pcfg, args.variant, data["z"], chunks=_chunks(data["z"]), progress=_progress
    )
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, predicted=res.predicted)


def _track_args(specs: list[str]) -> dict:
    """``variant=path`` arguments to ``{variant: predicted}``."""
    from . import store

    return {v: store.load_npz(p)["predicted"] for v, p in (s.split("=", 1) for s in specs)}


def _cmd_sweep(args: argparse.Namespace, cfg: dict) -> None:
    import json

    from . import evaluate, experiment, store

    pcfg, data = _point_data(cfg, args.sweep, args.point)
    extra = {
        "sweep": args.sweep,
        "point": args.point,
        "setting": json.dumps(cfg["sweeps"]["points"][args.sweep][args.point], sort_keys=True),
    }
    per_run, _ = experiment.evaluate(data["truth"], data["t"], _track_args(args.tracks), pcfg)
    rows = evaluate.summarise(per_run, pcfg, extra)
    first, *rest = cfg["sweeps"]["variants"]
    ratio_rows = experiment.ratio_rows(per_run, pcfg, [(o, first) for o in rest], extra)
    with atomic_path(args.indicators) as tmp:
        store.save_csv(tmp, rows)
    with atomic_path(args.ratios) as tmp:
        store.save_csv(tmp, ratio_rows)


def _cmd_fault(args: argparse.Namespace, cfg: dict) -> None:
    import json

    import numpy as np

    from . import evaluate, experiment, measure, store

    pcfg, data = _fault_data(cfg, args.fault)
    faults = cfg["faults"]["scenarios"][args.fault]
    extra = {
        "sweep": "faults",
        "point": list(cfg["faults"]["scenarios"]).index(args.fault),
        "setting": json.dumps({"measurement.faults": faults}, sort_keys=True),
    }
    t, truth = data["t"], data["truth"]
    gap = measure.gap_end(pcfg, t)
    predictions = _track_args(args.tracks)
    for variant, predicted in predictions.items():
        bad = int(np.count_nonzero(~np.isfinite(predicted)))
        # The log says it; the indicators carry it (NaN propagates into margin and RMSE).
        print(f"{args.fault} / {variant}: {bad} non-finite predictions of {predicted.size}")
    per_run, _ = experiment.evaluate(truth, t, predictions, pcfg, gap)
    indicators = evaluate.INDICATORS + (evaluate.REACQUISITION if gap is not None else ())
    rows = evaluate.summarise(per_run, pcfg, extra, indicators)
    ratio_rows = experiment.ratio_rows(per_run, pcfg, cfg["faults"]["ratios"], extra)
    with atomic_path(args.indicators) as tmp:
        store.save_csv(tmp, rows)
    with atomic_path(args.ratios) as tmp:
        store.save_csv(tmp, ratio_rows)


def _cmd_collect(args: argparse.Namespace, cfg: dict) -> None:
    import json

    from . import store

    for main, parts, out in (
        (args.main_indicators, args.sweep_indicators, args.indicators),
        (args.main_ratios, args.sweep_ratios, args.ratios),
    ):
        rows = [{"sweep": "main", "point": 0, "setting": "{}", **r} for r in store.read_csv(main)]
        for path in parts:
            rows += store.read_csv(path)
        # One column per swept setting, blank where a row does not override it.
        keys = sorted({k for r in rows for k in json.loads(r["setting"])})
        for r in rows:
            setting = json.loads(r["setting"])
            for k in keys:
                r[k] = json.dumps(setting[k]) if k in setting else ""
        with atomic_path(out) as tmp:
            store.save_csv(tmp, rows, [*rows[0].keys()])


def _cmd_closed(args: argparse.Namespace, cfg: dict) -> None:
    import time

    from . import experiment, store

    data = store.load_npz(args.measurements)
    start = time.process_time()
    res = experiment.run_closed(cfg, args.variant, data, args.tuning)
    cpu = time.process_time() - start
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, pointing=res.pointing, visible=res.visible)
    frames = data["z"].shape[-1]
    # Timings go to the log, never into data/.
    print(
        f"{args.variant} closed loop: {data['z'].shape[0]} runs x 2 axes x {frames} frames, "
        f"{cpu:.2f} s CPU ({1e6 * cpu / frames:.1f} us per frame; tracker "
        f"{res.seconds.get('tracker', float('nan')):.2f} s, loop "
        f"{res.seconds.get('loop', float('nan')):.2f} s wall)"
    )


def _cmd_closed_metrics(args: argparse.Namespace, cfg: dict) -> None:

    from . import evaluate, experiment, report, store

    data = store.load_npz(args.measurements)
    t, truth = data["t"], data["truth"]
    pointing = {Path(p).stem: store.load_npz(p)["pointing"] for p in args.tracks}
    per_run, errors = experiment.evaluate(truth, t, pointing, cfg)
    summary = evaluate.summarise(per_run, cfg)
    pairs = [p for p in cfg["metrics"]["ratios"] if all(v in per_run for v in p)]
    pairs += [(v, "oracle") for v in per_run if v != "oracle" and "oracle" in per_run]
    ratio_rows = experiment.ratio_rows(per_run, cfg, pairs)
    tab1 = evaluate.tab1_rows(summary, report.paper_tab1(), cfg["metrics"]["tab1_axis"])
    bands = _fig4_bands(per_run, errors)
    outputs = {
        args.indicators: lambda p: store.save_csv(p, summary),
        args.ratios: lambda p: store.save_csv(p, ratio_rows),
        args.tab1: lambda p: store.save_csv(p, tab1),
        args.fig4_data: lambda p: store.save_npz(p, t=t, **bands),
    }
    if args.choices:
        from . import metric_choices

        if args.trajectory is None:
            raise SystemExit("closed-metrics: --choices needs --trajectory (its segment joins)")
        marks = _read_trajectory(cfg, args.trajectory).segment_starts
        if marks is None:
            raise SystemExit(f"{args.trajectory}: no segment marks, so no join responses")
        starts = list(marks)
        choices = metric_choices.rows(truth, t, pointing, cfg, starts)
        outputs[args.choices] = lambda p: store.save_csv(p, choices)
    for path, write in outputs.items():
        with atomic_path(path) as tmp:
            write(tmp)


def _cmd_closed_sweep(args: argparse.Namespace, cfg: dict) -> None:
    import json

    from . import evaluate, experiment, measure, store

    pcfg = config_mod.loop_sweep_point(cfg, args.sweep, args.point)
    data = measure.measurements(_wall_trajectory(pcfg), pcfg)
    extra = {
        "sweep": f"loop_{args.sweep}",
        "point": args.point,
        "setting": json.dumps(cfg["loop"]["sweeps"][args.sweep][args.point], sort_keys=True),
    }
    variants = cfg["loop"]["sweep_variants"]
    pointing = {v: experiment.run_closed(pcfg, v, data).pointing for v in variants}
    per_run, _ = experiment.evaluate(data["truth"], data["t"], pointing, pcfg)
    rows = evaluate.summarise(per_run, pcfg, extra)
    first, *rest = variants
    ratio_rows = experiment.ratio_rows(per_run, pcfg, [(o, first) for o in rest], extra)
    with atomic_path(args.indicators) as tmp:
        store.save_csv(tmp, rows)
    with atomic_path(args.ratios) as tmp:
        store.save_csv(tmp, ratio_rows)


def _cmd_airborne(args: argparse.Namespace, cfg: dict) -> None:
    import json

    from . import airborne_study, store

    sweep = None if args.sweep == "main" else args.sweep
    pcfg = airborne_study.point_config(cfg, sweep, args.point)
    data = store.load_npz(args.measurements)
    still = None
    if sweep is None:  # the main point pairs with Tab. 1's closed loop itself
        still = {Path(p).stem: store.load_npz(p)["pointing"] for p in args.still}
    pointing = airborne_study.run(pcfg, data, still, args.tuning)
    setting = {} if sweep is None else cfg["airborne"]["sweeps"][sweep][args.point]
    extra = {
        "sweep": args.sweep,
        "point": args.point,
        "setting": json.dumps(setting, sort_keys=True),
    }
    ind_rows, ratio_rows = airborne_study.rows(pcfg, data, pointing, extra)
    rejection = [{**extra, **r} for r in airborne_study.rejection(pcfg)]
    los = [{**extra, **r} for r in airborne_study.los_rms_rows(pcfg, data["t"].size)]
    outputs = (
        (args.indicators, ind_rows),
        (args.ratios, ratio_rows),
        (args.rejection, rejection + los),
    )
    for path, rows in outputs:
        columns = list(dict.fromkeys(k for r in rows for k in r))
        with atomic_path(path) as tmp:
            store.save_csv(tmp, [{c: r.get(c, "") for c in columns} for r in rows], columns)


def _cmd_airborne_handover(args: argparse.Namespace, cfg: dict) -> None:
    from . import airborne_study, store

    data = store.load_npz(args.measurements)
    rows = airborne_study.run_handover(cfg, data, args.tuning)
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, rows)
    matrix = airborne_study.run_matrix(cfg, data, args.tuning)
    with atomic_path(args.matrix) as tmp:  # no airborne.matrix: a header-only file
        store.save_csv(tmp, matrix, None if matrix else ["case", "condition", "tracker"])


def _cmd_airborne_figure(args: argparse.Namespace, cfg: dict) -> None:
    from . import airborne_plots, store

    rows = [r for p in args.indicators for r in store.read_csv(p)]
    fig = airborne_plots.link_figure(rows, cfg)
    _save_figure(fig, args.out, cfg)


def _cmd_tab1(args: argparse.Namespace, cfg: dict) -> None:
    from . import store

    rows = [{"loop": "open", **r} for r in store.read_csv(args.open)]
    rows += [{"loop": "closed", **r} for r in store.read_csv(args.closed)]
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, rows)


def _cmd_fig4(args: argparse.Namespace, cfg: dict) -> None:
    from . import plots, store

    bands = store.load_npz(args.data)
    starts = _read_trajectory(cfg, args.trajectory).segment_starts
    fig = plots.fig4_tracking_error(bands, starts, cfg["metrics"]["fov_mrad"] * 1e-3)
    _save_figure(fig, args.out, cfg)


def _save_figure(fig, out: str, cfg: dict) -> None:
    from . import plots

    stem = Path(out).with_suffix("")
    tmp_stem = stem.with_name(f".{stem.name}.tmp")
    for tmp in plots.save(fig, tmp_stem, dpi=cfg["figures"]["dpi"]):
        os.replace(tmp, stem.with_suffix(tmp.suffix))


def _cmd_fig3(args: argparse.Namespace, cfg: dict) -> None:
    from . import plots, scenario

    # Fig. 3 is the wall source's own figure: it draws the spot on the wall, so it reads the
    # scenario itself, not the trajectory (the angles) the other stages take.
    scn = scenario.load(args.scenario, cfg["scenario"])
    _save_figure(plots.fig3_trajectory(scn), args.out, cfg)


def _write_json(path: str | Path, data: Mapping[str, Any]) -> None:
    """``data`` as JSON (:func:`aptrack.store.save_json`), written atomically."""
    from . import store

    with atomic_path(path) as tmp:
        store.save_json(tmp, data)


def _cmd_servo(args: argparse.Namespace, cfg: dict) -> None:
    """The closed loop's servo: its summary (JSON), block diagram and Bode/step figure."""
    from . import experiment, loop, loop_plots

    opts = experiment.loop_options(cfg)
    h = config_mod.frame_period(cfg)
    _save_figure(loop_plots.block_diagram(**opts), args.diagram, cfg)
    _save_figure(loop_plots.bode_and_step(h, **opts), args.response, cfg)
    _write_json(args.out, loop.servo_summary(h, **opts))


def _cmd_identified(args: argparse.Namespace, cfg: dict) -> None:
    """The identified (a, b) of the open-loop PF as a figure, and the raw-sample LS bias."""
    from . import evaluate, plots, store

    meas = store.load_npz(args.measurements)
    params = store.load_npz(args.track)["params"].astype(float)
    traj = _wall_trajectory(cfg, args.scenario)
    fig = plots.fig_identification(meas["t"], evaluate.identified_bands(params),
                                   traj.segment_starts, cfg["trackers"]["a_bounds"])
    _save_figure(fig, args.figure, cfg)
    _write_json(args.out, evaluate.errors_in_variables(meas["z"], meas["truth"],
                                                       config_mod.frame_period(cfg)))


def _cmd_cost(args: argparse.Namespace, cfg: dict) -> None:
    """The cost per step of every variant, filterpy's filters and the PF on each trajectory.

    Timings are not data: they go to the report's own folder, never under data/.
    """
    from . import baselines, speed, store

    size = cfg["cost"]
    out: dict[str, Any] = {
        "trackers": speed.cost_table(cfg, list(cfg["variants"]), steps=size["steps"],
                                     batch=size["batch"]),
        "filterpy": baselines.filterpy_step_costs(
            config_mod.frame_period(cfg), steps=size["steps"]
        ),
    }
    # The folder of each trajectory's measurements names it; no trajectory: an empty argument.
    paths = [p for p in args.trajectories if p]
    if paths:
        out["trajectories"] = speed.trajectory_costs(
            cfg, {Path(p).parent.name: store.load_npz(p)["z"] for p in paths},
            steps=size["trajectory_steps"], runs=size["trajectory_runs"],
        )
    _write_json(args.out, out)


def _cmd_baseline_ratios(args: argparse.Namespace, cfg: dict) -> None:
    from . import evaluate, store

    per_run = evaluate.per_run_from_npz(store.load_npz(args.runs))
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, evaluate.ratios_against(per_run, cfg))


def _baselines_section(cfg: dict) -> None:
    if "baselines" not in cfg:
        raise config_mod.ConfigError("baselines", "the config has no such section")


def _cmd_baseline_sweep(args: argparse.Namespace, cfg: dict) -> None:
    from . import baselines, evaluate, store

    _baselines_section(cfg)
    known = evaluate.per_run_from_npz(store.load_npz(args.runs))
    rows = baselines.sweep(cfg, store.load_npz(args.measurements), known=known, progress=_progress)
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, rows)


def _cmd_baseline_sweep_figure(args: argparse.Namespace, cfg: dict) -> None:
    from . import plots_baselines, store

    fig = plots_baselines.sweep_figure(
        store.read_csv(args.sweep), level=cfg["metrics"]["ci_level"]
    )
    _save_figure(fig, args.out, cfg)


def _cmd_forest(args: argparse.Namespace, cfg: dict) -> None:
    from . import forests, report

    paths = {"open": args.open, "closed": args.closed, "sweeps": args.sweeps,
             "baselines": args.baselines, "trajectories": args.trajectories,
             "trajectories_closed": args.trajectories_closed}
    missing = [r for r in forests.KINDS[args.kind]["inputs"] if not paths[r]]
    if missing:
        raise config_mod.ConfigError(f"forest {args.kind}: give --{missing[0]}")
    _save_figure(forests.figure(args.kind, paths, cfg, report.paper_tab1()), args.out, cfg)


def _cmd_compile(args: argparse.Namespace, cfg: dict) -> None:
    """Compile the numba kernels into their cache with one small run of each path.

    The pipeline runs this once before the stages that use the kernels, so that parallel jobs
    (a cluster's first wave) load the cache instead of each compiling the same code at once.
    """
    import time

    import numpy as np

    from . import trackers

    start = time.perf_counter()
    h, z = 0.02, 1e-3 * np.sin(np.linspace(0.0, 1.0, 40))[None].repeat(2, 0)
    for likelihood in trackers.LIKELIHOODS:
        opts = {"n_particles": 16, "likelihood": likelihood}
        trackers.track(z, h, "rls_pf", seed=0, **opts)  # the whole-series kernel
        pf = trackers.make("rls_pf", h, runs=2, seed=0, **opts)  # the per-step kernels
        pf.update(z[:, 0])
        for k in range(1, 5):
            pf.predict()
            pf.update(z[:, k])
    with atomic_path(args.out) as tmp:  # a fixed marker: the data stay byte-identical
        tmp.write_text("module,state\naptrack.fastpf,compiled into numba's cache\n")
    print(f"compiled (or loaded) the kernels in {time.perf_counter() - start:.1f} s")


def _cmd_report(args: argparse.Namespace, cfg: dict) -> None:
    from . import report

    report.render(args.notebook, args.out, config_path=args.config, ipynb=args.ipynb)


def _cmd_trajectory(args: argparse.Namespace, cfg: dict) -> None:
    from . import realmotion, store

    data = realmotion.build(cfg, args.name)
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **data)


def _cmd_trajectory_measure(args: argparse.Namespace, cfg: dict) -> None:
    from . import realmotion, store

    data = store.load_npz(args.trajectory)
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **realmotion.measurements(data, cfg, args.name))


def _cmd_trajectory_track(args: argparse.Namespace, cfg: dict) -> None:
    import time

    from . import realmotion, store

    z = store.load_npz(args.measurements)["z"]
    start = time.process_time()
    out = realmotion.track(cfg, args.variant, z)
    cpu = time.process_time() - start
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **out)
    # Timings go to the log, never into data/.
    print(f"{args.name} / {args.variant}: {z.shape[0]} runs x {z.shape[1]} axes x "
          f"{z.shape[-1]} steps, {cpu:.2f} s CPU")


def _cmd_trajectory_closed(args: argparse.Namespace, cfg: dict) -> None:
    import time

    from . import realmotion, store

    meas = store.load_npz(args.measurements)
    start = time.process_time()
    out = realmotion.track_closed(cfg, args.variant, meas)
    cpu = time.process_time() - start
    with atomic_path(args.out) as tmp:
        store.save_npz(tmp, **out)
    # Timings go to the log, never into data/.
    z = meas["z"]
    print(f"{args.name} / {args.variant} closed loop: {z.shape[0]} runs x {z.shape[1]} axes x "
          f"{z.shape[-1]} frames, {cpu:.2f} s CPU")


def _cmd_trajectory_interpolation(args: argparse.Namespace, cfg: dict) -> None:
    from . import realmotion, store

    tracks = {k: store.load_npz(p) for k, p in (s.split("=", 1) for s in args.tracks)}
    rows = realmotion.interpolation_comparison(
        cfg, args.name, store.load_npz(args.trajectory), store.load_npz(args.measurements), tracks
    )
    with atomic_path(args.out) as tmp:
        store.save_csv(tmp, rows, realmotion.INTERPOLATION_COLUMNS)


def _cmd_trajectory_metrics(args: argparse.Namespace, cfg: dict) -> None:
    from . import realmotion, store

    tracks = {k: store.load_npz(p) for k, p in (s.split("=", 1) for s in args.tracks)}
    if args.closed:  # the closed loop's pointing in place of the open loop's prediction
        tracks = {k: {"predicted": t["pointing"]} for k, t in tracks.items()}
    res = realmotion.metrics(
        cfg, args.name, store.load_npz(args.trajectory), store.load_npz(args.measurements), tracks
    )
    outputs = {
        args.indicators: lambda p: store.save_csv(p, res["indicators"]),
        # one tracker alone has no ratio: the file keeps its header
        args.ratios: lambda p: store.save_csv(
            p, res["ratios"], list(res["ratios"][0]) if res["ratios"] else ["trajectory"]
        ),
        args.diagnostics: lambda p: store.save_csv(
            p, res["diagnostics"], realmotion.DIAGNOSTIC_COLUMNS
        ),
        args.bands: lambda p: store.save_npz(p, **res["bands"]),
    }
    for path, write in outputs.items():
        with atomic_path(path) as tmp:
            write(tmp)


def _cmd_trajectory_figure(args: argparse.Namespace, cfg: dict) -> None:
    from . import plots_realmotion, realmotion, store, trajectory

    data = store.load_npz(args.trajectory)
    closed = store.load_npz(args.closed_bands) if args.closed_bands else None
    fig = plots_realmotion.error_figure(
        store.load_npz(args.bands), realmotion.variants(cfg),
        cfg["metrics"]["fov_mrad"] * 1e-3, args.name, realmotion.statistics(data),
        closed, realmotion.closed_variants(cfg),
        segment_starts=trajectory.from_arrays(data).segment_starts,
    )  # fmt: skip
    _save_figure(fig, args.out, cfg)


def _cmd_trajectories_collect(args: argparse.Namespace, cfg: dict) -> None:
    from . import realmotion, store

    for parts, out in (
        (args.indicators, args.indicators_out),
        (args.ratios, args.ratios_out),
        (args.diagnostics, args.diagnostics_out),
        (args.closed_indicators, args.closed_indicators_out),
        (args.closed_ratios, args.closed_ratios_out),
        (args.closed_diagnostics, args.closed_diagnostics_out),
        (args.interpolation, args.interpolation_out),
    ):
        if out is None:
            continue
        rows = [r for path in parts for r in store.read_csv(path)]
        with atomic_path(out) as tmp:
            store.save_csv(tmp, rows, [*rows[0].keys()] if rows else ["trajectory"])
    stats = [
        realmotion.statistics_row(n, store.load_npz(p))
        for n, p in (s.split("=", 1) for s in args.trajectories)
    ]
    with atomic_path(args.statistics_out) as tmp:
        store.save_csv(tmp, stats, list(dict.fromkeys(k for r in stats for k in r)))


def _cmd_schema(args: argparse.Namespace, cfg: dict | None) -> None:
    path = Path(args.out) if args.out else config_mod.TRACKERS_SCHEMA
    with atomic_path(path) as tmp:
        tmp.write_text(config_mod.trackers_schema_text())
    print(f"{path}: written from the tracker registry")


def _cmd_identification(args: argparse.Namespace, cfg: dict) -> None:
    from . import idstudy, plots_identification, store

    if "identification" not in cfg:
        raise config_mod.ConfigError("identification", "the config has no such section")
    idstudy.run(cfg, args.out)
    series = store.load_npz(Path(args.out) / "series.npz")
    fig = plots_identification.params_figure(
        series, list(cfg["identification"]["paths"]), list(idstudy.variants(cfg))
    )
    _save_figure(fig, args.figure, cfg)


COMMANDS: dict[str, tuple[Callable, str]] = {
    "validate": (_cmd_validate, "check a config file and print its hash"),
    "schema": (_cmd_schema, "write config/trackers.schema.yaml from the tracker registry"),
    "scenario": (_cmd_scenario, "sample the paper's maneuver (Sec. 3) to CSV"),
    "measure": (_cmd_measure, "add each Monte Carlo run's sensor noise to the true angles"),
    "tune": (_cmd_tune, "choose the tuned baselines' settings on held-out runs"),
    "track": (_cmd_track, "run one tracker variant on every Monte Carlo run"),
    "metrics": (_cmd_metrics, "Tab. 1's indicators of every run, their CIs and paired ratios"),
    "sweep-track": (_cmd_sweep_track, "one tracker at one sensitivity point or fault scenario"),
    "sweep": (_cmd_sweep, "one sensitivity point's indicators and ratios from its tracks"),
    "fault": (_cmd_fault, "one fault scenario's indicators, re-acquisition and ratios"),
    "collect": (_cmd_collect, "merge Tab. 1's and the sweeps' indicators into long form"),
    "closed": (_cmd_closed, "run one variant in the closed pointing loop on every run"),
    "closed-metrics": (_cmd_closed_metrics, "Tab. 1's indicators, ratios and bands, closed loop"),
    "closed-sweep": (_cmd_closed_sweep, "one closed-loop sweep point: the sweep variants rerun"),
    "airborne": (_cmd_airborne, "the closed loop on the moving base: still and moving, paired"),
    "airborne-handover": (
        _cmd_airborne_handover,
        "the two-stage sensor's hand-over: single camera and two-stage, paired",
    ),
    "airborne-figure": (_cmd_airborne_figure, "the link figure: time within 3 dB, outages"),
    "tab1": (_cmd_tab1, "Tab. 1 in both loops: the open and the closed rows with a loop column"),
    "fig4": (_cmd_fig4, "draw Fig. 4 (PNG and SVG) from the error bands"),
    "fig3": (_cmd_fig3, "draw Fig. 3 (PNG and SVG) from the scenario"),
    "baseline-ratios": (_cmd_baseline_ratios, "every tracker's paired ratios against rls_pf"),
    "baseline-sweep": (_cmd_baseline_sweep, "each baseline's indicators across its parameters"),
    "baseline-sweep-figure": (_cmd_baseline_sweep_figure, "draw the baselines' sweep figure"),
    "forest": (_cmd_forest, "draw one of the report's forest plots (PNG and SVG) of ratios"),
    "report": (_cmd_report, "execute the report notebook into self-contained HTML"),
    "servo": (_cmd_servo, "the closed loop's servo: summary, block diagram, Bode and step"),
    "identified": (_cmd_identified, "the identified (a, b) figure and the regression's bias"),
    "cost": (_cmd_cost, "time every tracker per step (for the report; timings, not data)"),
    "compile": (_cmd_compile, "compile the numba kernels into their cache (before parallel jobs)"),
    "trajectory": (_cmd_trajectory, "sample one trajectory of the config at the frame rate"),
    "trajectory-measure": (_cmd_trajectory_measure, "a trajectory's paired sensor-noise runs"),
    "trajectory-track": (_cmd_trajectory_track, "one tracker variant on a trajectory's runs"),
    "trajectory-closed": (_cmd_trajectory_closed, "one variant in the closed loop on a trajectory"),
    "trajectory-interpolation": (
        _cmd_trajectory_interpolation, "a trajectory's interpolation against the second method"
    ),
    "trajectory-metrics": (_cmd_trajectory_metrics, "a trajectory's Tab. 1, ratios, diagnosis"),
    "trajectory-figure": (_cmd_trajectory_figure, "a trajectory's tracking-error figure"),
    "trajectories-collect": (_cmd_trajectories_collect, "every trajectory's tables in one each"),
    "identification": (_cmd_identification, "the identification study: bias, variants, paths"),
}


_REQ = {"required": True}
_PNG = {"required": True, "help": "PNG to write (the SVG goes beside it)"}
#: Each subcommand's arguments besides --config: (flag, argparse keywords).
ARGUMENTS: dict[str, list[tuple[str, dict]]] = {
    "validate": [],
    "compile": [("--out", {**_REQ, "help": "marker file to write when done"})],
    "schema": [("--out", {"help": "file to write (default: config/trackers.schema.yaml)"})],
    "scenario": [("--out", {**_REQ, "help": "CSV to write"})],
    "measure": [
        ("--scenario", {**_REQ, "help": "scenario CSV"}),
        ("--out", {**_REQ, "help": "measurements .npz to write"}),
    ],
    "tune": [
        ("--scenario", {**_REQ, "help": "scenario CSV"}),
        ("--out", {**_REQ, "help": "tuning CSV to write"}),
    ],
    "track": [
        ("--variant", {**_REQ, "help": "a key of the config's variants"}),
        ("--measurements", {**_REQ, "help": "measurements .npz"}),
        ("--out", {**_REQ, "help": "track .npz to write"}),
        ("--tuning", {"help": "the tuning stage's CSV (for an option set to tuned)"}),
    ],
    "metrics": [
        ("--measurements", {**_REQ, "help": "measurements .npz"}),
        ("--tracks", {**_REQ, "nargs": "+", "help": "track .npz files"}),
        ("--indicators", {**_REQ, "help": "summary CSV to write"}),
        ("--tab1", {**_REQ, "help": "Tab. 1 CSV to write"}),
        ("--ratios", {**_REQ, "help": "ratio CSV to write"}),
        ("--runs", {**_REQ, "help": "per-run indicators .npz to write"}),
        ("--fig4-data", {**_REQ, "help": "Fig. 4 bands .npz to write"}),
    ],
    "sweep-track": [
        ("--sweep", {"help": "a key of sweeps.points (with --point)"}),
        ("--point", {"type": int, "help": "index of the point"}),
        ("--fault", {"help": "a key of faults.scenarios (instead of --sweep and --point)"}),
        ("--variant", {**_REQ, "help": "a variant of sweeps.variants or faults.variants"}),
        ("--out", {**_REQ, "help": "track .npz to write"}),
    ],
    "sweep": [
        ("--sweep", {**_REQ, "help": "a key of sweeps.points"}),
        ("--point", {**_REQ, "type": int, "help": "index of the point"}),
        ("--tracks", {**_REQ, "nargs": "+", "help": "VARIANT=PATH pairs"}),
        ("--indicators", {**_REQ, "help": "summary CSV to write"}),
        ("--ratios", {**_REQ, "help": "ratio CSV to write"}),
    ],
    "fault": [
        ("--fault", {**_REQ, "help": "a key of faults.scenarios"}),
        ("--tracks", {**_REQ, "nargs": "+", "help": "VARIANT=PATH pairs"}),
        ("--indicators", {**_REQ, "help": "summary CSV to write"}),
        ("--ratios", {**_REQ, "help": "ratio CSV to write"}),
    ],
    "collect": [
        ("--main-indicators", _REQ),
        ("--main-ratios", _REQ),
        ("--sweep-indicators", {"nargs": "*", "default": []}),
        ("--sweep-ratios", {"nargs": "*", "default": []}),
        ("--indicators", {**_REQ, "help": "long-form CSV to write"}),
        ("--ratios", {**_REQ, "help": "long-form ratio CSV to write"}),
    ],
    "closed": [
        ("--variant", {**_REQ, "help": "a key of the config's variants, or oracle"}),
        ("--measurements", {**_REQ, "help": "measurements .npz (the camera's noise)"}),
        ("--out", {**_REQ, "help": "closed-loop track .npz to write"}),
        ("--tuning", {"help": "the tuning stage's CSV (for process_noise: tuned)"}),
    ],
    "closed-metrics": [
        ("--measurements", _REQ),
        ("--tracks", {"nargs": "+", "required": True}),
        ("--indicators", _REQ),
        ("--ratios", _REQ),
        ("--tab1", _REQ),
        ("--fig4-data", _REQ),
        ("--choices", {"help": "the metric choices' CSV to write (aptrack.metric_choices)"}),
        ("--trajectory", {"help": "the trajectory whose segment joins --choices scores: the "
                                  "scenario CSV or a trajectory .npz"}),
    ],
    "closed-sweep": [
        ("--sweep", {**_REQ, "help": "a key of loop.sweeps"}),
        ("--point", {**_REQ, "type": int, "help": "the point's index"}),
        ("--indicators", _REQ),
        ("--ratios", _REQ),
    ],
    "airborne": [
        ("--sweep", {"default": "main", "help": "a key of airborne.sweeps, or main"}),
        ("--point", {"type": int, "default": 0, "help": "the point's index"}),
        ("--measurements", {**_REQ, "help": "measurements .npz (the camera's noise)"}),
        ("--still", {"nargs": "*", "default": [], "help": "closed-loop tracks (main point)"}),
        ("--tuning", {"help": "the tuning stage's CSV (for an option set to tuned)"}),
        ("--indicators", _REQ),
        ("--ratios", _REQ),
        ("--rejection", _REQ),
    ],
    "airborne-handover": [
        ("--measurements", {**_REQ, "help": "measurements .npz (the camera's noise)"}),
        ("--tuning", {"help": "the tuning stage's CSV (for an option set to tuned)"}),
        ("--out", {**_REQ, "help": "CSV to write"}),
        ("--matrix", {**_REQ, "help": "CSV of the every-tracker matrix (airborne.matrix)"}),
    ],
    "airborne-figure": [("--indicators", {"nargs": "+", "required": True}), ("--out", _PNG)],
    "tab1": [("--open", _REQ), ("--closed", _REQ), ("--out", _REQ)],
    "fig4": [
        ("--data", {**_REQ, "help": "Fig. 4 bands .npz"}),
        ("--trajectory", {**_REQ, "help": "its trajectory, whose segment marks are drawn: the "
                                          "scenario CSV or a trajectory .npz"}),
        ("--out", _PNG),
    ],
    "fig3": [("--scenario", {**_REQ, "help": "scenario CSV"}), ("--out", _PNG)],
    "servo": [
        ("--diagram", {**_PNG, "help": "block diagram PNG (the SVG goes beside it)"}),
        ("--response", {**_PNG, "help": "Bode and step PNG (the SVG goes beside it)"}),
        ("--out", {**_REQ, "help": "servo summary JSON to write"}),
    ],
    "identified": [
        ("--track", {**_REQ, "help": "the open-loop rls_pf tracks .npz"}),
        ("--measurements", _REQ),
        ("--scenario", {**_REQ, "help": "scenario CSV"}),
        ("--figure", _PNG),
        ("--out", {**_REQ, "help": "the regression's bias as JSON"}),
    ],
    "cost": [
        ("--trajectories", {"nargs": "*", "default": [],
                            "help": "each trajectory's measurements .npz (its folder names it)"}),
        ("--out", {**_REQ, "help": "JSON of timings to write (not under data/)"}),
    ],
    "baseline-ratios": [
        ("--runs", {**_REQ, "help": "per-run indicators .npz (the metrics stage's)"}),
        ("--out", {**_REQ, "help": "ratio CSV to write"}),
    ],
    "baseline-sweep": [
        ("--measurements", {**_REQ, "help": "measurements .npz (Tab. 1's runs)"}),
        ("--runs", {**_REQ, "help": "per-run indicators .npz (the metrics stage's)"}),
        ("--out", {**_REQ, "help": "sweep CSV to write"}),
    ],
    "baseline-sweep-figure": [
        ("--sweep", {**_REQ, "help": "the sweep CSV (data/baselines/sweep.csv)"}),
        ("--out", _PNG),
    ],
    "forest": [
        ("--kind", {**_REQ, "choices": ["comparison", "loop_sweeps", "sweeps", "faults",
                                        "baselines", "trajectories"]}),
        ("--open", {"help": "the open loop's ratio CSV (data/main/ratios.csv)"}),
        ("--closed", {"help": "the closed loop's ratio CSV (data/closed/ratios.csv)"}),
        ("--sweeps", {"help": "the collected ratio CSV (data/ratios.csv)"}),
        ("--baselines", {"help": "the baselines' ratio CSV (data/baselines/ratios.csv)"}),
        ("--trajectories", {"help": "the trajectories' ratios (data/trajectories/ratios.csv)"}),
        ("--trajectories-closed", {"help": "their closed loop's (data/trajectories/closed/...)"}),
        ("--out", _PNG),
    ],
    "report": [
        ("--notebook", {**_REQ, "help": "jupytext percent notebook"}),
        ("--out", {**_REQ, "help": "HTML to write"}),
        ("--ipynb", {"help": "also keep the executed notebook here"}),
    ],
    "trajectory": [
        ("--name", {**_REQ, "help": "a key of the config's trajectories"}),
        ("--out", {**_REQ, "help": "trajectory .npz to write"}),
    ],
    "trajectory-measure": [
        ("--name", {**_REQ, "help": "the trajectory's name (its noise stream)"}),
        ("--trajectory", {**_REQ, "help": "trajectory .npz"}),
        ("--out", {**_REQ, "help": "measurements .npz to write"}),
    ],
    "trajectory-track": [
        ("--name", {**_REQ, "help": "the trajectory's name (for the log)"}),
        ("--variant", {**_REQ, "help": "a variant of real_motion.variants"}),
        ("--measurements", {**_REQ, "help": "measurements .npz"}),
        ("--out", {**_REQ, "help": "track .npz to write"}),
    ],
    "trajectory-closed": [
        ("--name", {**_REQ, "help": "the trajectory's name (for the log)"}),
        ("--variant", {**_REQ, "help": "a variant of real_motion.closed.variants"}),
        ("--measurements", {**_REQ, "help": "measurements .npz (the camera's noise)"}),
        ("--out", {**_REQ, "help": "closed-loop track .npz to write"}),
    ],
    "trajectory-interpolation": [
        ("--name", {**_REQ, "help": "the trajectory's name"}),
        ("--trajectory", {**_REQ, "help": "trajectory .npz"}),
        ("--measurements", {**_REQ, "help": "measurements .npz"}),
        ("--tracks", {**_REQ, "nargs": "+", "help": "VARIANT=PATH pairs (open-loop tracks)"}),
        ("--out", {**_REQ, "help": "comparison CSV to write"}),
    ],
    "trajectory-metrics": [
        ("--closed", {"action": "store_true", "help": "the tracks are closed-loop pointing"}),
        ("--name", {**_REQ, "help": "the trajectory's name"}),
        ("--trajectory", {**_REQ, "help": "trajectory .npz"}),
        ("--measurements", {**_REQ, "help": "measurements .npz"}),
        ("--tracks", {**_REQ, "nargs": "+", "help": "VARIANT=PATH pairs"}),
        ("--indicators", {**_REQ, "help": "Tab. 1 CSV to write (every tracker, axis)"}),
        ("--ratios", {**_REQ, "help": "paired-ratio CSV to write"}),
        ("--diagnostics", {**_REQ, "help": "divergence diagnosis CSV to write"}),
        ("--bands", {**_REQ, "help": "error-band .npz to write"}),
    ],
    "trajectory-figure": [
        ("--name", {**_REQ, "help": "the trajectory's name"}),
        ("--trajectory", {**_REQ, "help": "trajectory .npz"}),
        ("--bands", {**_REQ, "help": "error-band .npz"}),
        ("--closed-bands", {"help": "the closed loop's error-band .npz (a second column)"}),
        ("--out", _PNG),
    ],
    "trajectories-collect": [
        ("--trajectories", {"nargs": "*", "default": [], "help": "NAME=PATH trajectory files"}),
        ("--indicators", {"nargs": "*", "default": []}),
        ("--ratios", {"nargs": "*", "default": []}),
        ("--diagnostics", {"nargs": "*", "default": []}),
        ("--indicators-out", {**_REQ, "help": "combined Tab. 1 CSV to write"}),
        ("--ratios-out", {**_REQ, "help": "combined ratio CSV to write"}),
        ("--diagnostics-out", {**_REQ, "help": "combined diagnosis CSV to write"}),
        ("--statistics-out", {**_REQ, "help": "the trajectories' statistics CSV to write"}),
        ("--closed-indicators", {"nargs": "*", "default": []}),
        ("--closed-ratios", {"nargs": "*", "default": []}),
        ("--closed-diagnostics", {"nargs": "*", "default": []}),
        ("--interpolation", {"nargs": "*", "default": []}),
        ("--closed-indicators-out", {"help": "combined closed-loop Tab. 1 CSV to write"}),
        ("--closed-ratios-out", {"help": "combined closed-loop ratio CSV to write"}),
        ("--closed-diagnostics-out", {"help": "combined closed-loop diagnosis CSV to write"}),
        ("--interpolation-out", {"help": "combined interpolation comparison CSV to write"}),
    ],
    "identification": [
        ("--out", {**_REQ, "help": "folder to write the study's CSVs and series.npz into"}),
        ("--figure", _PNG),
    ],
}


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m aptrack``."""
    p = argparse.ArgumentParser(prog="aptrack", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    for name, (_, help_text) in COMMANDS.items():
        s = sub.add_parser(name, help=help_text)
        s.add_argument(
            "--config",
            default=os.environ.get("APTRACK_CONFIG", str(config_mod.DEFAULT_CONFIG)),
            help="config YAML, or several joined by the path separator, each merged over the "
            "ones before (default: $APTRACK_CONFIG, else config/config.yaml)",
        )
        for flag, kwargs in ARGUMENTS[name]:
            s.add_argument(flag, **kwargs)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; return the exit status (2 on a config error)."""
    args = parser().parse_args(argv)
    if args.command == "schema":
        # Needs no config: it writes the part of the schema every config is checked against.
        _cmd_schema(args, None)
        return 0
    try:
        cfg = config_mod.load(args.config)
    except config_mod.ConfigError as err:
        print(err, file=sys.stderr)
        return 2
    try:
        COMMANDS[args.command][0](args, cfg)
    except config_mod.ConfigError as err:
        print(err, file=sys.stderr)
        return 2
    return 0
