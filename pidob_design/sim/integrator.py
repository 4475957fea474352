"""Fixed-step RK4 batched over Monte Carlo samples, and step planning.

States are arrays of shape (samples, n): one RK4 step advances every sample at once, so a
Monte Carlo campaign costs one vectorised run instead of a Python loop of solver calls.
A sampled controller ticks every ``substeps`` integration steps; its torque is held (ZOH)
across them, so the right-hand side is smooth inside every step and RK4 keeps its fourth
order. A discontinuous law in continuous time (the pure sign of the switching law) is
evaluated at every RK4 stage; there RK4 is only first order across switching instants and
the step length sets the chattering amplitude (about β·h in z2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["StepPlan", "plan_steps", "rk4_step"]

Array = NDArray[np.float64]


def rk4_step(
    derivative: Callable[[float, Array], Array],
    t: float,
    state: Array,
    step: float,
    first_slope: Array | None = None,
) -> Array:
    """Advance ``state`` by one classical Runge–Kutta step.

    Parameters
    ----------
    derivative : callable
        f(t, state) -> dstate/dt, same shape as ``state``.
    t : float
        Time at the start of the step, s.
    state : ndarray, shape (samples, n)
        State at ``t``.
    step : float
        Step length h in s.
    first_slope : ndarray, optional
        f(t, state) if already evaluated (it is reused, not recomputed).
    """
    half = 0.5 * step
    k1 = derivative(t, state) if first_slope is None else first_slope
    k2 = derivative(t + half, state + half * k1)
    k3 = derivative(t + half, state + half * k2)
    k4 = derivative(t + step, state + step * k3)
    total = k2 + k3
    total *= 2.0
    total += k1
    total += k4
    total *= step / 6.0
    total += state
    return total


@dataclass(frozen=True)
class StepPlan:
    """How a run is cut into integration steps and controller ticks.

    Attributes
    ----------
    step : float
        Integration step h in s (at most the requested step).
    steps : int
        Number of integration steps; the run ends at ``steps * step``.
    substeps : int
        Integration steps per controller tick (1 in continuous time).
    sample_period : float or None
        Controller period in s, ``None`` in continuous time.
    """

    step: float
    steps: int
    substeps: int
    sample_period: float | None

    @property
    def duration(self) -> float:
        """Simulated time in s."""
        return self.steps * self.step

    @property
    def times(self) -> Array:
        """Time of every step boundary, shape (steps + 1,), in s."""
        return np.arange(self.steps + 1) * self.step


def plan_steps(duration: float, step: float, sample_rate: float | None) -> StepPlan:
    """Choose the integration step and tick layout.

    In continuous time h = duration / ceil(duration / step). With a sample rate f the period
    T = 1/f is cut into ceil(T / step) equal steps, so ticks fall on step boundaries, and the
    run is rounded to a whole number of steps.

    Parameters
    ----------
    duration : float
        Requested simulated time in s.
    step : float
        Largest allowed integration step in s.
    sample_rate : float or None
        Controller rate in Hz, or ``None`` for continuous time.
    """
    if duration <= 0 or step <= 0:
        raise ValueError("duration and step must be positive")
    if sample_rate is None:
        steps = max(1, math.ceil(duration / step - 1e-9))
        return StepPlan(duration / steps, steps, 1, None)
    period = 1.0 / sample_rate
    substeps = max(1, math.ceil(period / step - 1e-9))
    size = period / substeps
    steps = max(substeps, substeps * round(duration / period))
    return StepPlan(size, steps, substeps, period)
