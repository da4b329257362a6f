"""The sensor: the angles of Sec. 3's experiment as the tracking camera measures them.

Each Monte Carlo run adds its own white Gaussian noise (``measurement.meas_std_mrad`` per axis)
to the true azimuth and elevation of eq. (15). Run i draws from the i-th child of the
measurement stream of ``np.random.SeedSequence(seed)``, so every tracker sees the same
realisations (paired runs) and a run's noise does not depend on how many runs are made.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .scenario import Scenario

AXES = ("azimuth", "elevation")


def streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The two roots spawned from the config's seed: (measurement noise, trackers)."""
    meas, trackers = np.random.SeedSequence(seed).spawn(2)
    return meas, trackers


def tuning_stream(seed: int) -> np.random.SeedSequence:
    """A third root, for the held-out runs a baseline is tuned on (never used for Tab. 1)."""
    return np.random.SeedSequence(seed).spawn(3)[2]


def measurements(
    scn: Scenario, cfg: Mapping[str, Any], held_out: bool = False
) -> dict[str, np.ndarray]:
    """Noisy measurements of both axes for every Monte Carlo run.

    Parameters
    ----------
    scn
        The scenario (true angles).
    cfg
        The whole validated config (``seed``, ``measurement``, ``monte_carlo``, ``tuning``).
    held_out
        Draw the tuning runs (``tuning.runs`` of them, from :func:`tuning_stream`) instead.

    Returns
    -------
    dict
        ``t`` (T,), ``truth`` (2, T), ``z`` (R, 2, T) in rad, axes in :data:`AXES` order.
    """
    truth = np.stack([scn.azimuth, scn.elevation])
    runs = int(cfg["tuning"]["runs"] if held_out else cfg["monte_carlo"]["runs"])
    sigma = float(cfg["measurement"]["meas_std_mrad"]) * 1e-3
    meas_root = tuning_stream(int(cfg["seed"])) if held_out else streams(int(cfg["seed"]))[0]
    noise = np.stack(
        [np.random.default_rng(s).standard_normal(truth.shape) for s in meas_root.spawn(runs)]
    )
    return {"t": scn.t, "truth": truth, "z": truth[None] + sigma * noise}
