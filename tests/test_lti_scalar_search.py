"""Brent's bounded minimisation against closed-form minima and scipy.optimize.minimize_scalar.

References: minima known in closed form (a parabola, cos on [0, 6] at π, |x − 1.3|, x e^x at
−1, a monotone function at its bracket end); scipy.optimize.minimize_scalar(method="bounded"),
the same algorithm (Forsythe, Malcolm and Moler's fmin), at the same tolerance.
"""

from __future__ import annotations

import math

import pytest
import scipy.optimize

from pidob_design.lti.scalar_search import minimize_bounded

CASES = {
    "parabola": (lambda x: (x - 2.0) ** 2 + 1.0, 0.0, 5.0, 2.0, 1.0),
    "cosine": (math.cos, 0.0, 6.0, math.pi, -1.0),
    "kink": (lambda x: abs(x - 1.3), 0.0, 3.0, 1.3, 0.0),
    "x-exp-x": (lambda x: x * math.exp(x), -4.0, 2.0, -1.0, -math.exp(-1.0)),
    "monotone": (lambda x: x, 0.0, 1.0, 0.0, 0.0),
    "infinite-part": (lambda x: math.inf if x < 1.0 else (x - 1.5) ** 2, 0.0, 3.0, 1.5, 0.0),
}


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_finds_the_known_minimum(case) -> None:
    function, low, high, location, value = case
    result = minimize_bounded(function, low, high, absolute_tolerance=1e-10)
    assert low <= result.location <= high
    assert result.location == pytest.approx(location, rel=0.0, abs=5e-8)
    assert result.value == pytest.approx(value, rel=1e-14, abs=5e-8)
    assert result.value == function(result.location)


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_agrees_with_scipy_minimize_scalar(case) -> None:
    function, low, high, _, _ = case
    result = minimize_bounded(function, low, high, absolute_tolerance=1e-10)
    reference = scipy.optimize.minimize_scalar(
        function, bounds=(low, high), method="bounded", options={"xatol": 1e-10}
    )
    assert result.location == pytest.approx(reference.x, rel=0.0, abs=1e-8)
    assert result.value == pytest.approx(reference.fun, rel=1e-12, abs=1e-10)
    assert result.evaluations <= reference.nfev + 2


def test_evaluation_cap_and_bad_bracket() -> None:
    result = minimize_bounded(math.cos, 0.0, 6.0, absolute_tolerance=0.0, max_evaluations=5)
    assert result.evaluations == 5
    assert result.to_dict()["evaluations"] == 5
    with pytest.raises(ValueError, match="low < high"):
        minimize_bounded(math.cos, 1.0, 1.0)
