"""The ``pidob`` command line: a thin argparse front end, one module per command group.

Each module in :data:`COMMAND_MODULES` defines ``register(subparsers)``, which adds its
subcommands and sets ``handler`` to a function of the parsed arguments returning an exit code.
Bad input raises :class:`~pidob_design.errors.PidobError`; :func:`main` turns it into one line
on stderr and exit status 2 (``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from pidob_design import __version__
from pidob_design.errors import PidobError

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES: tuple[str, ...] = (
    "design_commands",
    "symbolic_commands",
    "analysis_commands",
    "campaign_commands",
    "bounds_commands",
    "explorer_commands",
    "simulation_commands",
    "report_commands",
)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"error: {self.prog}: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the full ``pidob`` parser with every registered subcommand."""
    parser = _Parser(
        prog="pidob",
        description="Design, verify and defend PI disturbance-observer attitude controllers.",
    )
    parser.add_argument("--version", action="version", version=f"pidob {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show tracebacks instead of one-line errors"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"pidob_design.cli.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pidob`` with ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    options = parser.parse_args(arguments)
    debug = options.debug or getattr(options, "sub_debug", False)
    try:
        return int(options.handler(options) or 0)
    except PidobError as error:
        if debug:
            raise
        print(f"error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        if debug:
            raise
        print("error: interrupted", file=sys.stderr)
        return 130
