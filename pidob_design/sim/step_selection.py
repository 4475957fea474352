"""The largest integration step that meets an attitude tolerance, found by step doubling
(docs/theory.md section 14).

For a candidate step h the runs are integrated at h and at h/2 over the same samples; with RK4
of order p the error of the h run is estimated by Richardson's rule,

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
- a run whose divergence differs between h and h/2 (one diverges, the other does not) rejects h;
- :func:`pidob_design.design.limits.auto_step_floor` (the run-size limit and the search's
  budget) bounds the search from below.

The automatic step of a design (:func:`resolve_step`) is a property of the design, not of a
batch: it is chosen on a fixed set of mismatch cases derived from the design
(:func:`search_epsilon`), noise-free and with the composite controller, so that a Monte Carlo
sample's result does not depend on the batch size, the chunking or the executor.
"""

from __future__ import annotations

import json
import math
import threading
from collections import OrderedDict
from dataclasses import replace
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.limits import LARGEST_AUTO_STEP, auto_step_floor, check_run_size
from pidob_design.design.schema import Design
from pidob_design.errors import DesignError, UsageError
from pidob_design.sim.engine import mismatch_epsilon, simulate_batch
from pidob_design.sim.step_choice import StepChoice

__all__ = [
    "RK4_STABILITY_LIMIT",
    "StepChoice",
    "clear_step_cache",
    "resolve_step",
    "search_epsilon",
    "select_step",
]

RK4_STABILITY_LIMIT = 2.785293563405282
"""|h λ| at which classical RK4 loses stability on the negative real axis (the real root of
1 + z + z²/2 + z³/6 + z⁴/24 = ±1 with z < 0)."""

_CACHE_SIZE = 256
_cache: OrderedDict[str, StepChoice] = OrderedDict()
_cache_lock = threading.Lock()


def _with_step(design: Design, step: float) -> Design:
    """The design at ``step``, noise-free: the step serves the dynamics, and continuous-time
    noise is drawn per step, so runs at h and h/2 would not see the same noise."""
    simulation = design.simulation
    quiet = replace(simulation.noise, gyro=0.0, attitude=0.0, gyro_density=None)
    return replace(design, simulation=replace(simulation, step=step, noise=quiet))


def _first_candidate(design: Design) -> tuple[float, list[str], str]:
    """The largest candidate step, s, the constraints in words, and what set that candidate."""
    simulation = design.simulation
    constraints: list[str] = []
    if simulation.sample_rate is not None:
        largest = 1.0 / simulation.sample_rate
        limit = (
            f"sampling: the step divides the sample period {largest:g} s "
            f"({simulation.sample_rate:g} Hz)"
        )
        constraints.append(limit)
    else:
        # duration / n, so that halving the step halves the plan exactly
        largest = simulation.duration / math.ceil(simulation.duration / LARGEST_AUTO_STEP)
        limit = f"largest continuous-time step {largest:g} s"
    rotor = design.vehicle.rotor
    lag = rotor.motor_time_constant if rotor is not None else 0.0
    if lag > 0:
        stable = RK4_STABILITY_LIMIT * lag
        constraints.append(f"motor lag {lag:g} s: RK4 is stable for h ≤ {stable:.3g} s")
        if largest > stable:
            limit = constraints[-1]
        while largest > stable:
            largest /= 2.0
    if _discontinuous(design):
        constraints.append(
            "sign switching law in continuous time: RK4 first order across switchings, "
            "accuracy sets the step"
        )
    return largest, constraints, limit


def _discontinuous(design: Design) -> bool:
    """True for the pure sign law evaluated at every RK4 stage (continuous time)."""
    controller = design.controller
    return (
        controller.law == "switching"
        and controller.switching == "sign"
        and design.simulation.sample_rate is None
    )


def _difference(coarse: Any, fine: Any) -> float:
    """max |Θ_h − Θ_{h/2}| over samples, axes and common points (inf when divergence differs)."""
    if np.any(coarse.diverged != fine.diverged):
        return math.inf
    coarse_attitude = coarse.traces["attitude"]
    fine_attitude = fine.traces["attitude"][:, ::2]
    points = min(coarse_attitude.shape[1], fine_attitude.shape[1])
    difference = np.abs(coarse_attitude[:, :points] - fine_attitude[:, :points])
    if not np.any(np.isfinite(difference)):
        return math.inf
    return float(np.nanmax(difference))


