"""The lumped disturbance that the observer estimates when Ĵ ≠ J (docs/theory.md §10, paper eq. 16).

With a model inertia Ĵ ≠ J the rigid-body terms of the plant (eq. 1) and the observer (eq. 3)
no longer cancel in η̇. Whatever is left enters η̇ exactly where d does, so the observer
estimates the lumped disturbance

    d_lumped = d + [Ĵ⁻¹(ω × Ĵω) − J⁻¹(ω × Jω)] + (J⁻¹ − Ĵ⁻¹) τ,

derived here from the residual of :func:`.observer.observer_error_dynamics`, and the error
e = d_lumped − d̂ obeys the same matrices A, B driven by ζ_lumped = ḋ_lumped, which contains
the derivative τ̇ of the control torque.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from pidob_design.symbolic.memo import derivation
from pidob_design.symbolic.observer import (
    AXIS_LABELS,
    observer_error_dynamics,
    observer_model,
    rational_cancel,
    time_derivative,
)

__all__ = [
    "MismatchDerivation",
    "inertia_mismatch",
    "paper_torque_gain",
    "relative_inertia_errors",
]


@dataclass(frozen=True)
class MismatchDerivation:
    """The lumped disturbance under inertia mismatch and its time derivative.

    Attributes
    ----------
    lumped_disturbance : ImmutableMatrix
        d_lumped(ω, τ, d) in rad/s², 3×1.
    gyroscopic_error : ImmutableMatrix
        The τ-free model error Ĵ⁻¹(ω × Ĵω) − J⁻¹(ω × Jω).
    torque_gain : ImmutableMatrix
        ∂d_lumped/∂τ = J⁻¹ − Ĵ⁻¹, 3×3 diagonal, in 1/(kg·m²).
    nominal_lumped_disturbance : ImmutableMatrix
        d_lumped with Ĵ = J: equal to d.
    torque_rate : ImmutableMatrix
        Symbols τ̇ = (τ̇_x, τ̇_y, τ̇_z) in N·m/s.
    lumped_disturbance_rate : ImmutableMatrix
        ζ_lumped = ḋ_lumped, with ω̇ from eq. 1 and ḋ = ζ.
    torque_rate_gain : ImmutableMatrix
        ∂ζ_lumped/∂τ̇ = J⁻¹ − Ĵ⁻¹: the torque derivative drives the estimation error.
    lumped_residual : ImmutableMatrix
        (η̇, ė) − (A x + B ζ_lumped) with e = d_lumped − d̂: zero, so A and B are unchanged.
    relative_error : ImmutableMatrix
        Symbols ε = (ε_1, ε_2, ε_3) of paper eq. 16, Ĵ = J(I + diag ε).
    paper_torque_gain : ImmutableMatrix
        J⁻¹ − Ĵ⁻¹ under eq. 16: diag(ε_i / (I_ii (1 + ε_i))).
    paper_lumped_disturbance : ImmutableMatrix
        d_lumped under eq. 16.
    """

    lumped_disturbance: sp.ImmutableMatrix
    gyroscopic_error: sp.ImmutableMatrix
    torque_gain: sp.ImmutableMatrix
    nominal_lumped_disturbance: sp.ImmutableMatrix
    torque_rate: sp.ImmutableMatrix
    lumped_disturbance_rate: sp.ImmutableMatrix
    torque_rate_gain: sp.ImmutableMatrix
    lumped_residual: sp.ImmutableMatrix
    relative_error: sp.ImmutableMatrix
    paper_torque_gain: sp.ImmutableMatrix
    paper_lumped_disturbance: sp.ImmutableMatrix

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with the expressions as strings."""
        return {
            "lumped_disturbance": [str(v) for v in self.lumped_disturbance],
            "gyroscopic_error": [str(v) for v in self.gyroscopic_error],
            "torque_gain": [str(self.torque_gain[i, i]) for i in range(3)],
            "lumped_disturbance_rate": [str(v) for v in self.lumped_disturbance_rate],
            "torque_rate_gain": [str(self.torque_rate_gain[i, i]) for i in range(3)],
            "paper_torque_gain": [str(self.paper_torque_gain[i, i]) for i in range(3)],
        }


@dataclass(frozen=True)
class _LumpedTerms:
    lumped: sp.ImmutableMatrix
    gyroscopic: sp.ImmutableMatrix
    torque_gain: sp.ImmutableMatrix


