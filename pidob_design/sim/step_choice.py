"""The integration step a run used and why: explicit in the design, or chosen by accuracy
(docs/theory.md section 14)."""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

from pidob_design.serialisation import finite_or_none

__all__ = ["STEP_SOURCES", "StepChoice"]

STEP_SOURCES: tuple[str, ...] = ("auto", "explicit")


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

    def describe(self) -> str:
        """One line: the step, whether chosen or given, its error estimate and what set it.

        Examples
        --------
        >>> StepChoice.explicit(0.002, 1e-6).describe()
        'step 0.002 s (explicit: simulation.step given in the design)'
        """
        if self.source == "explicit":
            return f"step {self.step:g} s (explicit: {self.limited_by})"
        error = self.estimated_error
        estimate = "n/a" if error is None else f"{error:.2g}"
        return (
            f"step {self.step:g} s (auto: estimated attitude error {estimate} rad ≤ "
            f"{self.tolerance:g} rad; {self.limited_by})"
        )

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
