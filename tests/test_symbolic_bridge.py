"""The lambdify bridge agrees with the symbolic derivation and with independent numerics.

References: sympy ``subs``/``evalf`` at 30 digits of the derived expressions (symbolic path),
``numpy.linalg.eigvals`` of the derived matrices, python-control ``poles``/``bandwidth`` and
closed forms of docs/theory.md §3–8.
"""

from __future__ import annotations

import math
import warnings

import control
import mpmath
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import minimize_scalar

from pidob_design.design.laws import scaled_gains as design_scaled_gains
from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge
from pidob_design.symbolic.backstepping import (
    alpha_even,
    alpha_odd,
    backstepping_error_dynamics,
)
from pidob_design.symbolic.observer import (
    TRANSFER_FUNCTION_NAMES,
    gain_1,
    gain_2,
    observer_error_dynamics,
)
from pidob_design.symbolic.scaling import SCALING_LAWS

RTOL = 1e-12


def _gain_samples(count: int = 6) -> list[tuple[float, float]]:
    rng = np.random.default_rng(20240607)
    # k1 in [0.5, 40] 1/s and k2 in [0.5, 1500] 1/s²: both over- and under-damped designs.
    return list(zip(rng.uniform(0.5, 40.0, count), rng.uniform(0.5, 1500.0, count), strict=True))


def _alpha_samples(count: int = 5) -> list[tuple[float, float]]:
    rng = np.random.default_rng(20240608)
    odd = rng.uniform(0.5, 10.0, count)
    return list(zip(odd, odd + rng.uniform(0.1, 10.0, count), strict=True))


def _evaluate(expression: sp.Expr, values: dict) -> complex:
    return complex(sp.N(expression.subs(values), 30))


def _assert_same_roots(actual, desired, rtol: float) -> None:
    """Order-insensitive comparison: pair each root with its nearest remaining reference."""
    actual = list(np.ravel(np.asarray(actual, dtype=complex)))
    remaining = list(np.ravel(np.asarray(desired, dtype=complex)))
    assert len(actual) == len(remaining)
    for value in actual:
        index = int(np.argmin([abs(value - r) for r in remaining]))
        assert value == pytest.approx(remaining.pop(index), rel=rtol, abs=0)


GAINS = _gain_samples()
GAIN_IDS = [f"k1={k1:.2f}-k2={k2:.1f}" for k1, k2 in GAINS]
ALPHAS = _alpha_samples()
ALPHA_IDS = [f"a1={a:.2f}-a2={b:.2f}" for a, b in ALPHAS]


@pytest.mark.parametrize(("k1", "k2"), GAINS, ids=GAIN_IDS)
def test_poles_match_symbolic_eigvals_and_control(k1, k2):
    derivation = observer_error_dynamics()
    values = {gain_1: k1, gain_2: k2}
    symbolic = np.array([_evaluate(v, values) for v in derivation.eigenvalues])
    poles = bridge.observer_poles(k1, k2)
    assert poles.shape == (2,)
    np.testing.assert_allclose(poles, symbolic, rtol=RTOL, atol=0)
    A, _ = bridge.observer_error_matrices(k1, k2)
    _assert_same_roots(poles, np.linalg.eigvals(A), rtol=1e-10)
    numerator, denominator = bridge.transfer_function_coefficients("d_to_dhat", k1, k2)
    reference = control.poles(control.tf(numerator, denominator))
    _assert_same_roots(poles, reference, rtol=1e-10)


def test_poles_paper_gains():
    # docs/theory.md §3: k1 = 10, k2 = 100 gives −5 ± 8.660j, ωn = 10 rad/s, ζ = 0.5.
    poles = bridge.observer_poles(10.0, 100.0)
    _assert_same_roots(poles, [-5 - 5 * np.sqrt(3) * 1j, -5 + 5 * np.sqrt(3) * 1j], rtol=1e-14)
    assert float(bridge.observer_natural_frequency(10.0, 100.0)) == pytest.approx(10.0, rel=1e-15)
    assert float(bridge.observer_damping_ratio(10.0, 100.0)) == pytest.approx(0.5, rel=1e-15)


def test_poles_broadcast_and_stay_accurate_for_stiff_gains():
    k1 = np.array([[10.0], [1e7]])
    k2 = np.array([100.0, 1e8, 4.0])
    poles = bridge.observer_poles(k1, k2)
    assert poles.shape == (2, 3, 2)
    # Vieta: λ1 λ2 = k2 and λ1 + λ2 = −k1 (closed form of s² + k1 s + k2).
    np.testing.assert_allclose(
        poles[..., 0] * poles[..., 1], np.broadcast_to(k2, (2, 3)), rtol=1e-12
    )
    np.testing.assert_allclose(poles.sum(axis=-1), np.broadcast_to(-k1, (2, 3)), rtol=1e-12)
    # The slow pole of k1 = 1e7, k2 = 1e8, where −k1/2 + √(k1² − 4k2)/2 loses 6 digits to
    # cancellation, against Newton's method (mpmath.findroot) at 50 digits.
    with mpmath.workdps(50):
        reference = [
            complex(mpmath.findroot(lambda x: x**2 + 10**7 * x + 10**8, start))
            for start in (-10, -1e7)
        ]
    _assert_same_roots(poles[1, 1], reference, rtol=1e-14)


