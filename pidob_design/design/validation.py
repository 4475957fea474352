"""The checks of design values, one copy for the loader and the schema's dataclasses.

The loader reads TOML through :class:`~pidob_design.design.tables.TableReader`, which calls the
functions here to turn an entry into a float, a vector or a choice; every frozen dataclass of
the schema (:mod:`pidob_design.design.schema` and the per-table modules it gathers) calls them
again from ``__post_init__`` through a :class:`FieldChecker`, so a design built in Python or
changed with :func:`dataclasses.replace` is held to the same rules. Checks that relate an
entry to others (a gyro σ to its density, a report section to the known ones) live in the
dataclass alone. Each refusal is a :class:`~pidob_design.errors.DesignError` naming the dotted
key (``observer.k1``, ``vehicle.inertia[1]``); the loader adds the file and line.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from numbers import Integral, Real
from typing import Any, NoReturn

from pidob_design.design.limits import MAX_MAGNITUDE, describe_integer
from pidob_design.errors import DesignError

__all__ = [
    "EPSILON_FLOOR_MESSAGE",
    "FieldChecker",
    "check_choice",
    "check_integer",
    "check_interval",
    "check_number",
    "describe_value",
    "did_you_mean",
]

EPSILON_FLOOR_MESSAGE = "ε ≤ −1 makes the observer inertia non-positive"
"""Why an inertia-model error ε of Ĵ = J (I + diag ε) (paper eq. 16) must exceed −1."""


def describe_value(value: Any) -> str:
    """``value`` as a design file would spell it, for error messages."""
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(describe_value(item) for item in value) + "]"
    if isinstance(value, int):
        return describe_integer(value)
    return repr(value)


def did_you_mean(name: object, known: Iterable[str]) -> str:
    """``"; did you mean 'k1'?"`` for the closest of ``known`` to a misspelt ``name``, or ""."""
    close = difflib.get_close_matches(str(name), sorted(known), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def check_number(value: Any, key: str, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a finite float within :data:`MAX_MAGNITUDE`, else refuse it.

    Raises
    ------
    DesignError
        Under ``key``: not a number (booleans are not), not finite, too large, or not
        positive / non-negative when asked.
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise DesignError(key, f"expected a number, got {describe_value(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise DesignError(
            key, f"{describe_integer(value)} is beyond the limit of {MAX_MAGNITUDE:g} in magnitude"
        ) from None
    if not math.isfinite(number):
        raise DesignError(key, f"expected a finite number, got {value}")
    if abs(number) > MAX_MAGNITUDE:
        raise DesignError(key, f"{number:g} is beyond the limit of {MAX_MAGNITUDE:g} in magnitude")
    if positive and number <= 0:
        raise DesignError(key, f"must be positive, got {value:g}")
    if nonnegative and number < 0:
        raise DesignError(key, f"must be non-negative, got {value:g}")
    return number


def check_integer(value: Any, key: str, minimum: int = 0, maximum: int | None = None) -> int:
    """Return ``value`` if it is an integer in [minimum, maximum], else refuse it."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise DesignError(key, f"expected an integer, got {describe_value(value)}")
    value = int(value)
    if value < minimum:
        raise DesignError(key, f"must be at least {minimum}, got {describe_integer(value)}")
    if maximum is not None and value > maximum:
        limit = f"2^{maximum.bit_length()} − 1" if maximum.bit_length() > 64 else f"{maximum:,}"
        raise DesignError(key, f"must be at most {limit}, got {describe_integer(value)}")
    return value


def check_choice(value: Any, key: str, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else refuse it listing them."""
    if not isinstance(value, str) or value not in choices:
        allowed = ", ".join(f'"{item}"' for item in choices)
        raise DesignError(key, f"expected one of {allowed}, got {describe_value(value)}")
    return value


def check_interval(low: float, high: float, key: str) -> tuple[float, float]:
    """Return ``(low, high)`` if low ≤ high, else refuse the interval."""
    if low > high:
        raise DesignError(key, f"interval has min {low:g} > max {high:g}")
    return (low, high)


class FieldChecker:
    """Checks the fields of one schema dataclass, naming each by its dotted design key.

    Parameters
    ----------
    instance : object
        The dataclass being checked (its fields are read by name).
    path : str
        Its table in a design file, for example ``"vehicle.rotor"``.

    Examples
    --------
    >>> from pidob_design.design.schema import Noise
    >>> FieldChecker(Noise(gyro=-1.0), "simulation.noise").number("gyro", nonnegative=True)
    Traceback (most recent call last):
    ...
    pidob_design.errors.DesignError: simulation.noise.gyro: must be non-negative, got -1
    """

    def __init__(self, instance: object, path: str) -> None:
        self.instance = instance
        self.path = path

    def key(self, name: str) -> str:
        """The dotted key of field ``name``."""
        return f"{self.path}.{name}" if self.path else name

    def fail(self, name: str, message: str) -> NoReturn:
        """Refuse field ``name`` with ``message``."""
        raise DesignError(self.key(name), message)

    def _left_out(self, name: str, optional: bool) -> bool:
        """Whether field ``name`` is ``None`` where ``None`` is allowed (nothing to check)."""
        return optional and getattr(self.instance, name) is None

    def number(
        self,
        name: str,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        optional: bool = False,
    ) -> None:
        """A finite number (``None`` allowed when ``optional``)."""
        if self._left_out(name, optional):
            return
        check_number(getattr(self.instance, name), self.key(name), positive, nonnegative)

    def vector(
        self,
        name: str,
        *,
        length: int = 3,
        positive: bool = False,
        nonnegative: bool = False,
        optional: bool = False,
    ) -> None:
        """``length`` finite numbers (``None`` allowed when ``optional``)."""
        if self._left_out(name, optional):
            return
        value = getattr(self.instance, name)
        key = self.key(name)
        if not isinstance(value, tuple | list) or len(value) != length:
            shown = f"{len(value)}: " if isinstance(value, tuple | list) else ""
            raise DesignError(key, f"expected {length} values, got {shown}{describe_value(value)}")
        # one value for every axis, as a file's scalar entry gives, is named without an index
        first = value[0]
        same = length > 1 and all(repr(item) == repr(first) for item in value)
        for index, item in enumerate(value):
            check_number(item, key if same else f"{key}[{index}]", positive, nonnegative)

    def interval(self, name: str, *, optional: bool = False) -> None:
        """(low, high) with low ≤ high (``None`` allowed when ``optional``)."""
        if self._left_out(name, optional):
            return
        self.vector(name, length=2)
        low, high = getattr(self.instance, name)
        check_interval(low, high, self.key(name))

    def above(self, name: str, floor: float, message: str) -> None:
        """Every value of a vector or interval field strictly above ``floor`` (``None`` passes)."""
        value = getattr(self.instance, name)
        if value is not None and min(value) <= floor:
            self.fail(name, message)

    def choice(self, name: str, choices: tuple[str, ...]) -> None:
        """One of ``choices``."""
        check_choice(getattr(self.instance, name), self.key(name), choices)

    def integer(self, name: str, *, minimum: int = 0, maximum: int | None = None) -> None:
        """An integer in [minimum, maximum]."""
        check_integer(getattr(self.instance, name), self.key(name), minimum, maximum)

    def instance_of(self, name: str, kind: type, *, optional: bool = False) -> None:
        """An instance of ``kind`` (a nested table's dataclass)."""
        if self._left_out(name, optional):
            return
        value = getattr(self.instance, name)
        if not isinstance(value, kind):
            self.fail(name, f"expected an instance of {kind.__name__}, got {type(value).__name__}")
