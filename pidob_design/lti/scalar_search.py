"""Bounded one-dimensional minimisation (Brent's method) without loading scipy.optimize.

The bounds need a handful of scalar searches per axis: the decay rate of the invariant
ellipsoid, the worst direction of a two-state peak gain, the time of a free-response peak.
:func:`scipy.optimize.minimize_scalar` would cost more to import (about 0.15 s) than all
of that arithmetic, so this module carries the same algorithm: Brent's combination of golden-
section steps and parabolic interpolation on a bracket (R. P. Brent, *Algorithms for
Minimization without Derivatives*, 1973, ch. 5; the ``fmin`` of Forsythe, Malcolm and Moler,
*Computer Methods for Mathematical Computations*, 1977, §8.2), which is also what
``minimize_scalar(method="bounded")`` runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ScalarMinimum", "minimize_bounded"]

_GOLDEN_FRACTION = 0.5 * (3.0 - math.sqrt(5.0))
_SQRT_EPSILON = math.sqrt(2.220446049250313e-16)


@dataclass(frozen=True)
class ScalarMinimum:
    """The result of :func:`minimize_bounded`.

    Attributes
    ----------
    location : float
        The minimising argument found, inside the bracket.
    value : float
        The function's value there.
    evaluations : int
        How many times the function was called.
    """

    location: float
    value: float
    evaluations: int

    def to_dict(self) -> dict[str, float | int]:
        """Return the fields as plain numbers."""
        return {"location": self.location, "value": self.value, "evaluations": self.evaluations}


def minimize_bounded(
    function: Callable[[float], float],
    low: float,
    high: float,
    *,
    absolute_tolerance: float = 1e-10,
    max_evaluations: int = 500,
) -> ScalarMinimum:
    """Minimise a function of one variable on [low, high] by Brent's method.

    Golden-section steps keep the bracket shrinking; parabolic steps through the three best
    points give superlinear convergence near a smooth minimum. The search stops when the
    bracket around the best point is within 2·(√ε·|x| + tol/3) of it, so the location is
    accurate to about √ε relative (the value, at a smooth minimum, to about ε).

    Parameters
    ----------
    function : callable
        f(x) → float; ∞ is allowed (treated as larger than any finite value).
    low, high : float
        The bracket, low < high.
    absolute_tolerance : float
        The absolute part of the tolerance on the location, in the units of x.
    max_evaluations : int
        A cap on the number of function calls.

    Returns
    -------
    ScalarMinimum
        The best point found and its value. Where f has several local minima in the bracket
        the result is one of them, as for any bracketing method.

    Examples
    --------
    >>> result = minimize_bounded(lambda x: (x - 2.0) ** 2, 0.0, 5.0)
    >>> round(result.location, 8), result.value < 1e-15
    (2.0, True)
    """
    if not low < high:
        raise ValueError(f"minimize_bounded needs low < high, got [{low}, {high}]")
    a, b = float(low), float(high)
    x = w = v = a + _GOLDEN_FRACTION * (b - a)
    fx = fw = fv = float(function(x))
    evaluations = 1
    step = previous_step = 0.0
    while evaluations < max_evaluations:
        middle = 0.5 * (a + b)
        tolerance = _SQRT_EPSILON * abs(x) + absolute_tolerance / 3.0
        if abs(x - middle) <= 2.0 * tolerance - 0.5 * (b - a):
            break
        parabolic = False
        if abs(previous_step) > tolerance:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            older_step = previous_step
            previous_step = step
            if abs(p) < abs(0.5 * q * older_step) and q * (a - x) < p < q * (b - x):
                step = p / q
                trial = x + step
                if trial - a < 2.0 * tolerance or b - trial < 2.0 * tolerance:
                    step = tolerance if middle >= x else -tolerance
                parabolic = True
        if not parabolic:
            previous_step = (a - x) if x >= middle else (b - x)
            step = _GOLDEN_FRACTION * previous_step
        trial = x + (step if abs(step) >= tolerance else math.copysign(tolerance, step))
        f_trial = float(function(trial))
        evaluations += 1
        if f_trial <= fx:
            if trial >= x:
                a = x
            else:
                b = x
            v, fv, w, fw, x, fx = w, fw, x, fx, trial, f_trial
        else:
            if trial < x:
                a = trial
            else:
                b = trial
            if f_trial <= fw or w == x:
                v, fv, w, fw = w, fw, trial, f_trial
            elif f_trial <= fv or v in (x, w):
                v, fv = trial, f_trial
    return ScalarMinimum(location=x, value=fx, evaluations=evaluations)
