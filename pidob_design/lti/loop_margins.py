"""Stability margins of one axis's loop broken at the torque input.

Gain margin, phase margin and the crossover frequencies follow python-control's
:func:`control.stability_margins` conventions for the loop transfer L (so a gain margin below 1
is a gain-reduction margin: the loop goes unstable when its gain is *lowered* by that factor),
computed here with numpy alone (:func:`loop_crossings`): every sign change of Im L (with
Re L < 0) and of log |L| on :func:`frequency_grid`, and every real root of the crossing
polynomials of L = N/D (Im N conj D = 0 and |N|² − |D|² = 0 on the imaginary axis, or on the
unit circle through the bilinear map), each refined on L itself by Brent's method
(:mod:`pidob_design.lti.root_search`).
The delay margin is the smallest φᵢ/ωᵢ over every gain crossover ωᵢ (|L(jωᵢ)| = 1) with phase
margin φᵢ wrapped into [0, 2π): the pure delay that first puts a closed-loop pole on the
stability boundary. The sensitivity peak Ms = max |1/(1 + L)| and the complementary peak
Mt = max |L/(1 + L)| are located on a logarithmic frequency grid and refined by a bounded
scalar search; for a sampled loop the frequencies run up to the Nyquist frequency π/T.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial
from numpy.typing import NDArray

from pidob_design.lazy import lazy_import
from pidob_design.lti.root_search import find_root
from pidob_design.lti.scalar_search import minimize_bounded

__all__ = [
    "LoopCrossings",
    "LoopMargins",
    "StateSpace",
    "bilinear_polynomial",
    "frequency_grid",
    "frequency_values",
    "imaginary_axis_parts",
    "loop_crossings",
    "loop_margins",
    "peak_magnitude",
]

scipy_linalg = lazy_import("scipy.linalg")

Array = NDArray[np.float64]

_GRID_POINTS = 2000


@dataclass(frozen=True)
class StateSpace:
    """A SISO state-space system ξ' = A ξ + B u, y = C ξ + D u (numpy arrays).

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (n, n), (n, 1), (1, n), (1, 1).
    sample_period : float or None
        T in s (ξ' = ξₖ₊₁); ``None`` for continuous time (ξ' = ξ̇).
    """

    A: Array
    B: Array
    C: Array
    D: Array
    sample_period: float | None = None

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of A: s-plane (rad/s) or z-plane."""
        return np.linalg.eigvals(self.A).astype(complex)

    def zeros(self) -> NDArray[np.complex128]:
        """Transmission zeros: finite eigenvalues of the pencil ([[A, B], [C, D]], diag(I, 0))."""
        size = self.A.shape[0]
        pencil = np.block([[self.A, self.B], [self.C, self.D]])
        mass = np.zeros_like(pencil)
        mass[:size, :size] = np.eye(size)
        values = scipy_linalg.eigvals(pencil, mass)
        return values[np.isfinite(values)].astype(complex)

    def polynomials(self) -> tuple[Array, Array]:
        """(N, D) with G = N/D, ascending coefficients: D = det(sI − A) and
        N = det(sI − A + BC) − D + D₀ D, since det(sI − A + BC) = D (1 + C(sI − A)⁻¹B)."""
        denominator = np.poly(self.A)[::-1].real
        closed = np.poly(self.A - self.B @ self.C)[::-1].real
        numerator = closed - denominator + float(self.D[0, 0]) * denominator
        return numerator, denominator


def bilinear_polynomial(coefficients: Array, degree: int | None = None) -> Array:
    """q(w) = (1 − w)ⁿ p((1 + w)/(1 − w)) for p of degree ≤ n (ascending coefficients).

    z = (1 + w)/(1 − w) maps the unit circle to the imaginary axis (z = e^{jθ} ↔ w = j tan(θ/2)),
    so that the z-plane stability boundary becomes the s-plane one. ``degree`` is n (default:
    that of p); two polynomials of one ratio take the same n.
    """
    degree = coefficients.size - 1 if degree is None else degree
    result = np.zeros(degree + 1)
    for power, value in enumerate(coefficients):
        term = polynomial.polymul(
            polynomial.polypow([1.0, 1.0], power), polynomial.polypow([1.0, -1.0], degree - power)
        )
        result[: term.size] += value * term
    return result


def imaginary_axis_parts(coefficients: Array) -> tuple[Array, Array]:
    """Real polynomials R, I in ω with p(jω) = R(ω) + j I(ω) (ascending coefficients)."""
    rotation = 1j ** np.arange(coefficients.size)
    return (coefficients * rotation).real, (coefficients * rotation).imag


