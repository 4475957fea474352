"""``pidob simulate`` and ``pidob montecarlo``: JSON layouts, output folders, bad arguments."""

from __future__ import annotations

import json

import pytest

from pidob_design.cli import main
from tests.conftest import run_cli

SHORT = ["--set", "simulation.duration=2.0", "--set", "simulation.transient=1.0"]


def _json(capsys: pytest.CaptureFixture[str], *arguments: str) -> dict:
    assert main(list(arguments)) == 0
    return json.loads(capsys.readouterr().out)


def test_simulate_json_layout(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, "simulate", "paper", *SHORT, "--json")
    assert data["diverged"] is False and data["diverged_at"] is None
    for axis in ("roll", "pitch", "yaw"):
        assert set(data[axis]) >= {
            "settling_time",
            "max_error_after_transient",
            "rms_error",
            "peak_torque",
            "max_estimation_error_after_te",
            "improvement",
        }
    assert data["roll"]["improvement"] > 1.0  # baseline run by default
    assert data["rotors"]["available"] is False
    assert any("vehicle.mass" in note for note in data["notes"])


def test_simulate_switching_divergence_json(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(
        capsys, "simulate", "--set", 'controller.law="switching"', "--no-baseline", "--json"
    )
    assert data["diverged"] is True
    assert data["diverged_axis"] == "roll"
    assert 4.3 < data["diverged_at"] < 4.8  # BRIEF §3.7; see tests/test_sim_engine.py
    assert abs(data["attitude_at_end"][0]) > 1e9


def test_simulate_out_folder(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "run"
    code = main(
        ["simulate", *SHORT, "--controller", "none", "--epsilon", "0.1", "--out", str(folder)]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "controller none" in text and "wrote" in text
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["controller"] == "none" and metrics["epsilon"] == [0.1, 0.1, 0.1]
    rows = (folder / "traces.csv").read_text().splitlines()
    assert rows[0].startswith("time,attitude_roll,attitude_pitch,attitude_yaw")
    assert len(rows) == 2002  # header + 2001 points at 1e-3 s
    assert sorted(path.name for path in tmp_path.iterdir()) == ["run"]  # no staging left


def test_montecarlo_json_and_reproducibility(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    arguments = ["montecarlo", *SHORT, "--samples", "4", "--seed", "9", "--json"]
    first = _json(capsys, *arguments)
    second = _json(capsys, *arguments)
    assert first == second
    assert first["samples"] == 4 and first["seed"] == 9
    assert first["worst_case"]["sample"] in range(4)
    assert main([*arguments[:-1], "--envelope", "--out", str(tmp_path / "mc")]) == 0
    output = capsys.readouterr().out
    assert "ε ~ U(-0.5, 0.5)" in output
    assert {path.name for path in (tmp_path / "mc").iterdir()} == {
        "montecarlo.json",
        "samples.csv",
        "envelope.csv",
    }


@pytest.mark.parametrize(
    ("arguments", "argument"),
    [
        (["simulate", "--epsilon", "0.1", "0.2"], "--epsilon"),
        (["simulate", "--epsilon", "-2"], "--epsilon"),
        (["simulate", "--epsilon", "0.1", "--mismatch"], "--epsilon"),
        (["montecarlo", "--samples", "0"], "--samples"),
        (["montecarlo", "--epsilon-interval", "0.3", "0.1"], "--epsilon-interval"),
        (["montecarlo", "--envelope", "--epsilon-interval", "0", "0.1"], "--envelope"),
        (["montecarlo", "--disturbance-scale", "2", "1"], "--disturbance-scale"),
    ],
    ids=[
        "epsilon-count",
        "epsilon-range",
        "epsilon-and-mismatch",
        "samples",
        "interval",
        "envelope-and-interval",
        "scale",
    ],
)
def test_bad_arguments_are_named(
    arguments: list[str], argument: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(arguments) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("error: ") and argument in error
    assert "\n" not in error


def test_out_must_be_a_folder_and_errors_exit_2(tmp_path) -> None:
    target = tmp_path / "file.txt"
    target.write_text("x")
    result = run_cli("simulate", "--out", str(target))
    assert result.returncode == 2
    assert result.stderr.strip() == f"error: --out: {target} exists and is not a folder"


def test_unknown_controller_is_an_argparse_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "--controller", "magic"])
    assert stop.value.code == 2
    assert "--controller" in capsys.readouterr().err
