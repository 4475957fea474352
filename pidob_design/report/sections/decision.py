"""The decision summary: one printed page that a design meeting can decide on.

It is computed after every other section, from their results only: the verdicts of the
requirements (the summary section), the loop analysis's limiting factor, the divergence counts
of the simulated campaigns, the guarantees of the bounds and the checks that could not be
evaluated. It states the verdict, the binding constraint, the margin to every requirement, the
open risks, the decision the meeting is asked to take and what would change the verdict.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from markupsafe import Markup

from pidob_design.design.requirements import Verdict, limit_text
from pidob_design.display import format_number, format_percent, format_quantity
from pidob_design.report.blocks import BulletList, Callout, Cell, Paragraph, SectionContext, Text
from pidob_design.report.context import RenderContext
from pidob_design.report.sections import (
    Section,
    SectionInputs,
    SectionOutcome,
    omitted_sections,
)
from pidob_design.report.sections.summary import verdict_status

__all__ = ["SECTION", "decision_summary"]

_CAMPAIGNS = (
    ("montecarlo", "design interval"),
    ("montecarlo_envelope", "envelope interval"),
)
"""Monte Carlo campaigns of the verification section and how the page names them."""


def _value_text(value: Any, unit: str) -> str:
    if isinstance(value, list):  # a measured interval (low, high); None is unbounded
        low, high = value
        return f"({'−∞' if low is None else format_number(low)}, " + (
            f"{'∞' if high is None else format_number(high)})"
        )
    return format_quantity(value, unit) if value is not None else "—"


def _where(item: Mapping[str, Any]) -> str:
    """ "mismatch run, pitch": the run (without its ε, which the verification section gives)
    and the axis that gave the worst value."""
    run = (item.get("run") or "").split(" (")[0]
    return ", ".join(part for part in (run, item.get("axis")) if part)


def _margins(requirements: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [
        {
            "id": item["id"],
            "label": item["label"],
            "value": item["value"],
            "unit": item["unit"],
            "limit": item["limit"],
            "direction": item["direction"],
            "margin": item["margin"],
            "verdict": item["verdict"],
            "where": _where(item),
        }
        for item in requirements
    ]


def _binding(requirements: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The evaluated requirement with the smallest margin (the most negative when failing)."""
    judged = [item for item in requirements if item["margin"] is not None]
    if not judged:
        return None
    item = min(judged, key=lambda entry: entry["margin"])
    return {
        "id": item["id"],
        "label": item["label"],
        "margin": item["margin"],
        "verdict": item["verdict"],
        "value": item["value"],
        "limit": item["limit"],
        "direction": item["direction"],
        "unit": item["unit"],
        "where": _where(item),
    }


def _loop_summary(results: Mapping[str, Any]) -> dict[str, Any] | None:
    loop = results.get("loop")
    if not loop or "unavailable" in loop or "axes" not in loop:
        return None
    lows = [axis["epsilon_stable"][0] for axis in loop["axes"].values()]
    highs = [axis["epsilon_stable"][1] for axis in loop["axes"].values()]
    return {
        "stable": loop["stable"],
        "limiting_text": loop.get("limiting_text", ""),
        "limiting_factor": loop.get("limiting_factor"),
        "epsilon_stable": [
            None if any(low is None for low in lows) else max(lows),
            None if any(high is None for high in highs) else min(highs),
        ],
        "phase_margin": min(
            (axis["phase_margin"] for axis in loop["axes"].values() if axis["phase_margin"]),
            default=None,
        ),
    }


def _covers(stable: Sequence[float | None], interval: Sequence[float]) -> bool:
    low, high = stable
    return (low is None or low < interval[0]) and (high is None or high > interval[1])


