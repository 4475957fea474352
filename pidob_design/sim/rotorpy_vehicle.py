"""The design's vehicle as a rotorpy ``Multirotor``: parameters, frames and the disturbance.

rotorpy is an optional extra (``pip install 'pidob-design[rotorpy]'``), imported only when a
flight is built (:func:`require_rotorpy`).

Frames
------
The toolbox's body axes are x forward, y right, z down (FRD, :mod:`~pidob_design.sim.actuators`);
rotorpy's are x forward, y left, z up (FLU) in a z-up world. The two differ by a half turn about
x, F = diag(1, −1, −1), so body rates, torques and rotor positions map component-wise through
F, and the attitude through R_toolbox = F R_rotorpy F: roll is the same, pitch and yaw change
sign. The Euler angles the controller reads are ZYX (yaw–pitch–roll) angles of R_toolbox.

Rotor constants
---------------
The convention of :func:`~pidob_design.sim.actuators.rotor_constants` (paper Table I):
T = k_T Ω² with k_T = C_T ρ π R⁴ (rotorpy's ``k_eta``) and M = k_M Ω² with
k_M = C_M ρ π R⁵ (rotorpy's ``k_m``). A rotor of the toolbox's spin sign s (drag torque s M
about body z down) has rotorpy direction −s (about z up).

What the design does not give
-----------------------------
- mass: :data:`DEFAULT_MASS` when ``vehicle.mass`` is not set (the paper gives none); it sets
  the hover rotor speed, so the rotor drag and translational lift that scale with it;
- motor time constant: rotorpy's motor model needs a positive one, so a design without lag
  flies with :data:`DEFAULT_MOTOR_TIME_CONSTANT`;
- aerodynamics: rotorpy's bundled AscTec Hummingbird coefficients (frame drag c_D, rotor drag
  k_d, induced inflow k_z, translational lift k_h, flapping k_flap), or none at all.

The disturbance d(t, Θ, ω) of the design (rad/s², paper eq. 1) enters as the body torque J d,
evaluated inside rotorpy's integration at the current time and attitude.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import Design
from pidob_design.errors import PidobError
from pidob_design.sim.actuators import GRAVITY, RotorMixer, rotor_constants
from pidob_design.sim.disturbances import DisturbanceModel

__all__ = [
    "AERODYNAMIC_KEYS",
    "DEFAULT_MASS",
    "DEFAULT_MOTOR_TIME_CONSTANT",
    "FRAME_FLIP",
    "INSTALL_COMMAND",
    "FlightVehicle",
    "RotorpyUnavailableError",
    "flight_vehicle",
    "require_rotorpy",
    "rotorpy_available",
    "rotorpy_quaternion",
    "toolbox_attitude",
]

Array = NDArray[np.float64]

INSTALL_COMMAND = "pip install 'pidob-design[rotorpy]'"
"""The command that installs the optional rotorpy extra."""
DEFAULT_MASS = 2.0
"""Vehicle mass in kg flown when the design gives none (an assumption, stated in the output)."""
DEFAULT_MOTOR_TIME_CONSTANT = 5e-3
"""Motor time constant in s flown when the design has no motor lag (rotorpy needs one > 0):
the value of rotorpy's bundled Hummingbird."""
FRAME_FLIP = np.array([1.0, -1.0, -1.0])
"""F = diag(1, −1, −1): toolbox body axes (FRD) to rotorpy's (FLU) and back."""
AERODYNAMIC_KEYS: tuple[str, ...] = ("c_Dx", "c_Dy", "c_Dz", "k_d", "k_z", "k_h", "k_flap")
"""rotorpy's aerodynamic coefficients: frame drag (N/(m/s)²), rotor drag and induced inflow
(N/(rad/s · m/s)), translational lift (N/(m/s)²) and flapping (N·m/(rad/s · m/s))."""


class RotorpyUnavailableError(PidobError):
    """rotorpy, the optional independent simulator, is not installed."""

    def __init__(self) -> None:
        super().__init__(f"rotorpy is not installed; install it with: {INSTALL_COMMAND}")


def rotorpy_available() -> bool:
    """Return True when rotorpy can be imported (without importing it)."""
    return importlib.util.find_spec("rotorpy") is not None


def require_rotorpy() -> ModuleType:
    """Import and return ``rotorpy.vehicles.multirotor``.

    Raises
    ------
    RotorpyUnavailableError
        When rotorpy is not installed (the message names the install command).
    """
    if not rotorpy_available():
        raise RotorpyUnavailableError()
    try:
        return importlib.import_module("rotorpy.vehicles.multirotor")
    except ImportError as error:
        raise RotorpyUnavailableError() from error


def rotorpy_version() -> str:
    """Return the installed rotorpy version, or "unknown"."""
    from importlib import metadata

    try:
        return metadata.version("rotorpy")
    except metadata.PackageNotFoundError:
        return "unknown"


