"""The report's paper audit: every claim's formulas typeset by ziamath, no sympy strings."""

from __future__ import annotations

import re

import pytest
from markupsafe import escape

from pidob_design.design import Design
from pidob_design.report import results as results_io
from pidob_design.report.context import RenderContext
from pidob_design.report.render import Document, render_html
from pidob_design.report.sections import SectionInputs, audit

SVG = re.compile(r"<svg\b.*?</svg>", re.DOTALL)
SYMPY_ARTEFACTS = {
    "power": re.compile(r"\*\*"),
    "product": re.compile(r"[\w)]\*[\w(]"),
    "subscript": re.compile(r"[A-Za-z]_\d"),
    "function": re.compile(r"\b(Abs|sqrt|sign|Matrix|Piecewise)\(|\boo\b"),
}


@pytest.fixture(scope="module")
def audit_html(paper_design: Design) -> tuple[dict, str]:
    outcome = audit.SECTION.compute(SectionInputs(paper_design))
    document = {"design": {"parameters": paper_design.to_dict()}, "audit": outcome.results}
    results = results_io.loads(results_io.dumps(document))
    rendered = audit.SECTION.render(results, RenderContext({}))
    return results["audit"], render_html(Document("t", "t", "", [rendered]))


def test_the_audit_section_has_no_sympy_strings(audit_html: tuple[dict, str]) -> None:
    _, html = audit_html
    assert "**" not in html  # nowhere, equations (their LaTeX labels) included
    text = SVG.sub(" ", html)
    for name, pattern in SYMPY_ARTEFACTS.items():
        assert not pattern.findall(text), name


def test_every_claim_card_has_a_typeset_equation(audit_html: tuple[dict, str]) -> None:
    results, html = audit_html
    items = results["items"]
    assert len(items) == 19
    cards = dict(
        re.findall(r'<div class="detail" id="audit-([\w-]+)">(.*?)</dl>\s*</div>', html, re.DOTALL)
    )
    assert list(cards) == [item["id"] for item in items]
    for item in items:
        card = cards[item["id"]]
        expected = bool(item["claimed_latex"]) + bool(item["derived_latex"])
        assert expected >= 1, item["id"]
        assert card.count('<svg class="equation"') == expected, item["id"]
        # the SVG's accessible label is the item's own LaTeX, escaped
        for latex in (item["claimed_latex"], item["derived_latex"]):
            if latex:
                assert f'aria-label="{escape(latex)}"' in card, item["id"]


def test_the_summary_table_reads_the_readable_claims(audit_html: tuple[dict, str]) -> None:
    _, html = audit_html
    # the paper's eigenvalues after eq. 4, and the law of eq. 14, as a reader writes them
    assert "the eigenvalues of A are −k₁ and −k₁ k₂/(k₂ + 1)" in html
    assert "V̇ = z₂ (−β sgn(z₂) − eₓ)" in html
