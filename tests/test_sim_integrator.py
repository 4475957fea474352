"""Tests of pidob_design.sim.integrator: batched RK4, step plans, divergence detection."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from pidob_design.sim.integrator import plan_steps, rk4_step


def _linear_solution(step: float) -> tuple[np.ndarray, np.ndarray]:
    matrix = np.array([[-10.0, 1.0], [-100.0, 0.0]])  # the paper observer's error matrix
    states = np.array([[1.0, 0.0], [0.0, 2.0], [0.5, -0.5]])
    steps = round(1.0 / step)
    x = states.copy()
    for index in range(steps):
        x = rk4_step(lambda _t, y: y @ matrix.T, index * step, x, step)
    return x, states @ expm(matrix).T


def test_rk4_is_fourth_order_and_batched() -> None:
    coarse, exact = _linear_solution(0.02)
    fine, _ = _linear_solution(0.01)
    error_coarse, error_fine = np.abs(coarse - exact).max(), np.abs(fine - exact).max()
    np.testing.assert_allclose(error_coarse / error_fine, 16.0, rtol=0.1)  # 2⁴
    assert error_fine < 1e-6


def test_first_slope_is_reused() -> None:
    calls = []

    def derivative(t: float, y: np.ndarray) -> np.ndarray:
        calls.append(t)
        return -y

    state = np.ones((2, 1))
    slope = derivative(0.0, state)
    calls.clear()
    reused = rk4_step(derivative, 0.0, state, 0.1, first_slope=slope)
    assert len(calls) == 3
    np.testing.assert_allclose(reused, rk4_step(derivative, 0.0, state, 0.1), rtol=1e-15)


@pytest.mark.parametrize(
    ("duration", "step", "rate", "expected"),
    [
        (10.0, 1e-3, None, (1e-3, 10000, 1)),
        (1.0, 0.3, None, (0.25, 4, 1)),
        (10.0, 1e-3, 200.0, (1e-3, 10000, 5)),
        (1.0, 1e-3, 300.0, (1 / 300 / 4, 1200, 4)),
    ],
    ids=["paper", "rounded-step", "200Hz", "300Hz"],
)
def test_plan_steps(duration: float, step: float, rate: float | None, expected: tuple) -> None:
    plan = plan_steps(duration, step, rate)
    np.testing.assert_allclose(plan.step, expected[0], rtol=1e-12)
    assert (plan.steps, plan.substeps) == expected[1:]
    assert plan.step <= step * (1 + 1e-12)
    np.testing.assert_allclose(plan.times[-1], plan.duration, rtol=1e-12)
