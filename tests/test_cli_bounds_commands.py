"""``pidob bounds``: JSON layout, human table and one-line errors.

References: BRIEF §3.5 (‖h‖₁ ≈ 0.1713 per unit bζ) and §3.7 (z2(0) = −3 for roll).
"""

from __future__ import annotations

import json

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
    assert "verdicts:" in out and "FAIL" in out and "PASS" in out


def test_bad_override_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bounds", "--set", "observer.k1=abc"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert "observer.k1" in err


def test_empirical_closed_loop_block(capsys: pytest.CaptureFixture[str]) -> None:
    # BRIEF §3.6/§3.9: late roll error ≈ 1.3e-3 rad (measured 1.2754e-3), late-time cascade
    # within 5× of it (measured 1.83); with the design's mismatch only empirical bounds exist.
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
            assert block["passed"] is True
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
