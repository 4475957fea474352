"""Rigid-body attitude dynamics (paper eq. 1) and Euler kinematics.

Every function works on arrays whose last axis holds (roll, pitch, yaw) components, so the
same code serves one run (shape ``(3,)``) and a batch of Monte Carlo samples (``(samples, 3)``).

Two kinematics are offered:

``"paper"``
    Euler rates equal body rates, (φ̇, θ̇, ψ̇) = (p, q, r): the state vector of paper eq. 6.
``"full"``
    ZYX (yaw–pitch–roll) Euler angles, Θ̇ = W(Θ) ω with

    .. math::

        W = \\begin{bmatrix} 1 & s_φ t_θ & c_φ t_θ \\\\ 0 & c_φ & -s_φ \\\\
            0 & s_φ / c_θ & c_φ / c_θ \\end{bmatrix},

    singular at θ = ±90° (gimbal lock). Its inverse ω = M(Θ) Θ̇,
    M = [[1, 0, −s_θ], [0, c_φ, s_φ c_θ], [0, −s_φ, c_φ c_θ]], is bounded everywhere.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.simulation import KINEMATICS

__all__ = [
    "GIMBAL_STOP_ANGLE",
    "GIMBAL_WARNING_ANGLE",
    "KINEMATICS",
    "angular_acceleration",
    "body_acceleration_from_euler",
    "body_rates_from_euler_rates",
    "euler_rates",
    "gyroscopic_acceleration",
    "gyroscopic_coefficients",
    "rate_products",
]

GIMBAL_WARNING_ANGLE = np.deg2rad(80.0)
"""|θ| in rad beyond which a ``"full"``-kinematics run reports an approach to gimbal lock."""
GIMBAL_STOP_ANGLE = np.deg2rad(89.5)
"""|θ| in rad at which a ``"full"``-kinematics run is stopped (cond W ≈ 115 there)."""

Array = NDArray[np.float64]


_FIRST = np.array([1, 0, 0])
_SECOND = np.array([2, 2, 1])


def gyroscopic_coefficients(inertia: ArrayLike) -> Array:
    """Return c with −J⁻¹(ω × Jω) = c ⊙ (q r, p r, p q) for a diagonal J, shape (..., 3).

    c = ((Iyy − Izz)/Ixx, (Izz − Ixx)/Iyy, (Ixx − Iyy)/Izz), dimensionless.
    """
    j = np.asarray(inertia, dtype=float)
    return (j[..., [1, 2, 0]] - j[..., [2, 0, 1]]) / j


def rate_products(rates: ArrayLike) -> Array:
    """Return (q r, p r, p q) for body rates (p, q, r), shape (..., 3), in rad²/s²."""
    w = np.asarray(rates, dtype=float)
    return w[..., _FIRST] * w[..., _SECOND]


def gyroscopic_acceleration(rates: ArrayLike, inertia: ArrayLike) -> Array:
    """Return −J⁻¹(ω × Jω) for a diagonal J (paper eq. 1), in rad/s².

    Parameters
    ----------
    rates : array_like, shape (..., 3)
        Body rates ω = (p, q, r) in rad/s.
    inertia : array_like, shape (..., 3)
        Diagonal (Ixx, Iyy, Izz) of J in kg·m².

    Returns
    -------
    ndarray, shape (..., 3)
        ((Iyy − Izz) q r / Ixx, (Izz − Ixx) p r / Iyy, (Ixx − Iyy) p q / Izz).
    """
    return gyroscopic_coefficients(inertia) * rate_products(rates)


def angular_acceleration(
    rates: ArrayLike, torque: ArrayLike, disturbance: ArrayLike, inertia: ArrayLike
) -> Array:
    """Return ω̇ = −J⁻¹(ω × Jω) + J⁻¹τ + d (paper eq. 1), in rad/s².

    Parameters
    ----------
    rates : array_like, shape (..., 3)
        Body rates in rad/s.
    torque : array_like, shape (..., 3)
        Applied body torque τ in N·m.
    disturbance : array_like, shape (..., 3)
        Disturbance d in rad/s² (an angular acceleration, as in eq. 1).
    inertia : array_like, shape (..., 3)
        Diagonal of J in kg·m².
    """
    j = np.asarray(inertia, dtype=float)
    return gyroscopic_acceleration(rates, j) + np.asarray(torque) / j + np.asarray(disturbance)


def euler_rates(attitude: ArrayLike, rates: ArrayLike, kinematics: str) -> Array:
    """Return the Euler-angle rates Θ̇ for body rates ω, in rad/s.

    Parameters
    ----------
    attitude : array_like, shape (..., 3)
        (φ, θ, ψ) in rad.
    rates : array_like, shape (..., 3)
        (p, q, r) in rad/s.
    kinematics : {"paper", "full"}
        ``paper``: Θ̇ = ω (eq. 6); ``full``: Θ̇ = W(Θ) ω (ZYX).
    """
    w = np.asarray(rates, dtype=float)
    if kinematics == "paper":
        return w.copy()
    a = np.asarray(attitude, dtype=float)
    sin_roll, cos_roll = np.sin(a[..., 0]), np.cos(a[..., 0])
    cos_pitch, tan_pitch = np.cos(a[..., 1]), np.tan(a[..., 1])
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    lateral = sin_roll * q + cos_roll * r
    return np.stack(
        (p + tan_pitch * lateral, cos_roll * q - sin_roll * r, lateral / cos_pitch), axis=-1
    )


def body_rates_from_euler_rates(attitude: ArrayLike, rates: ArrayLike, kinematics: str) -> Array:
    """Return body rates ω = M(Θ) Θ̇ for Euler rates Θ̇ (the inverse of :func:`euler_rates`)."""
    d = np.asarray(rates, dtype=float)
    if kinematics == "paper":
        return d.copy()
    a = np.asarray(attitude, dtype=float)
    sin_roll, cos_roll = np.sin(a[..., 0]), np.cos(a[..., 0])
    sin_pitch, cos_pitch = np.sin(a[..., 1]), np.cos(a[..., 1])
    roll_rate, pitch_rate, yaw_rate = d[..., 0], d[..., 1], d[..., 2]
    return np.stack(
        (
            roll_rate - sin_pitch * yaw_rate,
            cos_roll * pitch_rate + sin_roll * cos_pitch * yaw_rate,
            -sin_roll * pitch_rate + cos_roll * cos_pitch * yaw_rate,
        ),
        axis=-1,
    )


def body_acceleration_from_euler(
    attitude: ArrayLike, rates: ArrayLike, acceleration: ArrayLike, kinematics: str
) -> Array:
    """Return the body acceleration ω̇ that produces the Euler acceleration Θ̈.

    Differentiating ω = M(Θ) Θ̇ gives ω̇ = M(Θ) Θ̈ + Ṁ(Θ, Θ̇) Θ̇; both terms are bounded for
    every attitude, so the map stays well defined at θ = ±90°.

    Parameters
    ----------
    attitude : array_like, shape (..., 3)
        (φ, θ, ψ) in rad.
    rates : array_like, shape (..., 3)
        Euler rates Θ̇ in rad/s.
    acceleration : array_like, shape (..., 3)
        Wanted Euler acceleration Θ̈ in rad/s².
    kinematics : {"paper", "full"}
        With ``paper`` the map is the identity.
    """
    v = np.asarray(acceleration, dtype=float)
    if kinematics == "paper":
        return v.copy()
    a = np.asarray(attitude, dtype=float)
    d = np.asarray(rates, dtype=float)
    sin_roll, cos_roll = np.sin(a[..., 0]), np.cos(a[..., 0])
    sin_pitch, cos_pitch = np.sin(a[..., 1]), np.cos(a[..., 1])
    roll_rate, pitch_rate, yaw_rate = d[..., 0], d[..., 1], d[..., 2]
    mapped = body_rates_from_euler_rates(a, v, "full")
    coriolis = np.stack(
        (
            -cos_pitch * pitch_rate * yaw_rate,
            -sin_roll * roll_rate * pitch_rate
            + cos_roll * cos_pitch * roll_rate * yaw_rate
            - sin_roll * sin_pitch * pitch_rate * yaw_rate,
            -cos_roll * roll_rate * pitch_rate
            - sin_roll * cos_pitch * roll_rate * yaw_rate
            - cos_roll * sin_pitch * pitch_rate * yaw_rate,
        ),
        axis=-1,
    )
    return mapped + coriolis
