"""``pidob explore``: write the offline k1/k2 explorer page of a design."""

from __future__ import annotations

import argparse
import webbrowser
from pathlib import Path

from pidob_design.cli.common import add_design_argument, load_design_from_args
from pidob_design.cli.outputs import check_output, output_file
from pidob_design.errors import UsageError
from pidob_design.explorer import build_explorer_page

__all__ = ["register"]


def explore(arguments: argparse.Namespace) -> int:
    """Build the page, write it atomically and optionally open it in the browser."""
    design = load_design_from_args(arguments)
    target = Path(arguments.out) if arguments.out else Path(f"{design.slug}-explorer.html")
    if target.exists() and target.is_dir():
        raise UsageError(f"--out: {target} is a folder; give a file name such as explorer.html")
    check_output(target, "--out", folder=False)
    page = build_explorer_page(design)
    path = page.write(target)
    print(f"wrote {path}")
    if arguments.open:
        webbrowser.open(path.resolve().as_uri())
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``explore``."""
    parser = subparsers.add_parser(
        "explore",
        help="write the offline k1/k2 explorer page",
        description=(
            "Write a self-contained HTML page that recomputes the observer analysis live as "
            "k1, k2, the scaling law, bζ and the sample period change. It needs no network."
        ),
    )
    add_design_argument(parser, optional=True)
    parser.add_argument(
        "--out",
        type=output_file,
        metavar="FILE.html",
        help="output file (default: <design>-explorer.html in the current folder)",
    )
    parser.add_argument(
        "--open", action="store_true", help="open the page in the default web browser"
    )
    parser.set_defaults(handler=explore)
