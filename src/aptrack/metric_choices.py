"""Tab. 1's open metric choices measured: the settling band and the response after each join.

The paper reports response times (3.6 s for its PF, 6.3 s for the Kalman filter) without a
definition. :mod:`aptrack.metrics` takes the response time as the time to the first *settled
lock*: the error within ``settle_band`` x FOV for ``hold_s`` seconds. Two choices there are the
replication's, and this module measures what they change, from the closed loop's own tracks
(no tracker is rerun):

- the settling band. ``metrics.settle_band`` (the default 1: settled means in lock and staying
  there) against each band of ``metrics.settle_bands`` (fractions of the FOV, e.g. 2/3: the
  paper's "generally less than 2 mrad"): Tab. 1's four indicators re-scored at each (the band
  moves the response time, hence the tracking window over which the error margin and the RMSE
  are taken; the lose-tracking time uses the FOV itself);
- the response after each change of motion form: at every segment join (not the start),
  ``metrics.indicators``' ``segment_response_time``, the time from the join to the first
  settled lock starting at or after it (0 when the lock holds across the join; the segment's
  length when none starts in it), at the configured band. Tab. 1's response time stays the
  initial one, the paper's "initial stage of tracking".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import evaluate, metrics


def rows(
    truth: np.ndarray,
    t: np.ndarray,
    pointing: Mapping[str, np.ndarray],
    cfg: Mapping[str, Any],
    segment_starts: Sequence[float],
) -> list[dict[str, Any]]:
    """The settling bands' Tab. 1 and the response after each segment join, long form.

    Parameters
    ----------
    truth : (2, T) true azimuth and elevation, rad.
    t : (T,) sample times, s.
    pointing : ``{variant: (R, 2, T) pointing angle}`` (or predictions: any angle scored as
        truth minus it).
    cfg : the config (``metrics``: ``settle_band``, ``settle_bands``, ``tab1_axis``, ...).
    segment_starts : the scenario's segment start times, s; the first (the start) is skipped.

    Returns
    -------
    list of dict
        ``kind`` (``settle_band`` or ``segment_response``), ``variant``, ``setting`` (the band,
        a fraction of the FOV; or the join's number and time), ``configured`` (1 for the
        configured band), ``indicator``, ``unit``, ``mean``, ``ci_low``, ``ci_high``, ``runs``,
        on ``metrics.tab1_axis``.
    """
    m = cfg["metrics"]
    axis = m["tab1_axis"]
    bands = list(dict.fromkeys([float(m["settle_band"]), *map(float, m.get("settle_bands", []))]))
    errors = {v: evaluate.tracking_errors(truth, p)[axis] for v, p in pointing.items()}
    out: list[dict[str, Any]] = []
    for band in bands:
        bcfg = {**cfg, "metrics": {**m, "settle_band": band}}
        per_run = {v: evaluate.run_indicators({axis: e}, t, bcfg) for v, e in errors.items()}
        extra = {"kind": "settle_band", "setting": f"{band:.4g}",
                 "configured": int(band == float(m["settle_band"]))}
        for r in evaluate.summarise(per_run, bcfg):
            out.append({**extra, "variant": r.pop("tracker"), **r})
    joins = [float(s) for s in segment_starts[1:]]
    fov = float(m["fov_mrad"]) * 1e-3
    for v, e in errors.items():
        ind = metrics.indicators(e, t, fov, **evaluate.indicator_options(cfg),
                                 segment_starts=[float(t[0]), *joins])
        per_join = np.asarray(ind["segment_response_time"], dtype=float)[:, 1:]
        mean, lo, hi = evaluate.mean_ci(per_join, cfg)
        for j, s in enumerate(joins):
            out.append({
                "kind": "segment_response", "setting": f"join {j + 1} ({s:g} s)",
                "configured": 1, "variant": v, "axis": axis,
                "indicator": "segment_response_time", "unit": "s", "mean": float(mean[j]),
                "ci_low": float(lo[j]), "ci_high": float(hi[j]), "runs": per_join.shape[0],
            })
    return out
