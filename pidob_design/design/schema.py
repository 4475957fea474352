"""The design schema: frozen dataclasses for everything a design file can say.

Units are SI throughout: inertia in kg·m², angles in rad, rates in rad/s, disturbances
(angular accelerations, paper eq. 1) in rad/s², disturbance rates ζ = ḋ (paper eq. 2) in
rad/s³, observer gains k1 in 1/s and k2 in 1/s², controller gains α in 1/s.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, Literal

from pidob_design.design.expression import SafeExpression
from pidob_design.design.laws import SCALING_LAWS, scaled_gains
from pidob_design.design.limits import MAX_SAMPLES, MAX_SEED, check_run_size
from pidob_design.design.validation import EPSILON_FLOOR_MESSAGE, FieldChecker, describe_value
from pidob_design.errors import DesignError

__all__ = [
    "AXES",
    "REPORT_SECTIONS",
    "Controller",
    "Design",
    "DesignSource",
    "Disturbance",
    "DisturbanceTerm",
    "Mismatch",
    "MonteCarlo",
    "Noise",
    "Observer",
    "ObserverScaling",
    "ReportOptions",
    "Requirements",
    "RotorData",
    "Simulation",
    "Vector3",
    "Vehicle",
    "gyro_density_conflict",
    "gyro_std_from_density",
    "noise_period",
]

Vector3 = tuple[float, float, float]
"""One value per axis, in the order roll, pitch, yaw."""

AXES: tuple[str, str, str] = ("roll", "pitch", "yaw")

ScalingLaw = Literal["linear", "high-gain", "bandwidth"]
CONTROL_LAWS: tuple[str, ...] = ("constant", "switching")
SWITCHING_VARIANTS: tuple[str, ...] = ("sign", "boundary-layer", "saturation")
DISTURBANCE_MODELS: tuple[str, ...] = ("none", "paper")
TERM_KINDS: tuple[str, ...] = ("constant", "step", "ramp", "sinusoid")
KINEMATICS: tuple[str, ...] = ("paper", "full")
CONFIGURATIONS: tuple[str, ...] = ("+", "x")


def check_design_name(name: Any) -> str:
    """Return ``name`` if it is a non-empty string, else refuse it under ``name``."""
    if not isinstance(name, str) or not name.strip():
        raise DesignError("name", "required but missing or empty")
    return name


def _plain(value: Any) -> Any:
    """Convert dataclasses, tuples and expressions into TOML/JSON-ready values, dropping None."""
    if isinstance(value, SafeExpression):
        return value.text
    if hasattr(value, "__dataclass_fields__"):
        return {
            item.name: _plain(getattr(value, item.name))
            for item in fields(value)
            if getattr(value, item.name) is not None and item.metadata.get("export", True)
        }
    if isinstance(value, tuple | list):
        return [_plain(item) for item in value if item is not None]
    return value


@dataclass(frozen=True)
class RotorData:
    """Rotor aerodynamics used by the mixer (paper Table I).

    Attributes
    ----------
    thrust_coefficient : float
        C_T, dimensionless, in T = C_T ρ_air π R² (Ω R)².
    torque_coefficient : float
        C_M, dimensionless, in M = C_M ρ_air π R² (Ω R)² R.
    radius : float
        Rotor radius R in m.
    air_density : float
        ρ_air in kg/m³ (ISA sea level by default).
    speed_min, speed_max : float or None
        Rotor-speed limits in rad/s; ``None`` means unlimited.
    motor_time_constant : float
        First-order motor lag in s; 0 disables the lag.
    """

    thrust_coefficient: float
    torque_coefficient: float
    radius: float
    air_density: float = 1.225
    speed_min: float = 0.0
    speed_max: float | None = None
    motor_time_constant: float = 0.0

    def __post_init__(self) -> None:
        check = FieldChecker(self, "vehicle.rotor")
        for name in ("thrust_coefficient", "torque_coefficient", "radius", "air_density"):
            check.number(name, positive=True)
        check.number("speed_min", nonnegative=True)
        check.number("speed_max", positive=True, optional=True)
        check.number("motor_time_constant", nonnegative=True)
        if self.speed_max is not None and self.speed_min > self.speed_max:
            check.fail(
                "speed_min", f"speed_min {self.speed_min:g} exceeds speed_max {self.speed_max:g}"
            )


@dataclass(frozen=True)
class Vehicle:
    """The rigid body (paper eq. 1) and its rotors.

    Attributes
    ----------
    inertia : Vector3
        Diagonal of J in kg·m² (the paper prints kg/m², a typo).
    arm_length : float or None
        Distance l from the centre of mass to each rotor hub, in m.
    configuration : {"+", "x"}
        Rotor layout relative to the body axes.
    mass : float or None
        Vehicle mass in kg. The paper gives none; without it the hover rotor speed, and so
        every rotor-speed check, is unavailable.
    rotor : RotorData or None
        Rotor data; ``None`` disables the actuator model.
    max_torque : Vector3 or None
        Largest |τ| per axis the actuators can apply, in N·m. The simulator clips the
        commanded torque to ±max_torque per axis before it reaches the rotors (or the body,
        without a rotor model) and the observer is told the clipped torque; with a rotor model
        the rotor-speed limits clip it further. ``None``: no such limit.
    """

    inertia: Vector3
    arm_length: float | None = None
    configuration: str = "+"
    mass: float | None = None
    rotor: RotorData | None = None
    max_torque: Vector3 | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "vehicle")
        check.vector("inertia", positive=True)
        check.number("arm_length", positive=True, optional=True)
        check.choice("configuration", CONFIGURATIONS)
        check.number("mass", positive=True, optional=True)
        check.instance_of("rotor", RotorData, optional=True)
        check.vector("max_torque", positive=True, optional=True)


@dataclass(frozen=True)
class ObserverScaling:
    """A ρ-scaling law for the observer gains (paper eq. 5 and its alternatives).

    Attributes
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        ``linear``: k1 = ρ k1⁰, k2 = ρ k2⁰ (paper eq. 5); ``high-gain``: k1 = ρ k1⁰,
        k2 = ρ² k2⁰; ``bandwidth``: ω_o = ρ √k2⁰, k1 = 2 ω_o, k2 = ω_o² (Gao 2003).
    rho : float
        Scaling factor ρ > 0, dimensionless.
    k1_base, k2_base : Vector3
        Base gains k1⁰ in 1/s and k2⁰ in 1/s².
    """

    law: str
    rho: float
    k1_base: Vector3
    k2_base: Vector3

    def __post_init__(self) -> None:
        check = FieldChecker(self, "observer.scaling")
        check.choice("law", SCALING_LAWS)
        check.number("rho", positive=True)
        check.vector("k1_base")
        check.vector("k2_base")


@dataclass(frozen=True)
class Observer:
    """The PI disturbance observer (paper eq. 3) with L1 = diag(k1), L2 = diag(k2).

    Attributes
    ----------
    k1 : Vector3
        Proportional gains in 1/s, resolved through ``scaling`` when one is given.
    k2 : Vector3
        Integral gains in 1/s².
    scaling : ObserverScaling or None
        The law the gains came from, if any.
    """

    k1: Vector3
    k2: Vector3
    scaling: ObserverScaling | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "observer")
        check.vector("k1")
        check.vector("k2")
        check.instance_of("scaling", ObserverScaling, optional=True)
        if self.scaling is None:
            return
        law = self.scaling
        derived = scaled_gains(law.law, law.rho, law.k1_base, law.k2_base)
        for name, gains in zip(("k1", "k2"), derived, strict=True):
            given, value = getattr(self, name), [float(item) for item in gains]
            if not all(
                math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                for a, b in zip(given, value, strict=True)
            ):
                check.fail(
                    name,
                    f"{describe_value(list(given))} disagrees with observer.scaling, which gives "
                    f"{describe_value(value)}",
                )


@dataclass(frozen=True)
class Controller:
    """The backstepping attitude law (paper eqs. 8–13 and section IV.B).

    Attributes
    ----------
    alpha : tuple of six floats
        α1 … α6 in 1/s; (α1, α2) act on roll, (α3, α4) on pitch, (α5, α6) on yaw.
    law : {"constant", "switching"}
        ``constant`` uses α2, α4, α6 as given (the paper's simulation); ``switching`` replaces
        them by β/|z2| (the paper's proof).
    beta : Vector3
        Switching gains β in rad/s², used by the switching law.
    switching : {"sign", "boundary-layer", "saturation"}
        Pure sign, sign smoothed by tanh(z2/width), or sat(z2/width).
    boundary_layer : float
        Layer width in rad/s for the smoothed variants.
    """

    alpha: tuple[float, float, float, float, float, float]
    law: str = "constant"
    beta: Vector3 = (1.0, 1.0, 1.0)
    switching: str = "sign"
    boundary_layer: float = 0.0

    def __post_init__(self) -> None:
        check = FieldChecker(self, "controller")
        check.vector("alpha", length=6)
        check.choice("law", CONTROL_LAWS)
        check.vector("beta", positive=True)
        check.choice("switching", SWITCHING_VARIANTS)
        check.number("boundary_layer", nonnegative=True)
        if self.switching != "sign" and self.boundary_layer <= 0:
            check.fail(
                "boundary_layer",
                f'must be positive for switching = "{self.switching}", got {self.boundary_layer:g}',
            )

    def axis_gains(self, axis: int) -> tuple[float, float]:
        """Return (α_odd, α_even) of ``axis`` (0 roll, 1 pitch, 2 yaw), in 1/s."""
        return self.alpha[2 * axis], self.alpha[2 * axis + 1]


@dataclass(frozen=True)
class DisturbanceTerm:
    """One additive disturbance term, per axis, in rad/s².

    Attributes
    ----------
    kind : {"constant", "step", "ramp", "sinusoid"}
        ``constant``: value; ``step``: value for t ≥ start; ``ramp``: value·(t − start) for
        t ≥ start, value in rad/s³; ``sinusoid``: value·sin(frequency·t + phase).
    value : Vector3
        Level (rad/s²), slope (rad/s³) or amplitude (rad/s²).
    start : float
        Onset time in s (step and ramp).
    frequency : Vector3
        Angular frequency in rad/s (sinusoid).
    phase : Vector3
        Phase in rad (sinusoid).
    """

    kind: str
    value: Vector3
    start: float = 0.0
    frequency: Vector3 = (0.0, 0.0, 0.0)
    phase: Vector3 = (0.0, 0.0, 0.0)

    PATH = "disturbance.terms"
    """Key prefix of a term's errors (the loader adds the term's index)."""

    def __post_init__(self) -> None:
        check = FieldChecker(self, self.PATH)
        check.choice("kind", TERM_KINDS)
        check.vector("value")
        check.number("start", nonnegative=True)
        check.vector("frequency", nonnegative=True)
        check.vector("phase")


@dataclass(frozen=True)
class Disturbance:
    """The disturbance d of paper eq. 1: a named model plus terms plus expressions.

    Attributes
    ----------
    model : {"none", "paper"}
        ``paper`` is eq. 15.
    terms : tuple of DisturbanceTerm
        Added to the model.
    expression : tuple of three SafeExpression or None
        Per-axis expressions of t, phi, theta, psi, p, q, r, added to the model.
    rate_bound : Vector3 or None
        Given bound bζ on |ḋ| per axis in rad/s³ (paper assumption 1). ``None`` lets the
        bounds layer estimate it over the envelope below, labelled as an estimate.
    envelope_attitude : float
        Largest |φ|, |θ|, |ψ| in rad over which bζ is estimated.
    envelope_rate : float
        Largest |p|, |q|, |r| in rad/s over which bζ is estimated.
    """

    model: str = "none"
    terms: tuple[DisturbanceTerm, ...] = ()
    expression: tuple[SafeExpression, SafeExpression, SafeExpression] | None = None
    rate_bound: Vector3 | None = None
    envelope_attitude: float = 0.6
    envelope_rate: float = 1.0

    def __post_init__(self) -> None:
        check = FieldChecker(self, "disturbance")
        check.choice("model", DISTURBANCE_MODELS)
        if not isinstance(self.terms, tuple) or not all(
            isinstance(item, DisturbanceTerm) for item in self.terms
        ):
            check.fail("terms", f"expected a tuple of DisturbanceTerm, got {self.terms!r}")
        expression = self.expression
        if expression is not None and (
            not isinstance(expression, tuple)
            or len(expression) != 3
            or not all(isinstance(item, SafeExpression) for item in expression)
        ):
            check.fail("expression", "expected three SafeExpression, one per axis")
        check.vector("rate_bound", nonnegative=True, optional=True)
        check.number("envelope_attitude", positive=True)
        check.number("envelope_rate", positive=True)


@dataclass(frozen=True)
class Mismatch:
    """Observer model error Ĵ = J (I + diag ε) (paper eq. 16).

    Attributes
    ----------
    epsilon : Vector3 or None
        Fixed ε for the single "with mismatch" run; ``None`` draws it from ``interval`` with
        the simulation seed.
    interval : tuple of two floats
        Monte Carlo range of each ε_i, uniform. The paper prints "[0.5, 0.2]", which is not
        an interval; the default U(−0.2, 0.2) is the reading recorded in the report.
    envelope_interval : tuple of two floats
        Wider range for the Monte Carlo envelope study (default ±0.5).
    """

    epsilon: Vector3 | None = None
    interval: tuple[float, float] = (-0.2, 0.2)
    envelope_interval: tuple[float, float] = (-0.5, 0.5)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "mismatch")
        check.vector("epsilon", optional=True)
        check.interval("interval")
        check.interval("envelope_interval")
        for name in ("epsilon", "interval", "envelope_interval"):
            check.above(name, -1.0, EPSILON_FLOOR_MESSAGE)


@dataclass(frozen=True)
class Noise:
    """Seeded white sensor noise, standard deviation per sample.

    The gyro noise may be given as a density D instead (``gyro_density``): the one-sided power
    spectral density of a white sampled sequence of standard deviation σ drawn every h seconds
    is S₁ = 2σ²h (rad/s)²/Hz, flat up to the Nyquist frequency 1/(2h), so D = √S₁ and
    σ = D √(f_s/2) with f_s = 1/h (:func:`gyro_std_from_density`). h is the period at which the
    simulator draws the noise: 1/``simulation.sample_rate``, else ``simulation.step``.

    Attributes
    ----------
    gyro : float
        Rate-gyro noise per sample in rad/s (derived from ``gyro_density`` when only that is
        given).
    attitude : float
        Attitude-measurement noise in rad.
    gyro_density : float or None
        Rate-gyro noise density D in rad/s/√Hz (one-sided), if given.
    """

    gyro: float = 0.0
    attitude: float = 0.0
    gyro_density: float | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation.noise")
        check.number("gyro", nonnegative=True)
        check.number("attitude", nonnegative=True)
        check.number("gyro_density", nonnegative=True, optional=True)


GYRO_DENSITY_TOLERANCE = 1e-3
"""Relative disagreement allowed between ``simulation.noise.gyro`` and ``gyro_density``."""


def noise_period(sample_rate: float | None, step: float) -> float:
    """h in s: the period at which sensor noise is drawn (a tick, else an integration step)."""
    return 1.0 / sample_rate if sample_rate else step


def gyro_std_from_density(density: float, period: float) -> float:
    """σ = D √(f_s/2) = D/√(2h), in rad/s, for a one-sided density D in rad/s/√Hz.

    Parameters
    ----------
    density : float
        D, rad/s/√Hz: the one-sided power spectral density is D² (rad/s)²/Hz.
    period : float
        h, the sample period of the noise in s (f_s = 1/h).

    Examples
    --------
    >>> round(gyro_std_from_density(8.7e-5, 1 / 250.0), 8)
    0.00097268
    """
    return float(density) / math.sqrt(2.0 * float(period))


def gyro_density_conflict(noise: Noise, period: float) -> str | None:
    """Why ``noise.gyro`` and ``noise.gyro_density`` disagree at noise period h, or None."""
    if noise.gyro_density is None:
        return None
    expected = gyro_std_from_density(noise.gyro_density, period)
    if math.isclose(noise.gyro, expected, rel_tol=GYRO_DENSITY_TOLERANCE, abs_tol=0.0):
        return None
    return (
        f"{noise.gyro:g} rad/s disagrees with simulation.noise.gyro_density = "
        f"{noise.gyro_density:g} rad/s/√Hz, which gives σ = D·√(f_s/2) = "
        f"{expected:.6g} rad/s at f_s = {1.0 / period:g} Hz; give one of them"
    )


@dataclass(frozen=True)
class Divergence:
    """When a simulated run counts as diverged (``[simulation.divergence]``).

    Attributes
    ----------
    attitude_limit : float
        Largest |φ| and |θ| of the physical envelope in rad (default π/2, 90°); a run whose
        roll or pitch leaves it has diverged.
    torque_limit : Vector3 or None
        Largest |τ| per axis the vehicle can deliver, in N·m; ``None`` takes it from the rotor
        limits when ``vehicle.rotor.speed_max`` and ``vehicle.arm_length`` are given, and
        otherwise leaves torque unchecked.
    """

    attitude_limit: float = math.pi / 2
    torque_limit: Vector3 | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation.divergence")
        check.number("attitude_limit", positive=True)
        check.vector("torque_limit", positive=True, optional=True)


@dataclass(frozen=True)
class Simulation:
    """The time-domain scenario (paper section IV.C).

    Attributes
    ----------
    duration : float
        Simulated time in s.
    step : float
        Integrator step in s.
    kinematics : {"paper", "full"}
        ``paper``: Euler rates equal body rates (eq. 6); ``full``: ZYX Euler kinematics.
    initial_attitude, initial_rates : Vector3
        (φ, θ, ψ) in rad and their rates in rad/s at t = 0.
    initial_rate_estimate : Vector3
        ω̂(0) in rad/s.
    initial_disturbance_estimate : Vector3
        d̂(0) in rad/s².
    target : Vector3
        Desired attitude (x1ᵈ, x3ᵈ, x5ᵈ) in rad.
    sample_rate : float or None
        Controller and observer rate in Hz with a zero-order hold on τ; ``None`` runs them in
        continuous time.
    noise : Noise
        Sensor noise.
    transient : float
        Time in s after which "late" errors are measured.
    seed : int
        Seed of the noise and of a drawn ε.
    divergence : Divergence
        When a run counts as diverged.
    """

    duration: float = 10.0
    step: float = 1e-3
    kinematics: str = "paper"
    initial_attitude: Vector3 = (0.0, 0.0, 0.0)
    initial_rates: Vector3 = (0.0, 0.0, 0.0)
    initial_rate_estimate: Vector3 = (0.0, 0.0, 0.0)
    initial_disturbance_estimate: Vector3 = (0.0, 0.0, 0.0)
    target: Vector3 = (0.0, 0.0, 0.0)
    sample_rate: float | None = None
    noise: Noise = field(default_factory=Noise)
    transient: float = 5.0
    seed: int = 0
    divergence: Divergence = field(default_factory=Divergence)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation")
        check.number("duration", positive=True)
        check.number("step", positive=True)
        check.choice("kinematics", KINEMATICS)
        for name in (
            "initial_attitude",
            "initial_rates",
            "initial_rate_estimate",
            "initial_disturbance_estimate",
            "target",
        ):
            check.vector(name)
        check.number("sample_rate", positive=True, optional=True)
        check.instance_of("noise", Noise)
        conflict = gyro_density_conflict(self.noise, noise_period(self.sample_rate, self.step))
        if conflict is not None:
            raise DesignError("simulation.noise.gyro", conflict)
        check.number("transient", nonnegative=True)
        check.integer("seed", maximum=MAX_SEED)
        check.instance_of("divergence", Divergence)
        if self.step > self.duration:
            check.fail("step", f"{self.step:g} s exceeds the duration")
        check_run_size(self.duration, self.step, self.sample_rate)
        if self.transient >= self.duration:
            check.fail("transient", f"{self.transient:g} s is not before the end")

    def with_sample_rate(self, sample_rate: float | None) -> Simulation:
        """A copy at ``sample_rate`` (Hz, None: continuous); a gyro noise given as a density
        keeps its density, so its per-sample σ = D √(f_s/2) follows the new rate."""
        noise = self.noise
        if noise.gyro_density is not None:
            period = noise_period(sample_rate, self.step)
            noise = replace(noise, gyro=gyro_std_from_density(noise.gyro_density, period))
        return replace(self, sample_rate=sample_rate, noise=noise)


@dataclass(frozen=True)
class MonteCarlo:
    """Monte Carlo campaign size and seed.

    Attributes
    ----------
    samples : int
        Number of runs.
    seed : int
        Root seed; the same seed gives identical numbers.
    disturbance_scale : tuple of two floats
        Range of the per-axis factor applied to the disturbance model, dimensionless,
        sampled uniformly (default [1, 1]: no dispersion).
    disturbance_bias : tuple of two floats
        Range of a per-axis constant added to the disturbance, rad/s², sampled uniformly
        (default [0, 0]).
    """

    samples: int = 200
    seed: int = 1
    disturbance_scale: tuple[float, float] = (1.0, 1.0)
    disturbance_bias: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "montecarlo")
        check.integer("samples", minimum=1, maximum=MAX_SAMPLES)
        check.integer("seed", maximum=MAX_SEED)
        check.interval("disturbance_scale")
        check.interval("disturbance_bias")


@dataclass(frozen=True)
class Requirements:
    """Pass/fail limits checked by the report; ``None`` means not required.

    Attributes
    ----------
    min_observer_bandwidth : float or None
        Lower limit on the −3 dB bandwidth of d → d̂, rad/s.
    max_ramp_error : float or None
        Upper limit on the steady error per unit ramp slope, k1/k2, in s.
    max_noise_peak_gain : float or None
        Upper limit on the peak gain of rate noise n → d̂, k2/k1, in 1/s.
    min_damping_ratio : float or None
        Lower limit on the observer damping ratio, dimensionless.
    max_observer_settling_time : float or None
        Upper limit on the 2 % settling time of the observer error, s.
    min_separation_ratio : float or None
        Lower limit on observer bandwidth over backstepping bandwidth, dimensionless.
    max_estimation_error_bound : float or None
        Upper limit on the guaranteed bound on |e| = |d − d̂|, rad/s².
    max_attitude_error_bound : float or None
        Upper limit on the guaranteed ultimate bound on the attitude error, rad.
    max_attitude_error : float or None
        Upper limit on the simulated attitude error after the transient, rad.
    max_settling_time : float or None
        Upper limit on the simulated 2 % attitude settling time, s.
    max_peak_torque : float or None
        Upper limit on the simulated peak torque per axis, N·m.
    min_phase_margin : float or None
        Lower limit on the loop's phase margin per axis (broken at the torque input), deg.
    min_gain_margin : float or None
        Lower limit on the loop's gain margin per axis, as python-control's
        ``stability_margins`` gives it (dimensionless; a value below 1 is a gain-reduction
        margin, and the limit then applies to its inverse).
    min_delay_margin : float or None
        Lower limit on the loop's delay margin per axis, s.
    max_sensitivity_peak : float or None
        Upper limit on the sensitivity peak Ms = max |1/(1 + L)| per axis, dimensionless.
    epsilon_interval_stable : tuple of two floats or None
        (low, high) of inertia-model error ε (Ĵ = J(1 + ε), paper eq. 16) that the loop must
        tolerate: the stable ε interval of every axis must cover it.
    """

    min_observer_bandwidth: float | None = None
    max_ramp_error: float | None = None
    max_noise_peak_gain: float | None = None
    min_damping_ratio: float | None = None
    max_observer_settling_time: float | None = None
    min_separation_ratio: float | None = None
    max_estimation_error_bound: float | None = None
    max_attitude_error_bound: float | None = None
    max_attitude_error: float | None = None
    max_settling_time: float | None = None
    max_peak_torque: float | None = None
    min_phase_margin: float | None = None
    min_gain_margin: float | None = None
    min_delay_margin: float | None = None
    max_sensitivity_peak: float | None = None
    epsilon_interval_stable: tuple[float, float] | None = None

    INTERVALS = ("epsilon_interval_stable",)
    """The requirements given as an ε interval (low, high); every other one is a positive
    number."""

    def __post_init__(self) -> None:
        check = FieldChecker(self, "requirements")
        for item in fields(self):
            if item.name in self.INTERVALS:
                check.interval(item.name, optional=True)
                check.above(item.name, -1.0, EPSILON_FLOOR_MESSAGE)
            else:
                check.number(item.name, positive=True, optional=True)

    def active(self) -> dict[str, float | tuple[float, float]]:
        """Return the requirements that are set, by name."""
        return {
            item.name: getattr(self, item.name)
            for item in fields(self)
            if getattr(self, item.name) is not None
        }


REPORT_SECTIONS: Mapping[str, str] = MappingProxyType(
    {
        "audit": "the paper audit",
        "typos": "the readings of the paper's typos",
        "scaling": "the ρ-scaling study (paper eq. 5)",
    }
)
"""The optional report sections that speak of the paper rather than of the design."""


@dataclass(frozen=True)
class ReportOptions:
    """``[report]``: which optional, paper-specific sections the report includes.

    Attributes
    ----------
    sections : tuple of str
        Keys of :data:`REPORT_SECTIONS` to include. The ``paper`` preset lists all three;
        a design of one's own includes none unless it asks (the report's summary names the
        sections left out).
    """

    sections: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check = FieldChecker(self, "report")
        if not isinstance(self.sections, tuple) or not all(
            isinstance(item, str) for item in self.sections
        ):
            check.fail("sections", f"expected a list of names, got {self.sections!r}")
        for item in self.sections:
            if item not in REPORT_SECTIONS:
                known = ", ".join(REPORT_SECTIONS)
                check.fail("sections", f"unknown section {item!r} (choose from {known})")


@dataclass(frozen=True)
class DesignSource:
    """Where a design came from, for the report's provenance section.

    Attributes
    ----------
    origin : str
        File path or ``preset:<name>``.
    text : str
        The file exactly as given.
    sha256 : str
        SHA-256 of ``text`` encoded as UTF-8.
    preset : str or None
        The preset the file builds on.
    overrides : tuple of str
        The ``--set`` overrides applied, in order.
    """

    origin: str
    text: str
    sha256: str
    preset: str | None = None
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Design:
    """A complete, validated design: everything the analysis, bounds and simulation need."""

    name: str
    vehicle: Vehicle
    observer: Observer
    controller: Controller
    description: str = ""
    disturbance: Disturbance = field(default_factory=Disturbance)
    mismatch: Mismatch = field(default_factory=Mismatch)
    simulation: Simulation = field(default_factory=Simulation)
    montecarlo: MonteCarlo = field(default_factory=MonteCarlo)
    requirements: Requirements = field(default_factory=Requirements)
    report: ReportOptions = field(default_factory=ReportOptions)
    source: DesignSource | None = field(default=None, compare=False, metadata={"export": False})

    def __post_init__(self) -> None:
        check_design_name(self.name)
        check = FieldChecker(self, "")
        for name, kind in (
            ("vehicle", Vehicle),
            ("observer", Observer),
            ("controller", Controller),
            ("disturbance", Disturbance),
            ("mismatch", Mismatch),
            ("simulation", Simulation),
            ("montecarlo", MonteCarlo),
            ("requirements", Requirements),
            ("report", ReportOptions),
        ):
            check.instance_of(name, kind)
        if not isinstance(self.description, str):
            check.fail("description", f"expected a string, got {describe_value(self.description)}")
        simulation = self.simulation
        check_run_size(
            simulation.duration, simulation.step, simulation.sample_rate, self.montecarlo.samples
        )

    @property
    def slug(self) -> str:
        """File-system-safe form of the name, used for output folders."""
        slug = re.sub(r"[^A-Za-z0-9._-]+", "-", self.name).strip("-.")
        return slug or "design"

    def to_dict(self) -> dict[str, Any]:
        """Return the resolved design as plain data, the form ``pidob show`` prints."""
        data = _plain(self)
        if self.disturbance.expression is not None:
            data["disturbance"]["expression"] = dict(
                zip(AXES, (item.text for item in self.disturbance.expression), strict=True)
            )
        return data
