"""The closed loop of :class:`~pidob_design.sim.closedloop.ClosedLoopModel`, per sample, for numba.

The right-hand side (:func:`evaluate`) and the controller tick (:func:`tick`) of one sample,
written out in scalar code with the numpy model's operations in the same order, and the layout
of the packed arrays they read (the ``F_*``, ``S_*``, ``V_*`` and ``H_*`` indices). The loop
that drives them is :mod:`pidob_design.sim.kernel`.

``flags`` (int64): the ``F_*`` indices; ``scalars`` (float64): the ``S_*`` indices;
``vectors`` (float64, rows of three): the ``V_*`` indices; ``per_sample`` (samples, 4, 3):
observer inertia Ĵ, its gyroscopic coefficients, disturbance scale and bias; ``held``
(samples, 20): the ``H_*`` columns.
"""

from __future__ import annotations

import math

import numba

from pidob_design.sim.results import TRACE_FIELDS

__all__ = ["CHANNEL_ORDER", "SIGNAL_WIDTH", "evaluate", "jit", "jit_inline", "sign_of", "tick"]


def jit(function):
    """Compile ``function`` with numba, cached on disk when a cache directory is writable.

    numba keeps the machine code next to this file (``__pycache__``) or, when that is
    read-only, in the user's cache directory (``NUMBA_CACHE_DIR`` if set); with neither it
    compiles in memory at each process's first call.
    """
    # Without the reference-counting runtime (``_nrt=False``) arrays passed between the
    # kernel's functions cost nothing; with it every call would pay atomic increments and
    # decrements per array argument, several times the arithmetic. The kernel therefore
    # allocates nothing: its work arrays come from the caller.
    options = {"nogil": True, "error_model": "numpy", "_nrt": False}
    try:
        return numba.njit(cache=True, **options)(function)
    except RuntimeError:
        return numba.njit(**options)(function)


def jit_inline(function):
    """:func:`jit`, inlined into its callers at numba's level (small scalar helpers: a call
    would pass every array argument as a structure and cost more than the arithmetic)."""
    options = {"nogil": True, "error_model": "numpy", "_nrt": False, "inline": "always"}
    try:
        return numba.njit(cache=True, **options)(function)
    except RuntimeError:
        return numba.njit(**options)(function)


CHANNEL_ORDER: tuple[str, ...] = TRACE_FIELDS
"""Signal order of the kernel's ``offsets`` argument: a run's trace fields (widths as in
``closedloop.CHANNELS``)."""
SIGNAL_WIDTH = 38
"""Columns of all signals together: ten of three, two of four."""

# flags
F_FULL_KINEMATICS = 0
F_COMPENSATION = 1  # 0 composite, 1 none, 2 ideal
F_SWITCHING = 2  # 0 constant law, 1 sign, 2 boundary layer (tanh), 3 saturation
F_SAMPLED = 3
F_LAG = 4  # 0 none, 1 torque, 2 rotor speeds
F_MIXER = 5
F_PAPER_DISTURBANCE = 6
F_CONSTANT_DISTURBANCE = 7
F_DISPERSED = 8
F_NOISY = 9
F_SUBSTEPS = 10
F_STEPS = 11
F_GROWTH_WINDOWS = 12
F_GROWTH_RUN = 13
F_TORQUE_LIMIT = 14
F_MAX_TORQUE = 15
F_COUNT = 16

# scalars
S_STEP = 0
S_PERIOD = 1
S_LAG = 2
S_HOVER_THRUST = 3
S_THRUST_LOW = 4
S_THRUST_HIGH = 5
S_THRUST_CONSTANT = 6
S_BOUNDARY_LAYER = 7
S_STATE_LIMIT = 8
S_ATTITUDE_LIMIT = 9
S_TRANSIENT = 10
S_WINDOW = 11
S_GROWTH_FACTOR = 12
S_TORQUE_TOLERANCE = 13
S_GIMBAL_STOP = 14
S_GIMBAL_WARNING = 15
S_ESTIMATION_START = 16
S_COUNT = 17


