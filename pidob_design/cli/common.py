"""Argument helpers shared by the command modules."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from pidob_design.design import Design, load_design
from pidob_design.serialisation import to_jsonable

__all__ = [
    "add_design_argument",
    "add_json_flag",
    "load_design_from_args",
    "print_json",
]


def add_design_argument(parser: argparse.ArgumentParser, *, optional: bool = True) -> None:
    """Add the DESIGN positional (a file path or preset name) and repeatable ``--set``.

    With ``optional`` the design defaults to the bundled ``paper`` preset.
    """
    parser.add_argument(
        "design",
        metavar="DESIGN",
        nargs="?" if optional else None,
        default="paper" if optional else None,
        help="design file (.toml) or preset name" + (" (default: paper)" if optional else ""),
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a design entry, e.g. --set observer.k1=20 (repeatable)",
    )
    parser.add_argument("--debug", dest="sub_debug", action="store_true", help=argparse.SUPPRESS)


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--json``: machine-readable output on stdout."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


def load_design_from_args(arguments: argparse.Namespace) -> Design:
    """Load the design named by the DESIGN positional with its ``--set`` overrides."""
    return load_design(arguments.design, tuple(arguments.overrides))


def print_json(value: Any) -> None:
    """Print ``value`` as indented JSON on stdout (NaN and infinity are refused)."""
    json.dump(to_jsonable(value), sys.stdout, indent=2, allow_nan=False, ensure_ascii=False)
    sys.stdout.write("\n")
