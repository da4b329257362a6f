"""The report's sections in reading order: one ordered list, each section a function of the data.

The notebook (``notebooks/report.py``) renders :data:`SECTIONS` in order, so the answer comes
first: the verdict with the forest plot of the key comparison, Tab. 1 beside the paper's, Fig. 4,
the claims; then the studies, each opening with its figure and with its long tables folded;
then the appendix (the method, the open choices, the long tables, provenance), folded. A
section is a :class:`Section`: a title, a builder that turns the data (a :class:`Context`) into
blocks, whether the whole section is folded, and the files it reads, named under it so that a
reader finds the CSV behind every table. A block is markdown text (a ``str``), an HTML fragment
(:class:`aptrack.report.HTML`, e.g. a table), a :class:`Figure`, or :class:`Details` (blocks
folded in a ``<details>`` element, closed until the reader opens it).

A new section is one builder function and one :class:`Section` entry in :data:`SECTIONS`, at
the place in the reading order where it belongs (:func:`add` inserts one after a given key).
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from . import report, store
from .config import frame_period
from .report import HTML, table, with_ci

#: What the report's own elements look like: folded parts and figures, in nbconvert's page.
#: What the pipeline's report-side jobs write and the sections read: the servo (its summary, block
#: diagram and responses), the identified (a, b) and the regression's bias, and the timings of
#: the cost section (not data: they differ run to run, so they stay out of data/).
SERVO = "data/closed/servo.json"
LOOP_DIAGRAM = "figures/loop_diagram.png"
SERVO_RESPONSE = "figures/servo_response.png"
IDENTIFIED = "figures/identified_ab.png"
BIAS = "data/identification_bias.json"
COST = "report/cost.json"

STYLE = """<style>
.aptrack-section summary { cursor: pointer; }
.aptrack-section summary > h2, .aptrack-section summary > h3 { display: inline; }
.aptrack-section details { margin: 0.6em 0; }
.aptrack-section figure { margin: 0.8em 0; }
.aptrack-section figure img { max-width: 100%; max-height: 640px; width: auto; height: auto; }
.aptrack-section figcaption { font-size: 0.9em; }
.aptrack-section .sources { font-size: 0.85em; color: #555; }
</style>"""


@dataclass(frozen=True)
class Figure:
    """A figure block: a PNG file of the pipeline (``path``) or PNG bytes drawn for the report."""

    caption: str
    path: str | None = None
    png: bytes | None = None


@dataclass(frozen=True)
class Details:
    """Blocks folded under a one-line summary: a ``<details>`` element, closed by default."""

    summary: str
    blocks: Sequence[Any]


@dataclass(frozen=True)
class Section:
    """One section of the report.

    Attributes
    ----------
    key : its anchor (``id``) in the page.
    title : its heading.
    build : the data (a :class:`Context`) to the section's blocks.
    folded : the whole section in a closed ``<details>`` element (the appendix).
    sources : the files its numbers come from, named under it.
    """

    key: str
    title: str
    build: Callable[[Context], Sequence[Any]]
    folded: bool = False
    sources: Sequence[str] = field(default_factory=tuple)


class Context:
    """The data the sections read, each file loaded once, when a section first asks for it.

    Paths are relative to the pipeline's working directory (where the report is built).
    """

    def __init__(self, config_path: str | Path | None = None):
        from . import config

        self.config_path = config_path or report.config_path()
        self.cfg = config.load(self.config_path)
        self.h = frame_period(self.cfg)
        self.axis = self.cfg["metrics"]["tab1_axis"]
        self.fov = float(self.cfg["metrics"]["fov_mrad"])
        self.runs = int(self.cfg["monte_carlo"]["runs"])
        self.lead = self.cfg["loop"]["mode"]
        #: The loops in the report's order: the one that leads (``loop.mode``) first.
        self.loops = sorted(("open", "closed"), key=lambda m: m != self.lead)

    @cached_property
    def traj(self):
        """The paper's maneuver (``data/scenario.csv``) as the trajectory the stages take."""
        from . import scenario, trajectory

        scn = scenario.load("data/scenario.csv", self.cfg["scenario"])
        return trajectory.from_scenario(scn)

    @cached_property
    def tab1(self) -> dict[str, list[dict[str, str]]]:
        """``data/tab1.csv`` by loop."""
        rows = report.read_csv("data/tab1.csv")
        return {loop: [r for r in rows if r["loop"] == loop] for loop in ("open", "closed")}

    @cached_property
    def all_summary(self) -> list[dict[str, str]]:
        """``data/indicators.csv``: every tracker, axis, sweep point and fault."""
        return report.read_csv("data/indicators.csv")

    @cached_property
    def all_ratios(self) -> list[dict[str, str]]:
        """``data/ratios.csv``: the paired ratios, likewise."""
        return report.read_csv("data/ratios.csv")

    @cached_property
    def summary(self) -> dict[str, list[dict[str, str]]]:
        """Each loop's per-tracker indicators on Tab. 1's runs."""
        return {
            "open": [r for r in self.all_summary if r["sweep"] == "main"],
            "closed": report.read_csv("data/closed/indicators.csv"),
        }

    @cached_property
    def ratios(self) -> dict[str, list[dict[str, str]]]:
        """Each loop's paired ratios on Tab. 1's runs."""
        return {
            "open": [r for r in self.all_ratios if r["sweep"] == "main"],
            "closed": report.read_csv("data/closed/ratios.csv"),
        }

    @cached_property
    def meas(self) -> dict[str, np.ndarray]:
        """``data/measurements.npz``: the truth and the Monte Carlo measurements."""
        from . import store

        return store.load_npz("data/measurements.npz")

    @cached_property
    def tracks(self) -> dict[str, dict[str, np.ndarray]]:
        """Every open-loop variant's tracks (``data/tracks/``)."""
        from . import store

        return {v: store.load_npz(f"data/tracks/{v}.npz") for v in self.cfg["variants"]}

    def errors(self, loop: str, tracker: str) -> np.ndarray | None:
        """Per run, the Tab. 1 error of ``tracker`` in ``loop`` (rad, (R, T)); None if not run."""
        from . import evaluate, store

        if loop == "open":
            if tracker not in self.tracks:
                return None
            pointing = self.tracks[tracker]["predicted"]
        else:
            path = Path(f"data/closed/tracks/{tracker}.npz")
            if not path.exists():
                return None
            pointing = store.load_npz(path)["pointing"]
        return evaluate.tracking_errors(self.meas["truth"], pointing)[self.axis]

    @cached_property
    def facts(self) -> dict[str, dict[str, Any]]:
        """Each loop's measured facts for the claims Tab. 1 does not cover."""
        return {loop: report.loop_facts(self, loop) for loop in ("open", "closed")}

    @cached_property
    def claims(self) -> list[dict[str, Any]]:
        """The claims table's rows (:func:`aptrack.report.claims`), both loops.

        The last says whether the comparison survives on a moving platform
        (:func:`.airborne_report.claim_row`).
        """
        from . import airborne_report

        return [
            *report.claims(
                {loop: (self.ratios[loop], self.summary[loop], self.facts[loop])
                 for loop in self.loops},
                self.axis, self.fov, self.lead,
            ),
            airborne_report.claim_row(self.cfg, self.loops, self.lead),
        ]

    @cached_property
    def eiv(self) -> dict[str, float]:
        """The raw-sample regression's bias (:func:`aptrack.evaluate.errors_in_variables`)."""
        return store.load_json(BIAS)

    @cached_property
    def real_motion(self):
        """The trajectories' collected tables, or None without trajectories."""
        from . import realmotion

        return realmotion.results("data/trajectories")


# ----------------------------------------------------------------------------- rendering


def _markdown(text: str) -> str:
    from nbconvert.filters import markdown2html_mistune

    return markdown2html_mistune(text)


def _block(block: Any) -> str:
    if isinstance(block, str):
        return _markdown(block)
    if isinstance(block, Figure):
        png = block.png if block.png is not None else Path(str(block.path)).read_bytes()
        data = base64.b64encode(png).decode("ascii")
        # The alt text: the caption's bold lead ("**Fig. 3.** ..." gives "Fig. 3").
        lead = re.match(r"\*\*(.+?)\*\*", block.caption)
        alt = html.escape((lead.group(1) if lead else block.caption[:80]).rstrip(". "),
                          quote=True)
        return (
            f'<figure><img src="data:image/png;base64,{data}" alt="{alt}">'
            f"<figcaption>{_markdown(block.caption)}</figcaption></figure>"
        )
    if isinstance(block, Details):
        inner = "\n".join(_block(b) for b in block.blocks)
        return (
            f"<details><summary>{html.escape(block.summary)}</summary>\n{inner}\n</details>"
        )
    if hasattr(block, "_repr_html_"):
        return block._repr_html_()
    raise TypeError(f"a report block is text, HTML, Figure or Details, not {type(block)}")


def render(section: Section, ctx: Context) -> HTML:
    """One section as one HTML fragment: heading, blocks, sources; folded if the section is."""
    body = "\n".join(_block(b) for b in section.build(ctx))
    if section.sources:
        names = ", ".join(f"<code>{html.escape(s)}</code>" for s in section.sources)
        body += f'\n<p class="sources">From {names}.</p>'
    head = f'<h2 id="{html.escape(section.key)}">{html.escape(section.title)}</h2>'
    if section.folded:
        inner = f"<details><summary>{head}</summary>\n{body}\n</details>"
    else:
        inner = f"{head}\n{body}"
    return HTML(f'<section class="aptrack-section">\n{inner}\n</section>')


def style() -> HTML:
    """The report's own style sheet (folded parts, figures, sources)."""
    return HTML(STYLE)


def add(section: Section, after: str, sections: list[Section] | None = None) -> None:
    """Insert ``section`` after the section whose key is ``after`` (in :data:`SECTIONS`)."""
    sections = SECTIONS if sections is None else sections
    keys = [s.key for s in sections]
    if section.key in keys:
        raise ValueError(f"a section {section.key!r} is already in the report")
    sections.insert(keys.index(after) + 1, section)


# ----------------------------------------------------------------------------- the sections


def rls_memory(cfg: Mapping[str, Any]) -> dict[str, float]:
    """The identification's memory as configured: forgetting's and the wind-up guard's, in rows.

    The RLS covariance P (in the units of the trackers' rows, divided by 8 h^3, so that
    lambda2 = 1 and |lambda| is about 1) would settle, along a row repeated forever, where
    r + lambda^T P lambda = 1: P = (1 - r) / |lambda|^2, a memory of 1 / (1 - r) rows. The
    wind-up guard caps every eigenvalue at ``rls_windup_factor`` times the prior's largest; when
    that cap is below forgetting's level it sets the gain, a weight of about ``cap`` per new
    row: a memory of 1 / cap rows.
    """
    from . import trackers

    t = cfg["trackers"]
    h = frame_period(cfg)
    p0 = trackers.rls_prior_cov(t["rls_prior_std"], t["meas_std"], h)
    cap = float(t["rls_windup_factor"]) * float(np.max(np.diag(p0)))
    nominal = 1.0 / (1.0 - float(t["forgetting"]))
    rows = min(nominal, 1.0 / cap) if cap > 0 else nominal
    return {"cap": cap, "nominal_rows": nominal, "rows": rows, "seconds": rows * h}


def rls_memory_text(cfg: Mapping[str, Any]) -> str:
    """What the forgetting factor and the wind-up guard leave of the identification's memory."""
    m = rls_memory(cfg)
    r = cfg["trackers"]["forgetting"]
    h = frame_period(cfg)
    text = (
        f"**The identification's memory.** The forgetting factor r = {r:g} alone would give a "
        f"memory of 1/(1 - r) = {m['nominal_rows']:.0f} rows ({m['nominal_rows'] * h:g} s); "
        f"the wind-up guard caps the RLS covariance at {m['cap']:.2g} (in the rows' units, "
        f"`trackers.rls_windup_factor` times the prior's largest eigenvalue)"
    )
    if m["rows"] < m["nominal_rows"]:
        return text + (
            f", below forgetting's level 1 - r, so the guard sets the memory: about "
            f"1/cap = {m['rows']:.0f} rows ({m['seconds']:.3g} s), for any r whose 1 - r is above "
            "the cap; the forgetting sweep then changes little."
        )
    return text + ", above forgetting's level, so forgetting sets the memory."


def _ci(r: dict[str, str], digits: int | None = None) -> str:
    return with_ci(float(r["mean"]), float(r["ci_low"]), float(r["ci_high"]), digits)


def _ratio_ci(r: dict[str, str], digits: int | None = None) -> str:
    return with_ci(float(r["ratio"]), float(r["ci_low"]), float(r["ci_high"]), digits)


def summary(ctx: Context) -> list:
    """The verdict, and the forest plot of the key comparison."""
    return [
        report.summary_text(ctx.claims, ctx.ratios, ctx.axis, ctx.runs, ctx.lead),
        Figure(
            "**The key comparison.** The paper's claim is Tab. 1's four ratios Kalman / PF, "
            "each above 1. Ours, paired over the same runs (every tracker on the same noise), "
            f"with {ctx.cfg['metrics']['ci_level']:.0%} paired-bootstrap intervals, in the "
            "closed pointing loop (the paper's test bed as we model it) and the open loop (the "
            "estimator alone); dotted: the ratio of the paper's printed values. Times are "
            "floored at one sampling period, so two trackers that never lose lock tie at 1.",
            path="figures/forest_comparison.png",
        ),
    ]


def tab1(ctx: Context) -> list:
    """Tab. 1 in both loops beside the paper's."""
    out: list[Any] = [
        "The closed loop is the paper's test bed as we model it (camera with latency and field "
        "of view, tracker, gimbal servo; *The closed pointing loop* below); the open loop scores "
        "the estimator alone (truth minus its one-step prediction). `loop.mode` says which "
        "leads."
    ]
    for loop in ctx.loops:
        out.append(
            table(
                report.tab1_table(ctx.tab1[loop], ctx.ratios[loop], ctx.axis),
                ["indicator", "PF paper", "PF ours [95% CI]", "Kalman paper",
                 "Kalman ours [95% CI]", "Kalman/PF paper", "Kalman/PF ours [95% CI]"],
                caption=f"Tab. 1, {loop} loop ({ctx.axis} error, {ctx.fov:g} mrad FOV, "
                f"{ctx.runs} runs): paper vs ours",
            )
        )
    if ctx.cfg.get("airborne"):
        # What a link engineer reads beside Tab. 1: the same trackers' pointing error as the
        # time the received power stays within 3 dB of its peak (the airborne study's figure).
        out.append(Figure(
            "**What the pointing error costs the link,** beside Tab. 1: each tracker's time "
            "beyond 3 dB of the peak received power and its longest outage, the base still and "
            "moving (*The airborne terminal* below).",
            path="figures/airborne_link.png",
        ))
    return out


def fig4(ctx: Context) -> list:
    """Fig. 4 in both loops, the lead loop first."""
    figs = {
        "closed": Figure(
            "**Fig. 4.** In the closed loop: pointing error (truth minus the gimbal's angle) in "
            "azimuth and pitch, as the paper draws it, for the paper's method and the Kalman "
            "baseline; left, the run of median RMSE; right, the median and 5-95% band over all "
            "runs. Dashed: the field of view; dotted: segment joins.",
            path="figures/fig4_closed.png",
        ),
        "open": Figure(
            "**Fig. 4.** In the open loop: tracking error (truth minus one-step prediction) in "
            "azimuth and pitch for the paper's method and the Kalman baseline, drawn the same "
            "way. Dashed: the field of view; dotted: segment joins.",
            path="figures/fig4_tracking_error.png",
        ),
    }
    # The lead loop's figure open; the other's folded beneath it, a click away.
    first, second = ctx.loops
    return [figs[first], Details(f"Fig. 4 in the {second} loop", [figs[second]])]


def claims(ctx: Context) -> list:
    """The paper's claims with a verdict in each loop."""
    loops = ctx.loops
    cols = {"claim": "claim", "paper": "the paper"}
    for loop in loops:
        cols[f"{loop} evidence"] = f"{loop} loop: ours"
        cols[f"{loop} verdict"] = f"{loop} loop: verdict"
    return [
        "Each claim is judged in both loops from the paired runs; a claim is *untestable* in a "
        "loop where both trackers score 0 in every run by construction (in the open loop every "
        "tracker is handed the target at the first sample, so it is never out of lock).",
        table(ctx.claims, cols),
    ]


def baselines_section(ctx: Context) -> list:
    """The classical baselines: forest plot, their indicators, the paper-row search."""
    from . import baselines, store

    per_run = baselines.per_run_from_npz(store.load_npz("data/indicators_runs.npz"))
    indicator_rows = baselines.indicator_rows(per_run, ctx.cfg)
    swept = baselines.saved_sweep("data/baselines/sweep.csv")
    search = baselines.paper_row_table(per_run, ctx.cfg, swept)
    return [
        Figure(
            "**Every tracker against the paper's PF** (open loop): paired ratios tracker / "
            "rls_pf with their paired-bootstrap intervals; above 1, the PF is better.",
            path="figures/forest_baselines.png",
        ),
        "The paper's Kalman filter is one choice among the trackers a pointing engineer would "
        "set against online identification. Its model x''' = a x'' + b generalises the "
        "classical ones: `singer` is a = -1/tau, b = 0; `cs` (Zhou's current statistical "
        "model) a = -1/tau, b = a_hat/tau with an adaptive noise; `kalman` is a = b = 0 "
        "(constant acceleration); `cv` (constant velocity) one order less; `imm` mixes a `cv` "
        "and a `kalman` mode; `ghk` is the alpha-beta-gamma fixed-gain tracker. Each runs at "
        "its configured setting and, as `*_tuned`, at the setting the held-out tuning rule "
        "chooses (*A tuned-fair baseline*).",
        *_baseline_sweep(ctx, swept),
        Details(
            "Tab. 1's indicators of every tracker",
            [table(indicator_rows, list(indicator_rows[0]),
                   caption=f"Tab. 1's indicators of every tracker ({ctx.axis} error, mean [95% "
                   f"CI] over {ctx.runs} paired runs)")],
        ),
        "**Which baseline did the paper run?** A hypothesis test, not a tuning: every "
        "configured baseline (and every point of the baselines' parameter sweep, where it has "
        "been run) is ranked by its distance to the paper's printed Kalman row, d = sqrt(mean_i "
        "ln(x_i / p_i)^2) over the four indicators (a factor of 2 off on every indicator gives "
        f"d = 0.69). Closest: `{search[0]['variant']}` ({search[0]['setting']}), d = "
        f"{search[0]['distance']}. Nothing chosen here sets any tracker.",
        Details(
            "The ten settings closest to the paper's Kalman row",
            [table(search[:10], list(search[0]),
                   caption="The ten settings closest to the paper's Kalman row (mean, and x "
                   "the paper's value)")],
        ),
    ]


def _baseline_sweep(ctx: Context, rows: Sequence[Mapping[str, str]]) -> list:
    """The baselines' parameter sweep: its figure and its table, where the config runs it."""
    if not rows:
        return ["The baselines' parameter sweep is not configured (the `baselines` section)."]
    sec = ctx.cfg["baselines"]
    reference = [r for r in rows if r["sweep"] == "reference"]
    by_point: dict[tuple[str, str], dict[str, Any]] = {}
    for r in rows:
        if r["sweep"] == "reference":
            continue
        row = by_point.setdefault(
            (r["sweep"], r["setting"]),
            {"sweep": r["sweep"], "variant": r["variant"], "setting": r["setting"],
             "configured": "yes" if r["at_configured"] == "1" else ""},
        )
        row[f"{r['indicator']} / {r['unit']}"] = _ci(r, 2 if r["unit"] == "mrad" else 1)
    table_rows = list(by_point.values())
    pf = {r["indicator"]: r for r in reference}
    pf_text = (
        f" The paper's PF on the same runs: RMSE {_ci(pf['rmse'], 3)} mrad, error margin "
        f"{_ci(pf['error_margin'], 2)} mrad." if "rmse" in pf and "error_margin" in pf else ""
    )
    return [
        Figure(
            "**Each baseline against its free parameter** (open loop): Tab. 1's indicators, "
            f"mean and {ctx.cfg['metrics']['ci_level']:.0%} CI over the first "
            f"{sec['runs']} of Tab. 1's runs (the same at every point), at each value of the "
            "parameter swept (`baselines.sweeps`), the others as configured; grey, the paper's "
            "PF on the same runs; dotted, the configured value. The open loop's response time "
            "is 0 by construction and is left out.",
            path="figures/baseline_sweep.png",
        ),
        _sweep_text(rows) + pf_text,
        Details(
            "The baselines' sweep, point by point",
            [table(table_rows, list(table_rows[0]),
                   caption=f"Each sweep point's indicators ({ctx.axis} error, mean [95% CI] "
                   f"over {sec['runs']} paired runs; configured: the variant's own setting, "
                   "read from Tab. 1's runs)")],
        ),
    ]


def _sweep_text(rows: Sequence[Mapping[str, str]]) -> str:
    """Each sweep's RMSE range, and the points whose RMSE interval lies below the PF's mean."""
    pf = next((r for r in rows if r["sweep"] == "reference" and r["indicator"] == "rmse"), None)
    parts, below = [], []
    for name in dict.fromkeys(r["sweep"] for r in rows if r["sweep"] != "reference"):
        rmse = [r for r in rows if r["sweep"] == name and r["indicator"] == "rmse"]
        means = [float(r["mean"]) for r in rmse]
        parts.append(f"`{rmse[0]['variant']}` ({name}) {min(means):.3g}-{max(means):.3g}")
        if pf is not None:
            below += [f"`{r['variant']}` at {r['setting']}" for r in rmse
                      if float(r["ci_high"]) < float(pf["mean"])]
    text = "Across each sweep the RMSE (mrad) runs: " + "; ".join(parts) + "."
    if pf is not None:
        text += (" Settings whose RMSE interval lies wholly below the PF's mean RMSE: "
                 + (", ".join(below) if below else "none") + ".")
    return text + (" Nothing here sets a tracker: the `*_tuned` variants take theirs from the "
                   "held-out rule.")


def tuned(ctx: Context) -> list:
    """The tuned-fair baselines' rule and what it changes."""
    tuning = report.read_csv("data/tuning.csv")
    return [
        "The paper does not say how its Kalman filter was tuned. Beside the paper-like `kalman` "
        "(the shared default process noise), `kalman_tuned` takes the process noise that gives "
        "the smallest mean RMSE over a grid, scored on held-out runs that Tab. 1 never sees "
        "(the rule is blind to the PF); every `*_tuned` baseline gets its free parameters by "
        "the same rule.",
        report.tuned_text(ctx.ratios["open"], ctx.axis),
        Details(
            "Each tuned variant's chosen setting",
            [table(
                [{**r, "value": f"{float(r['value']):g}",
                  "rmse_mrad": report.fmt(float(r["rmse_mrad"]))}
                 for r in tuning if r["chosen"] == "1"],
                {"variant": "variant", "option": "option", "value": "chosen value",
                 "rmse_mrad": "mean RMSE / mrad"},
                caption=f"Each tuned variant's chosen setting (tuning.grids) on "
                f"{ctx.cfg['tuning']['runs']} held-out runs ({ctx.axis} RMSE)",
            )],
        ),
    ]


def closed_loop(ctx: Context) -> list:
    """The closed loop: its sweeps, findings, block diagram, servo and every tracker."""
    servo = store.load_json(SERVO)
    sweep_rows = report.loop_sweep_rows(ctx.all_summary, ctx.all_ratios, ctx.axis)
    den, num = ctx.cfg["loop"]["sweep_variants"][:2]
    out: list[Any] = [
        Figure(
            f"**The closed loop's sweeps.** Paired ratios {num} / {den} at each closed-loop "
            f"sweep point ({ctx.cfg['sweeps']['runs']} paired runs a point, `loop.sweeps`) "
            "beside Tab. 1's closed loop; above 1, the PF is better.",
            path="figures/forest_loop_sweeps.png",
        ),
        report.loop_text(ctx.summary["closed"], ctx.summary["open"], ctx.ratios["closed"],
                         ctx.axis, servo),
        "Per axis: the camera sees the spot's offset from the boresight with the sensor's "
        "noise, inside its field of view (`loop.fov_camera`), `loop.latency_frames` frames "
        "late; the tracker is fed the pointing at the exposure plus that offset (the target's "
        "angle) and coasts while the spot is outside; the command is its state carried to the "
        "time the command acts; a gimbal servo (plant 1/(s (T s + 1)), 2-DOF PD designed for "
        "`loop.bandwidth_hz` and `loop.damping`, discretised with python-control) follows it, "
        "within rate and acceleration limits, after a start-up hold from an initial offset. "
        "The camera's noise is the open loop's measurement noise of the same runs (paired). "
        "`oracle` commands the true angle and rate through the same servo.",
        Figure("**The pointing loop.**", path=LOOP_DIAGRAM),
        Details(
            "The gimbal servo: design, margins, Bode and step response",
            [table(report.servo_rows(servo), ["quantity", "value"],
                   caption="The gimbal servo at the config's settings "
                   "(aptrack.loop.servo_summary)"),
             Figure("**The servo's frequency and step responses.**", path=SERVO_RESPONSE)],
        ),
        Details(
            "Every tracker in both loops",
            [table(report.loop_rows(ctx.summary["closed"], ctx.summary["open"], ctx.axis),
                   ["tracker", "indicator", "closed loop [95% CI]", "open loop [95% CI]"],
                   caption=f"Every tracker in both loops ({ctx.axis} error); oracle: the "
                   "servo's own floor")],
        ),
    ]
    from . import baselines

    search = baselines.closed_paper_row_table(ctx.summary["closed"], ctx.cfg)
    if search:
        best = search[0]
        out.append(
            f"**Which tracker's closed loop comes closest to the paper's Kalman row?** (A "
            "hypothesis test, not a tuning: the distance is the baselines section's, over all "
            f"four indicators, now that the loop measures every one.) `{best['variant']}`, at "
            f"a distance of {best['distance']} (0 would be the paper's row; 0.69 is every "
            "indicator a factor of 2 off)."
        )
        out.append(Details(
            "The paper-row search in the closed loop, every tracker",
            [table(search, list(search[0]), caption="Distance of each closed-loop tracker's "
                   f"Tab. 1 row ({ctx.axis} error) to the paper's Kalman row, closest first")],
        ))
    out += _metric_choices(ctx)
    if sweep_rows:
        out.append(Details(
            "The closed loop's sweeps, every number",
            [table(sweep_rows, list(dict.fromkeys(k for r in sweep_rows for k in r)),
                   caption=f"The closed loop's sensitivity ({ctx.axis} error, "
                   f"{ctx.cfg['sweeps']['runs']} paired runs a point, sweep loop_*)")],
        ))
    return out


def _metric_choices(ctx: Context) -> list:
    """The settling band and the response after each join (aptrack.metric_choices)."""
    path = Path("data/closed/metric_choices.csv")
    if not path.exists():
        return []
    rows = report.read_csv(path)
    m = ctx.cfg["metrics"]
    pair = [v for v in ("rls_pf", "kalman") if any(r["variant"] == v for r in rows)]
    resp = {(r["variant"], r["setting"]): r for r in rows
            if r["kind"] == "settle_band" and r["indicator"] == "response_time"}
    bands = list(dict.fromkeys(r["setting"] for r in rows if r["kind"] == "settle_band"))
    paper = {"rls_pf": 3.6, "kalman": 6.3}
    said = "; ".join(
        f"band {b} FOV: " + ", ".join(
            f"{v} {_ci(resp[(v, b)], 2)} s (paper {paper[v]:g})" for v in pair if (v, b) in resp
        )
        for b in bands
    )
    band_rows, join_rows = {}, {}
    for r in rows:
        target = band_rows if r["kind"] == "settle_band" else join_rows
        row = target.setdefault((r["variant"], r["setting"]),
                                {"tracker": r["variant"], "setting": r["setting"]})
        row[f"{r['indicator']} / {r['unit']}"] = _ci(r, 2)
    joins = list(join_rows.values())
    return [
        "**The response time's open choices, measured** (`aptrack.metric_choices`, from the "
        "closed loop's own tracks). Tab. 1's response time is the time to the first lock held "
        f"for {m['hold_s']:g} s within `metrics.settle_band` = {m['settle_band']:g} of the FOV; "
        "re-scored at the other bands of `metrics.settle_bands`, the closed loop's response "
        f"times ({ctx.axis} error, mean [95% CI]) are: {said}. After each change of motion "
        "form the same rule gives the time to a settled lock again (0 when the lock holds "
        "across the join).",
        Details(
            "Tab. 1 in the closed loop at each settling band, and the response after each join",
            [table(list(band_rows.values()), list(next(iter(band_rows.values()))),
                   caption=f"The closed loop's Tab. 1 at each settling band ({ctx.axis} "
                   "error, mean [95% CI])"),
             *([table(joins, list(joins[0]),
                      caption="The response after each segment join: the time from the join "
                      f"to the first settled lock (band {m['settle_band']:g} FOV, held "
                      f"{m['hold_s']:g} s), mean [95% CI]")] if joins else [])],
        ),
    ]


def identification(ctx: Context) -> list:
    """The identified (a, b) and the raw-sample regression's bias."""
    return [
        Figure("**The identified (a, b)** the PF used (open loop): median and 5-95% band over "
               "runs, per axis; dotted: segment joins.", path=IDENTIFIED),
        report.eiv_text(ctx.eiv),
        rls_memory_text(ctx.cfg),
    ]


def identification_study(ctx: Context) -> list:
    """The identification study (:mod:`aptrack.idstudy`): the bias, the variants, model paths."""
    if "identification" not in ctx.cfg:
        return ["The config has no `identification` section: the study was not run."]
    from . import idstudy

    # The study's section carries its own heading for standalone use; the report gives its own.
    body = re.sub(r"^\s*<h2>.*?</h2>", "", idstudy.section(ctx.cfg), count=1)
    intro, rest = _split_at(body, idstudy.NUMBERS)
    return [HTML(intro), Details("The identification study, every number", [HTML(rest)])]


def airborne(ctx: Context) -> list:
    """The airborne terminal (:mod:`aptrack.airborne_report`): a moving base, the link's view."""
    from . import airborne_report

    # The section's own heading (for standalone use) gives way to the report's.
    body = re.sub(r"^## .*\n", "", airborne_report.section(ctx.cfg), count=1)
    intro, rest = _split_at(body, "\n|")
    # The verdict stays in view; the tables behind it fold.
    verdict = re.search(r"\n\*\*Does the paper's comparison survive.*?(?=\n\n|\Z)", rest, re.S)
    if verdict:
        rest = rest.replace(verdict.group(0), "")
        intro += "\n" + verdict.group(0).strip() + "\n"
    out: list = []
    if ctx.cfg.get("airborne"):
        out.append(Figure("**The link's view** of every tracker, the platform still and moving: "
                          "time beyond 3 dB of the peak (a symmetric-log axis) and the "
                          "longest outage.",
                          path="figures/airborne_link.png"))
    out.append(intro)
    if rest.strip():
        out.append(Details("The airborne study, every number", [rest]))
    return out


def _split_at(text: str, marker: str) -> tuple[str, str]:
    """``text`` before the first ``marker`` (the prose a reader sees) and from it on (folded)."""
    i = text.find(marker)
    return (text, "") if i < 0 else (text[:i], text[i:])


def real_motion(ctx: Context) -> list:
    """Real motion: each trajectory's error figure (both loops); the tables folded."""
    from . import evaluate, realmotion

    rm = ctx.real_motion
    if rm is None:
        return ["No trajectories in this config's `trajectories` section."]
    names = [r["trajectory"] for r in rm["statistics"]]
    tracked = list(dict.fromkeys(r["trajectory"] for r in rm["indicators"]))
    closed = list(dict.fromkeys(r["trajectory"] for r in rm["closed_indicators"]))
    out: list[Any] = [
        Figure("**Kalman / PF on every trajectory**: paired ratios with their CIs, open and "
               "closed loop (above 1: the PF better).", path="figures/forest_trajectories.png"),
        realmotion.verdict_text(rm["indicators"], rm["ratios"], rm["diagnostics"], ctx.fov,
                                ctx.axis),
    ]
    if closed:
        out.append(realmotion.verdict_text(
            rm["closed_indicators"], rm["closed_ratios"], rm["closed_diagnostics"], ctx.fov,
            ctx.axis, loop="closed",
        ) + " The pointing error is truth minus the gimbal's pointing, with the servo, camera, "
            "start-up and limits of the `loop` section, the camera's noise that of the same "
            "runs in the open loop; `oracle` commands the true angle and rate, the servo's own "
            "floor.")
    out += [
        Figure(f"**{name}**: tracking error of each real-motion tracker, open loop"
               + (" (left) and closed loop (right)." if name in closed else "."),
               path=f"figures/trajectories/{name}_error.png")
        for name in tracked
    ]
    windows = realmotion.window_text("data/trajectories", names)
    if windows:
        out.append("**The windows, chosen by their rules.** " + windows)
    if rm["interpolation"]:
        out.append("**The interpolation against a second method.** "
                   + realmotion.interpolation_text(rm["interpolation"]))
    out.append(
        "The paper's path is a spot on a wall. A laser terminal on the ground points at "
        "aircraft and satellites: each trajectory of the config's `trajectories` section is "
        "measured by the same sensor (white noise of `measurement.meas_std_mrad` per axis, on "
        "`real_motion.runs` paired runs of its own noise stream) and tracked open loop by every "
        "`real_motion.variants` tracker, and in the closed loop by every "
        "`real_motion.closed.variants` one, scored exactly as Tab. 1. Aircraft come from ADS-B "
        "recordings (barometric altitude taken as the height above WGS-84 and geometric "
        "angles, no refraction: both part of the recording's uncertainty, tens to hundreds of "
        "metres), fitted in the station's east-north-up frame by a quintic smoothing spline "
        "(its jerk is not piecewise constant, unlike a cubic spline's, which is the paper's own "
        "model class) and converted to angles; the interpolating quintic through the same "
        "fixes is the second method compared above. Satellites are propagated from their "
        "two-line elements. The sensor noise is per gimbal axis, so near the zenith the "
        "azimuth noise is not inflated by 1/cos(elevation) as a camera's would be, and the "
        "radial error weighs the azimuth error by cos(elevation). A run *diverged* when its "
        "error went beyond ten FOVs after its first lock, or never locked."
        + (f" Sampled and measured but tracked by none here (`real_motion.untracked`): "
           f"{', '.join(n for n in names if n not in tracked)}; the paper's path's Tab. 1 in "
           "both loops is the report's own, above." if len(tracked) < len(names) else "")
    )
    stats = realmotion.stats_table(rm["statistics"])
    folded: list[Any] = [
        table(realmotion.source_rows("data/trajectories", names),
              ["trajectory", "source", "what", "sampling"],
              caption="The trajectories: where each comes from"),
        table(stats, list(stats[0]),
              caption="Angular rate (mrad/s) and acceleration (mrad/s^2) of each trajectory "
              "beside the paper's path: on the sky (the line of sight's own motion) and per "
              "gimbal axis"),
    ]
    runs = ctx.cfg["real_motion"]["runs"]
    for name in tracked:
        for loop, rows in (("open", rm["indicators"]), ("closed", rm["closed_indicators"])):
            if loop == "closed" and name not in closed:
                continue
            folded.append(table(
                realmotion.tab1_table(rows, name, ctx.axis),
                ["tracker", *evaluate.INDICATORS],
                caption=f"Tab. 1 on {name}, {loop} loop ({ctx.axis} error, {ctx.fov:g} mrad "
                f"FOV, {runs} paired runs, mean [95% CI]; mrad and s)",
            ))
    if rm["interpolation"]:
        rows = realmotion.interpolation_table(rm["interpolation"])
        folded.append(table(rows, list(rows[0]),
                            caption="The first fit against the second (mrad, mrad/s^2): the "
                            "angles' difference and each tracker's RMSE on the same noise"))
    for loop, rows in (("open", rm["diagnostics"]), ("closed", rm["closed_diagnostics"])):
        if rows:
            folded.append(table(
                rows, realmotion.DIAGNOSTIC_COLUMNS,
                caption=f"Where runs left the FOV, {loop} loop (medians over those runs; SI "
                "units): the motion there, and the acceleration change within 1 s over "
                "sqrt(q x 1 s)",
            ))
    out.append(Details("The trajectories and their Tab. 1 in both loops, every number", folded))
    return out


def faults(ctx: Context) -> list:
    """Measurement faults: forest plot, findings; the tables folded."""
    fault_rows = report.fault_table(ctx.all_summary, ctx.cfg, ctx.axis)
    ratio_rows = report.fault_ratio_table(ctx.all_ratios, ctx.cfg, ctx.axis)
    m = ctx.cfg["metrics"]
    return [
        Figure(
            "**Under each measurement fault**, the configured paired ratios (`faults.ratios`) "
            f"on {ctx.cfg['sweeps']['runs']} paired runs; above 1, the denominator is better.",
            path="figures/forest_faults.png",
        ),
        report.fault_text(ctx.all_ratios, ctx.all_summary, ctx.cfg, ctx.axis),
        "The paper's sensor never fails. Each fault scenario (`faults.scenarios`) corrupts the "
        "measurements of the sweeps' runs, which are the no-fault reference's (`none`) noise "
        "realisations, so every comparison is paired, and reruns the `faults.variants` "
        "trackers. A lost sample is NaN, and every tracker coasts through it. "
        "**Re-acquisition** after a blackout is the time from the gap's end to the first "
        "settled lock, by the response time's rule (the error within `metrics.settle_band` of "
        "the FOV for `metrics.hold_s`): 0 if the lock holds across the gap's end. A run that "
        "never settles again is counted as not re-acquired and charged the rest of the run, so "
        "the mean time of a tracker that fails is a floor, not an estimate.",
        Details(
            "Tab. 1's indicators and the ratios under each fault",
            [table(fault_rows, list(fault_rows[0]),
                   caption=f"Tab. 1's indicators under each fault ({ctx.axis} error, "
                   f"{ctx.fov:g} mrad FOV, {ctx.cfg['sweeps']['runs']} paired runs, mean [95% "
                   f"CI]); re-acquisition: held {m['hold_s']:g} s within "
                   f"{m['settle_band']:g} FOV"),
             table(ratio_rows, list(ratio_rows[0]),
                   caption="Paired ratios under each fault (faults.ratios): above 1, the "
                   "denominator is better")],
        ),
    ]


def sensitivity(ctx: Context) -> list:
    """The open loop's sensitivity sweeps: forest plot; the tables folded."""
    tables = []
    for sweep in ctx.cfg["sweeps"]["points"]:
        if sweep == "default":
            continue
        rows = report.sensitivity_rows(ctx.all_ratios, ctx.all_summary, "default", ctx.axis)
        rows += report.sensitivity_rows(ctx.all_ratios, ctx.all_summary, sweep, ctx.axis)
        tables.append(table(rows, list(rows[0]),
                            caption=f"Sweep '{sweep}' ({ctx.axis} error, "
                            f"{ctx.cfg['sweeps']['runs']} runs per point)"))
    return [
        Figure(
            "**The open loop's sensitivity.** Kalman / PF at each sweep point (`sweeps.points`; "
            f"{ctx.cfg['sweeps']['runs']} paired runs a point, the same at every point); above "
            "1, the PF is better.",
            path="figures/forest_sweeps.png",
        ),
        "Each sweep changes one choice (or a coupled pair) from the default and reruns the "
        "paper's comparison on the same noise realisations; the first row of every table is "
        "the default.",
        Details("Every sweep, every number", tables),
    ]


def cost(ctx: Context) -> list:
    """The cost per step, measured by the pipeline's ``cost`` job (``report/cost.json``)."""
    cfg, h = ctx.cfg, ctx.h
    measured = store.load_json(COST)
    fp = measured["filterpy"]
    folded: list[Any] = [
        table(
            [{"filterpy filter": k, "us per step": f"{1e6 * v:.1f}",
              "real-time factor": f"{v / h:.4f}"} for k, v in fp.items()],
            ["filterpy filter", "us per step", "real-time factor"],
            caption=f"filterpy 2.0's own filters on one series, predict + update per step at "
            f"h = {h:g} s, {cfg['cost']['steps']} steps (KalmanFilter: the kalman's model; "
            "IMMEstimator: the imm's two modes)",
        )
    ]
    rm_costs = measured.get("trajectories")
    if rm_costs:
        folded.append(table(
            [{**r, "ns_per_particle_step": f"{r['ns_per_particle_step']:.2f}"} for r in rm_costs],
            {"trajectory": "trajectory", "steps": "steps", "series": "series (runs x axes)",
             "ns_per_particle_step": "ns per particle-step"},
            caption="The PF (rls_pf) batched on each trajectory's own measurements: the frames "
            "around its largest change of rate (goal: at most 10 ns per particle-step)",
        ))
    costs = measured["trackers"]
    return [
        "Measured while this report was built, on this machine (`aptrack.speed`, by the "
        "pipeline's `cost` job, which asks for every core so that no other job runs beside "
        "it; `make bench` gives the fuller picture), with filterpy's own filters beside them: "
        "the paper "
        "dismisses IMM as too heavy for real time. The real-time factor is the processing time "
        "per second of data on one series at the config's sampling period: a tracker keeps up "
        "with its sensor when it is below 1. Batched is the Monte Carlo path (several runs at "
        "once).",
        report.cost_text(costs, h),
        table(
            report.cost_rows(costs),
            ["tracker", "us per step", "real-time factor", "us per run-step, batched",
             "ns per particle-step"],
            caption=f"One series of up to {cfg['cost']['steps']} steps at h = {h:g} s, N = "
            f"{cfg['trackers']['n_particles']} particles unless the variant sets its own; "
            f"batched: up to {cfg['cost']['batch']} runs at once (fewer steps and runs for a PF "
            "of many particles; `cost`)",
        ),
        Details("filterpy's filters and the PF on each trajectory", folded),
    ]


def hard(ctx: Context) -> list:
    """What was hard."""
    return [
        "* The paper defines none of Tab. 1's indicators and gives no sampling period, sensor "
        "noise, geometry, segment durations, particle count or noise tuning: each is an open "
        "choice (appendix), with its reason.\n"
        "* A bootstrap PF with the model's own small process noise can collapse onto a few "
        "particles (resampled copies are identical and the noise barely spreads them); the "
        "regularisation jitter (`trackers.regularisation`), the collapse rescue "
        "(`trackers.rescue_ess`) and the innovation gate guard against it, and the RLS "
        "wind-up guard keeps the identified (a, b) from swinging with the noise (the sweeps "
        "show where the PF still fails: a sharper sensor, a smaller PF process noise, fewer "
        "particles).\n"
        "* Identification from raw samples cannot work at this noise level (*Identification "
        "diagnostics*); an unbounded a diverges, so a is bounded to a physical range."
    ]


METHOD = """\
* **Model (eq. 2).** State (angle, rate, acceleration), x1' = x2, x2' = x3,
  x3' = a x3 + b + n(t). Eq. (1) prints x'' = a x' + b + n(t); eq. (2), the section title
  ("third-order") and the text make it x''' = a x'' + b + n(t). We discretise eq. (2) exactly
  (zero-order hold, closed form valid at a = 0), with n(t) held over each step so that it
  enters like b (rank-one process noise of power spectral density q).
* **Identification (eq. 3-10).** Phi(k) = x(k+1) - 2x(k-1) - 4x(k-2) + 9x(k-3) - 4x(k-4),
  lambda1(k) = 8h (x(k-1) - 2x(k-2) + x(k-3)), lambda2 = 8h^3, and
  Phi = lambda1 a + lambda2 b + e (eq. 5; eq. 3 misses a "+", eq. 4 mixes state indices and is
  not used, eq. 6's third row is lambda2). (a, b) minimise the exponentially weighted squares
  of eq. (9)-(10) (eq. 9's N is the newest index m; alpha cancels), solved recursively by
  forgetting-factor RLS with a wind-up guard, and are bounded (`trackers.a_bounds`) before
  they set the transition.
* **Particle filter (eq. 11-13).** Bootstrap proposal, so eq. (11) reduces to the measurement
  likelihood; log-weights normalised with log-sum-exp (eq. 12); resampling (scheme
  `trackers.resampling`) when the effective sample size falls below
  `trackers.resample_threshold` of the particles, followed by a regularisation jitter
  (`trackers.regularisation`); the weighted mean (eq. 13) is the estimate. The identified
  (a, b) set the transition every step (the paper's Fig. 1, not in the text).
* **Tracking error.** In the open loop, the true angle minus the one-step-ahead prediction
  (where the terminal points before the sample arrives); in the closed loop, the true angle
  minus the gimbal's; per axis and radial (the angular separation,
  sqrt((dA cos E)^2 + dE^2)). Tab. 1 uses the error named in `metrics.tab1_axis`.
* **Tab. 1's indicators**, which the paper names but does not define: *lose tracking* is the
  total time with the error above the FOV; *response time* the time to the first lock held for
  `metrics.hold_s`; *error margin* and *RMSE* the largest and RMS error from that lock on
  (consistent with the paper's PF margin of 2.8 mrad, below the 3 mrad FOV, despite 1.5 s out
  of lock at the start). Means over runs carry 95% Student t intervals; ratios carry
  paired-bootstrap intervals, with times floored at one sampling period."""


def method(ctx: Context) -> list:
    """The method, with the paper's typos corrected."""
    return [METHOD]


def experiment_section(ctx: Context) -> list:
    """The experiment: Fig. 3 and the maneuver's segments."""
    traj, h = ctx.traj, ctx.h
    durations = [s["duration_s"] for s in ctx.cfg["scenario"]["segments"]]
    return [
        Figure(
            "**Fig. 3.** The spot's path on the wall (left; numbers give the segment order, the "
            "circle marks the start and the square the end) and the azimuth and elevation "
            "(\"pitch\" in the paper) that the tracking system sees through eq. (15) (right; "
            "dotted lines mark the segment joins).",
            path="figures/fig3_trajectory.png",
        ),
        Details(
            "The maneuver's segments",
            [table(
                [{"segment": i + 1, "motion": label, "start / s": f"{s0:g}",
                  "duration / s": f"{d:g}"}
                 for i, (label, s0, d) in enumerate(
                     zip(traj.segment_labels, traj.segment_starts, durations, strict=True))],
                ["segment", "motion", "start / s", "duration / s"],
                caption=f"The maneuver: {len(durations)} segments, {sum(durations):g} s in all, "
                f"sampled every {h:g} s ({traj.t.size} samples)",
            )],
        ),
    ]


def open_choices(ctx: Context) -> list:
    """Every open choice as run, with its reason from the config."""
    from . import config

    return [
        "Every value the paper does not give, as run, with the reason recorded beside it in "
        "the config.",
        table(config.open_choices(ctx.cfg, ctx.config_path),
              {"key": "key", "value": "value", "reason": "reason"},
              caption=f"Open choices ({config.describe_paths(ctx.config_path)})"),
    ]


def every_tracker(ctx: Context) -> list:
    """The long tables: every tracker, axis and indicator; every ratio."""
    return [
        "The paper-like baseline (`kalman`), the paper's method (`rls_pf`), the method with "
        "identification switched off (`rls_pf_fixed`) and the identification driving a Kalman "
        "filter (`rls_kf`): what the identification and the particle filter each contribute "
        "(open loop).",
        table([{**r, "mean [95% CI]": _ci(r)} for r in ctx.summary["open"]],
              ["tracker", "axis", "indicator", "unit", "mean [95% CI]", "runs"],
              caption="Every tracker, axis and indicator, open loop"),
        table([{**r, "ratio [95% CI]": _ratio_ci(r)} for r in ctx.ratios["open"]],
              ["numerator", "denominator", "axis", "indicator", "ratio [95% CI]", "runs"],
              caption="Paired ratios of the indicators, open loop: above 1, the denominator "
              "is better"),
    ]


def provenance(ctx: Context) -> list:
    """Where the report comes from."""
    return [table(report.provenance(ctx.cfg, ctx.config_path), ["item", "value"])]


#: The report, in reading order. The answer first, then the studies, then the appendix.
SECTIONS: list[Section] = [
    Section("summary", "Summary", summary,
            sources=("data/main/ratios.csv", "data/closed/ratios.csv")),
    Section("tab1", "Tab. 1: the paper's numbers beside ours", tab1,
            sources=("data/tab1.csv", "data/main/ratios.csv", "data/closed/ratios.csv",
                     "data/airborne/main/")),
    Section("fig4", "Tracking error (Fig. 4)", fig4,
            sources=("data/closed/fig4.npz", "data/fig4.npz")),
    Section("claims", "The paper's claims", claims,
            sources=("data/main/indicators.csv", "data/closed/indicators.csv",
                     "data/main/ratios.csv", "data/closed/ratios.csv", "data/tracks/",
                     "data/closed/tracks/")),
    Section("baselines", "The classical baselines", baselines_section,
            sources=("data/indicators_runs.npz", "data/baselines/ratios.csv")),
    Section("tuned", "A tuned-fair baseline", tuned,
            sources=("data/tuning.csv", "data/ratios.csv")),
    Section("closed-loop", "The closed pointing loop", closed_loop,
            sources=("data/closed/indicators.csv", "data/closed/ratios.csv", SERVO,
                     "data/indicators.csv", "data/ratios.csv (sweep loop_*)")),
    Section("airborne", "The airborne terminal: a moving base and the link", airborne,
            sources=("data/airborne/",)),
    Section("identification", "Identification diagnostics", identification,
            sources=("data/tracks/rls_pf.npz", "data/measurements.npz", BIAS)),
    Section("identification-study", "Identification given its best chance",
            identification_study, sources=("data/identification/",)),
    Section("real-motion", "Real motion", real_motion,
            sources=("data/trajectories/",)),
    Section("faults", "Measurement faults", faults,
            sources=("data/indicators.csv", "data/ratios.csv (sweep faults)")),
    Section("sensitivity", "Sensitivity to the open choices", sensitivity,
            sources=("data/indicators.csv", "data/ratios.csv")),
    Section("cost", "Cost per step", cost, sources=(COST,)),
    Section("hard", "What was hard", hard),
    Section("experiment", "The experiment (Sec. 3, Fig. 3)", experiment_section,
            sources=("data/scenario.csv",)),
    Section("method", "The method in brief (with the text's typos corrected)", method,
            folded=True),
    Section("open-choices", "Open choices", open_choices, folded=True),
    Section("every-tracker", "Every tracker, every axis (open loop)", every_tracker,
            folded=True, sources=("data/indicators.csv", "data/ratios.csv")),
    Section("provenance", "Provenance", provenance, folded=True),
]