def _risks(results: Mapping[str, Any], loop: Mapping[str, Any] | None) -> list[str]:
    risks: list[str] = []
    verification = results.get("verification", {})
    for key, name in _CAMPAIGNS:
        campaign = verification.get(key)
        if not campaign or "diverged_count" not in campaign:
            continue
        count, total = (
            campaign["diverged_count"],
            campaign["diverged_count"] + campaign["survivor_count"],
        )
        low, high = campaign["epsilon_interval"]
        if count:
            first = campaign["divergence"][0] if campaign.get("divergence") else None
            causes = ", ".join(f"{cause} {n}" for cause, n in campaign["divergence_causes"].items())
            text = (
                f"Divergence: {count} of {total} Monte Carlo runs over the {name} ε ∈ "
                f"[{format_number(low)}, {format_number(high)}] diverged ({causes})"
            )
            if first is not None:
                text += (
                    f"; the first, sample {first['sample']}, on {first['axis']} at "
                    f"t = {format_quantity(first['at'], 's')}"
                )
            risks.append(text + ". Their statistics are left out of the percentiles.")
        worst = campaign.get("worst_case")
        limit = results["design"]["parameters"].get("requirements", {}).get("max_attitude_error")
        if worst and limit and worst["max_error_after_transient"] > limit:
            risks.append(
                f"Worst surviving run over the {name} ε ∈ [{format_number(low)}, "
                f"{format_number(high)}] (sample {worst['sample']}, {worst['axis']}): late "
                f"error {format_quantity(worst['max_error_after_transient'], 'rad')}, "
                f"{format_number(worst['max_error_after_transient'] / limit, 3)}× the limit."
            )
    for run in ("nominal", "mismatch"):
        data = verification.get(run)
        if data and data.get("diverged"):
            risks.append(
                f"The {run} run diverges at t = {format_quantity(data['diverged_at'], 's')}: "
                f"{data['divergence_reason']}."
            )
    bounds = results.get("bounds", {})
    if bounds and "unavailable" not in bounds and bounds.get("guaranteed") is False:
        broken = sorted(
            {item for items in bounds.get("broken_assumptions", {}).values() for item in items}
        )
        risks.append(
            "No guaranteed bound: the design breaks the bounds' assumptions ("
            + (", ".join(broken) or "see the bounds section")
            + "); the bounds are estimates."
        )
    if loop is not None:
        mismatch = results["design"]["parameters"]["mismatch"]
        stable = loop["epsilon_stable"]
        interval_text = (
            f"ε ∈ ({'−∞' if stable[0] is None else format_number(stable[0])}, "
            f"{'∞' if stable[1] is None else format_number(stable[1])})"
        )
        if not loop["stable"]:
            risks.append("The linearised loop is unstable at the design point.")
        elif not _covers(stable, mismatch["interval"]):
            risks.append(
                f"The loop is stable only for {interval_text}, which does not cover the design "
                "interval of the inertia-model error "
                f"[{format_number(mismatch['interval'][0])}, "
                f"{format_number(mismatch['interval'][1])}]."
            )
        elif not _covers(stable, mismatch["envelope_interval"]):
            risks.append(
                f"The loop is stable only for {interval_text}: part of the envelope interval "
                f"[{format_number(mismatch['envelope_interval'][0])}, "
                f"{format_number(mismatch['envelope_interval'][1])}] is unstable."
            )
    summary = results.get("summary", {})
    for item in summary.get("other_checks", []):
        if item["verdict"] == Verdict.FAIL.value:
            risks.append(f"Check failed: {item['label']} ({item['reason']}).")
    for item in summary.get("other_checks", []):
        if item["verdict"] == Verdict.NOT_EVALUATED.value:
            risks.append(f"Not evaluated: {item['label']} ({item['reason']}).")
    return risks


def _changes(
    requirements: Sequence[Mapping[str, Any]],
    binding: Mapping[str, Any] | None,
    loop: Mapping[str, Any] | None,
) -> list[str]:
    changes: list[str] = []
    for item in requirements:
        if item["verdict"] != Verdict.FAIL.value or not isinstance(item["value"], int | float):
            continue
        value, limit = float(item["value"]), float(item["limit"])
        change = (limit - value) / abs(value) if value else None
        changes.append(
            f"{item['label']} passes if its worst value ({_value_text(value, item['unit'])}, "
            f"{_where(item)}) meets the limit {limit_text(limit, item['direction'], item['unit'])}"
            + (f": a change of {format_percent(change)}." if change is not None else ".")
        )
    passing = [
        item
        for item in requirements
        if item["verdict"] == Verdict.PASS.value and item["margin"] is not None
    ]
    if passing:
        closest = min(passing, key=lambda entry: entry["margin"])
        changes.append(
            f"{closest['label']}, the closest passing requirement, fails if its worst value "
            f"({_value_text(closest['value'], closest['unit'])}) loses its margin of "
            f"{format_percent(closest['margin'])}."
        )
    for item in requirements:
        if item["verdict"] == Verdict.NOT_EVALUATED.value:
            changes.append(f"Evaluating {item['label']} may change the verdict ({item['reason']}).")
    if binding is None and not changes:
        changes.append("Stating requirements in the design file: without them there is no verdict.")
    return changes


def _verdict(summary: Mapping[str, Any]) -> str:
    if not summary["requirements"]:
        return "no requirements"
    if summary["requirements_failed"]:
        return "not acceptable"
    if summary["requirements_not_evaluated"]:
        return "incomplete"
    return "acceptable"


def _decision(verdict: str, summary: Mapping[str, Any], risks: Sequence[str]) -> str:
    failing = [
        item["label"] for item in summary["requirements"] if item["verdict"] == Verdict.FAIL.value
    ]
    missing = [
        item["label"]
        for item in summary["requirements"]
        if item["verdict"] == Verdict.NOT_EVALUATED.value
    ]
    if verdict == "not acceptable":
        return (
            "Reject the design as it stands and ask for a retune, or accept a recorded waiver "
            "for: " + "; ".join(failing) + "."
        )
    if verdict == "incomplete":
        return (
            "Hold the approval until these requirements are evaluated: " + "; ".join(missing) + "."
        )
    if verdict == "no requirements":
        return "Agree the requirements the design must meet; this report can then judge it."
    if risks:
        return (
            f"Approve the design for the next stage, accepting the {len(risks)} open risk(s) "
            "listed, or ask for the work that closes them."
        )
    return "Approve the design for the next stage."


