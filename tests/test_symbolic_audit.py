"""The paper audit: every verdict is computed, and flips when the claim is made correct.

References: docs/theory.md §3 (true poles −5 ± 8.660j for k1 = 10, k2 = 100), §6 (linear law limit
−k2⁰/k1⁰, ramp error k1⁰/k2⁰), §8 (paper α: poles −5, −3 and −4, −2), §9 (switching law
region (β − b_e)/α1 = 0.2 against z2(0) = −3), §12 (typos).
"""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest
import sympy as sp
from sympy.physics import units

from pidob_design.errors import UsageError
from pidob_design.symbolic.audit import PAPER_CLAIMS, AuditItem, AuditReport, audit_paper
from pidob_design.symbolic.backstepping import alpha_odd, switching_gain
from pidob_design.symbolic.observer import gain_1, gain_2, observer_model
from pidob_design.symbolic.paper_claims import (
    claim_alpha_even,
    claim_alpha_odd,
    claim_angle_rate,
    claim_error,
    claim_proof_bound,
    claim_reference_rate,
    claim_z1,
    claim_z2,
)
from pidob_design.symbolic.scaling import base_gain_1, base_gain_2, scale


@pytest.fixture(scope="module")
def report() -> AuditReport:
    return audit_paper()


EXPECTED_PAPER_VERDICTS = {
    "observer-error-dynamics": "holds",
    "observer-eigenvalues": "fails",
    "observer-stability": "holds",
    "rescaled-dynamics": "holds",
    "rho-convergence": "fails",
    "constant-gain-condition": "fails",
    "lyapunov-derivative-z1": "fails",
    "control-law-feedforward": "fails",
    "constant-gain-paper-values": "holds",
    "lyapunov-derivative-eq14": "fails",
    "inequality-after-eq14": "fails",
    "undefined-bound-symbol": "ambiguous",
    "switching-law-stability": "fails",
    "simulation-vs-proof-gain": "ambiguous",
    "inertia-unit": "fails",
    "mismatch-interval": "ambiguous",
    "theorem-reference": "fails",
    "vehicle-mass": "ambiguous",
    "equation-references": "fails",
}


def test_paper_verdicts(report):
    assert {item.id: item.verdict for item in report.items} == EXPECTED_PAPER_VERDICTS
    assert dict(report.counts) == {"holds": 4, "fails": 11, "ambiguous": 4}


def test_eigenvalue_evidence(report):
    values = report["observer-eigenvalues"].values
    point = values["points"][0]
    # docs/theory.md §3: −5 ± 8.660j derived; the paper's −k1 = −10 and −k1k2/(k2 + 1) = −9.901.
    np.testing.assert_allclose(
        sorted(point["derived"], key=lambda z: z.imag),
        [-5 - 5j * np.sqrt(3), -5 + 5j * np.sqrt(3)],
        rtol=1e-14,
    )
    np.testing.assert_allclose(sorted(point["claimed"].real), [-10.0, -1000 / 101], rtol=1e-14)
    assert "-5 - 8.66j, -5 + 8.66j" in report["observer-eigenvalues"].evidence


def test_rho_convergence_evidence(report):
    values = report["rho-convergence"].values
    # docs/theory.md (6.4): the slow pole → −k2⁰/k1⁰ = −10 and the ramp error stays k1⁰/k2⁰ = 0.1 s.
    assert values["slowest_pole"][-1].real == pytest.approx(-10.0, rel=1e-5)
    np.testing.assert_allclose(values["ramp_error_per_slope"], 0.1, rtol=1e-14)
    assert values["bandwidth"][-1] == pytest.approx(10 * np.sqrt(10**0.3 - 1), rel=1e-5)


def test_backstepping_evidence(report):
    poles = report["constant-gain-paper-values"].values["poles"]
    # docs/theory.md §8: roll/pitch −5, −3; yaw −4, −2.
    np.testing.assert_allclose(np.sort(poles[0]), [-5, -3], rtol=1e-15)
    np.testing.assert_allclose(np.sort(poles[2]), [-4, -2], rtol=1e-15)
    counterexample = max(
        report["constant-gain-condition"].values["counterexamples"], key=lambda c: max(c["poles"])
    )
    assert max(counterexample["poles"]) == pytest.approx(
        counterexample["alpha_1"] - counterexample["alpha_2"], rel=1e-15
    )
    lyapunov = report["lyapunov-derivative-eq14"].values
    # z1 = −0.5, z2 = α1 z1 − x2 = −3; derived V̇ = −5·0.25 + 1.5 + 5·9 − 3 = 42.25, claimed −3.
    assert lyapunov["initial_z"] == pytest.approx([-0.5, -3.0], rel=1e-15)
    assert lyapunov["derived_value"] == pytest.approx(42.25, rel=1e-14)
    assert lyapunov["claimed_value"] == pytest.approx(-3.0, rel=1e-14)
    axes = report["switching-law-stability"].values["axes"]
    # docs/theory.md §9: (β − b_e)/α1 = 0.2 rad/s with β = 1, b_e = 0, against |z2(0)| = 3.
    assert axes[0]["radius"] == pytest.approx(0.2, rel=1e-15)
    assert not axes[0]["inside"]
    # Closed form z2(t) = (z2(0) + β/α1) e^{α1 t} − β/α1 for z2 < 0, e = 0, at t = 5 s.
    expected = (-3 + 0.2) * np.exp(25) - 0.2
    assert report["switching-law-stability"].values["roll_z2_at_5s"] == pytest.approx(
        expected, rel=1e-12
    )


