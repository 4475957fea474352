"""Section 3, symbolic derivation: A, the characteristic polynomial, eigenvalues, transfer
functions, ρ limits, the lumped disturbance and the backstepping loop, typeset with ziamath.

Every expression is derived by :mod:`pidob_design.symbolic` and printed by
:func:`pidob_design.symbolic.latex.derivation_latex`; the LaTeX strings are stored in
``results.json`` and typeset from there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.report.blocks import Callout, Cell, Paragraph, SectionContext, Status, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.symbolic import (
    SCALING_LAWS,
    backstepping_error_dynamics,
    observer_error_dynamics,
    scaling_laws,
    switching_law_dynamics,
)
from pidob_design.symbolic.latex import derivation_latex

__all__ = ["SECTION"]

_LAW_LABELS = {
    "linear": "Linear, L = ρ·(k₁⁰, k₂⁰) (paper eq. 5)",
    "high-gain": "High-gain, k₁ = ρk₁⁰, k₂ = ρ²k₂⁰",
    "bandwidth": "Bandwidth, k₁ = 2ω₀, k₂ = ω₀², ω₀ = ρ√k₂⁰",
}


def derive() -> None:
    """Run the derivations once in this process (they are cached and depend on no design)."""
    observer_error_dynamics()
    backstepping_error_dynamics()
    switching_law_dynamics()
    scaling_laws()
    derivation_latex()


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Run the derivations and keep their LaTeX and their text forms."""
    observer = observer_error_dynamics()
    loop = backstepping_error_dynamics()
    switching = switching_law_dynamics()
    laws = scaling_laws()
    return SectionOutcome(
        {
            "latex": dict(derivation_latex()),
            "expressions": {
                "char_poly": str(observer.characteristic_polynomial.as_expr()),
                "eigenvalues": [str(value) for value in observer.eigenvalues],
                "transfer_functions": {
                    name: str(item.expression) for name, item in observer.transfer_functions.items()
                },
                "backstepping": loop.to_dict(),
                "switching": switching.to_dict(),
            },
            "rho_limits": {law: laws[law].to_dict() for law in SCALING_LAWS},
        }
    )


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Typeset the derivation in the order of the paper."""
    data = results["derivation"]
    latex = data["latex"]
    eq = context.equation

    error_dynamics = Subsection(
        "Error dynamics",
        (
            Paragraph(
                "Subtracting the observer (3) from the plant (1) with Ĵ = J, and differentiating "
                "η = ω − ω̂ and e = d − d̂, gives the linear error dynamics; A and B come out "
                "of the Jacobian of the derived right-hand side, in the paper's block form:"
            ),
            eq(latex["error_dynamics_block"], "(4)"),
            Paragraph("With L₁ = diag(k₁) and L₂ = diag(k₂) the 6 × 6 matrix is"),
            eq(latex["error_dynamics_full"]),
            Paragraph("so it splits into three identical 2 × 2 systems, one per axis:"),
            eq(latex["error_dynamics_axis"]),
        ),
        anchor="sec-derivation-error",
    )
    eigen = Subsection(
        "Characteristic polynomial and eigenvalues",
        (
            eq(latex["char_poly"]),
            eq(latex["eigenvalues"]),
            eq(latex["natural_frequency"] + r",\qquad " + latex["damping_ratio"]),
            Callout(
                "The paper states that the eigenvalues of A are −k₁ and −k₁k₂/(k₂ + 1). The "
                "characteristic polynomial above has different roots.",
                "note",
            ),
        ),
        anchor="sec-derivation-eigen",
    )
    transfer = Subsection(
        "Transfer functions per axis",
        (
            eq(latex["tf_d_to_dhat"]),
            eq(latex["tf_d_to_e"]),
            eq(latex["tf_zeta_to_e"]),
            eq(latex["tf_noise_to_dhat"]),
            Paragraph("Their figures of merit in closed form: the −3 dB bandwidth of d → d̂,"),
            eq(latex["bandwidth"]),
            Paragraph("the peak of the rate-noise gain, and the steady error for d = a·t:"),
            eq(latex["noise_peak"]),
            eq(latex["ramp_steady_error"]),
        ),
        anchor="sec-derivation-tf",
    )
    law_rows = []
    for law in SCALING_LAWS:
        limits = data["rho_limits"][law]
        converges = limits["converges"]
        law_rows.append(
            (
                Cell(_LAW_LABELS[law]),
                Cell(
                    Status("estimates converge", "pass")
                    if converges
                    else Status("does not converge", "fail")
                ),
            )
        )
    rho = Subsection(
        "ρ-scaling laws and their limits as ρ → ∞",
        (
            Paragraph(
                "Substituting each law into the eigenvalues and the ramp error and taking the "
                "limit ρ → ∞ (sympy.limit):"
            ),
            *(eq(latex[f"rho_limits_{law}"]) for law in SCALING_LAWS),
            context.table(
                "Do the estimates converge as ρ → ∞? (both eigenvalues → −∞ and the ramp error "
                "→ 0, derived).",
                ("Scaling law", "Limit"),
                law_rows,
                widths=("70%", "30%"),
                compact=True,
            ),
            Paragraph(
                "Under the paper's linear law one eigenvalue stays near −k₂⁰/k₁⁰ and the ramp "
                "error stays at a·k₁⁰/k₂⁰: raising ρ does not make the estimate converge, "
                "contrary to the argument drawn from eq. 5."
            ),
        ),
        anchor="sec-derivation-rho",
    )
    mismatch = Subsection(
        "Model mismatch: the lumped disturbance",
        (
            Paragraph(
                "With Ĵ ≠ J the same error dynamics hold for a lumped disturbance, which is what "
                "the observer actually estimates (roll axis shown):"
            ),
            eq(latex["lumped_disturbance"]),
            Paragraph(
                "It contains the control torque τ, so its rate ζ includes τ̇: with mismatch there "
                "is no a-priori bound b_ζ independent of the controller."
            ),
        ),
        anchor="sec-derivation-mismatch",
    )
    loop = Subsection(
        "Backstepping loop (eqs. 8–13)",
        (
            Paragraph(
                "Substituting the composite law (11)–(13) into the plant and differentiating the "
                "tracking errors gives, at a set-point, per axis:"
            ),
            eq(latex["backstepping_z1_rate"]),
            eq(latex["backstepping_z2_rate"]),
            eq(
                r"\det(sI - A_z) = "
                + latex["backstepping_char_poly"]
                + r",\qquad "
                + latex["backstepping_eigenvalues"]
            ),
            Paragraph(Markup("The loop is stable if and only if (Routh):")),
            eq(latex["backstepping_stability_condition"]),
            Paragraph("For V = ½(z₁² + z₂²) the Lyapunov derivative is"),
            eq(latex["backstepping_lyapunov_derivative"]),
            Paragraph("and the estimation error reaches the attitude error through"),
            eq(latex["backstepping_error_to_z1"]),
            eq(latex["backstepping_error_to_z1_l1_norm"]),
        ),
        anchor="sec-derivation-backstepping",
    )
    switching = Subsection(
        "Switching law α₂ = β/|z₂| (section IV.B)",
        (
            Paragraph("With the proof's state-dependent gain the z₂-dynamics become"),
            eq(latex["backstepping_switching_z2_rate"]),
            eq(latex["backstepping_switching_lyapunov_derivative"]),
            Paragraph(
                "The term +α₁z₂ is destabilising: |z₂| decreases for every |e| ≤ b_e only inside"
            ),
            eq(latex["backstepping_switching_attraction"]),
            Paragraph(
                "so the switching law is only locally stable, and diverges from initial "
                "states outside this region."
            ),
        ),
        anchor="sec-derivation-switching",
    )
    return SectionContext(
        key="derivation",
        title="Symbolic derivation",
        lead="Everything below is derived by sympy from the model equations (1) and (3); no "
        "matrix or formula is typed in.",
        blocks=(error_dynamics, eigen, transfer, rho, mismatch, loop, switching),
    )


SECTION = Section(
    key="derivation",
    title="Symbolic derivation",
    compute=compute,
    render=render,
    stage="symbolic derivation",
    shared=derive,
)