# vectors
V_INERTIA = 0
V_PLANT_COEFFICIENTS = 1
V_K1 = 2
V_K2 = 3
V_ALPHA_ODD = 4
V_ALPHA_ODD_SQUARED = 5
V_ALPHA_EVEN = 6
V_BETA = 7
V_LAW_INERTIA = 8
V_LAW_GYROSCOPIC = 9
V_TARGET = 10
V_CONSTANT_DISTURBANCE = 11
V_TORQUE_LIMIT = 12
V_MAX_TORQUE = 13
V_COUNT = 14


# columns of the per-sample ``held`` array (values held over a controller tick)
H_NOISE = 0  # 6: attitude noise, gyro noise
H_COMMAND = 6  # 3: torque command
H_OBSERVER_TORQUE = 9  # 3: torque the observer is told of (after allocation)
H_SPEED = 12  # 4: rotor-speed command
H_SATURATED = 16  # 4: rotor saturation flags (0 or 1)
H_COUNT = 20


@jit_inline
def sign_of(value):
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    if value == 0.0:
        return 0.0
    return value


@jit_inline
def _euler_rates(roll, pitch, p, q, r):
    """Θ̇ = W(Θ) ω for ZYX angles (plant.euler_rates)."""
    sin_roll, cos_roll = math.sin(roll), math.cos(roll)
    cos_pitch, tan_pitch = math.cos(pitch), math.tan(pitch)
    lateral = sin_roll * q + cos_roll * r
    return p + tan_pitch * lateral, cos_roll * q - sin_roll * r, lateral / cos_pitch


@jit_inline
def _body_acceleration(roll, pitch, roll_rate, pitch_rate, yaw_rate, v0, v1, v2):
    """ω̇ = M Θ̈ + Ṁ Θ̇ (plant.body_acceleration_from_euler)."""
    sin_roll, cos_roll = math.sin(roll), math.cos(roll)
    sin_pitch, cos_pitch = math.sin(pitch), math.cos(pitch)
    mapped0 = v0 - sin_pitch * v2
    mapped1 = cos_roll * v1 + sin_roll * cos_pitch * v2
    mapped2 = -sin_roll * v1 + cos_roll * cos_pitch * v2
    coriolis0 = -cos_pitch * pitch_rate * yaw_rate
    coriolis1 = (
        -sin_roll * roll_rate * pitch_rate
        + cos_roll * cos_pitch * roll_rate * yaw_rate
        - sin_roll * sin_pitch * pitch_rate * yaw_rate
    )
    coriolis2 = (
        -cos_roll * roll_rate * pitch_rate
        - sin_roll * cos_pitch * roll_rate * yaw_rate
        - cos_roll * sin_pitch * pitch_rate * yaw_rate
    )
    return mapped0 + coriolis0, mapped1 + coriolis1, mapped2 + coriolis2


@jit_inline
def _wanted(flags, scalars, vectors, axis, attitude, attitude_rate):
    """v_i = α_even z2 − α_odd² z1, or β σ(z2) − α_odd² z1 for the switching law."""
    attitude_error = vectors[V_TARGET, axis] - attitude
    rate_error = vectors[V_ALPHA_ODD, axis] * attitude_error - attitude_rate
    switching = flags[F_SWITCHING]
    if switching == 0:
        feedback = vectors[V_ALPHA_EVEN, axis] * rate_error
    elif switching == 1:
        feedback = vectors[V_BETA, axis] * sign_of(rate_error)
    elif switching == 2:
        feedback = vectors[V_BETA, axis] * math.tanh(rate_error / scalars[S_BOUNDARY_LAYER])
    else:
        ratio = rate_error / scalars[S_BOUNDARY_LAYER]
        if ratio < -1.0:
            ratio = -1.0
        elif ratio > 1.0:
            ratio = 1.0
        feedback = vectors[V_BETA, axis] * ratio
    return feedback - vectors[V_ALPHA_ODD_SQUARED, axis] * attitude_error


