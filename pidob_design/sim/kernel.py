"""The compiled closed-loop kernel: RK4, law, observer, mixer and divergence checks per sample.

:func:`run_points` integrates one stretch of integration points for every sample of a batch,
sample after sample, in scalar code compiled by numba. It is the loop of
:func:`pidob_design.sim.engine._integrate` and the right-hand side of
:meth:`~pidob_design.sim.closedloop.ClosedLoopModel.evaluate` written out per sample, with the
same operations in the same order, so that:

- a sample's result does not depend on the batch it runs in, nor on how the run is cut into
  stretches: each sample is its own sequence of scalar IEEE operations (no fast-math, no
  reassociation, no fused multiply-add);
- it equals the numpy engine to rounding: the arithmetic is the same, and only the
  transcendental functions (sin, cos, tan, tanh) may round differently in numpy's vectorised
  loops than in the C library called here, by about one unit in the last place per call.

The loop's per-sample functions (right-hand side, tick, packed layout) are in
:mod:`pidob_design.sim.kernel_model`; the arguments are packed by
:mod:`pidob_design.sim.compiled_engine`.
"""

from __future__ import annotations

import math

from pidob_design.sim.kernel_model import (
    F_FULL_KINEMATICS,
    F_GROWTH_RUN,
    F_GROWTH_WINDOWS,
    F_MIXER,
    F_SAMPLED,
    F_STEPS,
    F_SUBSTEPS,
    F_TORQUE_LIMIT,
    H_NOISE,
    S_ATTITUDE_LIMIT,
    S_ESTIMATION_START,
    S_GIMBAL_STOP,
    S_GIMBAL_WARNING,
    S_GROWTH_FACTOR,
    S_STATE_LIMIT,
    S_STEP,
    S_TORQUE_TOLERANCE,
    S_TRANSIENT,
    S_WINDOW,
    SIGNAL_WIDTH,
    V_TARGET,
    V_TORQUE_LIMIT,
    evaluate,
    jit,
    jit_inline,
    sign_of,
    tick,
)

__all__ = ["M_COUNT", "run_points"]

# rows of the accumulated metrics, shape (M_COUNT, samples, 4) (MetricAccumulator fields)
M_SETTLE = 0  # settle_time
M_PENDING = 1  # pending (0 or 1): the last point was outside the band
M_MAX_LATE = 2  # max_late
M_SQUARES = 3  # square_sum
M_SQUARES_LATE = 4  # square_sum_late
M_PEAK_TORQUE = 5  # peak_torque
M_MAX_ESTIMATION = 6  # max_estimation
M_SIGN_CHANGES = 7  # sign_changes
M_PREVIOUS_SIGN = 8  # previous_sign (NaN before the first late point)
M_PEAK_SPEED = 9  # peak_speed
M_SATURATED = 10  # saturated_points
M_PENDING_SATURATED = 11  # _pending_saturated
M_COUNT = 12

# divergence causes, indices into divergence.CAUSES
_NON_FINITE, _STATE_LIMIT, _GIMBAL, _ENVELOPE, _TORQUE, _GROWTH = range(6)


@jit
def _record(monitor, sample, t, code, axis, column, value) -> None:
    """Flag ``sample`` as diverged at ``t`` (DivergenceMonitor._record)."""
    monitor[0][sample] = True
    monitor[1][sample] = t
    monitor[2][sample] = code
    monitor[3][sample] = axis
    monitor[4][sample] = column
    monitor[5][sample] = value


@jit
def _close_window(flags, scalars, band, sample, t, closed, peak, history, monitor) -> None:
    """DivergenceMonitor._close_window for one sample (``closed`` counts this window)."""
    run = flags[F_GROWTH_RUN]
    for row in range(run):
        for axis in range(3):
            history[row, sample, axis] = history[row + 1, sample, axis]
    for axis in range(3):
        history[run, sample, axis] = peak[sample, axis]
    if closed <= run:
        return
    if monitor[0][sample]:
        return
    factor = scalars[S_GROWTH_FACTOR]
    for axis in range(3):
        growing = history[0, sample, axis] > 0.0
        for step in range(1, run + 1):
            growing = (
                growing and history[step, sample, axis] >= factor * history[step - 1, sample, axis]
            )
        growing = growing and history[run, sample, axis] > band[sample]
        if growing:
            _record(monitor, sample, t, _GROWTH, axis, -1, history[run, sample, axis])
            return


