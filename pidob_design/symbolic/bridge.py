"""The one bridge from the symbolic derivation to numbers.

Every function here is built with :func:`sympy.lambdify` from an expression derived in
:mod:`.observer`, :mod:`.scaling` or :mod:`.backstepping`; none is typed by hand. Each is
lambdified once, on first use, and cached. Inputs are scalars or numpy arrays that broadcast;
outputs are numpy arrays.

Examples
--------
>>> observer_poles(10.0, 100.0)
array([-5.-8.66025404j, -5.+8.66025404j])
>>> numerator, denominator = transfer_function_coefficients("d_to_dhat", 10.0, 100.0)
>>> numerator, denominator
(array([100.]), array([  1.,  10., 100.]))
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike, NDArray

from pidob_design.errors import UsageError
from pidob_design.symbolic import backstepping as _backstepping
from pidob_design.symbolic.backstepping import backstepping_error_dynamics, switching_law_dynamics
from pidob_design.symbolic.observer import (
    TRANSFER_FUNCTION_NAMES,
    gain_1,
    gain_2,
    laplace_variable,
    observer_error_dynamics,
)
from pidob_design.symbolic.scaling import (
    SCALING_LAWS,
    base_gain_1,
    base_gain_2,
    scale,
    scaling_law_gains,
)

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

_ALPHAS = (_backstepping.alpha_odd, _backstepping.alpha_even)

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def _lambdify(arguments: Sequence[sp.Symbol], expression: object) -> Callable[..., object]:
    return sp.lambdify(arguments, expression, modules="numpy", cse=True)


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


def _poly_coefficients(polynomial: sp.Poly) -> list[sp.Expr]:
    return [sp.sympify(c) for c in polynomial.all_coeffs()]


# ---------------------------------------------------------------------------- observer


@lru_cache(maxsize=1)
def _pole_function() -> Callable[..., object]:
    derivation = observer_error_dynamics()
    far = derivation.eigenvalues[0]
    # Vieta, λ1 λ2 = c0, gives the second pole without the cancellation in −k1/2 + √(…)/2.
    near = derivation.characteristic_polynomial.coeff_monomial(1) / far
    return _lambdify((gain_1, gain_2), [far, near])


def observer_poles(k1: ArrayLike, k2: ArrayLike) -> ComplexArray:
    """Per-axis observer poles −k1/2 ∓ √(k1² − 4k2)/2 (BRIEF §3.1).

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
    far, near = _pole_function()(k1_array.astype(complex), k2_array.astype(complex))
    return _stack([far, near], k1_array.shape, complex)


@lru_cache(maxsize=1)
def _natural_frequency_function() -> Callable[..., object]:
    return _lambdify((gain_1, gain_2), observer_error_dynamics().natural_frequency)