@jit_inline
def _law_torque(flags, scalars, vectors, a0, a1, a2, w0, w1, w2, c0, c1, c2):
    """τ of eqs. 11–13 for measured attitude and rates (BacksteppingLaw.torque)."""
    if flags[F_FULL_KINEMATICS]:
        r0, r1, r2 = _euler_rates(a0, a1, w0, w1, w2)
    else:
        r0, r1, r2 = w0, w1, w2
    v0 = _wanted(flags, scalars, vectors, 0, a0, r0)
    v1 = _wanted(flags, scalars, vectors, 1, a1, r1)
    v2 = _wanted(flags, scalars, vectors, 2, a2, r2)
    if flags[F_FULL_KINEMATICS]:
        v0, v1, v2 = _body_acceleration(a0, a1, r0, r1, r2, v0, v1, v2)
    # rows are read element by element: a row view would cost reference counting per call
    return (
        vectors[V_LAW_INERTIA, 0] * (v0 - vectors[V_LAW_GYROSCOPIC, 0] * (w1 * w2) - c0),
        vectors[V_LAW_INERTIA, 1] * (v1 - vectors[V_LAW_GYROSCOPIC, 1] * (w0 * w2) - c1),
        vectors[V_LAW_INERTIA, 2] * (v2 - vectors[V_LAW_GYROSCOPIC, 2] * (w0 * w1) - c2),
    )


@jit_inline
def _allocate(scalars, mixer, t0, t1, t2, held, sample, column):
    """RotorMixer.allocate: clipped thrusts at hover collective; speeds and saturation flags
    go to ``held[sample, column:column + 8]``; returns the delivered torque."""
    low, high = scalars[S_THRUST_LOW], scalars[S_THRUST_HIGH]
    hover = scalars[S_HOVER_THRUST]
    thrust0 = thrust1 = thrust2 = thrust3 = 0.0
    for rotor in range(4):
        value = hover * mixer[0, rotor, 0]
        value = value + t0 * mixer[0, rotor, 1]
        value = value + t1 * mixer[0, rotor, 2]
        value = value + t2 * mixer[0, rotor, 3]
        held[sample, column + 4 + rotor] = 1.0 if (value < low or value > high) else 0.0
        if value < low:
            value = low
        elif value > high:
            value = high
        held[sample, column + rotor] = math.sqrt(value / scalars[S_THRUST_CONSTANT])
        if rotor == 0:
            thrust0 = value
        elif rotor == 1:
            thrust1 = value
        elif rotor == 2:
            thrust2 = value
        else:
            thrust3 = value
    return _rotor_torque(mixer, thrust0, thrust1, thrust2, thrust3)


@jit_inline
def _rotor_torque(mixer, thrust0, thrust1, thrust2, thrust3):
    """Torque rows of B applied to the thrusts, summed rotor by rotor."""
    return (
        thrust0 * mixer[1, 0, 0]
        + thrust1 * mixer[1, 0, 1]
        + thrust2 * mixer[1, 0, 2]
        + thrust3 * mixer[1, 0, 3],
        thrust0 * mixer[1, 1, 0]
        + thrust1 * mixer[1, 1, 1]
        + thrust2 * mixer[1, 1, 2]
        + thrust3 * mixer[1, 1, 3],
        thrust0 * mixer[1, 2, 0]
        + thrust1 * mixer[1, 2, 1]
        + thrust2 * mixer[1, 2, 2]
        + thrust3 * mixer[1, 2, 3],
    )


@jit_inline
def _clip(value, limit):
    """np.clip(value, −limit, limit) for one float (NaN passes through)."""
    if value < -limit:
        return -limit
    if value > limit:
        return limit
    return value


