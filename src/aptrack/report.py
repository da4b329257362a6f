"""The report: executing ``notebooks/report.py`` into self-contained HTML, and its helpers.

The notebook only calls the package; the helpers here turn data into the HTML tables and the
provenance block it shows. :func:`render` runs the jupytext notebook with nbclient (the kernel
starts in the pipeline's working directory and finds the config through ``APTRACK_CONFIG``) and
exports it with nbconvert, images embedded, so the HTML opens offline.
"""

from __future__ import annotations

import html
import math
import os
import platform
import subprocess
import sys
from collections.abc import Iterable, Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from . import configbase
from .store import read_csv

PAPER_TAB1 = configbase.REPO / "data" / "paper" / "tab1.csv"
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
    return Path(os.environ.get("APTRACK_CONFIG", configbase.DEFAULT_CONFIG))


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
            ["git", *args], cwd=configbase.REPO, capture_output=True, text=True, timeout=10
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
        {"item": "config file", "value": configbase.describe_paths(path)},
        {"item": "config sha256 (canonical JSON)", "value": configbase.config_hash(cfg)},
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

    from .store import atomic_path

    nb = jupytext.read(notebook)
    # The page's title: the notebook's own, else its first heading (nbconvert would say
    # "Notebook").
    nb.metadata.setdefault("title", notebook_title(nb))
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python", "language": "python"}
    os.environ["APTRACK_CONFIG"] = os.pathsep.join(
        str(p.resolve()) for p in configbase.split_paths(config_path)
    )
    # The kernel is this interpreter, so the report runs on the pipeline's own environment.
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": os.getcwd()}},
    )
    client.kernel_manager_class = _kernel_manager()
    client.execute()
    # A report for readers: the notebook's code stays in notebooks/report.py and the .ipynb.
    exporter = HTMLExporter(
        template_name="lab",
        embed_images=True,
        exclude_input=True,
        exclude_input_prompt=True,
        exclude_output_prompt=True,
    )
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


def notebook_title(nb: Any) -> str:
    """A notebook's title: its metadata's ``title``, else the text of its first ``#`` heading."""
    if nb.metadata.get("title"):
        return str(nb.metadata["title"])
    for cell in nb.cells:
        if cell.cell_type != "markdown":
            continue
        for line in cell.source.splitlines():
            if line.startswith("# "):
                return line[2:].strip()
    return Path(str(nb.metadata.get("jupytext", {}).get("path", "report"))).stem


def _kernel_manager():
    from jupyter_client.manager import KernelManager

    class ThisPythonKernel(KernelManager):
        """Start the kernel with this interpreter, whatever kernelspecs are installed."""

        def format_kernel_cmd(self, extra_arguments=None):
            return [sys.executable, "-m", "ipykernel_launcher", "-f", self.connection_file]

    return ThisPythonKernel


def _decimals(x: float, significant: int) -> int:
    """Decimals that show ``x`` to the given significant digits (none for large numbers)."""
    if x == 0 or not math.isfinite(x):
        return 0
    return max(0, significant - 1 - math.floor(math.log10(abs(x))))


def _wide(*xs: float) -> bool:
    """Whether fixed-point notation would be unreadable: very large or very small magnitudes."""
    big = max(abs(x) for x in xs)
    return big >= 1e5 or 0 < big < 1e-3


def fmt(x: float, digits: int | None = None) -> str:
    """A number for prose and tables, to three significant digits (``digits``: fixed decimals).

    ``fmt(0.3256217657) == "0.326"``, ``fmt(12.34) == "12.3"``, ``fmt(4.2e6) == "4.20e+06"``.
    """
    if digits is not None:
        return f"{x:.{digits}f}"
    if not math.isfinite(x):
        return str(x)
    if _wide(x):
        return f"{x:.2e}"
    return f"{x:.{_decimals(x, 3)}f}"


