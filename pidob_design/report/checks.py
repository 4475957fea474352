"""Verdict items: a requirement or a check, its value, its limit, its verdict and the margin.

Sections put their verdict items in ``results[section]["checks"]``; the summary collects them,
matches the design's requirements by ``id`` and shows the rest as further checks. Every item
carries one of the four verdicts of :class:`pidob_design.design.requirements.Verdict`, decided
by the one rule of that module, and the reason in words. A verdict only compares numbers that
a capability computed with the limit the design file gives.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from pidob_design.design.requirements import REQUIREMENTS, Judgement, judge_worst

__all__ = ["check_item", "requirement_check", "requirement_checks"]


def check_item(
    identifier: str,
    label: str,
    judgement: Judgement,
    *,
    direction: str | None = None,
    unit: str = "",
    axis: str | None = None,
    run: str | None = None,
    source: str = "",
    basis: str = "analysis",
    note: str = "",
) -> dict[str, Any]:
    """Build one verdict item from a judgement.

    Parameters
    ----------
    identifier, label : str
        Key (a requirement key for a requirement) and text.
    judgement : Judgement
        The verdict and the numbers behind it.
    direction : {"max", "min", "interval"} or None
        Direction of the limit, for the limit's symbol (None for a qualitative check).
    unit : str
        Unit of value and limit.
    axis, run : str or None
        The axis and the simulated run that gave the deciding value.
    source, basis : str
        The section that computed it and what decides it.
    note : str
        Further detail shown beside the verdict.

    Returns
    -------
    dict
        ``id, label, verdict, passed, reason, value, limit, direction, unit, axis, run,
        margin, source, basis, note``; ``passed`` is True, False or None (not evaluated, not
        applicable).
    """
    return {
        "id": identifier,
        "label": label,
        "verdict": judgement.verdict.value,
        "passed": judgement.passed,
        "reason": judgement.reason,
        "value": judgement.value,
        "limit": judgement.limit,
        "direction": direction,
        "unit": unit,
        "axis": axis,
        "run": run,
        "margin": judgement.margin,
        "source": source,
        "basis": basis,
        "note": note,
    }


def requirement_check(
    name: str,
    runs: Mapping[str, Sequence[float | None]],
    limit: float,
    axes: Sequence[str],
    *,
    source: str,
    note: str = "",
    reason: str = "",
) -> dict[str, Any]:
    """Verdict of requirement ``name`` on per-axis values of one or more runs.

    Parameters
    ----------
    name : str
        A key of :data:`~pidob_design.design.requirements.REQUIREMENTS`.
    runs : mapping of str to sequence of float or None
        Per run (``""`` when there is a single, unnamed one), the value on each axis.
    limit : float
        The design's limit.
    axes : sequence of str
        Axis names, in the order of the values.
    source : str
        The section computing it.
    note : str
        Extra detail.
    reason : str
        Why a missing (None, NaN) value is missing.

    Returns
    -------
    dict
        A :func:`check_item`; the worst (axis, run) decides.
    """
    requirement = REQUIREMENTS[name]
    where: dict[str, tuple[str | None, str]] = {}
    pairs = []
    for run, values in runs.items():
        for axis, value in zip(axes, values, strict=True):
            label = f"{run}, {axis}" if run else axis
            where[label] = (run or None, axis)
            pairs.append((label, value))
    judgement = judge_worst(
        pairs, limit, requirement.direction, unit=requirement.unit, reason=reason
    )
    run, axis = where.get(judgement.worst or "", (None, None))
    return check_item(
        name,
        requirement.label,
        judgement,
        direction=requirement.direction,
        unit=requirement.unit,
        axis=axis,
        run=run,
        source=source,
        basis=requirement.basis,
        note=note,
    )


def requirement_checks(
    values: Mapping[str, Mapping[str, Sequence[float | None]] | Sequence[float | None]],
    requirements: Mapping[str, float],
    axes: Sequence[str],
    *,
    source: str,
    reasons: Mapping[str, str] | None = None,
) -> list[dict[str, Any]]:
    """Verdicts of the active ``requirements`` that ``values`` can decide.

    ``values`` maps a requirement key to its per-axis values, or to a mapping run → per-axis
    values; ``reasons`` optionally says, per key, why a missing value is missing.
    """
    checks = []
    for name, limit in requirements.items():
        if name not in values:
            continue
        entry = values[name]
        runs = entry if isinstance(entry, Mapping) else {"": entry}
        reason = (reasons or {}).get(name, "")
        checks.append(requirement_check(name, runs, limit, axes, source=source, reason=reason))
    return checks
