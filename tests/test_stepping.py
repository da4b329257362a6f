"""The per-step interface (trackers.make) against the whole-series one (trackers.track).

Contract: after the hand-over (the first update with a finite z), stepping predict() / update()
frame by frame gives what track() gives: to rounding for the Kalman family; for the particle
filter, identical resampling and (a, b), and predictions within 1e-6 sigma (the same tolerance as
the two PF engines are held to). A run's outputs before its first finite measurement are NaN,
and from its hand-over on it is the same run as one started there.
"""

from __future__ import annotations

import numpy as np
import pytest

from aptrack import config, rng, trackers

H = 0.02
SIGMA = 2e-4
TOL = 1e-6
ENGINE_CASES = [(m, e) for m in trackers.ESTIMATORS for e in trackers.ENGINES[m]]


def series(T: int, runs: int, seed: int) -> np.ndarray:
    t = np.arange(T) * H
    truth = 0.01 * np.sin(0.5 * t) + 0.002 * t + 0.3
    z = truth + SIGMA * np.random.default_rng(seed).standard_normal((runs, T))
    z[1, 50:60] = np.nan  # a gap
    z[2, ::9] = np.nan  # regular dropouts, the first sample included
    z[3, :25] = np.nan  # a late hand-over
    return z


def options(method: str) -> dict:
    return {"n_particles": 300} if method == "rls_pf" else {}


def step(f: trackers.Filter, z: np.ndarray):
    """predict() values where a run is handed over, the hand-over's prior mean where it is."""
    predicted = np.full(z.shape, np.nan)
    params = []
    f.update(z[:, 0])
    predicted[:, 0] = f.prediction
    for k in range(1, z.shape[1]):
        live = f.live.copy()
        p = f.predict()
        assert np.all(np.isnan(p[~live]))
        params.append(f.params)
        f.update(z[:, k])
        predicted[:, k] = np.where(live, p, f.prediction)
    return predicted, params, f


@pytest.mark.parametrize(("method", "engine"), ENGINE_CASES)
def test_stepping_gives_what_track_gives(method, engine):
    z = series(300, 4, 1)
    res = trackers.track(z, H, method, seed=5, engine=engine, **options(method))
    f = trackers.make(method, H, runs=4, seed=5, engine=engine, **options(method))
    predicted, params, f = step(f, z)
    if method == "rls_pf":
        np.testing.assert_allclose(predicted, res.predicted, rtol=0, atol=TOL * SIGMA)
        np.testing.assert_array_equal(np.stack(params, axis=1), res.params[:, 1:])
        np.testing.assert_array_equal(f.info()["resamples"], res.info["resamples"])
    else:
        np.testing.assert_allclose(predicted, res.predicted, rtol=1e-12, atol=1e-15)
        if res.params is not None:
            np.testing.assert_array_equal(np.stack(params, axis=1), res.params[:, 1:])
    np.testing.assert_allclose(f.mean, res.filtered[:, -1], rtol=1e-9, atol=TOL * SIGMA)


@pytest.mark.parametrize(("method", "engine"), ENGINE_CASES)
def test_a_run_before_its_first_measurement(method, engine):
    """NaN until the hand-over; from there the run is the one that starts at its first sample."""
    z = series(200, 4, 2)
    res = trackers.track(z, H, method, seed=3, engine=engine, **options(method))
    late = res.predicted[3]
    assert np.all(np.isnan(late[:25])) and np.all(np.isnan(res.filtered[3, :25]))
    assert np.all(np.isfinite(late[25:]))
    child = rng.run_seeds(3, 4)[3]
    alone = trackers.track(z[3, 25:], H, method, seed=child, engine=engine, **options(method))
    np.testing.assert_allclose(late[25:], alone.predicted, rtol=1e-12, atol=1e-15)
    # The hand-over frame's prediction is the prior mean, at the measurement.
    assert abs(late[25] - z[3, 25]) < 5 * SIGMA


def test_prediction_before_handover_is_nan_and_draws_nothing():
    f = trackers.make("rls_pf", H, runs=2, seed=0, n_particles=50)
    assert f.mean.shape == (2, 3) and np.all(np.isnan(f.mean))
    f.update(np.array([np.nan, 0.1]))
    p = f.predict()
    assert np.isnan(p[0]) and np.isfinite(p[1])
    before = f.state.rng[0].copy()
    f.update(np.array([np.nan, 0.1]))
    f.predict()
    np.testing.assert_array_equal(f.state.rng[0], before)  # run 0 drew nothing


