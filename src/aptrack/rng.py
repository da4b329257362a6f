"""Random streams: one rule for turning a seed into independent per-run seeds.

Every random function of the package takes ``seed``: an int, a ``np.random.SeedSequence`` or a
``np.random.Generator``. Run i of a batch uses the i-th child of that seed's sequence, so results
do not depend on how runs are batched or split. Spawning is stateful in numpy (a sequence
remembers how many children it has handed out); :func:`run_seeds` spawns from a copy, so two
calls with the same seed object always give the same runs. A :class:`Runs` seed stands for a
slice of a batch (runs ``start``, ``start + 1``, ... of a seed), so a long batch can be run in
chunks, each reporting progress, with the numbers of one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Runs:
    """Runs ``start``, ``start + 1``, ... of ``seed``: a chunk of a larger batch."""

    seed: int | np.random.SeedSequence | np.random.Generator
    start: int


Seed = int | np.random.SeedSequence | np.random.Generator | Runs


def root(seed: Seed) -> np.random.SeedSequence:
    """A fresh copy of the seed sequence behind ``seed`` (never the caller's own object)."""
    if isinstance(seed, Runs):
        return run_seeds(seed, 1)[0]
    if isinstance(seed, np.random.Generator):
        seed = seed.bit_generator.seed_seq
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key)
    return np.random.SeedSequence(seed)


def run_seeds(seed: Seed, runs: int) -> list[np.random.SeedSequence]:
    """Run i's seed: the i-th child of ``seed``'s sequence, for i < ``runs``.

    Parameters
    ----------
    seed
        An int, SeedSequence or Generator (its seed sequence is used, not its state).
    runs
        How many runs.

    Returns
    -------
    list of SeedSequence
    """
    if isinstance(seed, Runs):
        return root(seed.seed).spawn(seed.start + runs)[seed.start :]
    return root(seed).spawn(runs)
