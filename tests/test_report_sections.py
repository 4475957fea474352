"""The section registry and the renderer: capabilities decide the sections, user text is
escaped, numbering follows the reading order."""

from __future__ import annotations

import importlib

import pytest
from markupsafe import Markup

from pidob_design.design import Design
from pidob_design.report import sections as registry
from pidob_design.report.blocks import Paragraph, SectionContext, Subsection
from pidob_design.report.builder import render_sections
from pidob_design.report.context import RenderContext
from pidob_design.report.render import Document, render_html
from pidob_design.report.sections import SECTION_MODULES, available_sections, missing_sections
from tests.report_support import compute_sections

MALICIOUS = "<script>alert(1)</script>"


def test_every_report_section_is_available() -> None:
    # the report has sections 1–9; all capabilities are installed in this tree
    assert [section.key for section in available_sections()] == list(SECTION_MODULES)
    assert missing_sections() == {}


def test_a_capability_that_does_not_import_leaves_its_section_out(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    real_import = importlib.import_module

    def failing(name: str, *args: object) -> object:
        if name.endswith(".bounds"):
            raise ModuleNotFoundError("No module named 'cvxpy'", name="cvxpy")
        return real_import(name, *args)

    monkeypatch.setattr(registry.importlib, "import_module", failing)
    keys = [section.key for section in available_sections()]
    assert "bounds" not in keys
    assert keys == [key for key in SECTION_MODULES if key != "bounds"]
    assert missing_sections()["bounds"] == "ModuleNotFoundError: No module named 'cvxpy'"


@pytest.mark.parametrize(
    "error",
    [
        ModuleNotFoundError("No module named 'pidob_design.lti.bounds'", name="pidob_design.lti"),
        ImportError("cannot import name 'compute_bounds' from 'pidob_design.lti.bounds'"),
        SyntaxError("invalid syntax"),
    ],
    ids=["missing-package-module", "broken-name", "syntax-error"],
)
def test_a_broken_import_inside_the_package_fails_loudly(
    monkeypatch: pytest.MonkeyPatch, error: Exception
) -> None:
    real_import = importlib.import_module

    def failing(name: str, *args: object) -> object:
        if name.endswith(".bounds"):
            raise error
        return real_import(name, *args)

    monkeypatch.setattr(registry.importlib, "import_module", failing)
    with pytest.raises(type(error)):
        available_sections()
    with pytest.raises(type(error)):
        missing_sections()


def test_report_without_a_section_has_no_trace_of_it(paper_design: Design) -> None:
    computed = compute_sections(paper_design, ("model", "summary", "provenance"))
    assert computed.results["sections"] == ["summary", "model", "provenance"]
    context = RenderContext({})
    rendered = render_sections(computed.sections, computed.results, context)
    assert [item.number for item in rendered] == [1, 2, 3]
    html = render_html(Document("t", "t", "", rendered))
    assert "Bounds" not in html and "Symbolic derivation" not in html
    # requirements no present capability evaluates are listed as such, never as passed
    summary = computed.results["summary"]
    assert summary["requirements_passed"] == 0
    assert summary["requirements_not_evaluated"] == len(paper_design.requirements.active())


def test_user_text_is_escaped_and_markup_is_kept() -> None:
    section = SectionContext(
        key="x",
        title=MALICIOUS,
        blocks=(
            Paragraph(Markup("<strong>{}</strong>").format(MALICIOUS)),
            Subsection(MALICIOUS, (Paragraph(MALICIOUS),), anchor="sec-x-y"),
        ),
        number=1,
    )
    html = render_html(Document(MALICIOUS, MALICIOUS, MALICIOUS, [section]))
    assert MALICIOUS not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<strong>&lt;script&gt;" in html
    assert "<script" not in html


def test_figures_and_tables_are_numbered_in_reading_order() -> None:
    context = RenderContext({})
    first = context.table("a", ("h",), [("1",)])
    second = context.table("b", ("h",), [("2",)])
    assert (first.number, second.number) == (1, 2)
    with pytest.raises(KeyError):
        context.figure("not-drawn")
