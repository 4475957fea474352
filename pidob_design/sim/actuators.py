"""Rotor mixer: torques to rotor thrusts and speeds, rotor-speed limits and motor lag.

Coefficient convention (the one of :class:`~pidob_design.design.schema.RotorData`):

    T = C_T ρ π R² (Ω R)² = k_T Ω²,  k_T = C_T ρ π R⁴   [N·s²/rad²]
    M = C_M ρ π R² (Ω R)² R = k_M Ω², k_M = C_M ρ π R⁵   [N·m·s²/rad²]

with ρ the air density (ISA sea level 1.225 kg/m³ by default), R the rotor radius and Ω the
rotor speed in rad/s; hence M = (C_M R / C_T) T. For the paper's Table I (C_T = 0.008,
C_M = 0.0013, R = 0.15 m) k_T = 1.559e-5 N·s²/rad² and M/T = 0.0244 m.

Geometry: body axes x forward, y right, z down; every rotor pushes along −z, so a rotor at
(x_i, y_i) gives τx = −y_i T_i and τy = x_i T_i; its drag torque on the body about z is
s_i M_i, with spin signs s = (+1, −1, +1, −1).

- ``"+"``: rotor 1 front (l, 0), 2 right (0, l), 3 rear (−l, 0), 4 left (0, −l).
- ``"x"``: rotor 1 front-right, 2 rear-right, 3 rear-left, 4 front-left, each at l/√2 on
  both axes.

Collective thrust is held at hover, m g (an attitude-only study). The allocation inverts
[T_total; τ] = B T, clips each thrust to [k_T Ω_min², k_T Ω_max²] (thrust cannot reverse) and
recomputes the delivered torque: per-rotor clipping, no axis priority. Without a vehicle mass
the hover thrust is unknown, so rotor speeds and rotor-speed saturation are not modelled.

Torque limit: ``vehicle.max_torque`` clips the commanded torque per axis to ±max_torque
(:func:`clip_torque`) before anything else. Without a mixer it is the only limit; with one the
clipped command is then allocated within the rotor-speed limits, so both apply (per-rotor
clipping, having no axis priority, may then move torque between axes).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import Vehicle

__all__ = [
    "GRAVITY",
    "SPIN_DIRECTIONS",
    "Allocation",
    "RotorMixer",
    "build_mixer",
    "clip_torque",
    "rotor_constants",
]

Array = NDArray[np.float64]

GRAVITY = 9.80665
"""Standard gravity in m/s²."""
SPIN_DIRECTIONS = np.array([1.0, -1.0, 1.0, -1.0])
"""Sign of each rotor's drag torque about body z."""


def rotor_constants(
    thrust_coefficient: float, torque_coefficient: float, radius: float, air_density: float
) -> tuple[float, float]:
    """Return (k_T, k_M): T = k_T Ω² in N and M = k_M Ω² in N·m for Ω in rad/s."""
    disc = air_density * np.pi * radius**2 * radius**2
    return float(thrust_coefficient * disc), float(torque_coefficient * disc * radius)


def clip_torque(torque: ArrayLike, max_torque: ArrayLike) -> Array:
    """Clip a torque command per axis to [−max_torque, max_torque].

    Parameters
    ----------
    torque : array_like, shape (..., 3)
        Commanded torque in N·m.
    max_torque : array_like, shape (3,)
        ``vehicle.max_torque``, the largest |τ| per axis in N·m (positive).

    Returns
    -------
    ndarray, shape (..., 3)
        The torque the actuators apply, N·m.
    """
    limit = np.asarray(max_torque, dtype=float)
    return np.clip(np.asarray(torque, dtype=float), -limit, limit)


def _times_transpose(vectors: Array, matrix: Array) -> Array:
    """Return ``vectors @ matrix.T`` for rows ``vectors`` (..., n), summed term by term.

    ``@`` gives a one-row batch to a BLAS matrix-vector kernel and a larger batch to a
    matrix-matrix kernel, which round differently; this fixed left-to-right sum makes every
    row's result the same whatever the batch size.
    """
    result = vectors[..., 0, None] * matrix[:, 0]
    for column in range(1, matrix.shape[1]):
        result = result + vectors[..., column, None] * matrix[:, column]
    return result


def _rotor_positions(configuration: str, arm_length: float) -> Array:
    if configuration == "+":
        return arm_length * np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    half = arm_length / np.sqrt(2.0)
    return half * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


@dataclass(frozen=True)
class Allocation:
    """One allocation of a torque command (arrays with leading sample axes).

    Attributes
    ----------
    thrust : ndarray, shape (..., 4)
        Rotor thrusts in N after clipping.
    speed : ndarray, shape (..., 4)
        Rotor speeds in rad/s giving those thrusts.
    torque : ndarray, shape (..., 3)
        Torque the clipped thrusts deliver, in N·m.
    saturated : ndarray of bool, shape (..., 4)
        Rotors whose unclipped thrust fell outside the limits.
    """

    thrust: Array
    speed: Array
    torque: Array
    saturated: NDArray[np.bool_]


