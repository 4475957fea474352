"""LaTeX pieces of the audit items: the claimed and the derived formulas, typeset by the report.

Every formula is printed by :func:`sympy.latex` (through the layout helpers of
:mod:`pidob_design.symbolic.latex`) from the expressions the audit compares; numbers come from
the same computation as the evidence. The output uses only what ziamath renders (``bmatrix``,
``cases``, ``\\frac``, ``\\sqrt``, ``\\text``, relations and arrows).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy as sp

from pidob_design.display import format_number
from pidob_design.symbolic.latex import matrix_latex

__all__ = [
    "SEPARATOR",
    "condition_latex",
    "joined_latex",
    "numbers_latex",
    "stacked_latex",
    "state_space_latex",
    "unit_latex",
]

SEPARATOR = r",\quad "
"""Between two formulas of one item."""


def condition_latex(condition: sp.Basic) -> str:
    """A condition; the terms of a conjunction separated by commas (α₁ > 0, α₂ > 0)."""
    if isinstance(condition, sp.And):
        return r",\ ".join(sp.latex(term) for term in condition.args)
    return sp.latex(condition)


def unit_latex(unit: sp.Expr) -> str:
    """A unit with thin spaces between its factors (``\\text{kg}\\,\\text{m}^{2}``, not kgm²)."""
    return sp.latex(unit).replace(r"} \text{", r"}\,\text{")


def joined_latex(parts: Iterable[str]) -> str:
    """Non-empty ``parts`` separated by :data:`SEPARATOR`."""
    return SEPARATOR.join(part for part in parts if part)


def stacked_latex(parts: Iterable[str]) -> str:
    """Non-empty ``parts`` one under the other (a ``gathered`` environment when more than one)."""
    lines = [part for part in parts if part]
    if len(lines) < 2:
        return "".join(lines)
    return r"\begin{gathered}" + r" \\ ".join(lines) + r"\end{gathered}"


def numbers_latex(values: Sequence[complex | float], digits: int = 4) -> str:
    """Numbers with ``digits`` significant digits, comma-separated (complex as a ± bj)."""
    return r",\ ".join(_number_latex(value, digits) for value in values)


def _number_latex(value: complex | float, digits: int) -> str:
    number = complex(value)
    if number.imag == 0:
        return _real_latex(number.real, digits)
    sign = "-" if number.imag < 0 else "+"
    return f"{_real_latex(number.real, digits)} {sign} {_real_latex(abs(number.imag), digits)}j"


def _real_latex(value: float, digits: int) -> str:
    text = format_number(value, digits, plain=True)
    if "e" in text:
        mantissa, exponent = text.split("e")
        return rf"{mantissa} \times 10^{{{int(exponent)}}}"
    return text


def state_space_latex(
    matrix: sp.MatrixBase,
    column: sp.MatrixBase,
    *,
    rate: str = r"\begin{bmatrix}\dot{\eta} \\ \dot{e}\end{bmatrix}",
    state: str = r"\begin{bmatrix}\eta \\ e\end{bmatrix}",
    forcing: str = r"\zeta",
) -> str:
    """``rate = matrix · state + column · forcing`` (the per-axis form of paper eqs. 4, 5)."""
    return f"{rate} = {matrix_latex(matrix)}{state} + {matrix_latex(column)}{forcing}"
