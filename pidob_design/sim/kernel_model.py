"""The closed loop of :class:`~pidob_design.sim.closedloop.ClosedLoopModel`, per block, for numba.

The right-hand side (:func:`evaluate`) and the controller tick (:func:`tick`) of a block of
:data:`~pidob_design.sim.kernel_layout.LANES` samples, written as loops over the lanes of the
buffer's rows (:mod:`pidob_design.sim.kernel_layout`), with the numpy model's operations in the
same order per sample. The loop that drives them, and why results do not depend on the lane or
the batch, is :mod:`pidob_design.sim.kernel`.
"""

from __future__ import annotations

import math

from pidob_design.sim.kernel_layout import (
    CHANNEL_ORDER,
    F_COMPENSATION,
    F_CONSTANT_DISTURBANCE,
    F_DISPERSED,
    F_FULL_KINEMATICS,
    F_LAG,
    F_MAX_TORQUE,
    F_MIXER,
    F_NOISY,
    F_PAPER_DISTURBANCE,
    F_SAMPLED,
    F_SWITCHING,
    H_COMMAND,
    H_NOISE,
    H_OBSERVER_TORQUE,
    H_SATURATED,
    H_SPEED,
    LANES,
    R_ACCELERATION,
    R_APPLIED,
    R_CANCELLED,
    R_COMMAND,
    R_DELIVERED,
    R_DERIVATIVE,
    R_DISTURBANCE,
    R_HELD,
    R_LAW_RATES,
    R_MEASURED,
    R_MEASURED_ATTITUDE,
    R_MEASURED_PRODUCTS,
    R_OBSERVER,
    R_PER_SAMPLE,
    R_PRODUCTS,
    R_RATES,
    R_SIGNALS,
    R_STAGE,
    R_STATE,
    R_THRUST,
    R_TRIGONOMETRY,
    R_WANTED,
    S_BOUNDARY_LAYER,
    S_HOVER_THRUST,
    S_LAG,
    S_THRUST_CONSTANT,
    S_THRUST_HIGH,
    S_THRUST_LOW,
    SIGNAL_WIDTH,
    V_ALPHA_EVEN,
    V_ALPHA_ODD,
    V_ALPHA_ODD_SQUARED,
    V_BETA,
    V_CONSTANT_DISTURBANCE,
    V_INERTIA,
    V_K1,
    V_K2,
    V_LAW_GYROSCOPIC,
    V_LAW_INERTIA,
    V_MAX_TORQUE,
    V_PLANT_COEFFICIENTS,
    V_TARGET,
    jit,
    jit_inline,
    lane_count,
    sin_cos,
    unsigned,
)

__all__ = ["CHANNEL_ORDER", "SIGNAL_WIDTH", "evaluate", "sign_of", "tick"]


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
def _trigonometry(lanes, roll, pitch, tangent) -> None:
    """sin φ, cos φ, sin θ or tan θ (``tangent``, as sin θ / cos θ), cos θ of rows ``roll``,
    ``pitch`` into the trigonometry rows."""
    for s in range(lane_count(lanes)):
        sine, cosine = sin_cos(lanes[unsigned(roll * LANES + s)])
        lanes[unsigned(R_TRIGONOMETRY * LANES + s)] = sine
        lanes[unsigned((R_TRIGONOMETRY + 1) * LANES + s)] = cosine
        sine, cosine = sin_cos(lanes[unsigned(pitch * LANES + s)])
        lanes[unsigned((R_TRIGONOMETRY + 2) * LANES + s)] = sine / cosine if tangent else sine
        lanes[unsigned((R_TRIGONOMETRY + 3) * LANES + s)] = cosine


