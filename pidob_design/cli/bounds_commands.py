"""``pidob bounds``: guaranteed estimation and attitude error bounds, and the switching check.

With ``--empirical`` the design's scenario is also simulated (nominal, and with the design's
mismatch ε) and the simulated peaks are set against the bounds
(:func:`pidob_design.sim.bound_check.validate_bounds`); the JSON gains a ``closed_loop`` block
and its ``empirical`` block holds the bounds from the lumped-disturbance rate measured with
mismatch.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections import Counter
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.design.requirements import Verdict
from pidob_design.design.schema import AXES
from pidob_design.lazy import lazy_import
from pidob_design.lti.bounds import SUMMARY_ROWS, BoundsReport, compute_bounds

if TYPE_CHECKING:
    from pidob_design.sim.bound_check import BoundValidation

# the closed-loop check simulates; only ``--empirical`` loads the simulator
bound_check = lazy_import("pidob_design.sim.bound_check")
bound_check_results = lazy_import("pidob_design.sim.bound_check_results")

__all__ = ["format_bounds_table", "format_closed_loop_table", "register"]

_VERDICT_WORDS = {verdict: verdict.value.upper() for verdict in Verdict}
"""How the text output writes each verdict (the JSON carries the verdict's own word)."""


def _aligned_table(
    rows: Sequence[tuple[str, str, Callable[[object], str]]], axes: Sequence[object]
) -> list[str]:
    header = ["quantity", "unit", *AXES]
    cells = [[label, unit, *(getter(item) for item in axes)] for label, unit, getter in rows]
    widths = [max(len(row[column]) for row in [header, *cells]) for column in range(len(header))]

    def line(values: list[str]) -> str:
        left = [values[0].ljust(widths[0]), values[1].ljust(widths[1])]
        right = [cell.rjust(width) for cell, width in zip(values[2:], widths[2:], strict=True)]
        return "  ".join(left + right).rstrip()

    return [line(header), line(["-" * width for width in widths]), *(line(row) for row in cells)]


def _assumption_lines(report: BoundsReport) -> list[str]:
    """One line saying whether the figures are guarantees, and which assumptions fail."""
    broken = report.broken_assumptions
    if report.guaranteed:
        return ["every figure below is guaranteed for the model of paper eqs. 1–4 with Ĵ = J"]
    if not broken.cascade:
        return ["estimates where marked: some bound has no a-priori basis on this design"]
    lines = [f"ESTIMATES, not guarantees: the design breaks {', '.join(broken.cascade)}"]
    if broken.observer != broken.cascade:
        observer = ", ".join(broken.observer) or "none"
        lines.append(f"  (broken for the |e| bounds: {observer})")
    return lines


def format_bounds_table(report: BoundsReport) -> str:
    """Return the human-readable form of ``report``: an aligned table, verdicts and notes."""
    output = [
        f"bounds for design {report.design_name!r} ({report.law} law; |ζ| ≤ bζ, Ĵ = J)",
        *_assumption_lines(report),
        *_aligned_table(SUMMARY_ROWS, report.axes),
        "",
        "verdicts:",
    ]
    width = max((len(_VERDICT_WORDS[item.verdict]) for item in report.verdicts), default=0)
    for check in report.verdicts:
        word = _VERDICT_WORDS[check.verdict].ljust(width)
        reason = f": {check.reason}" if check.reason else ""
        output.append(f"  {word}  {check.name}{reason}")
    output.append(f"overall: {_VERDICT_WORDS[report.verdict]}")
    output.append("")
    output.append("notes:")
    output.extend(f"  - {note}" for note in report.notes)
    return "\n".join(output)


def format_closed_loop_table(validation: BoundValidation) -> str:
    """Return the human-readable closed-loop check: per scenario a table, the items that did
    not pass and the informational ones whose figure the simulation exceeded."""
    output = ["closed loop: simulated peaks against the bounds (empirical figures: no guarantee)"]
    for scenario in validation.scenarios:
        epsilon = ", ".join(f"{value:.4g}" for value in scenario.epsilon)
        comparisons = scenario.comparisons
        decisive = [
            item for item in comparisons if item.kind not in bound_check_results.INFORMATIONAL_KINDS
        ]
        counts = Counter(item.verdict for item in decisive)
        tally = ", ".join(
            f"{counts[verdict]} {verdict.value}" for verdict in Verdict if counts[verdict]
        )
        informational = [
            item for item in comparisons if item.kind in bound_check_results.INFORMATIONAL_KINDS
        ]
        if informational:
            within = sum(item.within is True for item in informational)
            exceeded = sum(item.within is False for item in informational)
            tally += ("; " if tally else "") + (
                f"{len(informational)} informational ({within} within the figure, "
                f"{exceeded} exceeded)"
            )
        output += [
            "",
            f"{scenario.scenario} (ε = [{epsilon}]; late window t ≥ {scenario.attitude_start:g} s)",
            f"  {scenario.a_priori_statement}",
            *_aligned_table(bound_check_results.SUMMARY_ROWS, scenario.axes),
            f"checks: {tally or 'none to compare'}; scenario {scenario.verdict.value}"
            + ("; the run diverged" if scenario.diverged else ""),
        ]
        output += [
            f"  {_VERDICT_WORDS[item.verdict]}  {item.name} ({item.kind}): {item.reason}"
            for item in decisive
            if item.verdict is not Verdict.PASS
        ]
        output += [
            f"  EXCEEDED (informational)  {item.name} ({item.kind}): {item.reason}"
            for item in informational
            if item.within is False
        ]
    output.append("")
    output.append("notes:")
    output.extend(f"  - {note}" for note in validation.notes)
    return "\n".join(output)


def bounds(arguments: argparse.Namespace) -> int:
    """Compute and print the bounds of the design (and the closed-loop check if asked)."""
    design = load_design_from_args(arguments)
    if not arguments.empirical:
        report = compute_bounds(design)
        if arguments.json:
            print_json(report.to_dict())
        else:
            print(format_bounds_table(report))
        return 0
    validation = bound_check.validate_bounds(design, epsilon="design")
    # the a-priori part is the design's (nominal run, Ĵ = J); the empirical set is the
    # mismatch run's lumped rate
    nominal, mismatch = (
        validation.scenario("nominal").bounds,
        validation.scenario("mismatch").bounds,
    )
    extra = tuple(
        note
        for note in mismatch.notes
        if note not in nominal.notes and not note.startswith("estimates, not guarantees")
    )
    report = dataclasses.replace(nominal, empirical=mismatch.empirical, notes=nominal.notes + extra)
    if arguments.json:
        data = report.to_dict()
        data["closed_loop"] = validation.to_dict(include_bounds=False)
        print_json(data)
    else:
        print(format_bounds_table(report))
        print()
        print(format_closed_loop_table(validation))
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
    parser.add_argument(
        "--empirical",
        action="store_true",
        help=(
            "also simulate the design's scenario (nominal and with the design's mismatch ε) "
            "and set the simulated peaks against the bounds; adds a closed_loop block and the "
            "empirical bounds from the measured lumped-disturbance rate (not guarantees)"
        ),
    )
    parser.set_defaults(handler=bounds)
