"""``pidob report`` and ``pidob compare``: design-review reports, HTML and PDF.

Both start the symbolic derivations in a forked process (:mod:`pidob_design.report.early`)
before they import the report stack, which is why the report package is imported inside the
commands.
"""

from __future__ import annotations

import argparse
import signal
import sys
from types import FrameType

from pidob_design.cli.common import print_json
from pidob_design.cli.outputs import check_output, output_folder
from pidob_design.design import Design, load_design
from pidob_design.errors import UsageError
from pidob_design.report.background import BackgroundOutcome
from pidob_design.report.early import EarlyDerivations

__all__ = ["register"]


def _terminate(signum: int, frame: FrameType | None) -> None:
    """Turn SIGTERM into an exception, so the staging folder of a report is removed."""
    raise KeyboardInterrupt


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _load_all(references: list[str], overrides: list[str]) -> list[Design]:
    """Load and validate every design before anything is written."""
    return [load_design(reference, tuple(overrides)) for reference in references]


def _check_unique(designs: list[Design]) -> None:
    slugs = [design.slug for design in designs]
    duplicates = sorted({slug for slug in slugs if slugs.count(slug) > 1})
    if duplicates:
        raise UsageError(
            f"DESIGN: two designs would write the same folder {duplicates[0]!r}; rename one"
        )


def _early_derivations(quiet: bool) -> EarlyDerivations:
    """Start the derivations; their time is announced as a shared stage run in parallel."""

    def announce(outcome: BackgroundOutcome, kept: bool) -> None:
        from pidob_design.report.builder import Stopwatch, stderr_progress

        Stopwatch("(all designs)", None if quiet else stderr_progress).record(
            "shared: symbolic derivation " + ("(read from the cache)" if kept else "(in parallel)"),
            outcome.seconds,
            outcome.cpu_seconds,
            in_parallel=not kept,
        )

    return EarlyDerivations(announce)


def report(arguments: argparse.Namespace) -> int:
    """Write ``<out>/<slug>/`` for every design."""
    signal.signal(signal.SIGTERM, _terminate)
    designs = _load_all(arguments.designs, arguments.overrides)
    _check_unique(designs)
    for design in designs:
        check_output(arguments.out / design.slug, "--out", folder=True)
    early = _early_derivations(arguments.quiet)
    try:
        from pidob_design.report.builder import build_reports, stderr_progress

        progress = None if arguments.quiet else stderr_progress
        outputs = build_reports(
            designs, arguments.out, progress=progress, pdf=not arguments.no_pdf, jobs=arguments.jobs
        )
    finally:
        early.cancel()
    if not arguments.json:
        for output in outputs:
            print(f"wrote {output.folder}/index.html ({output.total_seconds:.1f} s)")
    if arguments.json:
        print_json(
            [
                {
                    "name": output.name,
                    "folder": str(output.folder),
                    "files": list(output.files),
                    "sections": list(output.sections),
                    "timings": {item.stage: item.seconds for item in output.timings},
                }
                for output in outputs
            ]
        )
    return 0


def compare(arguments: argparse.Namespace) -> int:
    """Write one side-by-side report of two or more designs; warnings come first."""
    signal.signal(signal.SIGTERM, _terminate)
    designs = _load_all(arguments.designs, arguments.overrides)
    _check_unique(designs)
    early = _early_derivations(arguments.quiet)
    try:
        from pidob_design.report.builder import stderr_progress
        from pidob_design.report.comparison import (
            build_comparison,
            check_comparable,
            comparison_slug,
        )

        warnings = check_comparable(designs, force=arguments.force)
        for line in warnings:
            print(line, file=sys.stderr, flush=True)
        check_output(arguments.out / comparison_slug(designs), "--out", folder=True)
        progress = None if arguments.quiet else stderr_progress
        output = build_comparison(
            designs,
            arguments.out,
            progress=progress,
            pdf=not arguments.no_pdf,
            force=arguments.force,
        )
    finally:
        early.cancel()
    if arguments.json:
        print_json(
            {
                "folder": str(output.folder),
                "files": list(output.files),
                "warnings": warnings,
                "timings": {item.stage: item.seconds for item in output.timings},
            }
        )
    else:
        print(f"wrote {output.folder}/index.html ({output.total_seconds:.1f} s)")
    return 0


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a design entry in every design, e.g. --set observer.k1=20 (repeatable)",
    )
    parser.add_argument(
        "--out",
        type=output_folder,
        default="reports",
        metavar="DIR",
        help="parent folder of the report folders (default: reports)",
    )
    parser.add_argument("--no-pdf", action="store_true", help="skip the PDF (faster drafts)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.add_argument("--json", action="store_true", help="print what was written as JSON")
    parser.add_argument("--debug", dest="sub_debug", action="store_true", help=argparse.SUPPRESS)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``report`` and ``compare``."""
    parser = subparsers.add_parser(
        "report",
        help="write design-review reports (HTML, PDF, results.json)",
        description="Write reports/<name>/ for every design: a self-contained index.html, "
        "<name>.pdf, results.json, the figures and the verification traces.",
    )
    parser.add_argument(
        "designs", metavar="DESIGN", nargs="+", help="design files (.toml) or preset names"
    )
    parser.add_argument(
        "--jobs",
        type=_positive_int,
        default=None,
        metavar="N",
        help="build up to N reports in parallel (default: one per CPU)",
    )
    _common(parser)
    parser.set_defaults(handler=report)

    parser = subparsers.add_parser(
        "compare",
        help="compare two or more designs side by side (HTML and PDF)",
        description="Write one report with designs A, B, … side by side. It first states "
        "where the designs differ beyond their gains (vehicle, scenario, sampling, noise, "
        "Monte Carlo settings, limits) and refuses designs of different vehicles unless "
        "--force. A design is called better only where a requirement or a loop margin "
        "separates it from the others; elsewhere the signed difference to A is shown.",
    )
    parser.add_argument(
        "designs",
        metavar="DESIGN",
        nargs="+",
        help="two to eight designs (files or presets); the first, A, is the reference",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="compare designs of different vehicles anyway (the warnings stay)",
    )
    _common(parser)
    parser.set_defaults(handler=compare)
