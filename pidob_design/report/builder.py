"""Build a design-review report: compute, store results.json, draw, render, print, write.

The stages run in this order, each timed and announced by one progress line:

1. **compute**: every available section calls its capability (derivation, observer analysis,
   bounds, simulation and Monte Carlo, audit) and returns JSON-ready results;
2. **results**: the results are serialised to ``results.json`` and parsed back; everything
   below reads numbers from that parsed copy only;
3. **figures**: matplotlib figures (SVG and PNG), spread over the free cores when the report
   is built alone (:mod:`pidob_design.report.figure_pool`); a section's figures drawn before
   from the same inputs are read from the disk cache (:mod:`pidob_design.report.figure_cache`);
4. **html**: the self-contained page (jinja2, autoescape);
5. **pdf**: the same page through WeasyPrint (A4);
6. **write**: the folder ``<out>/<slug>/`` is built under a temporary name and renamed into
   place, so an interrupted run leaves the previous report untouched.
"""

from __future__ import annotations

import multiprocessing
import os
import queue as queue_module
import signal
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime
from functools import partial
from pathlib import Path
from typing import Any

from pidob_design.atomic import atomic_directory
from pidob_design.design import Design
from pidob_design.errors import PidobError
from pidob_design.report import results as results_io
from pidob_design.report.background import BackgroundCompute, available_cpus, may_fork
from pidob_design.report.blocks import Callout, SectionContext
from pidob_design.report.context import RenderContext
from pidob_design.report.disk_cache import cache_enabled
from pidob_design.report.equations import collecting_equations, typeset_equations
from pidob_design.report.figure_cache import figure_inputs, figure_parts, keep_figures, kept_figures
from pidob_design.report.figure_pool import draw_tasks, free_cores
from pidob_design.report.figures import Figure
from pidob_design.report.pdf import html_to_pdf
from pidob_design.report.render import Document, render_html
from pidob_design.report.sections import (
    Companion,
    Section,
    SectionInputs,
    SectionOutcome,
    available_companions,
    design_sections,
    omitted_sections,
    section_usable,
)
from pidob_design.report.stopwatch import (
    ProgressCallback,
    StageTiming,
    Stopwatch,
    stderr_progress,
)
from pidob_design.symbolic.memo import settle_derivations

__all__ = [
    "ComputedReport",
    "ProgressCallback",
    "ReportOutput",
    "StageTiming",
    "Stopwatch",
    "build_report",
    "build_reports",
    "compute_report",
    "draw_figures",
    "prepare_shared",
    "render_report_html",
    "stderr_progress",
    "write_folder",
]


@dataclass(frozen=True)
class ComputedReport:
    """The computed, not yet rendered, report of one design.

    Attributes
    ----------
    design : Design
    sections : tuple of Section
        The sections present, in reading order.
    outcomes : Mapping[str, SectionOutcome]
        What each section computed (its ``artifacts`` feed the figures).
    results_text : str
        ``results.json`` exactly as written.
    results : dict
        ``results_text`` parsed back: the only source of rendered numbers.
    companion_files : Mapping[str, bytes]
        Companion pages (file name → contents), such as ``explorer.html``.
    """

    design: Design
    sections: tuple[Section, ...]
    outcomes: Mapping[str, SectionOutcome]
    results_text: str
    results: dict[str, Any]
    companion_files: Mapping[str, bytes] = field(default_factory=dict)


@dataclass(frozen=True)
class ReportOutput:
    """What :func:`build_report` wrote.

    Attributes
    ----------
    name, slug : str
        The design's name and folder name.
    folder : Path
        ``<out>/<slug>``.
    files : tuple of str
        Paths written, relative to ``folder``.
    sections : tuple of str
        Keys of the sections present.
    timings : tuple of StageTiming
        Wall time per stage.
    """

    name: str
    slug: str
    folder: Path
    files: tuple[str, ...]
    sections: tuple[str, ...]
    timings: tuple[StageTiming, ...] = field(default_factory=tuple)

    @property
    def total_seconds(self) -> float:
        """Sum of the stage times on the report's own path (not those in parallel), in s."""
        return sum(item.seconds for item in self.timings if not item.in_parallel)


def _compute_section(section: Section, inputs: SectionInputs) -> SectionOutcome:
    try:
        return section.compute(inputs)
    except PidobError as error:  # the capability refuses this design: say why
        return SectionOutcome({"unavailable": str(error)})


