"""``pidob bounds``: guaranteed estimation and attitude error bounds, and the switching check."""

from __future__ import annotations

import argparse

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.design.schema import AXES
from pidob_design.lti.bounds import SUMMARY_ROWS, BoundsReport, compute_bounds

__all__ = ["format_bounds_table", "register"]


def format_bounds_table(report: BoundsReport) -> str:
    """Return the human-readable form of ``report``: an aligned table, verdicts and notes."""
    header = ["quantity", "unit", *AXES]
    rows = [
        [label, unit, *(getter(item) for item in report.axes)]
        for label, unit, getter in SUMMARY_ROWS
    ]
    widths = [max(len(row[column]) for row in [header, *rows]) for column in range(len(header))]

    def line(cells: list[str]) -> str:
        left = [cells[0].ljust(widths[0]), cells[1].ljust(widths[1])]
        right = [cell.rjust(width) for cell, width in zip(cells[2:], widths[2:], strict=True)]
        return "  ".join(left + right).rstrip()

    output = [
        f"bounds for design {report.design_name!r} ({report.law} law; |ζ| ≤ bζ, Ĵ = J)",
        line(header),
        line(["-" * width for width in widths]),
        *(line(row) for row in rows),
        "",
        "verdicts:",
    ]
    for verdict in report.verdicts:
        margin = "" if verdict.margin is None else f" (margin {verdict.margin:.4g} {verdict.unit})"
        output.append(f"  {'PASS' if verdict.passed else 'FAIL'}  {verdict.name}{margin}")
    output.append("")
    output.append("notes:")
    output.extend(f"  - {note}" for note in report.notes)
    return "\n".join(output)


def bounds(arguments: argparse.Namespace) -> int:
    """Compute and print the bounds of the design."""
    report = compute_bounds(load_design_from_args(arguments))
    if arguments.json:
        print_json(report.to_dict())
    else:
        print(format_bounds_table(report))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bounds``."""
    parser = subparsers.add_parser(
        "bounds",
        help="guaranteed error bounds and the switching-law check",
        description=(
            "Guaranteed bounds on the estimation error (exact, invariant ellipsoid, textbook "
            "Lyapunov), the attitude error bound they imply, and the switching law's region "
            "of attraction, per axis."
        ),
    )
    add_design_argument(parser, optional=True)
    add_json_flag(parser)
    parser.set_defaults(handler=bounds)
