"""How numbers look in the report: one formatter for the HTML, the PDF and the tests.

Every number in the rendered report passes through :func:`format_number` (or one of the
helpers built on it) applied to a value read back from ``results.json``, so a test can format
the same JSON value and find it in the PDF text.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

__all__ = [
    "MINUS",
    "format_complex",
    "format_number",
    "format_percent",
    "format_pole_pair",
    "format_quantity",
    "format_vector",
]

MINUS = "\u2212"
_SUPERSCRIPTS = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def _signed(text: str) -> str:
    return text.replace("-", MINUS)


def format_number(value: Any, digits: int = 4) -> str:
    """Format a number with ``digits`` significant digits, typographically.

    Parameters
    ----------
    value : float, int, bool or None
        ``None`` (a quantity that does not exist, e.g. an infinite bound) prints as "—".
    digits : int
        Significant digits.

    Returns
    -------
    str
        Plain decimal notation for 10⁻³ ≤ |value| < 10⁵, otherwise ``m × 10ⁿ`` (with no-break
        spaces, so it never wraps); minus signs are U+2212 and trailing zeros are dropped.

    Examples
    --------
    >>> format_number(12.71186)
    '12.71'
    >>> format_number(-0.00013)
    '−1.3\xa0×\xa010⁻⁴'
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return _signed(str(value))
    number = float(value)
    if math.isnan(number):
        return "—"
    if math.isinf(number):
        return "∞" if number > 0 else f"{MINUS}∞"
    if number == 0.0:
        return "0"
    magnitude = abs(number)
    if 1e-3 <= magnitude < 1e5:
        text = f"{number:.{digits}g}"
        if "e" in text:  # rounding pushed it to 1e5
            return _scientific(number, digits)
        return _signed(text)
    return _scientific(number, digits)


def _scientific(number: float, digits: int) -> str:
    mantissa, exponent = f"{number:.{digits - 1}e}".split("e")
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    power = str(int(exponent)).translate(_SUPERSCRIPTS)
    return f"{_signed(mantissa)}\u00a0×\u00a010{power}"


def format_quantity(value: Any, unit: str = "", digits: int = 4) -> str:
    """Format a number followed by its unit, separated by a no-break space."""
    text = format_number(value, digits)
    if not unit or text == "—":
        return text
    return f"{text}\u00a0{unit}"


def format_percent(fraction: Any, digits: int = 3) -> str:
    """Format a fraction as a signed percentage: 0.125 → "+12.5 %"."""
    if fraction is None:
        return "—"
    percent = 100.0 * float(fraction)
    text = format_number(abs(percent), digits)
    sign = "+" if percent > 0 else MINUS if percent < 0 else ""
    return f"{sign}{text}\u00a0%"


def format_complex(pair: Sequence[float], digits: int = 4) -> str:
    """Format a complex number given as [re, im]: "−5 + 8.66j"."""
    real, imaginary = float(pair[0]), float(pair[1])
    if imaginary == 0.0:
        return format_number(real, digits)
    sign = "+" if imaginary > 0 else MINUS
    imaginary_text = format_number(abs(imaginary), digits)
    if real == 0.0:
        return f"{'' if imaginary > 0 else MINUS}{imaginary_text}j"
    return f"{format_number(real, digits)} {sign} {imaginary_text}j"


def format_pole_pair(poles: Sequence[Sequence[float]], digits: int = 4) -> str:
    """Format two poles given as [re, im] pairs: a conjugate pair as "−5 ± 8.66j"."""
    first, second = (tuple(map(float, pole)) for pole in poles)
    conjugate = first[1] != 0.0 and math.isclose(first[0], second[0], rel_tol=1e-12, abs_tol=0)
    if conjugate and math.isclose(first[1], -second[1], rel_tol=1e-12, abs_tol=0):
        return f"{format_number(first[0], digits)} ± {format_number(abs(first[1]), digits)}j"
    return f"{format_complex(first, digits)}, {format_complex(second, digits)}"


def format_vector(values: Sequence[Any], unit: str = "", digits: int = 4) -> str:
    """Format a per-axis vector; three equal values collapse to one."""
    texts = [format_number(item, digits) for item in values]
    body = texts[0] if len(set(texts)) == 1 else ", ".join(texts)
    if len(set(texts)) != 1:
        body = f"({body})"
    return f"{body}\u00a0{unit}" if unit else body
