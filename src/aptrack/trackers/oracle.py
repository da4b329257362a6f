"""``oracle``: the true angle itself, the closed loop's floor.

In the closed pointing loop (:mod:`aptrack.loop`) the oracle's command is the true angle (and,
with rate feed-forward, its rate) at the time the command acts, through the same servo: the same
command law with perfect knowledge, which separates the servo's own lag from what each tracker
adds. It needs the truth, so it is no filter of measurements: :func:`aptrack.trackers.track` and
:func:`aptrack.trackers.make` refuse it, and only :func:`aptrack.loop.simulate` drives it.
"""

from __future__ import annotations

from typing import Any

from .base import Entry


def _refuse(*args: Any, **kwargs: Any):
    raise ValueError("'oracle' needs the truth: it runs only in aptrack.loop.simulate")


ENTRIES = (
    Entry(
        "oracle",
        _refuse,
        ("loop",),
        (),
        "the true angle through the same servo: the closed loop's floor",
        series=_refuse,
        needs_truth=True,
    ),
)
