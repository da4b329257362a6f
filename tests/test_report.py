"""The report's number formatting and page title."""

from __future__ import annotations

import math

import nbformat
import pytest

from aptrack import report


@pytest.mark.parametrize(
    ("x", "text"),
    [(0.3256217657, "0.326"), (12.34, "12.3"), (123.456, "123"), (0, "0"), (4.2e6, "4.20e+06")],
)
def test_fmt_gives_three_significant_digits(x, text):
    assert report.fmt(x) == text


def test_fmt_with_digits_gives_fixed_decimals():
    assert report.fmt(2 / 3, 1) == "0.7"
    assert report.fmt(math.nan) == "nan"


@pytest.mark.parametrize(
    ("values", "text"),
    [
        ((2.834, 2.801, 2.867), "2.83 [2.80, 2.87]"),  # three significant digits of the largest
        ((35.61, 30.12, 41.23), "35.6 [30.1, 41.2]"),
        ((0.25, 0.1, 0.4), "0.25 [0.10, 0.40]"),  # two significant digits of the half-width
        ((0.0, 0.0, 0.0), "0 [0, 0]"),
        ((4e6, 3e6, 5e6), "4.00e+06 [3.00e+06, 5.00e+06]"),
    ],
)
def test_with_ci_shows_the_intervals_precision(values, text):
    assert report.with_ci(*values) == text


def test_with_ci_with_digits_gives_fixed_decimals():
    assert report.with_ci(1.23456, 1.2, 1.3, 3) == "1.235 [1.200, 1.300]"


def test_notebook_title_is_the_metadata_title_or_first_heading():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("x = 1"),
        nbformat.v4.new_markdown_cell("Intro\n\n# The title\n\n## A section"),
    ]
    assert report.notebook_title(nb) == "The title"
    nb.metadata["title"] = "Given"
    assert report.notebook_title(nb) == "Given"


def test_report_notebook_has_a_title():
    import jupytext
    from conftest import REPO

    title = report.notebook_title(jupytext.read(REPO / "notebooks" / "report.py"))
    assert title.startswith("Replicating Cao & Guo (2015)")


# ----------------------------------------------------------------------------- the sections


def test_sections_read_the_answer_first_and_fold_the_appendix():
    from aptrack import narrative

    keys = [s.key for s in narrative.SECTIONS]
    assert keys[:4] == ["summary", "tab1", "fig4", "claims"]
    assert len(set(keys)) == len(keys)
    folded = [s.folded for s in narrative.SECTIONS]
    # Nothing open after the first folded section: the appendix closes the report.
    assert folded == sorted(folded)
    assert {"method", "open-choices", "provenance"} <= {
        s.key for s in narrative.SECTIONS if s.folded
    }


def test_render_folds_a_section_and_its_details_closed():
    from aptrack import narrative

    def build(ctx):
        return ["Some *text*.", narrative.Details("the long table", ["a | b"])]

    open_ = narrative.render(narrative.Section("x", "Open", build, sources=("data/x.csv",)), None)
    assert str(open_).count("<details>") == 1  # the Details block, not the section
    assert '<h2 id="x">Open</h2>' in str(open_) and "<em>text</em>" in str(open_)
    assert "<code>data/x.csv</code>" in str(open_)
    folded = str(narrative.render(narrative.Section("y", "Folded", build, folded=True), None))
    assert folded.count("<details>") == 2
    assert "<details open" not in folded  # closed until the reader opens it
    assert folded.index("<summary><h2") < folded.index("Some")


def test_render_embeds_figures_and_refuses_unknown_blocks(tmp_path):
    from aptrack import narrative

    png = b"\x89PNG\r\n\x1a\nnot really"
    out = str(narrative.render(
        narrative.Section("f", "F", lambda ctx: [narrative.Figure("**Fig.** A.", png=png)]), None
    ))
    assert 'src="data:image/png;base64,' in out and "<figcaption>" in out
    with pytest.raises(TypeError):
        narrative.render(narrative.Section("g", "G", lambda ctx: [object()]), None)


def test_add_inserts_a_section_after_a_key():
    from aptrack import narrative

    sections = list(narrative.SECTIONS)
    new = narrative.Section("new", "New", lambda ctx: [])
    narrative.add(new, after="claims", sections=sections)
    assert [s.key for s in sections].index("new") == [s.key for s in sections].index("claims") + 1
    with pytest.raises(ValueError):
        narrative.add(new, after="claims", sections=sections)


def _summary(tracker, indicator, mean, hi=None):
    hi = mean if hi is None else hi
    unit = "s" if indicator in ("response_time", "lose_tracking") else "mrad"
    return {"tracker": tracker, "axis": "radial", "indicator": indicator, "unit": unit,
            "mean": str(mean), "ci_low": str(mean), "ci_high": str(hi), "runs": "100"}


