"""``pidob fly``: the rotorpy flight beside the toolbox's run, its files and its refusals."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pidob_design.cli import main
from pidob_design.design.schema import AXES
from pidob_design.sim.rotorpy_vehicle import INSTALL_COMMAND
from tests.conftest import REPOSITORY, run_cli

pytest.importorskip("rotorpy")

SHORT = ["--set", "simulation.duration=2.0", "--set", "simulation.transient=1.0"]


@pytest.fixture(scope="module")
def flown_json() -> dict:
    """``pidob fly paper --json`` on a 2 s flight (composite and baseline, both simulators)."""
    result = run_cli("fly", "paper", *SHORT, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_json_sets_the_flight_beside_the_toolbox(flown_json: dict) -> None:
    flight, toolbox = flown_json["flight"], flown_json["toolbox"]
    assert flight["simulator"].startswith("rotorpy 3.")
    assert flight["sample_rate"] == 250.0 and flight["sample_rate_source"] == "default"
    assert toolbox["sample_rate"] == 250.0  # the same discrete controller in both
    assert flight["vehicle"]["mass_assumed"] and flight["vehicle"]["mass"] == 2.0
    for axis in AXES:
        for key in flown_json["compared_metrics"]:
            flown, own = flight["axes"][axis][key], toolbox["axes"][axis][key]
            ratio = flown_json["ratio"][axis][key]
            if flown is None or not own:
                assert ratio is None
            else:
                assert ratio == pytest.approx(flown / own, rel=1e-12)
    # the baselines were flown and simulated: compensation already pays off at t = 1 s
    assert flight["axes"]["roll"]["improvement"] > 2.0
    assert toolbox["axes"]["roll"]["improvement"] > 2.0
    assert any("sample_rate=250" in note for note in flown_json["notes"])


def test_text_output_lists_metrics_and_assumptions(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fly", "paper", *SHORT, "--no-baseline", "--no-aero"]) == 0
    out = capsys.readouterr().out
    assert "flown in rotorpy 3." in out and "controller composite at 250 Hz" in out
    assert "max |error| after transient [rad]" in out
    assert "note: vehicle.mass not given: flown with an assumed 2 kg" in out
    assert "aerodynamics" not in out  # --no-aero: no coefficients to disclose
    assert "improvement" in out


def test_out_writes_traces_and_comparison(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "flight"
    code = main(["fly", "paper", *SHORT, "--controller", "none", "--out", str(folder)])
    assert code == 0
    assert sorted(path.name for path in folder.iterdir()) == [
        "comparison.json",
        "flight.csv",
        "toolbox.csv",
    ]
    data = json.loads((folder / "comparison.json").read_text(encoding="utf-8"))
    assert data["flight"]["controller"] == "none"
    header = (folder / "flight.csv").read_text(encoding="utf-8").splitlines()
    assert header[0].startswith("time,attitude_roll,attitude_pitch,attitude_yaw")
    assert len(header) == 1 + 501  # 2 s at 250 Hz, both ends
    assert f"wrote {folder}" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--sample-rate", "0"], "--sample-rate"),
        (["--sample-rate", "nan"], "--sample-rate"),
        (["--controller", "ideal"], "--controller"),
        (["--set", "vehicle.inertia=[1, 2]"], "vehicle.inertia"),
        (["--epsilon", "0.1", "0.2"], "--epsilon"),
        (["--epsilon", "-1"], "--epsilon"),
        (["--epsilon", "0.1", "--mismatch"], "--epsilon"),
    ],
    ids=[
        "zero-rate",
        "nan-rate",
        "ideal-controller",
        "bad-design",
        "two-epsilons",
        "epsilon-minus-one",
        "epsilon-and-mismatch",
    ],
)
def test_bad_input_is_one_line_and_status_two(arguments: list[str], message: str) -> None:
    result = run_cli("fly", "paper", *arguments)
    assert result.returncode == 2
    assert result.stdout == ""
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_out_on_a_file_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "taken"
    target.write_text("x", encoding="utf-8")
    result = run_cli("fly", "paper", "--out", str(target))
    assert result.returncode == 2 and "--out" in result.stderr
    assert target.read_text(encoding="utf-8") == "x"


def test_without_the_extra_the_error_names_the_install_command() -> None:
    """rotorpy hidden from the interpreter: one line, exit status 2, no traceback."""
    program = (
        "import sys; sys.modules['rotorpy'] = None; "
        "from pidob_design.cli import main; raise SystemExit(main(['fly', 'paper']))"
    )
    result = subprocess.run(
        [sys.executable, "-c", program],
        capture_output=True,
        text=True,
        cwd=REPOSITORY,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == (
        f"error: rotorpy is not installed; install it with: {INSTALL_COMMAND}"
    )
    assert result.stdout == ""
