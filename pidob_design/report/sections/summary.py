"""Section 1, summary: the design's parameters, the verdict table and the headline findings.

The verdicts are gathered from the other sections' ``checks``; each is one of the four verdicts
of :class:`pidob_design.design.requirements.Verdict` with its reason. A requirement of the design
file that no present capability evaluates is listed as "not evaluated", never as passed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.design.requirements import REQUIREMENTS, Verdict, limit_text
from pidob_design.display import (
    format_number,
    format_percent,
    format_quantity,
    format_vector,
)
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Cell,
    SectionContext,
    Status,
    Subsection,
    Text,
)
from pidob_design.report.context import RenderContext
from pidob_design.report.sections import (
    Section,
    SectionInputs,
    SectionOutcome,
    available_sections,
    section_usable,
)

__all__ = ["SECTION", "limiting_factor", "overall_verdict", "parameter_rows", "verdict_status"]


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
        requirement = REQUIREMENTS[name]
        item = by_id.get(name)
        found = item is not None
        requirements.append(
            {
                "id": name,
                "label": item["label"] if found else requirement.label,
                "unit": requirement.unit,
                "direction": requirement.direction,
                "basis": requirement.basis,
                "limit": limit,
                "verdict": item["verdict"] if found else Verdict.NOT_EVALUATED.value,
                "reason": item["reason"]
                if found
                else f"no section of this report computes it ({requirement.basis})",
                "evaluated": found and item["passed"] is not None,
                "value": item["value"] if found else None,
                "axis": item["axis"] if found else None,
                "run": item["run"] if found else None,
                "passed": item["passed"] if found else None,
                "margin": item["margin"] if found else None,
                "source": item["source"] if found else None,
            }
        )
    others = [item for item in checks if item["id"] not in REQUIREMENTS]

    def count(items: list[dict[str, Any]], verdict: Verdict) -> int:
        return sum(1 for item in items if item["verdict"] == verdict.value)

    return SectionOutcome(
        {
            "requirements": requirements,
            "checks": [],
            "other_checks": others,
            "requirements_passed": count(requirements, Verdict.PASS),
            "requirements_failed": count(requirements, Verdict.FAIL),
            "requirements_not_evaluated": count(requirements, Verdict.NOT_EVALUATED),
            "requirements_not_applicable": count(requirements, Verdict.NOT_APPLICABLE),
            "checks_failed": count(others, Verdict.FAIL),
            "checks_not_evaluated": count(others, Verdict.NOT_EVALUATED),
        }
    )


_STATUS = {
    Verdict.PASS.value: Status("pass", "pass"),
    Verdict.FAIL.value: Status("fail", "fail"),
    Verdict.NOT_EVALUATED.value: Status("not evaluated", "neutral"),
    Verdict.NOT_APPLICABLE.value: Status("not applicable", "info"),
}


def _step_cell(simulation: Mapping[str, Any], choice: Mapping[str, Any] | None) -> str:
    """The integration step: the resolved one, marked "auto" when chosen by accuracy."""
    if choice is not None and choice["source"] == "auto":
        return (
            f"{format_quantity(choice['step'], 's')} (auto, "
            f"≤ {format_quantity(choice['tolerance'], 'rad')})"
        )
    if simulation["step"] == "auto":
        return f"auto (≤ {format_quantity(simulation['tolerance'], 'rad')})"
    return format_quantity(simulation["step"], "s")


def verdict_status(verdict: str) -> Status:
    """Badge of one verdict (its word: "pass", "fail", "not evaluated", "not applicable")."""
    return _STATUS[verdict]


def parameter_rows(
    parameters: Mapping[str, Any], step_choice: Mapping[str, Any] | None = None
) -> list[tuple[str, str, str]]:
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
            f"{_step_cell(simulation, step_choice)}, {simulation['kinematics']}",
        ),
        (
            "Simulation",
            "Controller rate",
            format_quantity(simulation.get("sample_rate"), "Hz")
            if simulation.get("sample_rate")
            else "continuous",
        ),
        (
            "Vehicle",
            "Motor time constant (lag on the torque)",
            format_quantity((vehicle.get("rotor") or {}).get("motor_time_constant"), "s")
            if (vehicle.get("rotor") or {}).get("motor_time_constant")
            else "none",
        ),
        (
            "Simulation",
            "Gyro noise σ per sample",
            format_quantity(simulation["noise"]["gyro"], "rad/s")
            if simulation["noise"]["gyro"]
            else "none",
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
        if isinstance(item["value"], list):  # a measured interval (low, high); None is ∞
            low, high = item["value"]
            value = f"({format_number(low)}, {'∞' if high is None else format_number(high)})"
        else:
            value = format_quantity(item["value"], unit) if item["value"] is not None else "—"
        where = ", ".join(part for part in (item["run"], item["axis"]) if part)
        if item["value"] is not None and where:
            value += f" ({where})"
        label = item["label"]
        if item["verdict"] == Verdict.NOT_EVALUATED.value and item["reason"]:
            label = f"{label}: {item['reason']}"
        rows.append(
            (
                Cell(label),
                Cell(value, numeric=True),
                Cell(limit_text(item["limit"], item["direction"], unit), numeric=True),
                Cell(verdict_status(item["verdict"])),
                Cell(format_percent(item["margin"]), numeric=True),
            )
        )
    return context.table(
        "Requirements of the design file: value (the worst axis of every run the design "
        "defines), limit, verdict and margin.",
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
            if item["limit"] is not None and item["direction"] is not None:
                detail += f" (limit {limit_text(item['limit'], item['direction'], item['unit'])})"
        if item["note"]:
            detail = f"{detail}; {item['note']}" if detail else item["note"]
        if item["reason"] and item["reason"] not in detail:
            detail = f"{item['reason']}; {detail}" if detail else item["reason"]
        rows.append((Cell(item["label"]), Cell(verdict_status(item["verdict"])), Cell(detail)))
    return context.table(
        "Further checks computed by the toolbox.",
        ("Check", "Verdict", "Detail"),
        rows,
        widths=("46%", "14%", "40%"),
        compact=True,
    )


def overall_verdict(summary: Mapping[str, Any]) -> Callout:
    """The headline: how many requirements pass, and why each failing one fails."""
    failed, passed = summary["requirements_failed"], summary["requirements_passed"]
    missing = summary["requirements_not_evaluated"]
    total = len(summary["requirements"])
    if total == 0:
        return Callout("The design file states no requirements.", "note", "No requirements")
    parts = [f"{passed} of {total} requirements pass"]
    if failed:
        parts.append(f"{failed} fail")
    if missing:
        parts.append(f"{missing} not evaluated")
    text = ", ".join(parts) + "."
    for item in summary["requirements"]:
        if item["verdict"] == Verdict.FAIL.value:
            text += f" {item['label']} fails: {item['reason']}."
    for item in summary["requirements"]:
        if item["verdict"] == Verdict.NOT_EVALUATED.value:
            text += f" {item['label']} is not evaluated: {item['reason']}."
    if summary["checks_failed"]:
        text += f" {summary['checks_failed']} further check(s) fail."
    if summary["checks_not_evaluated"]:
        text += f" {summary['checks_not_evaluated']} further check(s) had nothing to compare."
    if failed or summary["checks_failed"]:
        return Callout(text, "warning", "Verdict: not acceptable as it stands")
    if missing:
        return Callout(text, "note", "Verdict: incomplete")
    return Callout(text, "finding", "Verdict: all requirements met")


def limiting_factor(results: Mapping[str, Any]) -> Callout | None:
    """The loop's limiting factor, one paragraph, with the torque saturation when it is active.

    From the loop section (:func:`~pidob_design.lti.loop.analyze_loop`): the factor (inertia
    model, motor lag or sample period) with the least headroom before instability. None when
    the report has no loop analysis.
    """
    if not section_usable(results, "loop"):
        return None
    loop = results["loop"]
    text = Markup("{}.").format(loop["limiting_text"][:1].upper() + loop["limiting_text"][1:])
    demand = loop.get("torque_demand") or {}
    saturated = [*demand.get("saturated_at_set_point", ()), *demand.get("saturated_initially", ())]
    if saturated:
        text = Markup("{} The loop analysis is linear about the set-point, and vehicle.max_torque "
                      "clips the torque on {}: see the loop section's notes.").format(
            text, ", ".join(dict.fromkeys(saturated))
        )  # fmt: skip
    return Callout(text, "note", "Loop limiting factor")


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Verdict, loop limiting factor, parameters, verdict table, further checks, findings."""
    summary = results["summary"]
    parameters = results["design"]["parameters"]
    findings: list[Text] = []
    for section in available_sections():
        if section_usable(results, section.key) and section.findings is not None:
            findings.extend(section.findings(results))
    blocks: list[Any] = [overall_verdict(summary)]
    limiting = limiting_factor(results)
    if limiting is not None:
        blocks.append(limiting)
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
        [
            (Cell(g), Cell(p), Cell(v, numeric=True))
            for g, p, v in parameter_rows(
                parameters, (results.get("model") or {}).get("step_choice")
            )
        ],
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