@jit_inline
def _euler_rates(lanes, attitude, rates, out) -> None:
    """Θ̇ = W(Θ) ω for ZYX angles (plant.euler_rates): rows ``attitude``, ``rates`` → ``out``."""
    _trigonometry(lanes, attitude, attitude + 1, True)
    trig = R_TRIGONOMETRY * LANES
    for s in range(lane_count(lanes)):
        sin_roll, cos_roll = lanes[unsigned(trig + s)], lanes[unsigned(trig + LANES + s)]
        tan_pitch, cos_pitch = (
            lanes[unsigned(trig + 2 * LANES + s)],
            lanes[unsigned(trig + 3 * LANES + s)],
        )
        p, q = lanes[unsigned(rates * LANES + s)], lanes[unsigned((rates + 1) * LANES + s)]
        r = lanes[unsigned((rates + 2) * LANES + s)]
        lateral = sin_roll * q + cos_roll * r
        lanes[unsigned(out * LANES + s)] = p + tan_pitch * lateral
        lanes[unsigned((out + 1) * LANES + s)] = cos_roll * q - sin_roll * r
        lanes[unsigned((out + 2) * LANES + s)] = lateral / cos_pitch


@jit_inline
def _body_acceleration(lanes, attitude, euler, wanted) -> None:
    """ω̇ = M Θ̈ + Ṁ Θ̇ (plant.body_acceleration_from_euler), in place on rows ``wanted``."""
    _trigonometry(lanes, attitude, attitude + 1, False)
    trig = R_TRIGONOMETRY * LANES
    for s in range(lane_count(lanes)):
        sin_roll, cos_roll = lanes[unsigned(trig + s)], lanes[unsigned(trig + LANES + s)]
        sin_pitch, cos_pitch = (
            lanes[unsigned(trig + 2 * LANES + s)],
            lanes[unsigned(trig + 3 * LANES + s)],
        )
        roll_rate, pitch_rate = (
            lanes[unsigned(euler * LANES + s)],
            lanes[unsigned((euler + 1) * LANES + s)],
        )
        yaw_rate = lanes[unsigned((euler + 2) * LANES + s)]
        v0, v1 = lanes[unsigned(wanted * LANES + s)], lanes[unsigned((wanted + 1) * LANES + s)]
        v2 = lanes[unsigned((wanted + 2) * LANES + s)]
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
        lanes[unsigned(wanted * LANES + s)] = mapped0 + coriolis0
        lanes[unsigned((wanted + 1) * LANES + s)] = mapped1 + coriolis1
        lanes[unsigned((wanted + 2) * LANES + s)] = mapped2 + coriolis2


@jit_inline
def _wanted(flags, scalars, vectors, lanes, attitude, rates) -> None:
    """v_i = α_even z2 − α_odd² z1, or β σ(z2) − α_odd² z1 for the switching law, into the
    wanted rows (rows ``attitude``, ``rates``: measured Θ and Θ̇)."""
    switching = flags[F_SWITCHING]
    layer = scalars[S_BOUNDARY_LAYER]
    for axis in range(3):
        target = vectors[3 * V_TARGET + axis]
        alpha_odd = vectors[3 * V_ALPHA_ODD + axis]
        alpha_even, beta = vectors[3 * V_ALPHA_EVEN + axis], vectors[3 * V_BETA + axis]
        alpha_squared = vectors[3 * V_ALPHA_ODD_SQUARED + axis]
        row, rate_row = (attitude + axis) * LANES, (rates + axis) * LANES
        out = (R_WANTED + axis) * LANES
        if switching == 0:
            for s in range(lane_count(lanes)):
                attitude_error = target - lanes[unsigned(row + s)]
                rate_error = alpha_odd * attitude_error - lanes[unsigned(rate_row + s)]
                feedback = alpha_even * rate_error
                lanes[unsigned(out + s)] = feedback - alpha_squared * attitude_error
        elif switching == 1:
            for s in range(lane_count(lanes)):
                attitude_error = target - lanes[unsigned(row + s)]
                rate_error = alpha_odd * attitude_error - lanes[unsigned(rate_row + s)]
                feedback = beta * sign_of(rate_error)
                lanes[unsigned(out + s)] = feedback - alpha_squared * attitude_error
        elif switching == 2:
            for s in range(lane_count(lanes)):
                attitude_error = target - lanes[unsigned(row + s)]
                rate_error = alpha_odd * attitude_error - lanes[unsigned(rate_row + s)]
                feedback = beta * math.tanh(rate_error / layer)
                lanes[unsigned(out + s)] = feedback - alpha_squared * attitude_error
        else:
            for s in range(lane_count(lanes)):
                attitude_error = target - lanes[unsigned(row + s)]
                rate_error = alpha_odd * attitude_error - lanes[unsigned(rate_row + s)]
                ratio = rate_error / layer
                if ratio < -1.0:
                    ratio = -1.0
                elif ratio > 1.0:
                    ratio = 1.0
                feedback = beta * ratio
                lanes[unsigned(out + s)] = feedback - alpha_squared * attitude_error


