"""The design schema: frozen dataclasses for everything a design file can say.

Units are SI throughout: inertia in kg·m², angles in rad, rates in rad/s, disturbances
(angular accelerations, paper eq. 1) in rad/s², disturbance rates ζ = ḋ (paper eq. 2) in
rad/s³, observer gains k1 in 1/s and k2 in 1/s², controller gains α in 1/s.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, fields
from typing import Any, Literal

from pidob_design.design.expression import SafeExpression

__all__ = [
    "AXES",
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
    "Requirements",
    "RotorData",
    "Simulation",
    "Vector3",
    "Vehicle",
]

Vector3 = tuple[float, float, float]
"""One value per axis, in the order roll, pitch, yaw."""

AXES: tuple[str, str, str] = ("roll", "pitch", "yaw")

ScalingLaw = Literal["linear", "high-gain", "bandwidth"]
SCALING_LAWS: tuple[str, ...] = ("linear", "high-gain", "bandwidth")
CONTROL_LAWS: tuple[str, ...] = ("constant", "switching")
SWITCHING_VARIANTS: tuple[str, ...] = ("sign", "boundary-layer", "saturation")
DISTURBANCE_MODELS: tuple[str, ...] = ("none", "paper")
TERM_KINDS: tuple[str, ...] = ("constant", "step", "ramp", "sinusoid")
KINEMATICS: tuple[str, ...] = ("paper", "full")
CONFIGURATIONS: tuple[str, ...] = ("+", "x")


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
    """

    inertia: Vector3
    arm_length: float | None = None
    configuration: str = "+"
    mass: float | None = None
    rotor: RotorData | None = None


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


@dataclass(frozen=True)
class Noise:
    """Seeded white sensor noise, standard deviation per sample.

    Attributes
    ----------
    gyro : float
        Rate-gyro noise in rad/s.
    attitude : float
        Attitude-measurement noise in rad.
    """

    gyro: float = 0.0
    attitude: float = 0.0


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

    def active(self) -> dict[str, float]:
        """Return the requirements that are set, by name."""
        return {
            item.name: getattr(self, item.name)
            for item in fields(self)
            if getattr(self, item.name) is not None
        }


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
    source: DesignSource | None = field(default=None, compare=False, metadata={"export": False})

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
