"""``pidob bounds``: JSON layout, human table and one-line errors.

References: docs/theory.md §7 (‖h‖₁ ≈ 0.1713 per unit bζ) and §9 (z2(0) = −3 for roll).
"""

from __future__ import annotations

import json
import re

import pytest

from pidob_design.cli import main


def test_json_per_axis(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bounds", "paper", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    roll = data["axes"]["roll"]
    assert roll["exact"] == pytest.approx(2.2 * 0.1713137435, rel=1e-9)
    assert roll["ellipsoid"] > roll["exact"] and roll["lyapunov"] > roll["ellipsoid"]
    assert roll["conservativeness"]["ellipsoid"] == pytest.approx(1.068, rel=0, abs=1e-3)
    assert roll["t_e"] > 0 and roll["attitude_bound"] == pytest.approx(
        roll["exact"] / 15, rel=1e-12
    )
    switching = roll["switching"]
    assert switching["z2_initial"] == -3.0 and switching["initial_state_inside"] is False
    assert switching["beta_margin"] == pytest.approx(1 - roll["exact"], rel=1e-12)
    assert switching["roa_z2"] == pytest.approx((1 - roll["exact"]) / 5, rel=1e-12)


def test_human_table_and_overrides(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bounds", "--set", "disturbance.rate_bound=[1, 1, 1]"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].startswith("bounds for design 'paper'")
    row = next(line for line in lines if line.startswith("|e| exact"))
    assert row.split()[-3:] == ["0.1713", "0.1713", "0.1713"]
    assert "verdicts:" in out and "PASS" in out
    # the proof's switching law is not in use: informational, never a failure
    switching = [line for line in lines if "proof's switching law (not in use)" in line]
    assert len(switching) == 6 and all("NOT APPLICABLE" in line for line in switching)
    assert "FAIL" not in out and "overall: PASS" in out


def test_bad_override_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bounds", "--set", "observer.k1=abc"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert "observer.k1" in err


def test_empirical_closed_loop_block(capsys: pytest.CaptureFixture[str]) -> None:
    # docs/theory.md §8/§13: late roll error ≈ 1.3e-3 rad (measured 1.2754e-3), late-time cascade
    # within 5× of it (measured 2.07); with the design's mismatch only empirical figures exist,
    # and they are informational: the nominal run's guaranteed checks decide.
    assert main(["bounds", "paper", "--empirical", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["axes"]["roll"]["exact"] == pytest.approx(2.2 * 0.1713137435, rel=1e-9)
    assert data["empirical"]["label"].startswith("empirical")
    closed = data["closed_loop"]
    assert closed["passed"] is True and set(closed["scenarios"]) == {"nominal", "mismatch"}
    nominal, mismatch = closed["scenarios"]["nominal"], closed["scenarios"]["mismatch"]
    assert nominal["a_priori_bound"] is True and mismatch["a_priori_bound"] is False
    for scenario in (nominal, mismatch):
        for axis in ("roll", "pitch", "yaw"):
            block = scenario["axes"][axis]
            for key in (
                "simulated_late_error",
                "simulated_late_attitude_error",
                "empirical_rate",
                "late_time_attitude_bound",
                "ratio",
            ):
                assert block[key] is not None and block[key] >= 0.0
            comparisons = block["comparisons"]
            assert all(item["within"] is True for item in comparisons)
            if scenario is nominal:
                assert block["passed"] is True
            else:
                assert {item["verdict"] for item in comparisons} == {"not applicable"}
                assert block["verdict"] == "not applicable" and block["passed"] is None
    # The mismatch run's yaw error at t = 5 s still decays from what the cascade remembers of
    # earlier inputs (measured 2.545e-4 rad, the late peak itself): the late-time figure holds
    # it in the free response of the state at the transient; that of the initial state alone
    # (measured 5.8e-7 rad) would leave the figure below the simulated error.
    yaw = mismatch["axes"]["yaw"]
    assert yaw["late_window_tail"] == pytest.approx(yaw["simulated_late_attitude_error"], rel=1e-6)
    without_memory = (
        yaw["late_time_attitude_bound"] - yaw["late_window_tail"] + yaw["attitude_tail"]
    )
    assert without_memory < yaw["simulated_late_attitude_error"] <= yaw["late_time_attitude_bound"]
    roll = nominal["axes"]["roll"]
    assert roll["simulated_late_attitude_error"] == pytest.approx(1.2754e-3, rel=1e-3)
    assert roll["attitude_bound"] == pytest.approx(
        data["axes"]["roll"]["attitude_bound"], rel=1e-15
    )
    assert 1.0 <= roll["ratio"] <= 5.0
    assert mismatch["axes"]["roll"]["attitude_bound"] is None


def test_empirical_table(capsys: pytest.CaptureFixture[str]) -> None:
    overrides = ["--set", "simulation.duration=6"]
    assert main(["bounds", "--empirical", *overrides]) == 0
    out = capsys.readouterr().out
    assert out.startswith("bounds for design 'paper'")
    assert "closed loop: simulated peaks against the bounds" in out
    assert "\nnominal (ε = [0, 0, 0]; late window t ≥ 5 s)" in out
    assert "\nmismatch (ε = [" in out and "no a-priori bound" in out
    row = next(line for line in out.splitlines() if line.startswith("late-time bound / simulated"))
    assert len(row.split()) == 8  # label (4 words), unit, three axes
    assert out.count("checks: ") == 2


SMALL_QUADROTOR = [
    "--set=vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "--set=vehicle.rotor.motor_time_constant=0.03",
    "--set=simulation.sample_rate=250",
    "--set=simulation.noise.gyro=0.002",
    "--set=requirements.max_attitude_error_bound=0.01",
    "--set=requirements.max_estimation_error_bound=0.5",
]
UNNEGATED_GUARANTEE = re.compile(r"(?i)(?<!not )(?<!no )(?<!not a )(?<!an a-priori )guarantee")


def _strings(data: object) -> list[str]:
    """Every string value of a JSON document (keys left out: ``guaranteed`` is a key)."""
    if isinstance(data, dict):
        return [text for value in data.values() for text in _strings(value)]
    if isinstance(data, list):
        return [text for value in data for text in _strings(value)]
    return [data] if isinstance(data, str) else []


def test_small_quadrotor_prints_estimates_not_guarantees(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # a 30 ms motor lag, a 250 Hz loop and gyro noise break assumptions of every bound
    assert main(["bounds", *SMALL_QUADROTOR]) == 0
    text = capsys.readouterr().out
    assert "ESTIMATES, not guarantees" in text
    assert "unmodelled actuator lag, sampling, sensor noise" in text
    assert UNNEGATED_GUARANTEE.findall(text) == []
    # the requirements on the bounds limit estimates: not evaluated, the estimate's outcome kept
    requirement_lines = [line for line in text.splitlines() if "_error_bound:" in line]
    assert len(requirement_lines) == 6
    assert all("NOT EVALUATED" in line and "no guarantee" in line for line in requirement_lines)
    assert main(["bounds", *SMALL_QUADROTOR, "--json"]) == 0
    output = capsys.readouterr().out
    data = json.loads(output)
    assert UNNEGATED_GUARANTEE.findall(" ".join(_strings(data))) == []
    for axis in ("roll", "pitch", "yaw"):
        block = data["axes"][axis]
        assert block["guaranteed"] == {"estimation": False, "attitude": False, "switching": False}
        assert "sampling" in block["broken_assumptions"]["estimation"]
    assert main(["bounds", "--json"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["guaranteed"] is True and paper["axes"]["roll"]["guaranteed"]["attitude"]