def _collect(
    background: dict[str, BackgroundCompute],
    order: Sequence[Section],
    outcomes: dict[str, SectionOutcome],
    stopwatch: Stopwatch,
) -> None:
    """Wait for the sections computing beside the others and take their outcomes.

    Each is announced twice: its own computation ("… (in parallel)", off this path) and the
    time spent here waiting for it ("… (waiting)").
    """
    for section in order:
        running = background.pop(section.key, None)
        if running is None:
            continue
        name = section.stage or section.key
        start, cpu = time.perf_counter(), time.process_time()
        done = running.result()  # the process's CPU is its own stage's, not the wait's
        waited, cpu = time.perf_counter() - start, time.process_time() - cpu
        stopwatch.record(f"{name} (waiting)", waited, cpu)
        outcomes[section.key] = done.value
        stopwatch.record(f"{name} (in parallel)", done.seconds, done.cpu_seconds, in_parallel=True)


def _prefetch(sections: Sequence[Section], design: Design) -> list[BackgroundCompute]:
    """The sections' prefetches, each started in a forked process, where this process may
    fork, has a second CPU and the disk cache is on (else the sections compute them)."""
    if available_cpus() < 2 or not may_fork() or not cache_enabled():
        return []
    return [
        BackgroundCompute(partial(section.prefetch, design))
        for section in sections
        if section.prefetch is not None
    ]


def compute_report(
    design: Design,
    stopwatch: Stopwatch,
    *,
    now: datetime | None = None,
    sections: Sequence[Section] | None = None,
    companions: Sequence[Companion] | None = None,
    workers: int = 1,
) -> ComputedReport:
    """Compute every available section and produce ``results.json``.

    Parameters
    ----------
    design : Design
    stopwatch : Stopwatch
        Times and announces each section's computation.
    now : datetime, optional
        Generation time recorded in the provenance (default: now).
    sections : sequence of Section, optional
        Override the registry (tests); default :func:`design_sections` of ``design``.
    companions : sequence of Companion, optional
        Override the companion pages; default :func:`available_companions`.
    workers : int
        Processes the computation may use: with more than one, up to ``workers − 1``
        sections marked ``background`` compute in forked processes while the others compute
        here (their stage is then named "… (in parallel)"); the results are the same.
    """
    present = tuple(sections) if sections is not None else design_sections(design)
    pages = tuple(companions) if companions is not None else available_companions()
    order = sorted(present, key=lambda item: (item.compute_last, item.compute_rank))
    alone = SectionInputs(design=design, outcomes={}, now=now)
    prefetched = _prefetch(order, design)
    background = {
        section.key: BackgroundCompute(partial(_compute_section, section, alone))
        for section in [item for item in order if item.background][: max(0, workers - 1)]
    }
    outcomes: dict[str, SectionOutcome] = {}
    try:
        for section in order:
            if section.compute_last or section is order[-1]:
                _collect(background, order, outcomes, stopwatch)
            if section.key in outcomes or section.key in background:
                continue  # computed beside the others: taken by _collect
            with stopwatch.stage(section.stage or section.key):
                inputs = SectionInputs(design=design, outcomes=dict(outcomes), now=now)
                outcomes[section.key] = _compute_section(section, inputs)
    finally:
        for running in (*background.values(), *prefetched):
            running.cancel()
    companion_files: dict[str, bytes] = {}
    for companion in pages:
        with stopwatch.stage(companion.key):
            companion_files[companion.filename] = companion.build(design)
    with stopwatch.stage("results.json"):
        document: dict[str, Any] = {
            "schema": results_io.RESULTS_SCHEMA,
            "design": {
                "name": design.name,
                "slug": design.slug,
                "description": design.description,
                "parameters": design.to_dict(),
            },
            "sections": [item.key for item in present],
            "omitted_sections": omitted_sections(design),
            "companions": {
                companion.key: {"label": companion.label, "file": companion.filename}
                for companion in pages
            },
        }
        for section in present:
            document[section.key] = outcomes[section.key].results
        text = results_io.dumps(document)
        parsed = results_io.loads(text)
    return ComputedReport(design, present, outcomes, text, parsed, companion_files)