def with_ci(mean: float, lo: float, hi: float, digits: int | None = None) -> str:
    """``mean [lo, hi]``, all three to the same decimal place: the interval's precision.

    By default the place is the coarser of two significant digits of the interval's half-width
    and three significant digits of the largest of the three numbers, so that no digit is shown
    that the interval says is noise (``2.834 [2.801, 2.867]`` reads ``2.83 [2.80, 2.87]``).
    ``digits`` sets fixed decimals instead.
    """
    values = (mean, lo, hi)
    if digits is None:
        if not all(math.isfinite(v) for v in values):
            return f"{fmt(mean)} [{fmt(lo)}, {fmt(hi)}]"
        if _wide(*values):
            return f"{mean:.2e} [{lo:.2e}, {hi:.2e}]"
        half = (hi - lo) / 2
        digits = _decimals(max(map(abs, values)), 3)
        if half > 0:
            digits = min(digits, _decimals(half, 2))
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def tab1_table(tab1: list[dict[str, str]], ratios: list[dict[str, str]], axis: str) -> list[dict]:
    """Tab. 1 side by side: paper vs ours for both trackers, and the Kalman / PF ratio."""
    ratio = {
        r["indicator"]: r
        for r in ratios
        if r["numerator"] == "kalman" and r["denominator"] == "rls_pf" and r["axis"] == axis
    }
    rows = []
    labels = {p["indicator"]: (p["label"], p["unit"]) for p in paper_tab1()}
    for ind in [r["indicator"] for r in tab1 if r["tracker"] == "rls_pf"]:
        pf = next(r for r in tab1 if r["indicator"] == ind and r["tracker"] == "rls_pf")
        kf = next(r for r in tab1 if r["indicator"] == ind and r["tracker"] == "kalman")
        r = ratio[ind]
        label, unit = labels[ind]
        rows.append(
            {
                "indicator": f"{label} / {unit}",
                "PF paper": pf["paper"],
                "PF ours [95% CI]": with_ci(
                    float(pf["mean"]), float(pf["ci_low"]), float(pf["ci_high"])
                ),
                "Kalman paper": kf["paper"],
                "Kalman ours [95% CI]": with_ci(
                    float(kf["mean"]), float(kf["ci_low"]), float(kf["ci_high"])
                ),
                "Kalman/PF paper": fmt(float(kf["paper"]) / float(pf["paper"])),
                "Kalman/PF ours [95% CI]": with_ci(
                    float(r["ratio"]), float(r["ci_low"]), float(r["ci_high"])
                ),
            }
        )
    return rows


def ratio_verdict(lo: float, hi: float) -> str:
    """Whether a Kalman / PF ratio's CI says the PF is better (> 1), worse (< 1) or neither."""
    if lo > 1.0:
        return "PF better"
    if hi < 1.0:
        return "Kalman better"
    return "no significant difference"


#: The window after each segment join over which "when the motion form changes" is judged, s.
JOIN_WINDOW_S = 3.0
#: Tab. 1's indicators, in the paper's order, with the words of their claims.
CLAIM_INDICATORS = {
    "error_margin": "a smaller error margin",
    "rmse": "a smaller RMSE",
    "response_time": "a shorter response time",
    "lose_tracking": "less time out of lock",
}


def loop_facts(ctx: Any, loop: str) -> dict[str, Any]:
    """The measured facts of one loop for the claims Tab. 1 does not cover.

    ``ctx`` gives ``errors(loop, tracker)`` (per run, the Tab. 1 error in rad, or None where
    the tracker did not run in that loop), ``meas["t"]`` and ``traj.segment_starts`` (the
    trajectory's segment marks). Returns ``below2`` (rls_pf's mean fraction of samples with an
    error below 2 mrad after the first second), ``join_max`` (mean over runs of the largest
    error within :data:`JOIN_WINDOW_S` after the joins, mrad, per tracker) and
    ``join_window``; None for what was not run.
    """
    import numpy as np

    from . import evaluate

    t = ctx.meas["t"]
    pf = ctx.errors(loop, "rls_pf")
    below2 = None if pf is None else float(np.mean(evaluate.fraction_below(pf, t, 2e-3, 1.0)))
    join = {}
    for tracker in ("rls_pf", "kalman"):
        err = ctx.errors(loop, tracker)
        join[tracker] = None if err is None else 1e3 * float(
            np.mean(evaluate.join_max_error(err, t, ctx.traj.segment_starts, JOIN_WINDOW_S))
        )
    return {"below2": below2, "join_max": join, "join_window": JOIN_WINDOW_S}


def _find(rows, **match):
    return next((r for r in rows if all(r[k] == v for k, v in match.items())), None)


def _judged(lo: float, hi: float, better: str = "PF better") -> str:
    verdict = ratio_verdict(lo, hi)
    if verdict == better:
        return "reproduced"
    return f"not reproduced ({verdict})" if verdict != "no significant difference" else (
        "not reproduced (no significant difference)"
    )


def _zero_everywhere(*rows: Mapping[str, str]) -> bool:
    """Every run scored 0 (mean and CI at 0): an indicator its loop cannot test."""
    return all(float(r["mean"]) == 0 and float(r["ci_high"]) == 0 for r in rows)


