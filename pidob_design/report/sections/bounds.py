"""Section 6, bounds: textbook against ellipsoid against exact, the cascade to the attitude
error, and the switching law's margin and region of attraction.

Every number comes from :func:`pidob_design.lti.bounds.compute_bounds`; its verdicts become
the section's checks (switching-law checks are informational when the design uses the
constant law). The section is computed after the verification section, so that the
assumptions its nominal run was seen to break (a rotor at its limit, the state leaving the bζ
envelope) enter the bounds themselves: ``results.json`` and the rendered report carry the same
``guaranteed`` flags and broken assumptions.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design.requirements import (
    REQUIREMENTS,
    Judgement,
    Verdict,
    combine_verdicts,
    requirements_of_basis,
)
from pidob_design.display import format_number, format_quantity
from pidob_design.lti.bounds import compute_bounds
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Paragraph,
    SectionContext,
    Subsection,
)
from pidob_design.report.bounds_tables import (
    BOUND_METHODS,
    broken_text,
    cascade_bounds_table,
    estimates_callout,
    observer_bounds_table,
    switching_law_table,
)
from pidob_design.report.checks import check_item, requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_COLOURS, AXIS_NAMES, Figure, finish, new_figure
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.serialisation import finite_or_none

__all__ = ["SECTION", "group_verdicts", "observed_assumptions"]

_AXIS_PREFIX = re.compile(r"^(roll|pitch|yaw): ")


def _simulated(results: Mapping[str, Any], axis: str, key: str) -> float | None:
    """A figure of the nominal run's closed-loop bound check, if the report simulated it."""
    verification = results.get("verification") or {}
    scenario = (verification.get("bound_validation") or {}).get("scenario") or {}
    return ((scenario.get("axes") or {}).get(axis) or {}).get(key)


def observed_assumptions(verification: Mapping[str, Any]) -> tuple[str, ...]:
    """Assumptions of the bounds the verification section's nominal run was seen to break.

    The closed-loop bound check of that run records them
    (:attr:`~pidob_design.sim.bound_check_results.ScenarioBoundCheck.observed_assumptions`:
    a rotor at its speed limit, the state leaving the bζ envelope); empty without the run.
    """
    scenario = (verification.get("bound_validation") or {}).get("scenario") or {}
    return tuple(scenario.get("observed_assumptions") or ())


