"""The gains of a design: the PI disturbance observer (paper eq. 3), its ρ-scaling law
(paper eq. 5) and the backstepping law (paper eqs. 8–13) — ``[observer]`` and ``[controller]``.

Observer gains k1 in 1/s and k2 in 1/s², controller gains α in 1/s, switching gains β in rad/s².
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from pidob_design.design.laws import SCALING_LAWS, scaled_gains
from pidob_design.design.validation import FieldChecker, describe_value
from pidob_design.design.vehicle import Vector3

__all__ = [
    "CONTROL_LAWS",
    "SWITCHING_VARIANTS",
    "Controller",
    "Observer",
    "ObserverScaling",
    "ScalingLaw",
]

ScalingLaw = Literal["linear", "high-gain", "bandwidth"]
"""The names of :data:`~pidob_design.design.laws.SCALING_LAWS`, as a type."""
CONTROL_LAWS: tuple[str, ...] = ("constant", "switching")
SWITCHING_VARIANTS: tuple[str, ...] = ("sign", "boundary-layer", "saturation")


@dataclass(frozen=True)
class ObserverScaling:
    """A ρ-scaling law for the observer gains (paper eq. 5 and its alternatives).

    Attributes
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        ``linear``: k1 = ρ k1⁰, k2 = ρ k2⁰ (paper eq. 5); ``high-gain``: k1 = ρ k1⁰,
        k2 = ρ² k2⁰; ``bandwidth``: ω_o = ρ √k2⁰, k1 = 2 ω_o, k2 = ω_o² (Gao 2003).
    rho : float
        Scaling factor ρ > 0, dimensionless.
    k1_base, k2_base : Vector3
        Base gains k1⁰ in 1/s and k2⁰ in 1/s².
    """

    law: str
    rho: float
    k1_base: Vector3
    k2_base: Vector3

    def __post_init__(self) -> None:
        check = FieldChecker(self, "observer.scaling")
        check.choice("law", SCALING_LAWS)
        check.number("rho", positive=True)
        check.vector("k1_base")
        check.vector("k2_base")


@dataclass(frozen=True)
class Observer:
    """The PI disturbance observer (paper eq. 3) with L1 = diag(k1), L2 = diag(k2).

    Attributes
    ----------
    k1 : Vector3
        Proportional gains in 1/s, resolved through ``scaling`` when one is given.
    k2 : Vector3
        Integral gains in 1/s².
    scaling : ObserverScaling or None
        The law the gains came from, if any.
    """

    k1: Vector3
    k2: Vector3
    scaling: ObserverScaling | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "observer")
        check.vector("k1")
        check.vector("k2")
        check.instance_of("scaling", ObserverScaling, optional=True)
        if self.scaling is None:
            return
        law = self.scaling
        derived = scaled_gains(law.law, law.rho, law.k1_base, law.k2_base)
        for name, gains in zip(("k1", "k2"), derived, strict=True):
            given, value = getattr(self, name), [float(item) for item in gains]
            if not all(
                math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                for a, b in zip(given, value, strict=True)
            ):
                check.fail(
                    name,
                    f"{describe_value(list(given))} disagrees with observer.scaling, which gives "
                    f"{describe_value(value)}",
                )


@dataclass(frozen=True)
class Controller:
    """The backstepping attitude law (paper eqs. 8–13 and section IV.B).

    Attributes
    ----------
    alpha : tuple of six floats
        α1 … α6 in 1/s; (α1, α2) act on roll, (α3, α4) on pitch, (α5, α6) on yaw.
    law : {"constant", "switching"}
        ``constant`` uses α2, α4, α6 as given (the paper's simulation); ``switching`` replaces
        them by β/|z2| (the paper's proof).
    beta : Vector3
        Switching gains β in rad/s², used by the switching law.
    switching : {"sign", "boundary-layer", "saturation"}
        Pure sign, sign smoothed by tanh(z2/width), or sat(z2/width).
    boundary_layer : float
        Layer width in rad/s for the smoothed variants.
    """

    alpha: tuple[float, float, float, float, float, float]
    law: str = "constant"
    beta: Vector3 = (1.0, 1.0, 1.0)
    switching: str = "sign"
    boundary_layer: float = 0.0

    def __post_init__(self) -> None:
        check = FieldChecker(self, "controller")
        check.vector("alpha", length=6)
        check.choice("law", CONTROL_LAWS)
        check.vector("beta", positive=True)
        check.choice("switching", SWITCHING_VARIANTS)
        check.number("boundary_layer", nonnegative=True)
        if self.switching != "sign" and self.boundary_layer <= 0:
            check.fail(
                "boundary_layer",
                f'must be positive for switching = "{self.switching}", got {self.boundary_layer:g}',
            )

    def axis_gains(self, axis: int) -> tuple[float, float]:
        """Return (α_odd, α_even) of ``axis`` (0 roll, 1 pitch, 2 yaw), in 1/s."""
        return self.alpha[2 * axis], self.alpha[2 * axis + 1]
