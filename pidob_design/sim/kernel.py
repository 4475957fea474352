"""The compiled closed-loop kernel: RK4, law, observer, mixer and divergence checks per sample.

:func:`run_points` integrates one stretch of integration points for every sample of a batch. It
is the loop of :func:`pidob_design.sim.engine._integrate` and the right-hand side of
:meth:`~pidob_design.sim.closedloop.ClosedLoopModel.evaluate`, compiled by numba.

Layout: the samples are taken :data:`~pidob_design.sim.kernel_layout.LANES` at a time (a
block; lanes past the batch's end repeat its last sample and are discarded). A block's state,
RK4 stages, slopes, held controller values and intermediate signals are rows of one flat buffer
with the sample innermost (row r, lane s at ``r * LANES + s``), and every arithmetic step of the
right-hand side and of the RK4 combination is a loop over the lanes of a row, which LLVM's loop
vectoriser turns into SIMD instructions. Two things keep those loops vectorised: the buffer is
indexed with unsigned integers (:data:`~pidob_design.sim.kernel_layout.unsigned`: no
negative-index wrap per access, which would leave a loop over a run-time number of state
columns lane by lane), and the right-hand side always reads the stage rows and writes the
derivative rows (for k1 the state is first copied to the stage rows, and each k is copied to its
slope rows as the next stage is formed), so that no loop needs a run-time overlap check, whose
cost sends a 16-trip loop to its scalar path. The per-point bookkeeping (divergence checks,
metrics, trace recording) stays a scalar loop over the block's samples: switched off, it
saves about a tenth of the cost; the four right-hand-side evaluations are most of the rest.

Why a sample's result does not depend on its batch, its lane or the stretches a run is cut into:
each lane performs the same sequence of IEEE-754 double operations on its own data, whether the
compiler emits a SIMD instruction (the same operation on each lane) or its scalar form (the loop's
remainder); numba compiles without fast-math, so there is no reassociation and no fused
multiply-add (LLVM fuses only operations marked contractable, and numba marks none). sin and cos
are computed in that same plain arithmetic (:func:`~pidob_design.sim.kernel_layout.sin_cos`), tanh
by the C library lane by lane; no vector math library enters.

It equals the numpy engine to rounding: the operations per sample are the numpy model's in the
same order; only the transcendental functions differ, numpy's vectorised sin, cos, tan and tanh
from the kernel's by about one unit in the last place per call.

The per-block functions (right-hand side, tick) are in :mod:`pidob_design.sim.kernel_model`,
the buffer layout in :mod:`pidob_design.sim.kernel_layout`; the arguments are packed by
:mod:`pidob_design.sim.compiled_engine`.
"""

from __future__ import annotations

import math

from pidob_design.sim.kernel_layout import (
    F_FULL_KINEMATICS,
    F_GROWTH_RUN,
    F_GROWTH_WINDOWS,
    F_MIXER,
    F_SAMPLED,
    F_STEPS,
    F_SUBSTEPS,
    F_TORQUE_LIMIT,
    H_COUNT,
    H_NOISE,
    LANES,
    M_COUNT,
    M_MAX_ESTIMATION,
    M_MAX_LATE,
    M_PEAK_SPEED,
    M_PEAK_TORQUE,
    M_PENDING,
    M_PENDING_SATURATED,
    M_PREVIOUS_SIGN,
    M_SATURATED,
    M_SETTLE,
    M_SIGN_CHANGES,
    M_SQUARES,
    M_SQUARES_LATE,
    MAX_WIDTH,
    R_BAND,
    R_DERIVATIVE,
    R_HELD,
    R_METRICS,
    R_OBSERVER,
    R_PER_SAMPLE,
    R_SIGNALS,
    R_SLOPES,
    R_STAGE,
    R_STATE,
    R_STEPPING,
    R_SUSPECT,
    R_WINDOW,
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
    jit,
    jit_inline,
    lane_count,
    unsigned,
)
from pidob_design.sim.kernel_model import evaluate, sign_of, tick