def claims(
    loops: Mapping[str, tuple[list[dict[str, str]], list[dict[str, str]], Mapping[str, Any]]],
    axis: str,
    fov_mrad: float,
    lead: str,
) -> list[dict[str, Any]]:
    """The paper's claims, each with our evidence and a verdict in every loop.

    Parameters
    ----------
    loops
        Per loop (``open``, ``closed``, in the report's order): its rows of paired ratios and of
        indicators on Tab. 1's runs (``data/main/*.csv`` or ``data/closed/*.csv``) and its
        :func:`loop_facts`.
    axis, fov_mrad
        The error Tab. 1 reports and the FOV.
    lead
        The loop whose verdicts lead (``loop.mode``): each row's ``verdict``.

    Returns
    -------
    list of dict
        One row per claim: ``claim``, ``paper``, and per loop ``{loop} evidence`` and
        ``{loop} verdict`` (``reproduced``, ``partly``, ``not reproduced (...)``,
        ``untestable (...)`` or ``not run``); ``verdict`` is the lead loop's.
    """
    printed = {p["indicator"]: p for p in paper_tab1()}
    rows: list[dict[str, Any]] = []

    def add(claim: str, paper: str, judge) -> None:
        row: dict[str, Any] = {"claim": claim, "paper": paper}
        for loop, (ratios, summary, facts) in loops.items():
            row[f"{loop} evidence"], row[f"{loop} verdict"] = judge(ratios, summary, facts)
        row["verdict"] = row[f"{lead} verdict"]
        rows.append(row)

    for ind, words in CLAIM_INDICATORS.items():
        p = printed[ind]

        def judge(ratios, summary, facts, ind=ind):
            r = _find(ratios, numerator="kalman", denominator="rls_pf", axis=axis, indicator=ind)
            pf = _find(summary, tracker="rls_pf", axis=axis, indicator=ind)
            kf = _find(summary, tracker="kalman", axis=axis, indicator=ind)
            if r is None or pf is None or kf is None:
                return "", "not run"
            if _zero_everywhere(pf, kf):
                return f"0 {pf['unit']} for both in every run", "untestable (0 by construction)"
            lo, hi = float(r["ci_low"]), float(r["ci_high"])
            return f"Kalman / PF {with_ci(float(r['ratio']), lo, hi)}", _judged(lo, hi)

        add(f"Tab. 1: the PF has {words} than the Kalman filter",
            f"{p['rls_pf']} vs {p['kalman']} {p['unit']} (Kalman / PF "
            f"{fmt(float(p['kalman']) / float(p['rls_pf']))})", judge)

    def lose(ratios, summary, facts):
        pf = _find(summary, tracker="rls_pf", axis=axis, indicator="lose_tracking")
        kf = _find(summary, tracker="kalman", axis=axis, indicator="lose_tracking")
        if pf is None or kf is None:
            return "", "not run"
        evidence = (f"rls_pf {fmt(float(pf['mean']))} s, kalman {fmt(float(kf['mean']))} s "
                    f"(means over {pf['runs']} runs)")
        if _zero_everywhere(pf, kf):
            return evidence, "untestable (0 by construction)"
        far = float(kf["ci_low"]) > 5 * max(float(pf["ci_high"]), 0.1)
        return evidence, "reproduced" if far else "not reproduced"

    add(f"the PF is out of lock for under a fifth of the Kalman filter's time ({fov_mrad:g} mrad "
        "FOV; judged: the Kalman's interval above five times the PF's)",
        f"{printed['lose_tracking']['rls_pf']} s vs {printed['lose_tracking']['kalman']} s", lose)

    def below(ratios, summary, facts):
        b = facts["below2"]
        if b is None:
            return "", "not run"
        evidence = (f"{fmt(100 * b, 1)}% of samples after the first second have a {axis} error "
                    "below 2 mrad")
        return evidence, "reproduced" if b >= 0.9 else ("partly" if b >= 0.5 else
                                                        "not reproduced")

    add("with the method the error is generally less than 2 mrad", "in the text", below)

    def joins(ratios, summary, facts):
        join = facts["join_max"]
        if join["rls_pf"] is None:
            return "", "not run"
        kf = "not run" if join["kalman"] is None else f"{fmt(join['kalman'])} mrad"
        evidence = (f"largest {axis} error in the {facts['join_window']:g} s after each join: "
                    f"rls_pf {fmt(join['rls_pf'])} mrad, kalman {kf} (mean over runs)")
        return evidence, "reproduced" if join["rls_pf"] <= fov_mrad else "not reproduced"

    add(f"when the motion form changes the error stays within {fov_mrad:g} mrad", "in the text",
        joins)

    def ident(ratios, summary, facts):
        r = _find(ratios, numerator="rls_pf_fixed", denominator="rls_pf", axis=axis,
                  indicator="rmse")
        if r is None:
            return "rls_pf_fixed is not among this loop's variants", "not run"
        lo, hi = float(r["ci_low"]), float(r["ci_high"])
        return (f"RMSE with identification off / on (rls_pf_fixed / rls_pf): "
                f"{with_ci(float(r['ratio']), lo, hi)}", _judged(lo, hi))

    add("identification of (a, b) improves the tracking (the method's premise)", "Fig. 1",
        ident)
    return rows


