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
