"""LaTeX to SVG with ziamath (pidob_design.report.equations)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ElementTree

import pytest
import sympy as sp
from ziamath.tex import tex2mml

from pidob_design.report.equations import equation_svg
from pidob_design.symbolic.audit import PAPER_CLAIMS, audit_paper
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


AUDIT_POINTS = {
    "paper": {},
    # the small quadrotor's observer with its guaranteed bound per axis
    "small-quadrotor": {"k1": 40.0, "k2": 900.0, "error_bound": (0.62, 0.62, 0.3)},
    # a fabricated paper whose claims are corrected: other expressions to print
    "corrected-claims": {
        "claims": PAPER_CLAIMS.with_changes(
            convergence_law="high-gain",
            vehicle_mass=1.5,
            mismatch_interval=(-0.2, 0.2),
            switching_gain_law=sp.Integer(8),
        )
    },
}


@pytest.mark.parametrize("point", list(AUDIT_POINTS), ids=list(AUDIT_POINTS))
def test_every_audit_formula_typesets(point: str) -> None:
    for item in audit_paper(**AUDIT_POINTS[point]).items:
        formulas = [latex for latex in (item.claimed_latex, item.derived_latex) if latex]
        assert formulas, item.id
        for latex in formulas:
            mathml = tex2mml(latex, inline=False)
            # ziamath prints a command it does not know as the text "\name"
            assert not re.search(r">\\[A-Za-z]", mathml), (item.id, latex)
            svg = str(equation_svg(latex))
            assert float(re.search(r'width="([0-9.]+)"', svg).group(1)) > 10.0, item.id
