"""Section 6, bounds: textbook against ellipsoid against exact, the cascade to the attitude
error, and the switching law's margin and region of attraction.

Every number comes from :func:`pidob_design.lti.bounds.compute_bounds`; its verdicts become
the section's checks (switching-law checks are informational when the design uses the
constant law).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.lti.bounds import compute_bounds
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Cell,
    Paragraph,
    SectionContext,
    Status,
    Subsection,
)
from pidob_design.report.checks import check_item, requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_COLOURS, AXIS_NAMES, Figure, finish, new_figure
from pidob_design.report.formatting import format_number, format_quantity
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome

__all__ = ["SECTION", "group_verdicts"]

_METHODS: tuple[tuple[str, str], ...] = (
    ("exact", "Exact worst case b_ζ‖h‖₁"),
    ("ellipsoid", "Invariant ellipsoid (optimised)"),
    ("lyapunov", "Textbook quadratic Lyapunov (Q = I)"),
)
_AXIS_PREFIX = re.compile(r"^(roll|pitch|yaw): ")


def group_verdicts(verdicts: list[dict[str, Any]], switching_active: bool) -> list[dict[str, Any]]:
    """Merge the per-axis verdicts of compute_bounds into one check per kind.

    A kind passes when it passes on every axis; the detail lists each axis. Checks of the
    switching law are informational (``passed`` None) when the design does not use it.
    """
    groups: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    for verdict in verdicts:
        match = _AXIS_PREFIX.match(verdict["name"])
        axis = match.group(1) if match else ""
        kind = _AXIS_PREFIX.sub("", verdict["name"])
        groups.setdefault(kind, []).append((axis, verdict))
    checks = []
    for kind, items in groups.items():
        if "max_estimation_error_bound" in kind or "max_attitude_error_bound" in kind:
            continue  # the design's requirements are checked by requirement_check
        informational = "switching" in kind and not switching_active
        passed = None if informational else all(item["passed"] for _, item in items)
        parts = []
        for axis, item in items:
            text = "pass" if item["passed"] else "fail"
            if item["value"] is not None and item["limit"] is not None:
                text = (
                    f"{format_number(item['value'])} vs {format_number(item['limit'])}"
                    f"{' ' + item['unit'] if item['unit'] not in ('', 'ratio') else ''}: {text}"
                )
            parts.append(f"{axis} {text}" if axis else text)
        note = "; ".join(parts)
        if informational:
            note = "paper's switching law, not used by this design; " + note
        identifier = "bounds-" + re.sub(r"[^a-z0-9]+", "-", kind.lower()).strip("-")
        checks.append(
            check_item(
                identifier,
                kind[:1].upper() + kind[1:],
                None,
                None,
                None,
                passed=passed,
                source="bounds",
                basis="bound",
                note=note,
            )
        )
    return checks


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Compute the bounds chain and turn its verdicts into checks."""
    design = inputs.design
    report = compute_bounds(design)
    data = report.to_dict()
    axes = data["axes"]
    switching_active = design.controller.law == "switching"
    checks = group_verdicts(data["verdicts"], switching_active)
    values = {
        name: [axes[axis][key] for axis in AXIS_NAMES]
        for name, key in (
            ("max_estimation_error_bound", "exact"),
            ("max_attitude_error_bound", "attitude_bound"),
        )
    }
    checks += requirement_checks(values, design.requirements.active(), AXIS_NAMES, source="bounds")
    data["requirement_values"] = values
    exact = [axes[axis]["exact"] for axis in AXIS_NAMES]
    data["checks"] = checks
    data["switching_active"] = switching_active
    data["switching_error_bound"] = None if any(value is None for value in exact) else max(exact)
    return SectionOutcome(data)


