"""``pidob loop`` (pidob_design.cli.loop_commands).

Reference values come from :func:`pidob_design.lti.loop.analyze_loop`, itself checked against
python-control in tests/test_lti_loop.py; here the command must print exactly those numbers.
"""

from __future__ import annotations

import json

import pytest

from pidob_design.cli import main
from pidob_design.design import load_design
from pidob_design.lti.loop import analyze_loop
from tests.conftest import run_cli


def _run(capsys, *arguments: str) -> tuple[int, str, str]:
    status = main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_loop_json_matches_library(capsys):
    status, out, _ = _run(capsys, "loop", "--json", "--k1", "80", "--k2", "2500")
    assert status == 0
    data = json.loads(out)
    expected = analyze_loop(load_design("paper"), k1=80.0, k2=2500.0).to_dict()
    roll = data["axes"]["roll"]
    assert roll["parameters"]["k1"] == 80.0 and roll["parameters"]["k2"] == 2500.0
    for key in ("gain_margin", "phase_margin", "delay_margin", "sensitivity_peak"):
        assert roll[key] == pytest.approx(expected["axes"]["roll"][key], rel=1e-12)
    assert roll["epsilon_stable"][0] == pytest.approx(
        expected["axes"]["roll"]["epsilon_stable"][0], rel=1e-12
    )
    assert roll["epsilon_stable"][1] is None  # unbounded above
    assert data["limiting_factor"]["factor"] in {"epsilon", "motor_time_constant", "sample_period"}


def test_loop_text_names_margins_and_limiting_factor(capsys, tmp_path):
    status, out, _ = _run(
        capsys, "loop", "paper", "--set", "simulation.sample_rate=250", "--delay", "0.004"
    )
    assert status == 0
    analysis = analyze_loop(
        load_design("paper", ("simulation.sample_rate=250",)), computation_delay=0.004
    )
    assert "sampled at T = 0.004 s, computation delay 0.004 s" in out
    assert f"{analysis.axis('roll').margins.phase_margin:.4g}" in out
    assert "limiting factor: " + analysis.limiting_text() in out
    assert "z-plane" in out


@pytest.mark.parametrize(
    ("arguments", "flag"),
    [
        (("--k1", "nan"), "--k1"),
        (("--delay", "-1"), "--delay"),
        (("--delay", "0.01"), "--delay"),
        (("--epsilon", "-1"), "--epsilon"),
        (("--set", "controller.law=switching"), "controller.switching"),
    ],
    ids=["k1-nan", "negative-delay", "delay-continuous", "epsilon-domain", "sign-law"],
)
def test_loop_bad_input_is_one_line_exit_2(capsys, arguments, flag):
    status, out, err = _run(capsys, "loop", *arguments)
    assert status == 2 and out == ""
    assert err.startswith("error: " + flag) and err.count("\n") == 1


def test_loop_entry_point():
    completed = run_cli("loop", "--json")
    assert completed.returncode == 0, completed.stderr
    assert set(json.loads(completed.stdout)["axes"]) == {"roll", "pitch", "yaw"}
