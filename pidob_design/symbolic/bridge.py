"""The one bridge from the symbolic derivation to numbers.

Every function here evaluates an expression derived in :mod:`.observer`, :mod:`.scaling` or
:mod:`.backstepping`; none is typed by hand. The expressions are listed in
:mod:`.bridge_source` and printed by :func:`sympy.lambdify` into :mod:`.bridge_generated`, a
numpy-only module (a test regenerates it and requires it to match), so numbers need no sympy
at run time. Inputs are scalars or numpy arrays that broadcast; outputs are numpy arrays.

Examples
--------
>>> observer_poles(10.0, 100.0)
array([-5.-8.66025404j, -5.+8.66025404j])
>>> numerator, denominator = transfer_function_coefficients("d_to_dhat", 10.0, 100.0)
>>> numerator, denominator
(array([100.]), array([  1.,  10., 100.]))
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.laws import check_scaling_law
from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge_generated as _generated
from pidob_design.symbolic.bridge_generated import TRANSFER_FUNCTION_NAMES

__all__ = [
    "backstepping_error_matrices",
    "backstepping_l1_norm",
    "backstepping_poles",
    "backstepping_transfer_coefficients",
    "observer_bandwidth",
    "observer_damping_ratio",
    "observer_error_matrices",
    "observer_natural_frequency",
    "observer_noise_peak",
    "observer_poles",
    "observer_ramp_error",
    "scaled_gains",
    "switching_attraction_radius",
    "transfer_function_coefficients",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def _float_arrays(*values: ArrayLike) -> list[FloatArray]:
    arrays = [np.asarray(value, dtype=float) for value in values]
    return list(np.broadcast_arrays(*arrays))


def _stack(values: Sequence[object], shape: tuple[int, ...], dtype: type) -> NDArray:
    columns = [np.broadcast_to(np.asarray(value, dtype=dtype), shape) for value in values]
    return np.stack(columns, axis=-1)


def _require_scalar(**values: ArrayLike) -> list[float]:
    scalars = []
    for name, value in values.items():
        array = np.asarray(value)
        if array.ndim != 0:
            raise UsageError(f"{name}: expected a scalar, got an array of shape {array.shape}")
        scalars.append(float(array))
    return scalars


# ---------------------------------------------------------------------------- observer


def observer_poles(k1: ArrayLike, k2: ArrayLike) -> ComplexArray:
    """Per-axis observer poles −k1/2 ∓ √(k1² − 4k2)/2 (docs/theory.md §3).

    Parameters
    ----------
    k1 : array_like
        Proportional gain in 1/s.
    k2 : array_like
        Integral gain in 1/s² (k1 and k2 not both zero).

    Returns
    -------
    ndarray of complex
        Shape ``broadcast(k1, k2).shape + (2,)``, in rad/s. The first pole is
        −k1/2 − √(k1² − 4k2)/2; the second is k2 divided by it (the same root, computed without
        cancellation).
    """
    k1_array, k2_array = _float_arrays(k1, k2)
    far, near = _generated.observer_poles(k1_array.astype(complex), k2_array.astype(complex))
    return _stack([far, near], k1_array.shape, complex)


def observer_natural_frequency(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Natural frequency ωn = √k2 in rad/s, broadcast over ``k1`` and ``k2``; NaN where k2 < 0.

    Unstable gains are valid input, so an undefined ωn is a NaN, not a warning.
    """
    k1_array, k2_array = _float_arrays(k1, k2)
    with np.errstate(invalid="ignore"):
        values = _generated.natural_frequency(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


def observer_damping_ratio(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Damping ratio k1/(2√k2), dimensionless, broadcast over ``k1`` and ``k2``.

    NaN where k2 < 0 and ±inf where k2 = 0 (k1 ≠ 0), without a warning.
    """
    k1_array, k2_array = _float_arrays(k1, k2)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = _generated.damping_ratio(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


def observer_error_matrices(k1: float, k2: float) -> tuple[FloatArray, FloatArray]:
    """Per-axis error matrices of ẋ = A x + B ζ, x = (η, e) (paper eq. 4).

    Parameters
    ----------
    k1, k2 : float
        Scalar gains in 1/s and 1/s².

    Returns
    -------
    A : ndarray, shape (2, 2)
    B : ndarray, shape (2, 1)

    Raises
    ------
    UsageError
        If ``k1`` or ``k2`` is not a scalar.
    """
    k1_value, k2_value = _require_scalar(k1=k1, k2=k2)
    A, B = _generated.observer_matrices(k1_value, k2_value)
    return np.asarray(A, dtype=float), np.asarray(B, dtype=float)


def transfer_function_coefficients(
    name: str, k1: ArrayLike, k2: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Coefficients of a per-axis observer transfer function (docs/theory.md §4).

    Parameters
    ----------
    name : {"d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat"}
        d → d̂ = k2/(s² + k1 s + k2), d → e = s(s + k1)/(…), ζ → e = (s + k1)/(…) and rate
        noise n → d̂ = k2 s/(…).
    k1, k2 : array_like
        Gains in 1/s and 1/s².

    Returns
    -------
    numerator, denominator : ndarray
        Coefficients in descending powers of s, last axis = coefficient index, shape
        ``broadcast(k1, k2).shape + (degree + 1,)`` with the structural degree of the derived
        polynomial (1, 3, 2, 2 numerator coefficients). The denominator is monic.

    Raises
    ------
    UsageError
        If ``name`` is unknown.
    """
    if name not in TRANSFER_FUNCTION_NAMES:
        raise UsageError(
            f"name: unknown transfer function {name!r} (expected one of {TRANSFER_FUNCTION_NAMES})"
        )
    k1_array, k2_array = _float_arrays(k1, k2)
    numerator_function = getattr(_generated, f"{name}_numerator")
    denominator_function = getattr(_generated, f"{name}_denominator")
    numerator = _stack(numerator_function(k1_array, k2_array), k1_array.shape, float)
    denominator = _stack(denominator_function(k1_array, k2_array), k1_array.shape, float)
    return numerator, denominator


def observer_bandwidth(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """−3 dB bandwidth of d → d̂ in rad/s, closed form (12.7119 rad/s for k1 = 10, k2 = 100)."""
    k1_array, k2_array = _float_arrays(k1, k2)
    values = _generated.bandwidth(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


def observer_noise_peak(k1: ArrayLike, k2: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Peak of |G_{n→d̂}(jω)|: frequency √k2 in rad/s and gain k2/k1 in 1/s."""
    k1_array, k2_array = _float_arrays(k1, k2)
    frequency, gain = _generated.noise_peak(k1_array, k2_array)
    shape = k1_array.shape
    return (
        np.broadcast_to(np.asarray(frequency, dtype=float), shape).copy(),
        np.broadcast_to(np.asarray(gain, dtype=float), shape).copy(),
    )


def observer_ramp_error(k1: ArrayLike, k2: ArrayLike, slope: ArrayLike = 1.0) -> FloatArray:
    """Steady estimation error a k1/k2 for a ramp disturbance of slope a (rad/s³), in rad/s²."""
    k1_array, k2_array, slope_array = _float_arrays(k1, k2, slope)
    values = _generated.ramp_error(k1_array, k2_array, slope_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


# ---------------------------------------------------------------------------- scaling


def scaled_gains(
    law: str, rho: ArrayLike, k1_base: ArrayLike, k2_base: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Observer gains (k1, k2) for scale ρ under a scaling law (docs/theory.md §6).

    Parameters
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        ``linear``: k1 = ρ k1⁰, k2 = ρ k2⁰ (paper eq. 5); ``high-gain``: k1 = ρ k1⁰,
        k2 = ρ² k2⁰; ``bandwidth``: ω_o = ρ √k2⁰, k1 = 2 ω_o, k2 = ω_o².
    rho : array_like
        Scale ρ > 0, dimensionless.
    k1_base, k2_base : array_like
        Base gains in 1/s and 1/s².

    Returns
    -------
    k1, k2 : ndarray
        Broadcast over ``rho``, ``k1_base`` and ``k2_base``.

    Raises
    ------
    UsageError
        If ``law`` is unknown.
    """
    check_scaling_law(law)
    rho_array, k1_array, k2_array = _float_arrays(rho, k1_base, k2_base)
    k1, k2 = getattr(_generated, f"scaling_{law.replace('-', '_')}")(rho_array, k1_array, k2_array)
    shape = rho_array.shape
    return (
        np.broadcast_to(np.asarray(k1, dtype=float), shape).copy(),
        np.broadcast_to(np.asarray(k2, dtype=float), shape).copy(),
    )


# ---------------------------------------------------------------------------- backstepping


def backstepping_error_matrices(
    alpha_odd: float, alpha_even: float
) -> tuple[FloatArray, FloatArray]:
    """Per-axis backstepping error dynamics ż = A_z z + B_z e, z = (z1, z2) (docs/theory.md §8).

    ż1 = −α1 z1 + z2 and ż2 = −(α2 − α1) z2 − e at a set-point.

    Parameters
    ----------
    alpha_odd, alpha_even : float
        Scalar gains (α1, α2), (α3, α4) or (α5, α6) in 1/s.

    Returns
    -------
    A_z : ndarray, shape (2, 2)
    B_z : ndarray, shape (2, 1)

    Raises
    ------
    UsageError
        If a gain is not a scalar.
    """
    odd, even = _require_scalar(alpha_odd=alpha_odd, alpha_even=alpha_even)
    A_z, B_z = _generated.backstepping_matrices(odd, even)
    return np.asarray(A_z, dtype=float), np.asarray(B_z, dtype=float)


def backstepping_transfer_coefficients(
    alpha_odd: ArrayLike, alpha_even: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Coefficients of e → z1 = −1/((s + α1)(s + α2 − α1)), descending powers, monic denominator.

    Returns
    -------
    numerator : ndarray, shape ``broadcast.shape + (1,)``
    denominator : ndarray, shape ``broadcast.shape + (3,)``
        [1, α2, α1(α2 − α1)].
    """
    odd, even = _float_arrays(alpha_odd, alpha_even)
    numerator_function = _generated.backstepping_numerator
    denominator_function = _generated.backstepping_denominator
    return (
        _stack(numerator_function(odd, even), odd.shape, float),
        _stack(denominator_function(odd, even), odd.shape, float),
    )


def backstepping_poles(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """Poles (−α1, −(α2 − α1)) in rad/s, shape ``broadcast.shape + (2,)``."""
    odd, even = _float_arrays(alpha_odd, alpha_even)
    return _stack(_generated.backstepping_poles(odd, even), odd.shape, float)


def backstepping_l1_norm(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """‖h‖₁ = 1/(α1(α2 − α1)) of e → z1 in s², valid for α2 > α1 (1/15 for roll)."""
    odd, even = _float_arrays(alpha_odd, alpha_even)
    values = _generated.backstepping_l1_norm(odd, even)
    return np.broadcast_to(np.asarray(values, dtype=float), odd.shape).copy()


def switching_attraction_radius(
    alpha_odd: ArrayLike, beta: ArrayLike, error_bound: ArrayLike
) -> FloatArray:
    """Radius (β − b_e)/α1 in rad/s of the guaranteed region |z2| < r of α2 = β/|z2|.

    A value ≤ 0 (β ≤ b_e) means that no region is guaranteed.
    """
    odd, beta_array, bound = _float_arrays(alpha_odd, beta, error_bound)
    values = _generated.attraction_radius(odd, beta_array, bound)
    return np.broadcast_to(np.asarray(values, dtype=float), odd.shape).copy()
