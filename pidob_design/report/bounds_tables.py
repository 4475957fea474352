"""Tables of the bounds section, built from the bounds read back from ``results.json``.

The observer's three |e| bounds beside the exact worst case, the cascade b_ζ → b_e →
attitude error (paper eqs. 11–13), the switching law's margin and region of attraction
(docs/theory.md §7–9), and the callout that marks every figure an estimate when the design
breaks an assumption of the bounds.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.display import format_number, format_quantity
from pidob_design.report.blocks import Callout, Cell, Status, Table
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_NAMES

__all__ = [
    "BOUND_METHODS",
    "broken_text",
    "cascade_bounds_table",
    "estimates_callout",
    "observer_bounds_table",
    "switching_law_table",
]


BOUND_METHODS: tuple[tuple[str, str], ...] = (
    ("exact", "Exact worst case b_ζ‖h‖₁"),
    ("ellipsoid", "Invariant ellipsoid (optimised)"),
    ("lyapunov", "Textbook quadratic Lyapunov (Q = I)"),
)
"""The observer's |e| bounds: key in the bounds JSON, label."""


def _status_cell(axis: Mapping[str, Any], kind: str) -> Cell:
    """``guaranteed`` or ``estimate`` for the bounds of one axis (estimation or attitude)."""
    if axis["guaranteed"][kind]:
        return Cell(Status("guaranteed", "pass"))
    return Cell(Status("estimate", "warn"))


def broken_text(bounds: Mapping[str, Any], kind: str) -> str:
    """The assumptions broken for the estimation ("observer") or attitude ("cascade") bounds."""
    return ", ".join(bounds["broken_assumptions"][kind])


def observer_bounds_table(
    bounds: Mapping[str, Any], simulated: list[Any] | None, context: RenderContext
) -> Table:
    """The three |e| bounds per axis, their conservativeness, t_e and the simulated |e|."""
    axes = bounds["axes"]
    rows = [
        (
            Cell("Rate bound b_ζ"),
            Cell("rad/s³"),
            *(
                Cell(
                    f"{format_number(axes[a]['rate_bound'])} ({axes[a]['rate_bound_source']})",
                    numeric=True,
                )
                for a in AXIS_NAMES
            ),
        )
    ]
    for key, label in BOUND_METHODS:
        rows.append(
            (
                Cell(label),
                Cell("rad/s²"),
                *(Cell(format_number(axes[a][key]), numeric=True) for a in AXIS_NAMES),
            )
        )
    for key, label in (("ellipsoid", "Ellipsoid / exact"), ("lyapunov", "Lyapunov / exact")):
        rows.append(
            (
                Cell(label),
                Cell("—"),
                *(
                    Cell(format_number(axes[a]["conservativeness"][key]), numeric=True)
                    for a in AXIS_NAMES
                ),
            )
        )
    rows.append(
        (
            Cell("Time t_e after which |e| stays within the bound"),
            Cell("s"),
            *(Cell(format_number(axes[a]["t_e"]), numeric=True) for a in AXIS_NAMES),
        )
    )
    rows.append(
        (
            Cell("The bounds are"),
            Cell(""),
            *(_status_cell(axes[a], "estimation") for a in AXIS_NAMES),
        )
    )
    if simulated is not None:
        rows.append(
            (
                Cell("Simulated late |e|, nominal run"),
                Cell("rad/s²"),
                *(Cell(format_number(value), numeric=True) for value in simulated),
            )
        )
    guaranteed = all(axes[a]["guaranteed"]["estimation"] for a in AXIS_NAMES)
    broken = broken_text(bounds, "observer")
    return context.table(
        "Guaranteed bounds on the estimation error |e| = |d − d̂| per axis."
        if guaranteed
        else "Bounds on the estimation error |e| = |d − d̂| per axis: estimates"
        + (f" (not guaranteed: {broken})." if broken else "."),
        ("Bound", "Unit", "Roll", "Pitch", "Yaw"),
        rows,
        widths=("37%", "9%", "18%", "18%", "18%"),
        compact=True,
        notes="Ratios: the conservativeness of each bound, its value per unit b_ζ over the "
        "exact worst case's.",
    )


