"""Formulas as one line of readable text (pidob_design.symbolic.text)."""

from __future__ import annotations

import pytest
import sympy as sp
from sympy.physics import units

from pidob_design.symbolic.backstepping import switching_law_dynamics
from pidob_design.symbolic.observer import observer_error_dynamics
from pidob_design.symbolic.paper_claims import PAPER_CLAIMS
from pidob_design.symbolic.text import formula_text, symbol_text

k1, k2, s, x = sp.symbols("k_1 k_2 s x", real=True)


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("k_1", "k₁"),
        ("k_1^0", "k₁⁰"),
        ("alpha_2", "α₂"),
        ("xdot_1^d", "ẋ₁ᵈ"),
        ("xddot_1^d", "ẍ₁ᵈ"),
        ("e_x", "eₓ"),
        ("I_xx", "Iₓₓ"),
        ("omega_y", "ω_y"),  # Unicode has no subscript y
        ("b_{e,t_e}", "b_{e,t_e}"),  # the paper's symbol, kept as written
    ],
    ids=lambda value: value if isinstance(value, str) and value.isascii() else None,
)
def test_symbol_names(name: str, text: str) -> None:
    assert symbol_text(name) == text


@pytest.mark.parametrize(
    ("expression", "text"),
    [
        (-k1 / 2 - sp.sqrt(k1**2 - 4 * k2) / 2, "−k₁/2 − √(k₁² − 4 k₂)/2"),
        (k1 / (2 * sp.sqrt(k2)), "k₁/(2 √k₂)"),
        (PAPER_CLAIMS.switching_gain_law, "β/|z₂|"),
        (PAPER_CLAIMS.switching_lyapunov_derivative, "z₂ (−β sgn(z₂) − eₓ)"),
        (PAPER_CLAIMS.constant_gain_condition, "α₁ > 0 and α₂ > 0"),
        (PAPER_CLAIMS.inertia_unit, "kg/m²"),
        (units.meter**-4, "m⁻⁴"),
        (x ** sp.Rational(3, 10), "x^(3/10)"),
        (x**k1, "x^k₁"),
        (-sp.oo, "−∞"),
        (4 * sp.pi * x, "4 π x"),
        (sp.Piecewise((-2 * x, x > 0), (0, True)), "−2 x for x > 0; 0 otherwise"),
        (sp.Ne(x, 0), "x ≠ 0"),
    ],
    ids=[
        "root",
        "damping",
        "switching-law",
        "eq-14",
        "conjunction",
        "unit",
        "negative-power",
        "rational-power",
        "symbolic-power",
        "infinity",
        "pi",
        "piecewise",
        "relation",
    ],
)
def test_expressions(expression: sp.Basic, text: str) -> None:
    assert formula_text(expression) == text


def test_matrices_lists_and_polynomials() -> None:
    derivation = observer_error_dynamics()
    assert formula_text(derivation.A_axis) == "[[−k₁, 1], [−k₂, 0]]"
    assert formula_text(list(derivation.A_axis)) == "[−k₁, 1, −k₂, 0]"
    # descending powers of s, as a reader writes det(sI − A)
    assert formula_text(derivation.characteristic_polynomial) == "s² + k₁ s + k₂"
    assert formula_text(sp.Poly(s**3 - 2 * s - k1, s)) == "s³ − 2 s − k₁"


def test_text_round_trips_no_sympy_syntax() -> None:
    # the derived V̇ of eq. 14: every operator of sympy's str form is replaced
    derived = switching_law_dynamics().lyapunov_derivative
    assert "**" in str(derived) and "Abs(" in str(derived)
    text = formula_text(derived)
    assert text == "−α₁ z₁² + α₁ z₂² − β |z₂| − eₓ z₂ + z₁ z₂"
    assert not any(token in text for token in ("**", "*", "_", "Abs", "-"))