@pytest.mark.parametrize(("k1", "k2"), GAINS, ids=GAIN_IDS)
def test_frequency_damping_and_matrices_match_symbolic(k1, k2):
    derivation = observer_error_dynamics()
    values = {gain_1: k1, gain_2: k2}
    assert float(bridge.observer_natural_frequency(k1, k2)) == pytest.approx(
        _evaluate(derivation.natural_frequency, values).real, rel=RTOL
    )
    assert float(bridge.observer_damping_ratio(k1, k2)) == pytest.approx(
        _evaluate(derivation.damping_ratio, values).real, rel=RTOL
    )
    A, B = bridge.observer_error_matrices(k1, k2)
    assert A.shape == (2, 2) and B.shape == (2, 1)
    np.testing.assert_allclose(A, np.array(derivation.A_axis.subs(values), dtype=float), rtol=RTOL)
    np.testing.assert_allclose(B, np.array(derivation.B_axis, dtype=float), rtol=RTOL)


@pytest.mark.parametrize("name", TRANSFER_FUNCTION_NAMES)
def test_transfer_function_coefficients_match_symbolic_and_state_space(name):
    derivation = observer_error_dynamics()
    k1 = np.array([g[0] for g in GAINS])
    k2 = np.array([g[1] for g in GAINS])
    numerator, denominator = bridge.transfer_function_coefficients(name, k1, k2)
    tf = derivation.transfer_functions[name]
    assert numerator.shape == (len(GAINS), tf.numerator.degree() + 1)
    assert denominator.shape == (len(GAINS), 3)
    np.testing.assert_allclose(denominator[:, 0], 1.0, rtol=0, atol=0)  # monic
    frequency = 2.7  # rad/s
    for i, (a, b) in enumerate(GAINS):
        values = {gain_1: a, gain_2: b, sp.Symbol("s"): sp.I * frequency}
        expected = _evaluate(tf.expression, values)
        got = np.polyval(numerator[i], 1j * frequency) / np.polyval(denominator[i], 1j * frequency)
        assert got == pytest.approx(expected, rel=RTOL)
    # Independent state-space reference for ζ → e: C (sI − A)⁻¹ B from the bridge matrices.
    if name == "zeta_to_e":
        A, B = bridge.observer_error_matrices(k1[0], k2[0])
        resolvent = np.linalg.solve(1j * frequency * np.eye(2) - A, B)
        got = np.polyval(numerator[0], 1j * frequency) / np.polyval(denominator[0], 1j * frequency)
        assert got == pytest.approx(resolvent[1, 0], rel=1e-12)


@pytest.mark.parametrize("law", SCALING_LAWS)
def test_scaled_gains_match_design_laws(law):
    rng = np.random.default_rng(20240609)
    rho = rng.uniform(0.01, 100.0, 7)
    k1_base = rng.uniform(0.5, 30.0, 7)
    k2_base = rng.uniform(0.5, 900.0, 7)
    got = bridge.scaled_gains(law, rho, k1_base, k2_base)
    expected = design_scaled_gains(law, rho, k1_base, k2_base)
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g, e, rtol=1e-14)
    scalar = bridge.scaled_gains(law, 2.0, 10.0, 100.0)
    assert scalar[0].shape == () and scalar[1].shape == ()


def test_bandwidth_matches_python_control():
    # docs/theory.md §4: for k1 = 10, k2 = 100 the d → d̂ bandwidth is 12.7119 rad/s.
    assert float(bridge.observer_bandwidth(10.0, 100.0)) == pytest.approx(12.7119, abs=5e-5)
    for k1, k2 in [*GAINS, (1e5, 1e6)]:
        numerator, denominator = bridge.transfer_function_coefficients("d_to_dhat", k1, k2)
        reference = control.bandwidth(control.tf(numerator, denominator))
        assert float(bridge.observer_bandwidth(k1, k2)) == pytest.approx(reference, rel=1e-7)


