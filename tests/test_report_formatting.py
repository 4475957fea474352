"""Number formatting of the report (pidob_design.report.formatting)."""

from __future__ import annotations

import math

import pytest

from pidob_design.report.formatting import (
    MINUS,
    format_complex,
    format_number,
    format_percent,
    format_pole_pair,
    format_quantity,
    format_vector,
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
    # the paper's gains: −5 ± 8.660j (BRIEF §3.1)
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
