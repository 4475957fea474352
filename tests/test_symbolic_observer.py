"""The symbolic observer derivation (paper eqs. 1–4) against hand derivations and numerics.

References: docs/theory.md §2 (block form of A, per-axis 2×2 system), §3–5 (characteristic
polynomial, eigenvalues, ωn, ζ, transfer functions, noise peak, ramp error), python-control
``ss``/``tf``/``bandwidth``/``dcgain`` for the numeric checks.
"""

from __future__ import annotations

import json

import control
import latex2mathml.converter
import numpy as np
import pytest
import sympy as sp

from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.observer import (
    BANDWIDTH_LEVEL,
    TRANSFER_FUNCTION_NAMES,
    bandwidth_level,
    descending_string,
    gain_1,
    gain_2,
    laplace_variable,
    observer_error_dynamics,
    observer_model,
)

s, k1, k2 = laplace_variable, gain_1, gain_2


@pytest.fixture(scope="module")
def derivation():
    return observer_error_dynamics()


def test_block_form_matches_paper_eq4(derivation):
    model = observer_model()
    # docs/theory.md §2 / paper eq. 4: A = [[−L1, I3], [−L2, 0]], B = [0; I3], built here by hand.
    expected_A = sp.Matrix.vstack(
        sp.Matrix.hstack(-model.proportional_gain, sp.eye(3)),
        sp.Matrix.hstack(-model.integral_gain, sp.zeros(3)),
    )
    assert sp.Matrix(derivation.A_general) == expected_A
    assert sp.Matrix(derivation.B) == sp.Matrix.vstack(sp.zeros(3), sp.eye(3))
    L1, L2, I3 = sp.symbols("L_1 L_2 I_3")
    assert sp.Matrix(derivation.block_form) == sp.Matrix([[-L1, I3], [-L2, 0]])


def test_nominal_inertia_cancels_gyroscopic_and_torque_terms(derivation):
    assert derivation.nominal_residual.is_zero_matrix
    # With Ĵ ≠ J the residual depends on ω and τ (it is the lumped-disturbance model error).
    free = derivation.mismatch_residual.free_symbols
    model = observer_model()
    assert set(model.torque) <= free and set(model.omega) <= free


def test_per_axis_split(derivation):
    # docs/theory.md (2.2): with L1 = k1 I, L2 = k2 I the 6×6 system is three copies of
    # [[−k1, 1], [−k2, 0]].
    assert sp.Matrix(derivation.A_axis) == sp.Matrix([[-k1, 1], [-k2, 0]])
    assert sp.Matrix(derivation.B_axis) == sp.Matrix([[0], [1]])
    order = [0, 3, 1, 4, 2, 5]
    permuted = sp.Matrix(derivation.A).extract(order, order)
    model = observer_model()
    blocks = []
    for axis in range(3):
        gains = model.per_axis_gain_symbols(axis)
        blocks.append(sp.Matrix(derivation.A_axis).subs({k1: gains[0], k2: gains[1]}))
    assert permuted == sp.diag(*blocks)
    char6 = sp.Matrix(derivation.A).charpoly(s).as_expr()
    product = sp.Mul(*[(sp.Matrix(b).charpoly(s).as_expr()) for b in blocks])
    assert sp.expand(char6 - product) == 0


def test_characteristic_polynomial_and_closed_forms(derivation):
    # docs/theory.md (3.1)–(3.2): s² + k1 s + k2, λ = −k1/2 ± √(k1² − 4k2)/2, ωn = √k2,
    # ζ = k1/(2√k2).
    poly = derivation.characteristic_polynomial
    assert sp.expand(poly.as_expr() - (s**2 + k1 * s + k2)) == 0
    assert descending_string(poly) == "s**2 + k_1*s + k_2"
    root = sp.sqrt(k1**2 - 4 * k2) / 2
    assert sp.simplify(derivation.eigenvalues[0] - (-k1 / 2 - root)) == 0
    assert sp.simplify(derivation.eigenvalues[1] - (-k1 / 2 + root)) == 0
    for eigenvalue in derivation.eigenvalues:
        assert sp.expand(poly.as_expr().subs(s, eigenvalue)) == 0
    assert derivation.natural_frequency == sp.sqrt(k2)
    assert sp.simplify(derivation.damping_ratio - k1 / (2 * sp.sqrt(k2))) == 0


HAND_TRANSFER_FUNCTIONS = {
    # docs/theory.md §4, per axis.
    "d_to_dhat": k2 / (s**2 + k1 * s + k2),
    "d_to_e": s * (s + k1) / (s**2 + k1 * s + k2),
    "zeta_to_e": (s + k1) / (s**2 + k1 * s + k2),
    "noise_to_dhat": k2 * s / (s**2 + k1 * s + k2),
}


@pytest.mark.parametrize("name", TRANSFER_FUNCTION_NAMES)
def test_transfer_functions_match_hand_forms(derivation, name):
    tf = derivation.transfer_functions[name]
    assert sp.cancel(tf.expression - HAND_TRANSFER_FUNCTIONS[name]) == 0
    assert tf.denominator.LC() == 1
    assert sp.cancel(tf.numerator.as_expr() / tf.denominator.as_expr() - tf.expression) == 0


