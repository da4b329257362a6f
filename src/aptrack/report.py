"""The report: executing ``notebooks/report.py`` into self-contained HTML, and its helpers.

The notebook only calls the package; the helpers here turn data into the HTML tables and the
provenance block it shows. :func:`render` runs the jupytext notebook with nbclient (the kernel
starts in the pipeline's working directory and finds the config through ``APTRACK_CONFIG``) and
exports it with nbconvert, images embedded, so the HTML opens offline.
"""

from __future__ import annotations

import csv
import html
import os
import platform
import subprocess
import sys
from collections.abc import Iterable, Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from . import config as config_mod

PAPER_TAB1 = config_mod.REPO / "data" / "paper" / "tab1.csv"
PACKAGES = (
    "aptrack",
    "numpy",
    "scipy",
    "filterpy",
    "control",
    "matplotlib",
    "snakemake",
    "nbconvert",
    "nbclient",
    "jupytext",
)


def config_path() -> Path:
    """The config the report describes: ``$APTRACK_CONFIG``, else the default."""
    return Path(os.environ.get("APTRACK_CONFIG", config_mod.DEFAULT_CONFIG))


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def paper_tab1(path: str | Path = PAPER_TAB1) -> list[dict[str, str]]:
    """Tab. 1 as printed in the paper (``data/paper/tab1.csv``)."""
    return read_csv(path)


class HTML:
    """A fragment of HTML that Jupyter displays as such (``_repr_html_``)."""

    def __init__(self, text: str):
        self.text = text

    def _repr_html_(self) -> str:
        return self.text

    def __str__(self) -> str:
        return self.text


def table(
    rows: Iterable[Mapping[str, Any]],
    columns: Sequence[str] | Mapping[str, str],
    caption: str | None = None,
) -> HTML:
    """An HTML table of ``rows`` with the given columns (a mapping renames their headers)."""
    heads = dict(columns) if isinstance(columns, Mapping) else {c: c for c in columns}
    out = ['<table class="aptrack">']
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in heads.values()) + "</tr>")
    for row in rows:
        cells = "".join(f"<td>{html.escape(str(row.get(c, '')))}</td>" for c in heads)
        out.append(f"<tr>{cells}</tr>")
    out.append("</table>")
    return HTML("\n".join(out))


def _git(*args: str) -> str | None:
    try:
        res = subprocess.run(
            ["git", *args], cwd=config_mod.REPO, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def provenance(cfg: Mapping[str, Any], path: str | Path) -> list[dict[str, str]]:
    """Where the report comes from: commit, dirty tree, Python, packages, config hash."""
    commit = _git("rev-parse", "HEAD") or "unknown (not a git checkout)"
    status = _git("status", "--porcelain", "--untracked-files=no")
    dirty = "unknown" if status is None else ("yes" if status else "no")
    rows = [
        {"item": "git commit", "value": commit},
        {"item": "uncommitted changes to tracked files", "value": dirty},
        {"item": "config file", "value": str(path)},
        {"item": "config sha256 (canonical JSON)", "value": config_mod.config_hash(cfg)},
        {"item": "Python", "value": f"{sys.version.split()[0]} ({platform.platform()})"},
    ]
    for name in PACKAGES:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:
            version = "not installed"
        rows.append({"item": name, "value": version})
    return rows


def render(
    notebook: str | Path,
    out_html: str | Path,
    *,
    config_path: str | Path,
    ipynb: str | Path | None = None,
    timeout: int = 1200,
) -> None:
    """Execute a jupytext notebook and write it as self-contained HTML.

    Parameters
    ----------
    notebook
        The jupytext percent-format source (``notebooks/report.py``).
    out_html
        Where to write the HTML (figures embedded as data URIs).
    config_path
        The config the notebook reads, passed through ``APTRACK_CONFIG``.
    ipynb
        If given, also write the executed notebook there.
    timeout
        Per-cell execution limit, s.
    """
    import jupytext
    import nbformat
    from nbclient import NotebookClient
    from nbconvert import HTMLExporter

    from .cli import atomic_path

    nb = jupytext.read(notebook)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python", "language": "python"}
    os.environ["APTRACK_CONFIG"] = str(Path(config_path).resolve())
    # The kernel is this interpreter, so the report runs on the pipeline's own environment.
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": os.getcwd()}},
    )
    client.kernel_manager_class = _kernel_manager()
    client.execute()
    exporter = HTMLExporter(template_name="lab", embed_images=True)
    # No MathJax or require.js from a CDN: the report must read the same offline.
    exporter.mathjax_url = ""
    exporter.require_js_url = ""
    exporter.mermaid_js_url = ""
    exporter.mermaid_layout_elk_js_url = ""
    body, _ = exporter.from_notebook_node(nb)
    with atomic_path(out_html) as tmp:
        tmp.write_text(body)
    if ipynb:
        with atomic_path(ipynb) as tmp:
            nbformat.write(nb, tmp)


def _kernel_manager():
    from jupyter_client.manager import KernelManager

    class ThisPythonKernel(KernelManager):
        """Start the kernel with this interpreter, whatever kernelspecs are installed."""

        def format_kernel_cmd(self, extra_arguments=None):
            return [sys.executable, "-m", "ipykernel_launcher", "-f", self.connection_file]

    return ThisPythonKernel
