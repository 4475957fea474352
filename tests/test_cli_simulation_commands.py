"""``pidob simulate`` and ``pidob montecarlo``: JSON layouts, output folders, bad arguments."""

from __future__ import annotations

import json

import numpy as np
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
        assert set(data["axes"][axis]) >= {
            "settling_time",
            "max_error_after_transient",
            "rms_error",
            "peak_torque",
            "max_estimation_error_after_te",
            "improvement",
        }
    assert data["axes"]["roll"]["improvement"] > 1.0  # baseline run by default
    assert data["rotors"]["available"] is False
    assert any("vehicle.mass" in note for note in data["notes"])


def test_simulate_switching_divergence_json(capsys: pytest.CaptureFixture[str]) -> None:
    # the sign law in continuous time needs an explicit step (docs/theory.md section 14)
    law = ["--set", 'controller.law="switching"']
    assert main(["simulate", *law, "--no-baseline"]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("error: simulation.tolerance: ") and "\n" not in error
    assert "first order across the sign law's switchings" in error
    data = _json(
        capsys, "simulate", *law, "--set", "simulation.step=1e-3", "--no-baseline", "--json"
    )
    assert data["diverged"] is True
    assert data["diverged_axis"] == "roll"
    # |φ| leaves the 90° envelope long before the 1e10 backstop (tests/test_sim_engine.py)
    assert data["divergence_cause"] == "attitude envelope"
    assert 0.0 < data["diverged_at"] < 1.0
    assert np.pi / 2 < abs(data["attitude_at_end"][0]) < 2.0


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
    # header + one point per step of the 2 s run and t = 0 (the auto step divides the run)
    assert metrics["step_choice"]["source"] == "auto"
    assert len(rows) == 1 + round(2.0 / metrics["step"]) + 1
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


STIFF_SMALL_QUADROTOR = [
    "tests/fixtures/small_quadrotor.toml",
    "--set",
    "observer.k1=128",
    "--set",
    "observer.k2=6400",
    "--samples",
    "100",
    "--seed",
    "3",
]


@pytest.fixture(scope="module")
def stiff_small_quadrotor_json(repository) -> dict:
    result = run_cli("montecarlo", *STIFF_SMALL_QUADROTOR, "--json", cwd=repository)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_montecarlo_counts_divergence_on_a_small_quadrotor(stiff_small_quadrotor_json) -> None:
    # The stiff observer on the 250 Hz, 30 ms-lag vehicle: some samples leave the attitude
    # envelope or grow exponentially; every statistic is over the others.
    data = stiff_small_quadrotor_json
    assert data["diverged_count"] > 0
    assert data["survivor_count"] == 100 - data["diverged_count"]
    assert data["statistics_over"] == "survivors"
    assert len(data["divergence"]) == data["diverged_count"]
    assert [entry["sample"] for entry in data["divergence"]] == data["diverged_samples"]
    assert sum(data["divergence_causes"].values()) == data["diverged_count"]
    for entry in data["divergence"]:
        assert 0.0 < entry["at"] <= 10.0
        assert entry["cause"] in ("attitude envelope", "exponential growth") and entry["reason"]
        assert entry["axis"] in ("roll", "pitch", "yaw")
    assert data["worst_case"]["sample"] not in data["diverged_samples"]
    for axis in ("roll", "pitch", "yaw"):
        # a survivor's late error lies inside the 90° envelope (divergence took the rest)
        assert data["axes"][axis]["max_error_after_transient"]["p100"] < np.pi / 2


def test_montecarlo_text_puts_the_divergence_beside_the_statistics(
    stiff_small_quadrotor_json, repository
) -> None:
    result = run_cli("montecarlo", *STIFF_SMALL_QUADROTOR, "--no-progress", cwd=repository)
    assert result.returncode == 0, result.stderr
    count = stiff_small_quadrotor_json["diverged_count"]
    survivors = stiff_small_quadrotor_json["survivor_count"]
    text = result.stdout
    assert f"{count} of 100 diverged (" in text
    assert f"{survivors} survivors ({count} diverged)" in text
    for entry in stiff_small_quadrotor_json["divergence"]:
        assert f"sample {entry['sample']} at t = " in text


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


def test_simulate_disturbance_flags_scale_and_bias_the_disturbance(
    tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "run"
    arguments = ["simulate", *SHORT, "--no-baseline", "--out", str(folder)]
    flags = ["--disturbance-scale", "1.5", "0.5", "2", "--disturbance-bias", "0.1"]
    assert main([*arguments, *flags]) == 0
    text = capsys.readouterr().out
    assert "scale [1.5, 0.5, 2], bias [0.1, 0.1, 0.1] rad/s²" in text
    rows = (folder / "traces.csv").read_text().splitlines()
    names = rows[0].split(",")
    table = np.array([[float(value) for value in row.split(",")] for row in rows[1:]])
    time = table[:, names.index("time")]
    roll, pitch = (table[:, names.index(f"attitude_{axis}")] for axis in ("roll", "pitch"))
    # paper eq. 15 on the recorded attitude, then d = scale ⊙ d + bias per axis
    # (pidob_design.sim.disturbances); traces.csv keeps 12 significant digits
    paper = np.column_stack(
        (
            0.5 + np.sin(roll + pitch) + 0.2 * np.sin(time),
            0.5 + np.sin((roll + pitch) / 2) + 0.2 * np.sin(2 * time),
            np.full(time.shape, 0.25),
        )
    )
    expected = np.array([1.5, 0.5, 2.0]) * paper + 0.1
    recorded = np.column_stack(
        [table[:, names.index(f"disturbance_{axis}")] for axis in ("roll", "pitch", "yaw")]
    )
    np.testing.assert_allclose(recorded, expected, rtol=1e-10, atol=1e-11)
    # the nominal values as flags give the run without flags, bit for bit
    plain = _json(capsys, "simulate", *SHORT, "--no-baseline", "--json")
    nominal = _json(
        capsys,
        "simulate",
        *SHORT,
        "--no-baseline",
        "--json",
        "--disturbance-scale",
        "1",
        "--disturbance-bias",
        "0",
        "0",
        "0",
    )
    assert nominal == plain


@pytest.mark.parametrize(
    ("flags", "argument"),
    [
        (["--disturbance-scale", "1", "2"], "--disturbance-scale"),
        (["--disturbance-scale", "nan"], "--disturbance-scale"),
        (["--disturbance-bias", "0", "0", "0", "0"], "--disturbance-bias"),
        (["--disturbance-bias", "0", "inf", "0"], "--disturbance-bias"),
    ],
    ids=["scale-count", "scale-nan", "bias-count", "bias-inf"],
)
def test_bad_disturbance_flags_are_named(
    flags: list[str], argument: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["simulate", *flags]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith(f"error: {argument}: ")
    assert "\n" not in error


def test_simulate_and_montecarlo_print_and_record_the_step(capsys) -> None:
    assert main(["simulate", "paper", *SHORT, "--no-baseline"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("step ") and "(auto: estimated attitude error " in lines[1]
    assert "≤ 1e-06 rad; accuracy: " in lines[1]
    data = _json(capsys, "montecarlo", "paper", *SHORT, "--samples", "3", "--json")
    choice = data["step_choice"]
    assert choice["source"] == "auto" and choice["step"] == data["step"]
    assert choice["estimated_error"] <= choice["tolerance"] == 1e-6
    pinned = _json(capsys, "simulate", "paper", *SHORT, "--set", "simulation.step=0.002",
                   "--no-baseline", "--json")  # fmt: skip
    assert pinned["step"] == 0.002 and pinned["step_choice"]["source"] == "explicit"


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("simulation.step=fast", "simulation.step"),
        ("simulation.step=-1", "simulation.step"),
        ("simulation.step=true", "simulation.step"),
        ("simulation.tolerance=0", "simulation.tolerance"),
        ("simulation.noise.gyro=0.01", "simulation.noise.gyro"),
    ],
    ids=["step-word", "step-negative", "step-boolean", "tolerance-zero", "noise-without-step"],
)
def test_bad_step_settings_are_one_line_errors(capsys, override: str, key: str) -> None:
    assert main(["simulate", "paper", "--set", override]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    error = captured.err.strip()
    assert "\n" not in error and f": {key}: " in error and "Traceback" not in error
