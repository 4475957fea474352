"""Audit results: :class:`AuditItem` and :class:`AuditReport`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from pidob_design.display import html_table
from pidob_design.serialisation import Serialisable
from pidob_design.symbolic.serialise import sympy_value

__all__ = ["VERDICTS", "AuditItem", "AuditReport"]

VERDICTS: tuple[str, str, str] = ("holds", "fails", "ambiguous")


@dataclass(frozen=True)
class AuditItem(Serialisable):
    """One claim of the paper with its computed verdict.

    Attributes
    ----------
    id : str
        Stable identifier, e.g. ``"observer-eigenvalues"``.
    location : str
        Where the claim stands in the paper.
    claim : str
        The claim, as the paper makes it.
    derived : str
        What the toolbox derives instead (or confirms).
    verdict : {"holds", "fails", "ambiguous"}
    evidence : str
        Computed at call time from the derivation and the bridge.
    values : Mapping
        The numbers behind ``evidence`` (JSON-safe).
    claimed_latex, derived_latex : str
        The claim's and the derivation's formulas as LaTeX (printed by :func:`sympy.latex`
        from the compared expressions, for the report's typeset equations); "" where the
        claim states no formula. ``claim``, ``derived`` and ``evidence`` print the same
        formulas as one line of text (:func:`pidob_design.symbolic.text.formula_text`).
    """

    id: str
    location: str
    claim: str
    derived: str
    verdict: str
    evidence: str
    values: Mapping[str, Any] = field(default_factory=dict)
    claimed_latex: str = ""
    derived_latex: str = ""

    json_fallback = staticmethod(sympy_value)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: {self.verdict!r} is not one of {VERDICTS}")


@dataclass(frozen=True)
class AuditReport(Serialisable):
    """All audit items, in the order of the paper."""

    items: tuple[AuditItem, ...]

    json_properties = ("counts",)

    def __getitem__(self, item_id: str) -> AuditItem:
        for item in self.items:
            if item.id == item_id:
                return item
        raise KeyError(item_id)

    @property
    def counts(self) -> Mapping[str, int]:
        """Number of items per verdict."""
        return MappingProxyType({v: sum(i.verdict == v for i in self.items) for v in VERDICTS})

    def _repr_html_(self) -> str:
        columns = ("id", "location", "claim", "derived", "verdict", "evidence")
        rows = ([getattr(item, name) for name in columns] for item in self.items)
        return html_table(columns, rows, row_headers=False)