def _out_of_reach(step: float, error: float, previous: float | None, order: int, tolerance: float,
                  floor: float) -> bool:  # fmt: skip
    """Whether the asymptotic error e ∝ h^p (confirmed by the last halving) puts the step that
    meets the tolerance below the floor, so that further halvings would only cost time."""
    if previous is None or not (math.isfinite(error) and math.isfinite(previous)) or error <= 0:
        return False
    expected = 2.0**-order
    if not expected / 2.0 <= error / previous <= expected * 2.0:
        return False
    return step * (tolerance / error) ** (1.0 / order) < floor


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

    Raises
    ------
    UsageError
        A tolerance that is not a positive finite number.
    DesignError
        Under ``simulation.tolerance`` when no step down to the run-size floor meets it.
    """
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise UsageError(f"simulation.tolerance: must be a positive number, got {tolerance!r}")
    values = np.zeros((1, 3)) if epsilon is None else np.atleast_2d(np.asarray(epsilon, float))
    step, constraints, limit = _first_candidate(design)
    order = 1 if _discontinuous(design) else 4
    factor = 2.0**order / (2.0**order - 1.0)
    floor = auto_step_floor(design.simulation.duration)
    tried: list[tuple[float, float]] = []

    def run(size: float) -> Any:
        return simulate_batch(_with_step(design, size), values, controller=controller,
                              record_every=1)  # fmt: skip

    coarse = run(step)
    previous: float | None = None
    while step / 2.0 >= floor:
        fine = run(step / 2.0)
        if fine.step * 2.0 != coarse.step:
            raise RuntimeError("step doubling: the halved step does not halve the plan")
        error = _difference(coarse, fine) * factor
        tried.append((coarse.step, error))
        if error <= tolerance:
            limited_by = limit if len(tried) == 1 else (
                f"accuracy: {tried[-2][0]:g} s gives {tried[-2][1]:.2g} rad")  # fmt: skip
            return StepChoice(coarse.step, tolerance, error, order, tuple(tried),
                              tuple(constraints), "auto", limited_by, len(values))  # fmt: skip
        if _out_of_reach(coarse.step, error, previous, order, tolerance, floor):
            break
        previous = error
        step /= 2.0
        coarse = fine
    last = f"; {tried[-1][1]:.2g} rad at {tried[-1][0]:g} s" if tried else ""
    why = " (RK4 is first order across the sign law's switchings)" if order == 1 else ""
    raise DesignError(
        "simulation.tolerance",
        f"{tolerance:g} rad needs a step below {floor:g} s, the smallest the search tries "
        f"for {design.simulation.duration:g} s{last}{why}; raise the tolerance or set "
        "simulation.step",
    )


def search_epsilon(design: Design) -> NDArray[np.float64]:
    """The mismatch cases the automatic step is chosen on, shape (cases, 3).

    The nominal observer (ε = 0), the design's "with mismatch" ε
    (:func:`~pidob_design.sim.engine.mismatch_epsilon`) and, with ``mismatch.interval``, its
    eight corners (every axis at either end), without repeats: fixed by the design, so the
    step does not depend on which samples a batch holds.
    """
    cases = [np.zeros(3), mismatch_epsilon(design)]
    interval = design.mismatch.interval
    if interval is not None:
        cases.extend(np.array(corner, dtype=float) for corner in product(interval, repeat=3))
    unique: list[NDArray[np.float64]] = []
    for case in cases:
        if not any(np.array_equal(case, seen) for seen in unique):
            unique.append(case)
    return np.array(unique)


def _cache_key(design: Design) -> str:
    """The design's dynamics as canonical text: every table a run's trajectory depends on,
    without the noise (the search is noise-free), names, requirements and report options."""
    data = design.to_dict()
    simulation = {key: value for key, value in data["simulation"].items() if key != "noise"}
    parts = {name: data.get(name) for name in ("vehicle", "observer", "controller",
                                               "disturbance", "mismatch")}  # fmt: skip
    parts["simulation"] = simulation
    return json.dumps(parts, sort_keys=True, default=repr)


def resolve_step(design: Design) -> StepChoice:
    """The integration step of ``design``: its explicit ``simulation.step``, or the automatic
    one (:func:`select_step` on :func:`search_epsilon` at ``simulation.tolerance``).

    The automatic choice is cached in the process, keyed on the design's dynamics, so the
    chunks of a Monte Carlo run or a campaign share one search. The chosen step is checked
    against the run-size limit of one run like an explicit one (a Monte Carlo run checks its
    samples × steps itself).

    Parameters
    ----------
    design : Design

    Returns
    -------
    StepChoice

    Raises
    ------
    DesignError
        ``simulation.tolerance`` out of reach, or a run beyond the size limits.
    """
    simulation = design.simulation
    explicit = simulation.explicit_step
    if explicit is not None:
        return StepChoice.explicit(explicit, simulation.tolerance)
    key = _cache_key(design)
    with _cache_lock:
        choice = _cache.get(key)
        if choice is not None:
            _cache.move_to_end(key)
    if choice is None:
        choice = select_step(design, search_epsilon(design), simulation.tolerance)
        with _cache_lock:
            _cache[key] = choice
            while len(_cache) > _CACHE_SIZE:
                _cache.popitem(last=False)
    check_run_size(simulation.duration, choice.step, simulation.sample_rate)
    return choice


def clear_step_cache() -> None:
    """Forget every cached automatic step (the next :func:`resolve_step` searches again)."""
    with _cache_lock:
        _cache.clear()
