"""Design-review reports: HTML and PDF from the analysis, bounds and verification layers.

:func:`build_report` writes ``<out>/<slug>/`` for one design (``index.html``, ``<slug>.pdf``,
``results.json``, ``figures/`` and the verification traces); :func:`build_comparison` writes
one side-by-side report of two designs. Sections whose capability is not installed are left
out (:func:`pidob_design.report.sections.missing_sections` says which and why).
"""

from pidob_design.report.builder import (
    ReportOutput,
    StageTiming,
    build_report,
    build_reports,
    stderr_progress,
)
from pidob_design.report.comparison import build_comparison

__all__ = [
    "ReportOutput",
    "StageTiming",
    "build_comparison",
    "build_report",
    "build_reports",
    "stderr_progress",
]
