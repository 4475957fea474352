"""One wording of the integration step (docs/theory.md section 14), for the terminal and the
report alike: the report only changes how the numbers are typeset."""

from __future__ import annotations

import json

import pytest

from pidob_design.design import load_design
from pidob_design.display import format_quantity
from pidob_design.report.builder import render_sections
from pidob_design.report.context import RenderContext
from pidob_design.report.render import Document, render_html
from pidob_design.sim.step_choice import StepChoice, describe_step
from tests.report_support import compute_sections

AUTO = StepChoice(
    step=0.001,
    tolerance=1e-6,
    estimated_error=3.14159e-7,
    order=4,
    tried=((0.002, 5.1e-6), (0.001, 3.14159e-7)),
    constraints=("sampling: divides the 4 ms sample period",),
    source="auto",
    limited_by="accuracy: 0.002 s gives 5.1e-06 rad",
    samples=10,
)
EXPLICIT = StepChoice.explicit(1.5625e-5, 1e-6)


@pytest.mark.parametrize(
    ("choice", "expected"),
    [
        (
            AUTO,
            "step 0.001 s (auto: estimated attitude error 3.1e-07 rad ≤ 1e-06 rad; "
            "accuracy: 0.002 s gives 5.1e-06 rad)",
        ),
        (EXPLICIT, "step 1.5625e-05 s (explicit: simulation.step given in the design)"),
    ],
    ids=["auto", "explicit"],
)
def test_terminal_line_and_its_json_form_read_the_same(choice: StepChoice, expected: str) -> None:
    assert choice.describe() == expected
    # the report works from the JSON written to results.json
    assert describe_step(json.loads(json.dumps(choice.to_dict()))) == expected


def test_report_typesets_the_same_sentence() -> None:
    text = describe_step(AUTO.to_dict(), format_quantity)
    assert text == (
        "step 0.001\u00a0s (auto: estimated attitude error 3.1\u00a0×\u00a010⁻⁷\u00a0rad ≤ "
        "1\u00a0×\u00a010⁻⁶\u00a0rad; accuracy: 0.002 s gives 5.1e-06 rad)"
    )
    assert describe_step(EXPLICIT, format_quantity) == (
        "step 1.5625\u00a0×\u00a010⁻⁵\u00a0s (explicit: simulation.step given in the design)"
    )


def test_an_auto_step_without_an_estimate_says_so() -> None:
    # a non-finite estimate is written to JSON as null
    data = {**AUTO.to_dict(), "estimated_error": None}
    assert "estimated attitude error not estimated ≤ 1e-06 rad" in describe_step(data)


def test_the_model_section_states_the_step_in_that_wording() -> None:
    design = load_design("paper", ["simulation.step=0.002"])
    computed = compute_sections(design, ("model",))
    rendered = render_sections(computed.sections, computed.results, RenderContext({}))
    html = render_html(Document("t", "t", "", rendered))
    assert "step 0.002\u00a0s (explicit: simulation.step given in the design)" in html.replace(
        "&nbsp;", "\u00a0"
    )
