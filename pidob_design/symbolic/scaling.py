"""ρ-scaling laws of the observer gains and their limits as ρ → ∞ (paper eq. 5, docs/theory.md §6).

Three laws map a base design (k1⁰, k2⁰) and a scale ρ > 0 to gains (k1, k2):

- ``linear`` (paper eq. 5): k1 = ρ k1⁰, k2 = ρ k2⁰;
- ``high-gain``: k1 = ρ k1⁰, k2 = ρ² k2⁰;
- ``bandwidth`` (Gao, ACC 2003): ω_o = ρ √k2⁰, k1 = 2 ω_o, k2 = ω_o² (k1⁰ is not used).

For each law the eigenvalues, damping ratio, ramp error and −3 dB bandwidth of the derived
observer (:mod:`.observer`) are rewritten in ρ and their limits taken with ``sympy.limit``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import sympy as sp

from pidob_design.design.laws import check_scaling_law
from pidob_design.design.schema import SCALING_LAWS as _DESIGN_SCALING_LAWS
from pidob_design.serialisation import Serialisable
from pidob_design.symbolic.memo import derivation
from pidob_design.symbolic.observer import gain_1, gain_2, observer_error_dynamics
from pidob_design.symbolic.serialise import expression_text

__all__ = [
    "SCALING_LAWS",
    "RescaledDynamics",
    "ScalingLawDerivation",
    "base_gain_1",
    "base_gain_2",
    "paper_rescaled_dynamics",
    "scale",
    "scaling_law",
    "scaling_law_gains",
    "scaling_laws",
]

SCALING_LAWS: tuple[str, ...] = _DESIGN_SCALING_LAWS

scale = sp.Symbol("rho", positive=True)
"""The scaling factor ρ, dimensionless."""
base_gain_1 = sp.Symbol("k_1^0", positive=True)
"""Base proportional gain k1⁰ in 1/s."""
base_gain_2 = sp.Symbol("k_2^0", positive=True)
"""Base integral gain k2⁰ in 1/s²."""


def scaling_law_gains(law: str) -> tuple[sp.Expr, sp.Expr]:
    """Return (k1(ρ), k2(ρ)) of ``law`` in terms of ρ, k1⁰ and k2⁰.

    Raises
    ------
    UsageError
        If ``law`` is not one of :data:`SCALING_LAWS` (also a ``ValueError``).
    """
    rho, k1_base, k2_base = scale, base_gain_1, base_gain_2
    if law == "linear":
        return rho * k1_base, rho * k2_base
    if law == "high-gain":
        return rho * k1_base, rho**2 * k2_base
    if law == "bandwidth":
        observer_bandwidth = rho * sp.sqrt(k2_base)
        return 2 * observer_bandwidth, observer_bandwidth**2
    check_scaling_law(law)
    raise AssertionError(law)  # pragma: no cover - the three laws are handled above


@dataclass(frozen=True)
class ScalingLawDerivation:
    """One ρ-scaling law and the limits of the observer properties as ρ → ∞.

    Attributes
    ----------
    law : str
        ``"linear"``, ``"high-gain"`` or ``"bandwidth"``.
    gains : tuple of sympy.Expr
        (k1(ρ), k2(ρ)).
    A_axis : ImmutableMatrix
        Per-axis error matrix with the scaled gains.
    eigenvalues : tuple of sympy.Expr
        Scaled eigenvalues, same order as :attr:`ObserverDerivation.eigenvalues`.
    growth_rates : tuple of sympy.Expr
        lim λ_i / ρ as ρ → ∞; nonzero means λ_i grows in proportion to ρ.
    limits : tuple of sympy.Expr
        lim λ_i as ρ → ∞: ``-oo`` when the growth rate is nonzero (the growth rates are roots of
        s² + c1 s + c0 with c1, c0 ≥ 0, so their real parts are negative), else the finite limit.
    damping_ratio, damping_ratio_limit : sympy.Expr
        ζ(ρ) and its limit.
    ramp_steady_error, ramp_steady_error_limit : sympy.Expr
        a k1/k2 in ρ (final-value theorem) and its limit.
    bandwidth, bandwidth_growth_rate, bandwidth_limit : sympy.Expr
        −3 dB bandwidth of d → d̂ in ρ, lim bandwidth/ρ and lim bandwidth (``oo`` when the
        growth rate is nonzero).
    """

    law: str
    gains: tuple[sp.Expr, sp.Expr]
    A_axis: sp.ImmutableMatrix
    eigenvalues: tuple[sp.Expr, sp.Expr]
    growth_rates: tuple[sp.Expr, sp.Expr]
    limits: tuple[sp.Expr, sp.Expr]
    damping_ratio: sp.Expr
    damping_ratio_limit: sp.Expr
    ramp_steady_error: sp.Expr
    ramp_steady_error_limit: sp.Expr
    bandwidth: sp.Expr
    bandwidth_growth_rate: sp.Expr
    bandwidth_limit: sp.Expr

    @property
    def converges(self) -> bool:
        """True if both eigenvalues tend to −∞ and the ramp error tends to 0 as ρ → ∞."""
        return all(limit == -sp.oo for limit in self.limits) and (self.ramp_steady_error_limit == 0)

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with the expressions as strings."""
        return {
            "law": self.law,
            "k1": str(self.gains[0]),
            "k2": str(self.gains[1]),
            "eigenvalues": [str(v) for v in self.eigenvalues],
            "growth_rates": [str(v) for v in self.growth_rates],
            "limits": [str(v) for v in self.limits],
            "damping_ratio": str(self.damping_ratio),
            "damping_ratio_limit": str(self.damping_ratio_limit),
            "ramp_steady_error": str(self.ramp_steady_error),
            "ramp_steady_error_limit": str(self.ramp_steady_error_limit),
            "bandwidth": str(self.bandwidth),
            "bandwidth_growth_rate": str(self.bandwidth_growth_rate),
            "bandwidth_limit": str(self.bandwidth_limit),
            "converges": self.converges,
        }