@jit_inline
def _actuate(flags, scalars, vectors, mixer, u0, u1, u2, held, sample):
    """ClosedLoopModel.actuate: clip to ±max_torque, then allocate to the rotors (speeds and
    saturation flags into ``held``); returns the delivered torque."""
    if flags[F_MAX_TORQUE]:
        u0 = _clip(u0, vectors[V_MAX_TORQUE, 0])
        u1 = _clip(u1, vectors[V_MAX_TORQUE, 1])
        u2 = _clip(u2, vectors[V_MAX_TORQUE, 2])
    if flags[F_MIXER]:
        return _allocate(scalars, mixer, u0, u1, u2, held, sample, H_SPEED)
    return u0, u1, u2


@jit_inline
def _disturbance(flags, vectors, per_sample, sample, roll, pitch, timed, point, stage):
    """d of the design (DisturbanceModel.__call__ without expressions); ``timed[point,
    stage]`` holds (0.2 sin t, 0.2 sin 2t) and the timed terms at the stage's time."""
    if flags[F_PAPER_DISTURBANCE]:
        tilt = roll + pitch
        d0 = math.sin(tilt) + (0.5 + timed[point, stage, 0, 0])
        d1 = math.sin(0.5 * tilt) + (0.5 + timed[point, stage, 0, 1])
        d2 = 0.25
    else:
        d0 = d1 = d2 = 0.0
    if flags[F_CONSTANT_DISTURBANCE]:
        d0 += vectors[V_CONSTANT_DISTURBANCE, 0]
        d1 += vectors[V_CONSTANT_DISTURBANCE, 1]
        d2 += vectors[V_CONSTANT_DISTURBANCE, 2]
    for term in range(1, timed.shape[2]):
        d0 = d0 + timed[point, stage, term, 0]
        d1 = d1 + timed[point, stage, term, 1]
        d2 = d2 + timed[point, stage, term, 2]
    if flags[F_DISPERSED]:
        d0 = per_sample[sample, 2, 0] * d0 + per_sample[sample, 3, 0]
        d1 = per_sample[sample, 2, 1] * d1 + per_sample[sample, 3, 1]
        d2 = per_sample[sample, 2, 2] * d2 + per_sample[sample, 3, 2]
    return d0, d1, d2