def figures(results: Mapping[str, Any], artifacts: Any) -> list[Figure]:
    """The three observer bounds per axis, and the boundary-layer study of the switching law."""
    axes = results["bounds"]["axes"]
    figure, grid = new_figure(1, 2, height=2.7)
    plot = grid[0, 0]
    shown = [axis for axis in AXIS_NAMES if axes[axis]["exact"]]
    width = 0.26
    positions = np.arange(len(_METHODS))
    for offset, axis in enumerate(shown):
        values = [axes[axis][key] for key, _ in _METHODS]
        plot.bar(
            positions + (offset - (len(shown) - 1) / 2) * width,
            values,
            width=width * 0.92,
            color=AXIS_COLOURS[axis],
            label=axis,
        )
    plot.set_yscale("log")
    plot.set_xticks(positions, ["exact", "ellipsoid", "Lyapunov"])
    plot.set_ylabel("bound on |e|  [rad/s²]")
    plot.set_title("Guaranteed bounds on |e|")
    if shown:
        plot.legend(loc="upper left")
    else:
        plot.text(0.5, 0.5, "no finite bound", transform=plot.transAxes, ha="center")
    plot.grid(axis="x", visible=False)

    plot = grid[0, 1]
    drawn = False
    for axis in AXIS_NAMES:
        study = axes[axis]["switching"].get("layer_study")
        if not study or not study.get("widths"):
            continue
        widths = np.asarray(study["widths"], dtype=float)
        for key, style in (("attitude_saturation", "-"), ("attitude_tanh", "--")):
            values = np.array([np.nan if v is None else v for v in study[key]], dtype=float)
            label = f"{axis}, {'sat' if key.endswith('saturation') else 'tanh'}"
            plot.loglog(widths, values, style, color=AXIS_COLOURS[axis], label=label)
            drawn = True
    plot.set_xlabel("boundary-layer width w  [rad/s]")
    plot.set_ylabel("ultimate |z₁| bound  [rad]")
    plot.set_title("Switching law with a boundary layer")
    if drawn:
        plot.legend(loc="upper left", fontsize=6.5, ncol=2)
    return [
        finish(
            figure,
            "bounds-comparison",
            "Left: the three guaranteed bounds on the estimation error per axis (log scale). "
            "Right: ultimate attitude-error bound of the switching law smoothed by sat(z₂/w) "
            "or tanh(z₂/w), against the layer width w (inside its region of attraction).",
            "bar chart of error bounds and attitude bound against boundary-layer width",
        )
    ]


def _observer_table(bounds: Mapping[str, Any], context: RenderContext):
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
    for key, label in _METHODS:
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
    return context.table(
        "Guaranteed bounds on the estimation error |e| = |d − d̂| per axis.",
        ("Bound", "Unit", "Roll", "Pitch", "Yaw"),
        rows,
        widths=("37%", "9%", "18%", "18%", "18%"),
        compact=True,
        notes="Ratios: the conservativeness of each bound, its value per unit b_ζ over the "
        "exact worst case's.",
    )


def _cascade_table(bounds: Mapping[str, Any], context: RenderContext):
    axes = bounds["axes"]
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
    for key, label in _METHODS:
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
            Cell("Guaranteed attitude-error bound"),
            Cell("rad"),
            *(
                Cell(format_number(axes[a]["attitude_bound"]), numeric=True, highlight=True)
                for a in AXIS_NAMES
            ),
        )
    )
    return context.table(
        "Cascade b_ζ → b_e → attitude error (constant backstepping law).",
        ("Quantity", "Unit", "Roll", "Pitch", "Yaw"),
        rows,
        widths=("37%", "9%", "18%", "18%", "18%"),
        compact=True,
    )


