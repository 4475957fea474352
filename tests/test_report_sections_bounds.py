"""The bounds section and the audit in the report: estimates under broken assumptions, and one
b_e for the bounds table and the audit (docs/theory.md §7–9)."""

from __future__ import annotations

import re

import pytest

from pidob_design.design import load_design
from pidob_design.display import format_number
from pidob_design.report.builder import (
    Stopwatch,
    draw_figures,
    render_report_html,
)
from tests.report_support import compute_sections

SMALL_QUADROTOR = (
    "vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "vehicle.rotor.motor_time_constant=0.03",
    "simulation.sample_rate=250",
    "simulation.noise.gyro=0.002",
    "observer.k1=40",
    "observer.k2=900",
)
BOUND_REQUIREMENTS = (
    "requirements.max_attitude_error_bound=0.01",
    "requirements.max_estimation_error_bound=0.5",
)
"""Requirements on the bounds: on the small quadrotor they limit estimates, not guarantees."""
_NEGATION = re.compile(r"(?i)\b(not|no|never)\b[^.;:]{0,30}$")


def _unnegated_guarantees(html: str) -> list[str]:
    """Sentences of the report's text that call something guaranteed without a negation."""
    text = " ".join(re.sub(r"<[^>]+>", " ", html).split())
    found = []
    for match in re.finditer(r"(?i)guarantee", text):
        before = text[max(0, match.start() - 40) : match.start()]
        if not _NEGATION.search(before):
            found.append(text[max(0, match.start() - 60) : match.end() + 40])
    return found


def _report(design, keys: tuple[str, ...] | None = None):
    computed = compute_sections(design, keys)
    return computed, render_report_html(computed, draw_figures(computed, Stopwatch("t", None)))


def test_bounds_and_audit_agree_and_say_estimate():
    design = load_design("paper", (*SMALL_QUADROTOR, *BOUND_REQUIREMENTS))
    computed, html = _report(design, ("bounds", "audit", "summary"))
    bounds, audit = computed.results["bounds"], computed.results["audit"]
    items = {item["id"]: item for item in audit["items"]}
    for index, axis in enumerate(("roll", "pitch", "yaw")):
        switching = bounds["axes"][axis]["switching"]
        radius = items["switching-law-stability"]["values"]["axes"][index]["radius"]
        assert radius == pytest.approx(switching["roa_z2"], rel=1e-12)
        assert audit["error_bounds"][index] == pytest.approx(bounds["error_bounds"][index])
    assert "Estimates, not guarantees" in html and "Attitude-error estimate" in html
    assert _unnegated_guarantees(html) == []
    # the requirements on the bounds are on estimates: labelled so, and not evaluated
    requirements = {item["id"]: item for item in bounds["checks"] if item["id"].startswith("max_")}
    assert set(requirements) == {"max_attitude_error_bound", "max_estimation_error_bound"}
    for item in requirements.values():
        assert item["label"].endswith("(an estimate on this design)")
        assert item["verdict"] == "not evaluated" and "no guarantee" in item["reason"]
    assert "Attitude-error bound (an estimate on this design)" in html
    # the same report for the paper's design states its guarantees
    _, paper_html = _report(load_design("paper", BOUND_REQUIREMENTS), ("bounds", "summary"))
    assert "Guaranteed attitude-error bound" in paper_html
    assert "Guaranteed bound on |e|" in paper_html.replace("&#124;", "|")


@pytest.mark.slow
def test_small_quadrotor_report_prints_no_guaranteed_figure():
    design = load_design("paper", (*SMALL_QUADROTOR, *BOUND_REQUIREMENTS, "montecarlo.samples=4"))
    computed, html = _report(design)
    assert _unnegated_guarantees(html) == []
    # the estimate stands beside the simulated figure of the nominal run
    simulated = computed.results["verification"]["bound_validation"]["scenario"]["axes"]["roll"]
    assert "Simulated late attitude error, nominal run" in html
    assert format_number(simulated["simulated_late_attitude_error"]) in html


@pytest.mark.slow
def test_results_json_carries_what_the_nominal_run_broke():
    # An envelope of 0.505 rad holds the initial attitude (0.5 rad) but not the run (max 0.513
    # rad, tests/test_sim_bound_check.py): the bounds become estimates, and results.json says so
    # with the same flags and assumptions the rendered section shows.
    design = load_design(
        "paper",
        ("disturbance.envelope_attitude=0.505", "montecarlo.samples=4", *BOUND_REQUIREMENTS),
    )
    computed, html = _report(design, ("bounds", "verification"))
    bounds = computed.results["bounds"]
    assert bounds["observed_assumptions"] == ["state leaving the envelope"]
    assert "state leaving the envelope" in bounds["broken_assumptions"]["cascade"]
    assert bounds["guaranteed"] is False
    for axis in ("roll", "pitch"):
        assert bounds["axes"][axis]["guaranteed"] == {
            "estimation": False,
            "attitude": False,
            "switching": False,
        }
    requirement = next(i for i in bounds["checks"] if i["id"] == "max_attitude_error_bound")
    assert requirement["verdict"] == "not evaluated"
    assert requirement["label"] == "Attitude-error bound (an estimate on this design)"
    assert "This design (or its nominal run) breaks assumptions" in html
    assert _unnegated_guarantees(html) == []
