"""The building blocks of a rendered section: paragraphs, tables, figures, equations.

Section renderers return a :class:`SectionContext` made of these frozen blocks; the jinja
templates know how to draw each ``kind``. Text is plain ``str`` (escaped by jinja's autoescape)
unless it is a :class:`markupsafe.Markup` built with ``Markup(...).format(...)``, which escapes
every inserted value: user text can never become markup.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from markupsafe import Markup

__all__ = [
    "Block",
    "BulletList",
    "Callout",
    "Cell",
    "Columns",
    "Detail",
    "EquationBlock",
    "FigureBlock",
    "Paragraph",
    "Preformatted",
    "SectionContext",
    "Status",
    "Subsection",
    "Table",
]

Text = str | Markup


@dataclass(frozen=True)
class Status:
    """A pass/fail/info badge in a table cell."""

    label: str
    tone: Literal["pass", "fail", "warn", "info", "neutral"]


@dataclass(frozen=True)
class Cell:
    """A table cell with optional emphasis (``highlight`` marks a difference or a winner)."""

    content: Text | Status
    numeric: bool = False
    highlight: bool = False


@dataclass(frozen=True)
class Paragraph:
    """One paragraph of running text."""

    html: Text
    kind: str = field(default="paragraph", init=False)


@dataclass(frozen=True)
class BulletList:
    """A list of short items."""

    items: tuple[Text, ...]
    kind: str = field(default="list", init=False)


@dataclass(frozen=True)
class Callout:
    """A boxed finding, warning or note."""

    html: Text
    tone: Literal["finding", "warning", "note"] = "note"
    title: str = ""
    kind: str = field(default="callout", init=False)


@dataclass(frozen=True)
class Table:
    """A numbered, captioned table.

    Attributes
    ----------
    caption : str or Markup
        Shown above the table after "Table N.".
    header : tuple of str
        Column headings.
    rows : tuple of tuple of Cell
        Body rows.
    number : int
        Assigned by the render context in reading order.
    notes : str or Markup
        Small print below the table.
    widths : tuple of str
        Optional CSS widths per column, so that the table fits an A4 page.
    """

    caption: Text
    header: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    number: int
    notes: Text = ""
    widths: tuple[str, ...] = ()
    compact: bool = False
    kind: str = field(default="table", init=False)


@dataclass(frozen=True)
class FigureBlock:
    """A numbered, captioned figure, embedded as a data URI (SVG)."""

    key: str
    number: int
    caption: Text
    data_uri: str
    alt: str
    width_percent: int = 100
    kind: str = field(default="figure", init=False)


@dataclass(frozen=True)
class EquationBlock:
    """A displayed equation: ziamath SVG markup with an optional tag such as "(4)"."""

    svg: Markup
    tag: str = ""
    note: Text = ""
    kind: str = field(default="equation", init=False)


@dataclass(frozen=True)
class Preformatted:
    """A block of verbatim text (a design file, a listing)."""

    text: str
    title: str = ""
    kind: str = field(default="preformatted", init=False)


@dataclass(frozen=True)
class Detail:
    """A titled card of (term, description) pairs, with an optional badge."""

    title: Text
    entries: tuple[tuple[str, Text], ...]
    status: Status | None = None
    anchor: str = ""
    kind: str = field(default="detail", init=False)


@dataclass(frozen=True)
class Columns:
    """Blocks set side by side on screen and in print (two designs next to each other)."""

    columns: tuple[tuple[str, tuple[Block, ...]], ...]
    kind: str = field(default="columns", init=False)


@dataclass(frozen=True)
class Subsection:
    """A titled group of blocks (h3)."""

    title: str
    blocks: tuple[Block, ...]
    anchor: str = ""
    kind: str = field(default="subsection", init=False)


Block = (
    Paragraph
    | BulletList
    | Callout
    | Table
    | FigureBlock
    | EquationBlock
    | Preformatted
    | Subsection
)


@dataclass(frozen=True)
class SectionContext:
    """What a section renderer returns; the builder adds the number and the anchor.

    Attributes
    ----------
    key : str
        Stable identifier (``"observer"``), also the HTML anchor ``sec-<key>``.
    title : str
        Heading text.
    lead : str or Markup
        One-sentence summary printed under the heading.
    blocks : tuple of Block
        The body.
    number : int
        Display number, consecutive over the sections present.
    """

    key: str
    title: str
    blocks: tuple[Block, ...]
    lead: Text = ""
    number: int = 0

    @property
    def anchor(self) -> str:
        """HTML id of the section heading."""
        return f"sec-{self.key}"

    def subsections(self) -> tuple[Subsection, ...]:
        """The subsections, for the table of contents."""
        return tuple(block for block in self.blocks if isinstance(block, Subsection))