def tab1_verdict(claim_rows: Sequence[Mapping[str, Any]], loop: str) -> str:
    """Tab. 1's claim (the PF better on all four indicators) in one loop, from its four rows."""
    verdicts = [r[f"{loop} verdict"] for r in claim_rows[: len(CLAIM_INDICATORS)]]
    testable = [v for v in verdicts if not v.startswith(("untestable", "not run"))]
    won = testable.count("reproduced")
    if not testable:
        return "untestable"
    if won == len(CLAIM_INDICATORS):
        return "reproduced"
    return "partly reproduced" if won else "not reproduced"


def summary_text(
    claim_rows: list[dict[str, Any]],
    ratios: Mapping[str, list[dict[str, str]]],
    axis: str,
    runs: int,
    lead: str,
) -> str:
    """The report's opening paragraph, verdict first, written from the data.

    ``claim_rows`` are :func:`claims`'s rows, ``ratios`` each loop's paired ratios on Tab. 1's
    runs, ``lead`` the loop whose verdict leads (``loop.mode``).
    """
    printed = next(p for p in paper_tab1() if p["indicator"] == "rmse")
    paper_ratio = float(printed["kalman"]) / float(printed["rls_pf"])
    loops = [lead, *(m for m in ("closed", "open") if m != lead)]
    n_ind = len(CLAIM_INDICATORS)
    per_loop = []
    for i, loop in enumerate(loops):
        verdicts = [r[f"{loop} verdict"] for r in claim_rows[:n_ind]]
        rm = _find(ratios[loop], numerator="kalman", denominator="rls_pf", axis=axis,
                   indicator="rmse")
        notes = []
        if rm is not None:
            ci = with_ci(float(rm["ratio"]), float(rm["ci_low"]), float(rm["ci_high"]))
            notes.append(f"Kalman / PF {axis} RMSE {ci}")
        if i == 0:
            notes.append(f"the paper's Tab. 1 implies {paper_ratio:.2f}")
        untestable = sum(v.startswith("untestable") for v in verdicts)
        if untestable:
            notes.append(f"{untestable} indicators untestable there")
        of = f" of Tab. 1's {n_ind} indicators" if i == 0 else ""
        per_loop.append(
            f"on {verdicts.count('reproduced')}{of} in the {loop} loop ({'; '.join(notes)})"
        )
    counts = []
    for loop in loops:
        v = [r[f"{loop} verdict"] for r in claim_rows]
        n = {
            "reproduced": v.count("reproduced"),
            "partly": v.count("partly"),
            "not": sum(x.startswith("not reproduced") for x in v),
            "untestable": sum(x.startswith("untestable") for x in v),
            "not run": v.count("not run"),
        }
        rest = ", ".join(
            f"{c} {'not reproduced' if k == 'not' else k}" for k, c in list(n.items())[1:] if c
        )
        counts.append(f"the {loop} loop reproduces {n['reproduced']}" + (f" ({rest})" if rest
                                                                         else ""))
    return (
        f"**Verdict ({lead} loop): Tab. 1's claim is {tab1_verdict(claim_rows, lead)}.** Over "
        f"{runs} Monte Carlo runs of the paper's maneuver, every tracker on the same noise, the "
        "PF is significantly better than the Kalman filter "
        + " and ".join(per_loop)
        + f". Of the {len(claim_rows)} claims below, " + "; ".join(counts) + "."
    )


def eiv_text(eiv: Mapping[str, float]) -> str:
    """The errors-in-variables paragraph of the diagnostics, from the measured estimates."""
    clean = eiv["clean_a"]
    iv_off = abs(eiv["measurements_iv_a"] - clean)
    closer = "closer to" if iv_off < abs(eiv["measurements_a"] - clean) else "no closer to"
    return (
        "**The raw-sample regression is biased by errors in variables.** Batch least squares of "
        f"eq. (10) (no forgetting) over all runs and both axes gives a = {eiv['noise_only_a']:.2f}"
        f" 1/s on the measurement noise alone and a = {eiv['measurements_a']:.2f} 1/s on the "
        f"measurements, against the predicted limit 5/(16 h) = {eiv['predicted_a']:.2f} 1/s; on "
        f"the noiseless angles it gives a = {eiv['clean_a']:.3f} 1/s. Phi and lambda1 share "
        "samples, so their noises are correlated and the estimate converges to the ratio of "
        "their covariances whatever the trajectory: a large positive (unstable) a, which "
        "`trackers.a_bounds` keeps out of the transition. Instrumental variables (the regressor "
        "six samples earlier as instrument, disjoint from the stencil) remove the bias in "
        f"principle, but give a = {eiv['measurements_iv_a']:.2f} 1/s here (noise alone: "
        f"{eiv['noise_only_iv_a']:.2f} 1/s), {closer} the noiseless value than least squares: "
        "the instrument's correlation with the signal is negligible against the noise (a weak "
        "instrument), so the estimate is still noise. The figure shows the (a, b) the PF "
        "actually used."
    )