def cascade_bounds_table(
    bounds: Mapping[str, Any], simulated: list[Any] | None, context: RenderContext
) -> Table:
    """b_e, the |z₁| bound of each method and the attitude bound per axis, beside simulation."""
    axes = bounds["axes"]
    guaranteed = all(axes[a]["guaranteed"]["attitude"] for a in AXIS_NAMES)
    rows = [
        (
            Cell("b_e (exact observer bound)"),
            Cell("rad/s²"),
            *(
                Cell(format_number(axes[a]["controller"]["error_bound"]), numeric=True)
                for a in AXIS_NAMES
            ),
        ),
    ]
    for key, label in BOUND_METHODS:
        rows.append(
            (
                Cell(f"|z₁| bound, {label.split(' ')[0].lower()}"),
                Cell("rad"),
                *(
                    Cell(format_number(axes[a]["controller"][key]["z1"]), numeric=True)
                    for a in AXIS_NAMES
                ),
            )
        )
    rows.append(
        (
            Cell("‖e → z₁‖₁ = 1/(α₁(α₂ − α₁))"),
            Cell("s²"),
            *(
                Cell(
                    format_number(axes[a]["controller"]["exact"]["z1_per_unit_error"]), numeric=True
                )
                for a in AXIS_NAMES
            ),
        )
    )
    rows.append(
        (
            Cell("Guaranteed attitude-error bound" if guaranteed else "Attitude-error estimate"),
            Cell("rad"),
            *(
                Cell(format_number(axes[a]["attitude_bound"]), numeric=True, highlight=True)
                for a in AXIS_NAMES
            ),
        )
    )
    rows.append(
        (Cell("The bound is"), Cell(""), *(_status_cell(axes[a], "attitude") for a in AXIS_NAMES))
    )
    if simulated is not None:
        rows.append(
            (
                Cell("Simulated late attitude error, nominal run"),
                Cell("rad"),
                *(Cell(format_number(value), numeric=True) for value in simulated),
            )
        )
    broken = broken_text(bounds, "cascade")
    return context.table(
        "Cascade b_ζ → b_e → attitude error (constant backstepping law)"
        + (
            "."
            if guaranteed
            else ": estimates" + (f" (not guaranteed: {broken})." if broken else ".")
        ),
        ("Quantity", "Unit", "Roll", "Pitch", "Yaw"),
        rows,
        widths=("37%", "9%", "18%", "18%", "18%"),
        compact=True,
    )


def switching_law_table(bounds: Mapping[str, Any], context: RenderContext) -> Table:
    """β, b_e, margin and region of attraction of α₂ = β/|z₂| per axis."""
    axes = bounds["axes"]
    rows = []
    for axis in AXIS_NAMES:
        item = axes[axis]["switching"]
        inside = item["initial_state_inside"]
        rows.append(
            (
                Cell(axis),
                Cell(format_number(item["beta"]), numeric=True),
                Cell(format_number(item["error_bound"]), numeric=True),
                Cell(format_number(item["beta_margin"]), numeric=True),
                Cell(format_number(item["roa_z2"]), numeric=True),
                Cell(format_number(item["z2_initial"]), numeric=True),
                Cell(Status("inside", "pass") if inside else Status("outside", "fail")),
                Cell(Status("diverges", "fail") if item["diverges"] else Status("no", "neutral")),
            )
        )
    return context.table(
        "Switching law α₂ = β/|z₂|: margin β − b_e and region of attraction |z₂| < (β − b_e)/α₁.",
        ("Axis", "β", "b_e", "β − b_e", "ROA radius", "z₂(0)", "z₂(0)", "Diverges"),
        rows,
        widths=("10%", "9%", "11%", "12%", "14%", "11%", "15%", "18%"),
        compact=True,
        notes="β and b_e in rad/s², radii and z₂ in rad/s. “Diverges”: |z₂(0)| exceeds "
        "(β + b_e)/α₁, where |z₂| grows for every admissible e.",
    )


def estimates_callout(
    bounds: Mapping[str, Any],
    simulated_error: list[Any] | None,
    simulated_attitude: list[Any] | None,
) -> Callout | None:
    """When an assumption is broken: which, and each estimate beside its simulated figure."""
    broken = bounds["broken_assumptions"]["cascade"]
    if not broken:
        return None
    axes = bounds["axes"]
    parts = []
    for axis in AXIS_NAMES:
        text = Markup("{}: |e| estimate {}, attitude estimate {}").format(
            axis,
            format_quantity(axes[axis]["exact"], "rad/s²"),
            format_quantity(axes[axis]["attitude_bound"], "rad"),
        )
        if simulated_error is not None and simulated_attitude is not None:
            index = AXIS_NAMES.index(axis)
            text += Markup(" against {} and {} simulated").format(
                format_quantity(simulated_error[index], "rad/s²"),
                format_quantity(simulated_attitude[index], "rad"),
            )
        parts.append(text)
    return Callout(
        Markup(
            "This design{} breaks assumptions of the bounds ({}): they hold for the "
            "continuous-time loop of paper eqs. 1–4 with Ĵ = J only, so every figure of this "
            "section is an estimate, not a guarantee. {}{}."
        ).format(
            " (or its nominal run)" if bounds.get("observed_assumptions") else "",
            ", ".join(broken),
            Markup("; ").join(parts),
            "" if simulated_error is not None else " (no simulation in this report)",
        ),
        "warning",
        "Estimates, not guarantees",
    )