def toolbox_attitude(quaternion: ArrayLike) -> Array:
    """Return the ZYX Euler angles (φ, θ, ψ) in rad of a rotorpy attitude quaternion.

    Parameters
    ----------
    quaternion : array_like, shape (4,)
        rotorpy's (x, y, z, w) quaternion of body FLU in a z-up world.

    Returns
    -------
    ndarray, shape (3,)
        Roll, pitch and yaw of R_toolbox = F R F (F = :data:`FRAME_FLIP`), θ in [−π/2, π/2].
    """
    x, y, z, w = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
    y, z = -y, -z  # conjugating by F turns the rotation axis (x, y, z) into (x, −y, −z)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def rotorpy_quaternion(attitude: ArrayLike) -> Array:
    """Return rotorpy's (x, y, z, w) quaternion for ZYX Euler angles (φ, θ, ψ) in rad.

    The inverse of :func:`toolbox_attitude`: R = Rz(ψ) Ry(θ) Rx(φ) in the toolbox's frames is
    Rz(−ψ) Ry(−θ) Rx(φ) in rotorpy's.
    """
    roll, pitch, yaw = (0.5 * float(value) for value in np.asarray(attitude, dtype=float))
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    toolbox = np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )
    return toolbox * np.array([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class FlightVehicle:
    """The vehicle flown in rotorpy, in the design's units, with what was assumed.

    Attributes
    ----------
    mass : float
        kg.
    mass_assumed : bool
        True when the design gives no mass and :data:`DEFAULT_MASS` is flown.
    inertia : tuple of three floats
        Diagonal of J in kg·m².
    arm_length : float
        l in m.
    configuration : {"+", "x"}
        Rotor layout (:mod:`~pidob_design.sim.actuators`).
    thrust_constant, torque_constant : float
        k_T in N·s²/rad² and k_M in N·m·s²/rad² (module docstring).
    speed_min, speed_max : float
        Rotor-speed limits in rad/s (``inf``: unlimited).
    motor_time_constant : float
        First-order motor lag in s.
    motor_time_constant_assumed : bool
        True when the design has no lag and :data:`DEFAULT_MOTOR_TIME_CONSTANT` is flown.
    rotor_positions : tuple of four (x, y) pairs
        Rotor hubs in m, toolbox body axes.
    spin_directions : tuple of four floats
        Toolbox spin signs s_i (drag torque s_i M_i about body z down).
    aerodynamics : dict or None
        rotorpy's aerodynamic coefficients (:data:`AERODYNAMIC_KEYS`), None to fly without.
    """

    mass: float
    mass_assumed: bool
    inertia: tuple[float, float, float]
    arm_length: float
    configuration: str
    thrust_constant: float
    torque_constant: float
    speed_min: float
    speed_max: float
    motor_time_constant: float
    motor_time_constant_assumed: bool
    rotor_positions: tuple[tuple[float, float], ...]
    spin_directions: tuple[float, ...]
    aerodynamics: dict[str, float] | None

    @property
    def hover_speed(self) -> float:
        """Rotor speed in rad/s holding m g level, with rotorpy's g."""
        return math.sqrt(self.mass * 9.81 / 4.0 / self.thrust_constant)

    def quad_params(self) -> dict[str, Any]:
        """The rotorpy ``quad_params`` dictionary (FLU rotor positions and directions)."""
        positions = {
            f"r{index + 1}": np.array([x, -y, 0.0])
            for index, (x, y) in enumerate(self.rotor_positions)
        }
        params: dict[str, Any] = {
            "mass": self.mass,
            "Ixx": self.inertia[0],
            "Iyy": self.inertia[1],
            "Izz": self.inertia[2],
            "Ixy": 0.0,
            "Ixz": 0.0,
            "Iyz": 0.0,
            "num_rotors": 4,
            "rotor_pos": positions,
            "rotor_directions": -np.asarray(self.spin_directions),
            "k_eta": self.thrust_constant,
            "k_m": self.torque_constant,
            "tau_m": self.motor_time_constant,
            "rotor_speed_min": self.speed_min,
            "rotor_speed_max": self.speed_max,
            "motor_noise_std": 0.0,
        }
        params.update(self.aerodynamics or dict.fromkeys(AERODYNAMIC_KEYS, 0.0))
        return params

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (``speed_max`` None when unlimited)."""
        return {
            "mass": self.mass,
            "mass_assumed": self.mass_assumed,
            "inertia": list(self.inertia),
            "arm_length": self.arm_length,
            "configuration": self.configuration,
            "thrust_constant": self.thrust_constant,
            "torque_constant": self.torque_constant,
            "speed_min": self.speed_min,
            "speed_max": self.speed_max if math.isfinite(self.speed_max) else None,
            "motor_time_constant": self.motor_time_constant,
            "motor_time_constant_assumed": self.motor_time_constant_assumed,
            "hover_speed": self.hover_speed,
            "aerodynamics": None if self.aerodynamics is None else dict(self.aerodynamics),
        }

    def assumptions(self) -> list[str]:
        """What the design did not give and the flight assumes, in words."""
        notes = []
        if self.mass_assumed:
            notes.append(
                f"vehicle.mass not given: flown with an assumed {self.mass:g} kg (set vehicle.mass)"
            )
        if self.motor_time_constant_assumed:
            notes.append(
                "no motor lag in the design: rotorpy's motor model needs one, flown with "
                f"rotorpy's Hummingbird τ_m = {self.motor_time_constant:g} s"
            )
        if self.aerodynamics is not None:
            notes.append(
                "aerodynamics: rotorpy's Hummingbird coefficients (frame drag, rotor drag, "
                "inflow, translational lift); the design gives none"
            )
        return notes


def flight_vehicle(design: Design, *, aerodynamics: bool = True) -> FlightVehicle:
    """Convert the design's vehicle for rotorpy.

    Parameters
    ----------
    design : Design
        Needs ``vehicle.rotor`` and ``vehicle.arm_length``.
    aerodynamics : bool
        Fly with rotorpy's Hummingbird aerodynamic coefficients (True) or none.

    Raises
    ------
    PidobError
        When the design has no rotor data or arm length (named by key).
    """
    vehicle = design.vehicle
    if vehicle.rotor is None:
        raise PidobError("vehicle.rotor: a flight needs rotor data (C_T, C_M, R)")
    if vehicle.arm_length is None:
        raise PidobError("vehicle.arm_length: a flight needs the arm length l")
    rotor = vehicle.rotor
    thrust_constant, torque_constant = rotor_constants(
        rotor.thrust_coefficient, rotor.torque_coefficient, rotor.radius, rotor.air_density
    )
    mass = DEFAULT_MASS if vehicle.mass is None else float(vehicle.mass)
    mixer = RotorMixer(
        configuration=vehicle.configuration,
        arm_length=vehicle.arm_length,
        thrust_constant=thrust_constant,
        torque_constant=torque_constant,
        hover_thrust=mass * GRAVITY,
    )
    matrix = mixer.mixing_matrix  # rows: thrust, τx = −y_i T_i, τy = x_i T_i, ratio·s_i
    positions = tuple((float(matrix[2, index]), float(-matrix[1, index])) for index in range(4))
    spins = tuple(float(np.sign(matrix[3, index])) for index in range(4))
    lag = float(rotor.motor_time_constant)
    coefficients = None
    if aerodynamics:
        hummingbird = importlib.import_module("rotorpy.vehicles.hummingbird_params").quad_params
        coefficients = {key: float(hummingbird[key]) for key in AERODYNAMIC_KEYS}
    return FlightVehicle(
        mass=mass,
        mass_assumed=vehicle.mass is None,
        inertia=tuple(float(value) for value in vehicle.inertia),
        arm_length=float(vehicle.arm_length),
        configuration=vehicle.configuration,
        thrust_constant=thrust_constant,
        torque_constant=torque_constant,
        speed_min=float(rotor.speed_min),
        speed_max=math.inf if rotor.speed_max is None else float(rotor.speed_max),
        motor_time_constant=lag if lag > 0 else DEFAULT_MOTOR_TIME_CONSTANT,
        motor_time_constant_assumed=lag <= 0,
        rotor_positions=positions,
        spin_directions=spins,
        aerodynamics=coefficients,
    )


def disturbed_multirotor_class(multirotor: type) -> type:
    """Return a subclass of rotorpy's ``Multirotor`` that adds the body torque J d.

    rotorpy has no input for an external moment, so the subclass adds J⁻¹(J d) to the
    angular acceleration of every derivative evaluation (``_s_dot_fn``), with d evaluated at
    the absolute time ``time_offset + t`` and the current attitude and rates (toolbox frames).
    """

    class DisturbedMultirotor(multirotor):  # type: ignore[misc, valid-type]
        """rotorpy's Multirotor with the design's disturbance as an external body torque."""

        time_offset: float = 0.0
        disturbance: DisturbanceModel | None = None

        def _s_dot_fn(self, t: float, s: Array, cmd_rotor_speeds: Array) -> Array:
            derivative = super()._s_dot_fn(t, s, cmd_rotor_speeds)
            if self.disturbance is not None:
                attitude = toolbox_attitude(s[6:10])
                rates = FRAME_FLIP * s[10:13]
                d = self.disturbance(self.time_offset + t, attitude[None], rates[None])[0]
                moment = self.inertia @ (FRAME_FLIP * d)
                derivative[10:13] += self.inv_inertia @ moment
            return derivative

    return DisturbedMultirotor
