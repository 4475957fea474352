"""Exact peak (L∞ → L∞) gains: the L1 norm of impulse responses, in closed form and numerically.

For a stable LTI map u → y with impulse response h, the worst-case output under any input
with |u(t)| ≤ b is b·‖h‖₁ (the induced L∞ gain), attained by u(t) = b·sign(h(T − t)) as
T → ∞. This module gives ‖h‖₁ for the maps the bounds need:

- ζ → e = (s + k1)/(s² + k1 s + k2), the observer estimation error per unit disturbance
  rate (docs/theory.md §4, §7), vectorised over gain arrays;
- ζ → η = 1/(s² + k1 s + k2), the rate-estimation error;
- e → z1 = −1/((s + α1)(s + α2 − α1)) and e → z2 = −1/(s + α2 − α1), the backstepping
  error dynamics (paper eqs. 11–13, docs/theory.md §8);
- the Euclidean worst case of a two-state system, and the peak of a free response.

Unstable or marginally stable systems have ‖h‖₁ = ∞; callers flag them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from pidob_design.lti.scalar_search import minimize_bounded

__all__ = [
    "backstepping_l1_norm",
    "backstepping_z2_l1_norm",
    "damped_sinusoid_l1_norm",
    "euclidean_peak_gain_2d",
    "exponential_2d",
    "free_response_peak",
    "zeta_to_error_l1_norm",
    "zeta_to_rate_error_l1_norm",
]

FloatArray = NDArray[np.float64]


def damped_sinusoid_l1_norm(
    decay: ArrayLike, frequency: ArrayLike, cosine_weight: ArrayLike, sine_weight: ArrayLike
) -> FloatArray:
    """Return ∫₀^∞ |e^{−σt}(p cos ωt + r sin ωt)| dt exactly, vectorised.

    The integrand vanishes at ωt = φ + π/2 + nπ with φ = atan2(r, p). The integral over
    each lobe between consecutive zeros is the previous one times q = e^{−σπ/ω}, so the
    lobes sum as a geometric series; the first, partial lobe is integrated exactly.

    Parameters
    ----------
    decay : array_like
        σ > 0 in 1/s.
    frequency : array_like
        ω > 0 in rad/s.
    cosine_weight, sine_weight : array_like
        p and r, in the units of the response.

    Returns
    -------
    ndarray
        The L1 norm in (response units)·s, broadcast over the inputs; ∞ where σ ≤ 0 and
        the weights are not both zero, NaN where ω ≤ 0.
    """
    sigma, omega, p, r = np.broadcast_arrays(
        *(
            np.asarray(value, dtype=float)
            for value in (decay, frequency, cosine_weight, sine_weight)
        )
    )
    with np.errstate(all="ignore"):
        phase = np.arctan2(r, p)
        first_zero_angle = np.mod(phase + 0.5 * np.pi, np.pi)
        first_zero = first_zero_angle / omega
        sin_at_zero = np.sin(first_zero_angle - phase)
        omega_n_squared = sigma * sigma + omega * omega
        amplitude_times_omega = np.hypot(p * omega, r * omega)
        envelope_at_zero = np.exp(-sigma * first_zero)
        first_lobe = (
            np.abs(amplitude_times_omega * envelope_at_zero * sin_at_zero + sigma * p + omega * r)
            / omega_n_squared
        )
        ratio = -np.expm1(-sigma * np.pi / omega)
        lobes = amplitude_times_omega * envelope_at_zero * (2.0 - ratio) / (ratio * omega_n_squared)
        result = first_lobe + lobes
    zero_weights = (p == 0.0) & (r == 0.0)
    result = np.where(sigma <= 0.0, np.inf, result)
    result = np.where(zero_weights, 0.0, result)
    result = np.where(omega <= 0.0, np.nan, result)
    return np.asarray(result, dtype=float)


@dataclass(frozen=True)
class _ObserverModes:
    """Broadcast gains and the modal quantities of s² + k1 s + k2, elementwise."""

    k1: FloatArray
    k2: FloatArray
    sigma: FloatArray
    omega_n: FloatArray
    omega_d: FloatArray
    """Damped frequency, 0 where the observer is not underdamped."""
    underdamped: NDArray[np.bool_]


def _observer_modes(k1: ArrayLike, k2: ArrayLike) -> _ObserverModes:
    """Broadcast the gains and compute σ = k1/2, ω_n, ω_d and the underdamped mask."""
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    with np.errstate(all="ignore"):
        sigma = 0.5 * k1
        omega_n = np.sqrt(np.where(k2 > 0.0, k2, np.nan))
        underdamped = (k1 > 0.0) & (k2 > 0.0) & (sigma < omega_n)
        # (ω_n − σ)(ω_n + σ) instead of k2 − σ² avoids cancellation near ζ = 1.
        omega_d = np.sqrt(np.where(underdamped, (omega_n - sigma) * (omega_n + sigma), 0.0))
    return _ObserverModes(k1, k2, sigma, omega_n, omega_d, underdamped)


def zeta_to_error_l1_norm(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Return the exact ‖h‖₁ of ζ → e = (s + k1)/(s² + k1 s + k2), vectorised.

    ‖h‖₁ is the exact worst-case |e| = |d − d̂| per unit bound on |ζ| = |ḋ| (docs/theory.md §7).

    - Underdamped (ζ_d = k1/(2√k2) < 1): h(t) = e^{−σt}(cos ω_d t + (σ/ω_d) sin ω_d t),
      σ = k1/2, ω_d = √(k2 − σ²), first zero at t₀ = (π/2 + asin ζ_d)/ω_d, and

          ‖h‖₁ = k1/k2 + 2 e^{−σ t₀} / (ω_n (1 − e^{−σπ/ω_d})).

    - Critically or overdamped (ζ_d ≥ 1): with poles −λ1, −λ2 (λ1 ≤ λ2, λ1 + λ2 = k1) the
      zero −k1 lies left of both, h(t) = (λ2 e^{−λ1 t} − λ1 e^{−λ2 t})/(λ2 − λ1) > 0 (at
      ζ_d = 1, h = (1 + ω_n t) e^{−ω_n t}), so ‖h‖₁ = H(0) = k1/k2 exactly. The
      underdamped correction tends to 0 as ζ_d → 1⁻, so the formula is continuous there.

    For k1 = 10, k2 = 100 the value is 0.17130 s (docs/theory.md §7: ≈ 0.1713).

    Parameters
    ----------
    k1 : array_like
        Observer proportional gain in 1/s.
    k2 : array_like
        Observer integral gain in 1/s².

    Returns
    -------
    ndarray
        ‖h‖₁ in s (rad/s² of error per rad/s³ of disturbance rate), broadcast over the
        inputs; ∞ where the observer is not asymptotically stable (k1 ≤ 0 or k2 ≤ 0).

    Examples
    --------
    >>> float(zeta_to_error_l1_norm(10.0, 100.0))  # doctest: +ELLIPSIS
    0.1713...
    """
    modes = _observer_modes(k1, k2)
    k1, k2, sigma, omega_n = modes.k1, modes.k2, modes.sigma, modes.omega_n
    omega_d, underdamped = modes.omega_d, modes.underdamped
    with np.errstate(all="ignore"):
        safe_omega_d = np.where(underdamped, omega_d, 1.0)
        first_zero_decay = sigma * (0.5 * np.pi + np.arctan2(sigma, safe_omega_d)) / safe_omega_d
        one_minus_ratio = -np.expm1(-sigma * np.pi / safe_omega_d)
        correction = 2.0 * np.exp(-first_zero_decay) / (omega_n * one_minus_ratio)
        result = k1 / k2 + np.where(underdamped, correction, 0.0)
    stable = (k1 > 0.0) & (k2 > 0.0)
    result = np.where(stable, result, np.inf)
    result = np.where(np.isnan(k1) | np.isnan(k2), np.nan, result)
    return np.asarray(result, dtype=float)