def draw_figures(
    computed: ComputedReport, stopwatch: Stopwatch, *, workers: int = 1
) -> dict[str, Figure]:
    """Draw every section's figures, keyed by figure key.

    The figures a section drew before from the same inputs are read from the disk cache
    (:mod:`pidob_design.report.figure_cache`); the others are drawn and kept.

    Parameters
    ----------
    computed : ComputedReport
    stopwatch : Stopwatch
    workers : int
        Processes the sections' figures are drawn in (see
        :func:`pidob_design.report.figure_pool.draw_tasks`); the figures are the same either way.
    """
    seen = figure_inputs(computed.results)
    drawn_by: list[tuple[Section, Any]] = [
        (section, computed.outcomes[section.key].artifacts)
        for section in computed.sections
        if section.figures is not None and section_usable(computed.results, section.key)
    ]
    figures: dict[str, Figure] = {}
    with stopwatch.stage("figures"):
        parts = [figure_parts(section.key, seen, artifacts) for section, artifacts in drawn_by]
        by_section = [kept_figures(item) for item in parts]
        missing = [index for index, kept in enumerate(by_section) if kept is None]
        tasks = [partial(drawn_by[index][0].figures, seen, drawn_by[index][1]) for index in missing]
        for index, drawn in zip(missing, draw_tasks(tasks, workers), strict=True):
            keep_figures(parts[index], drawn)
            by_section[index] = drawn
        for drawn in by_section:
            for figure in drawn or ():
                if figure.key in figures:
                    raise ValueError(f"duplicate figure key {figure.key!r}")
                figures[figure.key] = figure
    return figures


def render_sections(
    sections: Sequence[Section], results: Mapping[str, Any], context: RenderContext
) -> list[SectionContext]:
    """Render ``sections`` in order and number them consecutively."""
    rendered = []
    for number, section in enumerate(sections, start=1):
        reason = results.get(section.key, {}).get("unavailable")
        if reason is None:
            body = section.render(results, context)
        else:
            body = SectionContext(
                key=section.key,
                title=section.title,
                blocks=(Callout(reason, "warning", "Not available for this design"),),
            )
        rendered.append(replace(body, number=number))
    return rendered


def render_report_html(computed: ComputedReport, figures: Mapping[str, Figure]) -> str:
    """Render the report page of one design.

    The page is rendered twice: first to learn its equations, which are then typeset at once
    (:func:`~pidob_design.report.equations.typeset_equations`, shared with the reports
    building beside this one), then with them.
    """
    results = computed.results
    context = RenderContext(figures)
    with collecting_equations() as equations:
        render_sections(computed.sections, results, context)
    typeset_equations(equations)
    sections = render_sections(computed.sections, results, context)
    provenance = results.get("provenance", {})
    facts = [("Design file", provenance.get("origin", ""))]
    if provenance:
        facts += [
            ("Generated", provenance["generated_at"]),
            ("SHA-256", provenance["design_sha256"][:16] + "…"),
            ("Commit", (provenance["git_commit"] or "not a git checkout")[:12]),
        ]
    slug = results["design"]["slug"]
    links = [("PDF", f"{slug}.pdf"), ("results.json", "results.json")]
    links += [(item["label"], item["file"]) for item in results["companions"].values()]
    document = Document(
        title=f"Design review: {results['design']['name']}",
        heading=results["design"]["name"],
        description=results["design"]["description"],
        sections=sections,
        facts=[item for item in facts if item[1]],
        links=links,
    )
    return render_html(document)


def write_folder(folder: Path, files: Mapping[str, bytes]) -> tuple[str, ...]:
    """Write ``files`` (relative path → bytes) as the folder ``folder``, atomically."""
    with atomic_directory(folder) as staging:
        staging.chmod(0o755)  # mkdtemp makes it private; a report is meant to be shared
        for relative, data in files.items():
            target = staging / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
    return tuple(files)


def build_report(
    design: Design,
    out: str | Path = "reports",
    *,
    progress: ProgressCallback | None = None,
    now: datetime | None = None,
    pdf: bool = True,
) -> ReportOutput:
    """Build the full report of ``design`` into ``<out>/<design.slug>/``.

    Parameters
    ----------
    design : Design
        A validated design (see :func:`pidob_design.design.load_design`).
    out : path-like
        Parent folder of the report folder.
    progress : callable, optional
        Receives one line per stage (the CLI passes :func:`stderr_progress`).
    now : datetime, optional
        Generation time for the provenance (default: now).
    pdf : bool
        Also print the PDF (default).

    Returns
    -------
    ReportOutput
        The folder, the files written and the stage timings.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> short = ["simulation.duration=1.5", "simulation.transient=1.0", "montecarlo.samples=4"]
    >>> output = build_report(load_design("paper", short), "reports", pdf=False)
    >>> output.folder.name, (output.folder / "index.html").is_file()
    ('paper', True)
    """
    stopwatch = Stopwatch(design.slug, progress)
    settle_derivations()  # derivations computing elsewhere: their core is not free until then
    computed = compute_report(design, stopwatch, now=now, workers=free_cores())
    figures = draw_figures(computed, stopwatch, workers=free_cores())
    files: dict[str, bytes] = {"results.json": computed.results_text.encode("utf-8")}
    files.update(computed.companion_files)
    for figure in figures.values():
        files[f"figures/{figure.key}.svg"] = figure.svg
        files[f"figures/{figure.key}.png"] = figure.png
    with stopwatch.stage("attachments"):
        for section in computed.sections:
            if section.attachments is not None and section_usable(computed.results, section.key):
                artifacts = computed.outcomes[section.key].artifacts
                files.update(section.attachments(computed.results, artifacts))
    with stopwatch.stage("html"):
        html = render_report_html(computed, figures)
        files["index.html"] = html.encode("utf-8")
    if pdf:
        with stopwatch.stage("pdf"):
            title = f"Design review: {design.name}"
            files[f"{design.slug}.pdf"] = html_to_pdf(html, title, figures.values())
    folder = Path(out) / design.slug
    with stopwatch.stage("write"):
        written = write_folder(folder, files)
    return ReportOutput(
        name=design.name,
        slug=design.slug,
        folder=folder,
        files=tuple(sorted(written)),
        sections=tuple(item.key for item in computed.sections),
        timings=tuple(stopwatch.timings),
    )