@jit
def _check_state(flags, scalars, column_axes, sample, t, state, monitor) -> None:
    """DivergenceMonitor.check_state for one sample's state after a step."""
    width = state.shape[0]
    limit = scalars[S_STATE_LIMIT]
    for column in range(width):
        if not math.isfinite(state[column]):
            _record(monitor, sample, t, _NON_FINITE, column_axes[column], column, state[column])
            return
    for column in range(width):
        if abs(state[column]) > limit:
            _record(monitor, sample, t, _STATE_LIMIT, column_axes[column], column, state[column])
            return
    if flags[F_FULL_KINEMATICS] and abs(state[1]) >= scalars[S_GIMBAL_STOP]:
        _record(monitor, sample, t, _GIMBAL, column_axes[1], 1, state[1])
        return
    for column in range(2):
        if abs(state[column]) > scalars[S_ATTITUDE_LIMIT]:
            _record(monitor, sample, t, _ENVELOPE, column_axes[column], column, state[column])
            return


@jit_inline
def _maximum(current, value):
    """np.maximum for two floats: NaN wins."""
    if math.isnan(current):
        return current
    if math.isnan(value):
        return value
    return value if value > current else current


@jit_inline
def _accumulate(flags, scalars, vectors, band, sample, t, values, metrics) -> None:
    """MetricAccumulator.update for one point of one sample (signals in ``values``)."""
    late = t >= scalars[S_TRANSIENT]
    for axis in range(3):
        error = vectors[V_TARGET, axis] - values[axis]
        magnitude = abs(error)
        if magnitude > band[sample]:
            metrics[M_PENDING, sample, axis] = 1.0
        elif metrics[M_PENDING, sample, axis] != 0.0:
            metrics[M_SETTLE, sample, axis] = t
            metrics[M_PENDING, sample, axis] = 0.0
        squared = error * error
        metrics[M_SQUARES, sample, axis] += squared
        if late:
            metrics[M_MAX_LATE, sample, axis] = _maximum(
                metrics[M_MAX_LATE, sample, axis], magnitude
            )
            metrics[M_SQUARES_LATE, sample, axis] += squared
            sign = sign_of(values[27 + axis])
            if sign * metrics[M_PREVIOUS_SIGN, sample, axis] < 0.0:
                metrics[M_SIGN_CHANGES, sample, axis] += 1.0
            metrics[M_PREVIOUS_SIGN, sample, axis] = sign
        metrics[M_PEAK_TORQUE, sample, axis] = _maximum(
            metrics[M_PEAK_TORQUE, sample, axis], abs(values[24 + axis])
        )
        if t >= scalars[S_ESTIMATION_START]:
            metrics[M_MAX_ESTIMATION, sample, axis] = _maximum(
                metrics[M_MAX_ESTIMATION, sample, axis], abs(values[15 + axis])
            )
    if flags[F_MIXER]:
        for rotor in range(4):
            metrics[M_PEAK_SPEED, sample, rotor] = _maximum(
                metrics[M_PEAK_SPEED, sample, rotor], values[30 + rotor]
            )
            metrics[M_SATURATED, sample, rotor] += metrics[M_PENDING_SATURATED, sample, rotor]
            metrics[M_PENDING_SATURATED, sample, rotor] = values[34 + rotor]