def group_verdicts(verdicts: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Merge the per-axis checks of compute_bounds into one check per kind.

    The axes' verdicts combine by :func:`~pidob_design.design.requirements.combine_verdicts`
    (a failure on one axis fails the kind; checks of a law the design does not use stay *not
    applicable*); the note gives each axis' verdict and reason.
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
        verdict = combine_verdicts(Verdict(item["verdict"]) for _, item in items)
        parts = [
            f"{axis + ' ' if axis else ''}{item['verdict']}"
            + (f" ({item['reason']})" if item["reason"] else "")
            for axis, item in items
        ]
        identifier = "bounds-" + re.sub(r"[^a-z0-9]+", "-", kind.lower()).strip("-")
        deciding = [(axis, item) for axis, item in items if item["verdict"] == verdict.value]
        reasons = {item["reason"].split("; for reference")[0] for _, item in deciding}
        where = ", ".join(axis for axis, _ in deciding if axis)
        summary = reasons.pop() if len(reasons) == 1 else f"{verdict.value} on {where}"
        checks.append(
            check_item(
                identifier,
                kind[:1].upper() + kind[1:],
                Judgement(verdict, summary),
                source="bounds",
                basis="bound",
                note="; ".join(parts),
            )
        )
    return checks


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Compute the bounds chain, with what the verification's nominal run broke, and turn its
    verdicts into checks."""
    design = inputs.design
    verification = inputs.outcomes.get("verification")
    observed = observed_assumptions(verification.results) if verification else ()
    report = compute_bounds(design, observed=observed)
    data = report.to_dict()
    data["observed_assumptions"] = list(observed)
    axes = data["axes"]
    switching_active = design.controller.law == "switching"
    checks = group_verdicts(data["verdicts"])
    guaranteed = {
        "estimation_error_bound": [axes[a]["guaranteed"]["estimation"] for a in AXIS_NAMES],
        "attitude_error_bound": [axes[a]["guaranteed"]["attitude"] for a in AXIS_NAMES],
    }
    metrics = {
        "estimation_error_bound": [axes[a]["exact"] for a in AXIS_NAMES],
        "attitude_error_bound": [axes[a]["attitude_bound"] for a in AXIS_NAMES],
    }
    values = {
        item.key: [
            value if sure else None
            for value, sure in zip(metrics[item.metric], guaranteed[item.metric], strict=True)
        ]
        for item in requirements_of_basis("bound")
    }
    no_rate = [axis for axis in AXIS_NAMES if axes[axis]["rate_bound"] is None]
    broken = list(
        dict.fromkeys(
            name
            for axis in AXIS_NAMES
            for names in axes[axis]["broken_assumptions"].values()
            for name in names
        )
    )
    if no_rate:
        reason = f"no a-priori bound on ζ = ḋ on {', '.join(no_rate)}: no guaranteed bound exists"
    elif broken:
        reason = (
            f"no guarantee (broken assumptions: {', '.join(broken)}); the figures of this "
            "section are estimates"
        )
    else:
        reason = "no guaranteed bound on that axis"
    requirement_items = requirement_checks(
        values,
        design.requirements.active(),
        AXIS_NAMES,
        source="bounds",
        reasons=dict.fromkeys(values, reason),
    )
    for item in requirement_items:  # a guaranteed bound only where every axis' flag says so
        requirement = REQUIREMENTS[item["id"]]
        item["label"] = requirement.label_for(all(guaranteed[requirement.metric]))
    checks += requirement_items
    data["requirement_values"] = values
    data["checks"] = checks
    data["switching_active"] = switching_active
    # b_e per axis, the one source for the switching-law region here and in the audit
    data["error_bounds"] = [finite_or_none(value) for value in report.error_bounds]
    return SectionOutcome(data)


def figures(results: Mapping[str, Any], artifacts: Any) -> list[Figure]:
    """The three observer bounds per axis, and the boundary-layer study of the switching law."""
    axes = results["bounds"]["axes"]
    figure, grid = new_figure(1, 2, height=2.7)
    plot = grid[0, 0]
    shown = [axis for axis in AXIS_NAMES if axes[axis]["exact"]]
    width = 0.26
    positions = np.arange(len(BOUND_METHODS))
    for offset, axis in enumerate(shown):
        values = [axes[axis][key] for key, _ in BOUND_METHODS]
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
    guaranteed = all(axes[axis]["guaranteed"]["estimation"] for axis in shown) and shown
    plot.set_title("Guaranteed bounds on |e|" if guaranteed else "Bounds on |e| (estimates)")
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
            f"Left: the three {'guaranteed ' if guaranteed else ''}bounds on the estimation "
            f"error per axis (log scale{'' if guaranteed else '; estimates on this design'}). "
            "Right: ultimate attitude-error bound of the switching law smoothed by sat(z₂/w) "
            "or tanh(z₂/w), against the layer width w (inside its region of attraction).",
            "bar chart of error bounds and attitude bound against boundary-layer width",
        )
    ]


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Observer bounds, the cascade, the switching law and the assumptions."""
    bounds = results["bounds"]
    roll = bounds["axes"]["roll"]
    comparison = context.figure("bounds-comparison")
    simulated_error = simulated_attitude = None
    if _simulated(results, "roll", "simulated_late_error") is not None:
        simulated_error = [_simulated(results, a, "simulated_late_error") for a in AXIS_NAMES]
        simulated_attitude = [
            _simulated(results, a, "simulated_late_attitude_error") for a in AXIS_NAMES
        ]
    observer_table = observer_bounds_table(bounds, simulated_error, context)
    estimates = estimates_callout(bounds, simulated_error, simulated_attitude)
    if roll["exact"] is None:
        intro = Callout(
            "On roll no bound on |e| exists: the observer error dynamics are not stable, or the "
            "disturbance rate has no bound (see the assumptions below).",
            "warning",
            "No bound on |e|",
        )
    else:
        intro = Paragraph(
            Markup(
                "For |ζ| ≤ b_ζ on roll (b_ζ = {}, {}), the exact worst case is |e| ≤ {}{}. The "
                "invariant-ellipsoid bound, {}, is within a factor {} of it; the textbook "
                "quadratic Lyapunov bound, {}, is {} times too conservative (Figure {})."
            ).format(
                format_quantity(roll["rate_bound"], "rad/s³"),
                roll["rate_bound_source"],
                format_quantity(roll["exact"], "rad/s²"),
                "" if roll["guaranteed"]["estimation"] else " (an estimate on this design)",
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
            "({}){}."
        ).format(
            format_quantity(roll["attitude_bound"], "rad"),
            roll["attitude_bound_method"],
            "" if roll["guaranteed"]["attitude"] else "; on this design an estimate",
        )
        if roll["attitude_bound"] is not None
        else Markup("No attitude-error bound follows on roll ({}).").format(
            roll["attitude_bound_method"]
        )
    )
    cascade = cascade_bounds_table(bounds, simulated_attitude, context)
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
    switching_table = switching_law_table(bounds, context)
    return SectionContext(
        key="bounds",
        title="Bounds",
        lead="How large can the estimation error, and then the attitude error, become, and is "
        "the switching gain large enough? "
        + (
            "Guaranteed answers, and how conservative they are."
            if bounds["guaranteed"]
            else "On this design the answers are estimates: it breaks assumptions of the bounds."
        ),
        blocks=(
            *((estimates,) if estimates is not None else ()),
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
    bounds = results["bounds"]
    roll = bounds["axes"]["roll"]
    if roll["exact"] is None:
        return [Markup("No bound on the estimation error exists on roll.")]
    guaranteed = roll["guaranteed"]["estimation"]
    return [
        Markup(
            "{} |e| ≤ {} on roll (exact); the ellipsoid bound is {}× and the textbook "
            "Lyapunov bound {}× the exact one. Cascade attitude {} {}{}."
        ).format(
            "Guaranteed" if guaranteed else "Estimated",
            format_quantity(roll["exact"], "rad/s²"),
            format_number(roll["conservativeness"]["ellipsoid"], 3),
            format_number(roll["conservativeness"]["lyapunov"], 3),
            "bound" if roll["guaranteed"]["attitude"] else "estimate",
            format_quantity(roll["attitude_bound"], "rad"),
            ""
            if roll["guaranteed"]["attitude"]
            else Markup(" (not guaranteed: {})").format(broken_text(bounds, "cascade")),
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
    compute_rank=1,
)