@derivation(maxsize=1)
def _lumped_terms() -> _LumpedTerms:
    """d_lumped, its gyroscopic error and ∂d_lumped/∂τ from the observer's mismatch residual."""
    model = observer_model()
    observer = observer_error_dynamics()
    residual = observer.mismatch_residual[:3, 0]
    if any(v != 0 for v in observer.mismatch_residual[3:, 0]):  # pragma: no cover
        raise ArithmeticError("mismatch entered ė, expected only η̇")
    torque_free = {tau: 0 for tau in model.torque}
    gyroscopic = sp.ImmutableMatrix(sp.Matrix(residual).subs(torque_free).applyfunc(sp.factor))
    torque_gain = rational_cancel(sp.Matrix(residual).jacobian(model.torque)).applyfunc(sp.factor)
    lumped = sp.ImmutableMatrix(model.disturbance + gyroscopic + torque_gain * model.torque)
    if not rational_cancel(lumped - model.disturbance - sp.Matrix(residual)).is_zero_matrix:
        raise ArithmeticError("residual is not affine in τ")  # pragma: no cover
    return _LumpedTerms(lumped=lumped, gyroscopic=gyroscopic, torque_gain=torque_gain)


def relative_inertia_errors() -> sp.ImmutableMatrix:
    """Symbols ε = (ε_1, ε_2, ε_3) of paper eq. 16, Ĵ = J(I + diag ε)."""
    return sp.ImmutableMatrix([sp.Symbol(f"epsilon_{i + 1}", real=True) for i in range(3)])


def _paper_substitution() -> dict[sp.Symbol, sp.Expr]:
    model = observer_model()
    relative = relative_inertia_errors()
    return {model.inertia_model[i, i]: model.inertia[i, i] * (1 + relative[i]) for i in range(3)}


@derivation(maxsize=1)
def paper_torque_gain() -> sp.ImmutableMatrix:
    """J⁻¹ − Ĵ⁻¹ under eq. 16, diag(ε_i / (I_ii (1 + ε_i))), without the full derivation."""
    torque_gain = _lumped_terms().torque_gain
    return rational_cancel(torque_gain.subs(_paper_substitution())).applyfunc(sp.factor)


@derivation(maxsize=1)
def inertia_mismatch() -> MismatchDerivation:
    """Derive the lumped disturbance, its derivative and the eq. 16 special case.

    Examples
    --------
    >>> inertia_mismatch().nominal_lumped_disturbance.T
    Matrix([[d_x, d_y, d_z]])
    """
    model = observer_model()
    observer = observer_error_dynamics()
    terms = _lumped_terms()
    lumped, gyroscopic, torque_gain = terms.lumped, terms.gyroscopic, terms.torque_gain
    nominal = {hat: true for hat, true in zip(model.inertia_model, model.inertia, strict=True)}
    nominal_lumped = rational_cancel(lumped.subs(nominal))

    torque_rate = sp.ImmutableMatrix(
        [sp.Symbol(f"taudot_{axis}", real=True) for axis in AXIS_LABELS]
    )
    rates = {
        **dict(zip(model.omega, model.plant_rate, strict=True)),
        **dict(zip(model.torque, torque_rate, strict=True)),
        **dict(zip(model.disturbance, model.disturbance_rate, strict=True)),  # eq. 2
    }
    lumped_rate = rational_cancel(time_derivative(lumped, rates))
    torque_rate_gain = rational_cancel(lumped_rate.jacobian(torque_rate)).applyfunc(sp.factor)

    # With e = d_lumped − d̂ the error dynamics keep A and B and take ζ_lumped as input:
    # checked against η̇ = ω̇ − ω̂̇ and ė = ḋ_lumped − d̂̇ recomputed from eqs. 1 and 3.
    eta = sp.Matrix(observer.state[:3, 0])
    noiseless = {n: 0 for n in model.noise}
    in_state = {
        **noiseless,
        **dict(zip(model.omega_hat, sp.Matrix(model.omega) - eta, strict=True)),
    }
    eta_rate = (sp.Matrix(model.plant_rate) - sp.Matrix(model.observer_rate)).subs(in_state)
    error_rate = sp.Matrix(lumped_rate) - sp.Matrix(model.estimate_rate).subs(in_state)
    lumped_state = sp.Matrix.vstack(eta, sp.Matrix(lumped) - sp.Matrix(model.disturbance_hat))
    lumped_residual = sp.ImmutableMatrix(
        rational_cancel(
            sp.Matrix.vstack(eta_rate, error_rate)
            - observer.A_general * lumped_state
            - observer.B * sp.Matrix(lumped_rate)
        )
    )
    if lumped_residual != sp.zeros(6, 1):  # pragma: no cover - a derivation bug
        raise ArithmeticError(f"lumped error dynamics differ from (A, B): {lumped_residual}")

    paper = _paper_substitution()
    return MismatchDerivation(
        lumped_disturbance=lumped,
        gyroscopic_error=gyroscopic,
        torque_gain=torque_gain,
        nominal_lumped_disturbance=nominal_lumped,
        torque_rate=torque_rate,
        lumped_disturbance_rate=lumped_rate,
        torque_rate_gain=torque_rate_gain,
        lumped_residual=lumped_residual,
        relative_error=relative_inertia_errors(),
        paper_torque_gain=paper_torque_gain(),
        paper_lumped_disturbance=sp.ImmutableMatrix(
            model.disturbance
            + gyroscopic.subs(paper).applyfunc(sp.factor)
            + paper_torque_gain() * model.torque
        ),
    )
