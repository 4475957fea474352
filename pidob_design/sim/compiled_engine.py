"""Drive the compiled kernel (:mod:`pidob_design.sim.kernel`) over a run, stretch by stretch.

:func:`integrate_compiled` is the compiled twin of the numpy loop of the engine: it packs a
:class:`~pidob_design.sim.closedloop.ClosedLoopModel` into flat arrays, lets the kernel
integrate a stretch of points for every sample, and feeds the recorded signals to the same
:class:`~pidob_design.sim.metrics.MetricAccumulator` and trace decimation. The divergence
monitor's arrays are updated in place by the kernel, so its reports read as usual.

:func:`compiled_unavailable` says why a loop must stay on the numpy path: numba missing, or a
disturbance given by expressions (their compiled numpy closures are not translated).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pidob_design.sim.closedloop import CHANNELS, ClosedLoopModel
from pidob_design.sim.disturbances import DisturbanceParameters, term_value
from pidob_design.sim.divergence import _TORQUE_TOLERANCE, DivergenceMonitor, DivergenceRule
from pidob_design.sim.integrator import StepPlan
from pidob_design.sim.metrics import MetricAccumulator, settling_band
from pidob_design.sim.observer import zoh_observer_matrices
from pidob_design.sim.plant import GIMBAL_STOP_ANGLE, GIMBAL_WARNING_ANGLE, gyroscopic_coefficients
from pidob_design.sim.trace_buffer import (
    TraceTarget,
    batch_traces,
    channel_slices,
    recorded_points,
)

__all__ = ["compiled_unavailable", "integrate_compiled"]

Array = NDArray[np.float64]

_SWITCHING = {"sign": 1, "boundary-layer": 2, "saturation": 3}
_COMPENSATION = {"composite": 0, "none": 1, "ideal": 2}
_LAG = {None: 0, "torque": 1, "rotor": 2}
_MAX_BUFFER = 4e6
"""Values per stretch of recorded signals (32 MB of float64)."""


def _kernel_module() -> Any:
    from pidob_design.sim import kernel

    return kernel


def _layout_module() -> Any:
    from pidob_design.sim import kernel_layout

    return kernel_layout


def compiled_unavailable(model: ClosedLoopModel) -> str | None:
    """Why ``model`` runs on the numpy path, or None when the compiled kernel serves it."""
    if model.design.disturbance.expression:
        return "disturbance expressions are evaluated by the numpy engine"
    try:
        _kernel_module()
    except ImportError as error:  # numba is a dependency; a broken install falls back
        return f"numba unavailable ({error}): numpy engine"
    return None


def _constant_and_timed(model: ClosedLoopModel) -> tuple[Array, list]:
    """The constant total and the time-dependent terms, summed as DisturbanceModel does."""
    constant = np.zeros(3)
    timed = []
    for term in model.design.disturbance.terms:
        if term.kind == "constant":
            constant = constant + np.asarray(term.value)
        else:
            timed.append(term)
    return constant, timed


@functools.lru_cache(maxsize=64)
def _zoh_matrices(k1: tuple, k2: tuple, period: float) -> tuple[Array, Array]:
    """:func:`~pidob_design.sim.observer.zoh_observer_matrices`, once per gains and period in
    a process: the batches of a campaign share them, and each call of scipy's ``expm`` leaves
    the BLAS worker threads spinning for about 0.1 s of CPU."""
    transition, integral = zoh_observer_matrices(np.array(k1), np.array(k2), period)
    transition.setflags(write=False)
    integral.setflags(write=False)
    return transition, integral


def _pack(
    model: ClosedLoopModel, plan: StepPlan, rule: DivergenceRule, monitor: DivergenceMonitor
) -> dict[str, Any]:
    layout = _layout_module()
    design, law = model.design, model.law
    constant, timed = _constant_and_timed(model)
    parameters = model.disturbance.parameters or DisturbanceParameters.nominal(model.samples)
    flags = np.zeros(layout.F_COUNT, dtype=np.int64)
    flags[layout.F_FULL_KINEMATICS] = model.kinematics == "full"
    flags[layout.F_COMPENSATION] = _COMPENSATION[model.compensation]
    flags[layout.F_SWITCHING] = _SWITCHING[law.switching] if law.law == "switching" else 0
    flags[layout.F_SAMPLED] = model.sampled
    flags[layout.F_LAG] = _LAG[model.lag_mode]
    flags[layout.F_MIXER] = model.mixer is not None
    flags[layout.F_PAPER_DISTURBANCE] = design.disturbance.model == "paper"
    flags[layout.F_CONSTANT_DISTURBANCE] = bool(constant.any())
    flags[layout.F_DISPERSED] = not parameters.is_nominal()
    noise = design.simulation.noise
    flags[layout.F_NOISY] = noise.gyro > 0 or noise.attitude > 0
    flags[layout.F_SUBSTEPS] = plan.substeps
    flags[layout.F_STEPS] = plan.steps
    flags[layout.F_GROWTH_WINDOWS] = rule.growth_windows
    flags[layout.F_GROWTH_RUN] = rule.growth_run
    flags[layout.F_TORQUE_LIMIT] = rule.torque_limit is not None
    flags[layout.F_MAX_TORQUE] = model.max_torque is not None
    scalars = np.zeros(layout.S_COUNT)
    scalars[layout.S_STEP] = plan.step
    scalars[layout.S_PERIOD] = plan.sample_period or 0.0
    scalars[layout.S_LAG] = model.lag
    mixer = np.zeros((2, 4, 4))
    if model.mixer is not None:
        matrix = model.mixer.mixing_matrix
        mixer[0] = np.linalg.inv(matrix)
        mixer[1, 0:3] = matrix[1:]
        low, high = model.mixer.thrust_limits
        scalars[layout.S_HOVER_THRUST] = model.mixer.hover_thrust
        scalars[layout.S_THRUST_LOW] = low
        scalars[layout.S_THRUST_HIGH] = high
        scalars[layout.S_THRUST_CONSTANT] = model.mixer.thrust_constant
    scalars[layout.S_BOUNDARY_LAYER] = law.boundary_layer
    scalars[layout.S_STATE_LIMIT] = rule.state_limit
    scalars[layout.S_ATTITUDE_LIMIT] = rule.attitude_limit
    scalars[layout.S_TRANSIENT] = monitor.transient
    scalars[layout.S_WINDOW] = monitor.window
    scalars[layout.S_GROWTH_FACTOR] = rule.growth_factor
    scalars[layout.S_TORQUE_TOLERANCE] = _TORQUE_TOLERANCE
    scalars[layout.S_GIMBAL_STOP] = GIMBAL_STOP_ANGLE
    scalars[layout.S_GIMBAL_WARNING] = GIMBAL_WARNING_ANGLE
    vectors = np.zeros((layout.V_COUNT, 3))
    alpha_odd = np.asarray(law.alpha_odd, dtype=float)
    vectors[layout.V_INERTIA] = model.inertia
    vectors[layout.V_PLANT_COEFFICIENTS] = gyroscopic_coefficients(model.inertia)
    vectors[layout.V_K1] = np.broadcast_to(model.k1, (3,))
    vectors[layout.V_K2] = np.broadcast_to(model.k2, (3,))
    vectors[layout.V_ALPHA_ODD] = alpha_odd
    vectors[layout.V_ALPHA_ODD_SQUARED] = alpha_odd**2
    vectors[layout.V_ALPHA_EVEN] = law.alpha_even
    vectors[layout.V_BETA] = law.beta
    vectors[layout.V_LAW_INERTIA] = law.inertia
    vectors[layout.V_LAW_GYROSCOPIC] = gyroscopic_coefficients(law.inertia)
    vectors[layout.V_TARGET] = law.target
    vectors[layout.V_CONSTANT_DISTURBANCE] = constant
    if rule.torque_limit is not None:
        vectors[layout.V_TORQUE_LIMIT] = rule.torque_limit
    if model.max_torque is not None:
        vectors[layout.V_MAX_TORQUE] = model.max_torque
    per_sample = np.empty((model.samples, 4, 3))
    per_sample[:, 0] = model.observer_inertia
    per_sample[:, 1] = gyroscopic_coefficients(model.observer_inertia)
    per_sample[:, 2] = parameters.scale
    per_sample[:, 3] = parameters.bias
    zoh = np.zeros((2, 3, 2, 2))
    observer = np.zeros((model.samples, 2, 3))
    if model.sampled:
        zoh[0], zoh[1] = _zoh_matrices(
            tuple(vectors[layout.V_K1].tolist()),
            tuple(vectors[layout.V_K2].tolist()),
            1.0 / design.simulation.sample_rate,
        )
        observer[:, 0] = model.controller.observer.rate_estimate
        observer[:, 1] = model.controller.observer.disturbance_estimate
    # the loop's constants go to the kernel as tuples (kernel_layout's docstring)
    return {
        "flags": flags,
        "scalars": scalars,
        "vectors": tuple(vectors.ravel().tolist()),
        "per_sample": per_sample.reshape(model.samples, 12),
        "mixer": tuple(mixer.ravel().tolist()),
        "zoh": tuple(zoh.ravel().tolist()),
        "observer": observer.reshape(model.samples, 6),
        "timed_terms": timed,
    }


def _timed_values(times: Array, step: float, terms: list) -> Array:
    """Time-only parts of d at t, t + h/2, t + h for each point: shape (points, 3, 1 + T, 3)."""
    stages = (times, times + 0.5 * step, times + step)
    values = np.zeros((times.size, 3, 1 + len(terms), 3))
    for column, stage in enumerate(stages):
        values[:, column, 0, 0] = [0.2 * math.sin(value) for value in stage.tolist()]
        values[:, column, 0, 1] = [0.2 * math.sin(2.0 * value) for value in stage.tolist()]
        for index, term in enumerate(terms):
            values[:, column, 1 + index] = term_value(term, stage)
    return values


def _fill_accumulator(
    accumulator: MetricAccumulator, metrics: Array, fed: Array, transient: float, kernel: Any
) -> None:
    """Put the kernel's accumulated metrics into ``accumulator``, as if it had been fed the
    points at times ``fed``."""
    accumulator.settle_time = metrics[kernel.M_SETTLE, :, 0:3].copy()
    accumulator.pending = metrics[kernel.M_PENDING, :, 0:3] != 0.0
    accumulator.max_late = metrics[kernel.M_MAX_LATE, :, 0:3].copy()
    accumulator.square_sum = metrics[kernel.M_SQUARES, :, 0:3].copy()
    accumulator.square_sum_late = metrics[kernel.M_SQUARES_LATE, :, 0:3].copy()
    accumulator.peak_torque = metrics[kernel.M_PEAK_TORQUE, :, 0:3].copy()
    accumulator.max_estimation = metrics[kernel.M_MAX_ESTIMATION, :, 0:3].copy()
    accumulator.sign_changes = metrics[kernel.M_SIGN_CHANGES, :, 0:3].copy()
    accumulator.count = fed.size
    late = fed[fed >= transient]
    accumulator.count_late = late.size
    accumulator.first_late_time = float(late[0]) if late.size else None
    accumulator.last_time = float(fed[-1])
    if accumulator.rotors:
        accumulator.peak_speed = metrics[kernel.M_PEAK_SPEED].copy()
        accumulator.saturated_points = metrics[kernel.M_SATURATED].copy()


def _offsets(wanted: Sequence[str]) -> tuple[NDArray, dict[str, slice]]:
    """The kernel's trace column of each signal column (−1: not kept) and each kept
    channel's columns (:func:`~pidob_design.sim.trace_buffer.channel_slices`)."""
    layout = _layout_module()
    slices = channel_slices(CHANNELS, wanted)
    offsets = np.full(layout.SIGNAL_WIDTH, -1, dtype=np.int64)
    base = 0
    for name in layout.CHANNEL_ORDER:
        if name in slices:
            offsets[base : base + CHANNELS[name]] = np.arange(slices[name].start, slices[name].stop)
        base += CHANNELS[name]
    return offsets, slices


