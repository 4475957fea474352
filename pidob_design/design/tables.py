"""Typed reading of TOML tables, with errors that name the key path, file and line.

Shared by the design loader and the campaign loader.
"""

from __future__ import annotations

import math
import re
import tomllib
from typing import Any

from pidob_design.design.schema import Vector3
from pidob_design.errors import DesignError

__all__ = [
    "TableReader",
    "check_number",
    "describe_value",
    "key_lines",
    "locate_error",
    "read_toml",
]


def describe_value(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "[" + ", ".join(describe_value(item) for item in value) + "]"
    return repr(value)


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
        return name in self.data

    def raw(self, name: str, default: Any = None) -> Any:
        self.read.add(name)
        return self.data.get(name, default)

    def table(self, name: str) -> TableReader:
        return TableReader(self.raw(name, {}), self.key(name))

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        required: bool = False,
    ) -> float | None:
        if name not in self.data:
            if required:
                raise DesignError(self.key(name), "required but missing")
            return default
        return check_number(self.raw(name), self.key(name), positive, nonnegative)

    def integer(self, name: str, default: int, *, minimum: int = 0) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise DesignError(self.key(name), f"expected an integer, got {describe_value(value)}")
        if value < minimum:
            raise DesignError(self.key(name), f"must be at least {minimum}, got {value}")
        return value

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
        if name not in self.data:
            if required:
                raise DesignError(self.key(name), "required but missing")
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
        value = self.raw(name, default)
        if not isinstance(value, str) or value not in choices:
            allowed = ", ".join(f'"{item}"' for item in choices)
            raise DesignError(
                self.key(name), f"expected one of {allowed}, got {describe_value(value)}"
            )
        return value

    def text(self, name: str, default: str = "") -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise DesignError(self.key(name), f"expected a string, got {describe_value(value)}")
        return value

    def interval(self, name: str, default: tuple[float, float]) -> tuple[float, float]:
        if name not in self.data:
            return default
        low, high = self.vector(name, length=2)
        if low > high:
            raise DesignError(self.key(name), f"interval has min {low:g} > max {high:g}")
        return (low, high)

    def finish(self) -> None:
        unknown = [name for name in self.data if name not in self.read]
        if unknown:
            raise DesignError(self.key(unknown[0]), "unknown key")


def check_number(value: Any, key: str, positive: bool, nonnegative: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DesignError(key, f"expected a number, got {describe_value(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise DesignError(key, f"expected a finite number, got {value}")
    if positive and number <= 0:
        raise DesignError(key, f"must be positive, got {value:g}")
    if nonnegative and number < 0:
        raise DesignError(key, f"must be non-negative, got {value:g}")
    return number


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


def read_toml(text: str, origin: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        match = re.search(r"\(at line (\d+), column \d+\)", message)
        line = int(match.group(1)) if match else None
        detail = re.sub(r"\s*\(at line.*\)", "", message)
        raise DesignError("", f"invalid TOML: {detail}", source=origin, line=line) from None