def test_document_evidence(report):
    assert report["inertia-unit"].values["ratio"] == str(units.meter**-4)
    assert report["mismatch-interval"].values["lower_minus_upper"] == pytest.approx(0.3, rel=1e-14)
    # ε/(1 + ε) at ε = −0.2, 0.2, −0.5, 0.5.
    np.testing.assert_allclose(
        report["mismatch-interval"].values["relative_torque_gain"],
        [-0.25, 0.2 / 1.2, -1.0, 0.5 / 1.5],
        rtol=1e-14,
    )
    assert report["theorem-reference"].values["missing"] == ["Theorem 1"]


s = sp.Symbol("s")
CORRECTED = {
    "observer-eigenvalues": {
        "observer_eigenvalues": (
            -gain_1 / 2 - sp.sqrt(gain_1**2 - 4 * gain_2) / 2,
            -gain_1 / 2 + sp.sqrt(gain_1**2 - 4 * gain_2) / 2,
        )
    },
    "rho-convergence": {"convergence_law": "high-gain"},
    "constant-gain-condition": {
        "constant_gain_condition": sp.And(claim_alpha_odd > 0, claim_alpha_even > claim_alpha_odd)
    },
    "lyapunov-derivative-eq14": {
        "switching_lyapunov_derivative": -alpha_odd * sp.Symbol("z_1", real=True) ** 2
        + sp.Symbol("z_1", real=True) * claim_z2
        + alpha_odd * claim_z2**2
        - switching_gain * sp.Abs(claim_z2)
        - claim_error * claim_z2
    },
    "switching-law-stability": {
        "switching_gain_law": alpha_odd + switching_gain / sp.Abs(claim_z2)
    },
    "simulation-vs-proof-gain": {"switching_gain_law": sp.Integer(8)},
    "inertia-unit": {"inertia_unit": units.kilogram * units.meter**2},
    "mismatch-interval": {"mismatch_interval": (-0.2, 0.2)},
    "theorem-reference": {"stated_results": ("Theorem 1",)},
    "vehicle-mass": {"vehicle_mass": 1.5},
    # z1 = x1ᵈ − x1 gives V̇ = z1(ẋ1ᵈ − ẋ1)
    "lyapunov-derivative-z1": {
        "first_lyapunov_derivative": claim_z1 * (claim_reference_rate - claim_angle_rate)
    },
    # the tracking law: + I_xx ẍ1ᵈ
    "control-law-feedforward": {
        "roll_law": PAPER_CLAIMS.roll_law
        + observer_model().inertia[0, 0] * sp.Symbol("xddot_1^d", real=True)
    },
    # the bound that follows from eq. 14 with |e| ≤ b, β > b: V̇ ≤ −(β − b)|z2| < 0 for z2 ≠ 0
    "inequality-after-eq14": {
        "switching_inequality": sp.Piecewise(
            (-(switching_gain - claim_proof_bound) * sp.Abs(claim_z2) / 2, sp.Ne(claim_z2, 0)),
            (sp.Integer(1), True),
        )
    },
    "undefined-bound-symbol": {"defined_symbols": ("b_{e,t_e}", "t_e")},
    "equation-references": {
        "equation_references": tuple(
            (where, {38: 15, 7: 3, 4: 3}.get(number, number), role)
            for where, number, role in PAPER_CLAIMS.equation_references
        )
    },
}

BROKEN = {
    "observer-error-dynamics": {"observer_matrix": sp.ImmutableMatrix([[-gain_1, 1], [gain_2, 0]])},
    "observer-stability": {"observer_stability_symbols": (gain_1,)},
    "rescaled-dynamics": {
        "rescaled_matrix": sp.ImmutableMatrix([[-base_gain_1, 1], [-base_gain_2, 0]]) / scale
    },
    "constant-gain-paper-values": {"simulation_alpha": (5.0, 4.0, 5.0, 8.0, 4.0, 6.0)},
}


