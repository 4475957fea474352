"""Fly the design's discrete controller in rotorpy's ``Multirotor``, an independent 6-DoF plant.

The toolbox verifies its controller on its own model (paper eq. 1 with Euler rates equal to
body rates, or ZYX kinematics). :func:`fly` embeds the same controller object the toolbox
simulates (:class:`~pidob_design.sim.controllers.CompositeController`: backstepping law of
eqs. 8–13 and the ZOH PI observer of eq. 3) in a simulator written elsewhere, which models what
the toolbox does not: quaternion attitude kinematics, translational motion with gravity, rotor
speeds with first-order motors, rotorpy's allocation and, unless turned off, frame drag, rotor
drag, induced inflow and translational lift (:mod:`~pidob_design.sim.rotorpy_vehicle`).

Each control tick of period T:

1. read the attitude (ZYX Euler angles of rotorpy's quaternion, toolbox frames) and body rates,
   plus the design's seeded sensor noise (``default_rng(simulation.seed)``, six draws per tick,
   attitude then gyro, as the toolbox's sampled loop);
2. the controller returns τₖ and advances its observer over T;
3. the collective thrust holds altitude: T_c = m (g + ω_z² (z₀ − z) − 2 ζ_z ω_z ż) / (cos φ cos θ),
   ω_z = :data:`ALTITUDE_NATURAL_FREQUENCY`, ζ_z = :data:`ALTITUDE_DAMPING`, the tilt factor
   floored at :data:`MIN_TILT_FACTOR`;
4. rotorpy (``cmd_ctbm``: collective thrust and body moments) allocates, clips rotor speeds,
   and integrates its model over T with the design's disturbance as the body torque J d.

The metrics are those of ``pidob simulate`` (:mod:`~pidob_design.sim.metrics`), computed at the
tick instants; the torque is the one rotorpy's rotor speeds deliver. A flight stops, and its
metrics are void, when a state turns non-finite, a body rate passes :data:`MAX_BODY_RATE` or the
vehicle tips past 90° (it can no longer hold altitude).
"""

from __future__ import annotations

import math
import time as wall_clock
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design
from pidob_design.display import html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.serialisation import to_jsonable
from pidob_design.sim.actuators import build_mixer, clip_torque
from pidob_design.sim.controllers import BacksteppingLaw, CompositeController
from pidob_design.sim.disturbances import DisturbanceModel
from pidob_design.sim.engine import resolve_epsilon
from pidob_design.sim.metrics import SUMMARY_METRICS, MetricAccumulator, Metrics, settling_band
from pidob_design.sim.observer import PIDisturbanceObserver
from pidob_design.sim.plant import body_rates_from_euler_rates
from pidob_design.sim.results import read_only
from pidob_design.sim.rotorpy_vehicle import (
    FRAME_FLIP,
    FlightVehicle,
    disturbed_multirotor_class,
    flight_vehicle,
    require_rotorpy,
    rotorpy_quaternion,
    rotorpy_version,
    toolbox_attitude,
)

__all__ = [
    "ALTITUDE_DAMPING",
    "ALTITUDE_NATURAL_FREQUENCY",
    "COMPARED_METRICS",
    "DEFAULT_FLIGHT_RATE",
    "FLIGHT_CONTROLLERS",
    "MAX_BODY_RATE",
    "MIN_TILT_FACTOR",
    "FlightController",
    "FlightResult",
    "design_controller",
    "flight_rate",
    "fly",
    "uncompensated_inputs",
]

Array = NDArray[np.float64]

DEFAULT_FLIGHT_RATE = 250.0
"""Controller rate in Hz flown when the design runs its controller in continuous time (a
common attitude-loop rate; rotorpy then takes one RK45 step per tick)."""
ALTITUDE_NATURAL_FREQUENCY = 2.0
"""ω_z in rad/s of the altitude-holding thrust loop."""
ALTITUDE_DAMPING = 1.0
"""ζ_z of the altitude-holding thrust loop."""
MIN_TILT_FACTOR = 0.2
"""Floor of cos φ cos θ in the thrust's tilt compensation."""
MAX_BODY_RATE = 1e3
"""Body rate in rad/s beyond which a flight counts as diverged."""
FLIGHT_CONTROLLERS: tuple[str, ...] = ("composite", "none")
"""Compensations a flight offers: the observer estimate, or none (the baseline)."""
COMPARED_METRICS: tuple[str, ...] = SUMMARY_METRICS
"""Per-axis metrics set side by side with the toolbox's run: a run's summary metrics."""
_OBSERVER_STATE = ("initial_rate_estimate", "initial_disturbance_estimate")
"""The simulation settings that only the observer reads."""


