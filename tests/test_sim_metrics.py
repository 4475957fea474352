"""Tests of pidob_design.sim.metrics: the streaming accumulator against the plain definitions."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.sim.metrics import MetricAccumulator, settling_band, settling_time
from tests.references import max_after, rms, sign_change_rate


def test_settling_time_of_a_known_decay() -> None:
    # |e| = 0.5 e^(−t): the 2 % band of 0.5 is left for good at t = ln 50 = 3.912 s.
    times = np.linspace(0, 10, 10001)
    error = (0.5 * np.exp(-times))[None, :, None] * np.ones((1, 1, 3))
    band = settling_band([[0.5, 0.0, 0.0]])
    np.testing.assert_allclose(band, 0.01, rtol=1e-15)
    np.testing.assert_allclose(settling_time(times, error, band), np.log(50), atol=1.5e-3)
    stuck = error + 0.02
    assert np.isnan(settling_time(times, stuck, band)).all()
    assert np.isnan(settling_time(times, error, [0.0])).all()


@pytest.mark.parametrize("chunk", [1, 7, 64, 1001], ids=["1", "7", "64", "whole"])
def test_accumulator_equals_definitions(chunk: int) -> None:
    rng = np.random.default_rng(5)
    samples, points, step = 4, 1001, 0.01
    times = np.arange(points) * step
    decay = np.exp(-times)[None, :, None]
    error = decay * rng.normal(size=(samples, 1, 3)) + 0.003 * rng.normal(size=(samples, points, 3))
    torque = rng.normal(size=(samples, points, 3))
    estimation = rng.normal(size=(samples, points, 3)) * decay
    rate_error = rng.normal(size=(samples, points, 3))
    speed = rng.uniform(100, 600, size=(samples, points, 4))
    saturated = rng.uniform(size=(samples, points, 4)) < 0.1
    band = settling_band(error[:, 0])
    accumulator = MetricAccumulator(samples, band, 5.0, 4.0, step, rotors=True)
    for start in range(0, points, chunk):
        part = slice(start, start + chunk)
        accumulator.update(
            times[part],
            error[:, part],
            torque[:, part],
            estimation[:, part],
            rate_error[:, part],
            speed[:, part],
            saturated[:, part].astype(float),
        )
    result = accumulator.result()
    np.testing.assert_array_equal(result.settling_time, settling_time(times, error, band))
    np.testing.assert_allclose(
        result.max_error_after_transient, max_after(times, error, 5.0), rtol=1e-15
    )
    np.testing.assert_allclose(result.rms_error, rms(error), rtol=1e-12)
    np.testing.assert_allclose(result.rms_error_after_transient, rms(error, times, 5.0), rtol=1e-12)
    np.testing.assert_allclose(result.peak_torque, np.abs(torque).max(axis=1), rtol=1e-15)
    np.testing.assert_allclose(
        result.max_estimation_error_after_te, max_after(times, estimation, 4.0), rtol=1e-15
    )
    np.testing.assert_allclose(
        result.chattering_rate, sign_change_rate(times, rate_error, 5.0), rtol=1e-12
    )
    np.testing.assert_allclose(result.peak_rotor_speed, speed.max(axis=1), rtol=1e-15)
    np.testing.assert_allclose(
        result.time_saturated, saturated[:, :-1].sum(axis=1) * step, rtol=1e-12
    )


def test_metrics_to_dict_is_json_safe() -> None:
    accumulator = MetricAccumulator(1, [0.01], 0.5, 0.5, 0.1, rotors=False)
    times = np.linspace(0, 1, 11)
    values = np.ones((1, 11, 3))
    accumulator.update(times, values, values, values, values)
    metrics = accumulator.result().sample(0).with_baseline([2.0, 2.0, 2.0])
    data = metrics.to_dict()
    assert data["axes"]["roll"]["settling_time"] is None  # never settles: NaN → None
    np.testing.assert_allclose(data["axes"]["pitch"]["improvement"], 2.0, rtol=1e-15)
    assert data["rotors"] == {"available": False, "peak_speed": None, "time_saturated": None}