@pytest.mark.parametrize("item_id", sorted(CORRECTED), ids=sorted(CORRECTED))
def test_failing_or_ambiguous_verdicts_flip_to_holds(item_id):
    assert EXPECTED_PAPER_VERDICTS[item_id] != "holds"
    fabricated = PAPER_CLAIMS.with_changes(**CORRECTED[item_id])
    assert audit_paper(claims=fabricated)[item_id].verdict == "holds"


@pytest.mark.parametrize("item_id", sorted(BROKEN), ids=sorted(BROKEN))
def test_holding_verdicts_flip_to_fails(item_id):
    assert EXPECTED_PAPER_VERDICTS[item_id] == "holds"
    fabricated = PAPER_CLAIMS.with_changes(**BROKEN[item_id])
    assert audit_paper(claims=fabricated)[item_id].verdict == "fails"


def test_proof_evidence(report):
    # x1ᵈ = 0.1 sin t without feed-forward: z1 = ẍ1ᵈ/((s + α1)(s + α2 − α1)), |·| at s = j for
    # α = (5, 8) is 1/(√26·√10) (hand calculation).
    feedforward = report["control-law-feedforward"].values
    assert feedforward["reference_coefficient"] == "1"
    assert feedforward["tracking_error_amplitude"] == pytest.approx(
        0.1 / np.sqrt(26.0 * 10.0), rel=1e-12
    )
    # V = ½z1², z1 = x1ᵈ − x1: claimed − derived = z1(ẋ1 − ẋ1ᵈ) − z1(ẋ1ᵈ − ẋ1)
    z1_item = report["lyapunov-derivative-z1"].values
    expected = 2 * claim_z1 * (claim_angle_rate - claim_reference_rate)
    assert z1_item["difference"] == str(sp.factor(expected))
    assert z1_item["claimed_with_virtual_control"] == "alpha_1*z_1**2"
    # eq. 14 at z2 > 0 with e = −b: V̇ = z2(b − β); the claim −2 z2 b fails for β = 2b (z2 = b
    # = 0.5, β = 1: V̇ − bound = 0.5·(0.5 − 1) + 2·0.5·0.5 = 0.25).
    branches = {item["branch"]: item for item in report["inequality-after-eq14"].values["branches"]}
    assert not branches["z2 > 0"]["holds"] and branches["z2 < 0"]["holds"]
    assert branches["z2 > 0"]["counterexample"]["margin"] == pytest.approx(0.25, rel=1e-14)
    assert report["undefined-bound-symbol"].values["undefined"] == ["b_{e,t_e}", "t_e"]
    wrong = [
        (item["cited"], item["matching"])
        for item in report["equation-references"].values["references"]
        if not item["correct"]
    ]
    assert wrong == [(4, [3]), (38, [15]), (7, [3]), (4, [3])]


def test_a_reference_to_a_missing_equation_fails():
    # a paper whose references are right, but for one to an equation (17) it does not have
    references = (("Section III", 3, "observer"), ("Section IV.C", 17, "disturbance"))
    fabricated = PAPER_CLAIMS.with_changes(equation_references=references)
    item = audit_paper(claims=fabricated)["equation-references"]
    assert item.verdict == "fails" and "no (17)" in item.evidence
    fabricated = PAPER_CLAIMS.with_changes(equation_references=references[:1])
    assert audit_paper(claims=fabricated)["equation-references"].verdict == "holds"


def test_per_axis_error_bounds_reach_the_region_and_the_reading_of_b_e():
    report = audit_paper(error_bound=(0.5, 0.25, float("nan")), settling_time=(1.0, 2.0, None))
    axes = report["switching-law-stability"].values["axes"]
    # (β − b_e)/α1 with β = 1, α1 = 5, 5, 4; no bound on yaw: no region
    assert [axes[0]["radius"], axes[1]["radius"]] == pytest.approx([0.1, 0.15], rel=1e-14)
    assert np.isnan(axes[2]["radius"]) and not axes[2]["inside"]
    assert "yaw bₑ = – rad/s², tₑ = – s" in report["undefined-bound-symbol"].evidence
    with pytest.raises(UsageError, match="settling_time"):
        audit_paper(settling_time=float("inf"))


def test_vehicle_mass_hover_speed():
    item = audit_paper(claims=PAPER_CLAIMS.with_changes(vehicle_mass=1.5))["vehicle-mass"]
    # 4 C_T ρ π R² (Ω R)² = m g  ⇒  Ω = √(m g / (4 C_T ρ π R⁴)).
    expected = np.sqrt(1.5 * 9.80665 / (4 * 0.008 * 1.225 * np.pi * 0.15**4))
    assert f"{expected:.4g}" in item.evidence