def tuned_text(ratios: list[dict[str, str]], axis: str) -> str:
    """Whether Tab. 1's comparison changes against the tuned baseline, from the ratios."""
    parts = []
    for ind in ("rmse", "error_margin", "lose_tracking"):
        row = next(
            (
                r
                for r in ratios
                if (r["numerator"], r["denominator"], r["axis"], r["indicator"])
                == ("kalman_tuned", "rls_pf", axis, ind)
            ),
            None,
        )
        if row is None:
            return "No `kalman_tuned` / `rls_pf` ratio is configured (`metrics.ratios`)."
        lo, hi = float(row["ci_low"]), float(row["ci_high"])
        parts.append(f"{ind} {with_ci(float(row['ratio']), lo, hi)} ({ratio_verdict(lo, hi)})")
    return "Tuned Kalman / PF, paired over the Tab. 1 runs: " + "; ".join(parts) + "."


def sensitivity_rows(
    ratios: list[dict[str, str]],
    summary: list[dict[str, str]],
    sweep: str,
    axis: str,
    numerator: str = "kalman",
    denominator: str = "rls_pf",
) -> list[dict[str, str]]:
    """One sweep as a table: each point's setting, both RMSEs and the Kalman / PF ratios."""
    rows = []
    points = sorted({int(r["point"]) for r in summary if r["sweep"] == sweep})
    for p in points:

        def ratio(ind, p=p):
            return next(
                r
                for r in ratios
                if r["sweep"] == sweep
                and int(r["point"]) == p
                and r["axis"] == axis
                and r["indicator"] == ind
                and r["numerator"] == numerator
                and r["denominator"] == denominator
            )

        def mean(tracker, ind, p=p):
            return next(
                r
                for r in summary
                if r["sweep"] == sweep
                and int(r["point"]) == p
                and r["axis"] == axis
                and r["tracker"] == tracker
                and r["indicator"] == ind
            )

        row = {"setting": ratio("rmse")["setting"]}
        for tracker in (denominator, numerator):
            m = mean(tracker, "rmse")
            row[f"{tracker} RMSE / mrad"] = with_ci(
                float(m["mean"]), float(m["ci_low"]), float(m["ci_high"])
            )
        for ind in ("rmse", "error_margin", "lose_tracking"):
            r = ratio(ind)
            lo, hi = float(r["ci_low"]), float(r["ci_high"])
            row[f"{numerator}/{denominator} {ind}"] = (
                f"{with_ci(float(r['ratio']), lo, hi)} {ratio_verdict(lo, hi)}"
            )
        rows.append(row)
    return rows


def _fault_rows(rows: list[dict[str, str]], cfg: Mapping[str, Any]) -> dict[str, list[dict]]:
    """The rows of ``data/indicators.csv`` or ``data/ratios.csv`` of each fault scenario."""
    names = list(cfg["faults"]["scenarios"])
    out: dict[str, list[dict]] = {name: [] for name in names}
    for r in rows:
        if r["sweep"] == "faults" and int(r["point"]) < len(names):
            out[names[int(r["point"])]].append(r)
    return out


def fault_label(cfg: Mapping[str, Any], name: str) -> str:
    """A fault scenario's name and what it does (``blackout: blackout 2 s from 100 s``)."""
    from .measure import describe

    return f"{name}: {describe(cfg['faults']['scenarios'][name])}"