def zeta_to_rate_error_l1_norm(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Return the exact ‖h‖₁ of ζ → η = 1/(s² + k1 s + k2), vectorised.

    η = ω − ω̂ is the rate-estimation error (docs/theory.md §2). Underdamped:
    h(t) = e^{−σt} sin(ω_d t)/ω_d, whose lobes between the zeros nπ/ω_d form a geometric
    series, ‖h‖₁ = coth(σπ/(2ω_d))/k2. Critically or overdamped: h ≥ 0 and ‖h‖₁ = 1/k2.

    Parameters
    ----------
    k1 : array_like
        Observer proportional gain in 1/s.
    k2 : array_like
        Observer integral gain in 1/s².

    Returns
    -------
    ndarray
        ‖h‖₁ in s² (rad/s of error per rad/s³), ∞ where the observer is not stable.
    """
    modes = _observer_modes(k1, k2)
    k1, k2, sigma = modes.k1, modes.k2, modes.sigma
    omega_d, underdamped = modes.omega_d, modes.underdamped
    with np.errstate(all="ignore"):
        safe_omega_d = np.where(underdamped, omega_d, 1.0)
        coth = 1.0 / np.tanh(0.5 * sigma * np.pi / safe_omega_d)
        result = np.where(underdamped, coth, 1.0) / k2
    stable = (k1 > 0.0) & (k2 > 0.0)
    result = np.where(stable, result, np.inf)
    result = np.where(np.isnan(k1) | np.isnan(k2), np.nan, result)
    return np.asarray(result, dtype=float)


def backstepping_l1_norm(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """Return ‖h‖₁ of e → z1 = −1/((s + α1)(s + α2 − α1)) (paper eqs. 11–13, docs/theory.md §8).

    With a = α1 and b = α2 − α1 both positive, h(t) = −(e^{−at} − e^{−bt})/(b − a)
    (−t e^{−at} when a = b) never changes sign, so ‖h‖₁ = |H(0)| = 1/(α1 (α2 − α1));
    1/15 s² for the paper's roll gains α1 = 5, α2 = 8.

    Parameters
    ----------
    alpha_odd : array_like
        α1 (α3, α5) in 1/s.
    alpha_even : array_like
        α2 (α4, α6) in 1/s.

    Returns
    -------
    ndarray
        ‖h‖₁ in s² (rad of attitude error per rad/s² of estimation error); ∞ where the
        error dynamics are not stable (α1 ≤ 0 or α2 ≤ α1).
    """
    a, b = np.broadcast_arrays(
        np.asarray(alpha_odd, dtype=float), np.asarray(alpha_even, dtype=float)
    )
    gap = b - a
    with np.errstate(all="ignore"):
        result = np.where((a > 0.0) & (gap > 0.0), 1.0 / (a * gap), np.inf)
    result = np.where(np.isnan(a) | np.isnan(b), np.nan, result)
    return np.asarray(result, dtype=float)


def backstepping_z2_l1_norm(alpha_odd: ArrayLike, alpha_even: ArrayLike) -> FloatArray:
    """Return ‖h‖₁ of e → z2 = −1/(s + α2 − α1) (paper eq. 12, docs/theory.md §8).

    h(t) = −e^{−(α2 − α1)t} has one sign, so ‖h‖₁ = 1/(α2 − α1). z2 does not depend on α1
    alone, but the z1 dynamics ż1 = −α1 z1 + z2 must be stable too: the result is ∞ unless
    α1 > 0 and α2 > α1.

    Parameters
    ----------
    alpha_odd, alpha_even : array_like
        α1 and α2 (or α3, α4 / α5, α6) in 1/s.

    Returns
    -------
    ndarray
        ‖h‖₁ in s (rad/s of z2 per rad/s² of estimation error).
    """
    a, b = np.broadcast_arrays(
        np.asarray(alpha_odd, dtype=float), np.asarray(alpha_even, dtype=float)
    )
    gap = b - a
    with np.errstate(all="ignore"):
        result = np.where((a > 0.0) & (gap > 0.0), 1.0 / gap, np.inf)
    result = np.where(np.isnan(a) | np.isnan(b), np.nan, result)
    return np.asarray(result, dtype=float)


def _propagate_impulse_response(
    A: FloatArray, B: FloatArray, step: float, count: int
) -> FloatArray:
    """Return x_k = e^{A k·step} B for k = 0 … count − 1, shape (count, n), in √count blocks."""
    block = max(1, int(np.ceil(np.sqrt(count))))
    transition = scipy.linalg.expm(A * step)
    powers = np.empty((block, A.shape[0], A.shape[0]))
    powers[0] = np.eye(A.shape[0])
    for index in range(1, block):
        powers[index] = transition @ powers[index - 1]
    block_transition = transition @ powers[-1]
    starts = np.empty((block, A.shape[0]))
    starts[0] = B
    for index in range(1, block):
        starts[index] = block_transition @ starts[index - 1]
    states = np.einsum("jab,kb->kja", powers, starts).reshape(-1, A.shape[0])
    return states[:count]


def _sinh_over(rate: FloatArray, time: FloatArray) -> FloatArray:
    """sinh(ν t)/ν, continuous at ν = 0 (where it is t)."""
    product = rate * time
    small = np.abs(product) < 1e-4
    safe_rate = np.where(small, 1.0, rate)
    with np.errstate(all="ignore"):
        return np.where(small, time * (1.0 + product**2 / 6.0), np.sinh(product) / safe_rate)


def _real_modes_l1_2d(A: FloatArray, B: FloatArray, rows: FloatArray) -> FloatArray:
    """‖cᵀe^{At}B‖₁ for each row c of a 2×2 Hurwitz A with real eigenvalues, closed form.

    With μ = tr A/2, ν = √(μ² − det A) and N = A − μI, e^{At} = e^{μt}(cosh νt I +
    sinh(νt)/ν N), so cᵀe^{At}B = e^{μt}(p cosh νt + r sinh(νt)/ν) with p = cᵀB, r = cᵀNB.
    It changes sign at most once, where tanh(νt)/ν = −p/r; the integral between sign
    changes is cᵀA⁻¹(e^{At} − I)B. Continuous through the repeated-pole case ν = 0.
    """
    mu = 0.5 * np.trace(A)
    nu = float(np.sqrt(max(mu * mu - np.linalg.det(A), 0.0)))
    shifted = (A - mu * np.eye(2)) @ B
    p = rows @ B
    r = rows @ shifted
    integral_rows = np.linalg.solve(A.T, rows.T).T  # cᵀA⁻¹ per row
    with np.errstate(all="ignore"):
        ratio = np.where(r != 0.0, -p / np.where(r != 0.0, r, 1.0), -1.0)
        scaled = ratio * nu
        crossing = (ratio > 0.0) & (scaled < 1.0)
        small = scaled < 1e-8
        safe = np.where(crossing & ~small, scaled, 0.5)
        zero_time = np.where(small, ratio, np.arctanh(safe) / (nu if nu > 0.0 else 1.0))
        zero_time = np.where(crossing, zero_time, 0.0)
        envelope = np.exp(mu * zero_time)
        state = envelope[..., None] * (
            np.cosh(nu * zero_time)[..., None] * B + _sinh_over(nu, zero_time)[..., None] * shifted
        )
    at_zero = np.einsum("...i,...i->...", integral_rows, state - B)
    at_infinity = -(integral_rows @ B)
    return np.where(crossing, np.abs(at_zero) + np.abs(at_infinity - at_zero), np.abs(at_infinity))


def euclidean_peak_gain_2d(A: ArrayLike, B: ArrayLike, *, directions: int = 720) -> float:
    """Return sup ‖x(t)‖₂ over inputs |u| ≤ 1 and t ≥ 0, x(0) = 0, for a two-state system.

    The worst case over inputs of ‖x(T)‖₂ = sup over unit c of cᵀx(T) is
    max over ‖c‖ = 1 of ‖cᵀ e^{At} B‖₁. For complex poles −σ ± jω,
    cᵀ e^{At}B = e^{−σt}(cᵀB cos ωt + cᵀ(A + σI)B/ω sin ωt), evaluated in closed form with
    :func:`damped_sinusoid_l1_norm`. The direction is searched
    on a grid of ``directions`` angles in [0, π) and refined by bounded scalar maximisation.
    For real poles, cᵀe^{At}B changes sign at most once and its L1 norm is also closed form.

    Parameters
    ----------
    A : array_like, shape (2, 2)
        State matrix (Hurwitz).
    B : array_like, shape (2,) or (2, 1)
        Input vector.
    directions : int
        Grid size of the direction search.

    Returns
    -------
    float
        The exact worst-case Euclidean norm per unit input bound; ∞ if A is not Hurwitz.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1)
    if A.shape != (2, 2) or B.shape != (2,):
        raise ValueError("euclidean_peak_gain_2d needs a 2x2 A and a 2-vector B")
    eigenvalues = np.linalg.eigvals(A)
    if np.max(eigenvalues.real) >= 0.0:
        return float("inf")
    half_trace = 0.5 * float(np.trace(A))
    discriminant = half_trace * half_trace - float(np.linalg.det(A))
    if discriminant < 0.0:
        sigma, frequency = -half_trace, float(np.sqrt(-discriminant))
        shifted = (A + sigma * np.eye(2)) @ B / frequency

        def gains(angle: ArrayLike) -> FloatArray:
            angle = np.asarray(angle, dtype=float)
            direction = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
            return damped_sinusoid_l1_norm(sigma, frequency, direction @ B, direction @ shifted)

        coarse = np.linspace(0.0, np.pi, directions, endpoint=False)
        values = gains(coarse)
    else:

        def gains(angle: ArrayLike) -> FloatArray:
            angle = np.asarray(angle, dtype=float)
            rows = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
            return _real_modes_l1_2d(A, B, rows)

        coarse = np.linspace(0.0, np.pi, directions, endpoint=False)
        values = gains(coarse)
    best = int(np.argmax(values))
    spacing = coarse[1] - coarse[0]
    refined = minimize_bounded(
        lambda angle: -float(np.ravel(gains(angle))[0]),
        coarse[best] - spacing,
        coarse[best] + spacing,
        absolute_tolerance=1e-12,
    )
    return float(max(values[best], -refined.value))


