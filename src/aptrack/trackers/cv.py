"""``cv``: the constant-velocity Kalman filter, the simplest tracker a pointing engineer tries.

State (angle, rate); the rate is a random walk driven by a white acceleration of PSD
``cv_process_noise`` q (rad^2/s^3; not the jerk PSD ``process_noise`` of eq. 2, which this
model has no place for). Over one step h (Bar-Shalom, Li & Kirubarajan, Sec. 6.2):

    F = [[1, h], [0, 1]],
    Q = q [[h^3/3, h^2/2], [h^2/2, h]]            (``process_noise_model: exact``: white
                                                   acceleration, filterpy's
                                                   ``Q_continuous_white_noise(2, h, q)``),
    Q = (q/h) g g^T,  g = [h^2/2, h]^T            (``held``: the acceleration held over the
                                                   step, as the third-order models' default).

Its ``filtered`` state is (angle, rate, 0), the acceleration the model assumes.

The paper's Kalman row (Tab. 1) looks like a filter weaker than the constant-acceleration one,
and constant velocity is the usual weaker choice.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import Option
from .linear import GATE, BaselineEntry, Model, factory

#: The constant-velocity model's own noise: the shared ``process_noise`` is a jerk PSD.
CV_PROCESS_NOISE = Option(
    "cv_process_noise",
    1.0e-5,
    {"type": "number", "minimum": 0},
    "rad^2/s^3",
    "PSD q of the white acceleration of the constant-velocity model (cv, and the imm's cv mode)",
    tunable=True,
)


def cv_model(h: float, q: float, kind: str = "held") -> Model:
    """The constant-velocity model over one step h, white-acceleration PSD q (rad^2/s^3)."""
    F = np.array([[1.0, h], [0.0, 1.0]])
    if kind == "exact":
        Q = q * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
    elif kind == "held":
        g = np.array([h**2 / 2, h])
        Q = (q / h) * np.outer(g, g)
    else:
        raise ValueError(f"process_noise_model must be 'held' or 'exact', got {kind!r}")

    def carry(m: np.ndarray, dt: float) -> np.ndarray:
        return np.stack([m[:, 0] + dt * m[:, 1], m[:, 1]], axis=-1)

    return Model(F, np.zeros(2), Q, carry, name="cv")


def build(h: float, opts: dict[str, Any]) -> Model:
    """The ``cv`` tracker's model from its options."""
    return cv_model(h, float(opts["cv_process_noise"]), opts["process_noise_model"])


ENTRIES = (
    BaselineEntry(
        "cv",
        factory(build),
        ("numpy", "filterpy"),
        (CV_PROCESS_NOISE,),
        "constant-velocity Kalman filter (white acceleration)",
        shared=("meas_std", "process_noise_model", "prior_std", *GATE),
    ),
)
