"""The sections of a comparison page: verdicts and winners, parameters, overlaid analyses."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from markupsafe import Markup

from pidob_design.report.blocks import (
    Cell,
    Columns,
    Paragraph,
    SectionContext,
    Status,
)
from pidob_design.report.context import RenderContext
from pidob_design.report.formatting import format_number, format_pole_pair, format_quantity
from pidob_design.report.sections import section_usable
from pidob_design.report.sections.summary import overall_verdict, verdict_status

__all__ = ["COMPARISON_SECTIONS", "ComparisonSection", "format_parameter"]

LABELS = ("A", "B")


@dataclass(frozen=True)
class ComparisonSection:
    """One section of the comparison page, present when ``applies(results)``."""

    key: str
    title: str
    render: Callable[[Mapping[str, Any], RenderContext], SectionContext]
    requires: tuple[str, ...] = ()

    def applies(self, results: Mapping[str, Any]) -> bool:
        """Whether both designs have every section this one needs."""
        return all(
            section_usable(results["designs"][label], key)
            for label in LABELS
            for key in self.requires
        )


def format_parameter(value: Any) -> str:
    """A design parameter as text: vectors collapsed, numbers formatted, None as "—"."""
    if value is None:
        return "—"
    if isinstance(value, bool | str):
        return format_number(value) if isinstance(value, bool) else value
    if isinstance(value, int | float):
        return format_number(value)
    if isinstance(value, list):
        if value and all(
            isinstance(item, int | float) and not isinstance(item, bool) for item in value
        ):
            texts = [format_number(item) for item in value]
            return (
                texts[0]
                if len(set(texts)) == 1 and len(texts) == 3
                else "(" + ", ".join(texts) + ")"
            )
        return "[" + ", ".join(format_parameter(item) for item in value) + "]"
    return str(value)


def _names(results: Mapping[str, Any]) -> dict[str, str]:
    return {label: results["designs"][label]["design"]["name"] for label in LABELS}


def _summary(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    names = _names(results)
    columns = tuple(
        (
            f"{label}: {names[label]}",
            (
                overall_verdict(results["designs"][label]["summary"]),
                Paragraph(results["designs"][label]["design"]["description"] or "(no description)"),
            ),
        )
        for label in LABELS
    )
    rows = []
    wins = {"A": 0, "B": 0}
    for item in results["comparison"]["requirements"]:
        cells = [Cell(item["label"])]
        for label in LABELS:
            entry = item[label]
            text = format_quantity(entry["value"], item["unit"]) if entry["evaluated"] else "—"
            cells.append(Cell(text, numeric=True, highlight=item["winner"] == label))
            cells.append(Cell(verdict_status(entry["passed"], entry["evaluated"])))
        winner = item["winner"]
        if winner in wins:
            wins[winner] += 1
        cells.append(
            Cell(Status(winner, "info") if winner in LABELS else Status(winner or "—", "neutral"))
        )
        rows.append(tuple(cells))
    table = context.table(
        "Which design wins each requirement (worst axis; highlighted: the better value).",
        ("Requirement", "A", "A verdict", "B", "B verdict", "Winner"),
        rows,
        widths=("30%", "15%", "12%", "15%", "12%", "16%"),
        compact=True,
        notes="A requirement stated by one design only is judged for both against that limit.",
    )
    lead = Markup("A wins {} and B wins {} of {} requirements.").format(
        wins["A"], wins["B"], len(results["comparison"]["requirements"])
    )
    return SectionContext("summary", "Summary", (Columns(columns), table), lead=lead)


def _parameters(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    rows = results["comparison"]["parameters"]
    differing = [row for row in rows if row["differs"]]
    table = context.table(
        "Parameters that differ between A and B.",
        ("Parameter", "A", "B"),
        [
            (
                Cell(row["key"]),
                Cell(format_parameter(row["A"]), highlight=True),
                Cell(format_parameter(row["B"]), highlight=True),
            )
            for row in differing
        ],
        widths=("40%", "30%", "30%"),
        compact=True,
        notes=f"{len(rows) - len(differing)} further parameters are identical.",
    )
    return SectionContext(
        "parameters",
        "Parameter differences",
        (table,) if differing else (Paragraph("The designs have identical parameters."),),
        lead=f"{len(differing)} of {len(rows)} resolved parameters differ.",
    )


def _verdicts(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    summaries = [results["designs"][label]["summary"] for label in LABELS]
    requirement_rows = []
    for item in results["comparison"]["requirements"]:
        cells = [Cell(item["label"])]
        for label in LABELS:
            entry = item[label]
            bound = "≥" if item["direction"] == "min" else "≤"
            limit = f"{bound} {format_quantity(entry['limit'], item['unit'])}"
            if not entry["own_limit"]:
                limit += " *"
            cells += [
                Cell(limit, numeric=True),
                Cell(verdict_status(entry["passed"], entry["evaluated"])),
            ]
        requirement_rows.append(tuple(cells))
    requirements = context.table(
        "Requirement verdicts of A and B next to each other.",
        ("Requirement", "A limit", "A", "B limit", "B"),
        requirement_rows,
        widths=("36%", "18%", "14%", "18%", "14%"),
        compact=True,
        notes="* limit taken from the other design's file.",
    )
    checks: dict[str, dict[str, Any]] = {}
    for label, summary in zip(LABELS, summaries, strict=True):
        for item in summary["other_checks"]:
            checks.setdefault(item["id"], {"label": item["label"]})[label] = item
    check_rows = [
        (
            Cell(entry["label"]),
            *(
                Cell(
                    verdict_status(entry[label]["passed"])
                    if label in entry
                    else Status("—", "neutral")
                )
                for label in LABELS
            ),
        )
        for entry in checks.values()
    ]
    further = context.table(
        "Further checks of A and B.",
        ("Check", "A", "B"),
        check_rows,
        widths=("64%", "18%", "18%"),
        compact=True,
    )
    return SectionContext("verdicts", "Verdicts side by side", (requirements, further))


def _metric_rows(results: Mapping[str, Any], rows: list[tuple[str, str, Callable]]):
    table = []
    for label, unit, getter in rows:
        values = [getter(results["designs"][name]) for name in LABELS]
        table.append((Cell(label), Cell(unit), *(Cell(text, numeric=True) for text in values)))
    return table


def _observer(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    def axis(key: str) -> Callable:
        return lambda data: format_number(data["observer"]["analysis"]["axes"]["roll"][key])

    rows = [
        (
            "k₁, k₂",
            "1/s, 1/s²",
            lambda d: "{}, {}".format(
                *(format_number(d["observer"]["analysis"]["axes"]["roll"][k]) for k in ("k1", "k2"))
            ),
        ),
        (
            "Poles",
            "rad/s",
            lambda d: format_pole_pair(d["observer"]["analysis"]["axes"]["roll"]["poles"]),
        ),
        ("ωₙ", "rad/s", axis("wn")),
        ("ζ", "", axis("zeta")),
        ("Bandwidth d → d̂", "rad/s", axis("bandwidth")),
        ("Ramp error per unit slope", "s", axis("ramp_error")),
        ("Peak noise gain n → d̂", "1/s", axis("noise_peak_gain")),
        ("‖h‖₁, ζ → e", "s", axis("peak_gain_zeta_to_e")),
        ("Separation ratio", "", axis("separation_ratio")),
    ]
    table = context.table(
        "Observer of the roll axis, A and B.",
        ("Quantity", "Unit", "A", "B"),
        _metric_rows(results, rows),
        widths=("40%", "16%", "22%", "22%"),
        compact=True,
    )
    return SectionContext(
        "observer",
        "Observer analysis",
        (context.figure("compare-poles"), context.figure("compare-bode"), table),
    )


def _bounds(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    def roll(*path: str) -> Callable:
        def getter(data: Mapping[str, Any]) -> str:
            value: Any = data["bounds"]["axes"]["roll"]
            for key in path:
                value = value[key]
            return format_number(value)

        return getter

    rows = [
        ("Rate bound b_ζ", "rad/s³", roll("rate_bound")),
        ("|e| exact", "rad/s²", roll("exact")),
        ("|e| invariant ellipsoid", "rad/s²", roll("ellipsoid")),
        ("|e| textbook Lyapunov", "rad/s²", roll("lyapunov")),
        ("Attitude-error bound", "rad", roll("attitude_bound")),
        ("Switching margin β − b_e", "rad/s²", roll("switching", "beta_margin")),
        ("Switching ROA |z₂| <", "rad/s", roll("switching", "roa_z2")),
    ]
    table = context.table(
        "Guaranteed bounds on the roll axis, A and B.",
        ("Bound", "Unit", "A", "B"),
        _metric_rows(results, rows),
        widths=("40%", "16%", "22%", "22%"),
        compact=True,
    )
    return SectionContext("bounds", "Bounds", (table,))


def _time(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    def late(run: str, axis: str) -> Callable:
        return lambda d: format_number(d["verification"]["paper_figures"]["late_error"][run][axis])

    def montecarlo(axis: str) -> Callable:
        return lambda d: format_number(
            d["verification"]["montecarlo"][axis]["max_error_after_transient"]["p95"]
        )

    rows = []
    for axis in ("roll", "pitch", "yaw"):
        rows += [
            (f"{axis}: late error, Ĵ = J", "rad", late("nominal", axis)),
            (f"{axis}: late error, with mismatch", "rad", late("mismatch", axis)),
            (f"{axis}: Monte Carlo 95 %", "rad", montecarlo(axis)),
        ]
    rows.append(
        (
            "Peak torque (roll)",
            "N·m",
            lambda d: format_number(d["verification"]["nominal"]["roll"]["peak_torque"]),
        )
    )
    table = context.table(
        "Simulated attitude errors after the transient, A and B.",
        ("Metric", "Unit", "A", "B"),
        _metric_rows(results, rows),
        widths=("46%", "10%", "22%", "22%"),
        compact=True,
    )
    return SectionContext("time", "Time responses", (context.figure("compare-time"), table))


def _provenance(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    provenance = [results["designs"][label]["provenance"] for label in LABELS]
    rows = [
        ("Design file", *(item["origin"] for item in provenance)),
        ("SHA-256", *(item["design_sha256"] for item in provenance)),
        ("Overrides", *(", ".join(item["overrides"]) or "none" for item in provenance)),
        ("Commit", *(item["git_commit"] or "not a git checkout" for item in provenance)),
        (
            "Seeds (simulation, Monte Carlo)",
            *(
                "{}, {}".format(item["seeds"]["simulation"], item["seeds"]["montecarlo"])
                for item in provenance
            ),
        ),
        ("Generated (UTC)", *(item["generated_at"] for item in provenance)),
    ]
    table = context.table(
        "Provenance of A and B (each design's own report holds the full record).",
        ("Item", "A", "B"),
        [
            (
                Cell(a),
                Cell(Markup('<span class="mono">{}</span>').format(b)),
                Cell(Markup('<span class="mono">{}</span>').format(c)),
            )
            for a, b, c in rows
        ],
        widths=("26%", "37%", "37%"),
        compact=True,
    )
    return SectionContext("provenance", "Provenance", (table,))


COMPARISON_SECTIONS: tuple[ComparisonSection, ...] = (
    ComparisonSection("summary", "Summary", _summary, ("summary",)),
    ComparisonSection("parameters", "Parameter differences", _parameters),
    ComparisonSection("verdicts", "Verdicts side by side", _verdicts, ("summary",)),
    ComparisonSection("observer", "Observer analysis", _observer, ("observer",)),
    ComparisonSection("bounds", "Bounds", _bounds, ("bounds",)),
    ComparisonSection("time", "Time responses", _time, ("verification",)),
    ComparisonSection("provenance", "Provenance", _provenance, ("provenance",)),
)
"""Sections of the comparison page in reading order."""
