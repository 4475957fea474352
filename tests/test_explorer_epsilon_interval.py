"""The explorer's exact ε stability interval (``static/explorer_loop.js``) in Node.js.

The page finds the interval of inertia error ε around 0 with a stable loop from the boundary
crossings of the characteristic polynomial p₀ + μ p₁, μ = 1/(1 + ε) (docs/theory.md §10), as
:func:`pidob_design.lti.loop_robustness.epsilon_interval` does. Checked here against that
function on seeded continuous and sampled loops, with and without motor lag, and its polynomial
helpers against numpy.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pidob_design.lti.loop_margins import bilinear_polynomial
from pidob_design.lti.loop_model import AxisLoop
from pidob_design.lti.loop_robustness import epsilon_interval

pytestmark = pytest.mark.skipif(shutil.which("node") is None, reason="Node.js not installed")

STATIC = Path(__file__).resolve().parent.parent / "pidob_design" / "explorer" / "static"
SCRIPTS = ("explorer_linalg.js", "explorer_polynomial.js", "explorer_loop.js")
EPSILON_RTOL = 1e-6  # both polish the same crossings on the spectral abscissa or radius
POLYNOMIAL_RTOL = 1e-10  # eigenvalue-based coefficients of well-separated, moderate roots


def _node(body: str, payload: object) -> object:
    """Evaluate ``body`` in Node.js with the loop scripts loaded; ±∞ and NaN survive as floats."""
    requires = "".join(f"require({json.dumps(str(STATIC / name))});" for name in SCRIPTS)
    finite = '(key, v) => (typeof v === "number" && !Number.isFinite(v) ? String(v) : v)'
    script = f"{requires}const input = {json.dumps(payload)};"
    script += f"console.log(JSON.stringify({body}, {finite}));"
    result = subprocess.run(
        ["node", "-e", script], capture_output=True, text=True, check=True, timeout=120
    )
    return _floats(json.loads(result.stdout))


def _floats(value: object) -> object:
    if isinstance(value, list):
        return [_floats(item) for item in value]
    if isinstance(value, dict):
        return {key: _floats(item) for key, item in value.items()}
    if value in ("Infinity", "-Infinity", "NaN"):
        return float(value.replace("Infinity", "inf").replace("NaN", "nan"))
    return value


def _seeded_loops(seed: int, count: int) -> list[AxisLoop]:
    """Small-quadrotor and paper-like axes: observer ζ ∈ [0.5, 0.9], lag and sampling drawn."""
    rng = np.random.default_rng(seed)
    loops = []
    for _ in range(20 * count):
        inertia = float(rng.choice([0.0123, 0.0224, 0.177]))
        wc = float(10.0 ** rng.uniform(0.3, 1.0))
        k1 = float(10.0 ** rng.uniform(0.7, 2.0))
        lag = float(rng.choice([0.0, 0.01, 0.03]))
        period = [None, 0.004, 0.01][int(rng.integers(3))]
        loop = AxisLoop(
            inertia=inertia,
            alpha_odd=wc,
            alpha_even=wc * float(1.0 + rng.uniform(0.3, 1.0)),  # α2 > α1 (paper eq. 11)
            k1=k1,
            k2=(k1 / (2.0 * float(rng.uniform(0.5, 0.9)))) ** 2,
            motor_time_constant=lag,
            sample_period=period,
        )
        if loop.is_stable():
            loops.append(loop)
        if len(loops) == count:
            return loops
    raise AssertionError(f"only {len(loops)} stable loops drawn")


def _parameters(loop: AxisLoop) -> dict:
    return {
        "inertia": loop.inertia,
        "alphaOdd": loop.alpha_odd,
        "alphaEven": loop.alpha_even,
        "k1": loop.k1,
        "k2": loop.k2,
        "epsilon": 0.0,
        "motorTimeConstant": loop.motor_time_constant,
        "samplePeriod": loop.sample_period,
        "gyroStd": 0.0,
        "noiseStep": loop.sample_period or 0.001,
    }


def _same_end(page: float, reference: float) -> bool:
    if math.isinf(reference) or reference == -1.0:
        return page == reference
    return math.isclose(page, reference, rel_tol=EPSILON_RTOL, abs_tol=0.0)


@pytest.mark.parametrize("seed", [3, 11], ids=["seed-3", "seed-11"])
def test_epsilon_interval_matches_the_python_crossings(seed):
    loops = _seeded_loops(seed, 24)
    page = _node(
        "input.map((p) => PidobLoop.analyseLoop(p).epsilon_stable)",
        [_parameters(loop) for loop in loops],
    )
    finite_ends = 0
    for loop, (low, high) in zip(loops, page, strict=True):
        reference = epsilon_interval(loop)
        assert _same_end(low, reference.low), (loop, low, reference.low)
        assert _same_end(high, reference.high), (loop, high, reference.high)
        finite_ends += math.isfinite(reference.high) + (reference.low > -1.0)
        # each finite end is a stability boundary: stable just inside, unstable just outside
        for end, inward in ((low, 1.0), (high, -1.0)):
            if math.isfinite(end) and end > -1.0:
                step = 1e-5 * max(1.0, abs(end))
                assert loop.with_changes(epsilon=end + inward * step).is_stable()
                assert not loop.with_changes(epsilon=end - inward * step).is_stable()
    assert finite_ends >= 5  # the seeds reach boundaries, not only (−1, ∞)


def test_polynomial_helpers_match_numpy():
    rng = np.random.default_rng(17)
    matrix = rng.normal(size=(6, 6))
    coefficients = rng.normal(size=7)
    result = _node(
        """({
            characteristic: PidobPolynomial.characteristicPolynomial(input.matrix),
            roots: PidobPolynomial.polyRoots(input.coefficients),
            bilinear: PidobPolynomial.bilinear(input.coefficients),
            value: PidobPolynomial.polyValue(input.coefficients, [0.3, -1.7]),
        })""",
        {"matrix": matrix.tolist(), "coefficients": coefficients.tolist()},
    )
    # numpy.poly gives descending coefficients of det(λI − A); the page uses ascending ones
    np.testing.assert_allclose(
        result["characteristic"], np.poly(matrix)[::-1], rtol=POLYNOMIAL_RTOL, atol=1e-12
    )
    page_roots = np.sort_complex(np.array([complex(re, im) for re, im in result["roots"]]))
    reference_roots = np.sort_complex(np.polynomial.polynomial.polyroots(coefficients))
    np.testing.assert_allclose(page_roots, reference_roots, rtol=POLYNOMIAL_RTOL, atol=1e-12)
    np.testing.assert_allclose(
        result["bilinear"], bilinear_polynomial(coefficients), rtol=POLYNOMIAL_RTOL, atol=1e-12
    )
    value = np.polynomial.polynomial.polyval(complex(0.3, -1.7), coefficients)
    np.testing.assert_allclose(result["value"], [value.real, value.imag], rtol=1e-13)
