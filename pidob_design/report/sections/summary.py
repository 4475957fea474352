"""Section 1, summary: the design's parameters, the verdict table and the headline findings.

The verdicts are gathered from the other sections' ``checks``; a requirement of the design file
that no present capability evaluates is listed as "not evaluated", never as passed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Cell,
    SectionContext,
    Status,
    Subsection,
    Text,
)
from pidob_design.report.checks import REQUIREMENTS
from pidob_design.report.context import RenderContext
from pidob_design.report.formatting import (
    format_number,
    format_percent,
    format_quantity,
    format_vector,
)
from pidob_design.report.sections import (
    Section,
    SectionInputs,
    SectionOutcome,
    available_sections,
    section_usable,
)

__all__ = ["SECTION", "overall_verdict", "parameter_rows", "verdict_status"]


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Match the design's requirements with the verdicts the other sections computed."""
    checks = [
        item
        for key, outcome in inputs.outcomes.items()
        if key != "summary"
        for item in outcome.results.get("checks", [])
    ]
    by_id = {item["id"]: item for item in checks}
    requirements = []
    for name, limit in inputs.design.requirements.active().items():
        info = REQUIREMENTS[name]
        item = by_id.get(name)
        requirements.append(
            {
                "id": name,
                "label": info.label,
                "unit": info.unit,
                "direction": info.direction,
                "limit": limit,
                "evaluated": item is not None,
                "value": None if item is None else item["value"],
                "axis": None if item is None else item["axis"],
                "passed": None if item is None else item["passed"],
                "margin": None if item is None else item["margin"],
                "source": None if item is None else item["source"],
            }
        )
    others = [item for item in checks if item["id"] not in REQUIREMENTS]
    evaluated = [item for item in requirements if item["evaluated"]]
    return SectionOutcome(
        {
            "requirements": requirements,
            "checks": [],
            "other_checks": others,
            "requirements_passed": sum(1 for item in evaluated if item["passed"]),
            "requirements_failed": sum(1 for item in evaluated if not item["passed"]),
            "requirements_not_evaluated": len(requirements) - len(evaluated),
            "checks_failed": sum(1 for item in others if item["passed"] is False),
        }
    )


def verdict_status(passed: bool | None, evaluated: bool = True) -> Status:
    """Badge of one verdict."""
    if not evaluated:
        return Status("not evaluated", "neutral")
    if passed is None:
        return Status("info", "info")
    return Status("pass", "pass") if passed else Status("fail", "fail")