@dataclass(frozen=True)
class LoopMargins:
    """Classical margins of one loop.

    Attributes
    ----------
    gain_margin : float
        As :func:`control.stability_margins` returns it (inf when the phase never crosses
        −180°), dimensionless.
    phase_margin : float
        In degrees (inf when |L| never crosses 1).
    phase_crossover_frequency : float
        Frequency of the gain margin, rad/s (nan when none).
    crossover_frequency : float
        Gain-crossover frequency of the phase margin, rad/s (nan when none).
    delay_margin : float
        Smallest pure delay that destabilises the loop, s (inf when |L| never crosses 1).
    sensitivity_peak : float
        Ms = max |S(jω)|, S = 1/(1 + L), dimensionless.
    sensitivity_peak_frequency : float
        Where Ms is reached, rad/s.
    complementary_peak : float
        Mt = max |T(jω)|, T = L/(1 + L), dimensionless.
    complementary_peak_frequency : float
        Where Mt is reached, rad/s.
    """

    gain_margin: float
    phase_margin: float
    phase_crossover_frequency: float
    crossover_frequency: float
    delay_margin: float
    sensitivity_peak: float
    sensitivity_peak_frequency: float
    complementary_peak: float
    complementary_peak_frequency: float


def frequency_grid(system: StateSpace, points: int = _GRID_POINTS) -> Array:
    """Logarithmic grid from 10⁻³ × the slowest to 10³ × the fastest pole or zero, rad/s.

    For a sampled system (sample period T) the grid stops just below π/T.
    """
    period = system.sample_period
    roots = np.concatenate((system.poles(), system.zeros()))
    if period:
        roots = np.log(roots[np.abs(roots) > 1e-12].astype(complex)) / period
    sizes = np.abs(roots)
    sizes = sizes[(sizes > 1e-9) & np.isfinite(sizes)]
    low = 1e-3 * (sizes.min() if sizes.size else 1.0)
    high = 1e3 * (sizes.max() if sizes.size else 1.0)
    if period:
        high = min(high, math.pi / period * (1.0 - 1e-9))
        low = min(low, high * 1e-6)
    return np.logspace(math.log10(low), math.log10(high), points)


def frequency_values(system: StateSpace, frequencies: Array) -> NDArray[np.complex128]:
    """G(jω) (or G(e^{jωT}) when sampled) of a SISO state-space system, by linear solves."""
    frequencies = np.asarray(frequencies, dtype=float)
    points = 1j * frequencies
    if system.sample_period:
        points = np.exp(points * system.sample_period)
    size = system.A.shape[0]
    shifted = points[:, None, None] * np.eye(size) - system.A[None, :, :]
    right = np.broadcast_to(system.B[:, :1], (points.size, size, 1))
    states = np.linalg.solve(shifted, right)[..., 0]
    return states @ system.C[0] + system.D[0, 0]


def _refined_peak(
    magnitude_at: Callable[[Array], Array], grid: Array, magnitude: Array
) -> tuple[float, float]:
    """(max, argmax ω) of a magnitude known on ``grid``, refined between the grid neighbours
    of the grid maximum by a bounded Brent search (never below the grid maximum)."""
    index = int(np.argmax(magnitude))
    low = grid[max(index - 1, 0)]
    high = grid[min(index + 1, grid.size - 1)]
    if high <= low:
        return float(magnitude[index]), float(grid[index])

    def negative(log_frequency: float) -> float:
        return -float(magnitude_at(np.array([math.exp(log_frequency)]))[0])

    search = minimize_bounded(negative, math.log(low), math.log(high), absolute_tolerance=1e-10)
    if -search.value > magnitude[index]:
        return float(-search.value), float(math.exp(search.location))
    return float(magnitude[index]), float(grid[index])


def peak_magnitude(system: StateSpace, frequencies: Array | None = None) -> tuple[float, float]:
    """Return (max |G(jω)|, argmax ω in rad/s) of a SISO system, grid then bounded refinement.

    Parameters
    ----------
    system : StateSpace
        SISO, continuous or sampled.
    frequencies : ndarray, optional
        Grid in rad/s; default :func:`frequency_grid`.
    """
    grid = frequency_grid(system) if frequencies is None else np.asarray(frequencies, dtype=float)

    def magnitude_at(points: Array) -> Array:
        return np.abs(frequency_values(system, points))

    return _refined_peak(magnitude_at, grid, magnitude_at(grid))


