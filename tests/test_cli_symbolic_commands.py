"""``pidob derive`` and ``pidob audit`` (issue: symbolic derivation and paper audit)."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli


def test_derive_json_holds_the_required_keys_and_values():
    result = run_cli("derive", "paper", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["char_poly"] == "s**2 + k_1*s + k_2"
    assert set(data["transfer_functions"]) == {"d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat"}
    assert set(data["rho_limits"]) == {"linear", "high-gain", "bandwidth"}
    assert len(data["eigenvalues"]) == 2
    # BRIEF §3.1: k1 = 10, k2 = 100 give −5 ± 8.660j.
    poles = sorted(data["values"]["roll"]["eigenvalues"], key=lambda pole: pole[1])
    assert poles[0] == pytest.approx([-5.0, -(75**0.5)], rel=1e-12)
    assert poles[1] == pytest.approx([-5.0, 75**0.5], rel=1e-12)


def test_derive_text_prints_denominator_in_paper_order():
    result = run_cli("derive")
    assert result.returncode == 0, result.stderr
    assert "(1) / (s**2 + k_1*s + k_2)" not in result.stdout
    assert "zeta_to_e      (s + k_1) / (s**2 + k_1*s + k_2)" in result.stdout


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


def test_derive_and_audit_refuse_bad_designs():
    for command in ("derive", "audit"):
        result = run_cli(command, "paper", "--set", "observer.k1=ten")
        assert result.returncode == 2
        assert result.stderr.count("\n") == 1
        assert result.stderr.startswith("error: --set observer.k1")