@dataclass(frozen=True)
class RotorMixer:
    """A four-rotor mixer with speed limits.

    Attributes
    ----------
    configuration : {"+", "x"}
        Rotor layout.
    arm_length : float
        l in m.
    thrust_constant, torque_constant : float
        k_T in N·s²/rad² and k_M in N·m·s²/rad².
    hover_thrust : float
        Collective thrust m g in N.
    speed_min : float
        Lowest rotor speed in rad/s.
    speed_max : float or None
        Highest rotor speed in rad/s; ``None`` means unlimited.
    motor_time_constant : float
        First-order lag of each rotor speed in s; 0 means none.
    """

    configuration: str
    arm_length: float
    thrust_constant: float
    torque_constant: float
    hover_thrust: float
    speed_min: float = 0.0
    speed_max: float | None = None
    motor_time_constant: float = 0.0

    @property
    def mixing_matrix(self) -> Array:
        """B with [T_total, τx, τy, τz] = B (T1, …, T4), shape (4, 4)."""
        positions = _rotor_positions(self.configuration, self.arm_length)
        ratio = self.torque_constant / self.thrust_constant
        return np.vstack((np.ones(4), -positions[:, 1], positions[:, 0], ratio * SPIN_DIRECTIONS))

    @cached_property
    def _wrench_to_thrusts(self) -> Array:
        """B⁻¹, shape (4, 4), computed once (read-only)."""
        inverse = np.linalg.inv(self.mixing_matrix)
        inverse.flags.writeable = False
        return inverse

    @cached_property
    def _thrusts_to_torque(self) -> Array:
        """The torque rows of B, shape (3, 4), computed once (read-only)."""
        rows = self.mixing_matrix[1:].copy()
        rows.flags.writeable = False
        return rows

    @property
    def thrust_limits(self) -> tuple[float, float]:
        """(T_min, T_max) per rotor in N (T_max is inf when unlimited)."""
        upper = np.inf if self.speed_max is None else self.thrust_constant * self.speed_max**2
        return self.thrust_constant * self.speed_min**2, float(upper)

    @property
    def hover_speed(self) -> float:
        """Rotor speed at hover with zero torque, in rad/s."""
        return float(np.sqrt(self.hover_thrust / 4.0 / self.thrust_constant))

    def allocate(self, torque: ArrayLike) -> Allocation:
        """Allocate a torque command (N·m, shape (..., 3)) at hover collective thrust."""
        torque = np.asarray(torque, dtype=float)
        wanted = np.concatenate(
            (np.full((*torque.shape[:-1], 1), self.hover_thrust), torque), axis=-1
        )
        thrust = _times_transpose(wanted, self._wrench_to_thrusts)
        low, high = self.thrust_limits
        saturated = (thrust < low) | (thrust > high)
        clipped = np.clip(thrust, low, high)
        return Allocation(
            thrust=clipped,
            speed=np.sqrt(clipped / self.thrust_constant),
            torque=_times_transpose(clipped, self._thrusts_to_torque),
            saturated=saturated,
        )

    def delivered_torque(self, torque: ArrayLike) -> Array:
        """Torque in N·m that the clipped allocation of ``torque`` delivers."""
        return self.allocate(torque).torque

    def torque_from_speeds(self, speed: ArrayLike) -> Array:
        """Torque in N·m produced by rotor speeds (rad/s, shape (..., 4))."""
        speed = np.asarray(speed, dtype=float)
        return _times_transpose(self.thrust_constant * speed**2, self._thrusts_to_torque)


def build_mixer(vehicle: Vehicle) -> tuple[RotorMixer | None, str | None]:
    """Return the vehicle's mixer, or ``None`` with the reason it cannot be built.

    Parameters
    ----------
    vehicle : Vehicle
        ``design.vehicle``.

    Returns
    -------
    tuple
        (mixer, None) when rotor data, arm length and mass are all given, else (None, note).
    """
    if vehicle.rotor is None:
        return None, "no vehicle.rotor data: actuator model, rotor speeds and saturation skipped"
    if vehicle.arm_length is None:
        return None, "no vehicle.arm_length: actuator model, rotor speeds and saturation skipped"
    if vehicle.mass is None:
        return None, (
            "vehicle.mass not given: hover thrust m·g is unknown, so rotor speeds, "
            "rotor-speed limits and torque saturation are skipped (set vehicle.mass)"
        )
    rotor = vehicle.rotor
    thrust_constant, torque_constant = rotor_constants(
        rotor.thrust_coefficient, rotor.torque_coefficient, rotor.radius, rotor.air_density
    )
    mixer = RotorMixer(
        configuration=vehicle.configuration,
        arm_length=vehicle.arm_length,
        thrust_constant=thrust_constant,
        torque_constant=torque_constant,
        hover_thrust=vehicle.mass * GRAVITY,
        speed_min=rotor.speed_min,
        speed_max=rotor.speed_max,
        motor_time_constant=rotor.motor_time_constant,
    )
    if mixer.speed_max is not None and mixer.hover_speed > mixer.speed_max:
        return mixer, (
            f"hover needs {mixer.hover_speed:.1f} rad/s per rotor, above "
            f"vehicle.rotor.speed_max = {mixer.speed_max:g} rad/s"
        )
    return mixer, None
