"""Verdict items: a requirement or a check, its value, its limit, pass or fail and the margin.

Sections put their verdict items in ``results[section]["checks"]``; the summary collects them,
matches the design's requirements by ``id`` and shows the rest as additional checks. A verdict
only compares numbers that a capability computed with the limit the design file gives.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

__all__ = [
    "REQUIREMENTS",
    "RequirementInfo",
    "check_item",
    "requirement_check",
    "requirement_checks",
    "worst_axis",
]

Direction = Literal["max", "min"]


@dataclass(frozen=True)
class RequirementInfo:
    """How to read one requirement of :class:`pidob_design.design.schema.Requirements`."""

    label: str
    unit: str
    direction: Direction
    basis: Literal["analysis", "bound", "simulation"]


REQUIREMENTS: dict[str, RequirementInfo] = {
    "min_observer_bandwidth": RequirementInfo(
        "Observer bandwidth, d → d̂ (−3 dB)", "rad/s", "min", "analysis"
    ),
    "max_ramp_error": RequirementInfo("Ramp error per unit slope", "s", "max", "analysis"),
    "max_noise_peak_gain": RequirementInfo("Peak rate-noise gain, n → d̂", "1/s", "max", "analysis"),
    "min_damping_ratio": RequirementInfo("Observer damping ratio", "", "min", "analysis"),
    "max_observer_settling_time": RequirementInfo(
        "Observer 2 % settling time", "s", "max", "analysis"
    ),
    "min_separation_ratio": RequirementInfo(
        "Observer / loop bandwidth ratio", "", "min", "analysis"
    ),
    "max_estimation_error_bound": RequirementInfo(
        "Guaranteed bound on |e| = |d − d̂|", "rad/s²", "max", "bound"
    ),
    "max_attitude_error_bound": RequirementInfo(
        "Guaranteed attitude-error bound", "rad", "max", "bound"
    ),
    "max_attitude_error": RequirementInfo(
        "Simulated attitude error after the transient", "rad", "max", "simulation"
    ),
    "max_settling_time": RequirementInfo(
        "Simulated 2 % attitude settling time", "s", "max", "simulation"
    ),
    "max_peak_torque": RequirementInfo("Simulated peak torque", "N·m", "max", "simulation"),
}
"""Every requirement the design schema knows, with its reading."""


def worst_axis(
    values: Sequence[float | None], direction: Direction, axes: Sequence[str]
) -> tuple[float | None, str | None]:
    """The worst value over the axes for a ``direction`` limit, and its axis.

    A ``None`` value (a quantity that does not exist, e.g. an unbounded error) is the worst.
    """
    for value, axis in zip(values, axes, strict=True):
        if value is None:
            return None, axis
    pairs = list(zip(values, axes, strict=True))
    chosen = (
        max(pairs, key=lambda p: p[0]) if direction == "max" else min(pairs, key=lambda p: p[0])
    )
    return float(chosen[0]), chosen[1]


def check_item(
    identifier: str,
    label: str,
    value: float | None,
    limit: float | None,
    direction: Direction | None,
    *,
    unit: str = "",
    axis: str | None = None,
    source: str = "",
    basis: str = "analysis",
    passed: bool | None = None,
    note: str = "",
) -> dict[str, Any]:
    """Build one verdict item.

    ``passed`` and the relative ``margin`` follow from ``value``, ``limit`` and ``direction``
    when a limit is given: for "max", margin = (limit − value)/limit; for "min",
    margin = (value − limit)/limit; a positive margin passes. Without a limit ``passed`` must
    be given (a qualitative check such as "α2 > α1"). A ``None`` value fails.
    """
    margin = None
    if limit is not None and direction is not None:
        if value is None:
            passed = False
        else:
            slack = limit - value if direction == "max" else value - limit
            margin = slack / abs(limit) if limit != 0 else None
            passed = slack >= 0
    return {
        "id": identifier,
        "label": label,
        "value": value,
        "limit": limit,
        "direction": direction,
        "unit": unit,
        "axis": axis,
        "passed": passed,
        "margin": margin,
        "source": source,
        "basis": basis,
        "note": note,
    }


def requirement_check(
    name: str,
    values: Sequence[float | None],
    limit: float,
    axes: Sequence[str],
    *,
    source: str,
    note: str = "",
) -> dict[str, Any]:
    """Verdict of requirement ``name`` on per-axis ``values`` (the worst axis decides)."""
    info = REQUIREMENTS[name]
    value, axis = worst_axis(values, info.direction, axes)
    return check_item(
        name,
        info.label,
        value,
        limit,
        info.direction,
        unit=info.unit,
        axis=axis,
        source=source,
        basis=info.basis,
        note=note,
    )


def requirement_checks(
    values: dict[str, list[float | None]],
    requirements: dict[str, float],
    axes: Sequence[str],
    *,
    source: str,
) -> list[dict[str, Any]]:
    """Verdicts of the active ``requirements`` that ``values`` (name → per-axis) can decide."""
    return [
        requirement_check(name, values[name], limit, axes, source=source)
        for name, limit in requirements.items()
        if name in values
    ]
