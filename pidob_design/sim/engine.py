"""The simulation engine: one run (:func:`simulate`) or a batch (:func:`simulate_batch`).

Every run of a batch is integrated by the same fixed-step RK4 call on a (samples, n) state, so a
Monte Carlo campaign of a thousand runs costs about as many numpy calls as one run. Metrics are
accumulated chunk by chunk; a batch keeps only the traces it is asked for, decimated.

The loop runs on the compiled kernel (:mod:`pidob_design.sim.compiled_engine`, the same
operations per sample, equal to the numpy loop below to rounding and independent of the batch);
the numpy loop :func:`_integrate` serves disturbances given by expressions, and the result's
notes say so.

Conventions
-----------
- ``controller``: ``"composite"`` (observer estimate, eqs. 11–13), ``"none"`` (no-compensation
  baseline, d̂ ignored) or ``"ideal"`` (the true d, eqs. 8–10). The law (constant α or the
  switching variants) comes from ``design.controller``.
- ``epsilon``: ``None`` is the nominal observer (Ĵ = J); ``"design"`` uses
  :func:`mismatch_epsilon`; an array gives ε directly (eq. 16).
- Noise: white, std ``design.simulation.noise`` per measurement (per tick, or per integration
  step in continuous time), drawn from ``numpy.random.default_rng(noise_seed)``, attitude noise
  in columns 0–2 and gyro noise in 3–5 of each draw.
- Divergence (:mod:`pidob_design.sim.divergence`): a sample stops when its attitude leaves the
  physical envelope (|φ|, |θ| > ``simulation.divergence.attitude_limit``), its torque exceeds
  what the vehicle can deliver, its late error grows exponentially, a state turns non-finite
  or exceeds ``divergence_limit`` (default 1e10), or, with ``full`` kinematics, |θ| reaches
  89.5°. The time, cause, axis and value are reported; a single run's traces end there.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design
from pidob_design.errors import UsageError
from pidob_design.sim.closedloop import CHANNELS, ClosedLoopModel, HeldInputs
from pidob_design.sim.compiled_engine import compiled_unavailable, integrate_compiled
from pidob_design.sim.controllers import COMPENSATIONS
from pidob_design.sim.disturbances import DisturbanceParameters
from pidob_design.sim.divergence import (
    DEFAULT_STATE_LIMIT,
    DivergenceMonitor,
    DivergenceRule,
)
from pidob_design.sim.integrator import StepPlan, plan_steps, rk4_step
from pidob_design.sim.metrics import MetricAccumulator, Metrics, settling_band
from pidob_design.sim.noise_source import NoiseSource
from pidob_design.sim.plant import GIMBAL_STOP_ANGLE, GIMBAL_WARNING_ANGLE
from pidob_design.sim.results import BatchResult, SimulationResult, read_only
from pidob_design.sim.sampling import draw_samples
from pidob_design.sim.step_recorder import StepRecorder
from pidob_design.sim.trace_buffer import (
    TraceTarget,
)

__all__ = ["load_kernel", "mismatch_epsilon", "resolve_epsilon", "simulate", "simulate_batch"]

_WARM_UP = ("simulation.duration=0.02", "simulation.transient=0.01", "simulation.step=0.001")
"""A 20 ms run of the bundled ``paper`` design at a fixed step: enough to load the kernel."""

Array = NDArray[np.float64]


def mismatch_epsilon(design: Design) -> Array:
    """Return the ε of the design's "with mismatch" run, shape (3,).

    ``design.mismatch.epsilon`` when given; otherwise the ε of sample 0 drawn from
    ``design.mismatch.interval`` by the Monte Carlo sampler
    (:func:`~pidob_design.sim.sampling.draw_samples`) with root seed
    ``design.simulation.seed``: the same ε as sample 0 of ``pidob montecarlo --seed S`` with
    S = ``simulation.seed``. The run's noise keeps the seed ``simulation.seed`` itself.
    """
    if design.mismatch.epsilon is not None:
        return np.asarray(design.mismatch.epsilon, dtype=float)
    drawn = draw_samples(design.simulation.seed, 0, 1, epsilon=design.mismatch.interval)
    return np.array(drawn.epsilon[0])


def resolve_epsilon(design: Design, epsilon: ArrayLike | str | None) -> Array:
    """ε of one run, shape (3,): 0 for None, the design's mismatch run ε for ``"design"``
    (:func:`mismatch_epsilon`), one number for every axis, or three numbers."""
    if epsilon is None:
        return np.zeros(3)
    if isinstance(epsilon, str):
        if epsilon != "design":
            raise UsageError(
                f'epsilon: expected "design", a number or three numbers, got {epsilon!r}'
            )
        return mismatch_epsilon(design)
    value = np.asarray(epsilon, dtype=float).reshape(-1)
    if value.size not in (1, 3):
        raise UsageError(f"epsilon: expected 1 or 3 values, got {value.size}")
    value = np.broadcast_to(value, (3,)).copy()
    if not np.all(np.isfinite(value)) or np.any(value <= -1.0):
        raise UsageError(f"epsilon: each ε must be finite and > −1, got {value.tolist()}")
    return value


def _integrate(
    model: ClosedLoopModel,
    plan: StepPlan,
    noise: NoiseSource | None,
    record: Sequence[str],
    record_every: int,
    estimation_start: float,
    divergence_limit: float,
    progress: Callable[[float], None] | None,
    trace_target: TraceTarget | None = None,
) -> dict:
    samples = model.samples
    times = plan.times
    step = plan.step
    state = model.initial_state()
    simulation = model.design.simulation
    band = settling_band(np.asarray(simulation.target) - state[:, 0:3])
    accumulator = MetricAccumulator(
        samples, band, simulation.transient, estimation_start, step, model.mixer is not None
    )
    recorder = StepRecorder(model, plan, record, record_every, accumulator, trace_target)
    monitor = DivergenceMonitor(
        samples,
        model.column_axes,
        DivergenceRule.from_design(model.design, divergence_limit),
        target=simulation.target,
        band=band,
        transient=simulation.transient,
        duration=plan.duration,
    )
    full_kinematics = model.kinematics == "full"
    max_pitch = np.abs(state[:, 1]).copy()
    gimbal_warning = np.full(samples, np.nan)
    safe = state.copy()
    held = HeldInputs()
    stop = plan.steps
    report_every = max(1, plan.steps // 100)

    def derivative(t: float, x: Array) -> Array:
        return model.evaluate(t, x, held)[0]

    with np.errstate(all="ignore"):
        for index in range(plan.steps + 1):
            t = times[index]
            if index < plan.steps and index % plan.substeps == 0:
                if noise is not None:
                    held.attitude_noise, held.rate_noise = noise.draw()
                if model.sampled:
                    model.tick(t, state, held)
            slope, signals = model.evaluate(t, state, held, signals=True)
            observed = monitor.observe(t, state, signals["torque"])
            if index == plan.steps:
                observed |= monitor.finish(t)
            if observed.any():
                safe[observed] = state[observed]
            any_diverged = bool(monitor.diverged.any())
            frozen = monitor.diverged & (monitor.time < t) if any_diverged else None
            recorder.add(signals, frozen)
            if index == plan.steps or (
                any_diverged and monitor.diverged.all() and np.all(monitor.time <= t)
            ):
                stop = index
                break
            new_state = rk4_step(derivative, t, state, step, first_slope=slope)
            if any_diverged:
                new_state[monitor.diverged] = safe[monitor.diverged]
            pitch = np.abs(new_state[:, 1])
            gimbal = full_kinematics and pitch.max() >= GIMBAL_STOP_ANGLE
            newly = monitor.check_state(
                t + step, new_state, model.gimbal_stop(new_state) if gimbal else None
            )
            if newly.any():
                safe[newly] = state[newly]
            state = new_state
            np.maximum(max_pitch, np.where(monitor.diverged, 0.0, pitch), out=max_pitch)
            if full_kinematics:
                crossing = np.isnan(gimbal_warning) & (pitch >= GIMBAL_WARNING_ANGLE)
                gimbal_warning[crossing] = t + step
            if progress is not None and index % report_every == 0:
                progress((index + 1) / plan.steps)
    recorder.flush()
    if progress is not None:
        progress(1.0)
    kept = recorder.stored_index <= stop
    return {
        "metrics": accumulator.result(),
        "monitor": monitor,
        "time": times[recorder.stored_index[kept]],
        "traces": {name: array[:, kept] for name, array in recorder.stored.items()},
        "max_pitch": max_pitch,
        "gimbal_warning": gimbal_warning,
        "stop": stop,
    }


def _check_controller(controller: str) -> None:
    if controller not in COMPENSATIONS:
        allowed = ", ".join(COMPENSATIONS)
        raise UsageError(f"controller: expected one of {allowed}, got {controller!r}")


def _invalidate(metrics: Metrics, diverged: NDArray[np.bool_]) -> Metrics:
    if not diverged.any():
        return metrics
    values = {}
    for name in (*Metrics.PER_AXIS, "peak_rotor_speed", "time_saturated"):
        array = getattr(metrics, name)
        if array is not None:
            array = np.array(array, dtype=float)
            array[diverged] = np.nan
        values[name] = array
    return Metrics(**{**metrics.__dict__, **values})


def _seed_array(seeds: Sequence[int]) -> NDArray:
    """Seeds as int64 where they fit, else as Python ints (seeds go up to 2**128 − 1)."""
    values = [int(seed) for seed in seeds]
    fits = all(-(2**63) <= value < 2**63 for value in values)
    return np.array(values, dtype=np.int64 if fits else object)


def _run_batch(
    design: Design,
    epsilon: ArrayLike,
    noise_seeds: ArrayLike | None,
    disturbance_parameters: DisturbanceParameters | None,
    controller: str,
    record: Sequence[str],
    record_every: int,
    estimation_settling_time: float | None,
    divergence_limit: float,
    baseline: bool,
    progress: Callable[[float], None] | None,
    trace_target: TraceTarget | None = None,
) -> tuple[BatchResult, dict]:
    _check_controller(controller)
    epsilon = np.asarray(epsilon, dtype=float)
    if epsilon.ndim != 2 or epsilon.shape[1] != 3:
        raise UsageError(f"epsilon: expected shape (samples, 3), got {epsilon.shape}")
    if np.any(epsilon <= -1.0) or not np.all(np.isfinite(epsilon)):
        raise UsageError("epsilon: every ε must be finite and > −1")
    samples = epsilon.shape[0]
    simulation = design.simulation
    if noise_seeds is None:
        seeds = _seed_array([simulation.seed] * samples)
    else:
        seeds = _seed_array(np.asarray(noise_seeds, dtype=object).reshape(samples).tolist())
    parameters = disturbance_parameters or DisturbanceParameters.nominal(samples)
    if parameters.samples != samples:
        raise UsageError("disturbance_parameters: sample count differs from epsilon")
    unknown = [name for name in record if name not in CHANNELS]
    if unknown:
        raise UsageError(f"record: unknown channel {unknown[0]!r}")
    if record_every < 1:
        raise UsageError(f"record_every: must be at least 1, got {record_every}")
    if estimation_settling_time is None:
        estimation_start = simulation.transient
    else:
        estimation_start = float(estimation_settling_time)
    # the design's step, explicit or chosen by accuracy (docs/theory.md section 14); the search
    # runs this function at explicit steps only
    from pidob_design.sim.step_selection import resolve_step

    choice = resolve_step(design)
    plan = plan_steps(simulation.duration, choice.step, simulation.sample_rate)
    model = ClosedLoopModel(
        design, controller, epsilon, parameters, sampled=simulation.sample_rate is not None
    )
    noisy = simulation.noise.gyro > 0 or simulation.noise.attitude > 0
    noise = NoiseSource(seeds, simulation.noise.attitude, simulation.noise.gyro) if noisy else None
    fallback = compiled_unavailable(model)
    integrate = _integrate if fallback else integrate_compiled
    run = integrate(
        model,
        plan,
        noise,
        record,
        record_every,
        estimation_start,
        divergence_limit,
        progress,
        trace_target,
    )
    monitor = run["monitor"]
    metrics = _invalidate(run["metrics"], monitor.diverged)
    if baseline and controller != "none":
        reference, _ = _run_batch(
            design,
            epsilon,
            seeds,
            parameters,
            "none",
            (),
            record_every,
            estimation_settling_time,
            divergence_limit,
            False,
            None,
        )
        metrics = metrics.with_baseline(reference.metrics.max_error_after_transient)
    notes = list(model.notes)
    if fallback:
        notes.append(fallback)
    if abs(plan.duration - simulation.duration) > 1e-9:
        notes.append(f"run length rounded to {plan.duration:g} s (whole controller periods)")
    if plan.step < choice.step * (1 - 1e-12):
        notes.append(f"integration step {plan.step:g} s (divides the run or the sample period)")
    run["plan"] = plan
    run["model"] = model
    result = BatchResult(
        design_name=design.name,
        controller=controller,
        kinematics=simulation.kinematics,
        epsilon=read_only(epsilon),
        noise_seeds=read_only(seeds),
        disturbance_scale=read_only(parameters.scale),
        disturbance_bias=read_only(parameters.bias),
        step=plan.step,
        sample_rate=simulation.sample_rate,
        metrics=metrics,
        diverged=read_only(monitor.diverged),
        diverged_at=read_only(monitor.time),
        diverged_axis=read_only(monitor.axis),
        divergence_cause=monitor.cause_names(),
        divergence_reason=monitor.reasons(model.state_names),
        diverged_value=read_only(monitor.value),
        max_abs_pitch=read_only(run["max_pitch"]),
        time=read_only(run["time"]),
        traces={name: read_only(array, copy=False) for name, array in run["traces"].items()},
        notes=tuple(notes),
        step_choice=choice,
    )
    return result, run


def simulate_batch(
    design: Design,
    epsilon: ArrayLike,
    noise_seeds: ArrayLike | None = None,
    disturbance_parameters: DisturbanceParameters | None = None,
    controller: str = "composite",
    *,
    record: Sequence[str] = ("attitude",),
    record_every: int = 10,
    estimation_settling_time: float | None = None,
    divergence_limit: float = DEFAULT_STATE_LIMIT,
    baseline: bool = False,
    progress: Callable[[float], None] | None = None,
    trace_target: TraceTarget | None = None,
) -> BatchResult:
    """Integrate ``len(epsilon)`` closed-loop runs together and return per-sample metrics.

    Parameters
    ----------
    design : Design
        The design; its simulation settings (duration, step, sample rate, kinematics, noise,
        initial state, target) apply to every sample.
    epsilon : array_like, shape (samples, 3)
        Observer inertia mismatch per sample, Ĵ = J (I + diag ε) (eq. 16).
    noise_seeds : array_like of int, shape (samples,), optional
        Seed of each sample's sensor noise; default ``design.simulation.seed`` for all.
    disturbance_parameters : DisturbanceParameters, optional
        Per-sample disturbance scale and bias; default nominal.
    controller : {"composite", "none", "ideal"}
        Compensation.
    record : sequence of str
        Channels to keep as traces (names of :data:`~pidob_design.sim.closedloop.CHANNELS`).
    record_every : int
        Keep every n-th integration point of the recorded traces (the last point always).
        Metrics always use every point.
    estimation_settling_time : float, optional
        t_e of the estimation-error metric; default ``design.simulation.transient``.
    divergence_limit : float
        Numerical backstop: a state magnitude above it counts as diverged (the physical
        rule of :mod:`pidob_design.sim.divergence` applies too).
    baseline : bool
        Also run the no-compensation baseline per sample and fill ``metrics.improvement``.
    progress : callable, optional
        Called with the completed fraction (0–1).
    trace_target : TraceTarget, optional
        Columns of a shared (points, width, total) array to write the recorded traces into
        (:mod:`pidob_design.sim.trace_buffer`); the result's traces are then views of it.
        Default: an array of the batch's own.

    Returns
    -------
    BatchResult
        Sample i of the batch equals ``simulate(design, controller, epsilon=epsilon[i],
        noise_seed=noise_seeds[i], ...)``.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> design = load_design("paper", ["simulation.duration=6.0"])
    >>> batch = simulate_batch(design, [[0.0, 0.0, 0.0], [0.2, -0.2, 0.1]])
    >>> batch.metrics.max_error_after_transient.shape
    (2, 3)
    """
    result, _ = _run_batch(
        design,
        epsilon,
        noise_seeds,
        disturbance_parameters,
        controller,
        record,
        record_every,
        estimation_settling_time,
        divergence_limit,
        baseline,
        progress,
        trace_target,
    )
    return result


def simulate(
    design: Design,
    controller: str = "composite",
    *,
    epsilon: ArrayLike | str | None = None,
    noise_seed: int | None = None,
    disturbance_parameters: DisturbanceParameters | None = None,
    estimation_settling_time: float | None = None,
    divergence_limit: float = DEFAULT_STATE_LIMIT,
    baseline: bool = True,
) -> SimulationResult:
    """Simulate one closed-loop run with full traces.

    Parameters
    ----------
    design : Design
        The design.
    controller : {"composite", "none", "ideal"}
        Compensation: observer estimate, none (baseline), or the true disturbance.
    epsilon : None, "design", float or array_like of 3
        Observer inertia mismatch ε (eq. 16): ``None`` nominal (Ĵ = J), ``"design"`` the
        design's "with mismatch" ε (:func:`mismatch_epsilon`).
    noise_seed : int, optional
        Sensor-noise seed; default ``design.simulation.seed``.
    disturbance_parameters : DisturbanceParameters, optional
        Scale and bias of the disturbance (one sample).
    estimation_settling_time : float, optional
        t_e for the estimation-error metric; default ``design.simulation.transient``.
    divergence_limit : float
        Numerical backstop: a state magnitude above it counts as diverged (default 1e10; the
        physical rule of :mod:`pidob_design.sim.divergence` applies too).
    baseline : bool
        Also run the no-compensation baseline and report the improvement (ignored for
        ``controller="none"``).

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> result = simulate(load_design("paper"))
    >>> bool(result.metrics.max_error_after_transient[0] < 5e-3)
    True
    """
    value = resolve_epsilon(design, epsilon)
    seed = design.simulation.seed if noise_seed is None else int(noise_seed)
    batch, run = _run_batch(
        design,
        value[None, :],
        [seed],
        disturbance_parameters,
        controller,
        tuple(CHANNELS),
        1,
        estimation_settling_time,
        divergence_limit,
        baseline,
        None,
    )
    monitor = run["monitor"]
    traces = {name: read_only(array[0]) for name, array in run["traces"].items()}
    diverged = bool(monitor.diverged[0])
    axis_name = cause = reason = None
    if diverged:
        axis_name = AXES[monitor.axis[0]] if monitor.axis[0] >= 0 else "rotor"
        cause = batch.divergence_cause[0]
        reason = batch.divergence_reason[0]
    warning = run["gimbal_warning"][0]
    notes = list(batch.notes)
    if np.isfinite(warning):
        notes.append(f"|θ| passed 80° at t = {warning:.3f} s: close to gimbal lock")
    return SimulationResult(
        design_name=design.name,
        controller=controller,
        kinematics=design.simulation.kinematics,
        epsilon=read_only(value),
        noise_seed=seed,
        step=batch.step,
        sample_rate=batch.sample_rate,
        target=read_only(design.simulation.target),
        time=batch.time,
        metrics=batch.metrics.sample(0),
        rotor_speed=traces.pop("rotor_speed", None),
        rotor_saturated=traces.pop("rotor_saturated", None),
        diverged=diverged,
        diverged_at=float(monitor.time[0]) if diverged else None,
        diverged_axis=axis_name,
        divergence_reason=reason,
        divergence_cause=cause,
        diverged_value=float(monitor.value[0]) if diverged else None,
        max_abs_pitch=float(run["max_pitch"][0]),
        gimbal_warning_at=float(warning) if np.isfinite(warning) else None,
        notes=tuple(notes),
        step_choice=batch.step_choice,
        **traces,
    )


def load_kernel() -> None:
    """Load the compiled kernel into this process before the first simulation needs it.

    The first simulation of a process imports numba and loads the kernel's machine code from
    numba's disk cache (about 0.5 s); this runs a 20 ms simulation of the bundled ``paper``
    design to pay that once, as a report does before it forks one process per design.
    """
    from pidob_design.design import load_design

    simulate_batch(load_design("paper", _WARM_UP), np.zeros((1, 3)))
