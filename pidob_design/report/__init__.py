"""Design-review reports: HTML and PDF from the analysis, bounds and verification layers.

:func:`build_report` writes ``<out>/<slug>/`` for one design (``index.html``, ``<slug>.pdf``,
``results.json``, ``figures/`` and the verification traces); :func:`build_comparison` writes
one side-by-side report of two designs. Sections whose capability is not installed are left
out (:func:`pidob_design.report.sections.missing_sections` says which and why).

The package itself is callable, as :func:`build_report`: ``pidob_design.report(design)``.
Names load their module on first use, so importing one submodule does not import the others
(and none imports back through this half-loaded package).
"""

import sys
from types import ModuleType
from typing import Any

from pidob_design.lazy import lazy_exports

_EXPORTS = {
    "ReportOutput": "pidob_design.report.builder",
    "StageTiming": "pidob_design.report.builder",
    "build_comparison": "pidob_design.report.comparison",
    "build_report": "pidob_design.report.builder",
    "build_reports": "pidob_design.report.builder",
    "stderr_progress": "pidob_design.report.builder",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)


class _CallableReportPackage(ModuleType):
    """This package, callable as :func:`build_report` (``pidob_design.report(design)``)."""

    def __call__(self, *arguments: Any, **options: Any) -> Any:
        return self.build_report(*arguments, **options)


sys.modules[__name__].__class__ = _CallableReportPackage
