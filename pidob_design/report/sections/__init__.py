"""The report's sections and the registry that decides which of them a report contains.

Each section lives in its own module of this package and exposes ``SECTION``, a
:class:`Section` of small functions:

- ``compute(inputs) -> SectionOutcome``: call the capability's public API and return its
  numbers as JSON-ready ``results`` (they go into ``results.json``) plus in-memory
  ``artifacts`` (arrays for figures and traces);
- ``figures(results, artifacts) -> list[Figure]`` (optional);
- ``attachments(results, artifacts) -> dict[path, bytes]`` (optional, e.g. CSV traces);
- ``render(results, context) -> SectionContext``: turn the numbers *read back from
  results.json* into blocks.

A section module imports its capability at module level, so a capability whose third-party
dependency is not installed makes the import fail and :func:`available_sections` leaves the
section out; :func:`missing_sections` says why. A broken import inside the package is raised,
never hidden. No section is ever a placeholder.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import datetime
from types import MappingProxyType
from typing import Any

from pidob_design.design import Design
from pidob_design.design.schema import REPORT_SECTIONS
from pidob_design.report.blocks import SectionContext
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import Figure

__all__ = [
    "COMPANION_MODULES",
    "SECTION_MODULES",
    "Companion",
    "Section",
    "SectionInputs",
    "SectionOutcome",
    "available_companions",
    "available_sections",
    "design_sections",
    "includes_paper_sections",
    "missing_sections",
    "omitted_sections",
    "section_usable",
]

SECTION_MODULES: tuple[str, ...] = (
    "decision",
    "summary",
    "model",
    "derivation",
    "observer",
    "scaling",
    "bounds",
    "loop",
    "verification",
    "independent_plant",
    "audit",
    "provenance",
)
"""Section modules in reading order (the report numbers the ones present consecutively)."""

OPTIONAL_SECTION_MODULES: Mapping[str, str] = MappingProxyType(
    {"audit": "audit", "scaling": "scaling"}
)
"""Optional sections (keys of the design's ``[report] sections``) that are whole modules; the
third, ``typos``, is a part of the model section."""

COMPANION_MODULES: tuple[str, ...] = ("explorer",)
"""Modules of companion pages written next to the report and linked from it."""


@dataclass(frozen=True)
class SectionOutcome:
    """What a section computed.

    Attributes
    ----------
    results : dict
        JSON-ready numbers and strings; stored under the section key in ``results.json`` and
        the only source of every number the rendered report shows.
    artifacts : object
        In-memory data for figures and attachments (traces, sweeps); never rendered as text.
    """

    results: dict[str, Any]
    artifacts: Any = None


@dataclass(frozen=True)
class SectionInputs:
    """What a section's ``compute`` receives.

    Attributes
    ----------
    design : Design
        The validated design.
    outcomes : Mapping[str, SectionOutcome]
        Outcomes of the sections computed before this one (by key).
    now : datetime or None
        Generation time to record (provenance); ``None`` means the current time.
    """

    design: Design
    outcomes: Mapping[str, SectionOutcome] = field(default_factory=dict)
    now: datetime | None = None


@dataclass(frozen=True)
class Section:
    """One report section: its key, title and the functions that build it.

    Attributes
    ----------
    key : str
        Stable identifier, the key in ``results.json`` and the HTML anchor ``sec-<key>``.
    title : str
        Heading.
    compute : callable
        ``compute(SectionInputs) -> SectionOutcome``.
    render : callable
        ``render(results, RenderContext) -> SectionContext`` where ``results`` is the whole
        parsed ``results.json``.
    figures : callable or None
        ``figures(results, artifacts) -> list[Figure]``.
    attachments : callable or None
        ``attachments(results, artifacts) -> dict[str, bytes]`` of extra files.
    compute_last : bool
        Computed after every other section (the summary reads their verdicts).
    compute_rank : int
        Among the sections computed last, and among the others, the higher rank comes later,
        reading order deciding ties: the bounds section (rank 1) reads the verification
        section's nominal run, the audit (rank 1, after it) the bounds, and the decision
        summary the summary's verdicts.
    stage : str
        Name of the compute stage in progress lines and timings.
    findings : callable or None
        ``findings(results) -> list`` of headline sentences for the summary.
    shared : callable or None
        ``shared()``: the part of ``compute`` that depends on no design (it fills in-process
        caches). Several reports built in forked workers run it once in the parent first, so
        that every worker inherits its result instead of computing it again.
    background : bool
        ``compute`` reads the design alone (no other section's outcome), only the sections
        computed last read its outcome, and it takes long: a report built with a core to spare
        computes it in a forked process while the other sections compute, and takes its
        outcome before the first section computed last (:mod:`pidob_design.report.background`).
    prefetch : callable or None
        ``prefetch(design)``: a part of ``compute`` that reads and keeps its result in the disk
        cache (:mod:`pidob_design.report.disk_cache`), where ``compute`` then finds it (or waits
        for it, when it is still computing). A report that may fork runs it in a process of its
        own from the start, beside every section, so that the part no longer waits for the
        rest of ``compute``; it does not count against the cores a report may use.
    """

    key: str
    title: str
    compute: Callable[[SectionInputs], SectionOutcome]
    render: Callable[[Mapping[str, Any], RenderContext], SectionContext]
    figures: Callable[[Mapping[str, Any], Any], list[Figure]] | None = None
    attachments: Callable[[Mapping[str, Any], Any], dict[str, bytes]] | None = None
    compute_last: bool = False
    compute_rank: int = 0
    stage: str = ""
    findings: Callable[[Mapping[str, Any]], list[Any]] | None = None
    shared: Callable[[], None] | None = None
    background: bool = False
    prefetch: Callable[[Design], None] | None = None


@dataclass(frozen=True)
class Companion:
    """A page written next to the report (such as the interactive explorer) and linked.

    Attributes
    ----------
    key : str
        Identifier, recorded in ``results.json`` under ``companions``.
    label : str
        Link text.
    filename : str
        File name inside the report folder.
    build : callable
        ``build(design) -> bytes``.
    """

    key: str
    label: str
    filename: str
    build: Callable[[Design], bytes]


def _load(name: str, attribute: str = "SECTION") -> Any:
    """The section or companion of module ``name``, or the error of its missing dependency.

    Only a third-party distribution that is not installed leaves the section out. Any other
    failure (a broken import inside the package, a syntax error, a missing attribute) is a bug
    and propagates: a report never loses a section silently.
    """
    try:
        module = importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as error:
        missing = (error.name or "").split(".")[0]
        if not missing or missing == __name__.split(".")[0]:
            raise
        return error
    return getattr(module, attribute)


def available_companions() -> tuple[Companion, ...]:
    """The companion pages whose capability imports."""
    loaded = (_load(name, "COMPANION") for name in COMPANION_MODULES)
    return tuple(item for item in loaded if isinstance(item, Companion))


def available_sections() -> tuple[Section, ...]:
    """The sections whose capability imports, in reading order."""
    loaded = (_load(name) for name in SECTION_MODULES)
    return tuple(item for item in loaded if isinstance(item, Section))


def design_sections(design: Design) -> tuple[Section, ...]:
    """The available sections that ``design``'s report contains, in reading order.

    The optional sections (:data:`~pidob_design.design.schema.REPORT_SECTIONS`) are present
    only when the design lists them under ``[report] sections``, as the ``paper`` preset does.
    """
    wanted = set(design.report.sections)
    left_out = {module for key, module in OPTIONAL_SECTION_MODULES.items() if key not in wanted}
    return tuple(item for item in available_sections() if item.key not in left_out)


def includes_paper_sections(parameters: Mapping[str, Any]) -> bool:
    """Whether a design asks for any section that speaks of the paper (``[report] sections``).

    Parameters
    ----------
    parameters : Mapping
        The design as a dict (``results["design"]["parameters"]``, ``Design.to_dict()``).

    Returns
    -------
    bool
        True for the ``paper`` preset and the designs built on it: their figures may be
        named after the paper's ("as the paper's Fig. 3"); other designs' are not.
    """
    wanted = parameters.get("report", {}).get("sections", ())
    return any(key in REPORT_SECTIONS for key in wanted)


def omitted_sections(design: Design) -> list[dict[str, str]]:
    """The optional sections ``design`` does not ask for: ``[{"key", "label"}]``."""
    return [
        {"key": key, "label": label}
        for key, label in REPORT_SECTIONS.items()
        if key not in design.report.sections
    ]


def missing_sections() -> dict[str, str]:
    """Sections and companions left out because their capability does not import, and why."""
    missing = {}
    for name, attribute in [(name, "SECTION") for name in SECTION_MODULES] + [
        (name, "COMPANION") for name in COMPANION_MODULES
    ]:
        item = _load(name, attribute)
        if isinstance(item, ImportError):
            missing[name] = f"{item.__class__.__name__}: {item}"
    return missing


def section_usable(results: Mapping[str, Any], key: str) -> bool:
    """Whether section ``key`` is present in ``results`` and computed (not "unavailable").

    A section whose capability refuses this design (a :class:`~pidob_design.errors.PidobError`
    such as a scaling study of non-positive base gains) is kept with the reason under
    ``"unavailable"`` and rendered as that reason only.
    """
    return key in results.get("sections", ()) and "unavailable" not in results.get(key, {})
