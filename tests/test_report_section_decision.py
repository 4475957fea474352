"""The decision summary (pidob_design.report.sections.decision) and the sections a design asks
for (``[report] sections``).

The summaries are built by hand in the shape of results.json so that every number on the page
is known: a failing requirement's needed change is (limit − value) / value.
"""

from __future__ import annotations

from typing import Any

import pytest

from pidob_design.design import load_design
from pidob_design.errors import DesignError
from pidob_design.report.sections import design_sections, omitted_sections
from pidob_design.report.sections.decision import decision_summary
from tests.conftest import REPOSITORY


def _requirement(key: str, verdict: str, value: float | None, limit: float, margin: float | None):
    return {
        "id": key,
        "label": key.replace("_", " "),
        "unit": "rad",
        "direction": "max",
        "basis": "simulation",
        "limit": limit,
        "verdict": verdict,
        "reason": "because",
        "value": value,
        "axis": "pitch",
        "run": "mismatch run (ε = [0.1, 0.2, 0.3])",
        "margin": margin,
    }


def _results(requirements: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    count = lambda verdict: sum(item["verdict"] == verdict for item in requirements)  # noqa: E731
    parameters = load_design("paper").to_dict()
    return {
        "design": {"parameters": parameters},
        "summary": {
            "requirements": requirements,
            "other_checks": [],
            "requirements_passed": count("pass"),
            "requirements_failed": count("fail"),
            "requirements_not_evaluated": count("not evaluated"),
            "requirements_not_applicable": count("not applicable"),
        },
        **extra,
    }


def test_a_failing_requirement_is_the_binding_one_and_says_what_would_change() -> None:
    value, limit = 7.314e-3, 5e-3
    results = _results(
        [
            _requirement("max_attitude_error", "fail", value, limit, (limit - value) / limit),
            _requirement("max_peak_torque", "pass", 0.2466, 0.6, (0.6 - 0.2466) / 0.6),
        ]
    )
    decision = decision_summary(results)
    assert decision["verdict"] == "not acceptable"
    assert decision["binding"]["id"] == "max_attitude_error"
    assert decision["binding"]["where"] == "mismatch run, pitch"
    assert decision["decision"].startswith("Reject the design as it stands")
    change = (limit - value) / value  # −31.64 %
    assert f"{100 * change:.3g}".replace("-", "−") in decision["changes"][0]
    assert "max peak torque" in decision["changes"][1]  # the closest passing requirement


def test_all_passing_with_no_risk_is_approved() -> None:
    results = _results([_requirement("max_peak_torque", "pass", 0.2, 0.6, 2 / 3)])
    decision = decision_summary(results)
    assert decision["verdict"] == "acceptable" and decision["risks"] == []
    assert decision["decision"] == "Approve the design for the next stage."


def test_not_evaluated_requirement_holds_the_approval() -> None:
    results = _results([_requirement("max_peak_torque", "not evaluated", None, 0.6, None)])
    decision = decision_summary(results)
    assert decision["verdict"] == "incomplete" and decision["binding"] is None
    assert "Hold the approval" in decision["decision"]


def test_divergence_and_broken_guarantees_are_open_risks() -> None:
    campaign = {
        "diverged_count": 44,
        "survivor_count": 56,
        "epsilon_interval": [-0.5, 0.5],
        "divergence": [{"sample": 3, "axis": "pitch", "at": 1.25}],
        "divergence_causes": {"attitude envelope": 44},
        "worst_case": None,
    }
    bounds = {"guaranteed": False, "broken_assumptions": {"observer": ["sampling"]}}
    results = _results(
        [_requirement("max_peak_torque", "pass", 0.2, 0.6, 2 / 3)],
        verification={"montecarlo_envelope": campaign},
        bounds=bounds,
    )
    decision = decision_summary(results)
    assert decision["verdict"] == "acceptable"
    assert any("44 of 100" in risk and "sample 3" in risk for risk in decision["risks"])
    assert any("No guaranteed bound" in risk and "sampling" in risk for risk in decision["risks"])
    assert "accepting the 2 open risk(s)" in decision["decision"]


def test_the_paper_preset_asks_for_the_paper_sections_and_a_design_of_ones_own_does_not() -> None:
    paper = load_design("paper")
    small = load_design(str(REPOSITORY / "analysis" / "small-quad.toml"))
    assert paper.report.sections == ("audit", "typos", "scaling")
    assert {item.key for item in design_sections(paper)} >= {"audit", "scaling", "decision"}
    keys = {item.key for item in design_sections(small)}
    assert "audit" not in keys and "scaling" not in keys and "decision" in keys
    assert [item["key"] for item in omitted_sections(small)] == ["audit", "typos", "scaling"]
    asked = load_design(
        str(REPOSITORY / "analysis" / "small-quad.toml"), ['report.sections=["audit"]']
    )
    assert "audit" in {item.key for item in design_sections(asked)}
    assert [item["key"] for item in omitted_sections(asked)] == ["typos", "scaling"]


@pytest.mark.parametrize(
    ("value", "message"),
    [
        pytest.param('["audt"]', "did you mean 'audit'", id="misspelt"),
        pytest.param('"audit"', "expected a list of section names", id="not-a-list"),
    ],
)
def test_report_sections_name_the_offending_key(value: str, message: str) -> None:
    with pytest.raises(DesignError, match=r"report\.sections") as caught:
        load_design("paper", [f"report.sections={value}"])
    assert message in str(caught.value)