@pytest.mark.parametrize("name", TRANSFER_FUNCTION_NAMES)
def test_transfer_functions_match_python_control_state_space(derivation, name):
    rng = np.random.default_rng(31)
    gains = {k1: float(rng.uniform(1, 30)), k2: float(rng.uniform(1, 900))}
    A = np.array(derivation.A_axis.subs(gains), dtype=float)
    B = np.array(derivation.B_axis, dtype=float)
    B_noise = np.array(derivation.noise_input_axis.subs(gains), dtype=float)
    C_error = np.array([[0.0, 1.0]])
    # Independent state-space assembly: ζ → e directly; d → e = s·(ζ → e); d̂ = d − e;
    # noise: innovation ω + n − ω̂ enters through −[k1; k2], d̂ = −e when d = 0.
    zeta_to_e = control.ss(A, B, C_error, 0)
    reference = {
        "zeta_to_e": zeta_to_e,
        "d_to_e": control.tf([1, 0], [1]) * zeta_to_e,
        "d_to_dhat": 1 - control.tf([1, 0], [1]) * zeta_to_e,
        "noise_to_dhat": control.ss(A, B_noise, -C_error, 0),
    }[name]
    expression = sp.lambdify(s, derivation.transfer_functions[name].expression.subs(gains))
    for frequency in (0.1, 3.0, 40.0):
        assert complex(expression(1j * frequency)) == pytest.approx(
            complex(reference(1j * frequency)), rel=1e-10
        )


def test_noise_enters_through_gains_and_gyroscopic_jacobian(derivation):
    model = observer_model()
    hover = derivation.noise_input
    assert sp.Matrix(hover[3:, :]) == -sp.diag(
        *[model.per_axis_gain_symbols(i)[1] for i in range(3)]
    )
    general = derivation.noise_input_general
    # Off-diagonal gyroscopic terms vanish only at ω = 0 (hover), where the 2×2 TF holds.
    assert general[0, 1] != 0
    assert general.subs({w: 0 for w in model.omega}) == hover


def test_noise_peak_and_bandwidth_closed_forms(derivation):
    # docs/theory.md §4: the n → d̂ peak is k2/k1 at ω = √k2.
    assert derivation.noise_peak_frequency == sp.sqrt(k2)
    assert sp.simplify(derivation.noise_peak_gain - k2 / k1) == 0
    # The bandwidth solves |G_{d→d̂}(jω)|² = 10^(−3/10), checked at random gains with mpmath
    # precision, and against python-control's −3 dB bandwidth.
    rng = np.random.default_rng(32)
    tf = derivation.transfer_functions["d_to_dhat"].expression
    for a, b in zip(rng.uniform(0.5, 40, 4), rng.uniform(0.5, 1500, 4), strict=True):
        values = {k1: sp.Float(a, 30), k2: sp.Float(b, 30)}
        omega = derivation.bandwidth.subs(values)
        gain = sp.Abs(tf.subs(values).subs(s, sp.I * omega)) ** 2
        assert float(sp.N(gain - BANDWIDTH_LEVEL, 30)) == pytest.approx(0, abs=1e-25)
        reference = control.bandwidth(control.tf([b], [1, a, b]))
        assert float(omega) == pytest.approx(reference, rel=1e-7)
    assert (
        sp.simplify(
            derivation.bandwidth_in_level.subs(bandwidth_level, 1 / BANDWIDTH_LEVEL)
            - derivation.bandwidth
        )
        == 0
    )


def test_ramp_steady_error(derivation):
    # docs/theory.md §5: a ramp of slope a leaves e_ss = a k1/k2; python-control dcgain of ζ → e.
    assert sp.simplify(derivation.ramp_steady_error - derivation.ramp_slope * k1 / k2) == 0
    gain = control.dcgain(control.tf([1, 10], [1, 10, 100]))
    assert float(
        derivation.ramp_steady_error.subs({k1: 10, k2: 100, derivation.ramp_slope: 2})
    ) == (pytest.approx(2 * gain, rel=1e-14))


def test_to_dict_is_json_and_keeps_order(derivation):
    data = json.loads(json.dumps(derivation.to_dict()))
    assert data["char_poly"] == "s**2 + k_1*s + k_2"
    assert set(data["transfer_functions"]) == set(TRANSFER_FUNCTION_NAMES)


def test_latex_strings_read_in_order_and_render():
    equations = derivation_latex()
    assert equations["char_poly"] == r"\det(sI - A) = s^{2} + k_{1} s + k_{2}"
    assert equations["tf_d_to_e"].endswith(
        r"\frac{s \left(s + k_{1}\right)}{s^{2} + k_{1} s + k_{2}}"
    )
    assert r"\pm" in equations["eigenvalues"]
    assert equations["backstepping_z2_rate"] == (
        r"\dot{z}_{2} = - \left(\alpha_{2} - \alpha_{1}\right) z_{2} - e_{x}"
    )
    for key, text in equations.items():
        # latex2mathml (ziamath's parser) leaves unknown commands as "<mi>\name</mi>".
        mathml = latex2mathml.converter.convert(text)
        assert "<mi>\\" not in mathml, key