__all__ = ["M_COUNT", "run_points"]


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
def _check_state(flags, scalars, column_axes, sample, t, lanes, s, width, monitor) -> None:
    """DivergenceMonitor.check_state for lane ``s`` (``sample``) after a step."""
    limit = scalars[S_STATE_LIMIT]
    for column in range(width):
        value = lanes[unsigned((R_STATE + column) * LANES + s)]
        if not math.isfinite(value):
            _record(monitor, sample, t, _NON_FINITE, column_axes[column], column, value)
            return
    for column in range(width):
        value = lanes[unsigned((R_STATE + column) * LANES + s)]
        if abs(value) > limit:
            _record(monitor, sample, t, _STATE_LIMIT, column_axes[column], column, value)
            return
    pitch = lanes[unsigned((R_STATE + 1) * LANES + s)]
    if flags[F_FULL_KINEMATICS] and abs(pitch) >= scalars[S_GIMBAL_STOP]:
        _record(monitor, sample, t, _GIMBAL, column_axes[1], 1, pitch)
        return
    for column in range(2):
        value = lanes[unsigned((R_STATE + column) * LANES + s)]
        if abs(value) > scalars[S_ATTITUDE_LIMIT]:
            _record(monitor, sample, t, _ENVELOPE, column_axes[column], column, value)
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
def _accumulate(flags, scalars, vectors, t, lanes) -> None:
    """MetricAccumulator.update for one point of every lane: the signal rows into the metric
    rows (``R_METRICS + 4 * M_* + column``)."""
    late = t >= scalars[S_TRANSIENT]
    estimating = t >= scalars[S_ESTIMATION_START]
    band = R_BAND * LANES
    for axis in range(3):
        target = vectors[3 * V_TARGET + axis]
        attitude = (R_SIGNALS + axis) * LANES
        rate_error = (R_SIGNALS + 27 + axis) * LANES
        torque = (R_SIGNALS + 24 + axis) * LANES
        estimation = (R_SIGNALS + 15 + axis) * LANES
        settle = (R_METRICS + 4 * M_SETTLE + axis) * LANES
        pending = (R_METRICS + 4 * M_PENDING + axis) * LANES
        max_late = (R_METRICS + 4 * M_MAX_LATE + axis) * LANES
        squares = (R_METRICS + 4 * M_SQUARES + axis) * LANES
        squares_late = (R_METRICS + 4 * M_SQUARES_LATE + axis) * LANES
        peak_torque = (R_METRICS + 4 * M_PEAK_TORQUE + axis) * LANES
        max_estimation = (R_METRICS + 4 * M_MAX_ESTIMATION + axis) * LANES
        sign_changes = (R_METRICS + 4 * M_SIGN_CHANGES + axis) * LANES
        previous_sign = (R_METRICS + 4 * M_PREVIOUS_SIGN + axis) * LANES
        for s in range(lane_count(lanes)):
            error = target - lanes[unsigned(attitude + s)]
            magnitude = abs(error)
            outside = magnitude > lanes[unsigned(band + s)]
            was_pending = lanes[unsigned(pending + s)] != 0.0
            lanes[unsigned(settle + s)] = (
                t if (not outside and was_pending) else lanes[unsigned(settle + s)]
            )
            lanes[unsigned(pending + s)] = (
                1.0 if outside else (0.0 if was_pending else lanes[unsigned(pending + s)])
            )
            squared = error * error
            lanes[unsigned(squares + s)] += squared
            lanes[unsigned(peak_torque + s)] = _maximum(
                lanes[unsigned(peak_torque + s)], abs(lanes[unsigned(torque + s)])
            )
        if late:
            for s in range(lane_count(lanes)):
                error = target - lanes[unsigned(attitude + s)]
                magnitude = abs(error)
                lanes[unsigned(max_late + s)] = _maximum(lanes[unsigned(max_late + s)], magnitude)
                lanes[unsigned(squares_late + s)] += error * error
                sign = sign_of(lanes[unsigned(rate_error + s)])
                changed = sign * lanes[unsigned(previous_sign + s)] < 0.0
                lanes[unsigned(sign_changes + s)] += 1.0 if changed else 0.0
                lanes[unsigned(previous_sign + s)] = sign
        if estimating:
            for s in range(lane_count(lanes)):
                value = abs(lanes[unsigned(estimation + s)])
                lanes[unsigned(max_estimation + s)] = _maximum(
                    lanes[unsigned(max_estimation + s)], value
                )
    if flags[F_MIXER]:
        for rotor in range(4):
            speed, saturated = (R_SIGNALS + 30 + rotor) * LANES, (R_SIGNALS + 34 + rotor) * LANES
            peak_speed = (R_METRICS + 4 * M_PEAK_SPEED + rotor) * LANES
            saturated_points = (R_METRICS + 4 * M_SATURATED + rotor) * LANES
            pending_saturated = (R_METRICS + 4 * M_PENDING_SATURATED + rotor) * LANES
            for s in range(lane_count(lanes)):
                lanes[unsigned(peak_speed + s)] = _maximum(
                    lanes[unsigned(peak_speed + s)], lanes[unsigned(speed + s)]
                )
                lanes[unsigned(saturated_points + s)] += lanes[unsigned(pending_saturated + s)]
                lanes[unsigned(pending_saturated + s)] = lanes[unsigned(saturated + s)]


