"""The closed loop plant + observer + controller + actuators for a batch of samples.

State layout, shape (samples, n), columns:

====== ===================== ==========
0:3    attitude Θ (φ, θ, ψ)  rad
3:6    body rates ω          rad/s
6:9    rate estimate ω̂       rad/s
9:12   disturbance est. d̂    rad/s²
12:16  rotor speeds Ω        rad/s   (motor lag with an actuator model)
12:15  delivered torque τ    N·m     (motor lag without an actuator model)
====== ===================== ==========

In continuous time the observer (eq. 3) is integrated with the plant and the law is
evaluated at every RK4 stage. With a sample rate the controller ticks on step boundaries:
it reads the measurements, computes τₖ from d̂ₖ, and the exact ZOH observer
(:class:`~pidob_design.sim.observer.PIDisturbanceObserver`) advances to d̂ₖ₊₁; columns 6:12 then
hold (ω̂ₖ, d̂ₖ) with zero derivative. Measurement noise is drawn once per tick (or per step in
continuous time) and held.

The observer is fed the torque the allocation delivers after clipping (a known, static map):
the command is first clipped per axis to ±``vehicle.max_torque`` when one is given
(:func:`~pidob_design.sim.actuators.clip_torque`), then, with an actuator model, allocated to
rotor thrusts within the rotor-speed limits; both limits apply when both are given. The motor
lag is not known to the observer and enters its lumped disturbance.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import Design
from pidob_design.sim.actuators import RotorMixer, build_mixer, clip_torque
from pidob_design.sim.controllers import BacksteppingLaw, CompositeController
from pidob_design.sim.disturbances import DisturbanceModel, DisturbanceParameters
from pidob_design.sim.observer import PIDisturbanceObserver
from pidob_design.sim.plant import (
    GIMBAL_STOP_ANGLE,
    body_rates_from_euler_rates,
    euler_rates,
    gyroscopic_coefficients,
    rate_products,
)

__all__ = ["CHANNELS", "STATE_NAMES", "ClosedLoopModel", "HeldInputs"]

Array = NDArray[np.float64]

CHANNELS: dict[str, int] = {
    "attitude": 3,
    "rates": 3,
    "rate_estimate": 3,
    "disturbance": 3,
    "disturbance_estimate": 3,
    "estimation_error": 3,
    "lumped_disturbance": 3,
    "torque_command": 3,
    "torque": 3,
    "rate_tracking_error": 3,
    "rotor_speed": 4,
    "rotor_saturated": 4,
}
"""Recorded signals and their widths; rotor channels exist only with an actuator model."""

STATE_NAMES: tuple[str, ...] = (
    "roll φ",
    "pitch θ",
    "yaw ψ",
    "roll rate p",
    "pitch rate q",
    "yaw rate r",
    "rate estimate p̂",
    "rate estimate q̂",
    "rate estimate r̂",
    "disturbance estimate d̂x",
    "disturbance estimate d̂y",
    "disturbance estimate d̂z",
)
"""Names of the state columns 0:12 (lag states follow: rotor speeds Ω1–Ω4 or torque τ)."""


@dataclass
class HeldInputs:
    """Values held over an integration step (noise) or a controller tick (torque)."""

    attitude_noise: Array | float = 0.0
    rate_noise: Array | float = 0.0
    torque_command: Array | None = None
    observer_torque: Array | None = None
    speed_command: Array | None = None
    saturated: NDArray[np.bool_] | None = None
    disturbance_offset: Array | None = None

    @property
    def noisy(self) -> bool:
        """True when a noise sample is held."""
        return not isinstance(self.attitude_noise, float) or not isinstance(self.rate_noise, float)


class ClosedLoopModel:
    """The closed loop of a design for ``samples`` parallel runs.

    Parameters
    ----------
    design : Design
        The design (vehicle, gains, disturbance, simulation settings).
    compensation : {"composite", "none", "ideal"}
        What the law subtracts: d̂, nothing or the true d.
    epsilon : array_like, shape (samples, 3)
        Observer inertia mismatch, Ĵ = J (I + diag ε) (eq. 16).
    disturbance_parameters : DisturbanceParameters, optional
        Per-sample scale and bias of the disturbance.
    sampled : bool
        Run the controller and observer at ``design.simulation.sample_rate``.
    controller_inertia : array_like, optional
        J_c of the law; default the true J, as in the paper.
    """

    def __init__(
        self,
        design: Design,
        compensation: str,
        epsilon: ArrayLike,
        disturbance_parameters: DisturbanceParameters | None = None,
        sampled: bool = False,
        controller_inertia: ArrayLike | None = None,
    ) -> None:
        self.design = design
        self.compensation = compensation
        self.epsilon = np.atleast_2d(np.asarray(epsilon, dtype=float))
        self.samples = self.epsilon.shape[0]
        self.inertia = np.asarray(design.vehicle.inertia, dtype=float)
        self.observer_inertia = self.inertia * (1.0 + self.epsilon)
        self._plant_coefficients = gyroscopic_coefficients(self.inertia)
        self._observer_coefficients = gyroscopic_coefficients(self.observer_inertia)
        self.k1 = np.asarray(design.observer.k1, dtype=float)
        self.k2 = np.asarray(design.observer.k2, dtype=float)
        self.kinematics = design.simulation.kinematics
        law = BacksteppingLaw.from_design(design)
        if controller_inertia is not None:
            law = replace(law, inertia=tuple(float(value) for value in controller_inertia))
        self.law = law
        self.disturbance = DisturbanceModel(design.disturbance, disturbance_parameters)
        self.sampled = sampled
        mixer, note = build_mixer(design.vehicle)
        self.mixer: RotorMixer | None = mixer
        self.notes: list[str] = [note] if note else []
        limit = design.vehicle.max_torque
        self.max_torque: Array | None = None if limit is None else np.asarray(limit, dtype=float)
        lag = design.vehicle.rotor.motor_time_constant if design.vehicle.rotor else 0.0
        self.lag = float(lag)
        if self.lag > 0 and mixer is None:
            self.lag_mode: str | None = "torque"
            self.notes.append(
                f"motor lag {self.lag:g} s applied to the torque directly (no actuator model)"
            )
        else:
            self.lag_mode = "rotor" if self.lag > 0 else None
        self.width = 12 + {None: 0, "torque": 3, "rotor": 4}[self.lag_mode]
        self.controller: CompositeController | None = None
        if sampled:
            observer = PIDisturbanceObserver(
                self.k1,
                self.k2,
                self.observer_inertia,
                design.simulation.initial_rate_estimate,
                design.simulation.initial_disturbance_estimate,
            )
            limited = mixer is not None or self.max_torque is not None
            allocate = self.delivered_torque if limited else None
            self.controller = CompositeController(law, observer, compensation, allocate)

    def actuate(self, command: Array) -> tuple[Array, Array | None, NDArray[np.bool_] | None]:
        """Return (delivered torque, rotor-speed command, rotor saturated) for a torque command.

        The command (N·m) is clipped to ±``max_torque`` per axis when the vehicle has one, then
        allocated by the mixer when there is one; the rotor outputs are ``None`` without it.
        """
        if self.max_torque is not None:
            command = clip_torque(command, self.max_torque)
        if self.mixer is None:
            return command, None, None
        allocation = self.mixer.allocate(command)
        return allocation.torque, allocation.speed, allocation.saturated

    def delivered_torque(self, command: Array) -> Array:
        """The torque in N·m the actuators deliver for ``command`` (:meth:`actuate`)."""
        return self.actuate(command)[0]

    @property
    def channels(self) -> dict[str, int]:
        """Recorded channels for this loop."""
        if self.mixer is None:
            return {k: v for k, v in CHANNELS.items() if not k.startswith("rotor")}
        return dict(CHANNELS)

    @property
    def state_names(self) -> list[str]:
        """Name of every state column."""
        extra = {
            None: [],
            "torque": ["delivered torque τx", "delivered torque τy", "delivered torque τz"],
            "rotor": [f"rotor speed Ω{index}" for index in range(1, 5)],
        }[self.lag_mode]
        return [*STATE_NAMES, *extra]

    @property
    def column_axes(self) -> list[int]:
        """Axis (0, 1, 2; −1 for rotors) of each state column, for divergence reports."""
        extra = {None: [], "torque": [0, 1, 2], "rotor": [-1, -1, -1, -1]}[self.lag_mode]
        return [0, 1, 2] * 4 + extra

    def initial_state(self) -> Array:
        """Return the state at t = 0, shape (samples, n).

        ``design.simulation.initial_rates`` are Euler rates; with ``full`` kinematics they are
        mapped to body rates through ω = M(Θ) Θ̇. The array is Fortran-ordered, so that each
        column block (Θ, ω, …) is contiguous: elementwise numpy on such blocks runs several
        times faster than on strided (samples, 3) slices of a C-ordered array.
        """
        simulation = self.design.simulation
        attitude = np.asarray(simulation.initial_attitude, dtype=float)
        rates = body_rates_from_euler_rates(attitude, simulation.initial_rates, self.kinematics)
        state = np.zeros((self.samples, self.width), order="F")
        state[:, 0:3] = attitude
        state[:, 3:6] = rates
        state[:, 6:9] = simulation.initial_rate_estimate
        state[:, 9:12] = simulation.initial_disturbance_estimate
        if self.lag_mode == "rotor":
            state[:, 12:16] = self.mixer.hover_speed
        return state

    def tick(self, t: float, state: Array, held: HeldInputs) -> None:
        """Run one controller tick at time ``t`` (sampled loops): update ``held`` and ``state``."""
        controller = self.controller
        state[:, 6:9] = controller.observer.rate_estimate
        state[:, 9:12] = controller.observer.disturbance_estimate
        measured_attitude = state[:, 0:3] + held.attitude_noise
        measured_rates = state[:, 3:6] + held.rate_noise
        true = None
        if self.compensation == "ideal":
            true = self.disturbance(t, state[:, 0:3], state[:, 3:6])
        period = 1.0 / self.design.simulation.sample_rate
        command = controller.update(measured_rates, measured_attitude, period, true)
        held.torque_command = command
        held.observer_torque, held.speed_command, held.saturated = self.actuate(command)

    def evaluate(
        self, t: float, state: Array, held: HeldInputs, signals: bool = False
    ) -> tuple[Array, dict[str, Array] | None]:
        """Return the state derivative and, if asked, the recorded signals at (t, state)."""
        attitude, rates = state[:, 0:3], state[:, 3:6]
        rate_estimate, estimate = state[:, 6:9], state[:, 9:12]
        disturbance = self.disturbance(t, attitude, rates)
        if held.disturbance_offset is not None:
            disturbance = disturbance + held.disturbance_offset
        products = rate_products(rates)
        noisy = held.noisy
        measured_rates = rates + held.rate_noise if noisy else rates
        measured_products = rate_products(measured_rates) if noisy else products
        if self.sampled:
            command, observer_torque = held.torque_command, held.observer_torque
            speed_command, saturated = held.speed_command, held.saturated
        else:
            measured_attitude = attitude + held.attitude_noise if noisy else attitude
            if self.compensation == "composite":
                compensated = estimate
            elif self.compensation == "ideal":
                compensated = disturbance
            else:
                compensated = 0.0
            command = self.law.torque(
                measured_attitude, measured_rates, compensated, measured_products
            )
            observer_torque, speed_command, saturated = self.actuate(command)
        derivative = np.empty_like(state)
        speeds = speed_command
        if self.lag_mode == "rotor":
            speeds = state[:, 12:16]
            torque = self.mixer.torque_from_speeds(speeds)
            derivative[:, 12:16] = (speed_command - speeds) / self.lag
        elif self.lag_mode == "torque":
            torque = state[:, 12:15]
            derivative[:, 12:15] = (observer_torque - torque) / self.lag
        else:
            torque = observer_torque
        acceleration = self._plant_coefficients * products + torque / self.inertia + disturbance
        if self.kinematics == "paper":
            derivative[:, 0:3] = rates
        else:
            derivative[:, 0:3] = euler_rates(attitude, rates, self.kinematics)
        derivative[:, 3:6] = acceleration
        if self.sampled:
            derivative[:, 6:12] = 0.0
            model = None
        else:
            model = (
                self._observer_coefficients * measured_products
                + observer_torque / self.observer_inertia
            )
            innovation = measured_rates - rate_estimate
            derivative[:, 6:9] = model + self.k1 * innovation + estimate
            derivative[:, 9:12] = self.k2 * innovation
        if not signals:
            return derivative, None
        model = self._observer_coefficients * products + observer_torque / self.observer_inertia
        recorded = {
            "attitude": attitude,
            "rates": rates,
            "rate_estimate": rate_estimate,
            "disturbance": disturbance,
            "disturbance_estimate": estimate,
            "estimation_error": disturbance - estimate,
            "lumped_disturbance": acceleration - model,
            "torque_command": command,
            "torque": torque,
            "rate_tracking_error": self.law.tracking_errors(attitude, rates)[1],
        }
        if self.mixer is not None:
            recorded["rotor_speed"] = speeds
            recorded["rotor_saturated"] = saturated.astype(float)
        return derivative, recorded

    def gimbal_stop(self, state: Array) -> NDArray[np.bool_] | None:
        """Per-column mask flagging |θ| ≥ the gimbal stop angle (``full`` kinematics only)."""
        if self.kinematics != "full":
            return None
        mask = np.zeros(state.shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            mask[:, 1] = np.abs(state[:, 1]) >= GIMBAL_STOP_ANGLE
        return mask

    def ode_function(self, held: HeldInputs | None = None):
        """Return f(t, x) for ONE sample with a flat state, for scipy/python-control.

        Valid in continuous time without noise (the held inputs stay at their defaults).
        """
        if self.sampled:
            raise ValueError("ode_function models the continuous-time loop only")
        held = held or HeldInputs()

        def derivative(t: float, x: Array) -> Array:
            return self.evaluate(t, np.asarray(x, dtype=float).reshape(1, -1), held)[0][0]

        return derivative
