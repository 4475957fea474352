"""Audit results: :class:`AuditItem` and :class:`AuditReport`, and number formatting."""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["VERDICTS", "AuditItem", "AuditReport", "format_number", "format_numbers", "json_safe"]

VERDICTS: tuple[str, str, str] = ("holds", "fails", "ambiguous")


def json_safe(value: Any) -> Any:
    """Convert numbers, arrays and sympy objects to JSON: complex as [re, im], ±inf/nan as text.

    Symbolic (non-numeric) sympy expressions become their string form.
    """
    if isinstance(value, sp.Basic):
        if not value.is_number:
            return str(value)
        value = float(value) if value.is_extended_real else complex(value)
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, list | tuple | np.ndarray):
        return [json_safe(v) for v in value]
    if isinstance(value, bool | str) or value is None:
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, complex | np.complexfloating):
        return [json_safe(value.real), json_safe(value.imag)]
    if isinstance(value, int | np.integer):
        return int(value)
    number = float(value)
    return number if np.isfinite(number) else str(number)


@dataclass(frozen=True)
class AuditItem:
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
    """

    id: str
    location: str
    claim: str
    derived: str
    verdict: str
    evidence: str
    values: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: {self.verdict!r} is not one of {VERDICTS}")

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary."""
        return {
            "id": self.id,
            "location": self.location,
            "claim": self.claim,
            "derived": self.derived,
            "verdict": self.verdict,
            "evidence": self.evidence,
            "values": json_safe(dict(self.values)),
        }


@dataclass(frozen=True)
class AuditReport:
    """All audit items, in the order of the paper."""

    items: tuple[AuditItem, ...]

    def __getitem__(self, item_id: str) -> AuditItem:
        for item in self.items:
            if item.id == item_id:
                return item
        raise KeyError(item_id)

    @property
    def counts(self) -> Mapping[str, int]:
        """Number of items per verdict."""
        return MappingProxyType({v: sum(i.verdict == v for i in self.items) for v in VERDICTS})

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with ``items`` and ``counts``."""
        return {"items": [item.to_dict() for item in self.items], "counts": dict(self.counts)}

    def _repr_html_(self) -> str:
        rows = "".join(
            "<tr>"
            + "".join(
                f"<td>{html.escape(text)}</td>"
                for text in (
                    item.id,
                    item.location,
                    item.claim,
                    item.derived,
                    item.verdict,
                    item.evidence,
                )
            )
            + "</tr>"
            for item in self.items
        )
        header = "".join(
            f"<th>{name}</th>"
            for name in ("id", "location", "claim", "derived", "verdict", "evidence")
        )
        return f"<table><thead><tr>{header}</tr></thead><tbody>{rows}</tbody></table>"


def format_number(value: complex | float, digits: int = 4) -> str:
    value = complex(value)
    if abs(value.imag) < 1e-12 * max(1.0, abs(value.real)):
        return f"{value.real:.{digits}g}"
    sign = "+" if value.imag >= 0 else "-"
    return f"{value.real:.{digits}g}{sign}{abs(value.imag):.{digits}g}j"


def format_numbers(values: Sequence[complex | float]) -> str:
    return ", ".join(format_number(v) for v in values)
