"""Argument helpers shared by the command modules."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from pidob_design.design import Design, load_design
from pidob_design.errors import UsageError
from pidob_design.serialisation import to_jsonable

__all__ = [
    "add_design_argument",
    "add_epsilon_arguments",
    "add_json_flag",
    "epsilon_from_args",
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


def add_epsilon_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--epsilon EPS [EPS EPS]`` and ``--mismatch`` (the observer's inertia-model error)."""
    parser.add_argument(
        "--epsilon",
        type=float,
        nargs="+",
        metavar="EPS",
        help="observer inertia mismatch ε (1 or 3 values), Ĵ = J(I + diag ε)",
    )
    parser.add_argument(
        "--mismatch",
        action="store_true",
        help="use the design's mismatch (mismatch.epsilon, or drawn from mismatch.interval)",
    )


def epsilon_from_args(arguments: argparse.Namespace) -> list[float] | str | None:
    """The ε of ``--epsilon`` (three values), ``"design"`` for ``--mismatch``, or None."""
    if arguments.epsilon is not None and arguments.mismatch:
        raise UsageError("--epsilon: give either --epsilon or --mismatch, not both")
    if arguments.mismatch:
        return "design"
    if arguments.epsilon is None:
        return None
    values = arguments.epsilon
    if len(values) not in (1, 3):
        raise UsageError(f"--epsilon: expected 1 or 3 values, got {len(values)}")
    if any(not math.isfinite(value) or value <= -1.0 for value in values):
        raise UsageError("--epsilon: each ε must be finite and > −1")
    return values * 3 if len(values) == 1 else values