def fault_table(
    summary: list[dict[str, str]], cfg: Mapping[str, Any], axis: str
) -> list[dict[str, str]]:
    """Tab. 1's four indicators under each fault for each tracker, with CIs, and re-acquisition.

    Parameters
    ----------
    summary
        Rows of ``data/indicators.csv`` (the fault rows have ``sweep == "faults"`` and
        ``point`` the scenario's index in ``faults.scenarios``).
    cfg
        The config (``faults``).
    axis
        The error reported (``metrics.tab1_axis``).

    Returns
    -------
    list of dict
        One row per scenario and tracker; ``re-acquisition / s`` and ``re-acquired`` are blank
        for a scenario without a blackout.
    """
    heads = {
        "error_margin": "error margin / mrad",
        "rmse": "RMSE / mrad",
        "response_time": "response time / s",
        "lose_tracking": "lose tracking / s",
        "reacquisition_time": "re-acquisition / s",
    }
    out = []
    for name, rows in _fault_rows(summary, cfg).items():
        by = {(r["tracker"], r["indicator"]): r for r in rows if r["axis"] == axis}
        for tracker in cfg["faults"]["variants"]:
            row = {"fault": fault_label(cfg, name), "tracker": tracker}
            for ind, head in heads.items():
                r = by.get((tracker, ind))
                row[head] = (
                    with_ci(float(r["mean"]), float(r["ci_low"]), float(r["ci_high"])) if r else ""
                )
            r = by.get((tracker, "reacquired"))
            row["re-acquired"] = (
                f"{round(float(r['mean']) * int(r['runs']))} of {r['runs']} runs" if r else ""
            )
            out.append(row)
    return out


def _which_better(lo: float, hi: float, numerator: str, denominator: str) -> str:
    """The verdict of a paired ratio numerator / denominator of a smaller-is-better indicator."""
    if lo > 1.0:
        return f"{denominator} better"
    if hi < 1.0:
        return f"{numerator} better"
    return "no significant difference"


def fault_ratio_table(
    ratios: list[dict[str, str]], cfg: Mapping[str, Any], axis: str
) -> list[dict[str, str]]:
    """The paired ratios of ``faults.ratios`` under each fault, with CIs and verdicts."""
    out = []
    for name, rows in _fault_rows(ratios, cfg).items():
        for num, den in cfg["faults"]["ratios"]:
            row = {"fault": fault_label(cfg, name), "ratio": f"{num} / {den}"}
            for ind in ("rmse", "error_margin", "lose_tracking"):
                r = next(
                    (
                        r
                        for r in rows
                        if (r["numerator"], r["denominator"], r["axis"], r["indicator"])
                        == (num, den, axis, ind)
                    ),
                    None,
                )
                if r is None:
                    row[ind] = ""
                    continue
                lo, hi = float(r["ci_low"]), float(r["ci_high"])
                row[ind] = f"{with_ci(float(r['ratio']), lo, hi)} {_which_better(lo, hi, num, den)}"
            out.append(row)
    return out


def fault_text(
    ratios: list[dict[str, str]],
    summary: list[dict[str, str]],
    cfg: Mapping[str, Any],
    axis: str,
    plain: str = "rls_pf",
    robust: str = "rls_pf_robust",
) -> str:
    """What the robust likelihood buys, and who re-acquires after the blackout, from the data.

    Parameters
    ----------
    ratios, summary
        Rows of ``data/ratios.csv`` and ``data/indicators.csv``.
    cfg
        The config (``faults``).
    axis
        The error reported.
    plain, robust
        The PF with the Gaussian likelihood and the robust one; their paired ratio
        ``plain / robust`` must be among ``faults.ratios``.
    """
    if [plain, robust] not in [list(p) for p in cfg["faults"]["ratios"]]:
        return f"No `{plain}` / `{robust}` ratio is configured (`faults.ratios`)."
    verdicts: dict[str, list[str]] = {}
    details = []
    for name, rows in _fault_rows(ratios, cfg).items():
        found = {
            r["indicator"]: r
            for r in rows
            if (r["numerator"], r["denominator"], r["axis"]) == (plain, robust, axis)
        }
        if "rmse" not in found:
            continue
        r = found["rmse"]
        lo, hi = float(r["ci_low"]), float(r["ci_high"])
        verdict = _which_better(lo, hi, plain, robust)
        verdicts.setdefault(verdict, []).append(name)
        lose = found["lose_tracking"]
        details.append(
            f"{name} {with_ci(float(r['ratio']), lo, hi)} (lose tracking "
            f"{with_ci(float(lose['ratio']), float(lose['ci_low']), float(lose['ci_high']))})"
        )
    if not details:
        return "No fault scenario has been evaluated."
    runs = next((r["runs"] for rows in _fault_rows(ratios, cfg).values() for r in rows), "?")
    parts = [
        f"**What the robust likelihood buys.** Paired over the same {runs} runs, the {axis} "
        f"RMSE of `{plain}` (Gaussian likelihood) over that of `{robust}` (Student-t "
        f"likelihood, {cfg['trackers']['likelihood_df']:g} degrees of freedom) is: "
        + "; ".join(details)
        + " (above 1: the robust PF is better)."
    ]
    labels = {
        f"{robust} better": "the robust PF is significantly better under {}",
        f"{plain} better": "the robust PF is significantly worse under {}",
        "no significant difference": "there is no significant difference under {}",
    }
    said = [
        text.format(", ".join(verdicts[key])) for key, text in labels.items() if key in verdicts
    ]
    parts.append("On the RMSE, " + "; ".join(said) + ".")
    # Re-acquisition after any blackout: a tracker that does not re-acquire is a finding.
    for name, rows in _fault_rows(summary, cfg).items():
        got = {
            r["tracker"]: r for r in rows if r["axis"] == axis and r["indicator"] == "reacquired"
        }
        if not got:
            continue
        times = {
            r["tracker"]: r
            for r in rows
            if r["axis"] == axis and r["indicator"] == "reacquisition_time"
        }
        failed = {
            t: (int(r["runs"]) - round(float(r["mean"]) * int(r["runs"])), int(r["runs"]))
            for t, r in got.items()
        }
        fastest = min(times, key=lambda t: float(times[t]["mean"]))
        slowest = max(times, key=lambda t: float(times[t]["mean"]))
        lost = [f"`{t}` in {k} of {n} runs" for t, (k, n) in failed.items() if k]
        low, high = fmt(float(times[fastest]["mean"])), fmt(float(times[slowest]["mean"]))
        spread = (
            f"is {low} s for every tracker"
            if low == high
            else f"ranges from {low} s (`{fastest}`) to {high} s (`{slowest}`)"
        )
        parts.append(
            f"After the blackout of `{name}`, the mean re-acquisition time {spread}; "
            + (
                "every tracker re-acquired in every run."
                if not lost
                else "failed to re-acquire before the end of the run (charged the rest of the "
                "run): " + ", ".join(lost) + "."
            )
        )
    return " ".join(parts)