@jit_inline
def evaluate(
    flags, scalars, vectors, per_sample, mixer, sample, timed, point, stage, state, held,
    derivative, signals, record,
) -> None:  # fmt: skip
    """ClosedLoopModel.evaluate for one sample: the derivative and, if ``record``, the 38
    signal columns (CHANNEL_ORDER) into ``signals``."""
    a0, a1, a2 = state[0], state[1], state[2]
    w0, w1, w2 = state[3], state[4], state[5]
    d0, d1, d2 = _disturbance(flags, vectors, per_sample, sample, a0, a1, timed, point, stage)
    noisy = flags[F_NOISY]
    if noisy:
        m0 = w0 + held[sample, H_NOISE + 3]
        m1 = w1 + held[sample, H_NOISE + 4]
        m2 = w2 + held[sample, H_NOISE + 5]
    else:
        m0, m1, m2 = w0, w1, w2
    mixed = flags[F_MIXER]
    if flags[F_SAMPLED]:
        u0, u1, u2 = (
            held[sample, H_COMMAND],
            held[sample, H_COMMAND + 1],
            held[sample, H_COMMAND + 2],
        )
        column = H_OBSERVER_TORQUE
        o0, o1, o2 = held[sample, column], held[sample, column + 1], held[sample, column + 2]
    else:
        if noisy:
            b0 = a0 + held[sample, H_NOISE]
            b1 = a1 + held[sample, H_NOISE + 1]
            b2 = a2 + held[sample, H_NOISE + 2]
        else:
            b0, b1, b2 = a0, a1, a2
        compensation = flags[F_COMPENSATION]
        if compensation == 0:
            c0, c1, c2 = state[9], state[10], state[11]
        elif compensation == 2:
            c0, c1, c2 = d0, d1, d2
        else:
            c0 = c1 = c2 = 0.0
        u0, u1, u2 = _law_torque(flags, scalars, vectors, b0, b1, b2, m0, m1, m2, c0, c1, c2)
        o0, o1, o2 = _actuate(flags, scalars, vectors, mixer, u0, u1, u2, held, sample)
    lag = flags[F_LAG]
    if lag == 2:
        constant = scalars[S_THRUST_CONSTANT]
        s0, s1, s2, s3 = state[12], state[13], state[14], state[15]
        q0, q1, q2 = _rotor_torque(
            mixer, constant * (s0 * s0), constant * (s1 * s1), constant * (s2 * s2),
            constant * (s3 * s3),
        )  # fmt: skip
        for rotor in range(4):
            derivative[12 + rotor] = (held[sample, H_SPEED + rotor] - state[12 + rotor]) / scalars[
                S_LAG
            ]
    elif lag == 1:
        q0, q1, q2 = state[12], state[13], state[14]
        derivative[12] = (o0 - q0) / scalars[S_LAG]
        derivative[13] = (o1 - q1) / scalars[S_LAG]
        derivative[14] = (o2 - q2) / scalars[S_LAG]
    else:
        q0, q1, q2 = o0, o1, o2
    p0, p1, p2 = w1 * w2, w0 * w2, w0 * w1
    acceleration0 = vectors[V_PLANT_COEFFICIENTS, 0] * p0 + q0 / vectors[V_INERTIA, 0] + d0
    acceleration1 = vectors[V_PLANT_COEFFICIENTS, 1] * p1 + q1 / vectors[V_INERTIA, 1] + d1
    acceleration2 = vectors[V_PLANT_COEFFICIENTS, 2] * p2 + q2 / vectors[V_INERTIA, 2] + d2
    if flags[F_FULL_KINEMATICS]:
        r0, r1, r2 = _euler_rates(a0, a1, w0, w1, w2)
    else:
        r0, r1, r2 = w0, w1, w2
    derivative[0] = r0
    derivative[1] = r1
    derivative[2] = r2
    derivative[3] = acceleration0
    derivative[4] = acceleration1
    derivative[5] = acceleration2
    observer_inertia0 = per_sample[sample, 0, 0]
    observer_inertia1 = per_sample[sample, 0, 1]
    observer_inertia2 = per_sample[sample, 0, 2]
    observer_coefficient0 = per_sample[sample, 1, 0]
    observer_coefficient1 = per_sample[sample, 1, 1]
    observer_coefficient2 = per_sample[sample, 1, 2]
    if flags[F_SAMPLED]:
        for column in range(6, 12):
            derivative[column] = 0.0
    else:
        if noisy:
            n0, n1, n2 = m1 * m2, m0 * m2, m0 * m1
        else:
            n0, n1, n2 = p0, p1, p2
        model0 = observer_coefficient0 * n0 + o0 / observer_inertia0
        model1 = observer_coefficient1 * n1 + o1 / observer_inertia1
        model2 = observer_coefficient2 * n2 + o2 / observer_inertia2
        innovation0 = m0 - state[6]
        innovation1 = m1 - state[7]
        innovation2 = m2 - state[8]
        derivative[6] = model0 + vectors[V_K1, 0] * innovation0 + state[9]
        derivative[7] = model1 + vectors[V_K1, 1] * innovation1 + state[10]
        derivative[8] = model2 + vectors[V_K1, 2] * innovation2 + state[11]
        derivative[9] = vectors[V_K2, 0] * innovation0
        derivative[10] = vectors[V_K2, 1] * innovation1
        derivative[11] = vectors[V_K2, 2] * innovation2
    if not record:
        return
    signals[0], signals[1], signals[2] = a0, a1, a2
    signals[3], signals[4], signals[5] = w0, w1, w2
    signals[6], signals[7], signals[8] = state[6], state[7], state[8]
    signals[9], signals[10], signals[11] = d0, d1, d2
    signals[12], signals[13], signals[14] = state[9], state[10], state[11]
    signals[15] = d0 - state[9]
    signals[16] = d1 - state[10]
    signals[17] = d2 - state[11]
    signals[18] = acceleration0 - (observer_coefficient0 * p0 + o0 / observer_inertia0)
    signals[19] = acceleration1 - (observer_coefficient1 * p1 + o1 / observer_inertia1)
    signals[20] = acceleration2 - (observer_coefficient2 * p2 + o2 / observer_inertia2)
    signals[21], signals[22], signals[23] = u0, u1, u2
    signals[24], signals[25], signals[26] = q0, q1, q2
    signals[27] = vectors[V_ALPHA_ODD, 0] * (vectors[V_TARGET, 0] - a0) - r0
    signals[28] = vectors[V_ALPHA_ODD, 1] * (vectors[V_TARGET, 1] - a1) - r1
    signals[29] = vectors[V_ALPHA_ODD, 2] * (vectors[V_TARGET, 2] - a2) - r2
    if mixed:
        for rotor in range(4):
            signals[30 + rotor] = state[12 + rotor] if lag == 2 else held[sample, H_SPEED + rotor]
            signals[34 + rotor] = held[sample, H_SATURATED + rotor]


