"""Verdict items (pidob_design.report.checks)."""

from __future__ import annotations

import pytest

from pidob_design.design.schema import Requirements
from pidob_design.report.checks import (
    REQUIREMENTS,
    check_item,
    requirement_check,
    requirement_checks,
    worst_axis,
)

AXES = ("roll", "pitch", "yaw")


def test_every_schema_requirement_has_a_reading() -> None:
    assert set(REQUIREMENTS) == set(Requirements.__dataclass_fields__)


@pytest.mark.parametrize(
    ("values", "direction", "expected"),
    [
        pytest.param([1.0, 3.0, 2.0], "max", (3.0, "pitch"), id="max-picks-largest"),
        pytest.param([1.0, 3.0, 0.5], "min", (0.5, "yaw"), id="min-picks-smallest"),
        pytest.param([1.0, None, 0.5], "min", (None, "pitch"), id="missing-is-worst"),
    ],
)
def test_worst_axis(values: list, direction: str, expected: tuple) -> None:
    assert worst_axis(values, direction, AXES) == expected


@pytest.mark.parametrize(
    ("value", "limit", "direction", "passed", "margin"),
    [
        pytest.param(12.0, 10.0, "min", True, 0.2, id="min-pass"),
        pytest.param(8.0, 10.0, "min", False, -0.2, id="min-fail"),
        pytest.param(0.1, 0.15, "max", True, 1.0 / 3.0, id="max-pass"),
        pytest.param(0.2, 0.15, "max", False, -1.0 / 3.0, id="max-fail"),
        pytest.param(0.15, 0.15, "max", True, 0.0, id="max-equal-passes"),
    ],
)
def test_check_item_margin(
    value: float, limit: float, direction: str, passed: bool, margin: float
) -> None:
    item = check_item("x", "x", value, limit, direction)
    assert item["passed"] is passed
    assert item["margin"] == pytest.approx(margin, rel=1e-12, abs=1e-15)


def test_check_item_without_value_fails_and_qualitative_keeps_verdict() -> None:
    assert check_item("x", "x", None, 1.0, "max")["passed"] is False
    item = check_item("y", "y", None, None, None, passed=True)
    assert item["passed"] is True
    assert item["margin"] is None


def test_requirement_checks_only_for_active_and_known() -> None:
    values = {"min_observer_bandwidth": [12.7, 12.7, 12.7], "max_ramp_error": [0.1, 0.2, 0.1]}
    checks = requirement_checks(
        values, {"max_ramp_error": 0.15, "max_peak_torque": 1.0}, AXES, source="observer"
    )
    assert [item["id"] for item in checks] == ["max_ramp_error"]
    assert checks[0]["axis"] == "pitch"
    assert checks[0]["passed"] is False
    single = requirement_check("min_damping_ratio", [0.5, 0.5, 0.7], 0.4, AXES, source="o")
    assert single["value"] == 0.5
    assert single["unit"] == ""
