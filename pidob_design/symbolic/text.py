"""Formulas as one line of readable text, for terminals and prose: ``α₁ z₁² − β |z₂|``.

The audit's claims and evidence are read in a terminal (``pidob audit``) and in the report's
tables, where ``alpha_1*z_1**2`` would be a programming artefact. :func:`formula_text` prints
a sympy expression with Greek letters, Unicode sub- and superscripts (k₁⁰, ẋ₁ᵈ), powers as
superscripts, juxtaposed factors, |x|, √x, sgn(x), ∞ and the typographic minus sign. The
machine-readable forms (JSON ``values``) keep :func:`str`, which :func:`sympy.sympify` reads
back; the typeset forms are :func:`sympy.latex`.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Sequence
from typing import Any

import sympy as sp
from sympy.printing.conventions import split_super_sub
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.pretty.pretty_symbology import pretty_symbol
from sympy.printing.str import StrPrinter

__all__ = ["formula_text", "symbol_text"]

MINUS = "\u2212"

_SUBSCRIPTS = dict(
    zip("0123456789+-=()aehijklmnoprstuvx", "₀₁₂₃₄₅₆₇₈₉₊₋₌₍₎ₐₑₕᵢⱼₖₗₘₙₒₚᵣₛₜᵤᵥₓ", strict=True)
)
_SUPERSCRIPTS = dict(
    zip(
        "0123456789+-=()abcdefghijklmnoprstuvwxyz",
        "⁰¹²³⁴⁵⁶⁷⁸⁹⁺⁻⁼⁽⁾ᵃᵇᶜᵈᵉᶠᵍʰⁱʲᵏˡᵐⁿᵒᵖʳˢᵗᵘᵛʷˣʸᶻ",
        strict=True,
    )
)


def _script(text: str, table: dict[str, str], marker: str) -> str:
    """``text`` in Unicode sub/superscripts, or ``marker + text`` when a letter has none."""
    if all(character in table for character in text):
        return "".join(table[character] for character in text)
    return marker + text


def symbol_text(name: str) -> str:
    """A symbol name as text: ``k_1^0`` → ``k₁⁰``, ``xdot_1^d`` → ``ẋ₁ᵈ``, ``alpha_2`` → ``α₂``.

    Names with braces (the paper's ``b_{e,t_e}``) are kept as written.
    """
    if "{" in name:
        return name
    base, superscripts, subscripts = split_super_sub(name)
    text = pretty_symbol(base) if base else ""
    text += "".join(_script(item, _SUBSCRIPTS, "_") for item in subscripts)
    text += "".join(_script(item, _SUPERSCRIPTS, "^") for item in superscripts)
    return unicodedata.normalize("NFC", text)  # ẍ as one character, not x + combining dots


class _TextPrinter(StrPrinter):
    """:class:`~sympy.printing.str.StrPrinter` with the readable forms of this module."""

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return symbol_text(expr.name)

    _print_Dummy = _print_Symbol

    def _print_Function(self, expr: sp.Function) -> str:
        return symbol_text(expr.func.__name__) + "(" + self.stringify(expr.args, ", ") + ")"

    def _print_Quantity(self, expr: Any) -> str:
        return str(expr.abbrev)

    def _print_Mul(self, expr: sp.Mul) -> str:
        return super()._print_Mul(expr).replace("*", " ")

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exponent = expr.as_base_exp()
        if exponent.is_Number and abs(float(exponent)) == 0.5:
            inner = self._print(base)
            root = "√" + (inner if base.is_Atom else f"({inner})")
            return root if exponent > 0 else f"1/{root}"
        inner = self.parenthesize(base, PRECEDENCE["Pow"], strict=True)
        if exponent == -1:
            return "1/" + inner
        if exponent.is_Integer:
            return inner + "".join(_SUPERSCRIPTS[c] for c in str(exponent))
        power = self._print(exponent)
        return f"{inner}^{power if exponent.is_Symbol else f'({power})'}"

    def _print_Abs(self, expr: sp.Abs) -> str:
        return f"|{self._print(expr.args[0])}|"

    def _print_sign(self, expr: sp.Expr) -> str:
        return f"sgn({self._print(expr.args[0])})"

    def _print_Pi(self, expr: sp.Expr) -> str:
        return "π"

    def _print_Infinity(self, expr: sp.Expr) -> str:
        return "∞"

    def _print_NegativeInfinity(self, expr: sp.Expr) -> str:
        return "-∞"

    def _print_ImaginaryUnit(self, expr: sp.Expr) -> str:
        return "j"

    def _print_And(self, expr: sp.And) -> str:
        return " and ".join(self._print(arg) for arg in _ordered(expr.args))

    def _print_Or(self, expr: sp.Or) -> str:
        return " or ".join(self._print(arg) for arg in _ordered(expr.args))

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        parts = [
            f"{self._print(value)} for {self._print(condition)}"
            if condition is not sp.true
            else f"{self._print(value)} otherwise"
            for value, condition in expr.args
        ]
        return "; ".join(parts)

    def _print_MatrixBase(self, expr: sp.MatrixBase) -> str:
        return self._print(expr.tolist())

    _print_ImmutableDenseMatrix = _print_MatrixBase
    _print_MutableDenseMatrix = _print_MatrixBase

    def _print_list(self, expr: list) -> str:
        return "[" + ", ".join(self._print(item) for item in expr) + "]"

    def _print_tuple(self, expr: tuple) -> str:
        return "(" + ", ".join(self._print(item) for item in expr) + ")"

    def _print_Relational(self, expr: sp.core.relational.Relational) -> str:
        symbol = {"==": "=", "!=": "≠", "<=": "≤", ">=": "≥"}.get(expr.rel_op, expr.rel_op)
        level = precedence(expr)
        return f"{self.parenthesize(expr.lhs, level)} {symbol} {self.parenthesize(expr.rhs, level)}"


def _ordered(arguments: Sequence[sp.Basic]) -> list[sp.Basic]:
    return sorted(arguments, key=sp.default_sort_key)


def _polynomial_text(polynomial: sp.Poly) -> str:
    """Terms in descending powers of the generator: s² + k₁ s + k₂."""
    text = ""
    for (power,), coefficient in polynomial.terms():
        term = _TextPrinter().doprint(coefficient * polynomial.gen**power)
        if not text:
            text = term
        elif term.startswith("-"):
            text += " - " + term[1:]
        else:
            text += " + " + term
    return text or "0"


def formula_text(value: Any) -> str:
    """One line of readable text for a sympy expression, matrix, list or tuple of them.

    Parameters
    ----------
    value : sympy.Basic, sympy.Poly, sympy.Matrix, list, tuple or number
        A :class:`sympy.Poly` is written in descending powers of its generator.

    Returns
    -------
    str
        E.g. ``−α₁ z₁² + α₁ z₂² − β |z₂| − eₓ z₂ + z₁ z₂`` for the derived V̇ of paper eq. 14,
        ``[[−k₁, 1], [−k₂, 0]]`` for the per-axis A of eq. 4, ``kg/m²`` for a unit.

    Examples
    --------
    >>> k1, k2 = sp.symbols("k_1 k_2")
    >>> formula_text(k1 / 2 - sp.sqrt(k1**2 - 4 * k2) / 2)
    'k₁/2 − √(k₁² − 4 k₂)/2'
    """
    if isinstance(value, sp.Poly):
        return _polynomial_text(value).replace("-", MINUS)
    printer = _TextPrinter()
    if isinstance(value, list | tuple):
        return printer._print(value).replace("-", MINUS)
    return printer.doprint(sp.sympify(value)).replace("-", MINUS)