def _switching_table(bounds: Mapping[str, Any], context: RenderContext):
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


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Observer bounds, the cascade, the switching law and the assumptions."""
    bounds = results["bounds"]
    roll = bounds["axes"]["roll"]
    comparison = context.figure("bounds-comparison")
    observer_table = _observer_table(bounds, context)
    if roll["exact"] is None:
        intro = Callout(
            "On roll no bound on |e| exists: the observer error dynamics are not stable, or the "
            "disturbance rate has no bound (see the assumptions below).",
            "warning",
            "No guaranteed bound",
        )
    else:
        intro = Paragraph(
            Markup(
                "For |ζ| ≤ b_ζ on roll (b_ζ = {}, {}), the exact worst case is |e| ≤ {}. The "
                "invariant-ellipsoid bound, {}, is within a factor {} of it; the textbook "
                "quadratic Lyapunov bound, {}, is {} times too conservative (Figure {})."
            ).format(
                format_quantity(roll["rate_bound"], "rad/s³"),
                roll["rate_bound_source"],
                format_quantity(roll["exact"], "rad/s²"),
                format_quantity(roll["ellipsoid"], "rad/s²"),
                format_number(roll["conservativeness"]["ellipsoid"], 3),
                format_quantity(roll["lyapunov"], "rad/s²"),
                format_number(roll["conservativeness"]["lyapunov"], 3),
                comparison.number,
            )
        )
    cascade_text = Paragraph(
        Markup(
            "The estimation error drives the attitude through e → z₁, whose impulse response "
            "keeps one sign, so the exact cascade bound is |z₁| ≤ b_e·‖e → z₁‖₁ = {} on roll "
            "({})."
        ).format(format_quantity(roll["attitude_bound"], "rad"), roll["attitude_bound_method"])
        if roll["attitude_bound"] is not None
        else Markup("No attitude-error bound follows on roll ({}).").format(
            roll["attitude_bound_method"]
        )
    )
    cascade = _cascade_table(bounds, context)
    switching = roll["switching"]
    warning = Callout(
        Markup(
            "With the proof's switching law the roll axis converges only from |z₂(0)| < {} "
            "(β − b_e = {} rad/s², α₁ = {} 1/s); the initial state has z₂(0) = {}{}. The law "
            "needs a boundary layer or saturation in practice (Figure {}, right)."
        ).format(
            format_quantity(switching["roa_z2"], "rad/s"),
            format_number(switching["beta_margin"]),
            format_number(switching["alpha_odd"]),
            format_quantity(switching["z2_initial"], "rad/s"),
            ", outside: the pure switching law diverges" if switching["diverges"] else "",
            comparison.number,
        ),
        "warning" if not switching["initial_state_inside"] else "note",
        "Switching law: local stability only"
        + ("" if bounds["switching_active"] else " (not used by this design)"),
    )
    switching_table = _switching_table(bounds, context)
    return SectionContext(
        key="bounds",
        title="Bounds",
        lead="How large can the estimation error, and then the attitude error, become, and is "
        "the switching gain large enough? Guaranteed answers, and how conservative they are.",
        blocks=(
            Subsection(
                "Estimation error: textbook, ellipsoid and exact",
                (intro, observer_table, comparison),
                anchor="sec-bounds-observer",
            ),
            Subsection(
                "Cascade to the attitude error",
                (cascade_text, cascade),
                anchor="sec-bounds-cascade",
            ),
            Subsection(
                "Switching law: margin and region of attraction",
                (warning, switching_table),
                anchor="sec-bounds-switching",
            ),
            Subsection(
                "Assumptions", (BulletList(tuple(bounds["notes"])),), anchor="sec-bounds-notes"
            ),
        ),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """Bounds headlines for the summary."""
    roll = results["bounds"]["axes"]["roll"]
    if roll["exact"] is None:
        return [Markup("No guaranteed bound on the estimation error exists on roll.")]
    return [
        Markup(
            "Guaranteed |e| ≤ {} on roll (exact); the ellipsoid bound is {}× and the textbook "
            "Lyapunov bound {}× the exact one. Cascade attitude bound {}."
        ).format(
            format_quantity(roll["exact"], "rad/s²"),
            format_number(roll["conservativeness"]["ellipsoid"], 3),
            format_number(roll["conservativeness"]["lyapunov"], 3),
            format_quantity(roll["attitude_bound"], "rad"),
        )
    ]


SECTION = Section(
    key="bounds",
    title="Bounds",
    compute=compute,
    render=render,
    figures=figures,
    stage="bounds",
    findings=findings,
)