@pytest.mark.parametrize("method", trackers.ESTIMATORS)
def test_batched_runs_are_the_children_of_the_seed(method):
    z = series(150, 4, 3)
    batched = trackers.track(z, H, method, seed=11, **options(method))
    for i, child in enumerate(rng.run_seeds(11, 4)):
        single = trackers.track(z[i], H, method, seed=child, **options(method))
        np.testing.assert_array_equal(single.predicted, batched.predicted[i])


def test_a_generator_seed_gives_the_same_runs_twice():
    """Seeding from a caller's Generator spawns from a copy: no hidden state."""
    z = series(100, 4, 4)
    g = np.random.default_rng(9)
    a = trackers.track(z, H, "rls_pf", seed=g, n_particles=100)
    b = trackers.track(z, H, "rls_pf", seed=g, n_particles=100)
    np.testing.assert_array_equal(a.predicted, b.predicted)
    assert [s.spawn_key for s in rng.run_seeds(g, 3)] == [(0,), (1,), (2,)]


def test_kalman_extrapolate_is_the_next_prediction():
    z = series(100, 4, 5)
    f = trackers.make("kalman", H, runs=4, seed=0)
    for k in range(60):
        if k:
            f.predict()
        f.update(z[:, k])
    ahead = f.extrapolate(H)
    mean = f.mean
    # Carried 0.35 s by the constant-acceleration model: x + v t + a t^2 / 2, v + a t, a.
    dt = 0.35
    far = f.extrapolate(dt)
    np.testing.assert_allclose(far[:, 0], mean[:, 0] + dt * mean[:, 1] + 0.5 * dt**2 * mean[:, 2])
    np.testing.assert_allclose(far[:, 1], mean[:, 1] + dt * mean[:, 2])
    np.testing.assert_array_equal(f.extrapolate(0.0), mean)
    np.testing.assert_array_equal(f.mean, mean)  # extrapolating changed nothing
    np.testing.assert_allclose(f.predict(), ahead[:, 0], rtol=1e-14)


