"""Stability intervals of one axis's loop: inertia-model error ε, motor lag and sample period.

**Inertia-model error (exact).** The closed-loop matrix is affine in μ = 1/(1 + ε)
(docs/theory.md §10; :mod:`pidob_design.lti.loop_model`), A(μ) = A₀ + μ A₁ with A₁ of rank one,
so its characteristic polynomial is p(λ; μ) = p₀(λ) + μ p₁(λ). A pole crosses the stability
boundary only where p₀(λ) + μ p₁(λ) = 0 for a real μ and λ on the boundary: λ = jω
(continuous), or z = e^{jθ} (sampled; mapped to the imaginary axis by z = (1 + w)/(1 − w), with
z = −1 checked on its own). On the boundary μ = −p₀/p₁ must be real, which makes
Im(p₁ conj p₀) = 0 a real polynomial in ω whose real roots give every candidate μ. Each
candidate is polished by bisection on the spectral abscissa (or radius) and kept as an end of
the interval only if the loop is unstable just beyond it (a pole that touches the boundary
and returns does not end the interval).

**Motor lag and sample period.** These enter the sampled loop through matrix exponentials, not
affinely; the interval is found by stepping the parameter outward from the design value by
8 % steps until the loop is unstable, then refined by Brent's method (relative tolerance
1e-10); the lower end is searched in steps of 30 % down to 10⁻³ × the design value. A lower
end of 0 means stable there and in the limit of no lag (T_m → 0) or of continuous time
(T → 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial

from pidob_design.lti.loop_margins import bilinear_polynomial, imaginary_axis_parts
from pidob_design.lti.loop_model import AxisLoop
from pidob_design.lti.root_search import find_root

__all__ = [
    "StabilityInterval",
    "epsilon_crossings",
    "epsilon_interval",
    "motor_lag_interval",
    "sample_period_interval",
]

_STEP_UP = 1.08
_STEP_DOWN = 0.7
_RELATIVE_TOLERANCE = 1e-10


@dataclass(frozen=True)
class StabilityInterval:
    """The connected interval of a parameter, around the design value, with a stable loop.

    Attributes
    ----------
    parameter : str
        ``"epsilon"`` (dimensionless), ``"motor_time_constant"`` (s) or ``"sample_period"`` (s).
    nominal : float
        The design value the interval contains.
    low, high : float
        Ends of the open interval; ``-1`` (ε), ``0`` (lag, period) or ``inf`` when the loop
        stays stable up to the edge of the parameter's domain or the search range.
    searched_to : float
        Largest value tried when ``high`` is infinite (for lag and period; inf for ε, whose
        crossings are all found exactly).
    """

    parameter: str
    nominal: float
    low: float
    high: float
    searched_to: float = math.inf

    @property
    def headroom(self) -> float:
        """How many times the physical quantity may grow (or shrink) before instability.

        ε: min((1 + high), 1/(1 + low)), the factor Ĵ/J may be off by; lag and period:
        high / nominal (inf when the design has none).
        """
        if math.isnan(self.low):
            return math.nan
        if self.parameter == "epsilon":
            up = 1.0 + self.high if math.isfinite(self.high) else math.inf
            down = 1.0 / (1.0 + self.low) if self.low > -1.0 else math.inf
            return min(up, down)
        if self.nominal <= 0.0:
            return math.inf
        return self.high / self.nominal


def epsilon_crossings(loop: AxisLoop) -> list[float]:
    """Every ε > −1 at which a closed-loop pole lies on the stability boundary.

    Parameters
    ----------
    loop : AxisLoop
        The axis (its own ε is ignored).

    Returns
    -------
    list of float
        Sorted candidate ε values (unpolished).
    """
    base = loop.with_changes(epsilon=0.0)
    closed = base.matrices().closed_loop_matrix
    # μ = 0 would be ε = ∞: build A₀ and A₁ from μ = 1 and μ = 2 (ε = 0 and −1/2)
    doubled = base.with_changes(epsilon=-0.5).matrices().closed_loop_matrix
    slope = doubled - closed
    constant = closed - slope
    scale = max(float(np.max(np.abs(np.linalg.eigvals(closed)))), 1e-9)
    if loop.sampled:
        scale = 1.0
    # ascending coefficients of det(λ I − A) with λ measured in units of ``scale``
    p0 = np.poly(constant / scale)[::-1]
    p1 = np.poly((constant + slope) / scale)[::-1] - p0
    if loop.sampled:
        q0, q1 = bilinear_polynomial(p0), bilinear_polynomial(p1)
        values = (
            [-polynomial.polyval(-1.0, p0) / polynomial.polyval(-1.0, p1)]
            if polynomial.polyval(-1.0, p1)
            else []
        )
    else:
        q0, q1 = p0, p1
        values = []
    r0, i0 = imaginary_axis_parts(q0)
    r1, i1 = imaginary_axis_parts(q1)
    condition = polynomial.polysub(polynomial.polymul(r0, i1), polynomial.polymul(i0, r1))
    condition = polynomial.polytrim(condition, tol=1e-14 * max(np.max(np.abs(condition)), 1e-300))
    roots = polynomial.polyroots(condition) if condition.size > 1 else np.array([0.0])
    for root in np.append(roots, 0.0):
        if abs(root.imag) > 1e-6 * max(1.0, abs(root.real)):
            continue
        omega = abs(root.real)
        denominator = polynomial.polyval(1j * omega, q1)
        if abs(denominator) < 1e-300:
            continue
        values.append((-polynomial.polyval(1j * omega, q0) / denominator).real)
    crossings: list[float] = []
    for value in sorted(1.0 / mu - 1.0 for mu in values if mu > 0.0 and math.isfinite(mu)):
        if not crossings or not math.isclose(value, crossings[-1], rel_tol=1e-9, abs_tol=1e-12):
            crossings.append(float(value))
    return crossings


def _polish(measure: Callable[[float], float], guess: float, lower_limit: float) -> float:
    """Refine a root of ``measure`` near ``guess`` by Brent's method when a small bracket exists."""
    for width in (1e-9, 1e-7, 1e-5, 1e-3):
        step = width * max(1.0, abs(guess))
        low, high = max(guess - step, lower_limit + 1e-12), guess + step
        try:
            f_low, f_high = measure(low), measure(high)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if f_low == 0.0:
            return low
        if f_low * f_high < 0.0:
            return float(
                find_root(
                    measure,
                    low,
                    high,
                    absolute_tolerance=1e-15,
                    relative_tolerance=_RELATIVE_TOLERANCE,
                )
            )
    return guess