def cost_rows(costs: Sequence[Mapping[str, Any]]) -> list[dict[str, str]]:
    """The cost table of :func:`aptrack.speed.cost_table`, formatted."""
    rows = []
    for c in costs:
        ns = c.get("ns_per_particle_step")
        batched = c.get("us_per_run_step")
        rows.append(
            {
                "tracker": c["variant"],
                "us per step": f"{c['us_per_step']:.1f}",
                "real-time factor": f"{c['realtime_factor']:.1e}",
                "us per run-step, batched": "" if batched is None else f"{batched:.2f}",
                "ns per particle-step": "" if ns is None else f"{ns:.1f}",
            }
        )
    return rows


def cost_text(costs: Sequence[Mapping[str, Any]], h: float) -> str:
    """What the costs mean for a real-time loop, from the measured figures."""
    by = {c["variant"]: c for c in costs}
    pf, kf = by.get("rls_pf"), by.get("kalman")
    ref = by.get("rls_pf (numpy reference)")
    if pf is None:
        return ""
    rate = 1e6 / pf["us_per_step"]
    parts = [
        f"The paper's tracker costs {pf['us_per_step']:.1f} us per step on one series, "
        f"identification included: {1e3 * pf['realtime_factor']:.2f} ms per second "
        f"of data at {1 / h:g} Hz (real-time factor {pf['realtime_factor']:.1e}), so one "
        f"core could run its loop at up to {rate / 1e3:.0f} kHz."
    ]
    if kf is not None:
        parts.append(
            f"The batched numpy Kalman filter, run on one series, costs "
            f"{kf['us_per_step']:.1f} us per step (it is written for many runs at once: "
            f"{kf['us_per_run_step']:.2f} us per run-step batched)."
        )
    if ref is not None:
        parts.append(
            f"The numpy reference of the same PF costs {ref['us_per_step']:.0f} us per step, "
            f"{ref['us_per_step'] / pf['us_per_step']:.0f} times the compiled kernel."
        )
    return " ".join(parts)


def servo_rows(servo: Mapping[str, float]) -> list[dict[str, str]]:
    """The servo's design and measured response (:func:`aptrack.loop.servo_summary`) as rows."""
    spec = [
        ("closed-loop bandwidth (-3 dB), designed / measured", "design_bandwidth_hz",
         "bandwidth_hz", "Hz"),
        ("damping, designed / measured", "design_damping", "damping", ""),
        ("gain margin", None, "gain_margin_db", "dB"),
        ("phase margin", None, "phase_margin_deg", "deg"),
        ("delay margin", None, "delay_margin_s", "s"),
        ("step: overshoot", None, "overshoot_pct", "%"),
        ("step: rise time (10-90%)", None, "rise_time_s", "s"),
        ("step: settling time (2%)", None, "settling_time_s", "s"),
        ("lag on a constant rate", None, "ramp_lag_s", "s"),
    ]
    rows = []
    for label, design, measured, unit in spec:
        value = fmt(servo[measured], 3)
        if design is not None:
            value = f"{fmt(servo[design], 3)} / {value}"
        rows.append({"quantity": label, "value": f"{value} {unit}".strip()})
    return rows


