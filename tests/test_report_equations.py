"""LaTeX to SVG with ziamath (pidob_design.report.equations)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ElementTree

import pytest

from pidob_design.report.equations import equation_svg
from pidob_design.symbolic.latex import derivation_latex


def test_equation_is_plain_svg_with_an_escaped_label() -> None:
    svg = str(equation_svg(r"A = \begin{bmatrix} -k_1 & 1 \\ -k_2 & 0 \end{bmatrix}"))
    root = ElementTree.fromstring(svg)
    assert root.tag.endswith("svg")
    assert root.get("class") == "equation"
    assert "&amp;" in svg  # the LaTeX "&" is escaped inside aria-label
    assert float(root.get("width")) > 0 and float(root.get("height")) > 0
    assert "<symbol" not in svg and " id=" not in svg  # nothing that collides when inlined


def test_every_derived_expression_typesets() -> None:
    for key, latex in derivation_latex().items():
        svg = str(equation_svg(latex))
        width = float(re.search(r'width="([0-9.]+)"', svg).group(1))
        assert width > 10.0, key


def test_bad_latex_raises_value_error() -> None:
    with pytest.raises(ValueError, match="cannot typeset"):
        equation_svg(r"\frac{1}{")
