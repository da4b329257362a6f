"""What the config's reasons rest on, measured on the paper's path (so it cannot go stale).

The comments of ``config/config.yaml`` give reasons, not results; the measured facts behind
two of them live here, where they are rerun instead of going stale: the identification's gate
leaves Gaussian noise alone, and the RLS wind-up guard is what keeps the paper's PF (without
the later robustness steps) from diverging on its own path.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from aptrack import config, evaluate, measure, scenario, trackers

RUNS = 4


@pytest.fixture(scope="module")
def paper_path(default_config):
    """The default config's path and the first runs of its Monte Carlo measurements."""
    cfg = copy.deepcopy(default_config)
    cfg["monte_carlo"]["runs"] = RUNS
    cfg = config.validate(cfg)
    data = measure.measurements(scenario.build(cfg["scenario"], config.frame_period(cfg)), cfg)
    return cfg, data


def pf_rmse(cfg, data, **options) -> np.ndarray:
    """Per run, rls_pf's radial RMSE (mrad) over the whole path with the given options."""
    res = trackers.track(data["z"], config.frame_period(cfg), "rls_pf", seed=cfg["seed"], **options)
    err = evaluate.tracking_errors(data["truth"], res.predicted)["radial"]
    return 1e3 * np.sqrt(np.nanmean(err**2, axis=-1))


def test_identify_gate_rejects_none_of_the_sensors_noise(paper_path):
    # 10 predictive std: with Gaussian noise no sample is gated, so the gate changes nothing.
    cfg, data = paper_path
    h = config.frame_period(cfg)
    gated = trackers.track(data["z"], h, "rls_kf", seed=1, identify_gate=10.0)
    open_ = trackers.track(data["z"], h, "rls_kf", seed=1, identify_gate=None)
    np.testing.assert_array_equal(gated.params, open_.params)
    np.testing.assert_array_equal(gated.predicted, open_.predicted)


def test_identify_gate_does_reject_a_gross_outlier(paper_path):
    # The control: the same comparison can fail. One absurd sample per run and axis is gated.
    cfg, data = paper_path
    h = config.frame_period(cfg)
    z = data["z"].copy()
    z[..., z.shape[-1] // 2] += 1.0  # 1 rad: thousands of predictive std away
    gated = trackers.track(z, h, "rls_kf", seed=1, identify_gate=10.0)
    open_ = trackers.track(z, h, "rls_kf", seed=1, identify_gate=None)
    assert not np.array_equal(gated.params, open_.params)


#: rls_pf as the previous release ran it (the rls_pf_plain variant): none of the robustness steps.
PLAIN = {"innovation_gate": None, "reacquire_after": None, "rescue_ess": None,
         "identify_fill": "skip"}


def test_windup_guard_keeps_the_plain_pf_on_the_paper_path(paper_path):
    # The guard at its default, and loosened tenfold with a short memory (r = 0.95, so that
    # forgetting acts): (a, b) then swing with the noise, and the PF without the robustness
    # steps diverges (measured on these runs: RMSE 3-38 mrad against 0.15 mrad).
    cfg, data = paper_path
    guarded = pf_rmse(cfg, data, forgetting=0.95, **PLAIN)
    loose = pf_rmse(cfg, data, forgetting=0.95, rls_windup_factor=10.0, **PLAIN)
    assert np.all(guarded < 1.0), guarded
    assert np.nanmean(loose) > 10 * np.mean(guarded), (loose, guarded)


def test_windup_guard_still_pays_with_the_robustness_steps(paper_path):
    # With the default innovation gate, re-initiation and collapse rescue the loosened guard no
    # longer diverges, but every run is worse (measured: 0.25 against 0.155 mrad).
    cfg, data = paper_path
    guarded = pf_rmse(cfg, data, forgetting=0.95)
    loose = pf_rmse(cfg, data, forgetting=0.95, rls_windup_factor=10.0)
    assert np.all(loose > 1.2 * guarded), (loose, guarded)
