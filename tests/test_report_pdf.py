"""Printing (pidob_design.report.pdf): the pieces stamped into their placeholders give the page
WeasyPrint draws with the SVG inline, pixel for pixel (text within a pixel of its place), and
the same bytes every time."""

from __future__ import annotations

import io
import subprocess
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pikepdf
import pytest
from PIL import Image
from scipy import ndimage

from pidob_design.report import pdf
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT
from pidob_design.report.equations import equation_svg
from pidob_design.report.figures import Figure, finish, new_figure
from pidob_design.report.pdf import html_to_pdf
from pidob_design.report.pdf_pieces import PIECE_CACHE_KIND, find_pieces

if TYPE_CHECKING:
    from pidob_design.report.builder import ReportOutput

DIFFERENT_LEVEL = 64
"""Grey levels (of 255) by which a pixel must differ to count: anti-aliasing of the same shape
drawn in another order stays below it."""
DIFFERENT_SHARE = 2e-4
"""Share of the page's pixels allowed to differ by that much (about 190 of an A4 page at
100 dpi)."""
NEIGHBOURHOOD = 3
"""Pixels (a square of this side) within which a pixel may find its value in the other page.
matplotlib's PDF sets the figures' text in Type 3 fonts where their SVG has outlines, and
poppler places Type 3 glyphs on whole pixels: the same text, up to a pixel away."""


def _differing(expected: np.ndarray, actual: np.ndarray) -> int:
    """Pixels of ``actual`` farther than DIFFERENT_LEVEL from every value ``expected`` has
    within the NEIGHBOURHOOD around them, and the other way round."""
    lowest = ndimage.minimum_filter(expected, size=NEIGHBOURHOOD)
    highest = ndimage.maximum_filter(expected, size=NEIGHBOURHOOD)
    one_way = (actual < lowest - DIFFERENT_LEVEL) | (actual > highest + DIFFERENT_LEVEL)
    lowest = ndimage.minimum_filter(actual, size=NEIGHBOURHOOD)
    highest = ndimage.maximum_filter(actual, size=NEIGHBOURHOOD)
    other_way = (expected < lowest - DIFFERENT_LEVEL) | (expected > highest + DIFFERENT_LEVEL)
    return int(np.count_nonzero(one_way | other_way))


def _figures() -> tuple[Figure, Figure]:
    figure, axes = new_figure(1, 2, height=2.2)
    grid = np.linspace(0.0, 4.0, 200)
    axes[0, 0].plot(grid, np.sin(3.0 * grid), label="sin")
    axes[0, 1].semilogy(grid, np.exp(grid), label="exp")
    axes[0, 1].set_title("log axis")
    drawn = finish(figure, "test", "A test figure", "two panels")
    narrow = finish(new_figure(height=1.5)[0], "narrow", "An empty axes", "axes", 60)
    return drawn, narrow


def _page(drawn: Figure, narrow: Figure) -> str:
    matrix = equation_svg(r"A = \begin{bmatrix} -k_1 & 1 \\ -k_2 & 0 \end{bmatrix}")
    return (
        "<!DOCTYPE html><html><head><style>@page { size: A4; margin: 12mm }"
        " img { display: block; width: 100% } .narrow { width: 60% }"
        " .equation-body svg { max-width: 100%; height: auto }</style></head><body>"
        f'<h1>Printing</h1><p>Some text before.</p><img src="{drawn.data_uri}" alt="two">'
        f'<p>An equation:</p><div class="equation-body">{matrix}</div>'
        f'<img class="narrow" src="{narrow.data_uri}" alt="narrow">'
        f"<p>An inline {equation_svg('x^2')} equation.</p></body></html>"
    )


def _rasterised(pdf: bytes, scratch: Path, name: str, dpi: int = 100) -> list[np.ndarray]:
    path = scratch / f"{name}.pdf"
    path.write_bytes(pdf)
    subprocess.run(
        ["pdftoppm", "-r", str(dpi), "-gray", "-png", str(path), str(scratch / name)],
        check=True,
        capture_output=True,
        timeout=120,
    )
    return [
        np.asarray(Image.open(item).convert("L"), dtype=float)
        for item in sorted(scratch.glob(f"{name}-*.png"))
    ]


def _page_difference(reference: bytes, stamped: bytes, scratch: Path) -> float:
    """Share of the pixels of two one-page PDFs that differ (:func:`_differing`), at 100 dpi."""
    expected = _rasterised(reference, scratch, "reference")
    actual = _rasterised(stamped, scratch, "stamped")
    assert len(expected) == len(actual) == 1
    assert expected[0].shape == actual[0].shape
    return _differing(expected[0], actual[0]) / expected[0].size


@pytest.fixture(scope="module")
def figures() -> tuple[Figure, Figure]:
    return _figures()


@pytest.fixture(scope="module")
def page(figures: tuple[Figure, Figure]) -> str:
    return _page(*figures)


