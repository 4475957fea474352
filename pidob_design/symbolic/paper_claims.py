"""What the paper claims, as data for the audit (:mod:`.audit`).

These are typed from the paper, because they are the paper's words; everything they are
checked against is derived. A copy with one claim corrected (:meth:`PaperClaims.with_changes`)
is a fabricated "paper" whose audit item must turn to ``"holds"``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import sympy as sp
from sympy.physics import units

from pidob_design.symbolic.backstepping import switching_gain
from pidob_design.symbolic.observer import gain_1, gain_2, observer_model
from pidob_design.symbolic.scaling import base_gain_1, base_gain_2, scale

__all__ = [
    "PAPER_CLAIMS",
    "PaperClaims",
    "claim_alpha_even",
    "claim_alpha_odd",
    "claim_angle_rate",
    "claim_error",
    "claim_proof_bound",
    "claim_reference_rate",
    "claim_time",
    "claim_z1",
    "claim_z2",
]

claim_z2 = sp.Symbol("z_2", real=True)
"""z2 in claims (the same symbol as the derivation's)."""
claim_error = sp.Symbol("e_x", real=True)
"""e_x in claims."""
claim_alpha_odd = sp.Symbol("alpha_1", real=True)
"""α1 without a sign assumption, for conditions stated as claims."""
claim_alpha_even = sp.Symbol("alpha_2", real=True)
"""α2 without a sign assumption, for conditions stated as claims."""
claim_z1 = sp.Symbol("z_1", real=True)
"""z1 = x1ᵈ − x1 in claims."""
claim_angle_rate = sp.Symbol("xdot_1", real=True)
"""ẋ1 (the measured roll rate) in claims."""
claim_reference_rate = sp.Symbol("xdot_1^d", real=True)
"""ẋ1ᵈ in claims (the same symbol as the derivation's)."""
claim_proof_bound = sp.Symbol("b_{e,t_e}", positive=True)
"""The paper's b_{e,t_e} of section IV.B, which it never defines."""
claim_time = sp.Symbol("t", real=True)
"""Time in the typed equations."""


def _paper_equations() -> tuple[tuple[int, sp.Eq | None], ...]:
    """The paper's numbered equations 1–16; those its text cites are typed as equations.

    Derivatives are written as ``Derivative(f(t), t)`` so that an equation's role (plant,
    observer, error dynamics …) can be read from what its left-hand side differentiates.
    """
    model = observer_model()

    def rates(prefix: str) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(
            [sp.Function(f"{prefix}_{axis}")(claim_time).diff(claim_time) for axis in "xyz"]
        )

    phi, theta = sp.symbols("phi theta", real=True)
    estimation = (sp.symbols("eta_x:z", real=True), sp.symbols("e_x:z", real=True))
    typed = {
        1: sp.Eq(rates("omega"), model.plant_rate),
        3: sp.Eq(
            sp.ImmutableMatrix([*rates("omegahat"), *rates("dhat")]),
            sp.ImmutableMatrix([*model.observer_rate, *model.estimate_rate]),
        ),
        4: sp.Eq(
            sp.ImmutableMatrix([*rates("eta"), *rates("e")]),
            sp.ImmutableMatrix(
                [
                    -gain_1 * eta + error
                    for eta, error in zip(estimation[0], estimation[1], strict=True)
                ]
                + [
                    -gain_2 * eta + zeta
                    for eta, zeta in zip(estimation[0], model.disturbance_rate, strict=True)
                ]
            ),
        ),
        7: sp.Eq(sp.ImmutableMatrix(sp.symbols("u_1:4", real=True)), model.torque),
        15: sp.Eq(
            model.disturbance,
            sp.ImmutableMatrix(
                [
                    sp.Rational(1, 2)
                    + sp.sin(phi + theta)
                    + sp.Rational(1, 5) * sp.sin(claim_time),
                    sp.Rational(1, 2)
                    + sp.sin((phi + theta) / 2)
                    + sp.Rational(1, 5) * sp.sin(2 * claim_time),
                    sp.Rational(1, 4),
                ]
            ),
        ),
    }
    return tuple((number, typed.get(number)) for number in range(1, 17))


@dataclass(frozen=True)
class PaperClaims:
    """What the paper states, as data the audit can check (typed from the paper, not derived).

    Attributes
    ----------
    observer_matrix, observer_input : ImmutableMatrix
        Per-axis A and B of eq. 4 in k1, k2.
    observer_eigenvalues : tuple of sympy.Expr
        The eigenvalues stated after eq. 4.
    observer_stability_symbols : tuple of sympy.Symbol
        Symbols the paper requires to be positive for A to be stable (k1, k2).
    rescaled_matrix, rescaled_input : ImmutableMatrix
        Right-hand side of eq. 5 in ρ, k1⁰, k2⁰.
    convergence_law : str
        The scaling law under which the paper claims convergence as ρ → ∞ ("linear", eq. 5).
    constant_gain_condition : sympy.Expr
        Condition on (α1, α2) the paper gives for the law of eq. 8, in
        :data:`claim_alpha_odd` and :data:`claim_alpha_even`.
    simulation_alpha : tuple of float
        α1 … α6 of section IV.C.
    switching_gain_law : sympy.Expr
        α2 in the proof of section IV.B, in z_2 and β.
    switching_lyapunov_derivative : sympy.Expr
        V̇ of eq. 14 (for z2 ≠ 0), in z_2, β and e_x.
    inertia_unit : sympy.Expr
        The unit of Table I.
    mismatch_interval : tuple of float
        The interval of ε in eq. 16, as printed.
    referenced_results, stated_results : tuple of str
        Results the paper cites ("Theorem 1") and results it states.
    vehicle_mass : float or None
        Vehicle mass in kg given by the paper.
    roll_virtual_control : sympy.Expr
        x2ᵈ of section IV.A in :data:`claim_z1`, α1 and :data:`claim_reference_rate`.
    roll_law : sympy.Expr
        u1 of eq. 8 in z1, z2, α1, α2, the inertias, ω_y, ω_z (x4, x6) and d_x.
    first_lyapunov_derivative : sympy.Expr
        V̇(z1) of section IV.A for V = ½z1², in z1, :data:`claim_angle_rate` and ẋ1ᵈ.
    first_lyapunov_result : sympy.Expr
        What section IV.A says V̇(z1) becomes with the virtual control (−α1 z1²).
    switching_inequality : sympy.Expr
        The bound after eq. 14, V̇ < {−2 z2 b_{e,t_e} for z2 > 0; 0 for z2 ≤ 0} (Piecewise).
    proof_symbols, defined_symbols : tuple of str
        Symbols the proof of section IV.B uses, and those the paper defines.
    equations : tuple of (int, sympy.Eq or None)
        The numbered equations, typed where the text cites them.
    equation_references : tuple of (str, int, str)
        (where, cited number, what it is cited as) for each reference to a numbered equation.
    """

    observer_matrix: sp.ImmutableMatrix
    observer_input: sp.ImmutableMatrix
    observer_eigenvalues: tuple[sp.Expr, sp.Expr]
    observer_stability_symbols: tuple[sp.Symbol, ...]
    rescaled_matrix: sp.ImmutableMatrix
    rescaled_input: sp.ImmutableMatrix
    convergence_law: str
    constant_gain_condition: sp.Expr
    simulation_alpha: tuple[float, float, float, float, float, float]
    switching_gain_law: sp.Expr
    switching_lyapunov_derivative: sp.Expr
    inertia_unit: sp.Expr
    mismatch_interval: tuple[float, float]
    referenced_results: tuple[str, ...] = ()
    stated_results: tuple[str, ...] = ()
    vehicle_mass: float | None = None
    roll_virtual_control: sp.Expr = sp.S.Zero
    roll_law: sp.Expr = sp.S.Zero
    first_lyapunov_derivative: sp.Expr = sp.S.Zero
    first_lyapunov_result: sp.Expr = sp.S.Zero
    switching_inequality: sp.Expr = sp.S.Zero
    proof_symbols: tuple[str, ...] = ()
    defined_symbols: tuple[str, ...] = ()
    equations: tuple[tuple[int, sp.Eq | None], ...] = ()
    equation_references: tuple[tuple[str, int, str], ...] = ()

    def with_changes(self, **changes: Any) -> PaperClaims:
        """Return a copy with some claims replaced (a fabricated "paper" for tests)."""
        return replace(self, **changes)


PAPER_CLAIMS = PaperClaims(
    observer_matrix=sp.ImmutableMatrix([[-gain_1, 1], [-gain_2, 0]]),
    observer_input=sp.ImmutableMatrix([[0], [1]]),
    observer_eigenvalues=(-gain_1, -gain_1 * gain_2 / (gain_2 + 1)),
    observer_stability_symbols=(gain_1, gain_2),
    rescaled_matrix=sp.ImmutableMatrix([[-base_gain_1, 1 / scale], [-base_gain_2, 0]]),
    rescaled_input=sp.ImmutableMatrix([[0], [1 / scale]]),
    convergence_law="linear",
    constant_gain_condition=sp.And(claim_alpha_odd > 0, claim_alpha_even > 0),
    simulation_alpha=(5.0, 8.0, 5.0, 8.0, 4.0, 6.0),
    switching_gain_law=switching_gain / sp.Abs(claim_z2),
    switching_lyapunov_derivative=claim_z2 * (-switching_gain * sp.sign(claim_z2) - claim_error),
    inertia_unit=units.kilogram / units.meter**2,
    mismatch_interval=(0.5, 0.2),
    referenced_results=("Theorem 1",),
    stated_results=(),
    vehicle_mass=None,
    roll_virtual_control=claim_alpha_odd * claim_z1 + claim_reference_rate,
    roll_law=(
        (observer_model().inertia[2, 2] - observer_model().inertia[1, 1])
        * observer_model().omega[1]
        * observer_model().omega[2]
        + observer_model().inertia[0, 0]
        * (
            claim_alpha_even * claim_z2
            - claim_alpha_odd**2 * claim_z1
            - observer_model().disturbance[0]
        )
    ),
    first_lyapunov_derivative=claim_z1 * (claim_angle_rate - claim_reference_rate),
    first_lyapunov_result=-claim_alpha_odd * claim_z1**2,
    switching_inequality=sp.Piecewise(
        (-2 * claim_z2 * claim_proof_bound, claim_z2 > 0), (sp.S.Zero, True)
    ),
    proof_symbols=("b_{e,t_e}", "t_e"),
    defined_symbols=(),
    equations=_paper_equations(),
    equation_references=(
        ('Section III, after eq. (5): "the system (1)"', 1, "plant"),
        ('Section III, after eq. (5): "the PI observer (3)"', 3, "observer"),
        ('Section IV.B: "the PI disturbance observer (4)"', 4, "observer"),
        ('Section IV.C: "From (38) it can be seen that d is time varying"', 38, "disturbance"),
        ('Section IV.C: "the parameters in observer (7)"', 7, "observer"),
        ('Section IV.C: "the noised parameters for the PI observer (4)"', 4, "observer"),
    ),
)
"""The claims of "A Disturbance Observer Based Attitude Controller for Quadrotor Helicopters"."""
