"""LaTeX to SVG through ziamath: equations that look the same in the browser and in the PDF.

WeasyPrint cannot draw MathML and matplotlib's mathtext cannot set matrices, so every displayed
equation is typeset by ziamath into plain SVG paths (no fonts, no ids, no scripts), which both
Chromium and WeasyPrint render as they render any inline SVG. Typesetting costs tens of ms an
equation, so the SVG is kept in the report's disk cache (:mod:`pidob_design.report.disk_cache`),
keyed on the LaTeX, the size, ziamath's version and this module's source.

A report first renders its page :func:`collecting_equations`, to learn which equations it
shows, and typesets those it lacks at once (:func:`typeset_equations`): reports building at the
same moment lack the same ones, and share the typesetting through the disk cache's claims
(:func:`~pidob_design.report.disk_cache.shared_entries`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from functools import lru_cache, partial
from pathlib import Path

import ziamath
from markupsafe import Markup, escape
from ziamath.tex import tex2mml

from pidob_design.report.background import BackgroundCompute
from pidob_design.report.disk_cache import cache_folder, cached_text, shared_entries
from pidob_design.report.figure_pool import free_cores

__all__ = ["EQUATION_SIZE", "collecting_equations", "equation_svg", "typeset_equations"]

Equation = tuple[str, float]
"""An equation's LaTeX and its font size in px."""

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
_KIND = "equations"
"""Sub-folder of the disk cache holding the typeset equations."""
_COLLECTED: ContextVar[list[Equation] | None] = ContextVar("collected_equations", default=None)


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


def _is_equation_bytes(data: bytes) -> bool:
    try:
        return _is_equation(data.decode("utf-8"))
    except UnicodeDecodeError:
        return False


def _parts(latex: str, size: float) -> tuple[str, ...]:
    return (*_typesetter_identity(), repr(float(size)), latex)


@contextmanager
def collecting_equations() -> Iterator[list[Equation]]:
    """Within this context :func:`equation_svg` typesets nothing: it records each equation
    asked for, in order, in the list this yields, and returns an empty SVG of its label."""
    collected: list[Equation] = []
    token = _COLLECTED.set(collected)
    try:
        yield collected
    finally:
        _COLLECTED.reset(token)


def typeset_equations(equations: Iterable[Equation]) -> None:
    """Typeset into the disk cache each of ``equations`` it lacks, sharing the work with the
    reports that lack them at the same moment, and with a helper process when a core is free
    (:func:`~pidob_design.report.figure_pool.free_cores`); nothing with the cache off (each is
    then typeset when shown).

    Raises
    ------
    ValueError
        If ziamath cannot parse one of them (as :func:`equation_svg`).
    """
    wanted = {_parts(latex, size): (latex, float(size)) for latex, size in equations}
    if not wanted or cache_folder(_KIND) is None:
        return
    names = {str(index): parts for index, parts in enumerate(wanted)}

    def typeset(chosen: list[str]) -> dict[str, bytes]:
        return {name: _typeset(*wanted[names[name]]).encode("utf-8") for name in chosen}

    run = partial(shared_entries, _KIND, names, typeset, suffix=".txt", valid=_is_equation_bytes)
    helper = BackgroundCompute(run) if len(names) > 1 and free_cores() >= 2 else None
    try:
        run()
    finally:
        if helper is not None:
            helper.cancel()  # done: this process has waited for every entry it claimed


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
    collected = _COLLECTED.get()
    if collected is None:
        return _typeset_markup(latex, float(size))
    collected.append((latex, float(size)))
    return Markup('{}{}"></svg>').format(Markup(_OPENING), latex)


@lru_cache(maxsize=1024)
def _typeset_markup(latex: str, size: float) -> Markup:
    return Markup(
        cached_text(_KIND, _parts(latex, size), lambda: _typeset(latex, size), valid=_is_equation)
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
