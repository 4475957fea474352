"""``pidob derive`` and ``pidob audit`` (docs/theory.md §2–12)."""

from __future__ import annotations

import json

import pytest

from pidob_design.cli import main
from tests.conftest import run_cli


def test_derive_json_holds_the_required_keys_and_values():
    result = run_cli("derive", "paper", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["char_poly"] == "s**2 + k_1*s + k_2"
    assert set(data["transfer_functions"]) == {"d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat"}
    assert set(data["rho_limits"]) == {"linear", "high-gain", "bandwidth"}
    assert len(data["eigenvalues"]) == 2
    # docs/theory.md §3: k1 = 10, k2 = 100 give −5 ± 8.660j.
    poles = sorted(data["values"]["roll"]["eigenvalues"], key=lambda pole: pole[1])
    assert poles[0] == pytest.approx([-5.0, -(75**0.5)], rel=1e-12)
    assert poles[1] == pytest.approx([-5.0, 75**0.5], rel=1e-12)


def test_derive_text_prints_formulas_not_sympy_strings():
    result = run_cli("derive")
    assert result.returncode == 0, result.stderr
    assert "**" not in result.stdout and "k_1" not in result.stdout and "sqrt(" not in result.stdout
    # paper eq. 4: A = [[−k1, 1], [−k2, 0]], det(sI − A) = s² + k1 s + k2, and the transfer
    # functions with the denominator in descending powers of s
    assert "A = [[−k₁, 1], [−k₂, 0]]   B = [[0], [1]]" in result.stdout
    assert "characteristic polynomial: s² + k₁ s + k₂" in result.stdout
    assert "zeta_to_e      (s + k₁) / (s² + k₁ s + k₂)" in result.stdout
    assert "(1) / (s² + k₁ s + k₂)" not in result.stdout
    # docs/theory.md §3: k1 = 10, k2 = 100 give −5 ± √75 j = −5 ± 8.66025j
    assert "roll   poles −5 ± 8.66025j" in result.stdout


def test_derive_text_poles_follow_the_design_gains():
    # s² + 40 s + 100 has the real roots −20 ± √300 (quadratic formula)
    result = run_cli("derive", "paper", "--set", "observer.k1=40")
    assert result.returncode == 0, result.stderr
    low, high = -20 - 300**0.5, -20 + 300**0.5
    assert f"roll   poles {low:.6g}, {high:.6g}".replace("-", "−") in result.stdout


def test_derive_latex():
    result = run_cli("derive", "--latex")
    assert result.returncode == 0, result.stderr
    assert "\\begin{bmatrix}" in result.stdout


def test_audit_json_items():
    result = run_cli("audit", "paper", "--json")
    assert result.returncode == 0, result.stderr
    items = json.loads(result.stdout)
    assert isinstance(items, list)
    for item in items:
        assert {"id", "claim", "derived", "verdict", "evidence"} <= set(item)
        assert item["verdict"] in {"holds", "fails", "ambiguous"}
    verdicts = {item["id"]: item["verdict"] for item in items}
    assert "fails" in verdicts.values()
    assert "holds" in verdicts.values()
    # every item carries its formulas as LaTeX for typesetting
    assert all(item["claimed_latex"] or item["derived_latex"] for item in items)


def test_audit_text_prints_formulas_not_sympy_strings():
    result = run_cli("audit", "paper")
    assert result.returncode == 0, result.stderr
    assert "**" not in result.stdout and "k_1" not in result.stdout and "Abs(" not in result.stdout
    # the paper's eigenvalues after eq. 4 and the derived polynomial, as a reader writes them
    assert "claim:    the eigenvalues of A are −k₁ and −k₁ k₂/(k₂ + 1)" in result.stdout
    assert "det(sI − A) = s² + k₁ s + k₂" in result.stdout
    assert result.stdout.rstrip().endswith("19 claims: 4 holds, 11 fails, 4 ambiguous")


def test_derive_and_audit_refuse_bad_designs():
    for command in ("derive", "audit"):
        result = run_cli(command, "paper", "--set", "observer.k1=ten")
        assert result.returncode == 2
        assert result.stderr.count("\n") == 1
        assert result.stderr.startswith("error: --set observer.k1")


@pytest.mark.parametrize(
    "overrides",
    [[], ["--set=vehicle.rotor.motor_time_constant=0.03", "--set=observer.k1=40"]],
    ids=["paper", "lagged-k1-40"],
)
def test_audit_and_bounds_give_the_same_switching_region(capsys, overrides):
    # one b_e per axis: (β − b_e)/α1 is the same number in `pidob bounds` and `pidob audit`
    assert main(["bounds", *overrides, "--json"]) == 0
    bounds = json.loads(capsys.readouterr().out)
    assert main(["audit", *overrides, "--json"]) == 0
    items = {item["id"]: item for item in json.loads(capsys.readouterr().out)}
    audited = items["switching-law-stability"]["values"]["axes"]
    for axis, entry in zip(("roll", "pitch", "yaw"), audited, strict=True):
        switching = bounds["axes"][axis]["switching"]
        assert entry["radius"] == pytest.approx(switching["roa_z2"], rel=1e-12)
        assert entry["radius"] == pytest.approx(
            (switching["beta"] - bounds["axes"][axis]["exact"]) / switching["alpha_odd"], rel=1e-12
        )
    reading = items["undefined-bound-symbol"]["values"]["error_bounds"]
    assert reading == pytest.approx([bounds["axes"][a]["exact"] for a in ("roll", "pitch", "yaw")])