def prepare_shared(designs: Sequence[Design], progress: ProgressCallback | None = None) -> None:
    """Run, once in this process, the design-independent work of every section present.

    :func:`build_reports` calls it before forking its workers, which then inherit the results
    (each section's ``shared`` fills in-process caches); the workers' stage timings no longer
    include it, so it is timed and announced here as ``shared: <stage>``.
    """
    stopwatch = Stopwatch("(all designs)", progress)
    done: set[str] = set()
    for design in designs:
        for section in design_sections(design):
            if section.shared is None or section.key in done:
                continue
            done.add(section.key)
            with stopwatch.stage(f"shared: {section.stage or section.key}"):
                section.shared()


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _worker(
    design: Design,
    out: str | Path,
    progress: ProgressCallback | None,
    pdf: bool,
    index: int,
    queue: multiprocessing.Queue,
) -> None:
    """Build one report in a forked process and send back the outcome."""
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        output = build_report(design, out, progress=progress, pdf=pdf)
    except KeyboardInterrupt:
        queue.put((index, "interrupted", ""))
    except PidobError as error:
        queue.put((index, "error", str(error)))
    except BaseException:
        queue.put((index, "crash", traceback.format_exc()))
    else:
        queue.put((index, "ok", output))


def build_reports(
    designs: Sequence[Design],
    out: str | Path = "reports",
    *,
    progress: ProgressCallback | None = None,
    pdf: bool = True,
    jobs: int | None = None,
) -> list[ReportOutput]:
    """Build the reports of several designs, in parallel worker processes when possible.

    Each design is built as by :func:`build_report` (its folder is replaced atomically). With
    more than one design and ``jobs`` > 1 the builds run in forked processes, ``jobs`` at a
    time (default: the number of CPUs); elsewhere, or with ``jobs=1``, one after the other.

    Raises
    ------
    PidobError
        If a build fails on bad input (the other reports may already be written).
    RuntimeError
        If a worker fails unexpectedly (its traceback is in the message).
    """
    jobs = min(len(designs), jobs or os.cpu_count() or 1)
    if jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [build_report(design, out, progress=progress, pdf=pdf) for design in designs]
    prepare_shared(designs, progress)
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    pending = list(enumerate(designs))
    running: dict[int, multiprocessing.Process] = {}
    outputs: dict[int, ReportOutput] = {}
    try:
        while pending or running:
            while pending and len(running) < jobs:
                index, design = pending.pop(0)
                # Not daemonic: a worker may fork in turn (figures, flights, drawings) once its
                # siblings have finished and left a core free; every worker is joined or
                # terminated below.
                process = context.Process(
                    target=_worker, args=(design, out, progress, pdf, index, queue), daemon=False
                )
                process.start()
                running[index] = process
            try:
                index, status, payload = queue.get(timeout=1.0)
            except queue_module.Empty:
                dead = [key for key, process in running.items() if not process.is_alive()]
                if dead:  # exited without reporting (killed): give a late message a chance
                    try:
                        index, status, payload = queue.get(timeout=1.0)
                    except queue_module.Empty:
                        code = running[dead[0]].exitcode
                        raise RuntimeError(
                            f"report of {designs[dead[0]].name!r} died (exit code {code})"
                        ) from None
                else:
                    continue
            running.pop(index).join()
            if status == "ok":
                outputs[index] = payload
            elif status == "error":
                raise PidobError(payload)
            elif status == "interrupted":
                raise KeyboardInterrupt
            else:
                raise RuntimeError(f"report of {designs[index].name!r} failed:\n{payload}")
    finally:
        for process in running.values():
            process.terminate()
        for process in running.values():
            process.join()
    return [outputs[index] for index in range(len(designs))]