def decision_summary(results: Mapping[str, Any]) -> dict[str, Any]:
    """The decision summary of a computed report (JSON-ready).

    Parameters
    ----------
    results : Mapping
        The report's results so far, with the summary section's requirement verdicts.

    Returns
    -------
    dict
        ``verdict`` ("acceptable", "not acceptable", "incomplete", "no requirements"),
        ``counts``, ``margins``, ``binding``, ``loop``, ``risks``, ``decision``, ``changes``
        and ``omitted_sections``.
    """
    summary = results["summary"]
    requirements = summary["requirements"]
    verdict = _verdict(summary)
    loop = _loop_summary(results)
    binding = _binding(requirements)
    risks = _risks(results, loop)
    return {
        "verdict": verdict,
        "counts": {
            "passed": summary["requirements_passed"],
            "failed": summary["requirements_failed"],
            "not_evaluated": summary["requirements_not_evaluated"],
            "not_applicable": summary["requirements_not_applicable"],
            "total": len(requirements),
        },
        "margins": _margins(requirements),
        "binding": binding,
        "loop": loop,
        "risks": risks,
        "decision": _decision(verdict, summary, risks),
        "changes": _changes(requirements, binding, loop),
        "omitted_sections": list(results.get("omitted_sections", [])),
    }


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Gather the other sections' results and decide what the page says."""
    design = inputs.design
    results: dict[str, Any] = {
        key: outcome.results for key, outcome in inputs.outcomes.items() if key != "decision"
    }
    results["design"] = {"parameters": design.to_dict()}
    results["omitted_sections"] = omitted_sections(design)
    return SectionOutcome(decision_summary(results))


_TONES = {
    "acceptable": ("finding", "Verdict: acceptable"),
    "not acceptable": ("warning", "Verdict: not acceptable as it stands"),
    "incomplete": ("note", "Verdict: incomplete"),
    "no requirements": ("note", "Verdict: none (no requirements stated)"),
}


def _headline(decision: Mapping[str, Any]) -> Callout:
    counts = decision["counts"]
    parts = [f"{counts['passed']} of {counts['total']} requirements pass"]
    if counts["failed"]:
        parts.append(f"{counts['failed']} fail")
    if counts["not_evaluated"]:
        parts.append(f"{counts['not_evaluated']} not evaluated")
    text: Text = ", ".join(parts) + "."
    binding = decision["binding"]
    if binding is not None:
        text += (
            f" Binding constraint: {binding['label']}, "
            f"{_value_text(binding['value'], binding['unit'])}"
            + (f" ({binding['where']})" if binding["where"] else "")
            + f" against {limit_text(binding['limit'], binding['direction'], binding['unit'])}, "
            f"margin {format_percent(binding['margin'])}."
        )
    loop = decision["loop"]
    if loop is not None and loop["limiting_text"]:
        text += f" Limiting factor of the loop: {loop['limiting_text']}."
    tone, title = _TONES[decision["verdict"]]
    return Callout(text, tone, title)  # type: ignore[arg-type]


def _margin_table(decision: Mapping[str, Any], context: RenderContext):
    rows = [
        (
            Cell(item["label"]),
            Cell(
                _value_text(item["value"], item["unit"])
                + (f" ({item['where']})" if item["where"] and item["value"] is not None else ""),
                numeric=True,
            ),
            Cell(limit_text(item["limit"], item["direction"], item["unit"]), numeric=True),
            Cell(format_percent(item["margin"]), numeric=True),
            Cell(verdict_status(item["verdict"])),
        )
        for item in decision["margins"]
    ]
    return context.table(
        "Margin to every requirement: the worst value over every axis and run the design "
        "defines; margin = slack / |limit| (+ inside, − outside).",
        ("Requirement", "Worst value (where)", "Limit", "Margin", "Verdict"),
        rows,
        widths=("33%", "30%", "14%", "11%", "12%"),
        compact=True,
    )


def _heading(text: str) -> Paragraph:
    return Paragraph(Markup('<strong class="decision-heading">{}</strong>').format(text))


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """The one-page decision summary."""
    decision = results["decision"]
    blocks: list[Any] = [_headline(decision)]
    blocks.append(_heading("The decision asked of the meeting"))
    blocks.append(Paragraph(decision["decision"]))
    if decision["margins"]:
        blocks.append(_margin_table(decision, context))
    blocks.append(_heading("Open risks"))
    blocks.append(
        BulletList(tuple(decision["risks"]))
        if decision["risks"]
        else Paragraph("None found by the analyses of this report.")
    )
    blocks.append(_heading("What would change the verdict"))
    blocks.append(BulletList(tuple(decision["changes"])))
    omitted = decision["omitted_sections"]
    if omitted:
        blocks.append(
            Paragraph(
                Markup(
                    '<span class="decision-note">Left out, as the design file does not list '
                    "them under <code>[report] sections</code>: {}.</span>"
                ).format("; ".join(item["label"] for item in omitted))
            )
        )
    return SectionContext(
        key="decision",
        title="Decision summary",
        blocks=tuple(blocks),
    )


SECTION = Section(
    key="decision",
    title="Decision summary",
    compute=compute,
    render=render,
    compute_last=True,
    compute_rank=1,
    stage="decision summary",
)