def test_per_axis_gains_and_bad_input():
    report = audit_paper(k1=(10.0, 10.0, 4.0), k2=(100.0, 100.0, 4.0))
    points = report["observer-eigenvalues"].values["points"]
    assert len(points) == 2
    # k1 = 4, k2 = 4: double pole −2 (discriminant zero); the claim gives −4 and −3.2.
    np.testing.assert_allclose(points[1]["derived"], [-2.0, -2.0], rtol=1e-12)
    with pytest.raises(UsageError, match="k1: expected finite numbers"):
        audit_paper(k1=float("nan"))
    with pytest.raises(UsageError, match="error_bound"):
        audit_paper(error_bound=-1.0)


def test_error_bound_shrinks_region():
    report = audit_paper(error_bound=0.5)
    assert report["switching-law-stability"].values["axes"][0]["radius"] == pytest.approx(
        0.1, rel=1e-14
    )


def test_report_serialisation_and_html(report):
    data = json.loads(json.dumps(report.to_dict()))
    assert [item["id"] for item in data["items"]] == list(EXPECTED_PAPER_VERDICTS)
    assert {"id", "claim", "derived", "verdict", "evidence"} <= set(data["items"][0])
    # complex poles as [re, im] pairs.
    assert data["items"][1]["values"]["points"][0]["derived"][0] == pytest.approx(
        [-5.0, -5 * np.sqrt(3)], rel=1e-14
    )
    item = AuditItem("x", "<here>", "a < b & c", "d", "holds", "<script>")
    html_text = AuditReport(items=(item,))._repr_html_()
    assert "<script>" not in html_text and "&lt;script&gt;" in html_text
    with pytest.raises(ValueError, match="verdict"):
        AuditItem("x", "", "", "", "true", "")


def test_audit_is_fast():
    start = time.perf_counter()
    audit_paper(k1=12.0, k2=90.0)
    assert time.perf_counter() - start < 5.0


SYMPY_SYNTAX = re.compile(r"\*\*|[\w)]\*[\w(]|[A-Za-z]_\d|\b(Abs|sqrt|sign|Matrix)\(|\boo\b")
"""What sympy's str form leaves in text: powers, products, k_1, Abs(…), oo."""


@pytest.mark.parametrize("claims", ["paper", "corrected"], ids=["paper", "corrected"])
def test_claims_and_evidence_read_as_formulas_not_sympy_strings(claims):
    fabricated = PAPER_CLAIMS
    if claims == "corrected":
        for changes in CORRECTED.values():
            fabricated = fabricated.with_changes(**changes)
    for item in audit_paper(claims=fabricated, error_bound=0.3).items:
        for field in ("claim", "derived", "evidence"):
            text = getattr(item, field)
            assert not SYMPY_SYNTAX.search(text), (item.id, field, text)


def test_every_item_typesets_its_formulas_from_the_claims(report):
    for item in report.items:
        assert item.claimed_latex or item.derived_latex, item.id
        for latex in (item.claimed_latex, item.derived_latex):
            assert "**" not in latex and "*" not in latex.replace(r"\ast", ""), item.id
    assert report["observer-eigenvalues"].claimed_latex == (
        r"\lambda_{1,2} = - k_{1},\ - \frac{k_{1} k_{2}}{k_{2} + 1}"
    )
    assert report["constant-gain-condition"].claimed_latex == r"\alpha_{1} > 0,\ \alpha_{2} > 0"
    assert r"\text{stable} \iff \alpha_{2} > \alpha_{1}" in (
        report["constant-gain-condition"].derived_latex
    )
    # a corrected claim prints the corrected formula: the LaTeX is not typed in
    corrected = audit_paper(
        claims=PAPER_CLAIMS.with_changes(**CORRECTED["constant-gain-condition"])
    )["constant-gain-condition"]
    assert corrected.claimed_latex == r"\alpha_{1} > 0,\ \alpha_{2} > \alpha_{1}"
    unit = audit_paper(claims=PAPER_CLAIMS.with_changes(**CORRECTED["inertia-unit"]))
    assert unit["inertia-unit"].claimed_latex.endswith(r"\text{kg}\,\text{m}^{2}")


def test_json_keeps_its_keys_and_adds_the_latex(report):
    item = report.to_dict()["items"][1]
    assert {"id", "location", "claim", "derived", "verdict", "evidence", "values"} <= set(item)
    assert item["claimed_latex"].startswith(r"\lambda_{1,2}")
    assert item["derived_latex"].startswith(r"\begin{gathered}\det(sI - A) = s^{2}")
    # the machine-readable values keep sympy's str, which sympify reads back
    difference = sp.sympify(item["values"]["polynomial_difference"])
    assert sp.simplify(difference - sp.sympify("k_2*(k_1**2 + k_1*s - k_2 - 1)/(k_2 + 1)")) == 0
