"""Number formatting and HTML tables of every result (pidob_design.display)."""

from __future__ import annotations

import math

import pytest

from pidob_design.display import (
    MINUS,
    format_cell,
    format_complex,
    format_number,
    format_percent,
    format_plain,
    format_pole_pair,
    format_quantity,
    format_vector,
    html_block,
    html_list,
    html_table,
)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        pytest.param(12.7118575360896, "12.71", id="four-significant"),
        pytest.param(0.1, "0.1", id="trailing-zeros-dropped"),
        pytest.param(-5.0, f"{MINUS}5", id="typographic-minus"),
        pytest.param(0.00013, "1.3\u00a0×\u00a010⁻⁴", id="small-scientific"),
        pytest.param(0.0013, "0.0013", id="small-plain"),
        pytest.param(-2.016e11, f"{MINUS}2.016\u00a0×\u00a010¹¹", id="large-negative"),
        pytest.param(99999.9, "1\u00a0×\u00a010⁵", id="rounds-into-scientific"),
        pytest.param(0.001, "0.001", id="lower-edge-plain"),
        pytest.param(0.0, "0", id="zero"),
        pytest.param(7, "7", id="integer"),
        pytest.param(True, "yes", id="boolean"),
        pytest.param(None, "—", id="missing"),
        pytest.param(math.inf, "∞", id="infinite"),
        pytest.param(math.nan, "—", id="nan"),
    ],
)
def test_format_number(value: object, expected: str) -> None:
    assert format_number(value) == expected


def test_format_number_digits() -> None:
    assert format_number(0.17131374352702558, 6) == "0.171314"


def test_format_quantity_uses_no_break_space_and_skips_missing() -> None:
    assert format_quantity(10.0, "rad/s") == "10\u00a0rad/s"
    assert format_quantity(None, "rad/s") == "—"


@pytest.mark.parametrize(
    ("fraction", "expected"),
    [
        pytest.param(0.2711, "+27.1\u00a0%", id="positive"),
        pytest.param(-1.13, f"{MINUS}113\u00a0%", id="negative"),
        pytest.param(0.0, "0\u00a0%", id="zero"),
        pytest.param(None, "—", id="missing"),
    ],
)
def test_format_percent(fraction: float | None, expected: str) -> None:
    assert format_percent(fraction) == expected


def test_format_pole_pair_conjugate_and_real() -> None:
    # the paper's gains: −5 ± 8.660j (docs/theory.md §3)
    assert format_pole_pair([[-5.0, -8.660254037844387], [-5.0, 8.660254037844387]]) == (
        f"{MINUS}5 ± 8.66j"
    )
    assert format_pole_pair([[-1.0, 0.0], [-4.0, 0.0]]) == f"{MINUS}1, {MINUS}4"


def test_format_complex_signs() -> None:
    assert format_complex([-5.0, -2.5]) == f"{MINUS}5 {MINUS} 2.5j"
    assert format_complex([0.0, 3.0]) == "3j"


def test_format_vector_collapses_equal_axes() -> None:
    assert format_vector([10.0, 10.0, 10.0], "1/s") == "10\u00a01/s"
    assert format_vector([0.177, 0.177, 0.334]) == "(0.177, 0.177, 0.334)"


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        pytest.param(-0.00013, "-0.00013", id="ascii-minus"),
        pytest.param(1.23456e-7, "1.235e-07", id="g-notation"),
        pytest.param(None, "—", id="missing"),
        pytest.param(-math.inf, "-∞", id="negative-infinity"),
        pytest.param(complex(-5.0, -8.660254), "-5 - 8.66j", id="complex"),
        pytest.param(complex(2.0, 1e-15), "2", id="round-off-imaginary"),
    ],
)
def test_plain_numbers_for_terminal_tables(value: object, expected: str) -> None:
    assert format_plain(value) == expected == format_number(value, plain=True)


def test_format_cell_dispatch() -> None:
    assert format_cell("stable") == "stable"
    poles = (complex(-5, 8.660254037844386), complex(-5, -8.660254037844386))
    assert format_cell(poles, 6, plain=True) == "-5 ± 8.66025j"
    assert format_cell(0.5) == "0.5"


HOSTILE = '<script>alert("x")</script>'


def test_html_table_escapes_every_text() -> None:
    page = html_table(
        [HOSTILE, "value"], [[HOSTILE, 1.5], ["nan", math.nan]], caption=HOSTILE, row_headers=False
    )
    assert "<script>" not in page
    assert page.count("&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;") == 3
    assert "<td>1.5</td>" in page and "<td>—</td>" in page
    assert page.startswith("<table><caption>") and page.endswith("</table>")


def test_html_block_escapes_title_notes_and_preformatted_text() -> None:
    table = html_table(["a"], [["b"]])
    page = html_block(HOSTILE, table, notes=[HOSTILE], preformatted=f"k1 = 1  # {HOSTILE}")
    assert "<script>" not in page and table in page
    assert page.startswith("<div><p><strong>&lt;script&gt;")
    assert "<ul><li>&lt;script&gt;" in page and "<pre>k1 = 1  # &lt;script&gt;" in page
    assert html_list([]) == "" and html_block("", notes=[]) == "<div></div>"


def test_lti_results_escape_names_in_their_notebook_view(paper_design) -> None:
    # Every result's _repr_html_ goes through html_table/html_block; a hostile design name,
    # law or axis label must come out as text.
    import dataclasses

    from pidob_design.lti.bounds import compute_bounds
    from pidob_design.lti.design_map import design_space_map
    from pidob_design.lti.gain_design import design_gains
    from pidob_design.lti.observer_analysis import analyze_observer

    bounds = compute_bounds(paper_design)
    axis = bounds.axes[0]
    pages = [
        dataclasses.replace(bounds, design_name=HOSTILE)._repr_html_(),
        dataclasses.replace(axis.observer, axis=HOSTILE)._repr_html_(),
        dataclasses.replace(axis.controller, axis=HOSTILE)._repr_html_(),
        dataclasses.replace(axis.switching, axis=HOSTILE)._repr_html_(),
        dataclasses.replace(analyze_observer(paper_design), design_name=HOSTILE)._repr_html_(),
        design_space_map(paper_design, [10.0], [100.0])._repr_html_(),
    ]
    for page in pages:
        assert "<script>" not in page
    assert all("&lt;script&gt;" in page for page in pages[:5])
    gains = design_gains(bandwidth=12.0, damping_ratio=0.7)
    assert "<pre># designed from" in gains._repr_html_()
