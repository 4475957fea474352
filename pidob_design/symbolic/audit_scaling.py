"""Audit items of the ρ-scaling argument (paper eq. 5): the rescaled error dynamics, and the
claim that the estimates converge as ρ → ∞ (docs/theory.md §6).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from pidob_design.design.laws import check_scaling_law
from pidob_design.display import format_number
from pidob_design.symbolic import bridge
from pidob_design.symbolic.audit_items import AuditItem
from pidob_design.symbolic.audit_latex import stacked_latex, state_space_latex
from pidob_design.symbolic.latex import matrix_latex, rho_limits_latex
from pidob_design.symbolic.paper_claims import PaperClaims
from pidob_design.symbolic.scaling import (
    base_gain_1,
    base_gain_2,
    paper_rescaled_dynamics,
    scaling_law,
)
from pidob_design.symbolic.text import formula_text

__all__ = ["scaling_items"]

_RESCALED_RATE = r"\frac{1}{\rho}\begin{bmatrix}\dot{\eta} \\ \dot{e}\end{bmatrix}"
"""Left-hand side of paper eq. 5."""


def _number(value: complex | float) -> str:
    return format_number(value, plain=True)


def _numbers(values: Sequence[complex | float]) -> str:
    return ", ".join(_number(value) for value in values)


def scaling_items(claims: PaperClaims, k1: float, k2: float) -> list[AuditItem]:
    """``rescaled-dynamics`` (eq. 5) and ``rho-convergence`` at base gains k1⁰, k2⁰ (1/s, 1/s²)."""
    rescaled = paper_rescaled_dynamics()
    matrix_difference = sp.simplify(claims.rescaled_matrix - rescaled.A_over_rho)
    input_difference = sp.simplify(claims.rescaled_input - rescaled.B_over_rho)
    same = matrix_difference.is_zero_matrix and input_difference.is_zero_matrix
    items = [
        AuditItem(
            id="rescaled-dynamics",
            location="Section III, eq. (5)",
            claim="(1/ρ) ẋ = [[−ρ₁⁰, I/ρ], [−ρ₂⁰, 0]] x + [0; I/ρ] ζ for L = ρ(ρ₁⁰, ρ₂⁰)",
            derived=f"A/ρ = {formula_text(rescaled.A_over_rho)}, "
            f"B/ρ = {formula_text(rescaled.B_over_rho)}",
            verdict="holds" if same else "fails",
            evidence=f"claimed − derived = {formula_text(matrix_difference)}, "
            f"{formula_text(input_difference)}; but lim A/ρ = "
            f"{formula_text(rescaled.A_limit)} has eigenvalues "
            f"{formula_text(list(rescaled.A_limit_eigenvalues))}: a zero (slow) mode remains",
            values={"limit_eigenvalues": [str(v) for v in rescaled.A_limit_eigenvalues]},
            claimed_latex=state_space_latex(
                claims.rescaled_matrix, claims.rescaled_input, rate=_RESCALED_RATE
            ),
            derived_latex=stacked_latex(
                (
                    state_space_latex(
                        rescaled.A_over_rho, rescaled.B_over_rho, rate=_RESCALED_RATE
                    ),
                    r"\lim_{\rho \to \infty} \frac{A}{\rho} = "
                    + matrix_latex(rescaled.A_limit)
                    + r",\ \lambda = "
                    + r",\ ".join(sp.latex(v) for v in rescaled.A_limit_eigenvalues),
                )
            ),
        )
    ]
    check_scaling_law(claims.convergence_law, "convergence_law")
    law = scaling_law(claims.convergence_law)
    at_base = {base_gain_1: k1, base_gain_2: k2}
    rho_values = np.array([1.0, 1e2, 1e4, 1e6])
    scaled_k1, scaled_k2 = bridge.scaled_gains(claims.convergence_law, rho_values, k1, k2)
    slow = bridge.observer_poles(scaled_k1, scaled_k2)
    slowest = slow[np.arange(len(rho_values)), np.argmax(slow.real, axis=-1)]
    ramp = bridge.observer_ramp_error(scaled_k1, scaled_k2)
    bandwidth = bridge.observer_bandwidth(scaled_k1, scaled_k2)
    limits = [sp.N(v.subs(at_base)) for v in law.limits]
    ramp_limit = sp.N(law.ramp_steady_error_limit.subs(at_base).subs(sp.Symbol("a", real=True), 1))
    items.append(
        AuditItem(
            id="rho-convergence",
            location="Section III, after eq. (5)",
            claim=f"under the {law.law} law (k₁, k₂) = ({formula_text(law.gains[0])}, "
            f"{formula_text(law.gains[1])}) the estimates converge (η → 0, e → 0) as ρ → ∞",
            derived=f"eigenvalue limits {formula_text(list(law.limits))}, ramp error limit "
            f"{formula_text(law.ramp_steady_error_limit)}, bandwidth limit "
            f"{formula_text(law.bandwidth_limit)}",
            verdict="holds" if law.converges else "fails",
            evidence=f"for k₁⁰ = {_number(k1)}, k₂⁰ = {_number(k2)} at ρ = "
            f"{_numbers(rho_values)}: slowest pole {_numbers(slowest)} rad/s "
            f"(limit {_numbers([complex(v) for v in limits if v.is_finite] or [np.inf])}), "
            f"ramp error per unit slope {_numbers(ramp)} s (limit {_number(float(ramp_limit))}), "
            f"d→d̂ bandwidth {_numbers(bandwidth)} rad/s",
            values={
                "rho": rho_values,
                "slowest_pole": slowest,
                "ramp_error_per_slope": ramp,
                "bandwidth": bandwidth,
                "converges": law.converges,
            },
            claimed_latex=rf"k_1 = {sp.latex(law.gains[0])},\ k_2 = {sp.latex(law.gains[1])}"
            r" \Rightarrow \lim_{\rho \to \infty} (\eta, e) = 0",
            derived_latex=rho_limits_latex(law.law),
        )
    )
    return items
