"""Typed reading of TOML tables, with errors that name the key path, file and line.

Shared by the design loader and the campaign loader.
"""

from __future__ import annotations

import os
import re
import tomllib
from typing import Any

from pidob_design.design.limits import MAX_FILE_BYTES, MAX_NESTING
from pidob_design.design.validation import (
    check_choice,
    check_integer,
    check_interval,
    check_number,
    describe_value,
    did_you_mean,
)
from pidob_design.design.vehicle import Vector3
from pidob_design.errors import DesignError, MultipleDesignError

__all__ = [
    "TableReader",
    "check_nesting",
    "check_number",
    "describe_value",
    "did_you_mean",
    "key_lines",
    "locate_error",
    "read_file",
    "read_limited",
    "read_toml",
]


class TableReader:
    """A view of one TOML table that reads typed values and refuses unknown keys."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, dict):
            raise DesignError(path, f"expected a table, got {describe_value(data)}")
        self.data = data
        self.path = path
        self.read: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def has(self, name: str) -> bool:
        self.read.add(name)  # known to this table, for did-you-mean
        return name in self.data

    def raw(self, name: str, default: Any = None) -> Any:
        self.read.add(name)
        return self.data.get(name, default)

    def table(self, name: str) -> TableReader:
        return TableReader(self.raw(name, {}), self.key(name))

    def _given(self, name: str, required: bool = False) -> bool:
        """Whether the table gives ``name``; refuse it as missing when ``required``."""
        self.read.add(name)  # known to this table, for did-you-mean
        if name in self.data:
            return True
        if required:
            raise DesignError(self.key(name), "required but missing")
        return False

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        required: bool = False,
    ) -> float | None:
        if not self._given(name, required):
            return default
        return check_number(self.raw(name), self.key(name), positive, nonnegative)

    def integer(
        self, name: str, default: int, *, minimum: int = 0, maximum: int | None = None
    ) -> int:
        return check_integer(self.raw(name, default), self.key(name), minimum, maximum)

    def vector(
        self,
        name: str,
        default: Vector3 | None = None,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        length: int = 3,
        required: bool = False,
    ) -> Any:
        if not self._given(name, required):
            return default
        value = self.raw(name)
        key = self.key(name)
        if isinstance(value, list):
            if len(value) != length:
                raise DesignError(
                    key, f"expected {length} values, got {len(value)}: {describe_value(value)}"
                )
            items = [
                check_number(item, f"{key}[{index}]", positive, nonnegative)
                for index, item in enumerate(value)
            ]
            return tuple(items)
        number = check_number(value, key, positive, nonnegative)
        if length != 3:
            raise DesignError(key, f"expected {length} values, got {describe_value(value)}")
        return (number, number, number)

    def choice(self, name: str, default: str, choices: tuple[str, ...]) -> str:
        return check_choice(self.raw(name, default), self.key(name), choices)

    def text(self, name: str, default: str = "") -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise DesignError(self.key(name), f"expected a string, got {describe_value(value)}")
        return value

    def interval(self, name: str, default: tuple[float, float]) -> tuple[float, float]:
        if not self._given(name):
            return default
        low, high = self.vector(name, length=2)
        return check_interval(low, high, self.key(name))

    def finish(self) -> None:
        unknown = [name for name in self.data if name not in self.read]
        errors = [
            DesignError(self.key(name), "unknown key" + did_you_mean(name, self.read))
            for name in unknown
        ]
        if len(errors) == 1:
            raise errors[0]
        if errors:
            raise MultipleDesignError(errors)


def key_lines(text: str) -> dict[str, int]:
    """Map dotted key paths to the line that defines them, as far as TOML syntax shows."""
    lines: dict[str, int] = {}
    table = ""
    counts: dict[str, int] = {}
    header = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\s\"-]+?)\s*\]\]?\s*(#.*)?$")
    assignment = re.compile(r"^\s*([A-Za-z0-9_\"-]+(?:\s*\.\s*[A-Za-z0-9_\"-]+)*)\s*=")
    for number, line in enumerate(text.splitlines(), start=1):
        if match := header.match(line):
            name = re.sub(r"\s+", "", match.group(2)).replace('"', "")
            if match.group(1) == "[[":
                index = counts.get(name, 0)
                counts[name] = index + 1
                name = f"{name}[{index}]"
            table = name
            lines.setdefault(table, number)
        elif match := assignment.match(line):
            key = re.sub(r"\s+", "", match.group(1)).replace('"', "")
            lines.setdefault(f"{table}.{key}" if table else key, number)
    return lines


def locate_error(error: DesignError, text: str, origin: str) -> DesignError:
    """Attribute ``error`` to ``origin`` at the line of its key, or of the nearest enclosing
    table (``vehicle.inertia[1]`` falls back to ``vehicle.inertia``, then ``vehicle``)."""
    if error.source and error.source.startswith("--set"):
        return error
    lines = key_lines(text)
    candidates = [error.key, re.sub(r"\[\d+\]$", "", error.key)]
    while "." in candidates[-1]:
        candidates.append(candidates[-1].rsplit(".", 1)[0])
    line = next((lines[item] for item in candidates if item in lines), None)
    return error.located(origin, line)


_NESTING_ERROR = f"nested deeper than the limit of {MAX_NESTING} levels"


_KEY_PART_PATTERN = r"""(?:[A-Za-z0-9_-]+|"(?:[^"\\\n]|\\.)*"|'[^'\n]*')"""
_KEY_PART = re.compile(_KEY_PART_PATTERN)
_DOTTED_KEY = re.compile(rf"[ \t]*{_KEY_PART_PATTERN}(?:[ \t]*\.[ \t]*{_KEY_PART_PATTERN})*")


