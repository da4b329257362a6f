"""The rules' code inputs: derived from the imports, and covering what each subcommand imports."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from conftest import REPO

from aptrack import deps

STOP = ("aptrack.cli", "aptrack.config")
BASE = {"aptrack", "aptrack.__main__", "aptrack.cli", "aptrack.config"}


def _balanced(text: str, i: int) -> str:
    """The parenthesised text opening at ``text[i]`` (a call's arguments, nested calls and all)."""
    depth = 0
    for j in range(i, len(text)):
        depth += {"(": 1, ")": -1}.get(text[j], 0)
        if depth == 0:
            return text[i : j + 1]
    raise AssertionError(f"unbalanced parentheses from {text[i:i + 40]!r}")


def _rules():
    """Each rule of the Snakefile: its name, the entries of its ``code(...)`` and its command."""
    text = (REPO / "Snakefile").read_text()
    blocks = re.split(r"^rule (\w+):", text, flags=re.M)[1:]
    out = []
    for name, body in zip(blocks[::2], blocks[1::2], strict=True):
        command = re.search(r"python -m aptrack ([\w-]+)", body)
        if command is None:
            continue
        start = body.find("code(")
        assert start >= 0, f"rule {name} runs the package but has no code() input"
        call = _balanced(body, start + len("code"))
        args = ast.parse(f"code{call}", mode="eval").body.args
        entries = tuple(ast.literal_eval(a) for a in args)
        out.append((name, entries, command.group(1)))
    return out


RULES = _rules()


def test_every_rule_that_runs_the_package_is_checked():
    assert {"scenario", "track", "report", "fig3", "collect"} <= {r[0] for r in RULES}


@pytest.mark.parametrize(("rule", "entries", "command"), RULES, ids=[r[0] for r in RULES])
def test_rule_inputs_cover_its_subcommands_imports(rule, entries, command):
    files = deps.files("store.py", "rng.py", *entries, base=REPO, stop=STOP)
    names = {deps.module_name(Path(f)) for f in files} | BASE
    missing = deps.command_modules(command) - names
    assert not missing, f"rule {rule}: name {sorted(missing)} in its code() (its CLI imports them)"


def test_files_follow_imports_transitively():
    names = {deps.module_name(Path(f)) for f in deps.files("experiment.py")}
    # experiment -> trackers -> rls_pf -> fastpf (inside a function) -> model
    assert {"aptrack.trackers.rls_pf", "aptrack.fastpf", "aptrack.model"} <= names
    assert "aptrack.plots" not in names


def test_stop_lists_a_module_without_following_it():
    names = {
        deps.module_name(Path(f))
        for f in deps.files("config.py", stop=["aptrack.config"])
    }
    assert names == {"aptrack", "aptrack.config"}


def test_a_script_outside_the_package_gives_what_it_imports():
    names = {
        deps.module_name(Path(f))
        for f in deps.files("notebooks/report.py", base=REPO, stop=STOP)
    }
    assert {"aptrack.report", "aptrack.narrative", "aptrack.realmotion"} <= names
    # The report times nothing and draws no figure itself: its jobs (cost, servo) do.
    assert not {"aptrack.speed", "aptrack.plots"} & names
