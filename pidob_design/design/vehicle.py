"""The vehicle of a design: the rigid body of paper eq. 1, its axes and its rotors (``[vehicle]``).

Units are SI: inertia in kg·m², lengths in m, torques in N·m, rotor speeds in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

from pidob_design.design.validation import FieldChecker

__all__ = ["AXES", "CONFIGURATIONS", "RotorData", "Vector3", "Vehicle"]

Vector3 = tuple[float, float, float]
"""One value per axis, in the order roll, pitch, yaw."""

AXES: tuple[str, str, str] = ("roll", "pitch", "yaw")
"""The body axes by name; index 0, 1, 2 of every :data:`Vector3`."""

CONFIGURATIONS: tuple[str, ...] = ("+", "x")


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
