"""A bracketed scalar root (Brent's method) without loading scipy.optimize.

The loop analysis refines a few hundred crossings and stability boundaries per design: the
phase and gain crossovers of the margins and the ends of the motor-lag and sample-period
intervals. Importing :mod:`scipy.optimize` for :func:`scipy.optimize.brentq` costs about
0.3 s, more than all of that arithmetic, so this module carries the same algorithm (as
:mod:`pidob_design.lti.scalar_search` does for the minimisation): Brent's combination of
bisection, secant and inverse quadratic interpolation on a sign-changing bracket (R. P. Brent,
*Algorithms for Minimization without Derivatives*, 1973, ch. 4), in the arrangement of
scipy's ``brentq`` (the tests compare the two).
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["find_root"]


def find_root(
    function: Callable[[float], float],
    low: float,
    high: float,
    *,
    absolute_tolerance: float = 2e-12,
    relative_tolerance: float = 8.881784197001252e-16,
    max_evaluations: int = 200,
) -> float:
    """Return a root of ``function`` in [low, high], where it changes sign, by Brent's method.

    Parameters
    ----------
    function : callable
        f(x) → float, continuous on the bracket.
    low, high : float
        The bracket; f(low) and f(high) must not have the same strict sign.
    absolute_tolerance, relative_tolerance : float
        The root is located to within ``absolute_tolerance + relative_tolerance·|x|`` (the
        meaning of ``xtol`` and ``rtol`` in :func:`scipy.optimize.brentq`).
    max_evaluations : int
        A cap on the number of function calls.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        When f(low) and f(high) have the same sign.
    RuntimeError
        When the tolerance is not met within ``max_evaluations`` calls.

    Examples
    --------
    >>> round(find_root(lambda x: x * x - 2.0, 0.0, 2.0), 12)
    1.414213562373
    """
    previous, current = float(low), float(high)
    f_previous, f_current = float(function(previous)), float(function(current))
    if f_previous * f_current > 0.0:
        raise ValueError(f"find_root needs a sign change on [{low}, {high}]")
    if f_previous == 0.0:
        return previous
    if f_current == 0.0:
        return current
    block, f_block = previous, f_previous
    step = previous_step = current - previous
    for _ in range(max_evaluations - 2):
        if (
            f_previous != 0.0
            and f_current != 0.0
            and (math.copysign(1.0, f_previous) != math.copysign(1.0, f_current))
        ):
            block, f_block = previous, f_previous
            step = previous_step = current - previous
        if abs(f_block) < abs(f_current):
            previous, current, block = current, block, current
            f_previous, f_current, f_block = f_current, f_block, f_current
        tolerance = 0.5 * (absolute_tolerance + relative_tolerance * abs(current))
        bisection = 0.5 * (block - current)
        if f_current == 0.0 or abs(bisection) < tolerance:
            return current
        if abs(previous_step) > tolerance and abs(f_current) < abs(f_previous):
            if previous == block:
                numerator = -f_current * (current - previous)
                denominator = f_current - f_previous
            else:
                slope_previous = (f_previous - f_current) / (previous - current)
                slope_block = (f_block - f_current) / (block - current)
                numerator = -f_current * (f_block * slope_block - f_previous * slope_previous)
                denominator = slope_block * slope_previous * (f_block - f_previous)
            # an underflowed denominator is an infinite step, which bisection replaces
            trial = numerator / denominator if denominator != 0.0 else math.inf
            if 2.0 * abs(trial) < min(abs(previous_step), 3.0 * abs(bisection) - tolerance):
                previous_step, step = step, trial
            else:
                previous_step = step = bisection
        else:
            previous_step = step = bisection
        previous, f_previous = current, f_current
        current += step if abs(step) > tolerance else math.copysign(tolerance, bisection)
        f_current = float(function(current))
    raise RuntimeError(
        f"find_root did not converge in {max_evaluations} evaluations on [{low}, {high}]"
    )