def loop_rows(
    closed: list[dict[str, str]], open_: list[dict[str, str]], axis: str
) -> list[dict[str, str]]:
    """Each tracker's Tab. 1 indicators in the closed loop beside the open loop's."""
    by_open = {(r["tracker"], r["indicator"]): r for r in open_ if r["axis"] == axis}
    rows = []
    for r in closed:
        if r["axis"] != axis:
            continue
        o = by_open.get((r["tracker"], r["indicator"]))
        rows.append(
            {
                "tracker": r["tracker"],
                "indicator": f"{r['indicator']} / {r['unit']}",
                "closed loop [95% CI]": with_ci(
                    *map(float, (r["mean"], r["ci_low"], r["ci_high"])), 3
                ),
                "open loop [95% CI]": "-"
                if o is None
                else with_ci(*map(float, (o["mean"], o["ci_low"], o["ci_high"])), 3),
            }
        )
    return rows


def loop_text(
    closed: list[dict[str, str]],
    open_: list[dict[str, str]],
    closed_ratios: list[dict[str, str]],
    axis: str,
    servo: Mapping[str, float],
) -> str:
    """The closed loop's findings in words, from the data."""

    def mean(rows, tracker, indicator):
        r = next(
            (x for x in rows if x["tracker"] == tracker and x["indicator"] == indicator
             and x["axis"] == axis),
            None,
        )
        return None if r is None else float(r["mean"])

    parts = [
        f"The servo closes at {fmt(servo['bandwidth_hz'], 3)} Hz with a "
        f"{fmt(servo['phase_margin_deg'], 3)} deg phase margin."
    ]
    for tracker in ("rls_pf", "kalman"):
        c_rmse, o_rmse = mean(closed, tracker, "rmse"), mean(open_, tracker, "rmse")
        c_lose = mean(closed, tracker, "lose_tracking")
        c_resp = mean(closed, tracker, "response_time")
        if c_rmse is None or o_rmse is None:
            continue
        parts.append(
            f"`{tracker}`: RMSE {fmt(c_rmse, 3)} mrad closed against {fmt(o_rmse, 3)} open, "
            f"response time {fmt(c_resp, 3)} s and {fmt(c_lose, 3)} s out of lock."
        )
    floor = mean(closed, "oracle", "rmse")
    if floor is not None:
        parts.append(
            f"The oracle (the true angle and rate as the command) reaches {fmt(floor, 3)} mrad: "
            "what the servo alone costs."
        )
    ratio = next(
        (r for r in closed_ratios if r["numerator"] == "kalman" and r["denominator"] == "rls_pf"
         and r["axis"] == axis and r["indicator"] == "rmse"),
        None,
    )
    if ratio is not None:
        lo, hi = float(ratio["ci_low"]), float(ratio["ci_high"])
        parts.append(
            f"Kalman / PF RMSE in the closed loop: {with_ci(float(ratio['ratio']), lo, hi, 3)} "
            f"({ratio_verdict(lo, hi)})."
        )
    return " ".join(parts)


def loop_sweep_rows(
    summary: list[dict[str, str]], ratios: list[dict[str, str]], axis: str
) -> list[dict[str, str]]:
    """The closed loop's sensitivity: each tracker's RMSE and lose-tracking per sweep point.

    With the paired RMSE ratio of the others to the first of ``loop.sweep_variants``.
    """
    rows = []
    points = sorted(
        {(r["sweep"], int(r["point"]), r["setting"]) for r in summary
         if r["sweep"].startswith("loop_")}
    )
    for sweep, point, setting in points:
        here = [r for r in summary if r["sweep"] == sweep and int(r["point"]) == point
                and r["axis"] == axis]
        row = {"sweep": sweep.removeprefix("loop_"), "setting": setting}
        for r in here:
            if r["indicator"] in ("rmse", "lose_tracking"):
                row[f"{r['tracker']} {r['indicator']} / {r['unit']}"] = with_ci(
                    *map(float, (r["mean"], r["ci_low"], r["ci_high"])), 3
                )
        for r in ratios:
            if (r["sweep"] == sweep and int(r["point"]) == point and r["axis"] == axis
                    and r["indicator"] == "rmse"):
                row[f"{r['numerator']}/{r['denominator']} RMSE"] = with_ci(
                    *map(float, (r["ratio"], r["ci_low"], r["ci_high"])), 3
                )
        rows.append(row)
    return rows
