"""Tests of pidob_design.sim.observer: the PI disturbance observer of paper eq. 3."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from pidob_design.sim.observer import (
    PIDisturbanceObserver,
    observer_derivative,
    zoh_observer_matrices,
)
from pidob_design.sim.plant import angular_acceleration
from pidob_design.symbolic.bridge import observer_error_matrices

INERTIA = np.array([0.177, 0.177, 0.334])  # paper Table I, kg·m²


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


@pytest.mark.parametrize(
    ("k1", "k2"), [(10.0, 100.0), (4.0, 3.0), (30.0, 225.0)], ids=["paper", "overdamped", "fast"]
)
def test_error_dynamics_match_symbolic_bridge(
    rng: np.random.Generator, k1: float, k2: float
) -> None:
    # With Ĵ = J: η̇ = −k1 η + e and ė = ζ − k2 η (paper eq. 4), A from the sympy bridge.
    rates, torque, disturbance, rate_estimate, estimate = rng.normal(size=(5, 3))
    plant = angular_acceleration(rates, torque, disturbance, INERTIA)
    rate_derivative, estimate_derivative = observer_derivative(
        rate_estimate, estimate, rates, torque, [k1] * 3, [k2] * 3, INERTIA
    )
    innovation, error = rates - rate_estimate, disturbance - estimate
    matrix, _ = observer_error_matrices(k1, k2)
    for axis in range(3):
        expected = matrix @ [innovation[axis], error[axis]]
        got = [plant[axis] - rate_derivative[axis], -estimate_derivative[axis]]  # ζ = 0
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("period", [1e-3, 0.01, 0.2], ids=["1kHz", "100Hz", "5Hz"])
def test_zoh_matrices_match_scipy(period: float) -> None:
    k1, k2 = np.array([10.0, 6.0, 20.0]), np.array([100.0, 9.0, 400.0])
    transition, integral = zoh_observer_matrices(k1, k2, period)
    for axis in range(3):
        a = np.array([[-k1[axis], 1.0], [-k2[axis], 0.0]])
        discrete = cont2discrete((a, np.eye(2), np.eye(2), np.zeros((2, 2))), period, "zoh")
        np.testing.assert_allclose(transition[axis], discrete[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(integral[axis], discrete[1], rtol=1e-12, atol=1e-14)


def test_update_equals_continuous_solution_with_held_inputs(rng: np.random.Generator) -> None:
    # One discrete update = the exact solution of eq. 3 with ω and τ held over the step.
    k1, k2 = np.array([10.0, 10.0, 10.0]), np.array([100.0, 100.0, 100.0])
    model = INERTIA * np.array([1.1, 0.9, 1.2])
    rates, torque = rng.normal(size=(2, 3))
    observer = PIDisturbanceObserver(k1, k2, model, rng.normal(size=3), rng.normal(size=3))
    start = np.concatenate((observer.rate_estimate, observer.disturbance_estimate))
    period = 0.05

    def held(_: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate(observer_derivative(x[:3], x[3:], rates, torque, k1, k2, model))

    reference = solve_ivp(held, (0, period), start, method="DOP853", rtol=1e-12, atol=1e-14)
    estimate = observer.update(rates, torque, period)
    np.testing.assert_allclose(observer.rate_estimate, reference.y[:3, -1], rtol=0, atol=1e-11)
    np.testing.assert_allclose(estimate, reference.y[3:, -1], rtol=0, atol=1e-11)


def test_constant_disturbance_is_recovered() -> None:
    # A vehicle at rest under τ = −J d holds still (ω = 0); d̂ must converge to d.
    disturbance = np.array([0.5, -0.2, 0.25])
    torque = -INERTIA * disturbance
    observer = PIDisturbanceObserver([10.0] * 3, [100.0] * 3, INERTIA)
    for _ in range(300):
        estimate = observer.update(np.zeros(3), torque, 0.01)
    np.testing.assert_allclose(estimate, disturbance, rtol=0, atol=1e-6)
    observer.reset()
    np.testing.assert_array_equal(observer.disturbance_estimate, np.zeros(3))


def test_batched_observer_equals_separate_observers(rng: np.random.Generator) -> None:
    models = INERTIA * (1 + rng.uniform(-0.2, 0.2, size=(4, 3)))
    batch = PIDisturbanceObserver([10.0] * 3, [100.0] * 3, models)
    singles = [PIDisturbanceObserver([10.0] * 3, [100.0] * 3, item) for item in models]
    for _ in range(5):
        rates, torque = rng.normal(size=(2, 4, 3))
        batched = batch.update(rates, torque, 0.01)
        for index, single in enumerate(singles):
            np.testing.assert_allclose(
                single.update(rates[index], torque[index], 0.01),
                batched[index],
                rtol=1e-14,
                atol=1e-15,
            )


def test_rejects_non_positive_inertia() -> None:
    with pytest.raises(ValueError, match="inertia_model"):
        PIDisturbanceObserver([10.0] * 3, [100.0] * 3, [0.1, 0.0, 0.2])
