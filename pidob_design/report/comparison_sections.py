"""The sections of a comparison page: what differs, the candidates, what separates them.

"Better" is said only where a requirement or a margin separates the designs (see
:mod:`pidob_design.report.comparison_rows`); elsewhere the page shows each design's signed
difference to design A.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from markupsafe import Markup

from pidob_design.design.requirements import limit_text
from pidob_design.display import format_number, format_percent, format_quantity
from pidob_design.report.blocks import Callout, Cell, Paragraph, SectionContext, Status
from pidob_design.report.comparison_rows import format_parameter
from pidob_design.report.context import RenderContext
from pidob_design.report.sections import section_usable

__all__ = ["COMPARISON_SECTIONS", "ComparisonSection", "format_parameter"]


@dataclass(frozen=True)
class ComparisonSection:
    """One section of the comparison page, present when ``applies(results)``."""

    key: str
    title: str
    render: Callable[[Mapping[str, Any], RenderContext], SectionContext]
    requires: tuple[str, ...] = ()

    def applies(self, results: Mapping[str, Any]) -> bool:
        """Whether every design has every section this one needs."""
        return all(
            section_usable(design, key)
            for design in results["designs"].values()
            for key in self.requires
        )


def _labels(results: Mapping[str, Any]) -> list[str]:
    return list(results.get("labels") or results["designs"])


def _names(results: Mapping[str, Any]) -> dict[str, str]:
    return {label: results["designs"][label]["design"]["name"] for label in _labels(results)}


def _widths(first: int, labels: Sequence[str], last: int = 0) -> tuple[str, ...]:
    """Column widths (percent of the text block) for a label column, N designs, a last one."""
    share = (100 - first - last) / len(labels)
    return (f"{first}%", *(f"{share:.1f}%" for _ in labels), *((f"{last}%",) if last else ()))


def _signed(value: float | None, unit: str = "") -> str:
    if value is None:
        return "—"
    text = format_quantity(abs(value), unit)
    return ("+" if value > 0 else "−" if value < 0 else "±") + text


def _comparability(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    comparison = results["comparison"]
    labels = _labels(results)
    names = _names(results)
    blocks: list[Any] = []
    if comparison["notices"]:
        blocks.append(
            Callout(
                Markup("<br>").join(comparison["notices"]),
                "warning",
                "These designs do not share every condition",
            )
        )
        rows = []
        for item in comparison["differences"]:
            for key in item["keys"]:
                rows.append(
                    (
                        Cell(item["aspect"]),
                        Cell(Markup('<span class="mono">{}</span>').format(key)),
                        *(
                            Cell(format_parameter(item["values"][key].get(label)), highlight=True)
                            for label in labels
                        ),
                    )
                )
        blocks.append(
            context.table(
                "Where the designs differ beyond their gains and controller.",
                ("Aspect", "Parameter", *(f"{label}: {names[label]}" for label in labels)),
                rows,
                widths=("14%", "22%", *_widths(36, labels)[1:]),
                compact=True,
            )
        )
    else:
        blocks.append(
            Callout(
                "The designs share vehicle, scenario, sampling, noise, Monte Carlo settings and "
                "requirement limits: every result below compares like for like.",
                "finding",
                "Like for like",
            )
        )
    return SectionContext(
        "comparability",
        "What the designs share",
        tuple(blocks),
        lead="A ranking means something only between designs judged under the same conditions.",
    )


def _verdict_word(summary: Mapping[str, Any]) -> Status:
    if not summary["requirements"]:
        return Status("no requirements", "neutral")
    if summary["requirements_failed"]:
        return Status("not acceptable", "fail")
    if summary["requirements_not_evaluated"]:
        return Status("incomplete", "neutral")
    return Status("acceptable", "pass")


def _candidates(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    labels = _labels(results)
    rows = []
    for label in labels:
        data = results["designs"][label]
        summary = data["summary"]
        decision = data.get("decision", {})
        binding = decision.get("binding")
        loop = decision.get("loop")
        rows.append(
            (
                Cell(f"{label}: {data['design']['name']}"),
                Cell(_verdict_word(summary)),
                Cell(
                    f"{summary['requirements_passed']} / {summary['requirements_failed']} / "
                    f"{summary['requirements_not_evaluated']}",
                    numeric=True,
                ),
                Cell(
                    f"{binding['label']} ({format_percent(binding['margin'])})" if binding else "—"
                ),
                Cell(loop["limiting_text"] if loop and loop["limiting_text"] else "—"),
            )
        )
    table = context.table(
        "The candidates: verdict, requirements passed / failed / not evaluated, the binding "
        "requirement (smallest margin) and the loop's limiting factor.",
        ("Design", "Verdict", "Pass / fail / n.e.", "Binding requirement", "Limiting factor"),
        rows,
        widths=("18%", "13%", "11%", "26%", "32%"),
        compact=True,
    )
    descriptions = [
        Paragraph(
            Markup("<strong>{}:</strong> {}").format(
                label, results["designs"][label]["design"]["description"] or "(no description)"
            )
        )
        for label in labels
    ]
    return SectionContext("candidates", "Candidates", (table, *descriptions))


def _requirements(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    labels = _labels(results)
    rows = []
    separated = 0
    for item in results["comparison"]["requirements"]:
        cells = [Cell(item["label"])]
        for label in labels:
            entry = item["entries"][label]
            text = (
                format_quantity(entry["value"], item["unit"])
                if entry["value"] is not None and not isinstance(entry["value"], list)
                else "—"
            )
            limit = limit_text(entry["limit"], item["direction"], item["unit"])
            cells.append(
                Cell(
                    Markup("{} <small>({}{}; {})</small>").format(
                        text, limit, "" if entry["own_limit"] else " *", entry["verdict"]
                    ),
                    numeric=True,
                    highlight=label in item["better"],
                )
            )
        if item["better"]:
            separated += 1
            outcome = "better: " + ", ".join(item["better"]) + " (pass where others fail)"
        else:
            differences = [
                f"{label} − A: {_signed(value, item['unit'])}"
                for label, value in item["difference"].items()
            ]
            reason = item["why_not_comparable"] or "no requirement separates them"
            outcome = "; ".join(differences) + f" ({reason})"
        cells.append(Cell(outcome))
        rows.append(tuple(cells))
    table = context.table(
        "Every requirement of any design, per design: worst value (limit; verdict). "
        "Highlighted: the designs the requirement separates.",
        ("Requirement", *labels, "Separation or signed difference"),
        rows,
        widths=_widths(24, labels, 30),
        compact=True,
        notes="* limit taken from another design's file (this design states none). Where "
        "both pass or both fail, neither is called better: the signed difference to A is shown.",
    )
    lead = Markup("A requirement separates the designs in {} of {} rows.").format(
        separated, len(results["comparison"]["requirements"])
    )
    return SectionContext("requirements", "Requirements", (table,), lead=lead)


def _loop(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    loop = results["comparison"]["loop"]
    labels = loop["designs"]
    rows = []
    for item in loop["rows"]:
        rows.append(
            (
                Cell(item["label"]),
                Cell(item["unit"]),
                *(Cell(format_number(item["values"][label]), numeric=True) for label in labels),
                Cell(
                    "; ".join(
                        f"{label} − A: {_signed(value)}"
                        for label, value in item["difference"].items()
                    )
                ),
            )
        )
    rows.append(
        (
            Cell("Loop stable at the design point"),
            Cell(""),
            *(
                Cell(
                    Status("stable", "pass")
                    if loop["stable"][label]
                    else Status("unstable", "fail"),
                    highlight=label in loop["better"],
                )
                for label in labels
            ),
            Cell(""),
        )
    )
    rows.append(
        (
            Cell("Stable over the design interval of ε"),
            Cell(""),
            *(
                Cell(
                    "yes" if loop["covers_design_interval"][label] else "no",
                    highlight=label in loop["better"],
                )
                for label in labels
            ),
            Cell(""),
        )
    )
    table = context.table(
        "Loop margins, worst axis (loop broken at the torque input), with the signed "
        "difference to A.",
        ("Quantity", "Unit", *labels, "Signed difference"),
        rows,
        widths=("28%", "8%", *_widths(36, labels, 26)[1:]),
        compact=True,
    )
    verdict = (
        Paragraph(
            Markup("<strong>Separated:</strong> {} ({}).").format(
                ", ".join(loop["better"]), loop["better_reason"]
            )
        )
        if loop["better"]
        else Paragraph(
            "No margin separates the designs: every loop is stable and each tolerates the same "
            "part of its design interval, so only the signed differences are given."
        )
    )
    limiting = [
        Paragraph(Markup("<strong>{}:</strong> limiting factor: {}.").format(label, text or "—"))
        for label, text in loop["limiting"].items()
    ]
    return SectionContext("loop", "Loop margins", (table, verdict, *limiting))


_MONTECARLO_ROWS: tuple[
    tuple[str, Callable[[Mapping[str, Any]], str], Callable[[Mapping[str, Any]], bool]], ...
] = (
    (
        "ε interval, samples",
        lambda entry: "[{}, {}], {}".format(
            format_number(entry["epsilon_interval"][0]),
            format_number(entry["epsilon_interval"][1]),
            entry["samples"],
        ),
        lambda entry: False,
    ),
    (
        "diverged runs",
        lambda entry: f"{entry['diverged']} of {entry['samples']}",
        lambda entry: bool(entry["diverged"]),
    ),
    (
        "95th percentile of the late error, worst axis",
        lambda entry: format_quantity(entry["p95_worst_axis"], "rad"),
        lambda entry: False,
    ),
    (
        "worst surviving run, late error",
        lambda entry: format_quantity(entry["worst_case"], "rad"),
        lambda entry: False,
    ),
)
"""The Monte Carlo rows of the comparison: quantity, its text from a campaign's summary, and
whether it is highlighted (a diverged run)."""


def _montecarlo(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    data = results["comparison"]["montecarlo"]
    labels = data["designs"]
    names = {"montecarlo": "design interval", "montecarlo_envelope": "envelope interval"}
    rows = []
    for key, name in names.items():
        campaigns = [data["campaigns"][label].get(key) for label in labels]
        if not any(campaigns):
            continue
        for quantity, text, highlight in _MONTECARLO_ROWS:
            rows.append(
                (
                    Cell(f"{name}: {quantity}"),
                    *(
                        Cell(
                            text(entry) if entry else "—",
                            numeric=True,
                            highlight=bool(entry and highlight(entry)),
                        )
                        for entry in campaigns
                    ),
                )
            )
    table = context.table(
        "Monte Carlo over the observer's inertia-model error ε: statistics over the runs that "
        "did not diverge, and the divergence count beside them (highlighted where any "
        "diverged).",
        ("Quantity", *labels),
        rows,
        widths=_widths(40, labels),
        compact=True,
    )
    return SectionContext("montecarlo", "Monte Carlo and divergence", (table,))


def _guarantees(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    data = results["comparison"]["guarantees"]
    labels = data["designs"]
    rows = [
        (
            Cell("The bounds are"),
            *(
                Cell(
                    Status("guaranteed", "pass")
                    if data["bounds"][label]["guaranteed"]
                    else Status("estimates", "warn")
                )
                for label in labels
            ),
        ),
        (
            Cell("Assumptions the design breaks"),
            *(
                Cell(", ".join(data["bounds"][label]["broken_assumptions"]) or "none")
                for label in labels
            ),
        ),
        (
            Cell("Attitude-error bound (roll, pitch, yaw)"),
            *(
                Cell(
                    ", ".join(
                        format_number(value) for value in data["bounds"][label]["attitude_bound"]
                    )
                    + "\u00a0rad",
                    numeric=True,
                )
                for label in labels
            ),
        ),
    ]
    table = context.table(
        "Guarantees of the paper's bounds (eqs. 11–13) on each design: a bound whose "
        "assumptions the design breaks is an estimate, not a guarantee.",
        ("Bound", *labels),
        rows,
        widths=_widths(34, labels),
        compact=True,
    )
    return SectionContext("guarantees", "Guarantees", (table,))


def _parameters(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    labels = _labels(results)
    rows = results["comparison"]["parameters"]
    differing = [row for row in rows if row["differs"]]
    table = context.table(
        "Parameters that differ between the designs.",
        ("Parameter", *labels),
        [
            (
                Cell(Markup('<span class="mono">{}</span>').format(row["key"])),
                *(Cell(format_parameter(row["values"].get(label))) for label in labels),
            )
            for row in differing
        ],
        widths=_widths(34, labels),
        compact=True,
        notes=f"{len(rows) - len(differing)} further parameters are identical.",
    )
    return SectionContext(
        "parameters",
        "Parameter differences",
        (table,) if differing else (Paragraph("The designs have identical parameters."),),
        lead=f"{len(differing)} of {len(rows)} resolved parameters differ.",
    )


def _observer(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    blocks = [
        context.figure(key) for key in ("compare-poles", "compare-bode") if context.has_figure(key)
    ]
    return SectionContext("observer", "Observer analysis", tuple(blocks))


def _time(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    blocks = [context.figure("compare-time")] if context.has_figure("compare-time") else []
    return SectionContext("time", "Time responses", tuple(blocks))


def _provenance(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    labels = _labels(results)
    provenance = [results["designs"][label]["provenance"] for label in labels]
    items = [
        ("Design file", [item["origin"] for item in provenance]),
        ("SHA-256", [item["design_sha256"][:16] + "…" for item in provenance]),
        ("Overrides", [", ".join(item["overrides"]) or "none" for item in provenance]),
        ("Commit", [(item["git_commit"] or "not a git checkout")[:12] for item in provenance]),
        (
            "Seeds (simulation, Monte Carlo)",
            [
                "{}, {}".format(item["seeds"]["simulation"], item["seeds"]["montecarlo"])
                for item in provenance
            ],
        ),
        ("Generated (UTC)", [item["generated_at"] for item in provenance]),
    ]
    table = context.table(
        "Provenance of each design (its own report holds the full record).",
        ("Item", *labels),
        [
            (Cell(name), *(Cell(Markup('<span class="mono">{}</span>').format(v)) for v in values))
            for name, values in items
        ],
        widths=_widths(26, labels),
        compact=True,
    )
    return SectionContext("provenance", "Provenance", (table,))


COMPARISON_SECTIONS: tuple[ComparisonSection, ...] = (
    ComparisonSection("comparability", "What the designs share", _comparability),
    ComparisonSection("candidates", "Candidates", _candidates, ("summary",)),
    ComparisonSection("requirements", "Requirements", _requirements, ("summary",)),
    ComparisonSection("loop", "Loop margins", _loop, ("loop",)),
    ComparisonSection("montecarlo", "Monte Carlo and divergence", _montecarlo, ("verification",)),
    ComparisonSection("guarantees", "Guarantees", _guarantees, ("bounds",)),
    ComparisonSection("observer", "Observer analysis", _observer, ("observer",)),
    ComparisonSection("time", "Time responses", _time, ("verification",)),
    ComparisonSection("parameters", "Parameter differences", _parameters),
    ComparisonSection("provenance", "Provenance", _provenance, ("provenance",)),
)
"""Sections of the comparison page in reading order."""
