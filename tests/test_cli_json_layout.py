"""Every ``--json`` with per-axis results has one shape: run-wide keys, then ``axes``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pidob_design import load_design, simulate
from pidob_design.cli import main
from pidob_design.design.schema import AXES
from tests.conftest import REPOSITORY

SMALL_QUADROTOR = str(REPOSITORY / "tests" / "fixtures" / "small_quadrotor.toml")
SHORT = ["--set", "simulation.duration=1.0", "--set", "simulation.transient=0.5"]

COMMANDS = {
    "analyze": ["analyze"],
    "bounds": ["bounds"],
    "loop": ["loop"],
    "simulate": ["simulate", *SHORT, "--no-baseline"],
    "montecarlo": ["montecarlo", *SHORT, "--samples", "4", "--seed", "2", "--no-progress"],
}


def _json(capsys: pytest.CaptureFixture[str], arguments: list[str]) -> dict:
    assert main([*arguments, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("design", ["paper", SMALL_QUADROTOR], ids=["paper", "small-quadrotor"])
@pytest.mark.parametrize("command", list(COMMANDS), ids=list(COMMANDS))
def test_axes_are_nested_under_axes(command, design, capsys) -> None:
    arguments = COMMANDS[command]
    data = _json(capsys, [arguments[0], design, *arguments[1:]])
    assert list(data["axes"]) == list(AXES)
    assert not set(AXES) & set(data), "no axis at the top level"
    assert isinstance(data["design"], str) and data["design"]
    assert all(isinstance(data["axes"][axis], dict) and data["axes"][axis] for axis in AXES)


def test_simulate_axes_hold_the_run_metrics(capsys, tmp_path) -> None:
    data = _json(capsys, ["simulate", SMALL_QUADROTOR, *SHORT, "--no-baseline"])
    run = simulate(
        load_design(SMALL_QUADROTOR, ["simulation.duration=1.0", "simulation.transient=0.5"]),
        baseline=False,
    )
    for index, axis in enumerate(AXES):
        np.testing.assert_array_equal(
            data["axes"][axis]["max_error_after_transient"],
            run.metrics.max_error_after_transient[index],
        )
    folder = tmp_path / "run"
    assert main(["simulate", SMALL_QUADROTOR, *SHORT, "--no-baseline", "--out", str(folder)]) == 0
    capsys.readouterr()
    assert json.loads((folder / "metrics.json").read_text()) == data  # one object, two places
