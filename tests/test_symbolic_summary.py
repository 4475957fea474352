"""The design-facing summary and audit views (``pidob derive`` / ``pidob audit`` payloads).

References: the bridge (itself checked in tests/test_symbolic_bridge.py) and docs/theory.md §3, §6.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge
from pidob_design.symbolic.summary import (
    derivation_summary,
    design_audit,
    design_derivation_summary,
)


def test_summary_keys_and_values(paper_design):
    summary = design_derivation_summary(paper_design, include_latex=True)
    json.dumps(summary, allow_nan=False)
    assert summary["char_poly"] == "s**2 + k_1*s + k_2"
    assert set(summary["transfer_functions"]) == {
        "d_to_dhat",
        "d_to_e",
        "zeta_to_e",
        "noise_to_dhat",
    }
    assert set(summary["rho_limits"]) == {"linear", "high-gain", "bandwidth"}
    assert summary["rho_limits"]["linear"]["limits"] == ["-oo", "-k_2^0/k_1^0"]
    roll = summary["values"]["roll"]
    # docs/theory.md §3: −5 ± 8.660j, ωn = 10 rad/s, ζ = 0.5 for the paper's gains.
    np.testing.assert_allclose(
        np.array(roll["eigenvalues"]) @ [1, 1j], bridge.observer_poles(10.0, 100.0), rtol=1e-15
    )
    assert roll["damping_ratio"] == pytest.approx(0.5, rel=1e-15)
    # docs/theory.md §6: linear-law limit −k2⁰/k1⁰ = −10 and ramp error k1⁰/k2⁰ = 0.1 s.
    assert roll["rho_limits"]["linear"]["eigenvalue_limits"] == ["-inf", pytest.approx(-10.0)]
    assert roll["rho_limits"]["linear"]["ramp_error_limit_per_slope"] == pytest.approx(0.1)
    assert summary["values"]["yaw"]["backstepping"]["poles"] == pytest.approx([-4.0, -2.0])
    assert "char_poly" in summary["latex"]


def test_summary_without_design_and_bad_input():
    summary = derivation_summary()
    assert "values" not in summary
    with pytest.raises(UsageError, match="k1, k2"):
        derivation_summary(k1=10.0)
    with pytest.raises(UsageError, match="alpha"):
        derivation_summary(10.0, 100.0, alpha=(1.0, 2.0))


def test_design_audit_uses_design_gains(paper_design):
    report = design_audit(paper_design)
    assert report["observer-eigenvalues"].verdict == "fails"
    assert report["constant-gain-paper-values"].verdict == "holds"
    assert {"id", "claim", "derived", "verdict", "evidence"} <= set(report.to_dict()["items"][0])
