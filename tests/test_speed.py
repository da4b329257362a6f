"""aptrack.speed and the report's cost table: structure and consistency (never a time bound)."""

from __future__ import annotations

import math

from conftest import tiny_config as make_tiny

from aptrack import config, report, speed


def test_cost_table_is_consistent(default_config):
    tiny_config = make_tiny(default_config)
    costs = speed.cost_table(tiny_config, ["rls_pf", "kalman"], steps=200, batch=3)
    by = {c["variant"]: c for c in costs}
    assert list(by) == ["rls_pf", "kalman", "rls_pf (numpy reference)"]
    h = config.frame_period(tiny_config)
    for c in costs:
        assert c["us_per_step"] > 0 and math.isfinite(c["us_per_step"])
        # The real-time factor is the time per step times the steps per second.
        assert math.isclose(c["realtime_factor"], c["us_per_step"] * 1e-6 / h)
    pf = by["rls_pf"]
    n = tiny_config["trackers"]["n_particles"]
    assert math.isclose(pf["ns_per_particle_step"], pf["us_per_run_step"] * 1e3 / n)
    assert "ns_per_particle_step" not in by["kalman"]


def test_cost_text_follows_the_figures():
    costs = [
        {"variant": "rls_pf", "us_per_step": 10.0, "realtime_factor": 5e-4, "us_per_run_step": 9.0},
        {"variant": "kalman", "us_per_step": 30.0, "realtime_factor": 1.5e-3,
         "us_per_run_step": 2.0},
        {"variant": "rls_pf (numpy reference)", "us_per_step": 500.0, "realtime_factor": 0.025},
    ]
    text = report.cost_text(costs, 0.02)
    assert "10.0 us per step" in text and "0.50 ms per second" in text
    assert "100 kHz" in text and "50 times" in text
    rows = report.cost_rows(costs)
    assert rows[0]["real-time factor"] == "5.0e-04" and rows[2]["ns per particle-step"] == ""
