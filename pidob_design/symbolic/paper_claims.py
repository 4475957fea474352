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
from pidob_design.symbolic.observer import gain_1, gain_2
from pidob_design.symbolic.scaling import base_gain_1, base_gain_2, scale

__all__ = [
    "PAPER_CLAIMS",
    "PaperClaims",
    "claim_alpha_even",
    "claim_alpha_odd",
    "claim_error",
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
)
"""The claims of "A Disturbance Observer Based Attitude Controller for Quadrotor Helicopters"."""
