"""Numerical references for the closed forms of the package (used by the tests only).

- :func:`impulse_response_l1_norm`: ‖C e^{At} B‖₁ by sampling, Brent-refined zeros and exact
  integration between them (docs/theory.md (7.1));
- :func:`l1_norm_of_transfer`: the same for a strictly proper transfer function, realised by
  ``scipy.signal.tf2ss``;
- :func:`max_after`, :func:`rms`, :func:`sign_change_rate`: trace metrics computed directly
  from sampled traces, against which the engine's streaming accumulators are checked.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from pidob_design.lti.peak_gain import _propagate_impulse_response

FloatArray = NDArray[np.float64]
Array = NDArray[np.float64]


def _refine_zero(
    A: FloatArray, base: FloatArray, row: FloatArray, span: float, norm_A: float
) -> FloatArray:
    """Return x(t*) = e^{A δ*} base where row·x changes sign for δ* in (0, span).

    For ‖A‖·span ≤ 4 the exponential is a Taylor polynomial in δ (truncated below 1e-18
    relative), so the root of the scalar polynomial row·x(δ) is found by Brent's method
    cheaply; otherwise each evaluation is a matrix exponential.
    """
    scale = norm_A * span
    if scale <= 4.0:
        terms = [base]
        order, remainder = 0, 1.0
        while remainder > 1e-18 or order < 4:
            order += 1
            terms.append(A @ terms[-1] / order)
            remainder = remainder * scale / order
        vectors = np.asarray(terms)  # vectors[j] = A^j base / j!
        coefficients = (vectors @ row)[::-1]
        zero = scipy.optimize.brentq(
            lambda delta: float(np.polyval(coefficients, delta)),
            0.0,
            span,
            xtol=1e-16 * max(span, 1e-300),
            rtol=4 * np.finfo(float).eps,
        )
        return np.asarray(np.polyval(vectors[::-1], zero), dtype=float)

    def value(delta: float) -> float:
        return float(row @ (scipy.linalg.expm(A * delta) @ base))

    zero = scipy.optimize.brentq(value, 0.0, span, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return scipy.linalg.expm(A * zero) @ base


def impulse_response_l1_norm(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    *,
    decay_exponent: float = 45.0,
    samples_per_time_constant: int = 24,
    max_samples: int = 400_000,
) -> FloatArray:
    """Return ‖C e^{At} B‖₁ numerically, for every row of C (a reference implementation).

    The impulse response is sampled up to the horizon T = decay_exponent/min|Re λ|, where
    the envelope has decayed by about e^{−45}; sign changes found on the grid are refined
    with Brent's method, and the integral between consecutive zeros is evaluated exactly,
    ∫ₐᵇ C e^{At}B dt = C A⁻¹ (e^{Ab} − e^{Aa}) B. Zeros closer than the grid spacing can be
    missed; the spacing is 1/(samples_per_time_constant·max|λ|).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n,) or (n, 1)
        Input vector (single input).
    C : array_like, shape (n,) or (m, n)
        Output row(s).
    decay_exponent : float
        Horizon in units of the slowest time constant.
    samples_per_time_constant : int
        Grid density relative to the fastest mode.
    max_samples : int
        Upper limit on the grid size; the spacing grows beyond it.

    Returns
    -------
    ndarray
        Shape (m,) (or scalar for a 1-D C); ∞ if A has an eigenvalue with Re λ ≥ 0.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(-1)
    C_rows = np.atleast_2d(np.asarray(C, dtype=float))
    eigenvalues = np.linalg.eigvals(A)
    if np.max(eigenvalues.real) >= 0.0:
        result = np.full(C_rows.shape[0], np.inf)
        return result[0] if np.ndim(C) == 1 else result
    slowest = -np.max(eigenvalues.real)
    fastest = np.max(np.abs(eigenvalues))
    horizon = decay_exponent / slowest
    count = min(max_samples, int(np.ceil(horizon * fastest * samples_per_time_constant)) + 1)
    times = np.linspace(0.0, horizon, count)
    states = _propagate_impulse_response(A, B, times[1] - times[0], count)
    integral_map = np.linalg.solve(A.T, C_rows.T).T  # C A⁻¹
    norm_A = float(np.linalg.norm(A, 2))
    norms = np.empty(C_rows.shape[0])
    for row, (output_row, integral_row) in enumerate(zip(C_rows, integral_map, strict=True)):
        response = states @ output_row
        nonzero = np.flatnonzero(response != 0.0)
        changes = nonzero[:-1][response[nonzero[:-1]] * response[nonzero[1:]] < 0.0]
        following = nonzero[1:][response[nonzero[:-1]] * response[nonzero[1:]] < 0.0]
        points = [B]
        for left, right in zip(changes, following, strict=True):
            points.append(
                _refine_zero(A, states[left], output_row, times[right] - times[left], norm_A)
            )
        points.append(np.zeros_like(B))
        primitive = np.asarray(points) @ integral_row
        norms[row] = float(np.sum(np.abs(np.diff(primitive))))
    return norms[0] if np.ndim(C) == 1 else norms


def l1_norm_of_transfer(numerator: ArrayLike, denominator: ArrayLike) -> float:
    """Return ‖h‖₁ of a strictly proper SISO transfer function, numerically.

    Parameters
    ----------
    numerator, denominator : array_like
        Polynomial coefficients in descending powers of s (as returned by
        ``pidob_design.symbolic.bridge.transfer_function_coefficients``).

    Returns
    -------
    float
        ‖h‖₁ (∞ for an unstable denominator).

    Raises
    ------
    ValueError
        If the transfer function is not strictly proper (its impulse response would contain
        a Dirac and the L1 norm of h alone would not be the peak gain).
    """
    numerator = np.trim_zeros(np.atleast_1d(np.asarray(numerator, dtype=float)), "f")
    denominator = np.trim_zeros(np.atleast_1d(np.asarray(denominator, dtype=float)), "f")
    if numerator.size >= denominator.size:
        raise ValueError("transfer function must be strictly proper")
    A, B, C, _ = scipy.signal.tf2ss(numerator, denominator)
    return float(impulse_response_l1_norm(A, B[:, 0], C[0]))


def max_after(times: ArrayLike, values: ArrayLike, start: float) -> Array:
    """Return max |values| over points with t ≥ start (values shape (..., points, comps))."""
    times = np.asarray(times, dtype=float)
    selected = np.abs(np.asarray(values, dtype=float))[..., times >= start, :]
    return selected.max(axis=-2)


def rms(values: ArrayLike, times: ArrayLike | None = None, start: float | None = None) -> Array:
    """Return the root mean square over points (axis −2), optionally only for t ≥ start."""
    values = np.asarray(values, dtype=float)
    if start is not None:
        values = values[..., np.asarray(times) >= start, :]
    return np.sqrt(np.mean(values**2, axis=-2))


def sign_change_rate(times: ArrayLike, values: ArrayLike, start: float) -> Array:
    """Return sign changes per second over points with t ≥ start (zeros are skipped)."""
    times = np.asarray(times, dtype=float)
    mask = times >= start
    signs = np.sign(np.asarray(values, dtype=float)[..., mask, :])
    changes = (signs[..., 1:, :] * signs[..., :-1, :] < 0).sum(axis=-2)
    span = times[mask][-1] - times[mask][0]
    return changes / span if span > 0 else np.zeros(changes.shape)
