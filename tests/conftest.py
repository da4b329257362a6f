"""Shared fixtures: the repository paths and small configs for end-to-end runs."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "config.yaml"
#: What a copy of the pipeline needs: the workflow, its config, notebook, package and inputs.
PIPELINE = ("Snakefile", "config", "notebooks", "src", "data/paper", "envs")


def copy_pipeline(dest: Path, source: Path = REPO) -> Path:
    """Copy the pipeline's files from ``source`` to ``dest`` (no caches); return ``dest``."""
    for part in PIPELINE:
        src = source / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=shutil.ignore_patterns("__pycache__"))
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
    scn["h"] = 0.1
    for seg, dur in zip(scn["segments"], (3, 2, 3, 3, 1), strict=True):
        seg["duration_s"] = dur
    scn["duration_s"] = 12
    cfg["monte_carlo"]["runs"] = 2
    cfg["trackers"]["n_particles"] = 100
    cfg["tuning"]["runs"] = 2
    cfg["tuning"]["process_noise_grid"] = [1e-6, 1e-4, 1e-2]
    cfg["sweeps"]["runs"] = 2
    cfg["sweeps"]["points"] = {
        "default": [{}],
        "sampling_period": [{"scenario.h": 0.05}],
        "forgetting": [{"trackers.forgetting": 0.95}],
    }
    # The default blackout (100 s) is beyond the 12 s run: the same 2 s gap, half-way through.
    cfg["faults"]["scenarios"]["blackout"] = {"blackout": {"start_s": 6.0, "duration_s": 2.0}}
    # Real motion on the paper's (tiny) path alone: every stage, none of the recorded data's cost.
    cfg["trajectories"] = {"paper": {"source": "wall"}}
    cfg["real_motion"] = {**cfg["real_motion"], "runs": 2}
    return cfg


@pytest.fixture
def tiny_config_file(tmp_path, default_config) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_config(default_config), sort_keys=False))
    return path
