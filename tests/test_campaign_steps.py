"""The integration step a campaign records per cell, and the cells grouped by step."""

from __future__ import annotations

import pytest

from pidob_design.campaign.steps import STEP_FIELDS, StepGroup, group_steps, step_record
from pidob_design.design import load_design
from pidob_design.sim.step_choice import describe_step
from pidob_design.sim.step_selection import resolve_step
from tests.campaign_support import SMALL_QUAD

AUTO = {
    "step": 0.004,
    "source": "auto",
    "tolerance": 1e-6,
    "estimated_error": 1.4e-7,
    "limited_by": "sampling: the step divides the sample period 0.004 s (250 Hz)",
}
EXPLICIT = {
    "step": 0.001,
    "source": "explicit",
    "tolerance": 1e-6,
    "estimated_error": None,
    "limited_by": "simulation.step given in the design",
}


@pytest.mark.parametrize(
    "overrides",
    [(), ("simulation.step=0.001",)],
    ids=["auto", "explicit"],
)
def test_the_record_is_the_step_choices_own_entries(overrides):
    design = load_design(
        str(SMALL_QUAD), ("simulation.duration=1.5", "simulation.transient=0.5", *overrides)
    )
    choice = resolve_step(design)
    record = step_record(choice)
    assert tuple(record) == STEP_FIELDS
    assert record == {name: choice.to_dict()[name] for name in STEP_FIELDS}
    assert describe_step(record) == choice.describe()


def test_cells_at_one_step_form_one_group_with_the_range_of_estimates():
    steps = [AUTO, {**AUTO, "estimated_error": 1.2e-7}, {**AUTO, "step": 0.002}]
    first, second = group_steps(steps)
    assert first == StepGroup(0.004, "auto", 1e-6, 1.2e-7, 1.4e-7, (AUTO["limited_by"],), (0, 1))
    assert second.cells == (2,) and second.smallest_error == second.largest_error == 1.4e-7
    assert first.describe() == (
        "step 0.004 s (auto: estimated attitude error 1.2e-07 to 1.4e-07 rad ≤ 1e-06 rad; "
        "sampling: the step divides the sample period 0.004 s (250 Hz))"
    )
    # one cell: word for word what pidob simulate prints for it
    assert second.describe() == describe_step({**AUTO, "step": 0.002})


def test_an_explicit_step_is_one_step_whatever_the_tolerance():
    steps = [EXPLICIT, AUTO, {**EXPLICIT, "tolerance": 1e-8}, {**AUTO, "tolerance": 1e-8}]
    groups = group_steps(steps)
    # the automatic step at two tolerances is two groups (the tolerance set it)
    assert [group.cells for group in groups] == [(0, 2), (1,), (3,)]
    assert groups[0].tolerance is None and groups[0].smallest_error is None
    assert groups[0].describe() == describe_step(EXPLICIT)


def test_what_set_the_step_is_named_by_kind_when_cells_differ():
    accuracy = {**AUTO, "limited_by": "accuracy: 0.008 s gives 2e-06 rad"}
    (group,) = group_steps([AUTO, accuracy, {**accuracy, "limited_by": "accuracy: other"}])
    assert group.setting == "sampling or accuracy"
    assert group.describe().endswith("; sampling or accuracy)")
    assert group_steps([]) == ()
