"""``pidob validate`` and ``pidob show``: check a design and print it resolved."""

from __future__ import annotations

import argparse
import sys

import tomli_w

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.lti.stability_checks import stability_warnings

__all__ = ["register"]


def validate(arguments: argparse.Namespace) -> int:
    """Load and validate the design; print one line saying so, then any stability warning.

    Gains that make the observer, the backstepping loop or the linearised closed loop
    unstable are valid input: they are warned about (on stderr, exit status 0).
    """
    design = load_design_from_args(arguments)
    warnings = stability_warnings(design)
    if arguments.json:
        print_json(
            {
                "valid": True,
                "name": design.name,
                "source": design.source.origin,
                "warnings": list(warnings),
            }
        )
    else:
        count = f" ({len(warnings)} stability warning{'s' * (len(warnings) > 1)})"
        print(
            f"ok: {design.source.origin}: design {design.name!r} is valid{count * bool(warnings)}"
        )
        for warning in warnings:
            print(f"warning: {warning}", file=sys.stderr)
    return 0


def show(arguments: argparse.Namespace) -> int:
    """Print the resolved design (preset, file, overrides and defaults) as TOML or JSON."""
    design = load_design_from_args(arguments)
    data = design.to_dict()
    if arguments.json:
        print_json(data)
    else:
        sys.stdout.write(f"# resolved from {design.source.origin}\n")
        for override in design.source.overrides:
            sys.stdout.write(f"# --set {override}\n")
        sys.stdout.write(tomli_w.dumps(data))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``validate`` and ``show``."""
    parser = subparsers.add_parser(
        "validate", help="check a design file", description="Check a design file or preset."
    )
    add_design_argument(parser, optional=False)
    add_json_flag(parser)
    parser.set_defaults(handler=validate)

    parser = subparsers.add_parser(
        "show",
        help="print the resolved design",
        description="Print the resolved design, with overrides and defaults, as TOML or JSON.",
    )
    add_design_argument(parser, optional=False)
    add_json_flag(parser)
    parser.set_defaults(handler=show)