def _escaped(text: str, index: int) -> bool:
    """True when the character at ``index`` follows an odd run of backslashes."""
    start = index
    while start > 0 and text[start - 1] == "\\":
        start -= 1
    return (index - start) % 2 == 1


def _nesting_line(text: str) -> int | None:
    """The first line where arrays and inline tables nest deeper than :data:`MAX_NESTING`.

    A scan of brackets outside strings and comments, made before TOML parsing (which
    recurses once per level); table headers are skipped (their depth is judged after
    parsing, by :func:`check_nesting`).
    """
    depth, line, index, length = 0, 1, 0, len(text)
    at_line_start = True
    while index < length:
        character = text[index]
        if character == "\n":
            line, at_line_start = line + 1, True
            index += 1
            continue
        if character in " \t\r":
            index += 1
            continue
        if at_line_start and depth == 0 and character != "#":
            start = index + (2 if text.startswith("[[", index) else 1 if character == "[" else 0)
            key = _DOTTED_KEY.match(text, start)
            if key is not None and len(_KEY_PART.findall(key.group())) > MAX_NESTING:
                return line
            if character != "[":
                index = max(key.end() if key is not None else index, index + 1)
                at_line_start = False
                continue
        if character == "#" or (at_line_start and depth == 0 and character == "["):
            stop = text.find("\n", index)
            index = length if stop < 0 else stop
            continue
        at_line_start = False
        if character in "\"'":
            quote = (
                text[index : index + 3] if text[index : index + 3] in ('"""', "'''") else character
            )
            stop = index + len(quote)
            while True:
                stop = text.find(quote, stop)
                if stop < 0 or quote.startswith("'") or not _escaped(text, stop):
                    break
                stop += 1
            end = length if stop < 0 else stop + len(quote)
            line += text.count("\n", index, end)
            index = end
            continue
        if character in "[{":
            depth += 1
            if depth > MAX_NESTING:
                return line
        elif character in "]}":
            depth = max(0, depth - 1)
        index += 1
    return None


def check_nesting(data: Any, origin: str | None, key: str = "") -> None:
    """Refuse ``data`` (parsed TOML) nested deeper than :data:`MAX_NESTING` levels.

    Iterative, so that any depth is judged without recursion. ``key`` is the dotted path of
    ``data`` itself (its parts count as levels). The error names the first three levels of
    the offending key path.
    """
    pending: list[tuple[Any, tuple[str, ...]]] = [(data, tuple(key.split(".")) if key else ())]
    while pending:
        value, path = pending.pop()
        if len(path) > MAX_NESTING:
            shown = ".".join(path[:3]) + ("…" if len(path) > 3 else "")
            raise DesignError(shown, _NESTING_ERROR, source=origin)
        if isinstance(value, dict):
            pending.extend((item, (*path, str(name))) for name, item in value.items())
        elif isinstance(value, list):
            pending.extend((item, (*path, f"[{i}]")) for i, item in enumerate(value))


def read_limited(path: str | os.PathLike[str]) -> str:
    """The UTF-8 text of ``path``, refused before reading when over :data:`MAX_FILE_BYTES`.

    Raises
    ------
    OSError, UnicodeDecodeError
        When the file cannot be read (the caller names it).
    DesignError
        When it is larger than the limit.
    """
    with open(path, "rb") as stream:
        size = os.fstat(stream.fileno()).st_size
        if size > MAX_FILE_BYTES:
            raise DesignError(
                "", f"{size:,} bytes, larger than the limit of {MAX_FILE_BYTES:,}", str(path)
            )
        data = stream.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise DesignError("", f"larger than the limit of {MAX_FILE_BYTES:,} bytes", str(path))
    return data.decode("utf-8")


def read_file(path: str | os.PathLike[str], kind: str) -> str:
    """The text of a ``kind`` file (``"design"``, ``"campaign"``) within the size limit.

    Raises
    ------
    DesignError
        Naming ``path``: missing (``"no such design file"``), unreadable, not UTF-8, or
        larger than :data:`MAX_FILE_BYTES`.
    """
    try:
        return read_limited(path)
    except FileNotFoundError:
        raise DesignError("", f"no such {kind} file", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, "strerror", None) or error.__class__.__name__
        raise DesignError("", f"cannot read: {reason}", str(path)) from None


def read_toml(text: str, origin: str) -> dict[str, Any]:
    """Parse TOML ``text`` from ``origin`` within the size and nesting limits.

    Raises
    ------
    DesignError
        For malformed TOML, text over :data:`MAX_FILE_BYTES`, or nesting deeper than
        :data:`MAX_NESTING`; it names ``origin`` and, where known, the line.
    """
    if len(text) > MAX_FILE_BYTES:
        raise DesignError("", f"larger than the limit of {MAX_FILE_BYTES:,} bytes", origin)
    line = _nesting_line(text)
    if line is not None:
        raise DesignError("", _NESTING_ERROR, source=origin, line=line)
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise DesignError("", _NESTING_ERROR, source=origin) from None
    except ValueError as error:
        if isinstance(error, tomllib.TOMLDecodeError):
            raise _decode_error(error, origin) from None
        raise DesignError("", f"invalid TOML: {error}", source=origin) from None
    check_nesting(data, origin)
    return data


def _decode_error(error: tomllib.TOMLDecodeError, origin: str) -> DesignError:
    message = str(error)
    match = re.search(r"\(at line (\d+), column \d+\)", message)
    line = int(match.group(1)) if match else None
    detail = re.sub(r"\s*\(at line.*\)", "", message)
    return DesignError("", f"invalid TOML: {detail}", source=origin, line=line)