@pytest.fixture(scope="module")
def reference(page: str) -> bytes:
    """The page as WeasyPrint draws it with every SVG inline (the disk cache off)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENVIRONMENT, "")
        return html_to_pdf(page, "reference")


def test_stamped_pieces_print_the_page_weasyprint_draws(
    page: str, reference: bytes, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path / "cache"))
    stamped = html_to_pdf(page, "reference")
    with pikepdf.open(io.BytesIO(stamped)) as document:
        names = {str(name) for name in document.pages[0].resources.XObject}
    assert {f"/Piece{index}" for index in range(len(find_pieces(page)))} <= names
    assert len(find_pieces(page)) == 4
    assert _page_difference(reference, stamped, tmp_path) <= DIFFERENT_SHARE
    (printed,) = _rasterised(stamped, tmp_path, "ink")
    assert np.count_nonzero(printed < 128) > 2000  # the page has ink: figures were drawn


@pytest.mark.parametrize("cache", ["cache-on", "cache-off"])
def test_figures_print_from_their_own_pdf_as_weasyprint_draws_their_svg(
    cache: str,
    figures: tuple[Figure, Figure],
    page: str,
    reference: bytes,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path / "cache") if cache == "cache-on" else "")
    stamped = html_to_pdf(page, "reference", figures)
    if cache == "cache-on":  # the figures' SVG were neither drawn nor kept: the equations were
        assert len(list((tmp_path / "cache" / PIECE_CACHE_KIND).glob("*.bin"))) == 2
    assert _page_difference(reference, stamped, tmp_path) <= DIFFERENT_SHARE


def test_the_comparison_tells_a_figure_stamped_in_the_wrong_place(
    figures: tuple[Figure, Figure],
    page: str,
    reference: bytes,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The check above can fail: the wide figure's drawing in the narrow one's box (and the
    other way round) is told apart."""
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    wide, narrow = figures
    swapped = (replace(wide, pdf=narrow.pdf), replace(narrow, pdf=wide.pdf))
    stamped = html_to_pdf(page, "reference", swapped)
    assert _page_difference(reference, stamped, tmp_path) > 10 * DIFFERENT_SHARE


def test_print_is_the_same_bytes_drawn_afresh_or_read_back(
    page: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    drawn_afresh = html_to_pdf(page, "twice")
    assert len(list((tmp_path / PIECE_CACHE_KIND).glob("*.bin"))) == 4
    assert html_to_pdf(page, "twice") == drawn_afresh


def test_metadata_survives_the_stamping(
    page: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    with pikepdf.open(io.BytesIO(html_to_pdf(page, "Design review: x"))) as document:
        assert str(document.docinfo["/Title"]) == "Design review: x"
        assert str(document.docinfo["/Creator"]) == "pidob_design"


@pytest.mark.slow
def test_every_page_of_a_report_prints_as_weasyprint_draws_it(
    hostile_paper_report: ReportOutput, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = hostile_paper_report.folder
    page = (folder / "index.html").read_text(encoding="utf-8")
    stamped = (folder / f"{folder.name}.pdf").read_bytes()
    with pikepdf.open(io.BytesIO(stamped)) as document:
        placed = len(
            {
                str(name)
                for item in document.pages
                if "/XObject" in item.resources
                for name in item.resources.XObject
                if str(name).startswith("/Piece")
            }
        )  # WeasyPrint's pages share one resource dictionary: names are counted once
    assert placed == len(find_pieces(page)) >= 70  # every figure and equation was stamped
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    reference = html_to_pdf(page, "reference")
    # At 100 dpi, not lower: strokes thinner than a pixel (a minus sign at 50 dpi) are shaded
    # differently by poppler in WeasyPrint's drawing of an SVG and in matplotlib's PDF.
    expected = _rasterised(reference, tmp_path, "reference")
    actual = _rasterised(stamped, tmp_path, "stamped")
    assert len(expected) == len(actual)
    for number, (drawn, printed) in enumerate(zip(expected, actual, strict=True), start=1):
        assert drawn.shape == printed.shape
        assert _differing(drawn, printed) <= DIFFERENT_SHARE * drawn.size, f"page {number}"


@pytest.mark.parametrize("cores", [1, 2], ids=["drawn-first", "drawn-beside-the-layout"])
def test_missing_pieces_drawn_first_or_beside_print_the_same_bytes(
    page: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cores: int
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path / "reference"))
    monkeypatch.setattr(pdf, "free_cores", lambda: 1)
    reference = html_to_pdf(page, "same")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path / "empty"))
    monkeypatch.setattr(pdf, "free_cores", lambda: cores)
    assert html_to_pdf(page, "same") == reference
    assert len(list((tmp_path / "empty" / PIECE_CACHE_KIND).glob("*.bin"))) == 4


def _fail(pieces: object) -> dict[str, bytes]:
    raise RuntimeError("drawing failed")


def test_a_failed_drawing_beside_the_layout_leaves_the_pieces_inline(
    page: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    inline = html_to_pdf(page, "inline")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    monkeypatch.setattr(pdf, "free_cores", lambda: 2)
    monkeypatch.setattr(pdf, "draw_and_keep", _fail)
    assert html_to_pdf(page, "inline") == inline
    assert not list((tmp_path / PIECE_CACHE_KIND).glob("*.bin"))
