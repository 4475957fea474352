"""The vector pieces of a printed report: figures and equations drawn once, kept, and stamped.

WeasyPrint draws SVG in Python, path by path: in a report of a dozen figures and seventy
equations that is more than half of the printing time, and a design edited and printed again
draws most of them unchanged. The same SVG always draws the same PDF, so each piece is drawn on
a page of its own, exactly its size, and that one-page PDF is kept in the report's disk cache
(:mod:`pidob_design.report.disk_cache`) under the SHA-256 of its SVG text, WeasyPrint's version
and this module's source.

:func:`print_layout` finds the pieces of a page (SVG images given as ``data:`` URIs, such as
the figures, and the inline SVG of the typeset equations) and, for those whose drawing is at
hand, puts in their place an empty SVG of the same size, viewBox and attributes. The page lays
out exactly as it would with the pieces (layout sees only their size), and
:mod:`pidob_design.report.pdf` then stamps each drawing into the box WeasyPrint gave its
placeholder. A piece without a drawing (the cache off, or a drawing that failed) stays in the
page and WeasyPrint draws it there as before.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import html
import io
import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import weasyprint

from pidob_design.report.disk_cache import cache_folder, read_batch, shared_entries

__all__ = [
    "MAX_PIECE_ENTRIES",
    "PIECES_PER_DRAWING",
    "PIECE_ATTRIBUTE",
    "PIECE_CACHE_KIND",
    "PrintLayout",
    "VectorPiece",
    "draw_and_keep",
    "draw_pieces",
    "find_pieces",
    "kept_drawings",
    "piece_drawings",
    "print_layout",
    "svg_key",
]

PIECE_ATTRIBUTE = "data-pdf-piece"
"""Attribute that marks a placeholder; its value is the piece's index in the layout."""

PIECE_CACHE_KIND = "pdf-pieces"
"""Sub-folder of the disk cache holding the drawn pieces."""

MAX_PIECE_ENTRIES = 2048
"""Drawn pieces kept (an equation's is a few kB, a figure's some tens of kB); the least
recently used go first."""

PIECES_PER_DRAWING = 10
"""Pieces drawn in one WeasyPrint document when they are drawn for the disk cache: few enough
for two reports to share the drawing, enough to spread WeasyPrint's cost of starting one."""

_PIECE = re.compile(
    r'<img\b(?P<before>[^>]*?)\ssrc="data:image/svg\+xml;base64,(?P<data>[A-Za-z0-9+/=]+)"'
    r'|(?P<equation><svg class="equation"[^>]*>.*?</svg>)',
    re.DOTALL,
)
"""An SVG image given as a ``data:`` URI (up to its ``src``), or an equation's inline SVG."""
_SVG_OPENING = re.compile(r"<svg\b[^>]*>", re.DOTALL)
_LENGTH = re.compile(r"\s*(?P<number>\d+(?:\.\d*)?|\.\d+)\s*(?P<unit>px|pt|mm|cm|in)?\s*")


def svg_key(svg: str | bytes) -> str:
    """SHA-256 (hex) of an SVG text (UTF-8): the key of its piece and of its drawing."""
    return hashlib.sha256(svg.encode("utf-8") if isinstance(svg, str) else svg).hexdigest()


def _attribute(opening: str, name: str) -> str | None:
    match = re.search(rf'\s{name}="([^"]*)"', opening)
    return None if match is None else html.unescape(match.group(1))


def _css_length(value: str | None) -> str | None:
    """An absolute SVG length as CSS (``"482.4pt"``, unitless is px), or None if not absolute."""
    if value is None:
        return None
    match = _LENGTH.fullmatch(value)
    if match is None or float(match.group("number")) <= 0.0:
        return None
    return match.group("number") + (match.group("unit") or "px")


