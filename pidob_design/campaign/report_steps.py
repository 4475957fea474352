"""The integration step of a campaign's cells, in its report (docs/theory.md section 14).

Each cell's design chooses its own step (``simulation.step = "auto"``) or gives one; the
campaign records it per cell (``results.json``: ``cells[i].step``). The report states it once
when every cell shares one step, and otherwise lists each distinct step with the cells that ran
at it. The text is read from the JSON form of the result, like the rest of the report.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from markupsafe import Markup

from pidob_design.campaign.steps import StepGroup, group_steps
from pidob_design.display import format_number, format_quantity
from pidob_design.report.blocks import Cell, Paragraph, Table
from pidob_design.report.context import RenderContext
from pidob_design.sim.step_choice import describe_step

__all__ = ["step_blocks", "step_cell", "step_text", "steps_vary"]

_LISTED_CELLS = 24
"""Cells listed by index per step in the table; the rest are counted."""


def step_text(step: Mapping[str, Any] | None) -> str:
    """One line: the step, whether chosen or given, its error estimate and what set it."""
    if step is None:
        return "step not recorded"
    return describe_step(step, format_quantity)


def step_cell(step: Mapping[str, Any] | None) -> Cell:
    """A table cell with the step in seconds ("—" when not recorded)."""
    return Cell(format_number(None if step is None else step["step"], 6), True)


def steps_vary(cells: Sequence[Mapping[str, Any]]) -> bool:
    """Whether the cells ran at more than one step."""
    return len(_groups(cells)) > 1


def _groups(cells: Sequence[Mapping[str, Any]]) -> tuple[StepGroup, ...]:
    recorded = [cell["step"] for cell in cells]
    if any(step is None for step in recorded):
        return ()
    return group_steps(recorded)


def _cell_list(indices: tuple[int, ...]) -> str:
    text = ", ".join(str(index) for index in indices[:_LISTED_CELLS])
    rest = len(indices) - _LISTED_CELLS
    return text + (f" and {rest} more" if rest > 0 else "")


def _error_range(group: StepGroup) -> str:
    if group.smallest_error is None or group.largest_error is None:
        return "—"
    largest = format_quantity(group.largest_error, "rad", 2)
    if group.smallest_error == group.largest_error:
        return largest
    return f"{format_number(group.smallest_error, 2)} to {largest}"


def step_blocks(data: Mapping[str, Any], context: RenderContext) -> tuple[Paragraph | Table, ...]:
    """The report's statement of the cells' integration steps.

    Parameters
    ----------
    data : mapping
        The JSON form of the result (:meth:`CampaignResult.to_dict`).
    context : RenderContext
        Numbers the table when the step differs between cells.
    """
    cells = data["cells"]
    groups = _groups(cells)
    if not groups:
        return (Paragraph("The integration step of the cells was not recorded."),)
    if len(groups) == 1:
        return (
            Paragraph(
                Markup("All {count} cells run at one integration {step}.").format(
                    count=len(cells), step=groups[0].describe(format_quantity)
                )
            ),
        )
    rows = []
    for group in groups:
        tolerance = group.tolerance
        rows.append(
            (
                Cell(format_number(group.step, 6), True),
                group.source,
                Cell(_error_range(group), True),
                Cell(
                    "not used" if tolerance is None else format_quantity(tolerance, "rad", 6), True
                ),
                group.setting,
                Cell(_cell_list(group.cells)),
            )
        )
    table = context.table(
        f"Integration step of the cells: {len(groups)} steps over {len(cells)} cells.",
        ("Step (s)", "Source", "Estimated error", "Tolerance", "Set by", "Cells"),
        rows,
        notes=(
            "auto: the largest step whose Richardson estimate of the attitude error meets "
            "simulation.tolerance (docs/theory.md section 14); explicit: simulation.step of "
            "the design. Each cell's own estimate is in results.json (cells[i].step)."
        ),
        compact=True,
    )
    return (table,)