def uncompensated_inputs(design: Design) -> dict[str, Any]:
    """What a flight of ``design`` without compensation reads, as plain data.

    Without compensation the observer still runs beside the controller, but nothing it
    estimates reaches the torque (:meth:`~pidob_design.sim.controllers.CompositeController.update`
    adds no estimate), so every state, torque and attitude metric of the flight is a function
    of the vehicle, the controller, the disturbance and the simulation settings less the
    observer's initial estimates. The observer's gains, its inertia-model error ε and the rest
    of the design do not enter them: two designs with equal inputs fly the same baseline, and
    only the traces and metrics of the estimate tell their flights apart.

    Returns
    -------
    dict
        ``vehicle``, ``controller``, ``disturbance`` and ``simulation`` of ``design.to_dict()``.
    """
    data = to_jsonable(design.to_dict())
    inputs = {key: data[key] for key in ("vehicle", "controller", "disturbance", "simulation")}
    inputs["simulation"] = {
        key: value for key, value in inputs["simulation"].items() if key not in _OBSERVER_STATE
    }
    return inputs


class FlightController(Protocol):
    """What :func:`fly` embeds: one call per tick, returning the torque in N·m (toolbox axes)."""

    def update(self, measured_rates: ArrayLike, measured_attitude: ArrayLike, dt: float) -> Array:
        """Return τₖ for the measured body rates (rad/s) and attitude (rad); advance by dt (s)."""
        ...


def design_controller(
    design: Design, compensation: str = "composite", epsilon: ArrayLike | None = None
) -> CompositeController:
    """The design's discrete controller, built as the toolbox's sampled loop builds it.

    The observer's inertia model is Ĵ = J (1 + ε) (nominal for ``epsilon`` None), with the
    design's initial estimates; the observer is told the torque the toolbox's actuator model
    delivers: the command clipped to ±``vehicle.max_torque`` when given, then the rotor-speed
    clipping of the mixer when the design has one
    (:meth:`pidob_design.sim.closedloop.ClosedLoopModel.actuate`).
    """
    law = BacksteppingLaw.from_design(design)
    simulation = design.simulation
    mismatch = np.zeros(3) if epsilon is None else np.asarray(epsilon, dtype=float)
    observer = PIDisturbanceObserver(
        design.observer.k1,
        design.observer.k2,
        tuple(float(value) for value in np.asarray(law.inertia) * (1.0 + mismatch)),
        simulation.initial_rate_estimate,
        simulation.initial_disturbance_estimate,
    )
    mixer, _ = build_mixer(design.vehicle)
    limit = design.vehicle.max_torque

    def delivered(command: Array) -> Array:
        if limit is not None:
            command = clip_torque(command, limit)
        return command if mixer is None else mixer.delivered_torque(command)

    allocate = None if mixer is None and limit is None else delivered
    return CompositeController(law, observer, compensation, allocate)


