"""The largest integration step that meets an attitude tolerance, found by step doubling.

For a candidate step h the batch is run at h and at h/2 over the same samples; with RK4 of
order p the error of the h run is estimated by Richardson's rule,

    e(h) ≈ max |Θ_h − Θ_{h/2}| · 2^p / (2^p − 1),

taken over samples, axes and the common time points (every point of the h run, which the h/2
run also visits: (2k)·(h/2) = k·h in floating point). The candidates halve from the largest
step the loop allows, and the first one with e(h) ≤ tolerance is taken.

What limits the step, and is reported as a constraint:

- **sampling**: with a sample rate f the step divides the period T = 1/f (torque and
  measurements are held over whole ticks), so the candidates are T, T/2, T/4, …;
- **motor lag**: the lag τ is a pole −1/τ; RK4 is stable for h/τ ≤ 2.785 (its stability
  interval on the negative real axis), so h starts at most there;
- **switching law**: the pure sign law is discontinuous in continuous time; RK4 is then first
  order across switchings (:mod:`pidob_design.sim.integrator`), so p = 1 in the estimate and
  the accuracy, not stability, sets h;
- a diverging run at h but not at h/2 rejects h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.schema import Design
from pidob_design.errors import UsageError
from pidob_design.sim.engine import simulate_batch

__all__ = ["RK4_STABILITY_LIMIT", "StepChoice", "select_step"]

RK4_STABILITY_LIMIT = 2.785293563405282
"""|h λ| at which classical RK4 loses stability on the negative real axis (the real root of
1 + z + z²/2 + z³/6 + z⁴/24 = ±1 with z < 0)."""

_LARGEST_CONTINUOUS_STEP = 0.05
"""Largest step tried in continuous time, s (a tenth of the fastest bundled transient)."""
_SMALLEST_STEP = 1e-6
"""Below this the search gives up, s."""


@dataclass(frozen=True)
class StepChoice:
    """The chosen step and how it was found.

    Attributes
    ----------
    step : float
        Chosen integration step, s.
    tolerance : float
        Attitude tolerance it meets, rad.
    estimated_error : float
        Richardson estimate of the attitude error at that step, rad.
    order : int
        Order p used in the estimate (4, or 1 for the discontinuous sign law).
    tried : tuple of (float, float)
        Every candidate step and its estimated error, largest first.
    constraints : tuple of str
        What limited the candidates, in words.
    """

    step: float
    tolerance: float
    estimated_error: float
    order: int
    tried: tuple[tuple[float, float], ...]
    constraints: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "step": self.step,
            "tolerance": self.tolerance,
            "estimated_error": self.estimated_error,
            "order": self.order,
            "tried": [{"step": step, "estimated_error": error} for step, error in self.tried],
            "constraints": list(self.constraints),
        }


def _with_step(design: Design, step: float) -> Design:
    """The design at ``step``, noise-free: the step serves the dynamics, and continuous-time
    noise is drawn per step, so runs at h and h/2 would not see the same noise."""
    simulation = design.simulation
    quiet = replace(simulation.noise, gyro=0.0, attitude=0.0, gyro_density=None)
    return replace(design, simulation=replace(simulation, step=step, noise=quiet))


def _first_candidate(design: Design) -> tuple[float, list[str]]:
    simulation = design.simulation
    constraints: list[str] = []
    if simulation.sample_rate is not None:
        largest = 1.0 / simulation.sample_rate
        constraints.append(
            f"sampling: the step divides the sample period {largest:g} s "
            f"({simulation.sample_rate:g} Hz)"
        )
    else:
        # duration / n, so that halving the step halves the plan exactly
        largest = simulation.duration / math.ceil(simulation.duration / _LARGEST_CONTINUOUS_STEP)
    rotor = design.vehicle.rotor
    lag = rotor.motor_time_constant if rotor is not None else 0.0
    if lag > 0:
        stable = RK4_STABILITY_LIMIT * lag
        constraints.append(f"motor lag {lag:g} s: RK4 is stable for h ≤ {stable:.3g} s")
        while largest > stable:
            largest /= 2.0
    if _discontinuous(design):
        constraints.append(
            "sign switching law in continuous time: RK4 first order across switchings, "
            "accuracy sets the step"
        )
    return largest, constraints


def _discontinuous(design: Design) -> bool:
    """True for the pure sign law evaluated at every RK4 stage (continuous time)."""
    controller = design.controller
    return (
        controller.law == "switching"
        and controller.switching == "sign"
        and design.simulation.sample_rate is None
    )


def select_step(
    design: Design,
    epsilon: ArrayLike | None = None,
    tolerance: float = 1e-6,
    *,
    controller: str = "composite",
) -> StepChoice:
    """Return the largest step (of the halving sequence) whose attitude error ≤ tolerance.

    Parameters
    ----------
    design : Design
        The design; its ``simulation.step`` and noise are ignored.
    epsilon : array_like, shape (samples, 3), optional
        Observer mismatch of the samples the step must serve; default the nominal observer.
    tolerance : float
        Largest estimated attitude error, rad.
    controller : {"composite", "none", "ideal"}
        Compensation of the runs.

    Returns
    -------
    StepChoice
    """
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise UsageError(f"simulation.tolerance: must be a positive number, got {tolerance!r}")
    values = np.zeros((1, 3)) if epsilon is None else np.atleast_2d(np.asarray(epsilon, float))
    step, constraints = _first_candidate(design)
    order = 1 if _discontinuous(design) else 4
    factor = 2.0**order / (2.0**order - 1.0)
    tried: list[tuple[float, float]] = []

    def run(size: float) -> Any:
        return simulate_batch(_with_step(design, size), values, controller=controller,
                              record_every=1)  # fmt: skip

    coarse = run(step)
    while step >= _SMALLEST_STEP:
        fine = run(step / 2.0)
        if fine.step * 2.0 != coarse.step:
            raise RuntimeError("step doubling: the halved step does not halve the plan")
        coarse_attitude = coarse.traces["attitude"]
        fine_attitude = fine.traces["attitude"][:, ::2]
        points = min(coarse_attitude.shape[1], fine_attitude.shape[1])
        if coarse.diverged.any() and not fine.diverged.all():
            error = math.inf
        else:
            difference = coarse_attitude[:, :points] - fine_attitude[:, :points]
            with np.errstate(invalid="ignore"):
                error = float(np.nanmax(np.abs(difference))) * factor
        tried.append((coarse.step, error))
        if error <= tolerance:
            return StepChoice(coarse.step, tolerance, error, order, tuple(tried),
                              tuple(constraints))  # fmt: skip
        step /= 2.0
        coarse = fine
    raise UsageError(
        f"simulation.tolerance: {tolerance:g} rad is not met by any step down to "
        f"{_SMALLEST_STEP:g} s"
    )
