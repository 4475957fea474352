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
    The paper's claims as data, the result types, and the audit that computes each verdict;
    audit_proof, audit_scaling, audit_document and audit_references hold its items by passage,
    audit_latex the LaTeX of their formulas.
latex
    LaTeX strings of the derived expressions for the report.
text
    The same expressions as one line of readable text (k₁², α₁ z₁), for terminals and prose.
summary
    JSON-safe derivation summary and audit for a design (the ``derive``/``audit`` payloads).
memo
    Derivations remembered once per process, and handed from one process to another.

Derivations are remembered (:func:`.memo.derivation`, like ``functools.lru_cache``); the first
call costs about a second. The names below load on first use, so the numeric layers, which
need only :mod:`.bridge` (numpy), never import sympy.
"""

from __future__ import annotations

from pidob_design.lazy import lazy_exports

_BACKSTEPPING = "pidob_design.symbolic.backstepping"
_OBSERVER = "pidob_design.symbolic.observer"
_SCALING = "pidob_design.symbolic.scaling"
_EXPORTS = {
    "SCALING_LAWS": _SCALING,
    "BacksteppingDerivation": _BACKSTEPPING,
    "MismatchDerivation": "pidob_design.symbolic.mismatch",
    "ObserverDerivation": _OBSERVER,
    "ScalingLawDerivation": _SCALING,
    "SwitchingLawDerivation": _BACKSTEPPING,
    "TransferFunctionExpression": _OBSERVER,
    "backstepping_error_dynamics": _BACKSTEPPING,
    "inertia_mismatch": "pidob_design.symbolic.mismatch",
    "observer_error_dynamics": _OBSERVER,
    "scaling_law": _SCALING,
    "scaling_laws": _SCALING,
    "switching_law_dynamics": _BACKSTEPPING,
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
