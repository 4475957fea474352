"""HTML to A4 PDF through WeasyPrint.

The page box, running header and footer, "Page N of M" and the table of contents' page
numbers (``target-counter``) are all in the stylesheet's print rules; this module only drives
WeasyPrint on the already rendered, self-contained HTML (no network access is possible: every
resource is inline, and the URL fetcher accepts ``data:`` URIs only and fails on anything
else).

The figures and equations are laid out as same-size placeholders and their drawings are
stamped into the placeholders' boxes with pikepdf: the page is the one WeasyPrint would draw
with the SVG in it, at a fraction of the time. A figure's drawing is the PDF matplotlib drew
beside its SVG (:class:`~pidob_design.report.figures.Figure`); the equations', and those of any
SVG given without one, are drawn by WeasyPrint once and kept
(:mod:`pidob_design.report.pdf_pieces`).
"""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from functools import partial

import weasyprint

from pidob_design.report.background import BackgroundCompute
from pidob_design.report.figure_pool import free_cores
from pidob_design.report.figures import Figure
from pidob_design.report.pdf_pieces import (
    PIECE_ATTRIBUTE,
    PrintLayout,
    VectorPiece,
    draw_and_keep,
    find_pieces,
    kept_drawings,
    print_layout,
    svg_key,
)

__all__ = ["Placement", "html_to_pdf", "placements"]

_POINTS_PER_PIXEL = 0.75
"""CSS px to PDF pt (96 px and 72 pt to the inch)."""


@dataclass(frozen=True)
class Placement:
    """Where a placeholder was laid out: its page and its content box in PDF points.

    Attributes
    ----------
    page : int
        Index of the page (0 is the first).
    piece : int
        Index of the piece in :attr:`PrintLayout.pieces`.
    left, bottom, right, top : float
        The content box in the page's PDF coordinates (origin at the bottom left), pt.
    """

    page: int
    piece: int
    left: float
    bottom: float
    right: float
    top: float


def placements(document: weasyprint.Document) -> Iterator[Placement]:
    """The boxes of the placeholders of a rendered ``document``, page by page."""
    scale = _POINTS_PER_PIXEL  # write_pdf's default zoom of 1
    for number, page in enumerate(document.pages):
        for box in page._page_box.descendants():  # WeasyPrint exposes no public box tree
            element = getattr(box, "element", None)
            index = None if element is None else element.get(PIECE_ATTRIBUTE)
            if index is None or box.element_tag.rsplit("}", 1)[-1] not in ("img", "svg"):
                continue
            left, top = box.content_box_x(), box.content_box_y()
            yield Placement(
                page=number,
                piece=int(index),
                left=left * scale,
                bottom=(page.height - top - box.height) * scale,
                right=(left + box.width) * scale,
                top=(page.height - top) * scale,
            )


def _stamp(pdf: bytes, layout: PrintLayout, boxes: list[Placement]) -> bytes:
    """Draw each piece of ``layout`` into its placeholder's box, as a form XObject.

    Each drawing is copied into the document once, under a name fixed by its order, and each
    page's placements are appended to its content in one ``q … Q`` group, so that the same
    input always gives the same bytes.
    """
    import pikepdf

    if not boxes:
        return pdf
    with pikepdf.open(io.BytesIO(pdf)) as document:
        forms: dict[str, pikepdf.Object] = {}
        sources = []
        try:
            for key, drawing in layout.drawings.items():
                source = pikepdf.open(io.BytesIO(drawing))
                sources.append(source)
                forms[key] = document.copy_foreign(source.pages[0].as_form_xobject())
            by_page: dict[int, list[bytes]] = {}
            for number, box in enumerate(boxes):
                page = document.pages[box.page]
                form = forms[layout.pieces[box.piece].key]
                name = page.add_resource(
                    form, pikepdf.Name.XObject, pikepdf.Name(f"/Piece{number}")
                )
                rectangle = pikepdf.Rectangle(box.left, box.bottom, box.right, box.top)
                by_page.setdefault(box.page, []).append(
                    page.calc_form_xobject_placement(form, name, rectangle, allow_expand=True)
                )
            for number, drawn in by_page.items():
                page = document.pages[number]
                page.contents_add(b"q\n", prepend=True)
                page.contents_add(b"Q\n" + b"".join(drawn), prepend=False)
            buffer = io.BytesIO()
            document.save(buffer, deterministic_id=True)
        finally:
            for source in sources:
                source.close()
    return buffer.getvalue()


def _render(layout: PrintLayout, title: str) -> weasyprint.Document:
    fetcher = weasyprint.URLFetcher(allowed_protocols=("data",), fail_on_errors=True)
    document = weasyprint.HTML(string=layout.html, url_fetcher=fetcher).render()
    document.metadata.title = title
    document.metadata.generator = "pidob_design"
    return document


def _drawn_beside(missing: list[VectorPiece]) -> BackgroundCompute | None:
    """The missing pieces drawn in a forked process while the page is laid out here, when a
    core is free for it (:func:`~pidob_design.report.figure_pool.free_cores`)."""
    if not missing or free_cores() < 2:
        return None
    return BackgroundCompute(partial(draw_and_keep, missing))


def html_to_pdf(html: str, title: str, figures: Iterable[Figure] = ()) -> bytes:
    """Render ``html`` (a complete page) to PDF bytes.

    The figures given with their PDF, and the other pieces (equations, SVG images) whose
    drawings are kept, are laid out as placeholders and stamped; pieces not yet drawn are
    drawn first, or, when a core is free, beside the layout (their placeholders wait for them;
    should a drawing fail, the page is laid out again with that piece inline).

    Parameters
    ----------
    html : str
        Self-contained page from :func:`pidob_design.report.render.render_html`.
    title : str
        PDF document title (metadata).
    figures : iterable of Figure
        The page's figures: each one shown as its SVG and carrying its PDF is stamped from
        that PDF (the SVG is neither drawn nor looked up).

    Returns
    -------
    bytes
        The PDF.
    """
    logging.getLogger("weasyprint").setLevel(logging.ERROR)
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    given = {svg_key(figure.svg): figure.pdf for figure in figures if figure.pdf}
    drawings, missing = kept_drawings(
        [piece for piece in find_pieces(html) if piece.key not in given]
    )
    drawings.update(given)
    beside = _drawn_beside(missing)
    if beside is None and missing:
        drawings.update(draw_and_keep(missing))
    pending = {} if beside is None else {piece.key: b"" for piece in missing}
    layout = print_layout(html, {**drawings, **pending})
    document = _render(layout, title)
    if beside is not None:
        with contextlib.suppress(RuntimeError):  # not drawn: inline, laid out again below
            drawings.update(beside.result().value)
        if any(key not in drawings for key in pending):
            layout = print_layout(html, drawings)
            document = _render(layout, title)
        else:
            layout = replace(layout, drawings={key: drawings[key] for key in layout.drawings})
    return _stamp(document.write_pdf(), layout, list(placements(document)))
