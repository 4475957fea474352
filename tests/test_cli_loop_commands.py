"""``pidob loop`` (pidob_design.cli.loop_commands).

Reference values come from :func:`pidob_design.lti.loop.analyze_loop`, itself checked against
python-control in tests/test_lti_loop.py; here the command must print exactly those numbers.
"""

from __future__ import annotations

import json
import math

import pytest

from pidob_design.cli import main
from pidob_design.design import load_design
from pidob_design.lti.loop import analyze_loop
from pidob_design.sim import mismatch_epsilon
from tests.conftest import REPOSITORY, run_cli

SMALL_QUAD = str(REPOSITORY / "analysis" / "small-quad.toml")
MARGINS = ("gain_margin", "phase_margin", "delay_margin", "sensitivity_peak", "epsilon_stable")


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
        (("--epsilon", "0", "0"), "--epsilon"),
        (("--epsilon", "0", "nan", "0"), "--epsilon"),
        (("--epsilon", "0", "--mismatch"), "--epsilon"),
        (("--set", "controller.law=switching"), "controller.switching"),
    ],
    ids=[
        "k1-nan",
        "negative-delay",
        "delay-continuous",
        "epsilon-domain",
        "epsilon-count",
        "epsilon-nan",
        "epsilon-and-mismatch",
        "sign-law",
    ],
)
def test_loop_bad_input_is_one_line_exit_2(capsys, arguments, flag):
    status, out, err = _run(capsys, "loop", *arguments)
    assert status == 2 and out == ""
    assert err.startswith("error: " + flag) and err.count("\n") == 1


def _numbers(value: float | list[float | None] | None) -> list[float]:
    """A margin or interval as floats; JSON writes an infinite end or margin as null."""
    items = value if isinstance(value, list) else [value]
    return [math.nan if item is None else item for item in items]


@pytest.mark.parametrize("design", ["paper", SMALL_QUAD], ids=["paper", "small-quad"])
def test_loop_three_epsilons_give_each_axis_its_own(capsys, design):
    # reference: three single-ε runs; the axes decouple (one loop per axis), so axis i of
    # ``--epsilon a b c`` is axis i of ``--epsilon ε_i``
    errors = ("0.1", "0.2", "-0.15")
    status, out, _ = _run(capsys, "loop", design, "--json", "--epsilon", *errors)
    assert status == 0
    per_axis = json.loads(out)["axes"]
    for axis, value in zip(("roll", "pitch", "yaw"), errors, strict=True):
        status, out, _ = _run(capsys, "loop", design, "--json", "--epsilon", value)
        single = json.loads(out)["axes"][axis]
        assert per_axis[axis]["parameters"]["epsilon"] == float(value)
        for key in MARGINS:
            assert _numbers(per_axis[axis][key]) == pytest.approx(
                _numbers(single[key]), rel=1e-12, nan_ok=True
            ), key
    # and the three differ: the value of ε reaches the model of each axis
    roll = json.loads(_run(capsys, "loop", design, "--json", "--epsilon", "0.1")[1])["axes"]
    assert roll["pitch"]["phase_margin"] != pytest.approx(per_axis["pitch"]["phase_margin"])


def test_loop_text_states_the_epsilon_and_mismatch_uses_the_design_run(capsys):
    status, out, _ = _run(capsys, "loop", SMALL_QUAD, "--epsilon", "0.1", "0.2", "-0.15")
    assert status == 0
    assert "observer inertia error ε = [0.1, 0.2, -0.15]" in out.splitlines()[0]
    status, out, _ = _run(capsys, "loop", SMALL_QUAD, "--json", "--mismatch")
    assert status == 0
    expected = analyze_loop(
        load_design(SMALL_QUAD), epsilon=mismatch_epsilon(load_design(SMALL_QUAD))
    ).to_dict()
    for axis, data in json.loads(out)["axes"].items():
        assert data["parameters"]["epsilon"] == expected["axes"][axis]["parameters"]["epsilon"]
        assert data["phase_margin"] == pytest.approx(
            expected["axes"][axis]["phase_margin"], rel=1e-12
        )


def test_loop_entry_point():
    completed = run_cli("loop", "--json")
    assert completed.returncode == 0, completed.stderr
    assert set(json.loads(completed.stdout)["axes"]) == {"roll", "pitch", "yaw"}