@jit
def run_points(
    first,
    last,
    flags,
    scalars,
    vectors,
    per_sample,
    mixer,
    zoh,
    timed,
    column_axes,
    band,
    state,
    observer,
    held,
    noise,
    draw_of_point,
    monitor,
    growth,
    window_state,
    pitch_record,
    metrics,
    slot_of_point,
    offsets,
    traces,
    work,
) -> None:
    """Integrate points ``first`` … ``last − 1`` of every sample in place.

    Point i is the state at t = i·h: the controller ticks there (every ``substeps``-th point),
    the signals are formed and fed to the metrics, the torque and growth checks run, and unless
    it is the last point of the run, one RK4 step leads to point i + 1, whose state is checked.
    A sample stops at its divergence; its later points are NaN.

    Parameters
    ----------
    first, last : int
        Point range of this stretch (rows 0 … last − first − 1 of the per-point arrays).
    flags, scalars, vectors, per_sample : ndarray
        The packed loop (module docstring).
    mixer : ndarray, shape (2, 4, 4)
        B⁻¹ and, in rows 0–2 of the second slab, the torque rows of B.
    zoh : ndarray, shape (2, 3, 2, 2)
        Φ and Γ of the sampled observer per axis.
    timed : ndarray, shape (points, 3, 1 + terms, 3)
        Time-only parts of d at t, t + h/2 and t + h: (0.2 sin t, 0.2 sin 2t, 0) and each
        timed term.
    column_axes : ndarray of int
        Axis of each state column (divergence reports).
    band : ndarray, shape (samples,)
        Settling band per sample, rad.
    state : ndarray, shape (samples, n)
        State at point ``first``; left at point ``last`` (or at the divergence).
    observer : ndarray, shape (samples, 2, 3)
        Sampled observer's (ω̂, d̂) between ticks.
    held : ndarray, shape (samples, 20)
        Held over a tick (the ``H_*`` columns): noise, command, observer torque, rotor
        speeds and saturation flags.
    noise : ndarray, shape (samples, draws, 6)
        This stretch's noise draws (attitude then gyro).
    draw_of_point : ndarray of int, shape (points,)
        Draw used at each point, −1 for none.
    monitor : tuple of six arrays
        diverged, time, cause, axis, column, value of the divergence monitor.
    growth : tuple of two arrays
        The monitor's window peak (samples, 3) and history (run + 1, samples, 3).
    window_state : ndarray of int, shape (2,)
        The monitor's window index and closed-window count; advanced to point ``last``.
    pitch_record : ndarray, shape (2, samples)
        Largest |θ| of the surviving run, and the time |θ| first reached the warning angle.
    metrics : ndarray, shape (M_COUNT, samples, 4)
        Accumulated metrics (the ``M_*`` rows).
    slot_of_point : ndarray of int, shape (points,)
        Trace slot of each point, −1 where the point is not kept.
    offsets : ndarray of int, shape (38,)
        Column of ``traces`` for each signal column (CHANNEL_ORDER), −1 to skip.
    traces : ndarray, shape (samples, slots, width)
        Kept signals.
    work : ndarray, shape (8, 38)
        Work rows: signals of a point, state, stage state, four slopes, NaN.
    """
    samples, width = state.shape
    step = scalars[S_STEP]
    half = 0.5 * step
    sixth = step / 6.0
    steps = flags[F_STEPS]
    substeps = flags[F_SUBSTEPS]
    transient = scalars[S_TRANSIENT]
    window = scalars[S_WINDOW]
    windows = flags[F_GROWTH_WINDOWS]
    sampled = flags[F_SAMPLED]
    full = flags[F_FULL_KINEMATICS]
    peak, history = growth
    diverged, time = monitor[0], monitor[1]
    tolerance = 1.0 + scalars[S_TORQUE_TOLERANCE]
    values = work[0]
    x, stage = work[1], work[2]
    slope1, slope2, slope3, slope4 = work[3], work[4], work[5], work[6]
    start_index, start_closed = window_state[0], window_state[1]
    for sample in range(samples):
        window_index, closed = start_index, start_closed
        for column in range(width):
            x[column] = state[sample, column]
        for index in range(first, last):
            point = index - first
            t = index * step
            slot = slot_of_point[point]
            if diverged[sample] and time[sample] < t:
                if slot >= 0:
                    for column in range(SIGNAL_WIDTH):
                        if offsets[column] >= 0:
                            traces[sample, slot, offsets[column]] = math.nan
                _accumulate(flags, scalars, vectors, band, sample, t, work[7], metrics)
                continue
            if index < steps and index % substeps == 0:
                draw = draw_of_point[point]
                if draw >= 0:
                    for column in range(6):
                        held[sample, H_NOISE + column] = noise[sample, draw, column]
                if sampled:
                    tick(flags, scalars, vectors, per_sample, mixer, zoh, sample, timed, point, x,
                          observer, held)  # fmt: skip
            evaluate(flags, scalars, vectors, per_sample, mixer, sample, timed, point, 0, x,
                      held, slope1, values, True)  # fmt: skip
            if not diverged[sample]:
                if flags[F_TORQUE_LIMIT]:
                    for axis in range(3):
                        if abs(values[24 + axis]) > vectors[V_TORQUE_LIMIT, axis] * tolerance:
                            _record(monitor, sample, t, _TORQUE, axis, -1, values[24 + axis])
                            break
                if window > 0 and t >= transient:
                    current = min(int((t - transient) / window), windows - 1)
                    if current != window_index:
                        if window_index >= 0:
                            closed += 1
                            _close_window(flags, scalars, band, sample, t, closed, peak, history,
                                          monitor)  # fmt: skip
                        window_index = current
                        for axis in range(3):
                            peak[sample, axis] = 0.0
                    for axis in range(3):
                        error = abs(vectors[V_TARGET, axis] - x[axis])
                        if error > peak[sample, axis]:
                            peak[sample, axis] = error
                if index == steps and window_index >= 0:
                    window_index = -1
                    closed += 1
                    _close_window(flags, scalars, band, sample, t, closed, peak, history, monitor)
            _accumulate(flags, scalars, vectors, band, sample, t, values, metrics)
            if slot >= 0:
                for column in range(SIGNAL_WIDTH):
                    if offsets[column] >= 0:
                        traces[sample, slot, offsets[column]] = values[column]
            if diverged[sample] or index == steps:
                continue
            for column in range(width):
                stage[column] = x[column] + half * slope1[column]
            evaluate(flags, scalars, vectors, per_sample, mixer, sample, timed, point, 1, stage,
                      held, slope2, values, False)  # fmt: skip
            for column in range(width):
                stage[column] = x[column] + half * slope2[column]
            evaluate(flags, scalars, vectors, per_sample, mixer, sample, timed, point, 1, stage,
                      held, slope3, values, False)  # fmt: skip
            for column in range(width):
                stage[column] = x[column] + step * slope3[column]
            evaluate(flags, scalars, vectors, per_sample, mixer, sample, timed, point, 2, stage,
                      held, slope4, values, False)  # fmt: skip
            for column in range(width):
                total = slope2[column] + slope3[column]
                total *= 2.0
                total += slope1[column]
                total += slope4[column]
                total *= sixth
                x[column] = total + x[column]
            _check_state(flags, scalars, column_axes, sample, t + step, x, monitor)
            pitch = abs(x[1])
            if not diverged[sample] and pitch > pitch_record[0, sample]:
                pitch_record[0, sample] = pitch
            if full and math.isnan(pitch_record[1, sample]) and pitch >= scalars[S_GIMBAL_WARNING]:
                pitch_record[1, sample] = t + step
        for column in range(width):
            state[sample, column] = x[column]
    for index in range(first, last):
        t = index * step
        if window > 0 and t >= transient:
            current = min(int((t - transient) / window), windows - 1)
            if current != start_index:
                if start_index >= 0:
                    start_closed += 1
                start_index = current
        if index == steps and start_index >= 0:
            start_index = -1
            start_closed += 1
    window_state[0] = start_index
    window_state[1] = start_closed
