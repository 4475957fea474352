"""Companion page: the offline k1/k2 explorer of :mod:`pidob_design.explorer`, linked from the
report as ``explorer.html``."""

from __future__ import annotations

from pidob_design.design import Design
from pidob_design.explorer import build_explorer_page
from pidob_design.report.sections import Companion

__all__ = ["COMPANION"]


def build(design: Design) -> bytes:
    """The explorer page of ``design``, starting from its gains."""
    return build_explorer_page(design).html.encode("utf-8")


COMPANION = Companion(
    key="explorer", label="Interactive k1/k2 explorer", filename="explorer.html", build=build
)