@jit_inline
def _law_torque(flags, scalars, vectors, lanes) -> None:
    """τ of eqs. 11–13 (BacksteppingLaw.torque) into the command rows, from the measured
    attitude, rates and their products, and the cancelled disturbance."""
    if flags[F_FULL_KINEMATICS]:
        _euler_rates(lanes, R_MEASURED_ATTITUDE, R_MEASURED, R_LAW_RATES)
    else:
        _copy(lanes, R_MEASURED, R_LAW_RATES, 3)
    _wanted(flags, scalars, vectors, lanes, R_MEASURED_ATTITUDE, R_LAW_RATES)
    if flags[F_FULL_KINEMATICS]:
        _body_acceleration(lanes, R_MEASURED_ATTITUDE, R_LAW_RATES, R_WANTED)
    for axis in range(3):
        inertia = vectors[3 * V_LAW_INERTIA + axis]
        gyroscopic = vectors[3 * V_LAW_GYROSCOPIC + axis]
        wanted, product = (R_WANTED + axis) * LANES, (R_MEASURED_PRODUCTS + axis) * LANES
        cancelled, out = (R_CANCELLED + axis) * LANES, (R_COMMAND + axis) * LANES
        for s in range(lane_count(lanes)):
            value = (
                lanes[unsigned(wanted + s)]
                - gyroscopic * lanes[unsigned(product + s)]
                - lanes[unsigned(cancelled + s)]
            )
            lanes[unsigned(out + s)] = inertia * value