@dataclass(frozen=True)
class VectorPiece:
    """One SVG drawing of a page, its size and the placeholder that takes its place.

    Attributes
    ----------
    svg : str
        The SVG text: a whole document for an image, the inline element for an equation.
    width, height : str
        Its size as CSS lengths (``"482.4pt"``, ``"296.14px"``).
    inline : bool
        Inline ``<svg>`` in the page (an equation) rather than an ``<img>``.
    """

    svg: str
    width: str
    height: str
    inline: bool

    @property
    def key(self) -> str:
        """:func:`svg_key` of the SVG text: equal pieces share one drawing."""
        return svg_key(self.svg)

    def placeholder(self, index: int) -> str:
        """The markup that takes this piece's place: an empty SVG of the same size."""
        opening = _SVG_OPENING.search(self.svg)
        assert opening is not None  # a piece is only made from an SVG opening tag
        tag = opening.group(0)
        if self.inline:
            return f'{tag[:-1].rstrip("/")} {PIECE_ATTRIBUTE}="{index}"></svg>'
        size = f'width="{self.width}" height="{self.height}"'
        view_box = _attribute(tag, "viewBox")
        if view_box is not None:
            size += f' viewBox="{html.escape(view_box)}"'
        empty = f'<svg xmlns="http://www.w3.org/2000/svg" {size}></svg>'
        return "data:image/svg+xml;base64," + base64.b64encode(empty.encode("utf-8")).decode()


def _piece_of(svg: str, *, inline: bool) -> VectorPiece | None:
    opening = _SVG_OPENING.search(svg)
    if opening is None:
        return None
    width = _css_length(_attribute(opening.group(0), "width"))
    height = _css_length(_attribute(opening.group(0), "height"))
    if width is None or height is None:
        return None  # a relative size depends on the layout: left for WeasyPrint to draw
    return VectorPiece(svg, width, height, inline)


def _matched_piece(match: re.Match[str]) -> VectorPiece | None:
    """The piece a :data:`_PIECE` match holds, or None if it cannot be drawn apart."""
    if match.group("equation") is not None:
        return _piece_of(match.group("equation"), inline=True)
    try:
        svg = base64.b64decode(match.group("data"), validate=True).decode("utf-8")
    except (binascii.Error, UnicodeDecodeError):
        return None
    return _piece_of(svg, inline=False)


def find_pieces(page: str) -> list[VectorPiece]:
    """The pieces of ``page`` that can be drawn apart, in the order they appear."""
    pieces = (_matched_piece(match) for match in _PIECE.finditer(page))
    return [piece for piece in pieces if piece is not None]


@dataclass(frozen=True)
class PrintLayout:
    """A page with placeholders, and what each placeholder stands for.

    Attributes
    ----------
    html : str
        The page, each drawn piece replaced by a placeholder marked ``data-pdf-piece="i"``.
    pieces : tuple of VectorPiece
        ``pieces[i]`` is the piece of placeholder ``i``.
    drawings : Mapping[str, bytes]
        One-page PDF of each piece, by :attr:`VectorPiece.key`.
    """

    html: str
    pieces: tuple[VectorPiece, ...] = ()
    drawings: Mapping[str, bytes] = field(default_factory=dict)


def print_layout(page: str, drawings: Mapping[str, bytes]) -> PrintLayout:
    """Replace each piece of ``page`` that has a drawing in ``drawings`` by its placeholder."""
    pieces: list[VectorPiece] = []

    def placeholder(match: re.Match[str]) -> str:
        piece = _matched_piece(match)
        if piece is None or piece.key not in drawings:
            return match.group(0)
        pieces.append(piece)
        index = len(pieces) - 1
        if piece.inline:
            return piece.placeholder(index)
        before = match.group("before")
        return f'<img{before} {PIECE_ATTRIBUTE}="{index}" src="{piece.placeholder(index)}"'

    marked = _PIECE.sub(placeholder, page)
    used = {piece.key: drawings[piece.key] for piece in pieces}
    return PrintLayout(marked, tuple(pieces), used)


def _piece_page(index: int, piece: VectorPiece) -> tuple[str, str]:
    """The CSS and the body of the page piece ``index`` is drawn on."""
    name = f"piece{index}"
    css = (
        f"@page {name} {{ size: {piece.width} {piece.height}; margin: 0 }}\n"
        f".{name} {{ page: {name}; width: {piece.width}; height: {piece.height}; }}"
    )
    if piece.inline:
        content = piece.svg
    else:
        uri = "data:image/svg+xml;base64," + base64.b64encode(piece.svg.encode()).decode()
        content = f'<img src="{uri}" alt="">'
    return css, f'<div class="piece {name}">{content}</div>'


