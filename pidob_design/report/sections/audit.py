"""Section 8, paper audit: each claim of the paper, the derived result, the verdict, the evidence.

The verdicts and the evidence are computed by :func:`pidob_design.symbolic.audit.audit_paper`
at this design's gains and initial state; with the bounds section present, the switching-law
item uses its guaranteed bound b_e on the estimation error.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.report.blocks import Callout, Cell, Detail, SectionContext, Status, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.formatting import format_quantity
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.symbolic.audit import audit_paper

__all__ = ["SECTION", "audit_error_bound"]

_TONES = {"holds": "pass", "fails": "fail", "ambiguous": "warn"}


def audit_error_bound(outcomes: Mapping[str, SectionOutcome]) -> tuple[float, str]:
    """b_e for the switching-law item: the bounds section's guaranteed bound, else 0.

    Returns the value in rad/s² and where it came from.
    """
    bounds = outcomes.get("bounds")
    if bounds is not None:
        value = bounds.results.get("switching_error_bound")
        if value is not None:
            return float(value), "the largest guaranteed |e| bound of the bounds section"
    return 0.0, "the case most favourable to the paper"


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Audit the paper at this design's gains and initial state."""
    design = inputs.design
    error_bound, basis = audit_error_bound(inputs.outcomes)
    options: dict[str, Any] = {}
    rotor = design.vehicle.rotor
    if rotor is not None:
        options["rotor"] = (rotor.thrust_coefficient, rotor.radius, rotor.air_density)
    report = audit_paper(
        design.observer.k1,
        design.observer.k2,
        beta=design.controller.beta,
        error_bound=error_bound,
        initial_attitude=design.simulation.initial_attitude,
        initial_rates=design.simulation.initial_rates,
        target=design.simulation.target,
        **options,
    )
    data = report.to_dict()
    data["error_bound"] = error_bound
    data["error_bound_basis"] = basis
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
                ("Paper", f"{item['claim']} ({item['location']})"),
                ("Derived", item["derived"]),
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
            "switching-law item uses b_e = {}, {}."
        ).format(
            len(audit["items"]),
            counts["holds"],
            counts["fails"],
            counts["ambiguous"],
            format_quantity(audit["error_bound"], "rad/s²"),
            audit["error_bound_basis"],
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
)