def _limit(expression: sp.Expr) -> sp.Expr:
    return sp.limit(expression, scale, sp.oo)


@derivation(maxsize=8)
def scaling_law(law: str) -> ScalingLawDerivation:
    """Derive the observer properties under ``law`` and their limits as ρ → ∞.

    Parameters
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        The scaling law.

    Returns
    -------
    ScalingLawDerivation

    Examples
    --------
    >>> scaling_law("linear").limits
    (-oo, -k_2^0/k_1^0)
    """
    k1_scaled, k2_scaled = scaling_law_gains(law)
    observer = observer_error_dynamics()
    substitution = {gain_1: k1_scaled, gain_2: k2_scaled}
    eigenvalues = tuple(sp.simplify(v.subs(substitution)) for v in observer.eigenvalues)
    growth_rates = tuple(_limit(v / scale) for v in eigenvalues)
    limits = tuple(
        -sp.oo if growth != 0 else _limit(v)
        for v, growth in zip(eigenvalues, growth_rates, strict=True)
    )
    damping = sp.simplify(observer.damping_ratio.subs(substitution))
    ramp = sp.simplify(observer.ramp_steady_error.subs(substitution))
    bandwidth = sp.simplify(observer.bandwidth.subs(substitution))
    bandwidth_growth = _limit(bandwidth / scale)
    return ScalingLawDerivation(
        law=law,
        gains=(k1_scaled, k2_scaled),
        A_axis=sp.ImmutableMatrix(observer.A_axis.subs(substitution)),
        eigenvalues=(eigenvalues[0], eigenvalues[1]),
        growth_rates=(growth_rates[0], growth_rates[1]),
        limits=(limits[0], limits[1]),
        damping_ratio=damping,
        damping_ratio_limit=_limit(damping),
        ramp_steady_error=ramp,
        ramp_steady_error_limit=_limit(ramp),
        bandwidth=bandwidth,
        bandwidth_growth_rate=bandwidth_growth,
        bandwidth_limit=sp.oo if bandwidth_growth != 0 else sp.simplify(_limit(bandwidth)),
    )


def scaling_laws() -> Mapping[str, ScalingLawDerivation]:
    """Return :func:`scaling_law` for every law, keyed by name."""
    return MappingProxyType({law: scaling_law(law) for law in SCALING_LAWS})


@dataclass(frozen=True)
class RescaledDynamics(Serialisable):
    """Paper eq. 5: the per-axis error dynamics divided by ρ under the linear law.

    Attributes
    ----------
    A_over_rho, B_over_rho : ImmutableMatrix
        A(ρ)/ρ and B/ρ; eq. 5 states [[−k1⁰, 1/ρ], [−k2⁰, 0]] and [0; 1/ρ].
    A_limit : ImmutableMatrix
        lim A(ρ)/ρ as ρ → ∞, which is singular.
    A_limit_eigenvalues : tuple of sympy.Expr
        Its eigenvalues: one is 0, the slow mode that eq. 5's argument overlooks.
    """

    A_over_rho: sp.ImmutableMatrix
    B_over_rho: sp.ImmutableMatrix
    A_limit: sp.ImmutableMatrix
    A_limit_eigenvalues: tuple[sp.Expr, ...]

    json_fallback = staticmethod(expression_text)


@derivation(maxsize=1)
def paper_rescaled_dynamics() -> RescaledDynamics:
    """Derive eq. 5, (1/ρ) ẋ = (A/ρ) x + (B/ρ) ζ, under the linear law, and its ρ → ∞ limit."""
    observer = observer_error_dynamics()
    law = scaling_law("linear")
    A_over_rho = sp.ImmutableMatrix(sp.simplify(law.A_axis / scale))
    A_limit = sp.ImmutableMatrix(A_over_rho.applyfunc(lambda v: sp.limit(v, scale, sp.oo)))
    eigenvalues = tuple(sp.Matrix(A_limit).eigenvals(multiple=True))
    return RescaledDynamics(
        A_over_rho=A_over_rho,
        B_over_rho=sp.ImmutableMatrix(observer.B_axis / scale),
        A_limit=A_limit,
        A_limit_eigenvalues=eigenvalues,
    )