def parameter_rows(parameters: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """(group, parameter, value) rows describing a resolved design."""
    vehicle = parameters["vehicle"]
    observer = parameters["observer"]
    controller = parameters["controller"]
    disturbance = parameters["disturbance"]
    mismatch = parameters["mismatch"]
    simulation = parameters["simulation"]
    montecarlo = parameters["montecarlo"]
    alpha = controller["alpha"]
    rows = [
        ("Vehicle", "Inertia J (roll, pitch, yaw)", format_vector(vehicle["inertia"], "kg·m²")),
        (
            "Vehicle",
            "Arm length, layout",
            f"{format_quantity(vehicle.get('arm_length'), 'm')}, “{vehicle['configuration']}”",
        ),
        (
            "Vehicle",
            "Mass",
            format_quantity(vehicle.get("mass"), "kg") if vehicle.get("mass") else "not given",
        ),
        ("Observer", "k₁ (roll, pitch, yaw)", format_vector(observer["k1"], "1/s")),
        ("Observer", "k₂ (roll, pitch, yaw)", format_vector(observer["k2"], "1/s²")),
    ]
    scaling = observer.get("scaling")
    if scaling:
        rows.append(
            (
                "Observer",
                "Scaling law",
                f"{scaling['law']}, ρ = {format_number(scaling['rho'])}, "
                f"k₁⁰ = {format_vector(scaling['k1_base'])}, "
                f"k₂⁰ = {format_vector(scaling['k2_base'])}",
            )
        )
    rows += [
        (
            "Controller",
            "α₁ … α₆",
            ", ".join(format_number(value) for value in alpha) + "\u00a01/s",
        ),
        ("Controller", "Law", controller["law"]),
    ]
    if controller["law"] == "switching":
        rows.append(
            (
                "Controller",
                "β, variant",
                f"{format_vector(controller['beta'], 'rad/s²')}, {controller['switching']}",
            )
        )
    bound = disturbance.get("rate_bound")
    rows += [
        ("Disturbance", "Model", disturbance["model"]),
        (
            "Disturbance",
            "Rate bound b_ζ",
            format_vector(bound, "rad/s³") if bound else "estimated over the state envelope",
        ),
        (
            "Mismatch",
            "ε interval (Monte Carlo), envelope",
            "U({}, {}), U({}, {})".format(
                *(format_number(v) for v in (*mismatch["interval"], *mismatch["envelope_interval"]))
            ),
        ),
        (
            "Simulation",
            "Duration, step, kinematics",
            f"{format_quantity(simulation['duration'], 's')}, "
            f"{format_quantity(simulation['step'], 's')}, {simulation['kinematics']}",
        ),
        (
            "Simulation",
            "Controller rate",
            format_quantity(simulation.get("sample_rate"), "Hz")
            if simulation.get("sample_rate")
            else "continuous",
        ),
        (
            "Monte Carlo",
            "Samples, seed",
            f"{montecarlo['samples']}, seed {montecarlo['seed']}",
        ),
    ]
    return rows


def _verdict_table(summary: Mapping[str, Any], context: RenderContext):
    rows = []
    for item in summary["requirements"]:
        unit = item["unit"]
        value = format_quantity(item["value"], unit) if item["evaluated"] else "—"
        if item["evaluated"] and item["axis"]:
            value += f" ({item['axis']})"
        bound = "≥" if item["direction"] == "min" else "≤"
        rows.append(
            (
                Cell(item["label"]),
                Cell(value, numeric=True),
                Cell(f"{bound} {format_quantity(item['limit'], unit)}", numeric=True),
                Cell(verdict_status(item["passed"], item["evaluated"])),
                Cell(format_percent(item["margin"]), numeric=True),
            )
        )
    return context.table(
        "Requirements of the design file: value (worst axis), limit, verdict and margin.",
        ("Requirement", "Value", "Limit", "Verdict", "Margin"),
        rows,
        widths=("36%", "20%", "17%", "13%", "14%"),
        notes="Margin = slack / |limit|: how far the worst axis is inside (+) or outside (−) "
        "the limit.",
    )


def _checks_table(summary: Mapping[str, Any], context: RenderContext):
    rows = []
    for item in summary["other_checks"]:
        detail = ""
        if item["value"] is not None:
            detail = format_quantity(item["value"], item["unit"])
            if item["limit"] is not None:
                bound = "≥" if item["direction"] == "min" else "≤"
                detail += f" (limit {bound} {format_quantity(item['limit'], item['unit'])})"
        if item["note"]:
            detail = f"{detail}; {item['note']}" if detail else item["note"]
        rows.append((Cell(item["label"]), Cell(verdict_status(item["passed"])), Cell(detail)))
    return context.table(
        "Further checks computed by the toolbox.",
        ("Check", "Verdict", "Detail"),
        rows,
        widths=("46%", "14%", "40%"),
        compact=True,
    )


def overall_verdict(summary: Mapping[str, Any]) -> Callout:
    failed, passed = summary["requirements_failed"], summary["requirements_passed"]
    missing = summary["requirements_not_evaluated"]
    total = failed + passed + missing
    if total == 0:
        return Callout("The design file states no requirements.", "note", "No requirements")
    parts = [f"{passed} of {total} requirements pass"]
    if failed:
        parts.append(f"{failed} fail")
    if missing:
        parts.append(f"{missing} not evaluated")
    text = ", ".join(parts) + "."
    if summary["checks_failed"]:
        text += f" {summary['checks_failed']} further check(s) fail."
    if failed or summary["checks_failed"]:
        return Callout(text, "warning", "Verdict: not acceptable as it stands")
    if missing:
        return Callout(text, "note", "Verdict: incomplete")
    return Callout(text, "finding", "Verdict: all requirements met")


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Verdict, parameters, verdict table, further checks and findings."""
    summary = results["summary"]
    parameters = results["design"]["parameters"]
    findings: list[Text] = []
    for section in available_sections():
        if section_usable(results, section.key) and section.findings is not None:
            findings.extend(section.findings(results))
    blocks: list[Any] = [overall_verdict(summary)]
    verdicts: list[Any] = []
    if summary["requirements"]:
        verdicts.append(_verdict_table(summary, context))
    if summary["other_checks"]:
        verdicts.append(_checks_table(summary, context))
    if verdicts:
        blocks.append(Subsection("Verdicts", tuple(verdicts), anchor="sec-summary-verdicts"))
    if findings:
        blocks.append(
            Subsection(
                "Headline findings", (BulletList(tuple(findings)),), anchor="sec-summary-findings"
            )
        )
    parameter_table = context.table(
        "Design parameters (resolved: preset, file, overrides and defaults).",
        ("Group", "Parameter", "Value"),
        [(Cell(g), Cell(p), Cell(v, numeric=True)) for g, p, v in parameter_rows(parameters)],
        widths=("16%", "36%", "48%"),
        compact=True,
    )
    blocks.append(
        Subsection("Design parameters", (parameter_table,), anchor="sec-summary-parameters")
    )
    return SectionContext(
        key="summary",
        title="Summary",
        lead=Markup("Does this design meet its requirements, and what should a reviewer know?"),
        blocks=tuple(blocks),
    )


SECTION = Section(
    key="summary",
    title="Summary",
    compute=compute,
    render=render,
    compute_last=True,
    stage="summary",
)