def integrate_compiled(
    model: ClosedLoopModel,
    plan: StepPlan,
    noise: Any,
    record: Sequence[str],
    record_every: int,
    estimation_start: float,
    divergence_limit: float,
    progress: Callable[[float], None] | None,
    trace_target: TraceTarget | None = None,
) -> dict:
    """Run the whole integration on the compiled kernel; same return value as the numpy loop.

    Parameters
    ----------
    model : ClosedLoopModel
        The loop (any batch size).
    plan : StepPlan
        Step, number of steps and controller substeps.
    noise : object with ``fill(block)``, or None
        The engine's noise source: ``fill`` writes the next draws of every sample into a
        (samples, ticks, 6) block, one draw per controller tick, the values the numpy loop
        draws tick by tick.
    record, record_every : sequence of str, int
        Traces to keep and their decimation.
    estimation_start : float
        t_e of the estimation-error metric, s.
    divergence_limit : float
        Numerical backstop on any state magnitude.
    progress : callable, optional
        Called with the completed fraction.
    trace_target : TraceTarget, optional
        Where the traces go (a fresh array when None); the returned traces are views of it.
    """
    kernel, layout = _kernel_module(), _layout_module()
    samples = model.samples
    simulation = model.design.simulation
    times = plan.times
    state = np.ascontiguousarray(model.initial_state())
    band = settling_band(np.asarray(simulation.target) - state[:, 0:3])
    accumulator = MetricAccumulator(
        samples, band, simulation.transient, estimation_start, plan.step, model.mixer is not None
    )
    rule = DivergenceRule.from_design(model.design, divergence_limit)
    monitor = DivergenceMonitor(
        samples,
        model.column_axes,
        rule,
        target=simulation.target,
        band=band,
        transient=simulation.transient,
        duration=plan.duration,
    )
    packed = _pack(model, plan, rule, monitor)
    recorded = [name for name in model.channels if name in record]
    offsets, slices = _offsets(recorded)
    width = sum(model.channels[name] for name in recorded)
    points_total = plan.steps + 1
    stored_index = recorded_points(plan.steps, record_every)
    slot_of_point = np.full(points_total, -1, dtype=np.int64)
    slot_of_point[stored_index] = np.arange(stored_index.size)
    kept_traces = None
    if recorded:
        trace_target, kept_traces = batch_traces(trace_target, stored_index.size, width, samples)
    else:
        trace_target = TraceTarget(np.empty((1, 1, 1)))  # every offset is −1: never written
    held = np.zeros((samples, layout.H_COUNT))
    window_state = np.array([monitor.window_index, monitor.closed], dtype=np.int64)
    pitch_record = np.empty((2, samples))
    pitch_record[0] = np.abs(state[:, 1])
    pitch_record[1] = np.nan
    metrics = np.zeros((kernel.M_COUNT, samples, 4))
    metrics[kernel.M_PREVIOUS_SIGN] = np.nan
    monitor_arrays = (
        monitor.diverged,
        monitor.time,
        monitor.cause,
        monitor.axis,
        monitor.column,
        monitor.value,
    )
    column_axes = np.asarray(model.column_axes, dtype=np.int64)
    lanes = np.zeros(layout.ROWS * layout.LANES)
    packed["scalars"][layout.S_ESTIMATION_START] = estimation_start
    flags = tuple(packed["flags"].tolist())
    scalars = tuple(packed["scalars"].tolist())
    noisy = noise is not None
    stretch = points_total if not noisy else int(max(64, _MAX_BUFFER // (6 * samples)))
    if progress is not None:
        stretch = min(stretch, max(64, points_total // 20))
    stop = plan.steps
    for first in range(0, points_total, stretch):
        last = min(points_total, first + stretch)
        ticks = np.arange(first, min(last, plan.steps))
        ticks = ticks[ticks % plan.substeps == 0]
        draw_of_point = np.full(last - first, -1, dtype=np.int64)
        noise_block = np.zeros((samples, ticks.size if noisy else 1, 6))
        if noisy:
            noise.fill(noise_block)
            draw_of_point[ticks - first] = np.arange(ticks.size)
        kernel.run_points(
            first,
            last,
            flags,
            scalars,
            packed["vectors"],
            packed["mixer"],
            packed["zoh"],
            _timed_values(times[first:last], plan.step, packed["timed_terms"]),
            column_axes,
            monitor.band,
            state,
            packed["per_sample"],
            packed["observer"],
            held,
            noise_block,
            draw_of_point,
            monitor_arrays,
            (monitor.peak, monitor.history),
            window_state,
            pitch_record,
            metrics,
            slot_of_point[first:last],
            offsets,
            trace_target.array,
            trace_target.first,
            lanes,
        )
        if monitor.diverged.all():
            reached = np.flatnonzero(times[first:last] >= monitor.time.max())
            if reached.size:
                stop = first + int(reached[0])
        if progress is not None:
            progress(min(1.0, last / plan.steps))
        if stop < plan.steps:
            break
    _fill_accumulator(accumulator, metrics, times[: stop + 1], simulation.transient, kernel)
    monitor.window_index, monitor.closed = int(window_state[0]), int(window_state[1])
    if progress is not None:
        progress(1.0)
    kept = int(np.searchsorted(stored_index, stop, side="right"))  # stored_index is sorted
    return {
        "metrics": accumulator.result(),
        "monitor": monitor,
        "time": times[stored_index[:kept]],
        "traces": {name: kept_traces[:kept, slices[name]].transpose(2, 0, 1) for name in recorded},
        "max_pitch": pitch_record[0].copy(),
        "gimbal_warning": pitch_record[1].copy(),
        "stop": stop,
    }