@pytest.mark.parametrize(("k1", "k2"), GAINS[:3], ids=GAIN_IDS[:3])
def test_noise_peak_and_ramp_error(k1, k2):
    frequency, gain = bridge.observer_noise_peak(k1, k2)
    numerator, denominator = bridge.transfer_function_coefficients("noise_to_dhat", k1, k2)

    def negative_log_magnitude(log_frequency: float) -> float:
        w = 1j * np.exp(log_frequency)
        return -np.log(abs(np.polyval(numerator, w) / np.polyval(denominator, w)))

    # Closed form k2/k1 at √k2 (docs/theory.md §4), against a bounded numerical maximisation.
    search = minimize_scalar(
        negative_log_magnitude,
        bounds=(np.log(1e-3 * np.sqrt(k2)), np.log(1e3 * np.sqrt(k2))),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert float(gain) == pytest.approx(np.exp(-search.fun), rel=1e-12)
    assert float(frequency) == pytest.approx(np.exp(search.x), rel=1e-6)
    assert float(gain) == pytest.approx(k2 / k1, rel=1e-14)
    # Ramp: final value of e for ζ = a/s equals a·G_ζe(0) = a k1/k2 (docs/theory.md §5).
    num, den = bridge.transfer_function_coefficients("zeta_to_e", k1, k2)
    assert float(bridge.observer_ramp_error(k1, k2, 3.0)) == pytest.approx(
        3.0 * num[-1] / den[-1], rel=1e-14
    )


@pytest.mark.parametrize(("a1", "a2"), ALPHAS, ids=ALPHA_IDS)
def test_backstepping_bridge_matches_symbolic(a1, a2):
    derivation = backstepping_error_dynamics()
    values = {alpha_odd: a1, alpha_even: a2}
    A_z, B_z = bridge.backstepping_error_matrices(a1, a2)
    np.testing.assert_allclose(A_z, np.array(derivation.A_z.subs(values), dtype=float), rtol=RTOL)
    np.testing.assert_allclose(B_z, np.array(derivation.B_z, dtype=float), rtol=RTOL)
    poles = bridge.backstepping_poles(a1, a2)
    _assert_same_roots(poles, np.linalg.eigvals(A_z), rtol=1e-12)
    numerator, denominator = bridge.backstepping_transfer_coefficients(a1, a2)
    _assert_same_roots(control.poles(control.tf(numerator, denominator)), poles, rtol=1e-10)
    s = 0.3 + 1.7j
    expected = _evaluate(derivation.error_to_z1, {**values, sp.Symbol("s"): s})
    assert np.polyval(numerator, s) / np.polyval(denominator, s) == pytest.approx(
        expected, rel=RTOL
    )
    # ‖h‖₁ against the trapezoid integral of |h| from python-control's impulse response.
    time = np.linspace(0.0, 40.0 / min(a1, a2 - a1), 40001)
    response = control.impulse_response(control.tf(numerator, denominator), T=time)
    l1 = np.trapezoid(np.abs(response.outputs), time)
    assert float(bridge.backstepping_l1_norm(a1, a2)) == pytest.approx(l1, rel=1e-6)


def test_backstepping_paper_gains():
    # docs/theory.md §8: roll/pitch (5, 8) poles −5, −3; yaw (4, 6) −4, −2; ‖h‖₁ = 1/15 for roll.
    np.testing.assert_allclose(
        np.sort(bridge.backstepping_poles(5.0, 8.0)), [-5.0, -3.0], rtol=1e-15
    )
    np.testing.assert_allclose(
        np.sort(bridge.backstepping_poles(4.0, 6.0)), [-4.0, -2.0], rtol=1e-15
    )
    assert float(bridge.backstepping_l1_norm(5.0, 8.0)) == pytest.approx(1 / 15, rel=1e-15)
    numerator, denominator = bridge.backstepping_transfer_coefficients([5.0, 4.0], [8.0, 6.0])
    np.testing.assert_allclose(numerator, [[-1.0], [-1.0]], rtol=0)
    np.testing.assert_allclose(denominator, [[1.0, 8.0, 15.0], [1.0, 6.0, 8.0]], rtol=1e-15)
    # docs/theory.md §9: α1 = 5, β = 1, b_e = 0 gives the radius 0.2 rad/s < |z2(0)| = 3.
    assert float(bridge.switching_attraction_radius(5.0, 1.0, 0.0)) == pytest.approx(0.2, rel=1e-15)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: bridge.transfer_function_coefficients("d_to_y", 1.0, 1.0), "name: unknown"),
        (lambda: bridge.scaled_gains("cubic", 1.0, 1.0, 1.0), "law: unknown scaling law"),
        (lambda: bridge.observer_error_matrices([1.0, 2.0], 1.0), "k1: expected a scalar"),
        (lambda: bridge.backstepping_error_matrices(1.0, [2.0]), "alpha_even: expected a scalar"),
    ],
    ids=["transfer-function-name", "law", "matrix-k1", "matrix-alpha-even"],
)
def test_bad_arguments_name_the_argument(call, message):
    with pytest.raises(UsageError, match=message):
        call()


@pytest.mark.parametrize(
    ("k1", "k2", "natural_frequency", "damping_ratio"),
    [(10.0, -100.0, math.nan, math.nan), (10.0, 0.0, 0.0, math.inf)],
    ids=["negative-k2", "zero-k2"],
)
def test_undefined_natural_frequency_is_nan_without_a_warning(
    k1: float, k2: float, natural_frequency: float, damping_ratio: float
) -> None:
    # closed forms: ωn = √k2 is not real for k2 < 0; ζ = k1/(2√k2) → +inf as k2 → 0⁺
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        frequency = float(bridge.observer_natural_frequency(k1, k2))
        damping = float(bridge.observer_damping_ratio(k1, k2))
    np.testing.assert_equal(frequency, natural_frequency)
    np.testing.assert_equal(damping, damping_ratio)
