"""Verdict items (pidob_design.report.checks): the catalogue's rule, worst axis and worst run."""

from __future__ import annotations

import pytest

from pidob_design.design.requirements import (
    Verdict,
    judge,
    judge_condition,
    not_applicable,
)
from pidob_design.report.checks import check_item, requirement_check, requirement_checks

AXES = ("roll", "pitch", "yaw")


@pytest.mark.parametrize(
    ("value", "limit", "direction", "verdict", "margin"),
    [
        pytest.param(12.0, 10.0, "min", Verdict.PASS, 0.2, id="min-pass"),
        pytest.param(8.0, 10.0, "min", Verdict.FAIL, -0.2, id="min-fail"),
        pytest.param(0.1, 0.15, "max", Verdict.PASS, 1.0 / 3.0, id="max-pass"),
        pytest.param(0.2, 0.15, "max", Verdict.FAIL, -1.0 / 3.0, id="max-fail"),
        pytest.param(0.15, 0.15, "max", Verdict.PASS, 0.0, id="max-equal-passes"),
    ],
)
def test_check_item_margin(
    value: float, limit: float, direction: str, verdict: Verdict, margin: float
) -> None:
    # margin = slack/|limit| with slack = limit − value (max) or value − limit (min)
    item = check_item("x", "x", judge(value, limit, direction), direction=direction)
    assert item["verdict"] == verdict.value and item["passed"] is verdict.passed
    assert item["margin"] == pytest.approx(margin, rel=1e-12, abs=1e-15)
    assert item["value"] == value and item["limit"] == limit


def test_a_missing_value_is_not_evaluated_and_informational_checks_decide_nothing() -> None:
    missing = check_item("x", "x", judge(None, 1.0, "max", reason="no run"))
    assert missing["verdict"] == "not evaluated" and missing["passed"] is None
    assert missing["reason"] == "no run"
    item = check_item("y", "y", judge_condition(True, "holds"))
    assert item["passed"] is True and item["margin"] is None
    unused = check_item("z", "z", not_applicable("law not in use"))
    assert unused["verdict"] == "not applicable" and unused["passed"] is None


def test_requirement_checks_only_for_active_and_known() -> None:
    values = {"min_observer_bandwidth": [12.7, 12.7, 12.7], "max_ramp_error": [0.1, 0.2, 0.1]}
    checks = requirement_checks(
        values, {"max_ramp_error": 0.15, "max_peak_torque": 1.0}, AXES, source="observer"
    )
    assert [item["id"] for item in checks] == ["max_ramp_error"]
    assert checks[0]["axis"] == "pitch" and checks[0]["run"] is None
    assert checks[0]["verdict"] == "fail" and checks[0]["value"] == 0.2
    single = requirement_check("min_damping_ratio", {"": [0.5, 0.5, 0.7]}, 0.4, AXES, source="o")
    assert single["value"] == 0.5 and single["unit"] == "" and single["direction"] == "min"


def test_the_worst_run_decides_and_is_named() -> None:
    # The nominal run passes everywhere; the mismatch run exceeds the limit on roll only.
    runs = {"nominal run": [1.3e-3, 2.2e-3, 1e-6], "mismatch run": [5.1e-3, 3.1e-3, 2.5e-3]}
    item = requirement_check("max_attitude_error", runs, 5e-3, AXES, source="verification")
    assert item["verdict"] == "fail"
    assert (item["run"], item["axis"], item["value"]) == ("mismatch run", "roll", 5.1e-3)
    assert item["reason"].startswith("mismatch run, roll: ")
    assert item["margin"] == pytest.approx((5e-3 - 5.1e-3) / 5e-3, rel=1e-12)
    assert item["basis"] == "simulation" and item["unit"] == "rad"


def test_a_missing_axis_leaves_a_passing_requirement_not_evaluated() -> None:
    item = requirement_check(
        "min_observer_bandwidth",
        {"": [12.0, None, 15.0]},
        10.0,
        AXES,
        source="observer",
        reason="observer unstable",
    )
    assert item["verdict"] == "not evaluated" and item["axis"] == "pitch"
    assert "observer unstable" in item["reason"]
