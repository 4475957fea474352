"""LaTeX to SVG through ziamath: equations that look the same in the browser and in the PDF.

WeasyPrint cannot draw MathML and matplotlib's mathtext cannot set matrices, so every displayed
equation is typeset by ziamath into plain SVG paths (no fonts, no ids, no scripts), which both
Chromium and WeasyPrint render as they render any inline SVG. Typesetting costs tens of ms an
equation, so the SVG is kept in the report's disk cache (:mod:`pidob_design.report.disk_cache`),
keyed on the LaTeX, the size, ziamath's version and this module's source.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import ziamath
from markupsafe import Markup, escape
from ziamath.tex import tex2mml

from pidob_design.report.disk_cache import cached_text

__all__ = ["EQUATION_SIZE", "equation_svg"]

EQUATION_SIZE = 15.0
"""Base font size of displayed equations, in px (about the body text at 11 pt)."""

# SVG 1.1 output draws every glyph as its own path: no <symbol>/<use> ids that could collide
# between the many equations inlined into one HTML document.
ziamath.config.svg2 = False
ziamath.config.precision = 2

_SVG_OPEN = re.compile(r"^<svg\b")
_TABLE = re.compile(r"<mtable(?![^>]*columnspacing)")
MATRIX_COLUMN_SPACING = "0.9em"
"""Space between matrix columns (ziamath's default 0.3em runs the entries together)."""
_OPENING = '<svg class="equation" role="img" aria-label="'


@lru_cache(maxsize=1)
def _typesetter_identity() -> tuple[str, ...]:
    """What besides the LaTeX and the size decides the SVG: ziamath and this module's code."""
    return (
        f"ziamath {ziamath.__version__}",
        f"svg2={ziamath.config.svg2} precision={ziamath.config.precision}",
        Path(__file__).read_text(encoding="utf-8"),
    )


def _is_equation(text: str) -> bool:
    return text.startswith(_OPENING) and text.rstrip().endswith("</svg>")


@lru_cache(maxsize=1024)
def equation_svg(latex: str, size: float = EQUATION_SIZE) -> Markup:
    """Typeset ``latex`` and return inline SVG markup.

    Parameters
    ----------
    latex : str
        A LaTeX math expression (no surrounding ``$``), such as the strings of
        :mod:`pidob_design.symbolic.latex`.
    size : float
        Font size in px.

    Returns
    -------
    Markup
        ``<svg class="equation" role="img" aria-label="…">…</svg>``; the LaTeX source, escaped,
        is the accessible label.

    Raises
    ------
    ValueError
        If ziamath cannot parse ``latex`` (a bug in the caller's string, not user input).
    """
    parts = (*_typesetter_identity(), repr(float(size)), latex)
    return Markup(
        cached_text("equations", parts, lambda: _typeset(latex, size), valid=_is_equation)
    )


def _typeset(latex: str, size: float) -> str:
    """Typeset ``latex`` with ziamath (the uncached work of :func:`equation_svg`)."""
    try:
        mathml = tex2mml(latex, inline=False)
        mathml = _TABLE.sub(f'<mtable columnspacing="{MATRIX_COLUMN_SPACING}"', mathml)
        svg = ziamath.Math(mathml, size=size).svg()
    except Exception as error:  # ziamath raises assorted parser errors
        raise ValueError(f"cannot typeset LaTeX {latex!r}: {error}") from error
    opening = f'{_OPENING}{escape(latex)}"'
    return _SVG_OPEN.sub(lambda _: opening, svg, count=1)
