"""The numeric ρ-scaling laws of the design layer (docs/theory.md §6)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pidob_design.design.laws import check_scaling_law, scaled_gains
from pidob_design.errors import UsageError
from pidob_design.symbolic.audit import audit_paper
from pidob_design.symbolic.bridge import scaled_gains as bridge_scaled_gains
from pidob_design.symbolic.paper_claims import PAPER_CLAIMS
from pidob_design.symbolic.scaling import scaling_law_gains


@pytest.mark.parametrize(
    ("law", "expected_k1", "expected_k2"),
    [
        # docs/theory.md §6: linear ρ(k1⁰, k2⁰); high-gain ρk1⁰, ρ²k2⁰;
        # bandwidth 2ω_o, ω_o², ω_o = ρ√k2⁰.
        ("linear", 30.0, 300.0),
        ("high-gain", 30.0, 900.0),
        ("bandwidth", 60.0, 900.0),
    ],
    ids=["linear", "high-gain", "bandwidth"],
)
def test_laws_at_rho_three(law, expected_k1, expected_k2):
    k1, k2 = scaled_gains(law, 3.0, 10.0, 100.0)
    assert float(k1) == pytest.approx(expected_k1, rel=1e-15)
    assert float(k2) == pytest.approx(expected_k2, rel=1e-15)


def test_high_gain_keeps_damping_and_bandwidth_law_is_critically_damped():
    rho = np.geomspace(1e-3, 1e3, 61)
    k1, k2 = scaled_gains("high-gain", rho, 10.0, 100.0)
    np.testing.assert_allclose(k1 / (2 * np.sqrt(k2)), 0.5, rtol=1e-14)
    k1, k2 = scaled_gains("bandwidth", rho, 10.0, 100.0)
    np.testing.assert_allclose(k1 / (2 * np.sqrt(k2)), 1.0, rtol=1e-14)


def test_unknown_law():
    with pytest.raises(ValueError, match="unknown scaling law 'cubic'"):
        scaled_gains("cubic", 1.0, 1.0, 1.0)


def _bridge_gains(law: str) -> object:
    return bridge_scaled_gains(law, 2.0, 10.0, 100.0)


def _audit(law: str) -> object:
    return audit_paper(claims=replace(PAPER_CLAIMS, convergence_law=law))


@pytest.mark.parametrize(
    "entry",
    [
        lambda law: scaled_gains(law, 2.0, 10.0, 100.0),
        lambda law: check_scaling_law(law),
        scaling_law_gains,
        _bridge_gains,
        _audit,
    ],
    ids=["design", "check", "symbolic", "bridge", "audit"],
)
def test_one_error_for_an_unknown_law_everywhere(entry) -> None:
    # the same UsageError (also a ValueError) and message from every layer that takes a law
    with pytest.raises(UsageError, match=r"unknown scaling law 'quadratic' \(expected one of"):
        entry("quadratic")
    with pytest.raises(ValueError, match="unknown scaling law"):
        entry("quadratic")