@pytest.mark.parametrize("engine", trackers.PF_ENGINES)
def test_pf_extrapolate_is_the_noise_free_prediction(engine):
    """With no process noise and no resampling, the PF's prediction is F m + u exactly."""
    z = series(100, 4, 6)
    kw = {
        "n_particles": 200,
        "process_noise": 0.0,
        "resample_threshold": 1e-12,
        "regularisation": 0.0,
    }
    f = trackers.make("rls_pf", H, runs=4, seed=1, engine=engine, **kw)
    for k in range(40):
        if k:
            f.predict()
        f.update(z[:, k])
    ahead = f.extrapolate(H)
    live = np.isfinite(ahead[:, 0])
    np.testing.assert_allclose(f.predict()[live], ahead[live, 0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("call", ["track", "make"])
def test_an_option_the_tracker_does_not_declare_is_refused(call):
    z = series(20, 4, 7)
    with pytest.raises(TypeError, match="'n_particles' is not an option of tracker 'kalman'"):
        if call == "track":
            trackers.track(z, H, "kalman", n_particles=10)
        else:
            trackers.make("kalman", H, runs=4, n_particles=10)
    with pytest.raises(ValueError, match=r"^n_particles: "):
        trackers.make("rls_pf", H, runs=4, n_particles=0)
    with pytest.raises(ValueError, match=r"^meas_std: NaN"):
        trackers.make("kalman", H, runs=4, meas_std=float("nan"))
    with pytest.raises(ValueError, match="unknown tracker 'no_such_tracker'"):
        trackers.make("no_such_tracker", H, runs=4)


#: Shared options a tracker does not take: cv and cs have their own noise in place of the
#: jerk PSD. The oracle filters nothing.
NOT_TAKEN = {"cv": {"process_noise"}, "cs": {"process_noise"}}


def test_every_tracker_takes_the_shared_options():
    for name, e in trackers.REGISTRY.items():
        declared = e.all_options()
        missing = {o.name for o in trackers.SHARED} - set(declared)
        assert missing == NOT_TAKEN.get(name, set()), name
        for opt in declared.values():
            assert opt.reason and isinstance(opt.schema, dict), (name, opt.name)
    assert "prior_std" in trackers.DEFAULTS


def test_the_schema_file_follows_the_registry():
    """config/trackers.schema.yaml is what the registry declares (python -m aptrack schema)."""
    assert config.TRACKERS_SCHEMA.read_text() == config.trackers_schema_text()
    frag = trackers.schema_fragment()["$defs"]
    assert frag["method"]["enum"] == list(trackers.METHODS)
    assert set(frag["tracker_params"]["properties"]) == set(trackers.DEFAULTS)


def test_a_variant_setting_an_undeclared_option_is_refused(default_config):
    cfg = {**default_config, "variants": {**default_config["variants"]}}
    cfg["variants"]["kalman_n"] = {"method": "kalman", "n_particles": 10}
    with pytest.raises(config.ConfigError, match=r"^config error: variants\.kalman_n\.n_particles"):
        config.validate(cfg)
    cfg["variants"].pop("kalman_n")
    cfg["variants"]["odd"] = {"method": "no_such_tracker"}
    with pytest.raises(config.ConfigError, match=r"variants\.odd\.method"):
        config.validate(cfg)


def test_config_files_merge_as_snakemake_merges(tmp_path, default_config):
    over = tmp_path / "over.yaml"
    over.write_text("trackers:\n  n_particles: 250\nmonte_carlo: {runs: 7}\n")
    merged = config.load(config.DEFAULT_CONFIG, over)
    assert merged["trackers"]["n_particles"] == 250
    assert merged["trackers"]["forgetting"] == default_config["trackers"]["forgetting"]
    assert merged["monte_carlo"]["runs"] == 7
    joined = config.load(f"{config.DEFAULT_CONFIG}:{over}")
    assert joined == merged
    over.write_text("trackers:\n  n_particles: -1\n")
    with pytest.raises(config.ConfigError, match=r"^config error: trackers\.n_particles"):
        config.load(config.DEFAULT_CONFIG, over)


def test_the_oracle_is_registered_but_only_the_loop_drives_it():
    assert "oracle" in trackers.METHODS and "oracle" not in trackers.ESTIMATORS
    z = series(20, 4, 8)
    for call in (
        lambda: trackers.track(z, H, "oracle"),
        lambda: trackers.make("oracle", H, runs=4),
    ):
        with pytest.raises(ValueError, match=r"^'oracle' needs the truth"):
            call()


def test_update_predict_is_update_then_predict():
    """The compiled PF's fused step (the closed loop's) gives what update() then predict() give."""
    z = series(200, 5, seed=4)
    z[0, 120] += 0.05  # an outlier: gated, then coasting
    a = trackers.make("rls_pf", H, runs=5, seed=2, n_particles=200)
    b = trackers.make("rls_pf", H, runs=5, seed=2, n_particles=200)
    for k in range(z.shape[1]):
        a.update(z[:, k])
        mean_a, ext_a = a.mean, a.extrapolate(1.5 * H)
        pred_a = a.predict()
        pred_b = b.update_predict(z[:, k])
        np.testing.assert_array_equal(b.mean, mean_a)
        np.testing.assert_array_equal(b.extrapolate(1.5 * H), ext_a)
        np.testing.assert_array_equal(pred_b, pred_a)
        np.testing.assert_array_equal(b.params, a.params)
    for key, value in a.info().items():
        np.testing.assert_array_equal(b.info()[key], value)


def test_held_update_runs_as_if_run_at_once():
    """The compiled PF holds an update until the filter is read (then fuses it with the next
    prediction): the same numbers as a filter read after every update, whatever the caller does
    to its array meanwhile, and an update read by mean, info or extrapolate alone."""
    z = series(120, 4, seed=6)
    held = trackers.make("rls_pf", H, runs=4, seed=8, n_particles=200)
    eager = trackers.make("rls_pf", H, runs=4, seed=8, n_particles=200)
    buf = np.empty(4)
    for k in range(z.shape[1]):
        buf[:] = z[:, k]
        held.update(buf)
        buf[:] = 1e3  # the caller reuses its array before the update has run
        eager.update(z[:, k])
        mean = eager.mean  # read: the update runs now, on its own
        if k % 10 == 3:
            np.testing.assert_array_equal(held.extrapolate(0.03), eager.extrapolate(0.03))
        np.testing.assert_array_equal(held.predict(), eager.predict())
        np.testing.assert_array_equal(held.params, eager.params)
    held.update(z[:, 0])
    eager.update(z[:, 0])
    np.testing.assert_array_equal(held.mean, eager.mean)
    assert not np.array_equal(held.mean, mean)
    for key, value in eager.info().items():
        np.testing.assert_array_equal(held.info()[key], value)
