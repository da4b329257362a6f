"""Resilience of the pipeline: a killed run loses nothing and resumes to the same bytes,
and two runs at once do not interfere.

Each pipeline runs the way ``make report`` runs it (the Makefile's own recipe, with the venv's
bin first on PATH, 2 cores) in its own copy of the pipeline's files. Every copy imports the
package from one snapshot of src/ (PYTHONPATH), so that edits to the working tree during the
tests cannot change the numbers between two runs that are compared, and so that the pipelines
share what two pipelines run from one checkout share: the package and numba's on-disk cache
beside it. The byte-identical rebuild of an undisturbed run is test_pipeline's.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from conftest import CONFIG, REPO, copy_pipeline, tiny_config

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
# The track job the kill aims at, made slow in the config below.
SLOW_VARIANT = "rls_pf_fixed"
TIMEOUT = 900


def resilience_config() -> dict:
    """The tiny config with one track job of a few seconds: the PF with identification off (a
    variant no sweep or fault scenario runs) on 200 000 particles."""
    cfg = tiny_config(yaml.safe_load(CONFIG.read_text()))
    cfg["variants"][SLOW_VARIANT] = {**cfg["variants"][SLOW_VARIANT], "n_particles": 200_000}
    # One sweep point and one fault scenario: every rule still runs, in half the jobs (each
    # pipeline here is run five times over).
    cfg["sweeps"]["points"] = {"default": [{}]}
    cfg["faults"]["scenarios"] = {
        "none": cfg["faults"]["scenarios"]["none"],
        "blackout": cfg["faults"]["scenarios"]["blackout"],
    }
    return cfg


def make_report_args(configfile: Path) -> list[str]:
    """The Makefile's ``report`` recipe as an argument list, on 2 cores (its unlock-stale
    prerequisite is run separately where a test needs it)."""
    text = (REPO / "Makefile").read_text()
    recipe = re.search(r"^report:.*\n\t((?:.*\\\n\t+)*.*[^\\])$", text, flags=re.M).group(1)
    recipe = re.sub(r"\\\n\t+", " ", recipe)  # the recipe's continued lines
    recipe = recipe.replace("$(RUN)", "").replace("$(CORES)", "2")
    recipe = recipe.replace("$(CONFIG)", shlex.quote(str(configfile)))
    assert "$(" not in recipe, recipe
    args = shlex.split(recipe)
    assert args[0] == "snakemake", recipe
    return args


class Pipelines:
    """Pipeline directories that share one snapshot of the package."""

    def __init__(self, root: Path, configfile: Path, source: Path = REPO):
        self.root = root
        self.configfile = configfile
        self.snapshot = copy_pipeline(root / "snapshot", source)
        self.env = {
            **os.environ,
            "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
            "PYTHONPATH": str(self.snapshot / "src"),
        }

    def workdir(self, name: str) -> Path:
        return copy_pipeline(self.root / name, self.snapshot)

    def args(self, *extra: str) -> list[str]:
        return [*make_report_args(self.configfile), *extra]

    def run(self, workdir: Path, *extra: str, args=None) -> subprocess.CompletedProcess:
        return subprocess.run(
            args or self.args(*extra),
            cwd=workdir,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )

    def start(self, workdir: Path) -> subprocess.Popen:
        """The pipeline in the background, in a process group of its own."""
        with open(workdir / "snakemake.out", "w") as out:  # the child keeps its own descriptor
            return subprocess.Popen(
                self.args(),
                cwd=workdir,
                env=self.env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )


def tree(workdir: Path, part: str) -> dict[str, bytes]:
    """Every file under workdir/part (hidden ones too), by relative path."""
    base = workdir / part
    return {
        str(p.relative_to(workdir)): p.read_bytes() for p in sorted(base.rglob("*")) if p.is_file()
    }


def assert_same_tree(a: Path, b: Path, part: str) -> None:
    ta, tb = tree(a, part), tree(b, part)
    assert ta, f"{a / part} is empty"
    assert sorted(ta) == sorted(tb), (part, sorted(set(ta) ^ set(tb)))
    differ = [name for name in ta if ta[name] != tb[name]]
    assert not differ, differ


def damaged_files(workdir: Path) -> list[str]:
    """Files under data/ that are not whole: an archive that does not load, a CSV that does
    not parse into a header and rows of its width, a JSON file that does not parse, a temporary
    or unknown file."""
    bad = []
    for path in sorted((workdir / "data").rglob("*")):
        if not path.is_file() or "paper" in path.relative_to(workdir / "data").parts[:1]:
            continue
        name = str(path.relative_to(workdir))
        if path.name.startswith("."):
            bad.append(f"{name}: temporary file left behind")
        elif path.suffix == ".npz":
            try:
                with np.load(path, allow_pickle=False) as data:
                    for key in data.files:
                        data[key]
                    if not data.files:
                        bad.append(f"{name}: empty archive")
            except Exception as err:  # any failure to read is the finding
                bad.append(f"{name}: {type(err).__name__}: {err}")
        elif path.suffix == ".csv":
            text = path.read_text()
            rows = list(csv.reader(text.splitlines()))
            # A table may be empty (a header alone: no trajectory runs the closed loop, say);
            # a cut-off one ends mid-line or has rows of the wrong width.
            if not text.endswith("\n") or not rows or any(len(r) != len(rows[0]) for r in rows):
                bad.append(f"{name}: truncated or ragged CSV")
        elif path.suffix == ".json":
            try:
                json.loads(path.read_text())
            except ValueError as err:  # a cut-off file does not parse
                bad.append(f"{name}: {err}")
        else:
            bad.append(f"{name}: unexpected file")
    return bad


def processes_in(workdir: Path) -> list[int]:
    """Processes whose working directory is workdir (Linux /proc)."""
    workdir = Path(os.path.realpath(workdir))
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if Path(os.readlink(entry / "cwd")) == workdir:
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


def normalised_report(workdir: Path) -> tuple[str, dict]:
    """report.html and report.ipynb without what is known to differ from run to run: random
    cell ids, nbclient's execution timestamps, object addresses in text/plain reprs, and the
    cost-per-step section (times measured while the report is built)."""
    html = (workdir / "report" / "report.html").read_text()
    html = re.sub(r"cell-id=[0-9a-f-]+", "cell-id=", html)
    html = re.sub(r'<h2 id="cost">.*?</section>', "", html, flags=re.S)
    nb = json.loads((workdir / "report" / "report.ipynb").read_text())
    for cell in nb["cells"]:
        cell.pop("id", None)
        cell.get("metadata", {}).pop("execution", None)
        # The sections are the outputs of one cell: drop the cost section's alone.
        cell["outputs"] = [
            o for o in cell.get("outputs", [])
            if '<h2 id="cost">' not in "".join(o.get("data", {}).get("text/html", ""))
        ]
    text = re.sub(r" at 0x[0-9a-f]+>", " at 0x>", json.dumps(nb, sort_keys=True))
    return html, json.loads(text)


# --------------------------------------------------------------------------------------------
# The runs
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pipelines(tmp_path_factory) -> Pipelines:
    root = tmp_path_factory.mktemp("resilience")
    configfile = root / "resilience.yaml"
    configfile.write_text(yaml.safe_dump(resilience_config(), sort_keys=False))
    return Pipelines(root, configfile)


@pytest.fixture(scope="module")
def reference(pipelines) -> Path:
    """An uninterrupted run (it also fills the snapshot's numba cache)."""
    work = pipelines.workdir("reference")
    res = pipelines.run(work)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return work


@pytest.fixture(scope="module")
def killed(pipelines, reference) -> SimpleNamespace:
    """A run killed (SIGKILL to its whole process group) inside its slow track job, then
    resumed."""
    work = pipelines.workdir("killed")
    proc = pipelines.start(work)
    log = work / "logs" / "track" / f"{SLOW_VARIANT}.log"
    output = work / "data" / "tracks" / f"{SLOW_VARIANT}.npz"

    def running():
        # A job's log is created when it starts, its output (atomically) when it ends.
        return log.exists() and not output.exists()

    deadline = time.monotonic() + TIMEOUT
    while not running():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the {SLOW_VARIANT} track job was never seen running")
        time.sleep(0.02)
    time.sleep(1.5)  # past the job's imports (~1 s), inside its filter (~3-5 s)
    at_kill = running()
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    time.sleep(0.5)
    survivors = processes_in(work)
    for pid in survivors:
        os.kill(pid, signal.SIGKILL)
    damaged = damaged_files(work)
    locked = any((work / ".snakemake" / "locks").glob("*"))
    # What `make report` does again: its unlock-stale prerequisite, then the recipe.
    unlock = subprocess.run(
        ["make", "-s", "-f", str(REPO / "Makefile"), "unlock-stale"],
        cwd=work,
        env=pipelines.env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    resumed = pipelines.run(work)
    return SimpleNamespace(
        work=work,
        at_kill=at_kill,
        survivors=survivors,
        damaged=damaged,
        locked=locked,
        unlock=unlock,
        resumed=resumed,
    )


@pytest.fixture(scope="module")
def parallel(tmp_path_factory, pipelines) -> list[tuple[Path, subprocess.CompletedProcess]]:
    """Two pipelines at once, same config, two directories, sharing one package snapshot whose
    numba cache is cold: both compile and write the cache at the same time."""
    # The same code as the reference run's: a copy of its snapshot, without the cache.
    cold = Pipelines(tmp_path_factory.mktemp("parallel"), pipelines.configfile, pipelines.snapshot)
    works = [cold.workdir(name) for name in ("first", "second")]
    procs = [cold.start(w) for w in works]
    out = []
    for w, p in zip(works, procs, strict=True):
        try:
            rc = p.wait(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            raise
        out.append(
            (w, subprocess.CompletedProcess(p.args, rc, (w / "snakemake.out").read_text(), ""))
        )
    return out


# --------------------------------------------------------------------------------------------
# Kill and resume
# --------------------------------------------------------------------------------------------


def test_kill_lands_inside_a_track_job(killed):
    assert killed.at_kill, "the track job ended before the kill: make it longer"
    # The process group takes every job with it: nothing keeps writing after the kill.
    assert killed.survivors == []


def test_kill_leaves_no_partial_file(killed):
    # Outputs are written to a temporary name and renamed (cli.atomic_path): what is under
    # data/ after a SIGKILL is either whole or absent.
    assert killed.damaged == []


def test_rerun_after_a_kill_removes_the_stale_lock(killed):
    """After a SIGKILL, Snakemake's lock is left behind; `make report` removes it (no Snakemake
    process runs in the directory), says so in one line, and runs again with
    --rerun-incomplete (a job killed after its output was renamed into place leaves that output
    marked incomplete)."""
    assert killed.locked, "the kill left no lock: the test no longer tests the stale-lock path"
    assert killed.unlock.returncode == 0, killed.unlock.stderr[-3000:]
    assert "removing the lock of an interrupted run" in killed.unlock.stdout
    assert not any((killed.work / ".snakemake" / "locks").glob("*.lock"))
    assert "--rerun-incomplete" in make_report_args(Path("x.yaml"))


def test_resumed_run_matches_an_uninterrupted_one(killed, reference):
    res = killed.resumed
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert damaged_files(killed.work) == []
    for part in ("data", "figures"):
        assert_same_tree(killed.work, reference, part)
    assert sorted(tree(killed.work, "report")) == sorted(tree(reference, "report"))


def test_resumed_report_matches_up_to_ids_and_timings(killed, reference):
    assert killed.resumed.returncode == 0
    html, nb = normalised_report(killed.work)
    html_ref, nb_ref = normalised_report(reference)
    assert html == html_ref
    assert nb == nb_ref


def test_next_run_removes_a_killed_writers_temporary_file(tmp_path):
    # What `python -m aptrack measure` leaves when killed 0.34-0.36 s into a default-config run
    # (measured: an empty, then a 144 kB part of the 9.7 MB archive), here for the scenario.
    data = tmp_path / "data"
    data.mkdir()
    (data / ".scenario.csv.k1lled00.csv").write_text("t,azimuth\n0.0,")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    args = ["-m", "aptrack", "scenario", "--config", str(CONFIG), "--out", "data/scenario.csv"]
    res = subprocess.run(
        [sys.executable, *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert res.returncode == 0, res.stderr
    assert damaged_files(tmp_path) == []


@pytest.mark.xfail(
    strict=True,
    reason="report.html carries random cell ids (jupytext/nbformat give each cell a random id); "
    "report.ipynb those, nbclient's execution timestamps and text/plain reprs with object "
    "addresses ('<aptrack.report.HTML at 0x...>')",
)
def test_report_is_byte_identical(killed, reference):
    assert killed.resumed.returncode == 0
    assert_same_tree(killed.work, reference, "report")


# --------------------------------------------------------------------------------------------
# Two pipelines at once
# --------------------------------------------------------------------------------------------


def test_two_pipelines_at_once(parallel, reference):
    for work, res in parallel:
        assert res.returncode == 0, res.stdout[-3000:]
        assert damaged_files(work) == []
    (first, _), (second, _) = parallel
    for part in ("data", "figures"):
        assert_same_tree(first, second, part)
        # ...and the same as a run on its own (whose numba code came from a cold cache too).
        assert_same_tree(first, reference, part)
    assert normalised_report(first) == normalised_report(second) == normalised_report(reference)
