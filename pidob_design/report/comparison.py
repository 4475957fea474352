"""``pidob compare A B``: two designs side by side for a design meeting.

Both designs are computed exactly as for their own reports (:func:`compute_report`); the
comparison adds the parameter differences and the winner of each requirement, stores it all in
one ``results.json``, draws overlaid figures and renders one HTML page and one PDF.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

from pidob_design.design import Design
from pidob_design.report import results as results_io
from pidob_design.report.builder import (
    ComputedReport,
    ProgressCallback,
    ReportOutput,
    Stopwatch,
    compute_report,
    render_sections,
    write_folder,
)
from pidob_design.report.checks import REQUIREMENTS
from pidob_design.report.comparison_figures import comparison_figures
from pidob_design.report.comparison_sections import COMPARISON_SECTIONS
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import report_style
from pidob_design.report.pdf import html_to_pdf
from pidob_design.report.render import Document, render_html

__all__ = [
    "build_comparison",
    "comparison_slug",
    "flatten_parameters",
    "parameter_differences",
    "requirement_winners",
]

LABELS: tuple[str, str] = ("A", "B")


def comparison_slug(first: Design, second: Design) -> str:
    """Folder name of a comparison: ``<A>-vs-<B>``."""
    return f"{first.slug}-vs-{second.slug}"


def flatten_parameters(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a resolved design: ``{"observer.k1": [10, 10, 10], ...}``."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping):
            flat.update(flatten_parameters(value, name))
        else:
            flat[name] = value
    return flat


def parameter_differences(first: Mapping[str, Any], second: Mapping[str, Any]) -> list[dict]:
    """Every parameter of either design with both values and whether they differ."""
    a, b = flatten_parameters(first), flatten_parameters(second)
    keys = list(dict.fromkeys([*a, *b]))
    return [
        {"key": key, "A": a.get(key), "B": b.get(key), "differs": a.get(key) != b.get(key)}
        for key in keys
    ]


def _worst(values: list[float | None], direction: str) -> float | None:
    if not values or any(value is None for value in values):
        return None
    return max(values) if direction == "max" else min(values)


def _requirement_values(results: Mapping[str, Any]) -> dict[str, list[float | None]]:
    merged: dict[str, list[float | None]] = {}
    for key in results["sections"]:
        merged.update(results[key].get("requirement_values", {}))
    return merged


def requirement_winners(first: Mapping[str, Any], second: Mapping[str, Any]) -> list[dict]:
    """For each requirement either design states: both worst-axis values and the winner.

    A requirement is judged for each design against that design's own limit when it states
    one, else against the other design's limit. The winner has the better worst-axis value in
    the requirement's direction ("tie" within 1e-9 relative; a value that does not exist loses).
    """
    limits = [
        results["design"]["parameters"].get("requirements", {}) for results in (first, second)
    ]
    values = [_requirement_values(results) for results in (first, second)]
    names = [name for name in REQUIREMENTS if name in limits[0] or name in limits[1]]
    rows = []
    for name in names:
        info = REQUIREMENTS[name]
        row: dict[str, Any] = {
            "id": name,
            "label": info.label,
            "unit": info.unit,
            "direction": info.direction,
        }
        worst = []
        for label, own, other, table in zip(LABELS, limits, reversed(limits), values, strict=True):
            limit = own.get(name, other.get(name))
            evaluated = name in table
            value = _worst(table[name], info.direction) if evaluated else None
            passed = None
            if evaluated and value is not None:
                passed = value <= limit if info.direction == "max" else value >= limit
            elif evaluated:
                passed = False
            row[label] = {
                "value": value,
                "limit": limit,
                "evaluated": evaluated,
                "passed": passed,
                "own_limit": name in own,
            }
            worst.append((evaluated, value))
        row["winner"] = _winner(worst, info.direction)
        rows.append(row)
    return rows


def _winner(entries: list[tuple[bool, float | None]], direction: str) -> str | None:
    (a_known, a), (b_known, b) = entries
    if not (a_known and b_known):
        return None
    if a is None and b is None:
        return "tie"
    if a is None or b is None:
        return "B" if a is None else "A"
    if math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0):
        return "tie"
    better_a = a < b if direction == "max" else a > b
    return "A" if better_a else "B"


def build_comparison(
    first: Design,
    second: Design,
    out: str | Path = "reports",
    *,
    progress: ProgressCallback | None = None,
    now: datetime | None = None,
    pdf: bool = True,
) -> ReportOutput:
    """Write ``<out>/<A>-vs-<B>/`` with the two designs side by side.

    Parameters
    ----------
    first, second : Design
        Designs A and B.
    out : path-like
        Parent folder.
    progress : callable, optional
        Receives one line per stage.
    now : datetime, optional
        Generation time for the provenance.
    pdf : bool
        Also print the PDF.

    Returns
    -------
    ReportOutput
    """
    slug = comparison_slug(first, second)
    stopwatches = [Stopwatch(f"{slug} [{label}]", progress) for label in LABELS]
    computed: list[ComputedReport] = [
        compute_report(design, watch, now=now)
        for design, watch in zip((first, second), stopwatches, strict=True)
    ]
    stopwatch = Stopwatch(slug, progress)
    with stopwatch.stage("comparison results"):
        document = {
            "schema": results_io.RESULTS_SCHEMA,
            "kind": "comparison",
            "designs": {label: item.results for label, item in zip(LABELS, computed, strict=True)},
            "comparison": {
                "parameters": parameter_differences(
                    computed[0].results["design"]["parameters"],
                    computed[1].results["design"]["parameters"],
                ),
                "requirements": requirement_winners(computed[0].results, computed[1].results),
            },
        }
        text = results_io.dumps(document)
        results = results_io.loads(text)
    with stopwatch.stage("figures"), report_style():
        figures = {figure.key: figure for figure in comparison_figures(results, computed)}
    files: dict[str, bytes] = {"results.json": text.encode("utf-8")}
    for figure in figures.values():
        files[f"figures/{figure.key}.svg"] = figure.svg
        files[f"figures/{figure.key}.png"] = figure.png
    with stopwatch.stage("html"):
        context = RenderContext(figures)
        present = [item for item in COMPARISON_SECTIONS if item.applies(results)]
        sections = render_sections(present, results, context)
        names = [results["designs"][label]["design"]["name"] for label in LABELS]
        page = Document(
            title=f"Design comparison: {names[0]} vs {names[1]}",
            heading=f"{names[0]}  vs  {names[1]}",
            description="A = " + names[0] + ", B = " + names[1] + ".",
            sections=sections,
            facts=[
                ("Design A", results["designs"]["A"]["provenance"]["origin"]),
                ("Design B", results["designs"]["B"]["provenance"]["origin"]),
                ("Generated", results["designs"]["A"]["provenance"]["generated_at"]),
            ],
            links=[("PDF", f"{slug}.pdf"), ("results.json", "results.json")],
            kind="comparison",
            subtitle="Design comparison",
        )
        html = render_html(page)
        files["index.html"] = html.encode("utf-8")
    if pdf:
        with stopwatch.stage("pdf"):
            files[f"{slug}.pdf"] = html_to_pdf(html, page.title)
    folder = Path(out) / slug
    with stopwatch.stage("write"):
        written = write_folder(folder, files)
    timings = [item for watch in (*stopwatches, stopwatch) for item in watch.timings]
    return ReportOutput(
        name=page.title,
        slug=slug,
        folder=folder,
        files=tuple(sorted(written)),
        sections=tuple(item.key for item in present),
        timings=tuple(timings),
    )
