"""Section 9, provenance: the design as given and resolved, its SHA-256, versions, commit, seeds."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.report.blocks import Cell, Paragraph, Preformatted, SectionContext, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.provenance import collect_provenance
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome

__all__ = ["SECTION"]


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Collect the provenance of the report."""
    return SectionOutcome(collect_provenance(inputs.design, inputs.now).to_dict())


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Tables of identity, software and seeds; the design file as given and as resolved."""
    data = results["provenance"]
    overrides = ", ".join(data["overrides"]) if data["overrides"] else "none"
    commit = data["git_commit"] or "not a git checkout"
    if data["git_commit"] and data["git_dirty"]:
        commit += " (with local changes)"
    mono = Markup('<span class="mono">{}</span>').format
    identity = context.table(
        "Identity of the inputs.",
        ("Item", "Value"),
        (
            ("Design file", mono(data["origin"])),
            ("SHA-256 of the file as given", mono(data["design_sha256"])),
            ("Preset it builds on", data["preset"] or "none"),
            ("Command-line overrides (--set)", mono(overrides)),
            ("Toolbox source commit", mono(commit)),
            ("Simulation seed (noise, drawn ε)", Cell(str(data["seeds"]["simulation"]), True)),
            ("Monte Carlo seed", Cell(str(data["seeds"]["montecarlo"]), True)),
            ("Generated (UTC)", mono(data["generated_at"])),
        ),
        widths=("38%", "62%"),
    )
    packages = [("Python", Cell(data["python"], True))] + [
        (name, Cell(version or "not installed", True)) for name, version in data["packages"].items()
    ]
    software = context.table(
        "Software versions.", ("Package", "Version"), packages, widths=("38%", "62%"), compact=True
    )
    return SectionContext(
        key="provenance",
        title="Provenance",
        lead=(
            "What this report was computed from. Two runs on the same inputs give the same "
            "results.json except for the generation time."
        ),
        blocks=(
            identity,
            software,
            Subsection(
                "Design file as given",
                (
                    Paragraph("The file exactly as read, before the preset and the overrides."),
                    Preformatted(data["design_text"] or "(no file)"),
                ),
                anchor="sec-provenance-given",
            ),
            Subsection(
                "Design as resolved",
                (
                    Paragraph(
                        "Preset, file, overrides and defaults merged: every value the "
                        "computations used."
                    ),
                    Preformatted(data["resolved_toml"]),
                ),
                anchor="sec-provenance-resolved",
            ),
        ),
    )


SECTION = Section(
    key="provenance",
    title="Provenance",
    compute=compute,
    render=render,
    compute_last=True,
    stage="provenance",
)
