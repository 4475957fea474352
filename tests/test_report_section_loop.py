"""The loop-analysis report section (pidob_design.report.sections.loop).

Reference: :func:`pidob_design.lti.loop.analyze_loop` (checked against python-control in
tests/test_lti_loop.py); the section must show its numbers and judge the loop requirements
with the catalogue's rule.
"""

from __future__ import annotations

from html import escape

import pytest

from pidob_design.design import load_design
from pidob_design.lti.loop import analyze_loop
from pidob_design.report.builder import Stopwatch, draw_figures, render_sections
from pidob_design.report.context import RenderContext
from pidob_design.report.render import Document, render_html
from pidob_design.report.sections.loop import gain_margin_factor
from tests.report_support import compute_sections

REQUIREMENTS = (
    "requirements.min_phase_margin=40",
    "requirements.min_gain_margin=2",
    "requirements.min_delay_margin=0.1",
    "requirements.max_sensitivity_peak=2",
    "requirements.epsilon_interval_stable=[-0.3, 0.3]",
)


@pytest.fixture(scope="module")
def computed():
    design = load_design("paper", REQUIREMENTS)
    return compute_sections(design, ("summary", "loop"))


def test_loop_requirements_are_judged(computed):
    checks = {item["id"]: item for item in computed.results["loop"]["checks"]}
    analysis = analyze_loop(load_design("paper"))
    roll = analysis.axis("roll").margins
    # paper: phase margin 44.8° on roll, 43.6° on yaw; gain margin 0.161 (a reduction) → 6.2×
    assert checks["min_phase_margin"]["verdict"] == "pass"
    assert checks["min_gain_margin"]["verdict"] == "pass"
    assert gain_margin_factor(roll.gain_margin) == pytest.approx(1 / roll.gain_margin)
    assert checks["min_delay_margin"]["verdict"] == "fail"  # 0.066 s < 0.1 s
    assert checks["max_sensitivity_peak"]["verdict"] == "pass"  # Ms = 1.37 on yaw
    assert checks["epsilon_interval_stable"]["verdict"] == "pass"  # (−0.516, ∞) ⊇ [−0.3, 0.3]
    assert checks["min_delay_margin"]["axis"] in ("roll", "pitch")  # 0.0657 s < yaw's 0.0698 s


def test_loop_section_renders_margins_figure_and_limiting_factor(computed):
    figures = draw_figures(computed, Stopwatch("t", None))
    assert "loop-disturbance" in figures
    context = RenderContext(figures)
    rendered = render_sections(computed.sections, computed.results, context)
    html = render_html(Document("t", "t", "", rendered))
    analysis = analyze_loop(load_design("paper"))
    assert "Loop analysis" in html and "Limiting factor: " in html
    assert f"{analysis.axis('roll').margins.phase_margin:.4g}" in html
    assert analysis.limiting_text().split(":")[0] in html


def test_loop_section_on_a_sign_switching_law_says_why():
    design = load_design("paper", ("controller.law=switching",))
    result = compute_sections(design, ("loop",))
    assert "no linearisation" in result.results["loop"]["unavailable"]


def test_compare_loop_rows_give_the_signed_difference_when_no_margin_separates():
    import json

    from pidob_design.report.comparison_rows import comparability, loop_rows
    from pidob_design.report.sections import SectionInputs
    from pidob_design.report.sections.loop import compute
    from pidob_design.serialisation import to_jsonable

    designs = [load_design("paper"), load_design("paper", ("observer.k1=80", "observer.k2=2500"))]
    documents = []
    for design in designs:
        loop = json.loads(json.dumps(to_jsonable(compute(SectionInputs(design)).results)))
        documents.append(
            {"design": {"parameters": design.to_dict()}, "sections": ["loop"], "loop": loop}
        )
    rows = loop_rows(documents, comparability(documents))
    phase = next(row for row in rows["rows"] if row["id"] == "phase_margin")
    expected = [min(item.margins.phase_margin for item in analyze_loop(d).axes) for d in designs]
    assert phase["values"]["A"] == pytest.approx(expected[0], rel=1e-12)
    assert phase["difference"]["B"] == pytest.approx(expected[1] - expected[0], rel=1e-9)
    # both loops are stable and tolerate the paper's ε ∈ [−0.2, 0.2]: nothing separates them
    assert rows["stable"] == {"A": True, "B": True} and rows["better"] == []


def test_summary_names_the_limiting_factor_in_its_own_paragraph(computed):
    from pidob_design.report.sections.summary import limiting_factor

    analysis = analyze_loop(load_design("paper"))
    callout = limiting_factor(computed.results)
    assert callout.title == "Loop limiting factor"
    text = escape(analysis.limiting_text())  # user-visible text is escaped in HTML
    assert str(callout.html) == text[0].upper() + text[1:] + "."
    summary = [item for item in computed.sections if item.key == "summary"]
    rendered = render_sections(summary, computed.results, RenderContext({}))
    html = render_html(Document("t", "t", "", rendered))
    assert "Loop limiting factor" in html and text[1:] in html


def test_summary_says_when_max_torque_clips_the_linear_loop():
    from pidob_design.report.sections.summary import limiting_factor

    design = load_design("paper", ("vehicle.max_torque=[0.6, 0.6, 0.05]",))
    result = compute_sections(design, ("summary", "loop"))
    text = str(limiting_factor(result.results).html)
    # yaw cannot hold its set-point (0.0835 N·m > 0.05); roll and pitch saturate at t = 0
    assert "clips the torque on yaw, roll, pitch" in text
