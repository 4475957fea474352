"""``pidob compare A B [C …]``: designs side by side, fairly, for a design meeting.

Every design is computed exactly as for its own report (:func:`compute_report`). The
comparison first states where the designs differ beyond their gains (vehicle, scenario,
sampling, noise, Monte Carlo settings, limits: :func:`comparison_notices`) and refuses, unless
forced, to rank designs of different vehicles. It then stores the rows of
:mod:`pidob_design.report.comparison_rows` in one ``results.json``, draws overlaid figures and
renders one HTML page and one PDF.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from pidob_design.design import Design
from pidob_design.errors import UsageError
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
from pidob_design.report.comparison_figures import comparison_figures
from pidob_design.report.comparison_rows import (
    LETTERS,
    MAX_DESIGNS,
    comparability,
    format_parameter,
    guarantee_rows,
    loop_rows,
    misleading_differences,
    montecarlo_rows,
    parameter_differences,
    requirement_rows,
)
from pidob_design.report.comparison_sections import COMPARISON_SECTIONS
from pidob_design.report.context import RenderContext
from pidob_design.report.figure_pool import free_cores
from pidob_design.report.figures import report_style
from pidob_design.report.pdf import html_to_pdf
from pidob_design.report.render import Document, render_html

__all__ = [
    "build_comparison",
    "check_comparable",
    "comparison_notices",
    "comparison_slug",
]


def comparison_slug(designs: Sequence[Design]) -> str:
    """Folder name of a comparison: ``<A>-vs-<B>[-vs-<C>…]``."""
    return "-vs-".join(design.slug for design in designs)


def _check_count(designs: Sequence[Design]) -> None:
    if not 2 <= len(designs) <= MAX_DESIGNS:
        raise UsageError(f"DESIGN: compare takes 2 to {MAX_DESIGNS} designs, got {len(designs)}")


def comparison_notices(
    differences: Sequence[Mapping[str, Any]], labels: Sequence[str]
) -> list[str]:
    """One warning line per aspect in which the designs differ beyond their gains."""
    lines = []
    for item in differences:
        shown = []
        for key in item["keys"][:3]:
            values = item["values"][key]
            shown.append(
                f"{key} = "
                + " / ".join(f"{label}: {format_parameter(values.get(label))}" for label in labels)
            )
        more = len(item["keys"]) - len(shown)
        consequence = (
            f"{', '.join(item['unlike_bases'])} results do not compare like for like"
            if item["unlike_bases"]
            else "each design is judged on its own limits"
        )
        lines.append(
            f"warning: the designs differ in {item['aspect']} ("
            + "; ".join(shown)
            + (f"; and {more} more" if more > 0 else "")
            + f"): {consequence}"
        )
    return lines


def check_comparable(designs: Sequence[Design], *, force: bool = False) -> list[str]:
    """The warnings of comparing ``designs``; refuses designs of different vehicles.

    Parameters
    ----------
    designs : sequence of Design
        Two to :data:`~pidob_design.report.comparison_rows.MAX_DESIGNS` designs, A first.
    force : bool
        Compare designs of different vehicles anyway (the warnings stay).

    Returns
    -------
    list of str
        One warning line per aspect that differs (empty when the designs differ only in
        their gains and controller).

    Raises
    ------
    UsageError
        If the designs are of different vehicles (inertia or mass) and ``force`` is false.
    """
    _check_count(designs)
    documents = [{"design": {"parameters": design.to_dict()}} for design in designs]
    differences = comparability(documents)
    labels = list(LETTERS[: len(designs)])
    misleading = misleading_differences(differences)
    if misleading and not force:
        names = ", ".join(design.name for design in designs)
        raise UsageError(
            f"DESIGN: {names} are designs of different vehicles ({', '.join(misleading)} "
            "differ): a ranking would mislead; pass --force to compare them anyway"
        )
    return comparison_notices(differences, labels)


def comparison_document(computed: Sequence[ComputedReport]) -> dict[str, Any]:
    """The comparison's ``results.json`` document (before serialisation)."""
    documents = [item.results for item in computed]
    labels = list(LETTERS[: len(documents)])
    differences = comparability(documents)
    return {
        "schema": results_io.RESULTS_SCHEMA,
        "kind": "comparison",
        "labels": labels,
        "designs": dict(zip(labels, documents, strict=True)),
        "comparison": {
            "differences": differences,
            "notices": comparison_notices(differences, labels),
            "parameters": parameter_differences(
                [item["design"]["parameters"] for item in documents]
            ),
            "requirements": requirement_rows(documents, differences),
            "loop": loop_rows(documents, differences),
            "montecarlo": montecarlo_rows(documents),
            "guarantees": guarantee_rows(documents),
        },
    }


def build_comparison(
    designs: Sequence[Design],
    out: str | Path = "reports",
    *,
    progress: ProgressCallback | None = None,
    now: datetime | None = None,
    pdf: bool = True,
    force: bool = False,
) -> ReportOutput:
    """Write ``<out>/<A>-vs-<B>[-vs-…]/`` with the designs side by side.

    Parameters
    ----------
    designs : sequence of Design
        Two to eight designs; the first, A, is the reference of the signed differences.
    out : path-like
        Parent folder.
    progress : callable, optional
        Receives one line per stage.
    now : datetime, optional
        Generation time for the provenance.
    pdf : bool
        Also print the PDF.
    force : bool
        Compare designs of different vehicles anyway (see :func:`check_comparable`).

    Returns
    -------
    ReportOutput
    """
    check_comparable(designs, force=force)
    slug = comparison_slug(designs)
    labels = LETTERS[: len(designs)]
    stopwatches = [Stopwatch(f"{slug} [{label}]", progress) for label in labels]
    computed: list[ComputedReport] = [
        compute_report(design, watch, now=now, workers=free_cores())
        for design, watch in zip(designs, stopwatches, strict=True)
    ]
    stopwatch = Stopwatch(slug, progress)
    with stopwatch.stage("comparison results"):
        text = results_io.dumps(comparison_document(computed))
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
        names = [results["designs"][label]["design"]["name"] for label in labels]
        page = Document(
            title="Design comparison: " + " vs ".join(names),
            heading="  vs  ".join(names),
            description=", ".join(
                f"{label} = {name}" for label, name in zip(labels, names, strict=True)
            )
            + ".",
            sections=sections,
            facts=[
                *(
                    (f"Design {label}", results["designs"][label]["provenance"]["origin"])
                    for label in labels
                ),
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
            files[f"{slug}.pdf"] = html_to_pdf(html, page.title, figures.values())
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