@dataclass(frozen=True)
class FlightResult:
    """One flight in rotorpy: traces at the ticks, metrics and what was assumed.

    Attributes
    ----------
    design_name, controller : str
        Design and compensation ("composite", "none", or "custom" for a given controller).
    sample_rate : float
        Controller rate flown, Hz.
    sample_rate_source : {"design", "default", "given"}
        Where the rate came from.
    rotorpy_version : str
    vehicle : FlightVehicle
        The converted vehicle.
    time : ndarray, shape (points,)
        Tick instants in s.
    attitude, rates : ndarray, shape (points, 3)
        ZYX Euler angles in rad and body rates in rad/s (toolbox axes).
    torque_command, torque : ndarray, shape (points, 3)
        Torque commanded to rotorpy (the controller's, clipped to ±``vehicle.max_torque`` when
        given), and the torque rotorpy's rotor speeds deliver, N·m (toolbox axes).
    disturbance : ndarray, shape (points, 3)
        d at the ticks, rad/s².
    disturbance_estimate : ndarray, shape (points, 3)
        d̂ₖ used at each tick, rad/s² (NaN for a controller without an observer).
    rotor_speed : ndarray, shape (points, 4)
        rad/s.
    position, velocity : ndarray, shape (points, 3)
        rotorpy's world frame (z up), m and m/s.
    metrics : Metrics
        The metrics of ``pidob simulate``.
    diverged : bool
    diverged_at : float or None
    divergence_reason : str or None
    notes : tuple of str
    elapsed : float
        Wall time of the flight in s; printed by ``pidob fly`` but left out of ``to_dict`` so
        that results are reproducible.
    """

    design_name: str
    controller: str
    sample_rate: float
    sample_rate_source: str
    rotorpy_version: str
    vehicle: FlightVehicle
    time: Array
    attitude: Array
    rates: Array
    torque_command: Array
    torque: Array
    disturbance: Array
    disturbance_estimate: Array
    rotor_speed: Array
    position: Array
    velocity: Array
    metrics: Metrics
    diverged: bool = False
    diverged_at: float | None = None
    divergence_reason: str | None = None
    notes: tuple[str, ...] = field(default=())
    elapsed: float = 0.0
    epsilon: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """Metrics and flight description, JSON-ready (metrics keyed like ``pidob simulate``)."""
        return to_jsonable(
            {
                "design": self.design_name,
                "controller": self.controller,
                "simulator": f"rotorpy {self.rotorpy_version} Multirotor",
                "sample_rate": float(self.sample_rate),
                "sample_rate_source": self.sample_rate_source,
                "epsilon": list(self.epsilon),
                "duration": float(self.time[-1]),
                "vehicle": self.vehicle,
                "diverged": self.diverged,
                "diverged_at": self.diverged_at,
                "divergence_reason": self.divergence_reason,
                "attitude_at_end": self.attitude[-1],
                "position_at_end": self.position[-1],
                **self.metrics.to_dict(),
                "notes": self.notes,
            }
        )

    def trace_table(self) -> tuple[list[str], Array]:
        """Return (column names, values) of every trace, time first."""
        names = ["time"]
        columns = [self.time[:, None]]
        for name in (
            "attitude",
            "rates",
            "torque_command",
            "torque",
            "disturbance",
            "disturbance_estimate",
        ):
            names += [f"{name}_{axis}" for axis in AXES]
            columns.append(getattr(self, name))
        names += [f"rotor_speed_{index}" for index in range(1, 5)]
        columns.append(self.rotor_speed)
        for name in ("position", "velocity"):
            names += [f"{name}_{axis}" for axis in ("x", "y", "z")]
            columns.append(getattr(self, name))
        return names, np.hstack(columns)

    def _repr_html_(self) -> str:
        rows = self.metrics.summary_rows(COMPARED_METRICS)
        status = (
            f"diverged at t = {self.diverged_at:.3f} s: {self.divergence_reason}"
            if self.diverged
            else "no divergence"
        )
        title = (
            f"{self.design_name} flown in rotorpy {self.rotorpy_version}, controller "
            f"{self.controller} at {self.sample_rate:g} Hz, {status}"
        )
        return html_block(title, html_table(["metric", *AXES], rows), notes=self.notes)


def flight_rate(design: Design, sample_rate: float | None = None) -> tuple[float, str]:
    """The controller rate a flight of ``design`` flies (Hz), and where it comes from.

    ``sample_rate`` when given ("given"), else the design's (``simulation.sample_rate``,
    "design"), else :data:`DEFAULT_FLIGHT_RATE` ("default").

    Raises
    ------
    UsageError
        If ``sample_rate`` is not a positive number.
    """
    if sample_rate is not None:
        if not (math.isfinite(sample_rate) and sample_rate > 0):
            raise UsageError(f"sample_rate: must be a positive number of Hz, got {sample_rate!r}")
        return float(sample_rate), "given"
    if design.simulation.sample_rate is not None:
        return float(design.simulation.sample_rate), "design"
    return DEFAULT_FLIGHT_RATE, "default"


def _collective_thrust(vehicle: FlightVehicle, gravity: float, state: dict[str, Array]) -> float:
    """Altitude-holding collective thrust in N (module docstring, step 3)."""
    x, y = state["q"][0], state["q"][1]
    tilt = 1.0 - 2.0 * (x * x + y * y)  # cos φ cos θ: world z of the body z axis
    wanted = (
        gravity
        - ALTITUDE_NATURAL_FREQUENCY**2 * state["x"][2]
        - 2.0 * ALTITUDE_DAMPING * ALTITUDE_NATURAL_FREQUENCY * state["v"][2]
    )
    return max(0.0, vehicle.mass * wanted / max(tilt, MIN_TILT_FACTOR))


def _divergence(state: dict[str, Array]) -> str | None:
    values = np.concatenate([state[key] for key in ("x", "v", "q", "w", "rotor_speeds")])
    if not np.all(np.isfinite(values)):
        return "a state became non-finite"
    if np.max(np.abs(state["w"])) > MAX_BODY_RATE:
        return f"a body rate exceeded {MAX_BODY_RATE:g} rad/s"
    x, y = state["q"][0], state["q"][1]
    if 1.0 - 2.0 * (x * x + y * y) <= 0.0:
        return "the vehicle tipped past 90° and can no longer hold altitude"
    return None


