"""The way to a cluster, tested without one.

``profiles/slurm`` names only rules of the Snakefile and resources Snakemake or the slurm
executor plugin knows; Snakemake starts with it (``-n``) on a machine without slurm, on the
default config and on ``config/large.yaml``; and a small config runs end to end through
``snakemake-executor-plugin-cluster-generic`` with a local submit script (real submit, poll and
finish), giving the bytes of a local run. The plugins live in ``.venv-cluster`` (``make test``
and ``make cluster`` build it), apart from the local runs' ``.venv``.
"""

from __future__ import annotations

import filecmp
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO

CLUSTER = REPO / ".venv-cluster"
SNAKEMAKE = CLUSTER / "bin" / "snakemake"
PROFILE = REPO / "profiles" / "slurm"
LARGE = REPO / "config" / "large.yaml"
#: Resources Snakemake itself defines (standard resources and their derived forms).
STANDARD = {"runtime", "mem_mb", "mem", "mem_mib", "disk_mb", "disk", "disk_mib", "tmpdir"}
ENV = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}


def cluster_snakemake(workdir, *args, timeout=600):
    if not SNAKEMAKE.exists():
        pytest.fail(f"{SNAKEMAKE} is missing: `make cluster-venv` builds it (make test does)")
    return subprocess.run(
        [str(SNAKEMAKE), "-s", str(REPO / "Snakefile"), "-d", str(workdir), *args],
        cwd=workdir, env=ENV, capture_output=True, text=True, timeout=timeout,
    )


def profile():
    return yaml.safe_load((PROFILE / "config.yaml").read_text())


def slurm_resources():
    """The resource names the slurm plugins read (``resources.get("name")``, ``resources.name``)."""
    import importlib.util

    names = set()
    for plugin in ("snakemake_executor_plugin_slurm", "snakemake_executor_plugin_slurm_jobstep"):
        res = subprocess.run(
            [str(CLUSTER / "bin" / "python"), "-c",
             f"import importlib.util as u; print(u.find_spec({plugin!r}).origin)"],
            capture_output=True, text=True, check=True,
        )
        for path in Path(res.stdout.strip()).parent.glob("*.py"):
            text = path.read_text()
            names |= set(re.findall(r"resources\.get\(\s*[\"'](\w+)[\"']", text))
            names |= set(re.findall(r"resources\.(\w+)\b(?!\()", text))
    assert importlib.util is not None
    return names


def test_profile_is_not_the_default_one():
    assert not (REPO / "profiles" / "default").exists()
    assert profile()["executor"] == "slurm"


def test_profile_names_rules_and_resources_that_exist(tmp_path):
    res = cluster_snakemake(tmp_path, "--list-rules")
    assert res.returncode == 0, res.stderr
    rules = set(res.stdout.split())
    cfg = profile()
    assert set(cfg["set-resources"]) <= rules, set(cfg["set-resources"]) - rules
    assert set(cfg["set-threads"]) <= rules, set(cfg["set-threads"]) - rules
    known = STANDARD | slurm_resources()
    assert {"slurm_account", "slurm_partition", "cpus_per_task", "runtime"} <= known
    used = set(cfg["default-resources"]) | {
        k for r in cfg["set-resources"].values() for k in r
    }
    assert used <= known, used - known


@pytest.mark.parametrize("config", ["default", "large"])
def test_dry_run_with_the_slurm_profile(tmp_path, config):
    extra = ["--configfile", str(LARGE)] if config == "large" else []
    res = cluster_snakemake(tmp_path, "--workflow-profile", str(PROFILE), "-n", *extra)
    assert res.returncode == 0, res.stdout + res.stderr
    text = res.stdout + res.stderr
    assert "cpus_per_task=1" in text and "runtime=240" in text  # the profile's resources
    if config == "large":
        jobs = int(re.search(r"^total\s+(\d+)", text, flags=re.M).group(1))
        assert jobs > 100, jobs


def test_large_config_is_valid_and_cluster_sized():
    from aptrack import config

    cfg = config.load(config.DEFAULT_CONFIG, LARGE)
    assert cfg["monte_carlo"]["runs"] >= 2000
    assert sum(len(p) for p in cfg["sweeps"]["points"].values()) >= 30


@pytest.mark.slow
def test_tiny_config_runs_through_a_submitting_executor(tmp_path, tiny_build):
    """Tab. 1 of the tiny config, both loops, every job it needs submitted by the cluster-generic
    executor to a local stand-in scheduler.

    Tab. 1, not the report: each submitted job starts a Snakemake of its own (seconds), so the
    whole DAG would cost minutes more and exercise nothing the Tab. 1 jobs (the kernel's warm-up,
    the scenario, the measurements, the tuning, every tracker, both loops' metrics) do not.
    """
    local, configfile, _ = tiny_build
    queue = tmp_path / "queue"
    work = tmp_path / "work"
    work.mkdir()
    scripts = REPO / "tests" / "cluster"
    ENV["LOCAL_QUEUE"] = str(queue)
    try:
        res = cluster_snakemake(
            work,
            "--executor", "cluster-generic",
            "--cluster-generic-submit-cmd", str(scripts / "submit.sh"),
            "--cluster-generic-status-cmd", str(scripts / "status.sh"),
            "--jobs", "3",
            "--latency-wait", "10",
            "data/tab1.csv",
            "--config", f"configfile={configfile}",
            timeout=1500,
        )
    finally:
        ENV.pop("LOCAL_QUEUE")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-5000:]
    finished = sorted(queue.glob("*.rc"))
    print(f"{len(finished)} jobs submitted, polled and finished; exit statuses "
          f"{sorted({p.read_text().strip() for p in finished})}")
    assert finished and all(p.read_text().strip() == "0" for p in finished)
    planned = int(re.search(r"^total\s+(\d+)", res.stdout + res.stderr, flags=re.M).group(1))
    assert len(finished) == planned  # every job of the target
    assert not (work / "report").exists()
    for rel in ("data/tab1.csv", "data/main/indicators.csv", "data/closed/indicators.csv"):
        assert filecmp.cmp(work / rel, local / rel, shallow=False), rel
