"""aptrack: a replication of Cao & Guo (2015), adaptive parameter identification tracking.

The package follows the paper one module per idea: :mod:`aptrack.scenario` (Sec. 3, the wall
experiment), :mod:`aptrack.model` (eq. 1-2), :mod:`aptrack.identify` (eq. 3-10),
:mod:`aptrack.particle` (eq. 11-13), :mod:`aptrack.trackers` (the trackers compared in Tab. 1),
:mod:`aptrack.metrics` (Tab. 1's indicators) and :mod:`aptrack.plots` (Fig. 3, Fig. 4).
"""

__version__ = "0.1.0"
