"""Brent's bracketed root against closed-form roots and scipy.optimize.brentq.

References: roots known in closed form (√2, the Dottie number where cos x = x, ln 1e-8,
atan(x − 0.3) at 0.3, ln x at 1, a root at the bracket end, a steep tanh);
scipy.optimize.brentq, the same algorithm, at the same tolerances, which must give the very
same float after the same number of evaluations.
"""

from __future__ import annotations

import math

import pytest
import scipy.optimize

from pidob_design.lti.root_search import find_root

DOTTIE = 0.7390851332151607  # the real root of cos x = x
CASES = {
    "sqrt-2": (lambda x: x * x - 2.0, 0.0, 2.0, math.sqrt(2.0)),
    "dottie": (lambda x: math.cos(x) - x, 0.0, 1.0, DOTTIE),
    "exponential": (lambda x: math.exp(x) - 1e-8, -30.0, 5.0, math.log(1e-8)),
    "arctangent": (lambda x: math.atan(x - 0.3), -1e3, 1e4, 0.3),
    "logarithm": (math.log, 1e-9, 20.0, 1.0),
    "bracket-end": (lambda x: x - 3.0, 3.0, 5.0, 3.0),
    "steep-tanh": (lambda x: math.tanh(50.0 * (x - 0.123)), -1.0, 1.0, 0.123),
}
TOLERANCES = [(2e-12, 8.881784197001252e-16), (1e-14, 1e-13), (1e-15, 1e-10)]


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_finds_the_known_root(case) -> None:
    function, low, high, root = case
    result = find_root(function, low, high, absolute_tolerance=1e-14, relative_tolerance=1e-13)
    assert result == pytest.approx(root, rel=1e-12, abs=1e-13)


@pytest.mark.parametrize("tolerances", TOLERANCES, ids=["default", "margins", "intervals"])
@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_is_scipy_brentq_to_the_last_bit(case, tolerances) -> None:
    function, low, high, _ = case
    absolute, relative = tolerances
    calls = []

    def counted(x: float) -> float:
        calls.append(x)
        return function(x)

    result = find_root(counted, low, high, absolute_tolerance=absolute, relative_tolerance=relative)
    reference, outcome = scipy.optimize.brentq(
        function, low, high, xtol=absolute, rtol=relative, full_output=True
    )
    assert result == reference
    assert len(calls) == outcome.function_calls


def test_converges_where_interpolation_underflows() -> None:
    # x⁹ near its root underflows the extrapolation's denominator; bisection takes over
    result = find_root(
        lambda x: x**9, -1.0, 0.5, absolute_tolerance=1e-14, relative_tolerance=1e-13
    )
    assert abs(result) < 1e-13


def test_refuses_a_bracket_without_a_sign_change_and_reports_non_convergence() -> None:
    with pytest.raises(ValueError, match="sign change"):
        find_root(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="did not converge in 5 evaluations"):
        find_root(math.atan, -1e3, 1e4, max_evaluations=5)
