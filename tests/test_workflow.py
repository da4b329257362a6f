"""The README's rule graph is the Snakefile's (``make dag`` rewrites it)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

from conftest import REPO


def _rulegraph_module():
    spec = importlib.util.spec_from_file_location("rulegraph", REPO / "scripts" / "rulegraph.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_rule_graph_is_current(tmp_path):
    rulegraph = _rulegraph_module()
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    res = subprocess.run(
        ["snakemake", "-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--rulegraph",
         "mermaid-js"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )
    assert res.returncode == 0, res.stderr
    block = rulegraph.readme_block((REPO / "README.md").read_text())
    assert block == rulegraph.compact(res.stdout), "README's rule graph is stale: run `make dag`"