def _void(metrics: Metrics) -> Metrics:
    """The metrics of a diverged flight: every per-axis value NaN."""
    values = {
        name: np.full(3, np.nan) for name in Metrics.PER_AXIS if getattr(metrics, name) is not None
    }
    return replace(metrics, **values, peak_rotor_speed=np.full(4, np.nan))


def fly(
    design: Design,
    controller: str = "composite",
    *,
    sample_rate: float | None = None,
    aerodynamics: bool = True,
    baseline: bool = True,
    flight_controller: FlightController | None = None,
    epsilon: ArrayLike | None = None,
    baseline_flyer: Callable[..., FlightResult] | None = None,
) -> FlightResult:
    """Fly the design's discrete controller in rotorpy's Multirotor.

    Parameters
    ----------
    design : Design
        Needs rotor data and an arm length; set-point, initial attitude and rates, disturbance,
        noise, duration and transient come from ``design.simulation`` and ``design.disturbance``.
    controller : {"composite", "none"}
        Compensation of the design's controller (ignored with ``flight_controller``).
    sample_rate : float, optional
        Controller rate in Hz; default the design's, else :data:`DEFAULT_FLIGHT_RATE`.
    aerodynamics : bool
        Fly with rotorpy's aerodynamic model (Hummingbird coefficients) or without.
    baseline : bool
        Also fly the no-compensation baseline and fill ``metrics.improvement``.
    flight_controller : FlightController, optional
        Any object with the embedding interface, flown instead of the design's controller.
    epsilon : None, "design", float or array_like of 3
        Inertia-model error of the design's observer, Ĵ = J (1 + ε), as in ``simulate``:
        default 0 (nominal); ``"design"`` is the design's mismatch run ε.
        The commanded torque is clipped to ±``vehicle.max_torque`` before rotorpy allocates
        it, as in the toolbox's simulator.
    baseline_flyer : callable, optional
        Flies the baseline, called as this function is (controller ``"none"``,
        ``baseline=False``); default this function. Only the baseline's late attitude error is
        read, which depends on :func:`uncompensated_inputs` alone (the report passes one that
        reads a baseline flown before from its disk cache).

    Returns
    -------
    FlightResult

    Raises
    ------
    RotorpyUnavailableError
        When rotorpy is not installed.
    """
    multirotor = require_rotorpy()
    if flight_controller is None and controller not in FLIGHT_CONTROLLERS:
        allowed = ", ".join(FLIGHT_CONTROLLERS)
        raise UsageError(f"controller: expected one of {allowed}, got {controller!r}")
    rate, rate_source = flight_rate(design, sample_rate)
    mismatch = resolve_epsilon(design, epsilon)
    vehicle = flight_vehicle(design, aerodynamics=aerodynamics)
    simulation = design.simulation
    period = 1.0 / rate
    ticks = max(1, round(simulation.duration * rate))
    attitude0 = np.asarray(simulation.initial_attitude, dtype=float)
    rates0 = body_rates_from_euler_rates(attitude0, simulation.initial_rates, simulation.kinematics)
    state = {
        "x": np.zeros(3),
        "v": np.zeros(3),
        "q": rotorpy_quaternion(attitude0),
        "w": FRAME_FLIP * rates0,
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, vehicle.hover_speed),
    }
    plant = disturbed_multirotor_class(multirotor.Multirotor)(
        vehicle.quad_params(),
        initial_state=state,
        control_abstraction="cmd_ctbm",
        aero=aerodynamics,
        integrator_kwargs={"method": "RK45", "first_step": period},
    )
    disturbance = DisturbanceModel(design.disturbance)
    plant.disturbance = disturbance
    embedded = flight_controller
    label = "custom"
    if embedded is None:
        embedded = design_controller(design, controller, mismatch)
        label = controller
    observer = getattr(embedded, "observer", None)
    noise = simulation.noise
    generator = np.random.default_rng(simulation.seed)
    noise_scale = np.array([noise.attitude] * 3 + [noise.gyro] * 3)
    noisy = bool(noise_scale.any())
    law = BacksteppingLaw.from_design(design)
    moment_rows = plant.f_to_TM[1:]
    records: dict[str, list[Array]] = {
        name: []
        for name in (
            "attitude",
            "rates",
            "command",
            "torque",
            "disturbance",
            "estimate",
            "speed",
            "saturated",
            "position",
            "velocity",
        )
    }
    torque_limit = design.vehicle.max_torque
    reason = None
    applied = np.zeros(3)
    saturated = np.zeros(4)
    started = wall_clock.perf_counter()
    for tick in range(ticks + 1):
        t = tick * period
        attitude = toolbox_attitude(state["q"])
        rates = FRAME_FLIP * state["w"]
        estimate = np.full(3, np.nan) if observer is None else observer.disturbance_estimate
        records["estimate"].append(np.array(estimate, dtype=float).reshape(3))
        if tick < ticks and reason is None:
            measured_attitude, measured_rates = attitude, rates
            if noisy:
                draw = generator.standard_normal(6) * noise_scale
                measured_attitude, measured_rates = attitude + draw[:3], rates + draw[3:]
            command = np.asarray(
                embedded.update(measured_rates, measured_attitude, period), dtype=float
            )
            applied = command if torque_limit is None else clip_torque(command, torque_limit)
            control = {
                "cmd_thrust": _collective_thrust(vehicle, plant.g, state),
                "cmd_moment": FRAME_FLIP * applied,
            }
            wanted = plant.get_cmd_motor_speeds(state, control)
            saturated = ((wanted < vehicle.speed_min) | (wanted > vehicle.speed_max)).astype(float)
        speeds = state["rotor_speeds"]
        records["attitude"].append(attitude)
        records["rates"].append(rates)
        records["command"].append(applied)
        records["torque"].append(FRAME_FLIP * (moment_rows @ (vehicle.thrust_constant * speeds**2)))
        records["disturbance"].append(disturbance(t, attitude[None], rates[None])[0])
        records["speed"].append(speeds.copy())
        records["saturated"].append(saturated)
        records["position"].append(state["x"].copy())
        records["velocity"].append(state["v"].copy())
        if tick == ticks or reason is not None:
            break
        plant.time_offset = t
        state = plant.step(state, control, period)
        reason = _divergence(state)
        if reason is not None:
            state = {
                key: np.where(np.isfinite(value), value, np.nan) for key, value in state.items()
            }
    elapsed = wall_clock.perf_counter() - started
    arrays = {name: np.array(values, dtype=float) for name, values in records.items()}
    points = arrays["attitude"].shape[0]
    times = np.arange(points) * period
    target = np.asarray(simulation.target, dtype=float)
    accumulator = MetricAccumulator(
        1,
        settling_band(target - attitude0),
        simulation.transient,
        simulation.transient,
        period,
        True,
    )
    accumulator.update(
        times,
        (target - arrays["attitude"])[None],
        arrays["torque"][None],
        (arrays["disturbance"] - arrays["estimate"])[None],
        np.array(
            [
                law.tracking_errors(a, w)[1]
                for a, w in zip(arrays["attitude"], arrays["rates"], strict=True)
            ]
        )[None],
        arrays["speed"][None],
        arrays["saturated"][None],
    )
    metrics = accumulator.result().sample(0)
    diverged = reason is not None
    if diverged:
        metrics = _void(metrics)
    notes = vehicle.assumptions()
    if rate_source == "default":
        notes.insert(
            0,
            f"the design runs its controller in continuous time: flown at {rate:g} Hz",
        )
    if abs(ticks * period - simulation.duration) > 1e-9:
        notes.append(f"flight length rounded to {ticks * period:g} s (whole controller periods)")
    if baseline and label != "none" and not diverged:
        reference = (baseline_flyer or fly)(
            design, "none", sample_rate=rate, aerodynamics=aerodynamics, baseline=False,
            epsilon=mismatch,
        )  # fmt: skip
        metrics = metrics.with_baseline(reference.metrics.max_error_after_transient)
    return FlightResult(
        design_name=design.name,
        controller=label,
        sample_rate=rate,
        sample_rate_source=rate_source,
        rotorpy_version=rotorpy_version(),
        vehicle=vehicle,
        time=read_only(times),
        attitude=read_only(arrays["attitude"]),
        rates=read_only(arrays["rates"]),
        torque_command=read_only(arrays["command"]),
        torque=read_only(arrays["torque"]),
        disturbance=read_only(arrays["disturbance"]),
        disturbance_estimate=read_only(arrays["estimate"]),
        rotor_speed=read_only(arrays["speed"]),
        position=read_only(arrays["position"]),
        velocity=read_only(arrays["velocity"]),
        metrics=metrics,
        diverged=diverged,
        diverged_at=float(times[-1]) if diverged else None,
        divergence_reason=reason,
        notes=tuple(notes),
        elapsed=elapsed,
        epsilon=tuple(float(value) for value in mismatch),
    )
