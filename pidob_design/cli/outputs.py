"""Arguments checked when they are read, before any work is done: output locations and
counts with a documented limit.

Use :data:`output_folder` or :data:`output_file` as the ``type`` of an ``--out``/``--csv``
argument and :func:`count` for ``--points``/``--samples``. :func:`check_arguments`, called
once by :func:`pidob_design.cli.main` right after parsing, refuses a bad value with a
:class:`~pidob_design.errors.UsageError` naming the argument (one line, exit status 2).
:func:`check_output` checks a location computed later (a default named after the design).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pidob_design.atomic import output_problem
from pidob_design.errors import UsageError

__all__ = [
    "Count",
    "OutputLocation",
    "check_arguments",
    "check_output",
    "count",
    "output_file",
    "output_folder",
]


class OutputLocation:
    """argparse type of an output folder or file, judged by :func:`check_arguments`.

    Parameters
    ----------
    folder : bool
        True for a folder, False for a file.
    """

    def __init__(self, folder: bool) -> None:
        self.folder = folder
        self.__name__ = "output folder" if folder else "output file"

    def __call__(self, text: str) -> Path:
        return Path(text)

    def refusal(self, value: Path) -> str | None:
        """Why ``value`` cannot be written, or None."""
        return output_problem(value, folder=self.folder)


output_folder = OutputLocation(folder=True)
"""An output folder: exists or can be made, writable, not a file, not a dangling link."""

output_file = OutputLocation(folder=False)
"""An output file: its folder exists or can be made and is writable; not itself a folder."""


class Count:
    """argparse type of a whole number from ``minimum`` to the documented ``limit``.

    Parameters
    ----------
    limit : int
        Largest accepted value (one of :mod:`pidob_design.design.limits`).
    what : str
        What is counted, named in the refusal ("points", "samples").
    minimum : int
        Smallest accepted value.
    """

    def __init__(self, limit: int, what: str, minimum: int = 1) -> None:
        self.limit, self.what, self.minimum = limit, what, minimum
        self.__name__ = what

    def __call__(self, text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None

    def refusal(self, value: int) -> str | None:
        """Why ``value`` is out of range, or None."""
        if value < self.minimum:
            return f"must be at least {self.minimum}, got {value}"
        if value > self.limit:
            return f"{value:,} exceeds the limit of {self.limit:,} {self.what}"
        return None


def count(limit: int, what: str, minimum: int = 1) -> Count:
    """A :class:`Count` argument type; see there."""
    return Count(limit, what, minimum)


def _actions(parser: argparse.ArgumentParser, options: argparse.Namespace) -> Iterator[Any]:
    yield from parser._actions
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            chosen = action.choices.get(getattr(options, action.dest or "", None) or "")
            if chosen is not None:
                yield from _actions(chosen, options)


def check_arguments(parser: argparse.ArgumentParser, options: argparse.Namespace) -> None:
    """Refuse the first parsed value whose type (:class:`OutputLocation`, :class:`Count`)
    finds a problem with it.

    Raises
    ------
    UsageError
        ``"--out: PATH exists and is not a folder"`` and the like.
    """
    for action in _actions(parser, options):
        judge = getattr(action.type, "refusal", None)
        value = getattr(options, action.dest, None)
        if judge is None or value is None:
            continue
        problem = judge(value)
        if problem is not None:
            name = action.option_strings[0] if action.option_strings else action.metavar
            raise UsageError(f"{name}: {problem}")


def check_output(path: Path, argument: str, *, folder: bool) -> Path:
    """Refuse ``path`` (the location of ``argument``) with a :class:`UsageError` if unwritable."""
    problem = output_problem(path, folder=folder)
    if problem is not None:
        raise UsageError(f"{argument}: {problem}")
    return path