def _refined_roots(function, grid: Array, values: Array, candidates: Array) -> list[float]:
    """Roots of ``function`` (of log ω) from sign changes of ``values`` on ``grid`` and near
    ``candidates``, each refined by brentq."""
    logs = np.log(grid)
    brackets = [
        (logs[index], logs[index + 1])
        for index in np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
    ]
    for candidate in np.atleast_1d(candidates):
        if np.isfinite(candidate) and grid[0] <= candidate <= grid[-1]:
            centre = math.log(float(candidate))
            brackets.append((max(centre - 0.05, logs[0]), min(centre + 0.05, logs[-1])))
    roots: list[float] = []
    for low, high in brackets:
        try:
            f_low, f_high = function(low), function(high)
        except np.linalg.LinAlgError:
            continue
        if not (np.isfinite(f_low) and np.isfinite(f_high)) or f_low * f_high > 0.0:
            continue
        root = math.exp(
            find_root(function, low, high, absolute_tolerance=1e-14, relative_tolerance=1e-13)
        )
        if not any(math.isclose(root, known, rel_tol=1e-8) for known in roots):
            roots.append(root)
    return sorted(roots)


def _positive_real_roots(coefficients: Array) -> Array:
    """Real roots > 0 of a polynomial (ascending coefficients), loosely: they are candidates."""
    scale = float(np.max(np.abs(coefficients))) if coefficients.size else 0.0
    trimmed = polynomial.polytrim(coefficients, tol=1e-14 * scale) if scale > 0.0 else []
    if len(trimmed) < 2:
        return np.array([])
    roots = polynomial.polyroots(trimmed)
    real = roots.real[np.abs(roots.imag) <= 1e-6 * np.maximum(1.0, np.abs(roots.real))]
    return real[real > 0.0]


def _candidate_crossings(system: StateSpace) -> tuple[Array, Array]:
    """(phase, gain) crossover candidates in rad/s: the real roots of Im N conj D = 0 and of
    |N|² − |D|² = 0 along the stability boundary (in w = j tan(ωT/2) when sampled)."""
    numerator, denominator = system.polynomials()
    period = system.sample_period
    if period:
        degree = denominator.size - 1
        numerator = bilinear_polynomial(numerator, degree)
        denominator = bilinear_polynomial(denominator, degree)
    real_n, imaginary_n = imaginary_axis_parts(numerator)
    real_d, imaginary_d = imaginary_axis_parts(denominator)
    phase_condition = polynomial.polysub(
        polynomial.polymul(imaginary_n, real_d), polynomial.polymul(real_n, imaginary_d)
    )
    gain_condition = polynomial.polysub(
        polynomial.polyadd(
            polynomial.polymul(real_n, real_n), polynomial.polymul(imaginary_n, imaginary_n)
        ),
        polynomial.polyadd(
            polynomial.polymul(real_d, real_d), polynomial.polymul(imaginary_d, imaginary_d)
        ),
    )
    phase, gain = _positive_real_roots(phase_condition), _positive_real_roots(gain_condition)
    if period:
        phase, gain = 2.0 * np.arctan(phase) / period, 2.0 * np.arctan(gain) / period
    return phase, gain


@dataclass(frozen=True)
class LoopCrossings:
    """Every phase crossover (L on the negative real axis) and gain crossover (|L| = 1).

    Attributes
    ----------
    phase_crossover_frequencies : ndarray
        ω in rad/s where Im L = 0 and Re L < 0, ascending.
    gain_margins : ndarray
        1/|L| there (dimensionless).
    gain_crossover_frequencies : ndarray
        ω in rad/s where |L| = 1, ascending.
    phase_margins : ndarray
        ∠L + 180° there, wrapped into [−180°, 180°) as python-control does, in degrees.
    """

    phase_crossover_frequencies: Array
    gain_margins: Array
    gain_crossover_frequencies: Array
    phase_margins: Array

    def gain_margin(self) -> tuple[float, float]:
        """(gain margin, its frequency in rad/s): the one closest to 1 in log terms; (inf, nan)
        when the phase never crosses −180°."""
        finite = np.isfinite(self.gain_margins) & (self.gain_margins > 0)
        if not finite.any():
            return math.inf, math.nan
        distance = np.where(
            finite, np.abs(np.log(np.where(finite, self.gain_margins, 1.0))), np.inf
        )
        index = int(np.argmin(distance))
        return float(self.gain_margins[index]), float(self.phase_crossover_frequencies[index])

    def phase_margin(self) -> tuple[float, float]:
        """(phase margin in degrees, crossover in rad/s): the smallest in magnitude; (inf, nan)
        when |L| never crosses 1."""
        if not self.phase_margins.size:
            return math.inf, math.nan
        index = int(np.argmin(np.abs(self.phase_margins)))
        return float(self.phase_margins[index]), float(self.gain_crossover_frequencies[index])

    def delay_margin(self) -> float:
        """min φᵢ/ωᵢ over all gain crossovers, φᵢ wrapped into [0, 2π), in s; inf when none."""
        best = math.inf
        for phase, frequency in zip(
            self.phase_margins, self.gain_crossover_frequencies, strict=True
        ):
            if np.isfinite(phase) and frequency > 0.0:
                best = min(best, math.radians(float(phase)) % (2.0 * math.pi) / float(frequency))
        return best


