"""Shared set-up of the report tests: chosen sections of a report, computed at a fixed time."""

from __future__ import annotations

from collections.abc import Collection
from datetime import UTC, datetime

from pidob_design.design.schema import Design
from pidob_design.report.builder import ComputedReport, Stopwatch, compute_report
from pidob_design.report.sections import available_sections

FIXED_TIME = datetime(2024, 1, 1, tzinfo=UTC)
"""Generation time of the test reports, so that their provenance does not change."""


def compute_sections(
    design: Design,
    keys: Collection[str] | None = None,
    *,
    stopwatch: Stopwatch | None = None,
    workers: int = 1,
) -> ComputedReport:
    """:func:`compute_report` of the available sections named in ``keys`` (every one if None),
    without companion pages, at :data:`FIXED_TIME`."""
    chosen = [section for section in available_sections() if keys is None or section.key in keys]
    return compute_report(
        design,
        stopwatch if stopwatch is not None else Stopwatch("t", None),
        now=FIXED_TIME,
        sections=chosen,
        companions=(),
        workers=workers,
    )