@jit_inline
def _flag_suspects(flags, scalars, lanes, width) -> None:
    """Suspect row = 1.0 where a lane's state would trip :func:`_check_state` (a lane loop;
    the check itself then runs only for those lanes)."""
    suspect = R_SUSPECT * LANES
    limit, attitude_limit = scalars[S_STATE_LIMIT], scalars[S_ATTITUDE_LIMIT]
    for s in range(lane_count(lanes)):
        lanes[unsigned(suspect + s)] = 0.0
    for column in range(width):
        row = (R_STATE + column) * LANES
        bound = attitude_limit if column < 2 and attitude_limit < limit else limit
        for s in range(lane_count(lanes)):
            inside = abs(lanes[unsigned(row + s)]) <= bound  # False for NaN
            lanes[unsigned(suspect + s)] = lanes[unsigned(suspect + s)] if inside else 1.0
    if flags[F_FULL_KINEMATICS]:
        row, stop = (R_STATE + 1) * LANES, scalars[S_GIMBAL_STOP]
        for s in range(lane_count(lanes)):
            lanes[unsigned(suspect + s)] = (
                1.0 if abs(lanes[unsigned(row + s)]) >= stop else lanes[unsigned(suspect + s)]
            )


@jit_inline
def _stage(lanes, width, slope, factor) -> None:
    """Slope rows ``slope`` … = the derivative rows; stage rows = state rows + factor · slope,
    for every lane."""
    for column in range(width):
        row, derivative = (R_STATE + column) * LANES, (R_DERIVATIVE + column) * LANES
        stage, slope_row = (R_STAGE + column) * LANES, (slope + column) * LANES
        for s in range(lane_count(lanes)):
            value = lanes[unsigned(derivative + s)]
            lanes[unsigned(slope_row + s)] = value
            lanes[unsigned(stage + s)] = lanes[unsigned(row + s)] + factor * value


@jit_inline
def _load_stage(lanes, width) -> None:
    """Stage rows = state rows (the right-hand side reads the stage rows)."""
    for column in range(width):
        row, stage = (R_STATE + column) * LANES, (R_STAGE + column) * LANES
        for s in range(lane_count(lanes)):
            lanes[unsigned(stage + s)] = lanes[unsigned(row + s)]


@jit_inline
def _step(flags, scalars, vectors, mixer, timed, point, lanes, width, half, step, sixth) -> None:
    """One RK4 step (integrator.rk4_step's operations) of every lane from the state rows and
    k1 (in the derivative rows); the lanes whose stepping row is 1.0 take it, the others keep
    their state. k4 is read from the derivative rows."""
    slope1, slope2 = R_SLOPES, R_SLOPES + MAX_WIDTH
    slope3, slope4 = R_SLOPES + 2 * MAX_WIDTH, R_DERIVATIVE
    _stage(lanes, width, slope1, half)
    evaluate(flags, scalars, vectors, mixer, timed, point, 1, lanes, False)
    _stage(lanes, width, slope2, half)
    evaluate(flags, scalars, vectors, mixer, timed, point, 1, lanes, False)
    _stage(lanes, width, slope3, step)
    evaluate(flags, scalars, vectors, mixer, timed, point, 2, lanes, False)
    stepping = R_STEPPING * LANES
    for column in range(width):
        row = (R_STATE + column) * LANES
        first, second = (slope1 + column) * LANES, (slope2 + column) * LANES
        third, fourth = (slope3 + column) * LANES, (slope4 + column) * LANES
        for s in range(lane_count(lanes)):
            total = lanes[unsigned(second + s)] + lanes[unsigned(third + s)]
            total *= 2.0
            total += lanes[unsigned(first + s)]
            total += lanes[unsigned(fourth + s)]
            total *= sixth
            moved = total + lanes[unsigned(row + s)]
            lanes[unsigned(row + s)] = (
                moved if lanes[unsigned(stepping + s)] == 1.0 else lanes[unsigned(row + s)]
            )