def loop_crossings(loop: StateSpace) -> LoopCrossings:
    """Every phase and gain crossover of a SISO loop transfer L, refined on L itself.

    Grid sign changes find every crossing that is at least a grid step (0.6 % in ω) from the
    next; the polynomial candidates find pairs closer than that.
    """
    grid = frequency_grid(loop)
    return _crossings(loop, grid, frequency_values(loop, grid))


def _crossings(loop: StateSpace, grid: Array, response: NDArray[np.complex128]) -> LoopCrossings:
    """:func:`loop_crossings` from L's ``response`` on ``grid``."""
    candidates_phase, candidates_gain = _candidate_crossings(loop)

    def value_at(log_frequency: float) -> complex:
        return complex(frequency_values(loop, np.array([math.exp(log_frequency)]))[0])

    def imaginary(log_frequency: float) -> float:
        return value_at(log_frequency).imag

    def log_gain(log_frequency: float) -> float:
        value = abs(value_at(log_frequency))
        return math.log(value) if value > 0.0 else -math.inf

    phase_frequencies = np.array(
        [
            frequency
            for frequency in _refined_roots(imaginary, grid, response.imag, candidates_phase)
            if value_at(math.log(frequency)).real < 0.0
        ]
    )
    with np.errstate(divide="ignore"):
        grid_gain = np.log(np.abs(response))
    crossovers = np.array(_refined_roots(log_gain, grid, grid_gain, candidates_gain))
    at_phase = frequency_values(loop, phase_frequencies) if phase_frequencies.size else np.array([])
    at_gain = frequency_values(loop, crossovers) if crossovers.size else np.array([])
    with np.errstate(divide="ignore"):
        gains = 1.0 / np.abs(at_phase)
    phases = np.remainder(np.angle(at_gain, deg=True), 360.0) - 180.0
    return LoopCrossings(phase_frequencies, gains, crossovers, phases)


def loop_margins(loop: StateSpace) -> LoopMargins:
    """Margins, delay margin and sensitivity peaks of a SISO loop transfer L.

    Parameters
    ----------
    loop : StateSpace
        L, strictly proper, with the loop closed by unit negative feedback.

    Returns
    -------
    LoopMargins
    """
    grid = frequency_grid(loop)
    response = frequency_values(loop, grid)
    crossings = _crossings(loop, grid, response)
    gain, phase_frequency = crossings.gain_margin()
    phase, crossover = crossings.phase_margin()

    def sensitivity(values: NDArray[np.complex128]) -> Array:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.abs(1.0 / (1.0 + values))

    def complementary(values: NDArray[np.complex128]) -> Array:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.abs(values / (1.0 + values))

    # S = 1/(1 + L) and T = L/(1 + L) from L itself: one frequency response for all three
    sensitivity_peak, sensitivity_frequency = _refined_peak(
        lambda points: sensitivity(frequency_values(loop, points)), grid, sensitivity(response)
    )
    complementary_peak, complementary_frequency = _refined_peak(
        lambda points: complementary(frequency_values(loop, points)),
        grid,
        complementary(response),
    )
    return LoopMargins(
        gain_margin=gain,
        phase_margin=phase,
        phase_crossover_frequency=phase_frequency,
        crossover_frequency=crossover,
        delay_margin=crossings.delay_margin(),
        sensitivity_peak=sensitivity_peak,
        sensitivity_peak_frequency=sensitivity_frequency,
        complementary_peak=complementary_peak,
        complementary_peak_frequency=complementary_frequency,
    )
