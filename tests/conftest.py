"""Shared fixtures: the repository paths and small configs for end-to-end runs."""

from __future__ import annotations

import copy
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "config.yaml"
#: What a copy of the pipeline needs: the workflow, its config, notebook, package and inputs.
PIPELINE = ("Snakefile", "config", "captions", "notebooks", "src", "data/paper", "envs")


def copy_pipeline(dest: Path, source: Path = REPO, numba_cache: bool = False) -> Path:
    """Copy the pipeline's files from ``source`` to ``dest``; return ``dest``.

    With Python's bytecode, which the copy's jobs would otherwise compile again each (``make
    bytecode``); numba's cache (its index and object files) only if ``numba_cache``: a copy
    keeps the sources' times, so that numba finds its entries valid and the copy's first run
    skips the kernels' compile (a test edits a module to see what reruns, not to compile).
    """
    skip = () if numba_cache else ("*.nbi", "*.nbc")
    for part in PIPELINE:
        src = source / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=shutil.ignore_patterns(*skip))
        else:
            (dest / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(src, dest / part)
    return dest


@pytest.fixture(scope="session")
def default_config() -> dict:
    with open(CONFIG) as fh:
        return yaml.safe_load(fh)


def tiny_config(base: dict) -> dict:
    """The default config on a 12 s maneuver at 10 Hz, 2 runs, 100 particles: the DAG in seconds."""
    cfg = copy.deepcopy(base)
    scn = cfg["scenario"]
    cfg["frames"]["period_s"] = 0.1
    for seg, dur in zip(scn["segments"], (3, 2, 3, 3, 1), strict=True):
        seg["duration_s"] = dur
    scn["duration_s"] = 12
    cfg["monte_carlo"]["runs"] = 2
    cfg["trackers"]["n_particles"] = 100
    cfg["tuning"]["runs"] = 2
    # Two candidates per tuned option: the rule runs, in seconds.
    cfg["tuning"]["grids"] = {v: {k: g[:2] for k, g in grid.items()}
                              for v, grid in cfg["tuning"]["grids"].items()}
    cfg["sweeps"]["runs"] = 2
    cfg["sweeps"]["points"] = {
        "default": [{}],
        "sampling_period": [{"frames.period_s": 0.05}],
        "forgetting": [{"trackers.forgetting": 0.95}],
    }
    cfg["loop"]["sweeps"] = {"bandwidth": [{"loop.bandwidth_hz": 2.0}]}
    # The baselines' sweep: one line of two points, one of them read from Tab. 1.
    cv_q = {"variant": "cv", "grid": {"cv_process_noise": [1e-7, 1e-5]}}
    cfg["baselines"] = {"runs": 2, "sweeps": {"cv_q": cv_q}}
    # The closed loop on the paper's pair, the previous release's PF and the oracle only: every
    # other variant runs the same code path.
    cfg["loop"]["variants"] = ["rls_pf", "kalman", "rls_pf_plain", "oracle"]
    # The default blackout (100 s) is beyond the 12 s run: the same 2 s gap, half-way through.
    cfg["faults"]["scenarios"]["blackout"] = {"blackout": {"start_s": 6.0, "duration_s": 2.0}}
    # Real motion on the paper's (tiny) path alone: every stage, none of the recorded data's cost.
    cfg["trajectories"] = {"paper": {"source": "wall"}}
    # The paper's (tiny) path tracked open loop, as every trajectory is; its closed loop on
    # trajectories is tests/test_realmotion.py's (the tiny pipeline runs Tab. 1's own).
    cfg["real_motion"] = {**cfg["real_motion"], "runs": 2, "untracked": [], "closed": {}}
    cfg["real_motion"]["interpolation"] = {**cfg["real_motion"]["interpolation"], "runs": 2}
    # The identification study on two runs, selection steps the tiny path's 10 Hz can hold.
    ident = cfg["identification"]
    ident["runs"] = 2
    ident["strides"] = [1, 5]
    ident["control"] = {**ident["control"], "runs": 2, "duration_s": 20, "lengths_s": [10, 20]}
    # The singer path's 25 s (sized for the 1 s step, which 10 Hz cannot hold) at 10 s.
    ident["paths"]["singer"] = {**ident["paths"]["singer"], "duration_s": 10, "segment_s": 5}
    # Its closed loop (seconds of the servo's sub-steps and python-control's import) is tested in
    # tests/test_idstudy.py; the pipeline's job is the same with it off.
    ident["closed"] = False
    cfg["airborne"] = {**cfg["airborne"], "runs": 2}  # the moving base on both runs
    cfg["airborne"]["handover"] = {**cfg["airborne"]["handover"], "runs": 2}
    # The every-tracker matrix on a Kalman filter and the oracle: every variant runs the same
    # code path, and each costs the same per frame however few the runs.
    cfg["airborne"]["matrix"] = {
        **cfg["airborne"]["matrix"], "runs": 2, "variants": ["kalman", "oracle"]
    }
    # The cost section's timings on short series: the job runs, in a second or two.
    cfg["cost"] = {"steps": 50, "batch": 2, "trajectory_steps": 50, "trajectory_runs": 1}
    return cfg


@pytest.fixture
def tiny_config_file(tmp_path, default_config) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_config(default_config), sort_keys=False))
    return path


@pytest.fixture(scope="session")
def tiny_build(tmp_path_factory, default_config):
    """One pipeline run on the tiny config, shared by the end-to-end checks: (workdir, file, cfg).

    Snakemake runs from this interpreter's bin (its shell rules find ``python`` on PATH). The
    checks only read the workdir; a check that changes files works on a copy.
    """
    workdir = tmp_path_factory.mktemp("pipeline")
    cfg = tiny_config(default_config)
    configfile = workdir / "tiny.yaml"
    configfile.write_text(yaml.safe_dump(cfg, sort_keys=False))
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"}
    args = ["snakemake", "-s", str(REPO / "Snakefile"), "-d", str(workdir), "--cores", "2",
            "--scheduler", "greedy"]  # as make report runs it
    res = subprocess.run(
        [*args, "--config", f"configfile={configfile}"],
        cwd=workdir, env=env, capture_output=True, text=True, timeout=900,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    return workdir, configfile, cfg
