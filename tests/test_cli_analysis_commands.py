"""``pidob analyze``, ``pidob sweep`` and ``pidob design`` (pidob_design.cli.analysis_commands).

Run in-process through ``pidob_design.cli.main``; one subprocess run checks the real entry point.
Reference values: docs/theory.md §3–7 for the paper gains (k1 = 10, k2 = 100).
"""

from __future__ import annotations

import csv
import json
import tomllib

import numpy as np
import pytest

from pidob_design.cli import main
from tests.conftest import run_cli

AXIS_KEYS = {
    "poles", "wn", "zeta", "bandwidth", "rejection_bandwidth", "ramp_error", "noise_peak_gain",
    "noise_peak_frequency", "peak_gain_zeta_to_e", "settling_time", "stable",
}  # fmt: skip


def _run(capsys, *arguments: str) -> tuple[int, str, str]:
    status = main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_analyze_json_layout_and_paper_values(capsys):
    status, out, _ = _run(capsys, "analyze", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["design"] == "paper" and data["ts"] is None
    assert list(data["axes"]) == ["roll", "pitch", "yaw"]
    roll = data["axes"]["roll"]
    assert set(roll) >= AXIS_KEYS and "discrete" not in roll
    assert roll["bandwidth"] == pytest.approx(12.7119, abs=5e-5)  # docs/theory.md §4
    assert roll["peak_gain_zeta_to_e"] == pytest.approx(0.1713, abs=5e-5)  # docs/theory.md §7
    np.testing.assert_allclose(
        sorted(roll["poles"]), [[-5.0, -8.660254037844386], [-5.0, 8.660254037844386]], rtol=1e-14
    )
    assert roll["stable"] is True


def test_analyze_with_gains_and_sample_period(capsys):
    status, out, _ = _run(capsys, "analyze", "--k1", "20", "--k2", "100", "--ts", "0.01", "--json")
    assert status == 0
    roll = json.loads(out)["axes"]["roll"]
    assert roll["k1"] == 20.0 and roll["zeta"] == pytest.approx(1.0, rel=1e-15)
    discrete = roll["discrete"]
    assert discrete["ts"] == 0.01
    assert discrete["euler"]["largest_stable_ts"] == pytest.approx(0.2, rel=1e-14)  # 2/|−10|
    assert discrete["zoh"]["largest_stable_ts"] is None and discrete["zoh"]["stable"] is True


def test_analyze_unstable_gains_give_nulls_not_nan(capsys):
    status, out, _ = _run(capsys, "analyze", "--k1", "-1", "--json")
    assert status == 0
    assert "NaN" not in out
    roll = json.loads(out)["axes"]["roll"]
    assert roll["stable"] is False and roll["bandwidth"] is None and roll["settling_time"] is None


def test_analyze_table(capsys):
    status, out, _ = _run(capsys, "analyze")
    assert status == 0
    assert "12.7119" in out and "-5 ± 8.66025j" in out
    header = out.splitlines()[2]
    assert header.split() == ["quantity", "unit", "roll", "pitch", "yaw"]


@pytest.mark.parametrize(
    ("arguments", "flag"),
    [(["--ts", "0"], "--ts"), (["--ts", "nan"], "--ts"), (["--k1", "inf"], "--k1"),
     (["--noise-intensity", "-2"], "--noise-intensity")],
)  # fmt: skip
def test_analyze_bad_arguments_exit_2_with_one_line(capsys, arguments, flag):
    status, out, err = _run(capsys, "analyze", *arguments)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: {flag}:")


def test_sweep_json(capsys):
    status, out, _ = _run(
        capsys, "sweep", "--law", "linear", "--rho", "1:1e6", "--points", "4", "--json"
    )
    assert status == 0
    data = json.loads(out)
    assert data["law"] == "linear" and len(data["rho"]) == 4 and data["rho"][0] == 1.0
    roll = data["axes"]["roll"]
    assert len(roll["bandwidth"]) == 4 and len(roll["poles"][0]) == 2
    # docs/theory.md §6: the linear law's bandwidth tends to √(10^0.3 − 1)·k2⁰/k1⁰ ≈ 9.976 rad/s.
    assert roll["asymptotes"]["bandwidth"] == pytest.approx(9.9763, abs=5e-5)
    assert roll["bandwidth"][-1] == pytest.approx(roll["asymptotes"]["bandwidth"], rel=1e-4)


def test_sweep_csv_is_written(capsys, tmp_path):
    path = tmp_path / "sweep.csv"
    status, out, _ = _run(
        capsys, "sweep", "--law", "high-gain", "--points", "5", "--axis", "yaw", "--csv", str(path)
    )
    assert status == 0 and "wrote" in out
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 5 and {row["axis"] for row in rows} == {"yaw"}
    assert float(rows[0]["rho"]) == pytest.approx(0.1, rel=1e-15)


def test_sweep_table_subsamples(capsys):
    status, out, _ = _run(
        capsys, "sweep", "--law", "bandwidth", "--points", "100", "--axis", "roll"
    )
    assert status == 0
    assert "showing 21 of 100 points" in out and "ρ → ∞" in out


@pytest.mark.parametrize(
    ("arguments", "flag"),
    [(["--rho", "5"], "--rho"), (["--rho", "0:3"], "--rho"), (["--rho", "3:1"], "--rho"),
     (["--points", "1"], "--points")],
)  # fmt: skip
def test_sweep_bad_ranges(capsys, arguments, flag):
    status, _, err = _run(capsys, "sweep", "--law", "linear", *arguments)
    assert status == 2 and err.startswith(f"error: {flag}:") and err.count("\n") == 1


def test_sweep_json_and_csv_are_exclusive(capsys):
    with pytest.raises(SystemExit) as caught:
        main(["sweep", "--law", "linear", "--json", "--csv", "x.csv"])
    assert caught.value.code == 2
    assert "not allowed with" in capsys.readouterr().err


def test_design_prints_a_pasteable_block(capsys):
    status, out, _ = _run(capsys, "design", "--wn", "10", "--zeta", "0.5")
    assert status == 0
    block = out.split("\n\n")[0]
    assert tomllib.loads(block) == {"observer": {"k1": 10.0, "k2": 100.0}}


def test_design_json(capsys):
    status, out, _ = _run(capsys, "design", "--separation", "5", "--zeta", "0.7", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["controller_design"] == "paper"
    assert data["achieved"]["yaw"]["separation_ratio"] == pytest.approx(5.0, rel=1e-13)
    assert tomllib.loads(data["toml"])["observer"]["k1"] == data["observer"]["k1"]


@pytest.mark.parametrize(
    ("arguments", "flag", "text"),
    [
        (["--wn", "10"], "--wn", "give exactly one pair"),
        (["--wn", "10", "--bandwidth", "3", "--zeta", "1"], "--zeta", "give exactly one pair"),
        (["--bandwidth", "12", "--noise-ceiling", "5"], "--noise-ceiling", "infeasible"),
        (["--wn", "10", "--zeta", "-1"], "--zeta", "positive"),
    ],
    ids=["one-spec", "three-specs", "infeasible", "negative"],
)
def test_design_errors_exit_2_with_one_line(capsys, arguments, flag, text):
    status, out, err = _run(capsys, "design", *arguments)
    assert status == 2 and out == ""
    assert err.startswith(f"error: {flag}:") and text in err and err.count("\n") == 1


def test_entry_point_runs_analyze():
    result = run_cli("analyze", "--k1", "10", "--k2", "100", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["axes"]["pitch"]["ramp_error"] == pytest.approx(0.1, rel=1e-15)


def test_design_and_analyze_report_the_same_noise_variance(capsys):
    # the same gains, the same design file: the same d̂ noise variance (W from the gyro noise)
    quad = [
        "--set=vehicle.inertia=[0.0123, 0.0123, 0.0224]",
        "--set=vehicle.rotor.motor_time_constant=0.03",
        "--set=simulation.sample_rate=250",
        "--set=simulation.noise.gyro=0.002",
    ]
    assert main(["design", *quad, "--wn", "30", "--zeta", "0.5", "--json"]) == 0
    designed = json.loads(capsys.readouterr().out)
    k1, k2 = designed["observer"]["k1"][0], designed["observer"]["k2"][0]
    arguments = ["analyze", *quad, "--k1", repr(k1), "--k2", repr(k2)]
    assert main([*arguments, "--json"]) == 0
    analysed = json.loads(capsys.readouterr().out)
    variance = designed["achieved"]["roll"]["noise_variance"]
    assert variance == pytest.approx(analysed["axes"]["roll"]["noise_variance"], rel=1e-12)
    # closed form W k2²/(2 k1) with W = σ²/250 Hz, σ = 0.002 rad/s
    assert variance == pytest.approx(0.002**2 / 250.0 * k2**2 / (2.0 * k1), rel=1e-9)


def test_design_rejection_bandwidth_with_ts_prints_discrete_and_loop_checks(capsys):
    arguments = ["design", "--rejection-bandwidth", "15", "--zeta", "0.7", "--ts", "0.004"]
    status, out, err = _run(capsys, *arguments)
    assert status == 0, err
    assert tomllib.loads(out.split("\n\n")[0])["observer"]["k2"] > 0
    assert "ZOH spectral radius" in out and "phase margin" in out
    assert "loop checks on design 'paper'" in out and "T = 0.004 s" in out
    assert "limiting factor:" in out
    status, out, _ = _run(capsys, *arguments, "--json")
    data = json.loads(out)
    assert data["sample_period"] == 0.004
    assert data["achieved"]["roll"]["rejection_bandwidth"] == pytest.approx(15.0, rel=1e-12)
    assert data["achieved"]["roll"]["discrete"]["zoh"]["stable"] is True
    loop = data["loop"]
    assert loop["sample_period"] == 0.004 and list(loop["axes"]) == ["roll", "pitch", "yaw"]
    # the loop checks are `pidob loop` of the design with these gains, sampled at Ts
    k1, k2 = data["observer"]["k1"][0], data["observer"]["k2"][0]
    status, out, _ = _run(
        capsys, "loop", "--set", "simulation.sample_rate=250", "--k1", repr(k1), "--k2", repr(k2),
        "--json",
    )  # fmt: skip
    assert status == 0
    assert json.loads(out)["axes"]["roll"] == loop["axes"]["roll"]


@pytest.mark.parametrize(
    ("arguments", "flag"),
    [
        (["--rejection-bandwidth", "15", "--zeta", "0.7", "--ts", "0"], "--ts"),
        (["--rejection-bandwidth", "-3", "--zeta", "0.7"], "--rejection-bandwidth"),
        (["--rejection-bandwidth", "15"], "--rejection-bandwidth"),
    ],
    ids=["zero-ts", "negative-bandwidth", "no-zeta"],
)
def test_design_rejection_bandwidth_errors_name_the_flag(capsys, arguments, flag):
    status, out, err = _run(capsys, "design", *arguments)
    assert status == 2 and out == ""
    assert err.startswith(f"error: {flag}:") and err.count("\n") == 1
