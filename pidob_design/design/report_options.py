"""The ``[report]`` table of a design: which optional, paper-specific sections to include."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from pidob_design.design.validation import FieldChecker, describe_value, did_you_mean

__all__ = ["REPORT_SECTIONS", "ReportOptions"]

REPORT_SECTIONS: Mapping[str, str] = MappingProxyType(
    {
        "audit": "the paper audit",
        "typos": "the readings of the paper's typos",
        "scaling": "the ρ-scaling study (paper eq. 5)",
    }
)
"""The optional report sections that speak of the paper rather than of the design."""


@dataclass(frozen=True)
class ReportOptions:
    """``[report]``: which optional, paper-specific sections the report includes.

    Attributes
    ----------
    sections : tuple of str
        Keys of :data:`REPORT_SECTIONS` to include. The ``paper`` preset lists all three;
        a design of one's own includes none unless it asks (the report's summary names the
        sections left out).
    """

    sections: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check = FieldChecker(self, "report")
        if not isinstance(self.sections, tuple) or not all(
            isinstance(item, str) for item in self.sections
        ):
            shown = describe_value(self.sections)
            check.fail("sections", f"expected a list of section names, got {shown}")
        for item in self.sections:
            if item not in REPORT_SECTIONS:
                check.fail(
                    "sections",
                    f"unknown section {describe_value(item)}"
                    + did_you_mean(item, REPORT_SECTIONS)
                    + f" (choose from {', '.join(REPORT_SECTIONS)})",
                )
