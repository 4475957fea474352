"""The generated numpy bridge is the derivation, printed (pidob_design.symbolic.bridge_source).

References: the stored module must equal a fresh rendering character for character, and every
generated function must agree with ``sympy.lambdify`` of the original expression (with its
original, assumption-carrying symbols) at seeded random points, rtol 1e-13.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from pidob_design.symbolic import bridge_generated
from pidob_design.symbolic.bridge_source import (
    GENERATED_PATH,
    bridge_expressions,
    render_bridge_module,
)

ENTRIES = bridge_expressions()


def test_stored_module_matches_the_derivation() -> None:
    stored = GENERATED_PATH.read_text(encoding="utf-8")
    assert stored == render_bridge_module(), (
        "run `python -m pidob_design.symbolic.bridge_source` to regenerate"
    )


@pytest.mark.parametrize("entry", ENTRIES, ids=[entry.name for entry in ENTRIES])
def test_generated_function_equals_lambdify_of_the_expression(entry) -> None:
    rng = np.random.default_rng(7)
    # positive arguments over two decades; the slope and b_e may be any sign (both branches)
    values = [rng.uniform(0.5, 50.0, size=64) for _ in entry.arguments]
    reference = sp.lambdify(entry.arguments, entry.expression, modules="numpy")
    generated = getattr(bridge_generated, entry.name)
    for index in range(64):
        # complex inputs, as the bridge passes for the poles of underdamped gains
        point = [complex(column[index]) for column in values]
        expected, actual = reference(*point), generated(*point)
        if not isinstance(expected, list):
            expected, actual = [expected], [actual]
        assert len(actual) == len(expected)
        for got, want in zip(actual, expected, strict=True):
            np.testing.assert_allclose(
                np.asarray(got, dtype=complex), np.asarray(want, dtype=complex), rtol=1e-13, atol=0
            )


def test_numeric_bridge_needs_no_sympy() -> None:
    source = GENERATED_PATH.read_text(encoding="utf-8")
    assert "sympy" not in source.split('"""', 2)[2]
    assert "import sympy" not in (GENERATED_PATH.with_name("bridge.py")).read_text("utf-8")