def exponential_2d(A: ArrayLike, times: ArrayLike) -> FloatArray:
    """Return e^{At} of a 2×2 matrix for each time, in closed form.

    With μ = tr A/2, ν² = ((a11 − a22)/2)² + a12 a21 (the eigenvalues are μ ± ν) and
    N = A − μI, N² = ν²I, so (Putzer's formula)

        e^{At} = e^{μt} (cosh(νt) I + sinh(νt)/ν · N),

    with cos(ωt) and sin(ωt)/ω for complex eigenvalues (ν = jω) and I + tN at a repeated
    eigenvalue (ν = 0, the critically damped companion form). Both coefficients are even in
    ν, so the result is continuous in ν² through the repeated-root case. For real ν > 0 they
    are formed from e^{(μ+ν)t} and expm1(−2νt), so they neither overflow nor cancel.

    Parameters
    ----------
    A : array_like, shape (2, 2)
        State matrix, in 1/s.
    times : array_like, shape (m,) or scalar
        t in s.

    Returns
    -------
    ndarray, shape (m, 2, 2)
        e^{At} for each t.

    Examples
    --------
    >>> bool(np.allclose(exponential_2d([[0.0, 1.0], [-1.0, 0.0]], np.pi / 2)[0],
    ...                  [[0.0, 1.0], [-1.0, 0.0]]))
    True
    """
    A = np.asarray(A, dtype=float)
    if A.shape != (2, 2):
        raise ValueError("exponential_2d needs a 2x2 matrix")
    time = np.atleast_1d(np.asarray(times, dtype=float))
    mu = 0.5 * (A[0, 0] + A[1, 1])
    half_gap = 0.5 * (A[0, 0] - A[1, 1])
    nu_squared = half_gap * half_gap + A[0, 1] * A[1, 0]
    with np.errstate(over="ignore", invalid="ignore"):
        if nu_squared > 0.0:
            nu = float(np.sqrt(nu_squared))
            leading = np.exp((mu + nu) * time)
            even = leading * 0.5 * (1.0 + np.exp(-2.0 * nu * time))
            odd = leading * (-np.expm1(-2.0 * nu * time)) / (2.0 * nu)
        elif nu_squared < 0.0:
            omega = float(np.sqrt(-nu_squared))
            envelope = np.exp(mu * time)
            even = envelope * np.cos(omega * time)
            odd = envelope * np.sin(omega * time) / omega
        else:
            even = np.exp(mu * time)
            odd = time * even
    nilpotent_part = A - mu * np.eye(2)
    return even[:, None, None] * np.eye(2) + odd[:, None, None] * nilpotent_part