@jit
def tick(
    flags, scalars, vectors, per_sample, mixer, zoh, sample, timed, point, state, observer, held
) -> None:
    """ClosedLoopModel.tick for one sample: law from d̂ₖ, allocation, ZOH observer update."""
    for axis in range(3):
        state[6 + axis] = observer[sample, 0, axis]
        state[9 + axis] = observer[sample, 1, axis]
    b0 = state[0] + held[sample, H_NOISE]
    b1 = state[1] + held[sample, H_NOISE + 1]
    b2 = state[2] + held[sample, H_NOISE + 2]
    m0 = state[3] + held[sample, H_NOISE + 3]
    m1 = state[4] + held[sample, H_NOISE + 4]
    m2 = state[5] + held[sample, H_NOISE + 5]
    compensation = flags[F_COMPENSATION]
    if compensation == 2:
        c0, c1, c2 = _disturbance(
            flags, vectors, per_sample, sample, state[0], state[1], timed, point, 0
        )
    elif compensation == 0:
        c0, c1, c2 = observer[sample, 1, 0], observer[sample, 1, 1], observer[sample, 1, 2]
    else:
        c0 = c1 = c2 = 0.0
    u0, u1, u2 = _law_torque(flags, scalars, vectors, b0, b1, b2, m0, m1, m2, c0, c1, c2)
    o0, o1, o2 = _actuate(flags, scalars, vectors, mixer, u0, u1, u2, held, sample)
    held[sample, H_COMMAND] = u0
    held[sample, H_COMMAND + 1] = u1
    held[sample, H_COMMAND + 2] = u2
    held[sample, H_OBSERVER_TORQUE] = o0
    held[sample, H_OBSERVER_TORQUE + 1] = o1
    held[sample, H_OBSERVER_TORQUE + 2] = o2
    products = (m1 * m2, m0 * m2, m0 * m1)
    measured = (m0, m1, m2)
    applied = (o0, o1, o2)
    for axis in range(3):
        model = per_sample[sample, 1, axis] * products[axis]
        model = model + applied[axis] / per_sample[sample, 0, axis]
        forcing_rate = model + vectors[V_K1, axis] * measured[axis]
        forcing_disturbance = vectors[V_K2, axis] * measured[axis]
        rate, disturbance = observer[sample, 0, axis], observer[sample, 1, axis]
        observer[sample, 0, axis] = (
            zoh[0, axis, 0, 0] * rate
            + zoh[0, axis, 0, 1] * disturbance
            + zoh[1, axis, 0, 0] * forcing_rate
            + zoh[1, axis, 0, 1] * forcing_disturbance
        )
        observer[sample, 1, axis] = (
            zoh[0, axis, 1, 0] * rate
            + zoh[0, axis, 1, 1] * disturbance
            + zoh[1, axis, 1, 0] * forcing_rate
            + zoh[1, axis, 1, 1] * forcing_disturbance
        )
