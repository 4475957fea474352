"""Section 8, paper audit: each claim of the paper, the derived result, the verdict, the evidence.

The verdicts and the evidence are computed by :func:`pidob_design.symbolic.audit.audit_paper`
at this design's gains and initial state; with the bounds section present, the switching-law
item uses its guaranteed bound b_e on the estimation error. Each claim's and each derivation's
formulas are typeset from their LaTeX (``claimed_latex``, ``derived_latex``, printed by sympy)
through the same ziamath pipeline as the derivation section.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design import Design
from pidob_design.display import format_quantity
from pidob_design.lti.bounds import compute_bounds
from pidob_design.report.blocks import Callout, Cell, Detail, SectionContext, Status, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.equations import equation_svg
from pidob_design.report.figures import AXIS_NAMES
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.symbolic.summary import design_audit

__all__ = ["SECTION", "audit_error_bounds"]

_TONES = {"holds": "pass", "fails": "fail", "ambiguous": "warn"}

DETAIL_EQUATION_SIZE = 13.0
"""Font size (px) of the equations in a claim's card, the size of the card's text."""


def _with_equation(text: str, latex: str) -> Markup:
    """``text`` followed by its formulas typeset as a displayed equation (none if no LaTeX)."""
    if not latex:
        return Markup("{}").format(text)
    return Markup('{}<div class="equation-body detail-equation">{}</div>').format(
        text, equation_svg(latex, DETAIL_EQUATION_SIZE)
    )


def audit_error_bounds(
    design: Design, outcomes: Mapping[str, SectionOutcome]
) -> tuple[list[float], list[float]]:
    """b_e (rad/s²) and t_e (s) per axis for the audit, NaN where none exists.

    Both come from :func:`pidob_design.lti.bounds.compute_bounds`, the one source the bounds
    section, ``pidob bounds`` and ``pidob audit`` share; the bounds section's results are
    reused when present.
    """
    bounds = outcomes.get("bounds")
    if bounds is not None and "error_bounds" in bounds.results:
        axes = bounds.results["axes"]
        error = [_nan_for_none(value) for value in bounds.results["error_bounds"]]
        settling = [_nan_for_none(axes[axis]["t_e"]) for axis in AXIS_NAMES]
        return error, settling
    report = compute_bounds(design)
    return list(report.error_bounds), [item.observer.settling_time for item in report.axes]


def _nan_for_none(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Audit the paper at this design's gains, initial state and bounds."""
    design = inputs.design
    error_bounds, settling_times = audit_error_bounds(design, inputs.outcomes)
    report = design_audit(design, error_bound=error_bounds, settling_time=settling_times)
    data = report.to_dict()
    data["error_bounds"] = [None if np.isnan(value) else value for value in error_bounds]
    return SectionOutcome(data)


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Summary table of the verdicts, then one card per claim."""
    audit = results["audit"]
    counts = audit["counts"]
    rows = [
        (
            Cell(str(number), numeric=True),
            Cell(Markup("{}<br><small>{}</small>").format(item["claim"], item["location"])),
            Cell(Status(item["verdict"], _TONES[item["verdict"]])),
        )
        for number, item in enumerate(audit["items"], start=1)
    ]
    table = context.table(
        "The paper's claims and the toolbox's verdicts (details below).",
        ("#", "Claim (where in the paper)", "Verdict"),
        rows,
        widths=("6%", "78%", "16%"),
        compact=True,
    )
    details = tuple(
        Detail(
            title=f"{number}. {item['id']}",
            status=Status(item["verdict"], _TONES[item["verdict"]]),
            entries=(
                (
                    "Paper",
                    _with_equation(f"{item['claim']} ({item['location']})", item["claimed_latex"]),
                ),
                ("Derived", _with_equation(item["derived"], item["derived_latex"])),
                ("Evidence", item["evidence"]),
            ),
            anchor=f"audit-{item['id']}",
        )
        for number, item in enumerate(audit["items"], start=1)
    )
    overview = Callout(
        Markup(
            "Of {} claims, <strong>{} hold</strong>, <strong>{} fail</strong> and {} are "
            "ambiguous. Verdicts and evidence are computed at this design's gains; the "
            "switching-law items use the bounds section's bₑ per axis ({})."
        ).format(
            len(audit["items"]),
            counts["holds"],
            counts["fails"],
            counts["ambiguous"],
            ", ".join(
                f"{axis} {format_quantity(value, 'rad/s²')}"
                for axis, value in zip(AXIS_NAMES, audit["error_bounds"], strict=True)
            ),
        ),
        "warning" if counts["fails"] else "finding",
        "Audit result",
    )
    return SectionContext(
        key="audit",
        title="Paper audit",
        lead="Each claim of the paper as a checkable item: what it says, what the derivation "
        "gives, and the computed evidence.",
        blocks=(
            overview,
            table,
            Subsection("Claims in detail", details, anchor="sec-audit-details"),
        ),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """The failing claims, for the summary."""
    items = results["audit"]["items"]
    failing = [item["id"] for item in items if item["verdict"] == "fails"]
    if not failing:
        return [Markup("Paper audit: no claim fails.")]
    return [
        Markup("Paper audit: {} of {} claims fail ({}).").format(
            len(failing), len(items), ", ".join(failing)
        )
    ]


SECTION = Section(
    key="audit",
    title="Paper audit",
    compute=compute,
    render=render,
    stage="paper audit",
    findings=findings,
    compute_rank=1,
)
