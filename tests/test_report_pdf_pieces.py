"""The vector pieces of a printed page (pidob_design.report.pdf_pieces): found, drawn apart,
kept in the disk cache and replaced by same-size placeholders."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import pikepdf
import pytest

from pidob_design.report import pdf_pieces
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT
from pidob_design.report.equations import equation_svg
from pidob_design.report.pdf_pieces import (
    PIECE_ATTRIBUTE,
    PIECE_CACHE_KIND,
    VectorPiece,
    draw_pieces,
    find_pieces,
    piece_drawings,
    print_layout,
)

POINTS_PER_PIXEL = 0.75
"""CSS Values 3 §6.2: 1 px = 1/96 in and 1 pt = 1/72 in."""


def _svg_image(width: str, height: str, colour: str = "#0b5fa5") -> str:
    svg = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 100 50"><rect x="10" y="10" width="80" height="30" fill="{colour}"/></svg>'
    )
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode()).decode()


def _page(*parts: str) -> str:
    return "<!DOCTYPE html><html><body>" + "".join(parts) + "</body></html>"


@pytest.fixture
def equation() -> str:
    return str(equation_svg(r"\dot{x} = A x + B u"))


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("482.4pt", "482.4pt"),
        ("296.14", "296.14px"),
        ("2in", "2in"),
        (".5cm", ".5cm"),
        ("100%", None),
        ("0", None),
        ("-3px", None),
        ("auto", None),
        (None, None),
    ],
    ids=[
        "points",
        "unitless-is-px",
        "inches",
        "leading-dot",
        "percent",
        "zero",
        "negative",
        "keyword",
        "absent",
    ],
)
def test_css_length_keeps_absolute_positive_lengths_only(
    value: str | None, expected: str | None
) -> None:
    assert pdf_pieces._css_length(value) == expected


def test_find_pieces_takes_svg_images_and_equations_in_page_order(equation: str) -> None:
    page = _page(
        f'<img src="{_svg_image("200pt", "100pt")}" alt="a">',
        f"<div>{equation}</div>",
        f'<img src="{_svg_image("100%", "50%")}" alt="relative size: laid out by WeasyPrint">',
        '<img src="data:image/png;base64,iVBORw0KGgo=" alt="raster">',
        f'<img src="{_svg_image("20pt", "10pt", "#c8553d")}" alt="b">',
    )
    pieces = find_pieces(page)
    assert [(piece.width, piece.height, piece.inline) for piece in pieces] == [
        ("200pt", "100pt", False),
        (pieces[1].width, pieces[1].height, True),
        ("20pt", "10pt", False),
    ]
    assert pieces[1].svg == equation
    assert pieces[1].width.endswith("px")


def test_print_layout_replaces_only_drawn_pieces_by_same_size_placeholders(equation: str) -> None:
    kept = _svg_image("20pt", "10pt", "#c8553d")
    page = _page(
        f'<figure><img src="{_svg_image("200pt", "100pt")}" alt="a"></figure>',
        f"<div>{equation}</div>",
        f'<img src="{kept}" alt="b">',
    )
    first, inline, last = find_pieces(page)
    layout = print_layout(page, {first.key: b"first", inline.key: b"equation"})
    assert layout.pieces == (first, inline)
    assert dict(layout.drawings) == {first.key: b"first", inline.key: b"equation"}
    assert f'{PIECE_ATTRIBUTE}="0"' in layout.html and f'{PIECE_ATTRIBUTE}="1"' in layout.html
    assert kept in layout.html  # no drawing: stays for WeasyPrint to draw
    assert equation not in layout.html
    placeholders = find_pieces(layout.html)
    assert [(item.width, item.height) for item in placeholders] == [
        (first.width, first.height),
        (inline.width, inline.height),
        (last.width, last.height),
    ]
    assert 'viewBox="0 0 100 50"' in placeholders[0].svg
    assert "<rect" not in placeholders[0].svg and "<path" not in placeholders[1].svg
    assert 'alt="a"></figure>' in layout.html  # the image keeps its other attributes


def test_equal_pieces_share_one_key(equation: str) -> None:
    one, two = find_pieces(_page(equation, equation))
    assert one.key == two.key
    assert one.key != VectorPiece(equation.replace("black", "red"), one.width, one.height, True).key


def test_each_piece_is_drawn_on_one_page_of_exactly_its_size(equation: str) -> None:
    pieces = find_pieces(
        _page(f'<img src="{_svg_image("200pt", "100pt")}" alt="">', equation, equation)
    )
    drawings = draw_pieces(pieces)
    assert set(drawings) == {pieces[0].key, pieces[1].key}
    for piece in pieces[:2]:
        with pikepdf.open(io.BytesIO(drawings[piece.key])) as document:
            assert len(document.pages) == 1
            left, bottom, right, top = (float(value) for value in document.pages[0].mediabox)
        expected = [
            float(length[:-2]) * (1.0 if length.endswith("pt") else POINTS_PER_PIXEL)
            for length in (piece.width, piece.height)
        ]
        assert right - left == pytest.approx(expected[0], abs=0.01)
        assert top - bottom == pytest.approx(expected[1], abs=0.01)


def test_drawings_are_kept_and_read_back_byte_for_byte(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, equation: str
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    pieces = find_pieces(_page(equation, f'<img src="{_svg_image("200pt", "100pt")}" alt="">'))
    drawn = piece_drawings(pieces)
    entries = sorted((tmp_path / PIECE_CACHE_KIND).glob("*.bin"))
    assert len(entries) == 2
    drawn_apart: list[int] = []

    def counted(items: list[VectorPiece]) -> dict[str, bytes]:
        drawn_apart.append(len(items))
        return draw_pieces(items)

    monkeypatch.setattr(pdf_pieces, "draw_pieces", counted)
    assert piece_drawings(pieces) == drawn
    assert drawn_apart == []
    entries[0].write_bytes(b"%PDF-1.7 truncated")  # damaged: drawn again, the same bytes
    assert piece_drawings(pieces) == drawn
    assert drawn_apart == [1]


def test_cache_off_draws_nothing_apart(monkeypatch: pytest.MonkeyPatch, equation: str) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    assert piece_drawings(find_pieces(_page(equation))) == {}
