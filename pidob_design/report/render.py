"""Render a report document to one self-contained HTML page with jinja2 (autoescape on).

The same HTML is what the browser shows and what WeasyPrint prints: the stylesheet's
``@media print`` and ``@page`` rules add the A4 page box, the running header and footer, page
numbers and the table of contents' page references.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import jinja2
from markupsafe import Markup

from pidob_design.report.blocks import SectionContext

__all__ = ["Document", "render_html", "stylesheet"]


@dataclass(frozen=True)
class Document:
    """Everything the page template needs.

    Attributes
    ----------
    title : str
        Document title (``<title>`` and the running header).
    heading : str
        The large name on the title block (user text, escaped).
    description : str
        The design's description (user text, escaped).
    sections : sequence of SectionContext
        Numbered sections in reading order.
    facts : sequence of (label, value)
        Short key facts on the title block (generation time, commit, SHA-256, ...).
    links : sequence of (label, href)
        Companion files (PDF, explorer, results.json), shown on screen only.
    kind : str
        ``"report"`` or ``"comparison"``.
    """

    title: str
    heading: str
    description: str
    sections: Sequence[SectionContext]
    facts: Sequence[tuple[str, str]] = ()
    links: Sequence[tuple[str, str]] = ()
    kind: str = "report"
    subtitle: str = "Design review"
    notices: Sequence[str] = field(default_factory=tuple)


@lru_cache(maxsize=1)
def _environment() -> jinja2.Environment:
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("pidob_design.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    return environment


@lru_cache(maxsize=1)
def stylesheet() -> Markup:
    """The report's stylesheet, inlined into every page (trusted package data)."""
    text = resources.files("pidob_design.report").joinpath("templates/report.css").read_text()
    return Markup(text)


def render_html(document: Document) -> str:
    """Render ``document`` to a complete HTML page (UTF-8 text)."""
    template = _environment().get_template("report.html.j2")
    return template.render(document=document, css=stylesheet())
