"""Symbolic layer: sympy derivations of the observer and backstepping loop, the paper audit.

Modules
-------
observer
    Error dynamics of the PI observer (paper eqs. 1–4), transfer functions, closed forms.
scaling
    The ρ-scaling laws (eq. 5, high-gain, bandwidth) and their ρ → ∞ limits.
mismatch
    The lumped disturbance estimated when Ĵ ≠ J (eq. 16).
backstepping
    z-dynamics of the composite law (eqs. 8–13), stability, Lyapunov derivative, switching law.
bridge
    The one path from these expressions to numbers (``sympy.lambdify``).
paper_claims, audit_items, audit
    The paper's claims as data, the result types, and the audit that computes each verdict.
latex
    LaTeX strings of the derived expressions for the report.
summary
    JSON-safe derivation summary and audit for a design (the ``derive``/``audit`` payloads).

Derivations are cached (``functools.lru_cache``); the first call costs about a second.
"""

from __future__ import annotations

from pidob_design.symbolic.backstepping import (
    BacksteppingDerivation,
    SwitchingLawDerivation,
    backstepping_error_dynamics,
    switching_law_dynamics,
)
from pidob_design.symbolic.mismatch import MismatchDerivation, inertia_mismatch
from pidob_design.symbolic.observer import (
    ObserverDerivation,
    TransferFunctionExpression,
    observer_error_dynamics,
)
from pidob_design.symbolic.scaling import (
    SCALING_LAWS,
    ScalingLawDerivation,
    scaling_law,
    scaling_laws,
)

__all__ = [
    "SCALING_LAWS",
    "BacksteppingDerivation",
    "MismatchDerivation",
    "ObserverDerivation",
    "ScalingLawDerivation",
    "SwitchingLawDerivation",
    "TransferFunctionExpression",
    "backstepping_error_dynamics",
    "inertia_mismatch",
    "observer_error_dynamics",
    "scaling_law",
    "scaling_laws",
    "switching_law_dynamics",
]
