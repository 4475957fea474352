"""The integration step a run used and why: explicit in the design, or chosen by accuracy
(docs/theory.md section 14)."""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pidob_design.display import format_plain
from pidob_design.serialisation import finite_or_none

__all__ = ["STEP_SOURCES", "StepChoice", "describe_step", "plain_quantity"]

STEP_SOURCES: tuple[str, ...] = ("auto", "explicit")

QuantityFormatter = Callable[[float, str, int], str]
"""Formats ``(value, unit, significant digits)`` as text, e.g. ``display.format_quantity``."""

_EXACT_DIGITS = 6
"""Digits of the step and the tolerance: the design's own values, shown as given."""
_ESTIMATE_DIGITS = 2
"""Digits of the error estimate: a Richardson estimate is good to its leading digits."""


def plain_quantity(value: float, unit: str, digits: int) -> str:
    """Terminal text for a quantity: ``g`` notation and the unit, ``"0.002 s"``."""
    return f"{format_plain(value, digits)} {unit}"


@dataclass(frozen=True)
class StepChoice:
    """The integration step of a design and how it was found.

    Attributes
    ----------
    step : float
        Integration step, s (the design's explicit step, or the chosen one).
    tolerance : float
        Attitude tolerance the step was chosen for, rad (``simulation.tolerance``).
    estimated_error : float or None
        Richardson estimate of the largest attitude error at that step, rad; None for an
        explicit step (no search ran).
    order : int or None
        Order p of the estimate: 4 for RK4, 1 for the sign law in continuous time.
    tried : tuple of (float, float)
        Every candidate step, s, and its estimated error, rad, largest step first.
    constraints : tuple of str
        What bounded the candidates (sampling, motor lag, switching law), in words.
    source : {"auto", "explicit"}
        Whether the search chose the step or the design gave it.
    limited_by : str
        What set the step, in words: the accuracy (the next larger candidate's error
        exceeds the tolerance) or the first of the constraints (no candidate was larger).
    samples : int
        Number of runs (mismatch cases) the search checked; 0 for an explicit step.
    """

    step: float
    tolerance: float
    estimated_error: float | None
    order: int | None
    tried: tuple[tuple[float, float], ...]
    constraints: tuple[str, ...]
    source: str = "auto"
    limited_by: str = ""
    samples: int = 0

    @classmethod
    def explicit(cls, step: float, tolerance: float) -> StepChoice:
        """The choice for a step given in the design (no search)."""
        return cls(
            step=float(step),
            tolerance=float(tolerance),
            estimated_error=None,
            order=None,
            tried=(),
            constraints=(),
            source="explicit",
            limited_by="simulation.step given in the design",
        )

    def describe(self, number: QuantityFormatter = plain_quantity) -> str:
        """One line: the step, whether chosen or given, its error estimate and what set it.

        See :func:`describe_step`.

        Examples
        --------
        >>> StepChoice.explicit(0.002, 1e-6).describe()
        'step 0.002 s (explicit: simulation.step given in the design)'
        """
        return describe_step(self, number)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "step": self.step,
            "source": self.source,
            "tolerance": self.tolerance,
            "estimated_error": finite_or_none(self.estimated_error),
            "order": self.order,
            "limited_by": self.limited_by,
            "constraints": list(self.constraints),
            "samples": self.samples,
            "tried": [
                {"step": step, "estimated_error": finite_or_none(error)}
                for step, error in self.tried
            ],
        }

    def _repr_html_(self) -> str:
        return f"<p>{html.escape(self.describe())}</p>"


def describe_step(
    choice: StepChoice | Mapping[str, Any], number: QuantityFormatter = plain_quantity
) -> str:
    """One line: the step, whether chosen or given, its error estimate and what set it.

    Parameters
    ----------
    choice : StepChoice or mapping
        The choice, or its :meth:`StepChoice.to_dict` form (as read back from JSON).
    number : callable
        Formats ``(value, unit, significant digits)``; the default is terminal text, a
        report passes ``display.format_quantity``.

    Returns
    -------
    str
        E.g. ``"step 0.002 s (explicit: simulation.step given in the design)"`` or
        ``"step 0.001 s (auto: estimated attitude error 3.1e-07 rad ≤ 1e-06 rad;
        accuracy: …)"`` (docs/theory.md section 14).

    Examples
    --------
    >>> describe_step({"step": 0.004, "source": "auto", "estimated_error": 2.5e-7,
    ...                "tolerance": 1e-6, "limited_by": "sampling"})
    'step 0.004 s (auto: estimated attitude error 2.5e-07 rad ≤ 1e-06 rad; sampling)'
    """
    data = choice.to_dict() if isinstance(choice, StepChoice) else choice
    step = number(data["step"], "s", _EXACT_DIGITS)
    if data["source"] == "explicit":
        return f"step {step} (explicit: {data['limited_by']})"
    error = data["estimated_error"]
    estimate = "not estimated" if error is None else number(error, "rad", _ESTIMATE_DIGITS)
    tolerance = number(data["tolerance"], "rad", _EXACT_DIGITS)
    return (
        f"step {step} (auto: estimated attitude error {estimate} ≤ {tolerance}; "
        f"{data['limited_by']})"
    )