@jit
def run_points(
    first,
    last,
    flags,
    scalars,
    vectors,
    mixer,
    zoh,
    timed,
    column_axes,
    band,
    state,
    per_sample,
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
    trace_first,
    lanes,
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
    flags, scalars, vectors, mixer, zoh : tuple
        The loop's constants (:mod:`~pidob_design.sim.kernel_layout`).
    timed : ndarray, shape (points, 3, 1 + terms, 3)
        Time-only parts of d at t, t + h/2 and t + h: (0.2 sin t, 0.2 sin 2t, 0) and each
        timed term.
    column_axes : ndarray of int
        Axis of each state column (divergence reports).
    band : ndarray, shape (samples,)
        Settling band per sample, rad.
    state : ndarray, shape (samples, n)
        State at point ``first``; left at point ``last`` (or at the divergence).
    per_sample : ndarray, shape (samples, 12)
        Observer inertia Ĵ, its gyroscopic coefficients, disturbance scale and bias.
    observer : ndarray, shape (samples, 6)
        Sampled observer's (ω̂, d̂) between ticks.
    held : ndarray, shape (samples, H_COUNT)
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
    traces : ndarray, shape (slots, width, total)
        Kept signals; sample ``s`` of the batch goes to column ``trace_first + s``.
    trace_first : int
        Column of the batch's first sample in ``traces``.
    lanes : ndarray, shape (ROWS * LANES,)
        Work buffer of one block of samples (the ``R_*`` rows).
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
    start_index, start_closed = window_state[0], window_state[1]
    stepping = R_STEPPING * LANES
    for block in range(0, samples, LANES):
        count = min(LANES, samples - block)
        for s in range(LANES):  # lanes past the batch's end repeat its last sample
            sample = block + min(s, count - 1)
            for column in range(width):
                lanes[unsigned((R_STATE + column) * LANES + s)] = state[sample, column]
            for column in range(H_COUNT):
                lanes[unsigned((R_HELD + column) * LANES + s)] = held[sample, column]
            for column in range(12):
                lanes[unsigned((R_PER_SAMPLE + column) * LANES + s)] = per_sample[sample, column]
            for column in range(6):
                lanes[unsigned((R_OBSERVER + column) * LANES + s)] = observer[sample, column]
            lanes[unsigned(R_WINDOW * LANES + s)] = start_index
            lanes[unsigned((R_WINDOW + 1) * LANES + s)] = start_closed
            lanes[unsigned(R_BAND * LANES + s)] = band[sample]
            for row in range(M_COUNT):
                for column in range(4):
                    lanes[unsigned((R_METRICS + 4 * row + column) * LANES + s)] = metrics[
                        row, sample, column
                    ]
        for index in range(first, last):
            point = index - first
            t = index * step
            slot = slot_of_point[point]
            ticking = index < steps and index % substeps == 0
            draw = draw_of_point[point]
            for s in range(count):
                sample = block + s
                if diverged[sample] and time[sample] < t:
                    lanes[unsigned(stepping + s)] = -1.0  # stopped: no tick, NaN signals
                    continue
                lanes[unsigned(stepping + s)] = 0.0
                if ticking and draw >= 0:
                    for column in range(6):
                        lanes[unsigned((R_HELD + H_NOISE + column) * LANES + s)] = noise[
                            sample, draw, column
                        ]
            if ticking and sampled:
                tick(flags, scalars, vectors, mixer, zoh, timed, point, lanes)
            _load_stage(lanes, width)
            evaluate(flags, scalars, vectors, mixer, timed, point, 0, lanes, True)
            moving = False
            for s in range(count):
                sample = block + s
                if lanes[unsigned(stepping + s)] < 0.0:
                    for column in range(SIGNAL_WIDTH):
                        lanes[unsigned((R_SIGNALS + column) * LANES + s)] = math.nan
                        if slot >= 0 and offsets[column] >= 0:
                            traces[slot, offsets[column], trace_first + sample] = math.nan
                    continue
                if not diverged[sample]:
                    if flags[F_TORQUE_LIMIT]:
                        for axis in range(3):
                            torque = lanes[unsigned((R_SIGNALS + 24 + axis) * LANES + s)]
                            if abs(torque) > vectors[3 * V_TORQUE_LIMIT + axis] * tolerance:
                                _record(monitor, sample, t, _TORQUE, axis, -1, torque)
                                break
                    window_index = int(lanes[unsigned(R_WINDOW * LANES + s)])
                    closed = int(lanes[unsigned((R_WINDOW + 1) * LANES + s)])
                    if window > 0 and t >= transient:
                        current = min(int((t - transient) / window), windows - 1)
                        if current != window_index:
                            if window_index >= 0:
                                closed += 1
                                _close_window(flags, scalars, band, sample, t, closed, peak,
                                              history, monitor)  # fmt: skip
                            window_index = current
                            for axis in range(3):
                                peak[sample, axis] = 0.0
                        for axis in range(3):
                            attitude = lanes[unsigned((R_STATE + axis) * LANES + s)]
                            error = abs(vectors[3 * V_TARGET + axis] - attitude)
                            if error > peak[sample, axis]:
                                peak[sample, axis] = error
                    if index == steps and window_index >= 0:
                        window_index = -1
                        closed += 1
                        _close_window(flags, scalars, band, sample, t, closed, peak, history,
                                      monitor)  # fmt: skip
                    lanes[unsigned(R_WINDOW * LANES + s)] = window_index
                    lanes[unsigned((R_WINDOW + 1) * LANES + s)] = closed
                if slot >= 0:
                    for column in range(SIGNAL_WIDTH):
                        if offsets[column] >= 0:
                            value = lanes[unsigned((R_SIGNALS + column) * LANES + s)]
                            traces[slot, offsets[column], trace_first + sample] = value
                if not (diverged[sample] or index == steps):
                    lanes[unsigned(stepping + s)] = 1.0
                    moving = True
            _accumulate(flags, scalars, vectors, t, lanes)
            if not moving:
                continue
            _step(flags, scalars, vectors, mixer, timed, point, lanes, width, half, step, sixth)
            _flag_suspects(flags, scalars, lanes, width)
            for s in range(count):
                if lanes[unsigned(stepping + s)] != 1.0:
                    continue
                sample = block + s
                if lanes[unsigned(R_SUSPECT * LANES + s)] != 0.0:
                    _check_state(flags, scalars, column_axes, sample, t + step, lanes, s, width,
                                 monitor)  # fmt: skip
                pitch = abs(lanes[unsigned((R_STATE + 1) * LANES + s)])
                if not diverged[sample] and pitch > pitch_record[0, sample]:
                    pitch_record[0, sample] = pitch
                warning = scalars[S_GIMBAL_WARNING]
                if full and math.isnan(pitch_record[1, sample]) and pitch >= warning:
                    pitch_record[1, sample] = t + step
        for s in range(count):
            sample = block + s
            for column in range(width):
                state[sample, column] = lanes[unsigned((R_STATE + column) * LANES + s)]
            for column in range(H_COUNT):
                held[sample, column] = lanes[unsigned((R_HELD + column) * LANES + s)]
            for column in range(6):
                observer[sample, column] = lanes[unsigned((R_OBSERVER + column) * LANES + s)]
            for row in range(M_COUNT):
                for column in range(4):
                    metrics[row, sample, column] = lanes[
                        unsigned((R_METRICS + 4 * row + column) * LANES + s)
                    ]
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
