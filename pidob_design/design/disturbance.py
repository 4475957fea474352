"""The disturbance of a design and the observer's model error: ``[disturbance]`` (d of paper
eq. 1, in rad/s²; its rate ζ = ḋ of paper eq. 2 in rad/s³) and ``[mismatch]`` (paper eq. 16).
"""

from __future__ import annotations

from dataclasses import dataclass

from pidob_design.design.expression import SafeExpression
from pidob_design.design.validation import EPSILON_FLOOR_MESSAGE, FieldChecker
from pidob_design.design.vehicle import Vector3

__all__ = ["DISTURBANCE_MODELS", "TERM_KINDS", "Disturbance", "DisturbanceTerm", "Mismatch"]

DISTURBANCE_MODELS: tuple[str, ...] = ("none", "paper")
TERM_KINDS: tuple[str, ...] = ("constant", "step", "ramp", "sinusoid")


@dataclass(frozen=True)
class DisturbanceTerm:
    """One additive disturbance term, per axis, in rad/s².

    Attributes
    ----------
    kind : {"constant", "step", "ramp", "sinusoid"}
        ``constant``: value; ``step``: value for t ≥ start; ``ramp``: value·(t − start) for
        t ≥ start, value in rad/s³; ``sinusoid``: value·sin(frequency·t + phase).
    value : Vector3
        Level (rad/s²), slope (rad/s³) or amplitude (rad/s²).
    start : float
        Onset time in s (step and ramp).
    frequency : Vector3
        Angular frequency in rad/s (sinusoid).
    phase : Vector3
        Phase in rad (sinusoid).
    """

    kind: str
    value: Vector3
    start: float = 0.0
    frequency: Vector3 = (0.0, 0.0, 0.0)
    phase: Vector3 = (0.0, 0.0, 0.0)

    PATH = "disturbance.terms"
    """Key prefix of a term's errors (the loader adds the term's index)."""

    def __post_init__(self) -> None:
        check = FieldChecker(self, self.PATH)
        check.choice("kind", TERM_KINDS)
        check.vector("value")
        check.number("start", nonnegative=True)
        check.vector("frequency", nonnegative=True)
        check.vector("phase")


@dataclass(frozen=True)
class Disturbance:
    """The disturbance d of paper eq. 1: a named model plus terms plus expressions.

    Attributes
    ----------
    model : {"none", "paper"}
        ``paper`` is eq. 15.
    terms : tuple of DisturbanceTerm
        Added to the model.
    expression : tuple of three SafeExpression or None
        Per-axis expressions of t, phi, theta, psi, p, q, r, added to the model.
    rate_bound : Vector3 or None
        Given bound bζ on |ḋ| per axis in rad/s³ (paper assumption 1). ``None`` lets the
        bounds layer estimate it over the envelope below, labelled as an estimate.
    envelope_attitude : float
        Largest |φ|, |θ|, |ψ| in rad over which bζ is estimated.
    envelope_rate : float
        Largest |p|, |q|, |r| in rad/s over which bζ is estimated.
    """

    model: str = "none"
    terms: tuple[DisturbanceTerm, ...] = ()
    expression: tuple[SafeExpression, SafeExpression, SafeExpression] | None = None
    rate_bound: Vector3 | None = None
    envelope_attitude: float = 0.6
    envelope_rate: float = 1.0

    def __post_init__(self) -> None:
        check = FieldChecker(self, "disturbance")
        check.choice("model", DISTURBANCE_MODELS)
        if not isinstance(self.terms, tuple) or not all(
            isinstance(item, DisturbanceTerm) for item in self.terms
        ):
            check.fail("terms", f"expected a tuple of DisturbanceTerm, got {self.terms!r}")
        expression = self.expression
        if expression is not None and (
            not isinstance(expression, tuple)
            or len(expression) != 3
            or not all(isinstance(item, SafeExpression) for item in expression)
        ):
            check.fail("expression", "expected three SafeExpression, one per axis")
        check.vector("rate_bound", nonnegative=True, optional=True)
        check.number("envelope_attitude", positive=True)
        check.number("envelope_rate", positive=True)


@dataclass(frozen=True)
class Mismatch:
    """Observer model error Ĵ = J (I + diag ε) (paper eq. 16).

    Attributes
    ----------
    epsilon : Vector3 or None
        Fixed ε for the single "with mismatch" run; ``None`` draws it from ``interval`` with
        the simulation seed.
    interval : tuple of two floats
        Monte Carlo range of each ε_i, uniform. The paper prints "[0.5, 0.2]", which is not
        an interval; the default U(−0.2, 0.2) is the reading recorded in the report.
    envelope_interval : tuple of two floats
        Wider range for the Monte Carlo envelope study (default ±0.5).
    """

    epsilon: Vector3 | None = None
    interval: tuple[float, float] = (-0.2, 0.2)
    envelope_interval: tuple[float, float] = (-0.5, 0.5)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "mismatch")
        check.vector("epsilon", optional=True)
        check.interval("interval")
        check.interval("envelope_interval")
        for name in ("epsilon", "interval", "envelope_interval"):
            check.above(name, -1.0, EPSILON_FLOOR_MESSAGE)
