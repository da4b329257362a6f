"""The whole path, end to end: the CLI and the Snakefile on tiny configs in temporary folders."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import REPO, copy_pipeline

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
ENV = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}


def run(args, cwd, check=False):
    res = subprocess.run(args, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=600)
    if check and res.returncode != 0:
        raise AssertionError(f"{args} failed:\n{res.stdout}\n{res.stderr}")
    return res


def snakemake(workdir, configfile, *extra):
    return run(
        [
            "snakemake",
            "-s",
            str(REPO / "Snakefile"),
            "-d",
            str(workdir),
            "--cores",
            "2",
            "--config",
            f"configfile={configfile}",
            *extra,
        ],
        cwd=workdir,
    )


def planned_rules(workdir, configfile):
    """The rules a dry run would execute."""
    res = snakemake(workdir, configfile, "-n")
    assert res.returncode == 0, res.stderr
    text = res.stdout + res.stderr
    if "Nothing to be done" in text:
        return set()
    return set(re.findall(r"^rule (\w+):", text, flags=re.M)) - {"all"}


def outputs(workdir):
    return {
        p.relative_to(workdir)
        for d in ("data", "figures", "report")
        for p in (workdir / d).rglob("*")
        if p.is_file()
    }


@pytest.fixture(scope="module")
def built(tiny_build):
    """One pipeline run on the tiny config (conftest's, shared with the browser test)."""
    return tiny_build


def test_report_contains_fig3(built):
    workdir, _, _ = built
    html = (workdir / "report" / "report.html").read_text()
    assert "Fig. 3." in html
    assert "data:image/png;base64," in html
    assert "Kalman/PF paper" in html and "Tab. 1" in html
    assert "Open choices" in html and "frames.period_s" in html
    # Self-contained: nothing is loaded from the network.
    assert not re.search(r"""(src|href)=["']https?://""", html)
    assert not re.search(r"""import\(?\s*["']https?://""", html)
    for name in ("fig3_trajectory.png", "fig3_trajectory.svg"):
        assert (workdir / "figures" / name).stat().st_size > 1000
    assert (workdir / "logs" / "benchmarks" / "scenario.tsv").exists()
    assert not list((workdir / "data").glob("**/*.tsv"))


def test_tab1_and_indicators(built):
    import csv

    workdir, _, cfg = built
    with open(workdir / "data" / "tab1.csv") as fh:
        tab1 = list(csv.DictReader(fh))
    assert list(tab1[0]) == [
        "loop",
        "indicator",
        "tracker",
        "paper",
        "mean",
        "ci_low",
        "ci_high",
        "runs",
    ]
    assert [(r["loop"], r["indicator"], r["tracker"]) for r in tab1] == [
        (loop, i, t)
        for loop in ("open", "closed")
        for i in ("error_margin", "rmse", "response_time", "lose_tracking")
        for t in ("rls_pf", "kalman")
    ]
    # In the closed loop the start-up hold and the initial offset make acquisition take time.
    closed = {
        (r["indicator"], r["tracker"]): float(r["mean"]) for r in tab1 if r["loop"] == "closed"
    }
    assert closed[("response_time", "rls_pf")] > 0 and closed[("response_time", "kalman")] > 0
    assert all(int(r["runs"]) == cfg["monte_carlo"]["runs"] for r in tab1)
    assert all(float(r["ci_low"]) <= float(r["mean"]) <= float(r["ci_high"]) for r in tab1)
    with open(workdir / "data" / "indicators.csv") as fh:
        rows = list(csv.DictReader(fh))
    main = [r for r in rows if r["sweep"] == "main"]
    assert len(main) == len(cfg["variants"]) * 3 * 4
    faults = [r for r in rows if r["sweep"] == "faults"]
    n_points = sum(len(p) for p in cfg["sweeps"]["points"].values())
    loop = [r for r in rows if r["sweep"].startswith("loop_")]
    n_loop = sum(len(p) for p in cfg["loop"]["sweeps"].values())
    assert len(loop) == n_loop * len(cfg["loop"]["sweep_variants"]) * 3 * 4
    assert len(rows) - len(main) - len(faults) - len(loop) == (
        n_points * len(cfg["sweeps"]["variants"]) * 3 * 4
    )
    assert {r["axis"] for r in rows} == {"azimuth", "elevation", "radial"}
    html = (workdir / "report" / "report.html").read_text()
    assert "Fig. 4." in html and "Verdict" in html
    assert "Tab. 1, closed loop (radial error" in html and "Tab. 1, open loop (radial error" in html


def test_fault_scenarios(built):
    """Every fault scenario's indicators, for every fault tracker, with re-acquisition after
    the blackout; every tracker's predictions finite; the report's section."""
    import csv
    import json

    import numpy as np

    from aptrack import config, store

    workdir, _, cfg = built
    names = list(cfg["faults"]["scenarios"])
    trackers = list(cfg["faults"]["variants"])
    with open(workdir / "data" / "indicators.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["sweep"] == "faults"]
    for i, name in enumerate(names):
        mine = [r for r in rows if int(r["point"]) == i]
        faults = cfg["faults"]["scenarios"][name]
        assert json.loads(mine[0]["measurement.faults"]) == faults
        extra = 2 if "blackout" in faults else 0
        assert len(mine) == len(trackers) * 3 * (4 + extra), name
        assert {r["tracker"] for r in mine} == set(trackers)
        assert all(int(r["runs"]) == cfg["sweeps"]["runs"] for r in mine)
        with open(workdir / "data" / "faults" / f"{name}_indicators.csv") as fh:
            assert len(list(csv.DictReader(fh))) == len(mine)
        point = config.fault_point(cfg, name)
        for tracker in trackers:
            key = config.sweep_track_key(point, tracker)
            predicted = store.load_npz(workdir / "data" / "sweeps" / "tracks" / f"{key}.npz")
            assert np.all(np.isfinite(predicted["predicted"])), (name, tracker)
    reacq = [r for r in rows if r["indicator"] == "reacquisition_time" and r["axis"] == "radial"]
    assert {r["tracker"] for r in reacq} == set(trackers)
    with open(workdir / "data" / "ratios.csv") as fh:
        ratios = [r for r in csv.DictReader(fh) if r["sweep"] == "faults"]
    assert len(ratios) == len(names) * len(cfg["faults"]["ratios"]) * 3 * 4
    html = (workdir / "report" / "report.html").read_text()
    assert "Measurement faults" in html and "What the robust likelihood buys" in html
    assert "re-acquisition / s" in html


def test_fault_setting_reruns_only_that_fault(built, tmp_path):
    import copy
    from collections import Counter

    workdir, _, cfg = built
    changed = copy.deepcopy(cfg)  # the scenarios' order is kept: it numbers their rows
    changed["faults"]["scenarios"]["outliers"]["outliers"]["sigma_multiple"] = 20.0
    other = tmp_path / "outliers.yaml"
    other.write_text(yaml.safe_dump(changed, sort_keys=False))
    res = snakemake(workdir, other, "-n")
    assert res.returncode == 0, res.stderr
    jobs = Counter(re.findall(r"^rule (\w+):", res.stdout + res.stderr, flags=re.M))
    jobs.pop("all", None)
    assert jobs == {
        "sweep_track": len(cfg["faults"]["variants"]),
        "fault": 1,
        "collect": 1,
        # The forest plots drawn from the collected ratios (loop sweeps, sweeps, faults).
        "forest": 3,
        "report": 1,
    }, res.stdout


def test_rebuild_gives_identical_data(built, tmp_path):
    workdir, configfile, _ = built
    res = snakemake(tmp_path, configfile)
    assert res.returncode == 0, res.stderr
    files = sorted(p.relative_to(workdir) for p in (workdir / "data").rglob("*") if p.is_file())
    assert len(files) >= 9
    for rel in files:
        assert (tmp_path / rel).read_bytes() == (workdir / rel).read_bytes(), rel


def test_second_run_does_nothing(built):
    workdir, configfile, _ = built
    assert planned_rules(workdir, configfile) == set()


def test_figure_setting_reruns_only_figures_and_report(built, tmp_path):
    workdir, _, cfg = built
    changed = {**cfg, "figures": {**cfg["figures"], "dpi": cfg["figures"]["dpi"] + 1}}
    other = tmp_path / "dpi.yaml"
    other.write_text(yaml.safe_dump(changed, sort_keys=False))
    assert planned_rules(workdir, other) == {
        "fig3",
        "fig4",
        "fig4_closed",
        "forest",
        "trajectory_figure",
        "airborne_figure",
        "baseline_sweep_figure",
        # The identification study draws its figure in its own (one, seconds-long) job.
        "identification",
        # The report's figures of the servo and the identified (a, b).
        "servo",
        "identified",
        "report",
    }


def test_scenario_setting_reruns_downstream(built, tmp_path):
    workdir, _, cfg = built
    changed = {**cfg, "scenario": {**cfg["scenario"], "heading_deg": 10}}
    other = tmp_path / "heading.yaml"
    other.write_text(yaml.safe_dump(changed, sort_keys=False))
    assert planned_rules(workdir, other) == EVERYTHING


def test_frame_period_reruns_every_stage(built, tmp_path):
    """frames.period_s clocks every stage: each rule that reads it has it among its params."""
    workdir, _, cfg = built
    changed = {**cfg, "frames": {"period_s": 0.05}}
    other = tmp_path / "period.yaml"
    other.write_text(yaml.safe_dump(changed, sort_keys=False))
    assert planned_rules(workdir, other) == EVERYTHING


REAL_MOTION = {
    "trajectory",
    "trajectory_measure",
    "trajectory_track",
    "trajectory_metrics",
    "trajectory_figure",
    "trajectories_collect",
}
EVERYTHING = {
    "scenario",
    "measure",
    "tune",
    "track",
    "closed",
    "closed_metrics",
    "tab1",
    "fig4_closed",
    "closed_sweep",
    "airborne",
    "airborne_figure",
    "airborne_handover",
    "metrics",
    "sweep_track",
    "sweep",
    "fault",
    "collect",
    "fig3",
    "fig4",
    "baseline_ratios",
    "baseline_sweep",
    "baseline_sweep_figure",
    "forest",
    "identification",
    "servo",
    "identified",
    "cost",
    "report",
    *REAL_MOTION,
}


def test_code_change_reruns_the_stages_that_use_it(tmp_path, tiny_config_file):
    # A copy of the workflow, so that its package files can be edited without touching the repo.
    copy = copy_pipeline(tmp_path / "repo", numba_cache=True)
    work = tmp_path / "work"
    work.mkdir()

    def smk(*extra):
        args = ["-s", str(copy / "Snakefile"), "-d", str(work), "--cores", "2"]
        args += ["--config", f"configfile={tiny_config_file}", *extra]
        return run(["snakemake", *args], cwd=work)

    def planned():
        res = smk("-n")
        text = res.stdout + res.stderr
        if "Nothing to be done" in text:
            return set()
        return set(re.findall(r"^rule (\w+):", text, flags=re.M)) - {"all"}

    def build():
        res = smk()
        assert res.returncode == 0, res.stderr

    def settle():
        # Mark what the edit made stale as up to date, without running it: the next edit's
        # plan then shows that edit's stages alone.
        res = smk("--touch")
        assert res.returncode == 0, res.stderr
        assert planned() == set()

    def edit(module):
        time.sleep(0.05)
        with open(copy / "src" / "aptrack" / module, "a") as fh:
            fh.write("# an edit\n")

    build()
    assert planned() == set()

    edit("plots.py")
    assert planned() == {
        "fig3", "fig4", "fig4_closed", "forest", "trajectory_figure", "airborne_figure",
        "baseline_sweep_figure", "identification", "servo", "identified", "report",
    }
    settle()
    edit("particle.py")
    assert planned() == {
        "compile",
        "tune",
        "track",
        "metrics",
        "sweep_track",
        "sweep",
        "fault",
        "collect",
        "fig4",
        "closed",
        "closed_metrics",
        "tab1",
        "fig4_closed",
        "closed_sweep",
        "airborne",
        "airborne_figure",
        "baseline_ratios",
        "baseline_sweep",
        "baseline_sweep_figure",
        "forest",
        "airborne_handover",
        "identification",
        # The servo's module (loop) and the cost's (speed) import the trackers; the identified
        # (a, b) are read from the rls_pf's tracks.
        "servo",
        "identified",
        "cost",
        "report",
        # The real-motion rules' modules (realmotion, experiment) import the trackers, so
        # particle.py too.
        *REAL_MOTION,
    }
    settle()
    edit("scenario.py")
    assert planned() == EVERYTHING


def test_cli_rebuild_is_byte_identical(built, tmp_path):
    workdir, configfile, _ = built
    out = tmp_path / "scenario.csv"
    run(
        [
            sys.executable,
            "-m",
            "aptrack",
            "scenario",
            "--config",
            str(configfile),
            "--out",
            str(out),
        ],
        tmp_path,
        check=True,
    )
    assert out.read_bytes() == (workdir / "data" / "scenario.csv").read_bytes()


BAD_CONFIGS = {
    # An old config setting the frame period in the wall's section (negative h: test_config).
    "moved-h": ("scenario:\n", "scenario:\n  h: 0.02\n", "scenario.h"),
    "unknown-key": ("seed:", "colour: red\nseed:", "colour"),
    "string-number": ("L_m: 10.0", "L_m: ten", "scenario.geometry.L_m"),
    "nan": ("meas_std_mrad: 0.2", "meas_std_mrad: .nan", "measurement.meas_std_mrad"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_stops_cli_and_snakefile(tmp_path, case):
    old, new, key = BAD_CONFIGS[case]
    text = (REPO / "config" / "config.yaml").read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    cli = run(
        [sys.executable, "-m", "aptrack", "scenario", "--config", str(bad), "--out", "data/s.csv"],
        tmp_path,
    )
    smk = snakemake(tmp_path, bad)
    for res in (cli, smk):
        assert res.returncode != 0
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert lines == [lines[0]] and lines[0].startswith(f"config error: {key}: "), res.stderr
        assert "Traceback" not in res.stderr + res.stdout
    assert not any((tmp_path / d).exists() for d in ("data", "figures", "report"))


def _bad_config_cases():
    from test_config import BAD

    return BAD


@pytest.mark.parametrize(
    ("what", "mutate", "key"), _bad_config_cases(), ids=[c[0] for c in _bad_config_cases()]
)
def test_every_bad_value_stops_cli_and_snakefile(tmp_path, default_config, what, mutate, key):
    """Each of test_config's bad values, written to a file, through the CLI and the Snakefile."""
    import copy

    cfg = copy.deepcopy(default_config)
    mutate(cfg)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg, sort_keys=False))
    cli = run(
        [sys.executable, "-m", "aptrack", "scenario", "--config", str(bad), "--out", "data/s.csv"],
        tmp_path,
    )
    smk = snakemake(tmp_path, bad)
    for res in (cli, smk):
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert res.returncode != 0, what
        assert len(lines) == 1 and lines[0].startswith(f"config error: {key}: "), res.stderr
        assert "Traceback" not in res.stderr + res.stdout
    assert not any((tmp_path / d).exists() for d in ("data", "figures", "report"))


def test_snakemakes_own_configfile_merges_over_the_default(tmp_path, default_config):
    """`snakemake --configfile FILE`: merged over config/config.yaml, validated the same way."""

    def smk(*extra):
        args = ["-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--cores", "1", *extra]
        return run(["snakemake", *args], cwd=tmp_path)

    same = tmp_path / "copy.yaml"
    same.write_text((REPO / "config" / "config.yaml").read_text())
    res = smk("--configfile", str(same), "-n")
    assert res.returncode == 0, res.stderr
    planned = set(re.findall(r"^rule (\w+):", res.stdout, flags=re.M)) - {"all"}
    # A fresh directory: the kernels' warm-up too; and the default's trajectories' closed loop
    # and its recorded flight's second interpolation, which the tiny config leaves out.
    default_only = {"trajectory_closed", "trajectory_closed_metrics", "trajectory_interpolation"}
    assert planned == EVERYTHING | {"compile"} | default_only
    # A partial file changes only what it names; the jobs get both files, merged in order.
    partial = tmp_path / "partial.yaml"
    partial.write_text("monte_carlo: {runs: 10}\n")
    res = smk("--configfile", str(partial), "-n", "--printshellcmds")
    assert res.returncode == 0, res.stderr
    for bad_text, key in (
        ("trackers: {n_particles: 0}\n", "trackers.n_particles"),
        ("metrics: {fov_mrad: .nan}\n", "metrics.fov_mrad"),
        ("variants: {kalman: {method: kalman, n_particles: 5}}\n", "variants.kalman.n_particles"),
    ):
        bad = tmp_path / "bad.yaml"
        bad.write_text(bad_text)
        res = smk("--configfile", str(bad))
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert res.returncode == 2, res.stderr
        assert len(lines) == 1 and lines[0].startswith(f"config error: {key}: "), res.stderr
        assert not any((tmp_path / d).exists() for d in ("data", "figures", "report"))
    res = smk("--config", "seed=3", "-n")
    assert res.returncode == 2 and res.stderr.startswith("config error: seed: "), res.stderr


def test_cli_reads_config_files_merged(tmp_path):
    partial = tmp_path / "partial.yaml"
    partial.write_text("monte_carlo: {runs: 10}\n")
    spec = os.pathsep.join([str(REPO / "config" / "config.yaml"), str(partial)])
    res = run([sys.executable, "-m", "aptrack", "validate", "--config", spec], tmp_path)
    assert res.returncode == 0, res.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("monte_carlo: {runs: 0}\n")
    spec = os.pathsep.join([str(REPO / "config" / "config.yaml"), str(bad)])
    res = run([sys.executable, "-m", "aptrack", "validate", "--config", spec], tmp_path)
    assert res.returncode == 2 and res.stderr.startswith("config error: monte_carlo.runs: ")
