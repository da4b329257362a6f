"""Long stages log progress by running their runs in batches, with the numbers of one call."""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import config, experiment, measure, rng, scenario


def test_runs_seed_is_a_slice_of_the_batch():
    whole = rng.run_seeds(7, 5)
    part = rng.run_seeds(rng.Runs(7, 2), 3)
    assert [s.spawn_key for s in part] == [s.spawn_key for s in whole[2:]]
    assert rng.root(rng.Runs(7, 4)).spawn_key == whole[4].spawn_key


@pytest.mark.parametrize("variant", ["rls_pf", "kalman", "rls_kf"])
def test_chunked_run_equals_one_call_and_logs_each_chunk(tiny_config_file, variant):
    cfg = config.load(tiny_config_file)
    cfg["monte_carlo"]["runs"] = 5
    data = measure.measurements(scenario.build(cfg["scenario"], config.frame_period(cfg)), cfg)
    _, whole = experiment.run_variant(cfg, variant, data["z"])
    lines = []
    _, parts = experiment.run_variant(cfg, variant, data["z"], chunks=3, progress=lines.append)
    assert np.array_equal(whole.predicted, parts.predicted, equal_nan=True)
    assert np.array_equal(whole.filtered, parts.filtered, equal_nan=True)
    if whole.params is not None:
        assert np.array_equal(whole.params, parts.params, equal_nan=True)
    for key, value in whole.info.items():
        assert np.array_equal(np.asarray(value), np.asarray(parts.info[key])), key
    assert len(lines) == 3 and lines[-1].startswith(f"{variant}: 5 of 5 runs (100%)")