def _ratio(num, den, indicator, ratio, lo, hi):
    return {"numerator": num, "denominator": den, "axis": "radial", "indicator": indicator,
            "ratio": str(ratio), "ci_low": str(lo), "ci_high": str(hi), "runs": "100"}


def test_claims_judge_each_loop_and_say_untestable_where_times_are_zero():
    inds = ("error_margin", "rmse", "response_time", "lose_tracking")
    # Open loop: the PF better on the errors, every time 0 (handed the target at the start).
    open_summary = [_summary(t, i, 0.0 if i in inds[2:] else m)
                    for t, m in (("rls_pf", 1.0), ("kalman", 2.0)) for i in inds]
    open_ratios = [_ratio("kalman", "rls_pf", i, 2.0, 1.8, 2.2) for i in inds[:2]]
    open_ratios += [_ratio("kalman", "rls_pf", i, 1.0, 1.0, 1.0) for i in inds[2:]]
    # Closed loop: the Kalman out of lock for long, the PF briefly: lose tracking testable.
    closed_summary = [_summary("rls_pf", i, 1.0) for i in inds]
    closed_summary += [_summary("kalman", i, 0.9) for i in inds[:3]]
    closed_summary += [_summary("kalman", "lose_tracking", 12.0, 13.0)]
    closed_ratios = [_ratio("kalman", "rls_pf", i, 0.9, 0.8, 0.95) for i in inds[:3]]
    closed_ratios += [_ratio("kalman", "rls_pf", "lose_tracking", 12.0, 10.0, 14.0)]
    facts = {"below2": 0.95, "join_max": {"rls_pf": 2.0, "kalman": 4.0}, "join_window": 3.0}
    rows = report.claims(
        {"closed": (closed_ratios, closed_summary, facts),
         "open": (open_ratios, open_summary, facts)},
        "radial", 3.0, "closed",
    )
    by = {r["claim"].split(" than")[0]: r for r in rows}
    lose = by["Tab. 1: the PF has less time out of lock"]
    assert lose["open verdict"].startswith("untestable")
    assert lose["closed verdict"] == "reproduced" and lose["verdict"] == "reproduced"
    rmse = by["Tab. 1: the PF has a smaller RMSE"]
    assert rmse["open verdict"] == "reproduced"
    assert rmse["closed verdict"] == "not reproduced (Kalman better)"
    assert report.tab1_verdict(rows, "closed") == "partly reproduced"
    assert report.tab1_verdict(rows, "open") == "partly reproduced"
    assert rows[-1]["closed verdict"] == "not run"  # rls_pf_fixed ran in neither loop here
    text = report.summary_text(rows, {"closed": closed_ratios, "open": open_ratios}, "radial",
                               100, "closed")
    assert text.startswith("**Verdict (closed loop): Tab. 1's claim is partly reproduced.**")
    assert "2 indicators untestable there" in text


def test_forest_rows_pick_the_kinds_ratios():
    from aptrack import forests

    cfg = {"metrics": {"tab1_axis": "radial", "ci_level": 0.95},
           "loop": {"mode": "closed", "sweep_variants": ["rls_pf", "kalman"]},
           "faults": {"scenarios": {"none": {}}, "ratios": [["kalman", "rls_pf"]]}}
    ratio = _ratio("kalman", "rls_pf", "rmse", 1.2, 1.1, 1.3)
    rows = forests.rows("comparison", {"open": [ratio], "closed": [ratio]}, cfg)
    assert [r["label"] for r in rows] == ["closed loop", "open loop"]
    swept = [{**ratio, "sweep": "loop_bandwidth", "point": "0",
              "setting": '{"loop.bandwidth_hz": 2.0}'},
             {**ratio, "sweep": "forgetting", "point": "0", "setting": "{}"}]
    rows = forests.rows("loop_sweeps", {"sweeps": swept, "closed": [ratio]}, cfg)
    assert [r["label"] for r in rows] == ["as Tab. 1 (100 runs)", "bandwidth: bandwidth_hz=2"]
    flights = [{**ratio, "trajectory": "cbers2"},
               {**ratio, "trajectory": "cbers2", "axis": "azimuth"},
               {**ratio, "trajectory": "belevingsvlucht", "numerator": "rls_kf"}]
    closed = [{**ratio, "trajectory": "belevingsvlucht", "ratio": "0.05"}]
    rows = forests.rows("trajectories", {"trajectories": flights, "trajectories_closed": closed},
                        cfg)
    # the Tab. 1 axis and pair only, each loop its own series
    assert [(r["label"], r["series"], r["ratio"]) for r in rows] == [
        ("cbers2", "open loop", ratio["ratio"]), ("belevingsvlucht", "closed loop", "0.05")
    ]
    with pytest.raises(ValueError):
        forests.rows("nothing", {}, cfg)


def test_cli_forest_kinds_are_the_modules():
    from aptrack import cli, forests

    kind = next(kw for flag, kw in cli.ARGUMENTS["forest"] if flag == "--kind")
    assert sorted(kind["choices"]) == sorted(forests.KINDS)