def epsilon_interval(loop: AxisLoop) -> StabilityInterval:
    """The interval of ε around 0 (Ĵ = J) for which the loop is stable, from exact crossings.

    Returns ``low = high = nan`` when the loop is not stable at ε = 0.
    """

    def measure(epsilon: float) -> float:
        return loop.with_changes(epsilon=epsilon).stability_measure()

    if measure(0.0) >= 0.0:
        return StabilityInterval("epsilon", 0.0, math.nan, math.nan)
    crossings = [_polish(measure, value, -1.0) for value in epsilon_crossings(loop)]
    above = sorted(value for value in crossings if value > 0.0)
    below = sorted((value for value in crossings if value < 0.0), reverse=True)
    high = math.inf
    for index, value in enumerate(above):
        beyond = above[index + 1] if index + 1 < len(above) else 2.0 * value + 1.0
        if measure(0.5 * (value + beyond)) >= 0.0:
            high = value
            break
    low = -1.0
    for index, value in enumerate(below):
        beyond = below[index + 1] if index + 1 < len(below) else -1.0
        if measure(0.5 * (value + beyond)) >= 0.0:
            low = value
            break
    return StabilityInterval("epsilon", 0.0, low, high)


def _outward(
    measure: Callable[[float], float], start: float, limit: float, factor: float
) -> tuple[float, float | None]:
    """Step ``start`` by ``factor`` towards ``limit``; return (last stable, first unstable)."""
    stable = start
    value = start
    while (factor > 1.0 and value < limit) or (factor < 1.0 and value > limit):
        value = value * factor
        if measure(value) >= 0.0:
            return stable, value
        stable = value
    return stable, None


def _bisect(measure: Callable[[float], float], stable: float, unstable: float) -> float:
    """The boundary between a stable and an unstable value (Brent's method on the measure)."""
    return float(
        find_root(
            measure,
            min(stable, unstable),
            max(stable, unstable),
            relative_tolerance=_RELATIVE_TOLERANCE,
        )
    )


def _scanned_interval(
    parameter: str,
    measure: Callable[[float], float],
    nominal: float,
    start: float,
    lowest: float,
    highest: float,
    zero_stable: bool,
) -> StabilityInterval:
    if measure(start) >= 0.0:
        return StabilityInterval(parameter, nominal, math.nan, math.nan)
    stable, unstable = _outward(measure, start, highest, _STEP_UP)
    high = math.inf if unstable is None else _bisect(measure, stable, unstable)
    searched_to = highest if unstable is None else high
    low = 0.0
    if nominal > 0.0:
        stable, unstable = _outward(measure, start, lowest, _STEP_DOWN)
        if unstable is not None:
            low = _bisect(measure, stable, unstable)
        elif not zero_stable:
            low = stable
    return StabilityInterval(parameter, nominal, low, high, searched_to)


def _time_scale(loop: AxisLoop) -> float:
    """The fastest closed-loop time constant of the lag-free continuous loop, in s."""
    base = loop.with_changes(motor_time_constant=0.0, sample_period=None, computation_delay=0.0)
    fastest = float(np.max(np.abs(base.closed_loop_poles())))
    return 1.0 / max(fastest, 1e-9)


def motor_lag_interval(loop: AxisLoop) -> StabilityInterval:
    """The interval of motor time constants T_m (s) around the design's with a stable loop.

    Stepped from the design's T_m (or, without a lag, from 10⁻² × the fastest loop time
    constant) up to 10⁴ × that time constant, and down towards no lag.
    """
    scale = _time_scale(loop)
    nominal = loop.motor_time_constant

    def measure(value: float) -> float:
        return loop.with_changes(motor_time_constant=value).stability_measure()

    zero_stable = measure(0.0) < 0.0 if nominal > 0.0 else True
    start = nominal if nominal > 0.0 else 1e-2 * scale
    return _scanned_interval(
        "motor_time_constant", measure, nominal, start, 1e-3 * start, 1e4 * scale, zero_stable
    )


def sample_period_interval(loop: AxisLoop) -> StabilityInterval:
    """The interval of sample periods T (s) around the design's with a stable loop.

    A computation delay is kept as a fraction of the period. Stepped from the design's T (or,
    for a continuous design, from 10⁻² × the fastest loop time constant) up to 10⁴ × that time
    constant, and down towards continuous time.
    """
    scale = _time_scale(loop)
    nominal = loop.sample_period or 0.0
    delay_ratio = loop.computation_delay / nominal if nominal > 0.0 else 0.0

    def measure(value: float) -> float:
        return loop.with_changes(
            sample_period=value, computation_delay=delay_ratio * value
        ).stability_measure()

    continuous = loop.with_changes(sample_period=None, computation_delay=0.0)
    zero_stable = continuous.is_stable()
    start = nominal if nominal > 0.0 else 1e-2 * scale
    return _scanned_interval(
        "sample_period", measure, nominal, start, 1e-3 * start, 1e4 * scale, zero_stable
    )