def observer_natural_frequency(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Natural frequency ωn = √k2 in rad/s, broadcast over ``k1`` and ``k2``."""
    k1_array, k2_array = _float_arrays(k1, k2)
    values = _natural_frequency_function()(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


@lru_cache(maxsize=1)
def _damping_ratio_function() -> Callable[..., object]:
    return _lambdify((gain_1, gain_2), observer_error_dynamics().damping_ratio)


def observer_damping_ratio(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Damping ratio k1/(2√k2), dimensionless, broadcast over ``k1`` and ``k2``."""
    k1_array, k2_array = _float_arrays(k1, k2)
    values = _damping_ratio_function()(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


@lru_cache(maxsize=1)
def _observer_matrices_function() -> Callable[..., object]:
    derivation = observer_error_dynamics()
    return _lambdify((gain_1, gain_2), [derivation.A_axis, derivation.B_axis])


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
    A, B = _observer_matrices_function()(k1_value, k2_value)
    return np.asarray(A, dtype=float), np.asarray(B, dtype=float)


@lru_cache(maxsize=len(TRANSFER_FUNCTION_NAMES))
def _transfer_function_functions(name: str) -> tuple[Callable[..., object], Callable[..., object]]:
    transfer_function = observer_error_dynamics().transfer_functions[name]
    return (
        _lambdify((gain_1, gain_2), _poly_coefficients(transfer_function.numerator)),
        _lambdify((gain_1, gain_2), _poly_coefficients(transfer_function.denominator)),
    )


def transfer_function_coefficients(
    name: str, k1: ArrayLike, k2: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Coefficients of a per-axis observer transfer function (BRIEF §3.2).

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
    numerator_function, denominator_function = _transfer_function_functions(name)
    numerator = _stack(numerator_function(k1_array, k2_array), k1_array.shape, float)
    denominator = _stack(denominator_function(k1_array, k2_array), k1_array.shape, float)
    return numerator, denominator


@lru_cache(maxsize=1)
def _bandwidth_function() -> Callable[..., object]:
    return _lambdify((gain_1, gain_2), observer_error_dynamics().bandwidth_stable)


def observer_bandwidth(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """−3 dB bandwidth of d → d̂ in rad/s, closed form (12.7119 rad/s for k1 = 10, k2 = 100)."""
    k1_array, k2_array = _float_arrays(k1, k2)
    values = _bandwidth_function()(k1_array, k2_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


@lru_cache(maxsize=1)
def _noise_peak_function() -> Callable[..., object]:
    derivation = observer_error_dynamics()
    return _lambdify(
        (gain_1, gain_2), [derivation.noise_peak_frequency, derivation.noise_peak_gain]
    )


def observer_noise_peak(k1: ArrayLike, k2: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Peak of |G_{n→d̂}(jω)|: frequency √k2 in rad/s and gain k2/k1 in 1/s."""
    k1_array, k2_array = _float_arrays(k1, k2)
    frequency, gain = _noise_peak_function()(k1_array, k2_array)
    shape = k1_array.shape
    return (
        np.broadcast_to(np.asarray(frequency, dtype=float), shape).copy(),
        np.broadcast_to(np.asarray(gain, dtype=float), shape).copy(),
    )


@lru_cache(maxsize=1)
def _ramp_error_function() -> Callable[..., object]:
    derivation = observer_error_dynamics()
    return _lambdify((gain_1, gain_2, derivation.ramp_slope), derivation.ramp_steady_error)


def observer_ramp_error(k1: ArrayLike, k2: ArrayLike, slope: ArrayLike = 1.0) -> FloatArray:
    """Steady estimation error a k1/k2 for a ramp disturbance of slope a (rad/s³), in rad/s²."""
    k1_array, k2_array, slope_array = _float_arrays(k1, k2, slope)
    values = _ramp_error_function()(k1_array, k2_array, slope_array)
    return np.broadcast_to(np.asarray(values, dtype=float), k1_array.shape).copy()


# ---------------------------------------------------------------------------- scaling


@lru_cache(maxsize=len(SCALING_LAWS))
def _scaling_function(law: str) -> Callable[..., object]:
    return _lambdify((scale, base_gain_1, base_gain_2), list(scaling_law_gains(law)))


def scaled_gains(
    law: str, rho: ArrayLike, k1_base: ArrayLike, k2_base: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Observer gains (k1, k2) for scale ρ under a scaling law (BRIEF §3.4).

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
    if law not in SCALING_LAWS:
        raise UsageError(f"law: unknown scaling law {law!r} (expected one of {SCALING_LAWS})")
    rho_array, k1_array, k2_array = _float_arrays(rho, k1_base, k2_base)
    k1, k2 = _scaling_function(law)(rho_array, k1_array, k2_array)
    shape = rho_array.shape
    return (
        np.broadcast_to(np.asarray(k1, dtype=float), shape).copy(),
        np.broadcast_to(np.asarray(k2, dtype=float), shape).copy(),
    )


# ---------------------------------------------------------------------------- backstepping


@lru_cache(maxsize=1)
def _backstepping_matrices_function() -> Callable[..., object]:
    derivation = backstepping_error_dynamics()
    return _lambdify(_ALPHAS, [derivation.A_z, derivation.B_z])


def backstepping_error_matrices(
    alpha_odd: float, alpha_even: float
) -> tuple[FloatArray, FloatArray]:
    """Per-axis backstepping error dynamics ż = A_z z + B_z e, z = (z1, z2) (BRIEF §3.6).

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
    A_z, B_z = _backstepping_matrices_function()(odd, even)
    return np.asarray(A_z, dtype=float), np.asarray(B_z, dtype=float)


@lru_cache(maxsize=1)
def _backstepping_transfer_functions() -> tuple[Callable[..., object], Callable[..., object]]:
    derivation = backstepping_error_dynamics()
    numerator, denominator = sp.fraction(sp.cancel(derivation.error_to_z1))
    numerator_poly = sp.Poly(numerator, laplace_variable)
    denominator_poly = sp.Poly(denominator, laplace_variable)
    leading = denominator_poly.LC()
    return (
        _lambdify(
            _ALPHAS,
            [sp.simplify(c / leading) for c in numerator_poly.all_coeffs()],
        ),
        _lambdify(
            _ALPHAS,
            [sp.expand(c / leading) for c in denominator_poly.all_coeffs()],
        ),
    )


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
    numerator_function, denominator_function = _backstepping_transfer_functions()
    return (
        _stack(numerator_function(odd, even), odd.shape, float),
        _stack(denominator_function(odd, even), odd.shape, float),
    )


@lru_cache(maxsize=1)
def _backstepping_poles_function() -> Callable[..., object]:
    return _lambdify(_ALPHAS, list(backstepping_error_dynamics().eigenvalues))


def backstepping_poles(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """Poles (−α1, −(α2 − α1)) in rad/s, shape ``broadcast.shape + (2,)``."""
    odd, even = _float_arrays(alpha_odd, alpha_even)
    return _stack(_backstepping_poles_function()(odd, even), odd.shape, float)


@lru_cache(maxsize=1)
def _backstepping_l1_function() -> Callable[..., object]:
    return _lambdify(_ALPHAS, backstepping_error_dynamics().error_to_z1_l1_norm)


def backstepping_l1_norm(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """‖h‖₁ = 1/(α1(α2 − α1)) of e → z1 in s², valid for α2 > α1 (1/15 for roll)."""
    odd, even = _float_arrays(alpha_odd, alpha_even)
    values = _backstepping_l1_function()(odd, even)
    return np.broadcast_to(np.asarray(values, dtype=float), odd.shape).copy()


@lru_cache(maxsize=1)
def _attraction_function() -> Callable[..., object]:
    radius = switching_law_dynamics().attraction_radius
    return _lambdify(
        (_backstepping.alpha_odd, _backstepping.switching_gain, _backstepping.error_bound), radius
    )


def switching_attraction_radius(
    alpha_odd: ArrayLike, beta: ArrayLike, error_bound: ArrayLike
) -> FloatArray:
    """Radius (β − b_e)/α1 in rad/s of the guaranteed region |z2| < r of α2 = β/|z2|.

    A value ≤ 0 (β ≤ b_e) means that no region is guaranteed.
    """
    odd, beta_array, bound = _float_arrays(alpha_odd, beta, error_bound)
    values = _attraction_function()(odd, beta_array, bound)
    return np.broadcast_to(np.asarray(values, dtype=float), odd.shape).copy()
