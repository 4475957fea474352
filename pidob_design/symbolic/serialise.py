"""JSON data from sympy objects, as fallbacks of :func:`pidob_design.serialisation.to_jsonable`.

Two readings of an expression: :func:`expression_text` keeps every expression as text (the
derivations publish formulas), :func:`sympy_value` turns numeric expressions into numbers (the
audit publishes the values behind its evidence). An exact infinite limit (``-oo``) is an
answer of the derivation, not a failed computation, so it stays as the text ``"-inf"``.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from pidob_design.serialisation import to_jsonable

__all__ = ["expression_text", "json_safe", "sympy_value"]


def expression_text(value: Any) -> Any:
    """A matrix as nested lists (converted further), anything else as its string form."""
    if isinstance(value, sp.MatrixBase):
        return value.tolist()
    return str(value)


def sympy_value(value: Any) -> Any:
    """A numeric sympy expression as a number (±∞ as text), a symbolic one as its string form."""
    if isinstance(value, sp.MatrixBase):
        return value.tolist()
    if isinstance(value, sp.Basic) and value.is_number:
        if value.is_infinite:
            return str(float(value)) if value.is_extended_real else str(value)
        return float(value) if value.is_extended_real else complex(value)
    return str(value)


def json_safe(value: Any) -> Any:
    """:func:`~pidob_design.serialisation.to_jsonable`, sympy objects read by :func:`sympy_value`.

    Examples
    --------
    >>> json_safe({"limit": [-sp.oo, sp.Integer(-10)], "gain": sp.Symbol("k_1") / 2})
    {'limit': ['-inf', -10.0], 'gain': 'k_1/2'}
    """
    return to_jsonable(value, sympy_value)