def free_response_peak(
    A: ArrayLike,
    initial_state: ArrayLike,
    C: ArrayLike,
    *,
    decay_exponent: float = 45.0,
    samples_per_time_constant: int = 24,
) -> float:
    """Return max over t ≥ 0 of |C e^{At} x(0)|, the peak of the free (unforced) response.

    The response is sampled up to the horizon decay_exponent/min|Re λ| (where it has decayed
    by about e^{−45}), and the largest sample is refined by Brent's bounded maximisation
    between its neighbours. Two-state responses use the closed-form :func:`exponential_2d`;
    larger ones propagate one :func:`scipy.linalg.expm` step.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Hurwitz state matrix.
    initial_state : array_like, shape (n,)
        x(0).
    C : array_like, shape (n,)
        Output row.

    Returns
    -------
    float
        The peak, in output units; ∞ if A is not Hurwitz and x(0) ≠ 0.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    state = np.asarray(initial_state, dtype=float).reshape(-1)
    row = np.asarray(C, dtype=float).reshape(-1)
    if not np.any(state):
        return 0.0
    eigenvalues = np.linalg.eigvals(A)
    if np.max(eigenvalues.real) >= 0.0:
        return float("inf")
    horizon = decay_exponent / -np.max(eigenvalues.real)
    count = int(np.ceil(horizon * np.max(np.abs(eigenvalues)) * samples_per_time_constant)) + 1
    count = min(count, 400_000)
    times = np.linspace(0.0, horizon, count)
    if A.shape == (2, 2):
        response = np.abs(exponential_2d(A, times) @ state @ row)

        def magnitude(time: float) -> float:
            return abs(float(row @ exponential_2d(A, time)[0] @ state))

    else:
        response = np.abs(_propagate_impulse_response(A, state, times[1] - times[0], count) @ row)

        def magnitude(time: float) -> float:
            return abs(float(row @ scipy.linalg.expm(A * time) @ state))

    best = int(np.argmax(response))
    if best == 0:
        return float(response[0])
    refined = minimize_bounded(
        lambda time: -magnitude(time),
        times[best - 1],
        times[min(best + 1, count - 1)],
        absolute_tolerance=1e-13 * horizon,
    )
    return float(max(response[best], -refined.value))