@jit_inline
def _rotor_torque(mixer, thrust0, thrust1, thrust2, thrust3):
    """Torque rows of B applied to the thrusts, summed rotor by rotor."""
    return (
        thrust0 * mixer[16] + thrust1 * mixer[17] + thrust2 * mixer[18] + thrust3 * mixer[19],
        thrust0 * mixer[20] + thrust1 * mixer[21] + thrust2 * mixer[22] + thrust3 * mixer[23],
        thrust0 * mixer[24] + thrust1 * mixer[25] + thrust2 * mixer[26] + thrust3 * mixer[27],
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
def _actuate(flags, scalars, vectors, mixer, lanes) -> None:
    """ClosedLoopModel.actuate of the command rows into the applied rows: clip to
    ±max_torque, then allocate to the rotors (RotorMixer.allocate: clipped thrusts at hover
    collective; speeds and saturation flags into the held rows)."""
    _copy(lanes, R_COMMAND, R_APPLIED, 3)
    if flags[F_MAX_TORQUE]:
        for axis in range(3):
            limit = vectors[3 * V_MAX_TORQUE + axis]
            row = (R_APPLIED + axis) * LANES
            for s in range(lane_count(lanes)):
                lanes[unsigned(row + s)] = _clip(lanes[unsigned(row + s)], limit)
    if not flags[F_MIXER]:
        return
    low, high = scalars[S_THRUST_LOW], scalars[S_THRUST_HIGH]
    hover, constant = scalars[S_HOVER_THRUST], scalars[S_THRUST_CONSTANT]
    applied = R_APPLIED * LANES
    for rotor in range(4):
        m0, m1 = mixer[4 * rotor], mixer[4 * rotor + 1]
        m2, m3 = mixer[4 * rotor + 2], mixer[4 * rotor + 3]
        saturated_row = (R_HELD + H_SATURATED + rotor) * LANES
        speed_row, thrust_row = (R_HELD + H_SPEED + rotor) * LANES, (R_THRUST + rotor) * LANES
        for s in range(lane_count(lanes)):
            value = hover * m0
            value = value + lanes[unsigned(applied + s)] * m1
            value = value + lanes[unsigned(applied + LANES + s)] * m2
            value = value + lanes[unsigned(applied + 2 * LANES + s)] * m3
            lanes[unsigned(saturated_row + s)] = 1.0 if (value < low or value > high) else 0.0
            if value < low:
                value = low
            elif value > high:
                value = high
            lanes[unsigned(speed_row + s)] = math.sqrt(value / constant)
            lanes[unsigned(thrust_row + s)] = value
    thrust = R_THRUST * LANES
    for s in range(lane_count(lanes)):
        t0, t1, t2 = _rotor_torque(
            mixer,
            lanes[unsigned(thrust + s)],
            lanes[unsigned(thrust + LANES + s)],
            lanes[unsigned(thrust + 2 * LANES + s)],
            lanes[unsigned(thrust + 3 * LANES + s)],
        )
        lanes[unsigned(applied + s)] = t0
        lanes[unsigned(applied + LANES + s)] = t1
        lanes[unsigned(applied + 2 * LANES + s)] = t2


@jit_inline
def _copy(lanes, rows, out, count) -> None:
    """Rows ``out`` … = rows ``rows`` … (``count`` rows)."""
    for column in range(count * LANES):
        lanes[unsigned(out * LANES + column)] = lanes[unsigned(rows * LANES + column)]


@jit_inline
def _products(lanes, rates, out) -> None:
    """Rows ``out`` = ω₂ω₃, ω₁ω₃, ω₁ω₂ of rows ``rates``."""
    for s in range(lane_count(lanes)):
        w0, w1 = lanes[unsigned(rates * LANES + s)], lanes[unsigned((rates + 1) * LANES + s)]
        w2 = lanes[unsigned((rates + 2) * LANES + s)]
        lanes[unsigned(out * LANES + s)] = w1 * w2
        lanes[unsigned((out + 1) * LANES + s)] = w0 * w2
        lanes[unsigned((out + 2) * LANES + s)] = w0 * w1


@jit_inline
def _add_noise(lanes, rows, noise, out) -> None:
    """Rows ``out`` = rows ``rows`` + held noise rows ``noise`` (three rows)."""
    for column in range(3 * LANES):
        value = (
            lanes[unsigned(rows * LANES + column)]
            + lanes[unsigned((R_HELD + noise) * LANES + column)]
        )
        lanes[unsigned(out * LANES + column)] = value


@jit_inline
def _disturbance(flags, vectors, lanes, attitude, timed, point, stage) -> None:
    """d of the design (DisturbanceModel.__call__ without expressions) into the disturbance
    rows; ``timed[point, stage]`` holds (0.2 sin t, 0.2 sin 2t) and the timed terms at the
    stage's time."""
    out = R_DISTURBANCE * LANES
    if flags[F_PAPER_DISTURBANCE]:
        first, second = timed[point, stage, 0, 0], timed[point, stage, 0, 1]
        for s in range(lane_count(lanes)):
            tilt = (
                lanes[unsigned(attitude * LANES + s)] + lanes[unsigned((attitude + 1) * LANES + s)]
            )
            lanes[unsigned(out + s)] = sin_cos(tilt)[0]
            lanes[unsigned(out + LANES + s)] = sin_cos(0.5 * tilt)[0]
        for s in range(lane_count(lanes)):
            lanes[unsigned(out + s)] = lanes[unsigned(out + s)] + (0.5 + first)
            lanes[unsigned(out + LANES + s)] = lanes[unsigned(out + LANES + s)] + (0.5 + second)
            lanes[unsigned(out + 2 * LANES + s)] = 0.25
    else:
        for column in range(3 * LANES):
            lanes[unsigned(out + column)] = 0.0
    for axis in range(3):
        row = out + axis * LANES
        if flags[F_CONSTANT_DISTURBANCE]:
            constant = vectors[3 * V_CONSTANT_DISTURBANCE + axis]
            for s in range(lane_count(lanes)):
                lanes[unsigned(row + s)] += constant
        for term in range(1, timed.shape[2]):
            value = timed[point, stage, term, axis]
            for s in range(lane_count(lanes)):
                lanes[unsigned(row + s)] = lanes[unsigned(row + s)] + value
        if flags[F_DISPERSED]:
            scale = (R_PER_SAMPLE + 6 + axis) * LANES
            bias = (R_PER_SAMPLE + 9 + axis) * LANES
            for s in range(lane_count(lanes)):
                lanes[unsigned(row + s)] = (
                    lanes[unsigned(scale + s)] * lanes[unsigned(row + s)]
                    + lanes[unsigned(bias + s)]
                )


@jit
def evaluate(flags, scalars, vectors, mixer, timed, point, stage, lanes, record) -> None:
    """ClosedLoopModel.evaluate for every lane: the state in the stage rows, the derivative
    into the derivative rows and, if ``record``, the 38 signal columns (CHANNEL_ORDER) into
    the signal rows.

    Both row blocks are fixed (not arguments): every row of every lane loop is then a
    compile-time constant, so the vectoriser needs no run-time overlap checks, whose cost
    would send a 16-trip loop down its scalar path."""
    source, target = R_STAGE, R_DERIVATIVE
    _disturbance(flags, vectors, lanes, source, timed, point, stage)
    noisy = flags[F_NOISY]
    if noisy:
        _add_noise(lanes, source + 3, H_NOISE + 3, R_MEASURED)
    else:
        _copy(lanes, source + 3, R_MEASURED, 3)
    _products(lanes, source + 3, R_PRODUCTS)
    _products(lanes, R_MEASURED, R_MEASURED_PRODUCTS)
    if flags[F_SAMPLED]:
        _copy(lanes, R_HELD + H_COMMAND, R_COMMAND, 3)
        _copy(lanes, R_HELD + H_OBSERVER_TORQUE, R_APPLIED, 3)
    else:
        if noisy:
            _add_noise(lanes, source, H_NOISE, R_MEASURED_ATTITUDE)
        else:
            _copy(lanes, source, R_MEASURED_ATTITUDE, 3)
        compensation = flags[F_COMPENSATION]
        if compensation == 0:
            _copy(lanes, source + 9, R_CANCELLED, 3)
        elif compensation == 2:
            _copy(lanes, R_DISTURBANCE, R_CANCELLED, 3)
        else:
            for column in range(3 * LANES):
                lanes[unsigned(R_CANCELLED * LANES + column)] = 0.0
        _law_torque(flags, scalars, vectors, lanes)
        _actuate(flags, scalars, vectors, mixer, lanes)
    lag = flags[F_LAG]
    if lag == 2:
        constant = scalars[S_THRUST_CONSTANT]
        speeds, delivered = (source + 12) * LANES, R_DELIVERED * LANES
        for s in range(lane_count(lanes)):
            s0, s1 = lanes[unsigned(speeds + s)], lanes[unsigned(speeds + LANES + s)]
            s2, s3 = (
                lanes[unsigned(speeds + 2 * LANES + s)],
                lanes[unsigned(speeds + 3 * LANES + s)],
            )
            q0, q1, q2 = _rotor_torque(
                mixer, constant * (s0 * s0), constant * (s1 * s1), constant * (s2 * s2),
                constant * (s3 * s3),
            )  # fmt: skip
            lanes[unsigned(delivered + s)] = q0
            lanes[unsigned(delivered + LANES + s)] = q1
            lanes[unsigned(delivered + 2 * LANES + s)] = q2
        for rotor in range(4):
            command_row = (R_HELD + H_SPEED + rotor) * LANES
            state_row, out = (source + 12 + rotor) * LANES, (target + 12 + rotor) * LANES
            for s in range(lane_count(lanes)):
                lanes[unsigned(out + s)] = (
                    lanes[unsigned(command_row + s)] - lanes[unsigned(state_row + s)]
                ) / scalars[S_LAG]
    elif lag == 1:
        _copy(lanes, source + 12, R_DELIVERED, 3)
        for axis in range(3):
            applied_row, state_row = (R_APPLIED + axis) * LANES, (source + 12 + axis) * LANES
            out = (target + 12 + axis) * LANES
            for s in range(lane_count(lanes)):
                lanes[unsigned(out + s)] = (
                    lanes[unsigned(applied_row + s)] - lanes[unsigned(state_row + s)]
                ) / scalars[S_LAG]
    else:
        _copy(lanes, R_APPLIED, R_DELIVERED, 3)
    if flags[F_FULL_KINEMATICS]:
        _euler_rates(lanes, source, source + 3, R_RATES)
    else:
        _copy(lanes, source + 3, R_RATES, 3)
    sampled = flags[F_SAMPLED]
    for axis in range(3):
        plant_coefficient = vectors[3 * V_PLANT_COEFFICIENTS + axis]
        plant_inertia = vectors[3 * V_INERTIA + axis]
        gain1, gain2 = vectors[3 * V_K1 + axis], vectors[3 * V_K2 + axis]
        x, out = (source + axis) * LANES, (target + axis) * LANES
        product = (R_PRODUCTS + axis) * LANES
        measured_product = (R_MEASURED_PRODUCTS + axis) * LANES
        q, d = (R_DELIVERED + axis) * LANES, (R_DISTURBANCE + axis) * LANES
        o, euler = (R_APPLIED + axis) * LANES, (R_RATES + axis) * LANES
        observer_inertia = (R_PER_SAMPLE + axis) * LANES
        observer_coefficient = (R_PER_SAMPLE + 3 + axis) * LANES
        acceleration_row = (R_ACCELERATION + axis) * LANES
        for s in range(lane_count(lanes)):
            acceleration = (
                plant_coefficient * lanes[unsigned(product + s)]
                + lanes[unsigned(q + s)] / plant_inertia
            )
            acceleration = acceleration + lanes[unsigned(d + s)]
            lanes[unsigned(out + s)] = lanes[unsigned(euler + s)]
            lanes[unsigned(out + 3 * LANES + s)] = acceleration
            lanes[unsigned(acceleration_row + s)] = acceleration
        if sampled:
            for s in range(lane_count(lanes)):
                lanes[unsigned(out + 6 * LANES + s)] = 0.0
                lanes[unsigned(out + 9 * LANES + s)] = 0.0
        else:
            measured = (R_MEASURED + axis) * LANES
            for s in range(lane_count(lanes)):
                model = (
                    lanes[unsigned(observer_coefficient + s)]
                    * lanes[unsigned(measured_product + s)]
                )
                model = model + lanes[unsigned(o + s)] / lanes[unsigned(observer_inertia + s)]
                innovation = lanes[unsigned(measured + s)] - lanes[unsigned(x + 6 * LANES + s)]
                estimate = model + gain1 * innovation + lanes[unsigned(x + 9 * LANES + s)]
                lanes[unsigned(out + 6 * LANES + s)] = estimate
                lanes[unsigned(out + 9 * LANES + s)] = gain2 * innovation
        if not record:
            continue
        target_angle = vectors[3 * V_TARGET + axis]
        alpha_odd = vectors[3 * V_ALPHA_ODD + axis]
        signals, command = (R_SIGNALS + axis) * LANES, (R_COMMAND + axis) * LANES
        for s in range(lane_count(lanes)):
            observed = lanes[unsigned(observer_coefficient + s)] * lanes[unsigned(product + s)]
            observed = observed + lanes[unsigned(o + s)] / lanes[unsigned(observer_inertia + s)]
            lanes[unsigned(signals + s)] = lanes[unsigned(x + s)]
            lanes[unsigned(signals + 3 * LANES + s)] = lanes[unsigned(x + 3 * LANES + s)]
            lanes[unsigned(signals + 6 * LANES + s)] = lanes[unsigned(x + 6 * LANES + s)]
            lanes[unsigned(signals + 9 * LANES + s)] = lanes[unsigned(d + s)]
            lanes[unsigned(signals + 12 * LANES + s)] = lanes[unsigned(x + 9 * LANES + s)]
            lanes[unsigned(signals + 15 * LANES + s)] = (
                lanes[unsigned(d + s)] - lanes[unsigned(x + 9 * LANES + s)]
            )
            lanes[unsigned(signals + 18 * LANES + s)] = (
                lanes[unsigned(acceleration_row + s)] - observed
            )
            lanes[unsigned(signals + 21 * LANES + s)] = lanes[unsigned(command + s)]
            lanes[unsigned(signals + 24 * LANES + s)] = lanes[unsigned(q + s)]
            error = alpha_odd * (target_angle - lanes[unsigned(x + s)])
            lanes[unsigned(signals + 27 * LANES + s)] = error - lanes[unsigned(euler + s)]
    if record and flags[F_MIXER]:
        if lag == 2:
            _copy(lanes, source + 12, R_SIGNALS + 30, 4)
        else:
            _copy(lanes, R_HELD + H_SPEED, R_SIGNALS + 30, 4)
        _copy(lanes, R_HELD + H_SATURATED, R_SIGNALS + 34, 4)


@jit
def tick(flags, scalars, vectors, mixer, zoh, timed, point, lanes) -> None:
    """ClosedLoopModel.tick for every lane: law from d̂ₖ, allocation, ZOH observer update."""
    _copy(lanes, R_OBSERVER, R_STATE + 6, 6)
    _add_noise(lanes, R_STATE, H_NOISE, R_MEASURED_ATTITUDE)
    _add_noise(lanes, R_STATE + 3, H_NOISE + 3, R_MEASURED)
    _products(lanes, R_MEASURED, R_MEASURED_PRODUCTS)
    compensation = flags[F_COMPENSATION]
    if compensation == 2:
        _disturbance(flags, vectors, lanes, R_STATE, timed, point, 0)
        _copy(lanes, R_DISTURBANCE, R_CANCELLED, 3)
    elif compensation == 0:
        _copy(lanes, R_OBSERVER + 3, R_CANCELLED, 3)
    else:
        for column in range(3 * LANES):
            lanes[unsigned(R_CANCELLED * LANES + column)] = 0.0
    _law_torque(flags, scalars, vectors, lanes)
    _actuate(flags, scalars, vectors, mixer, lanes)
    _copy(lanes, R_COMMAND, R_HELD + H_COMMAND, 3)
    _copy(lanes, R_APPLIED, R_HELD + H_OBSERVER_TORQUE, 3)
    for axis in range(3):
        measured = (R_MEASURED + axis) * LANES
        measured_product = (R_MEASURED_PRODUCTS + axis) * LANES
        gain1, gain2 = vectors[3 * V_K1 + axis], vectors[3 * V_K2 + axis]
        matrix = 4 * axis
        phi00, phi01, phi10, phi11 = zoh[matrix], zoh[matrix + 1], zoh[matrix + 2], zoh[matrix + 3]
        gamma00, gamma01 = zoh[12 + matrix], zoh[12 + matrix + 1]
        gamma10, gamma11 = zoh[12 + matrix + 2], zoh[12 + matrix + 3]
        rate_row, disturbance_row = (R_OBSERVER + axis) * LANES, (R_OBSERVER + 3 + axis) * LANES
        inertia_row = (R_PER_SAMPLE + axis) * LANES
        coefficient_row = (R_PER_SAMPLE + 3 + axis) * LANES
        applied_row = (R_APPLIED + axis) * LANES
        for s in range(lane_count(lanes)):
            model = lanes[unsigned(coefficient_row + s)] * lanes[unsigned(measured_product + s)]
            model = model + lanes[unsigned(applied_row + s)] / lanes[unsigned(inertia_row + s)]
            forcing_rate = model + gain1 * lanes[unsigned(measured + s)]
            forcing_disturbance = gain2 * lanes[unsigned(measured + s)]
            rate, disturbance = lanes[unsigned(rate_row + s)], lanes[unsigned(disturbance_row + s)]
            lanes[unsigned(rate_row + s)] = (
                phi00 * rate + phi01 * disturbance + gamma00 * forcing_rate
                + gamma01 * forcing_disturbance
            )  # fmt: skip
            lanes[unsigned(disturbance_row + s)] = (
                phi10 * rate + phi11 * disturbance + gamma10 * forcing_rate
                + gamma11 * forcing_disturbance
            )  # fmt: skip
