"""The integration step of each campaign cell: what is recorded, and how cells are grouped.

Each cell's design chooses its step (``simulation.step = "auto"`` at ``simulation.tolerance``)
or gives one (docs/theory.md section 14). A campaign resolves it once per cell
(:func:`~pidob_design.sim.step_selection.resolve_step`), records :func:`step_record` of it in
every chunk's metadata and in ``results.json`` (``cells[i].step``), and shows the cells grouped
by step (:func:`group_steps`): cells of one grid usually share a step while their error
estimates differ in the last digits, so a group is one step, one source and one tolerance, and
carries the range of the estimates.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pidob_design.sim.step_choice import (
    QuantityFormatter,
    StepChoice,
    describe_step,
    plain_quantity,
)

__all__ = ["STEP_FIELDS", "StepGroup", "group_steps", "step_record"]

_EXACT_DIGITS = 6
"""Digits of a step and a tolerance (as :func:`describe_step` shows them)."""
_ESTIMATE_DIGITS = 2
"""Digits of an error estimate (as :func:`describe_step` shows them)."""

STEP_FIELDS: tuple[str, ...] = ("step", "source", "tolerance", "estimated_error", "limited_by")
"""The entries of :meth:`StepChoice.to_dict` a campaign records per cell: enough to rerun the
cell at its step and to say what set it (the candidates tried are left to ``pidob simulate``)."""


def step_record(choice: StepChoice) -> dict[str, Any]:
    """The recorded part of a cell's step choice (:data:`STEP_FIELDS`), JSON-ready.

    Examples
    --------
    >>> step_record(StepChoice.explicit(0.002, 1e-6))["source"]
    'explicit'
    """
    data = choice.to_dict()
    return {name: data[name] for name in STEP_FIELDS}


@dataclass(frozen=True)
class StepGroup:
    """Cells that run at one integration step.

    Attributes
    ----------
    step : float
        Integration step, s.
    source : {"auto", "explicit"}
        Chosen by the search, or given by ``simulation.step``.
    tolerance : float or None
        Attitude tolerance of the search, rad; None for an explicit step (it steers nothing).
    smallest_error, largest_error : float or None
        Range of the cells' estimated attitude errors at the step, rad; None for an explicit
        step.
    limited_by : tuple of str
        What set the step, in words, each distinct text once (in order of first appearance).
    cells : tuple of int
        The cells, ascending.
    """

    step: float
    source: str
    tolerance: float | None
    smallest_error: float | None
    largest_error: float | None
    limited_by: tuple[str, ...]
    cells: tuple[int, ...]

    @property
    def setting(self) -> str:
        """What set the step: the text when the cells agree, else the kinds of limit
        ("accuracy", "sampling", …, the words before each text's colon)."""
        if len(self.limited_by) == 1:
            return self.limited_by[0]
        kinds = dict.fromkeys(text.split(":")[0] for text in self.limited_by)
        return " or ".join(kinds)

    def describe(self, number: QuantityFormatter = plain_quantity) -> str:
        """One line like :func:`~pidob_design.sim.step_choice.describe_step`, the error
        estimate given as the range over the group's cells.

        Examples
        --------
        >>> StepGroup(0.004, "auto", 1e-6, 1.2e-7, 1.4e-7, ("sampling",), (0, 1)).describe()
        'step 0.004 s (auto: estimated attitude error 1.2e-07 to 1.4e-07 rad ≤ 1e-06 rad; sampling)'
        """
        record = {
            "step": self.step,
            "source": self.source,
            "tolerance": self.tolerance,
            "estimated_error": self.largest_error,
            "limited_by": self.setting,
        }
        if self.source == "explicit" or self.smallest_error == self.largest_error:
            return describe_step(record, number)
        smallest = number(self.smallest_error, "", _ESTIMATE_DIGITS).strip()
        largest = number(self.largest_error, "rad", _ESTIMATE_DIGITS)
        return (
            f"step {number(self.step, 's', _EXACT_DIGITS)} (auto: estimated attitude error "
            f"{smallest} to {largest} ≤ {number(self.tolerance, 'rad', _EXACT_DIGITS)}; "
            f"{self.setting})"
        )


def group_steps(steps: Sequence[Mapping[str, Any]]) -> tuple[StepGroup, ...]:
    """The cells grouped by step, source and (for an automatic step) tolerance, in order of
    first appearance.

    Parameters
    ----------
    steps : sequence of mapping
        One :func:`step_record` per cell, by cell index.

    Examples
    --------
    >>> auto = {"step": 0.004, "source": "auto", "tolerance": 1e-6, "estimated_error": 1e-7,
    ...         "limited_by": "sampling"}
    >>> [group.cells for group in group_steps([auto, {**auto, "step": 0.002}, auto])]
    [(0, 2), (1,)]
    """
    members: dict[tuple[Any, ...], list[int]] = {}
    for cell, step in enumerate(steps):
        explicit = step["source"] == "explicit"
        key = (step["step"], step["source"], None if explicit else step["tolerance"])
        members.setdefault(key, []).append(cell)
    groups = []
    for (size, source, tolerance), cells in members.items():
        errors = [
            steps[c]["estimated_error"] for c in cells if steps[c]["estimated_error"] is not None
        ]
        groups.append(
            StepGroup(
                step=size,
                source=source,
                tolerance=tolerance,
                smallest_error=min(errors) if errors else None,
                largest_error=max(errors) if errors else None,
                limited_by=tuple(dict.fromkeys(steps[c]["limited_by"] for c in cells)),
                cells=tuple(cells),
            )
        )
    return tuple(groups)
