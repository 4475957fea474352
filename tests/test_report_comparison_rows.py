"""A fair comparison: what differs between designs, and "better" only where a requirement or
a margin separates them (pidob_design.report.comparison_rows, pidob_design.report.comparison).

The documents are built by hand in the shape of results.json, so that every expected value
is known in advance: a signed difference is value(X) − value(A), exactly.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest

from pidob_design.cli import main
from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.report.comparison import check_comparable, comparison_slug
from pidob_design.report.comparison_rows import (
    comparability,
    loop_rows,
    misleading_differences,
    requirement_rows,
)
from tests.conftest import REPOSITORY

SMALL_QUAD = str(REPOSITORY / "analysis" / "small-quad.toml")


def _document(
    bandwidth: float, attitude: float, *, limit: float = 5e-3, **simulation: Any
) -> dict[str, Any]:
    """A results.json of a paper design with the given worst values (roll axis decides)."""
    parameters = load_design("paper").to_dict()
    parameters["requirements"] = {"min_observer_bandwidth": 10.0, "max_attitude_error": limit}
    parameters["simulation"].update(simulation)
    return {
        "design": {"parameters": parameters},
        "sections": ["observer", "verification"],
        "observer": {"requirement_values": {"min_observer_bandwidth": [bandwidth] * 3}},
        "verification": {
            "requirement_values": {
                "max_attitude_error": {"nominal": [attitude, 0.0, 0.0], "mismatch": [0.0] * 3}
            }
        },
    }


def _rows(documents: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    rows = requirement_rows(documents, comparability(documents))
    return {row["id"]: row for row in rows}


def test_both_pass_means_no_winner_but_the_signed_difference() -> None:
    rows = _rows([_document(12.0, 1e-3), _document(15.5, 4e-3)])
    bandwidth = rows["min_observer_bandwidth"]
    assert bandwidth["better"] == []
    assert bandwidth["difference"]["B"] == pytest.approx(3.5, rel=1e-12)
    attitude = rows["max_attitude_error"]
    assert attitude["better"] == []
    assert attitude["difference"]["B"] == pytest.approx(3e-3, rel=1e-12)


def test_a_requirement_that_separates_names_the_passing_designs() -> None:
    # A fails the attitude limit, B and C pass it: B and C are better on this requirement only
    rows = _rows([_document(12.0, 6e-3), _document(15.0, 4e-3), _document(9.0, 2e-3)])
    assert rows["max_attitude_error"]["better"] == ["B", "C"]
    # C fails the bandwidth limit (9 < 10): A and B are better there
    assert rows["min_observer_bandwidth"]["better"] == ["A", "B"]
    assert rows["min_observer_bandwidth"]["difference"] == {
        "B": pytest.approx(3.0, rel=1e-12),
        "C": pytest.approx(-3.0, rel=1e-12),
    }


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        pytest.param({"sample_rate": 250.0}, "simulation conditions differ", id="sampling"),
        pytest.param({"noise": {"gyro": 0.002, "attitude": 0.0}}, "simulation", id="noise"),
    ],
)
def test_unlike_conditions_withhold_the_ranking_of_simulated_results(
    change: dict[str, Any], reason: str
) -> None:
    rows = _rows([_document(12.0, 6e-3), _document(15.0, 4e-3, **change)])
    attitude = rows["max_attitude_error"]
    assert attitude["better"] == [] and not attitude["comparable"]
    assert reason in attitude["why_not_comparable"]
    # the observer's closed forms do not depend on sampling or noise: still like for like
    assert rows["min_observer_bandwidth"]["comparable"]


def test_different_limits_are_never_ranked() -> None:
    rows = _rows([_document(12.0, 6e-3), _document(15.0, 6e-3, limit=1e-2)])
    attitude = rows["max_attitude_error"]
    assert {entry["verdict"] for entry in attitude["entries"].values()} == {"pass", "fail"}
    assert attitude["better"] == [] and attitude["why_not_comparable"] == "limits differ"


def test_unlike_vehicles_are_named_and_refused_unless_forced() -> None:
    designs = [load_design("paper"), load_design(SMALL_QUAD)]
    differences = comparability([{"design": {"parameters": d.to_dict()}} for d in designs])
    aspects = {item["aspect"] for item in differences}
    assert {"vehicle", "sampling", "noise", "requirement limits"} <= aspects
    assert set(misleading_differences(differences)) == {"vehicle.inertia", "vehicle.mass"}
    with pytest.raises(UsageError, match="different vehicles"):
        check_comparable(designs)
    warnings = check_comparable(designs, force=True)
    assert warnings[0].startswith("warning: the designs differ in vehicle")
    assert any("sampling" in line and "250" in line for line in warnings)


def test_like_designs_compare_without_warnings() -> None:
    designs = [load_design("paper"), load_design(str(REPOSITORY / "analysis" / "high-gain.toml"))]
    assert check_comparable(designs) == []
    assert comparison_slug(designs) == "paper-vs-high-gain"


def _loop(stable: bool, low: float, phase: float) -> dict[str, Any]:
    axis = {
        "phase_margin": phase,
        "gain_margin_factor": 2.0,
        "delay_margin": 0.01,
        "sensitivity_peak": 1.5,
        "epsilon_stable": [low, None],
    }
    return {"stable": stable, "axes": {"roll": axis}, "limiting_text": "x"}


def test_loop_margins_separate_only_on_stability_or_the_design_interval() -> None:
    base = _document(12.0, 1e-3)
    documents = [copy.deepcopy(base) for _ in range(2)]
    for document, loop in zip(
        documents, (_loop(True, -0.6, 40.0), _loop(True, -0.5, 55.0)), strict=True
    ):
        document["sections"].append("loop")
        document["loop"] = loop
    rows = loop_rows(documents, comparability(documents))
    assert rows["better"] == []  # both cover the paper's ε ∈ [−0.2, 0.2]
    phase = next(row for row in rows["rows"] if row["id"] == "phase_margin")
    assert phase["difference"]["B"] == pytest.approx(15.0, rel=1e-12)
    documents[1]["loop"] = _loop(True, -0.1, 55.0)  # B is unstable for ε < −0.1
    rows = loop_rows(documents, comparability(documents))
    assert rows["better"] == ["A"] and "design interval" in rows["better_reason"]
    documents[0]["loop"] = _loop(False, -0.6, 40.0)
    assert loop_rows(documents, comparability(documents))["better"] == ["B"]


def test_compare_on_unlike_designs_refuses_in_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["compare", "paper", SMALL_QUAD, "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "different vehicles" in lines[0] and "--force" in lines[0]
    assert "Traceback" not in captured.err
    assert not (tmp_path / "out").exists()
