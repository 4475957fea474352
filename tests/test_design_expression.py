"""The safe expression language: what it computes, and what it refuses without running."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design.expression import ExpressionError, parse_expression


@pytest.mark.parametrize(
    ("text", "values", "expected"),
    [
        # Paper eq. 15, roll component, evaluated by hand: 0.5 + sin(0.3 + 0.2) + 0.2 sin(1).
        (
            "0.5 + sin(phi + theta) + 0.2*sin(t)",
            {"t": 1.0, "phi": 0.3, "theta": 0.2},
            0.5 + np.sin(0.5) + 0.2 * np.sin(1.0),
        ),
        ("max(p, q, r) - min(p, q)", {"p": 1.0, "q": -2.0, "r": 3.0}, 3.0 - (-2.0)),
        ("sqrt(abs(psi)) * sign(psi)", {"psi": -4.0}, -2.0),
        ("exp(-t) * tanh(t) + cos(pi) + tan(0)", {"t": 0.5}, np.exp(-0.5) * np.tanh(0.5) - 1.0),
        ("t**2 / 2 - -t", {"t": 3.0}, 7.5),
        ("e", {}, np.e),
    ],
    ids=["paper-roll", "min-max", "sqrt-sign", "exp-tanh-cos", "power", "constant-e"],
)
def test_evaluates_like_numpy(text, values, expected):
    assert float(parse_expression(text)(**values)) == pytest.approx(expected, rel=1e-15)


def test_vectorised_over_samples():
    rng = np.random.default_rng(7)
    t = rng.uniform(0.0, 10.0, size=1000)
    phi = rng.uniform(-1.0, 1.0, size=(1000,))
    result = parse_expression("0.2*sin(2*t) + phi")(t=t, phi=phi)
    np.testing.assert_allclose(result, 0.2 * np.sin(2 * t) + phi, rtol=1e-15, atol=0.0)


def test_constant_broadcasts_to_variables():
    assert parse_expression("0.25")().shape == ()
    assert parse_expression("0.25 + 0*t")(t=np.zeros(4)).shape == (4,)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("__import__('os').system('true')", "only plain function calls"),
        ("__import__('os')", "unknown function '__import__'"),
        ("t.real", "Attribute is not allowed"),
        ("(lambda: 1)()", "only plain function calls"),
        ("[x for x in (1, 2)]", "ListComp is not allowed"),
        ("t ** 1000", "exceeds 16"),
        ("t ** t", "exponents must be numbers"),
        ("x + 1", "unknown name 'x'"),
        ("'text'", "only numbers"),
        ("sin(t, t)", "exactly one argument"),
        ("max(t)", "at least two"),
        ("sin(x=t)", "keyword"),
        ("t if t else 1", "IfExp is not allowed"),
        ("t > 1", "Compare is not allowed"),
        ("1 +", "invalid syntax"),
        ("open('/etc/passwd')", "unknown function 'open'"),
        ("t" + " + t" * 2000, "longer than"),
        ("True", "only numbers"),
        ("1j", "only numbers"),
        ("-(" * 70 + "t" + ")" * 70, "nested too deeply"),
    ],
    ids=[
        "dunder-import-attribute",
        "dunder-import",
        "attribute",
        "lambda",
        "comprehension",
        "huge-exponent",
        "variable-exponent",
        "unknown-name",
        "string",
        "arity",
        "max-arity",
        "keyword",
        "conditional",
        "comparison",
        "syntax",
        "open",
        "too-long",
        "boolean",
        "complex",
        "deep",
    ],
)
def test_refuses_outside_grammar(text, fragment):
    with pytest.raises(ExpressionError, match=None) as caught:
        parse_expression(text)
    assert fragment in str(caught.value)


def test_missing_variable_is_an_error():
    with pytest.raises(ExpressionError, match="missing value for phi"):
        parse_expression("sin(phi)")(t=1.0)