def draw_pieces(pieces: Sequence[VectorPiece]) -> dict[str, bytes]:
    """Draw each piece by WeasyPrint as a one-page PDF of exactly its size.

    The pieces are drawn in one document of one page each (one page size per piece); a
    document whose page count does not match draws nothing, and the pieces stay in the page.

    Returns
    -------
    dict
        One-page PDF by :attr:`VectorPiece.key`.
    """
    import pikepdf

    unique = list({piece.key: piece for piece in pieces}.values())
    if not unique:
        return {}
    pages = [_piece_page(index, piece) for index, piece in enumerate(unique)]
    style = (
        "html, body { margin: 0; padding: 0 }\n"
        ".piece { overflow: hidden }\n"
        ".piece > img, .piece > svg { display: block; width: 100%; height: 100% }\n"
        + "\n".join(css for css, _ in pages)
    )
    document = (
        f"<!DOCTYPE html><html><head><style>{style}</style></head><body>"
        + "".join(body for _, body in pages)
        + "</body></html>"
    )
    logging.getLogger("weasyprint").setLevel(logging.ERROR)
    fetcher = weasyprint.URLFetcher(allowed_protocols=("data",), fail_on_errors=True)
    drawn = weasyprint.HTML(string=document, url_fetcher=fetcher).write_pdf()
    with pikepdf.open(io.BytesIO(drawn)) as source:
        if len(source.pages) != len(unique):
            return {}
        drawings = {}
        for piece, page in zip(unique, source.pages, strict=True):
            with pikepdf.new() as single:
                single.pages.append(page)
                buffer = io.BytesIO()
                single.save(buffer, deterministic_id=True)
            drawings[piece.key] = buffer.getvalue()
    return drawings


def _one_page_pdf(data: bytes) -> bool:
    import pikepdf

    if not data.startswith(b"%PDF-"):
        return False
    try:
        with pikepdf.open(io.BytesIO(data)) as document:
            return len(document.pages) == 1
    except pikepdf.PdfError:
        return False


@lru_cache(maxsize=1)
def _drawer_identity() -> tuple[str, ...]:
    """What besides the SVG decides a drawing: WeasyPrint and pikepdf, and this module."""
    import pikepdf

    return (
        f"weasyprint {weasyprint.__version__}",
        f"pikepdf {pikepdf.__version__}",
        Path(__file__).read_text(encoding="utf-8"),
    )


def _parts(pieces: Sequence[VectorPiece]) -> dict[str, tuple[str, ...]]:
    return {piece.key: (*_drawer_identity(), piece.svg) for piece in pieces}


def kept_drawings(pieces: Sequence[VectorPiece]) -> tuple[dict[str, bytes], list[VectorPiece]]:
    """The drawings the disk cache holds, and the pieces it lacks (each once, in page order).

    With the cache off (:func:`pidob_design.report.disk_cache.cache_folder` is None) nothing is
    drawn apart and nothing is lacking: every piece stays in the page, as drawing it twice
    would only cost time.
    """
    if cache_folder(PIECE_CACHE_KIND) is None:
        return {}, []
    unique = {piece.key: piece for piece in pieces}
    found, missing = read_batch(
        PIECE_CACHE_KIND, _parts(list(unique.values())), valid=_one_page_pdf
    )
    return found, [unique[key] for key in missing]


def draw_and_keep(pieces: Sequence[VectorPiece]) -> dict[str, bytes]:
    """Draw ``pieces`` (:func:`draw_pieces`) and keep their drawings in the disk cache.

    The drawing is shared, :data:`PIECES_PER_DRAWING` at a time, with the reports that lack
    the same pieces at the same moment (:func:`~pidob_design.report.disk_cache.shared_entries`):
    two reports of the same equations each draw about half.
    """
    unique = {piece.key: piece for piece in pieces}
    return shared_entries(
        PIECE_CACHE_KIND,
        _parts(list(unique.values())),
        lambda keys: draw_pieces([unique[key] for key in keys]),
        suffix=".bin",
        valid=_one_page_pdf,
        chunk=PIECES_PER_DRAWING,
        keep=MAX_PIECE_ENTRIES,
    )


def piece_drawings(pieces: Sequence[VectorPiece]) -> dict[str, bytes]:
    """The one-page PDF of each piece: read from the disk cache, the others drawn at once.

    Returns
    -------
    dict
        One-page PDF by :attr:`VectorPiece.key`; a piece whose drawing failed is absent, and
        with the cache off there are none (see :func:`kept_drawings`).
    """
    found, missing = kept_drawings(pieces)
    if missing:
        found.update(draw_and_keep(missing))
    return found
