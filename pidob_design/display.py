"""How results look: one number formatter and one HTML table builder for every layer.

Every number a user reads (the report, a notebook's ``_repr_html_``, a terminal table) passes
through :func:`format_number` or a helper built on it, so the same value always reads the
same. Every ``_repr_html_`` is assembled by :func:`html_table`, :func:`html_list` and
:func:`html_block`, which escape all text they are given: design names and notes from a design
file can never inject markup.
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = [
    "MINUS",
    "MISSING",
    "format_cell",
    "format_complex",
    "format_number",
    "format_percent",
    "format_plain",
    "format_pole_pair",
    "format_quantity",
    "format_vector",
    "html_block",
    "html_list",
    "html_table",
]

MINUS = "\u2212"
MISSING = "—"
_SUPERSCRIPTS = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def _signed(text: str) -> str:
    return text.replace("-", MINUS)


def format_number(value: Any, digits: int = 4, *, plain: bool = False) -> str:
    """Format a number with ``digits`` significant digits.

    Parameters
    ----------
    value : float, int, complex, bool or None
        ``None`` or NaN (a quantity that does not exist) prints as "—"; complex numbers as
        :func:`format_complex`.
    digits : int
        Significant digits.
    plain : bool
        Terminal text: Python's ``g`` notation with an ASCII minus (``-1.3e-04``). Otherwise
        typographic: plain decimals for 10⁻³ ≤ |value| < 10⁵, else ``m × 10ⁿ`` with no-break
        spaces (it never wraps), U+2212 minus signs and trailing zeros dropped.

    Examples
    --------
    >>> format_number(12.71186)
    '12.71'
    >>> format_number(-0.00013)
    '−1.3\xa0×\xa010⁻⁴'
    >>> format_number(-0.00013, plain=True), format_number(float("nan"))
    ('-0.00013', '—')
    """
    if value is None:
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, complex):
        return format_complex(value, digits, plain=plain)
    if isinstance(value, int):
        return str(value) if plain else _signed(str(value))
    try:
        number = float(value)
    except TypeError:  # a complex value of another type (numpy, sympy)
        return format_complex(complex(value), digits, plain=plain)
    if math.isnan(number):
        return MISSING
    if math.isinf(number):
        return "∞" if number > 0 else f"{'-' if plain else MINUS}∞"
    if plain:
        return f"{number:.{digits}g}"
    if number == 0.0:
        return "0"
    magnitude = abs(number)
    if 1e-3 <= magnitude < 1e5:
        text = f"{number:.{digits}g}"
        if "e" in text:  # rounding pushed it to 1e5
            return _scientific(number, digits)
        return _signed(text)
    return _scientific(number, digits)


def format_plain(value: Any, digits: int = 4) -> str:
    """:func:`format_number` for terminal text (``plain=True``): ``-1.3e-05``, "—" for None."""
    return format_number(value, digits, plain=True)


def _scientific(number: float, digits: int) -> str:
    mantissa, exponent = f"{number:.{digits - 1}e}".split("e")
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    power = str(int(exponent)).translate(_SUPERSCRIPTS)
    return f"{_signed(mantissa)}\u00a0×\u00a010{power}"


def format_quantity(value: Any, unit: str = "", digits: int = 4) -> str:
    """Format a number followed by its unit, separated by a no-break space."""
    text = format_number(value, digits)
    if not unit or text == MISSING:
        return text
    return f"{text}\u00a0{unit}"


def format_percent(fraction: Any, digits: int = 3) -> str:
    """Format a fraction as a signed percentage: 0.125 → "+12.5 %"."""
    if fraction is None:
        return MISSING
    percent = 100.0 * float(fraction)
    text = format_number(abs(percent), digits)
    sign = "+" if percent > 0 else MINUS if percent < 0 else ""
    return f"{sign}{text}\u00a0%"


def _pair(value: complex | Sequence[float]) -> tuple[float, float]:
    if isinstance(value, complex | int | float):
        number = complex(value)
        return number.real, number.imag
    return float(value[0]), float(value[1])


def format_complex(
    value: complex | Sequence[float], digits: int = 4, *, plain: bool = False
) -> str:
    """Format a complex number, given as such or as [re, im]: "−5 + 8.66j"."""
    real, imaginary = _pair(value)
    if abs(imaginary) <= 1e-12 * max(1.0, abs(real)):  # round-off of a real number
        return format_number(real, digits, plain=plain)
    minus = "-" if plain else MINUS
    sign = "+" if imaginary > 0 else minus
    imaginary_text = format_number(abs(imaginary), digits, plain=plain)
    if real == 0.0:
        return f"{'' if imaginary > 0 else minus}{imaginary_text}j"
    return f"{format_number(real, digits, plain=plain)} {sign} {imaginary_text}j"


def format_pole_pair(
    poles: Sequence[complex | Sequence[float]], digits: int = 4, *, plain: bool = False
) -> str:
    """Format two poles (complex or [re, im]): a conjugate pair as "−5 ± 8.66j"."""
    first, second = (_pair(pole) for pole in poles)
    conjugate = first[1] != 0.0 and math.isclose(first[0], second[0], rel_tol=1e-12, abs_tol=0)
    if conjugate and math.isclose(first[1], -second[1], rel_tol=1e-12, abs_tol=0):
        real = format_number(first[0], digits, plain=plain)
        return f"{real} ± {format_number(abs(first[1]), digits, plain=plain)}j"
    return ", ".join(format_complex(pole, digits, plain=plain) for pole in (first, second))


def format_vector(values: Sequence[Any], unit: str = "", digits: int = 4) -> str:
    """Format a per-axis vector; three equal values collapse to one."""
    texts = [format_number(item, digits) for item in values]
    body = texts[0] if len(set(texts)) == 1 else ", ".join(texts)
    if len(set(texts)) != 1:
        body = f"({body})"
    return f"{body}\u00a0{unit}" if unit else body


def format_cell(value: Any, digits: int = 4, *, plain: bool = False) -> str:
    """Text of a table cell: strings as given, a pair of complex poles as
    :func:`format_pole_pair`, anything else through :func:`format_number`."""
    if isinstance(value, str):
        return value
    if (
        isinstance(value, tuple | list)
        and len(value) == 2
        and any(isinstance(item, complex) for item in value)
    ):
        return format_pole_pair(value, digits, plain=plain)
    return format_number(value, digits, plain=plain)


def html_table(
    columns: Sequence[str],
    rows: Iterable[Sequence[Any]],
    *,
    caption: str = "",
    row_headers: bool = True,
    digits: int = 4,
) -> str:
    """An HTML table with every cell escaped.

    Parameters
    ----------
    columns : sequence of str
        Column headings.
    rows : iterable of sequences
        One sequence per row, each cell shown by :func:`format_cell`.
    caption : str
        Optional caption.
    row_headers : bool
        Whether the first cell of each row is a row heading (``<th>``).
    digits : int
        Significant digits of the numbers.

    Examples
    --------
    >>> html_table(["axis", "peak (rad)"], [["<roll>", -0.5], ["pitch", None]])[48:]
    '<tr><th>&lt;roll&gt;</th><td>−0.5</td></tr><tr><th>pitch</th><td>—</td></tr></table>'
    """
    parts = ["<table>"]
    if caption:
        parts.append(f"<caption>{html.escape(caption)}</caption>")
    parts.append("<tr>" + "".join(f"<th>{html.escape(name)}</th>" for name in columns) + "</tr>")
    for row in rows:
        cells = []
        for index, value in enumerate(row):
            tag = "th" if row_headers and index == 0 else "td"
            cells.append(f"<{tag}>{html.escape(format_cell(value, digits))}</{tag}>")
        parts.append("<tr>" + "".join(cells) + "</tr>")
    parts.append("</table>")
    return "".join(parts)


def html_list(items: Iterable[str]) -> str:
    """An escaped bullet list, or the empty string when there are no items."""
    entries = "".join(f"<li>{html.escape(item)}</li>" for item in items)
    return f"<ul>{entries}</ul>" if entries else ""


def html_block(title: str, *parts: str, notes: Iterable[str] = (), preformatted: str = "") -> str:
    """A result's notebook view: escaped title, HTML parts from the builders above, notes.

    Parameters
    ----------
    title : str
        Shown in bold above the parts (escaped).
    *parts : str
        HTML produced by :func:`html_table`, :func:`html_list` or another result's
        ``_repr_html_``.
    notes : iterable of str
        Shown as a bullet list after the parts (escaped).
    preformatted : str
        Text shown verbatim in a ``<pre>`` block before the parts (escaped), e.g. TOML.
    """
    head = f"<p><strong>{html.escape(title)}</strong></p>" if title else ""
    code = f"<pre>{html.escape(preformatted)}</pre>" if preformatted else ""
    return f"<div>{head}{code}{''.join(parts)}{html_list(notes)}</div>"
