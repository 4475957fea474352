"""One serialisation for every result: plain JSON data from dataclasses, numpy and complex values.

:func:`to_jsonable` converts any result (a frozen dataclass, a mapping, a sequence, a numpy array
or scalar, a complex number, an enum) to plain JSON data; :class:`Serialisable` gives a frozen
dataclass ``to_dict()`` built from its fields. JSON output never holds NaN or infinity: a
missing or non-finite number is ``None`` (:func:`finite_or_none`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import fields, is_dataclass
from enum import Enum
from typing import Any, ClassVar

import numpy as np

__all__ = ["Serialisable", "csv_text", "data_frame", "finite_or_none", "to_jsonable"]


def finite_or_none(value: Any) -> float | None:
    """Return ``value`` as a float, or None when it is None, NaN or infinite.

    Parameters
    ----------
    value : float, numpy scalar, 0-d array or None

    Examples
    --------
    >>> finite_or_none(2), finite_or_none(float("inf")), finite_or_none(None)
    (2.0, None, None)
    """
    if value is None:
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def to_jsonable(value: Any, fallback: Callable[[Any], Any] | None = None) -> Any:
    """Convert ``value`` to plain JSON data (dict, list, str, int, float, bool, None).

    Parameters
    ----------
    value : Any
        Objects with a ``to_dict`` method use it; other dataclasses are expanded field by field.
        Numpy scalars and arrays become numbers and nested lists, complex numbers ``[re, im]``
        pairs, enums their value, tuples and sets lists (sets sorted), mapping keys strings, and
        NaN or infinite floats ``None``.
    fallback : callable, optional
        Applied to any other object (e.g. ``str`` for symbolic expressions); without it such
        an object raises TypeError.

    Examples
    --------
    >>> to_jsonable({"poles": (complex(-1, 2), complex(-1, -2)), "gain": float("inf")})
    {'poles': [[-1.0, 2.0], [-1.0, -2.0]], 'gain': None}
    """
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, Enum):
        return to_jsonable(value.value, fallback)
    if isinstance(value, str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return finite_or_none(value)
    if isinstance(value, complex | np.complexfloating):
        return [finite_or_none(value.real), finite_or_none(value.imag)]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), fallback)
    if isinstance(value, Mapping):
        return {str(key): to_jsonable(item, fallback) for key, item in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        items = sorted(value) if isinstance(value, set | frozenset) else value
        return [to_jsonable(item, fallback) for item in items]
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return to_jsonable(value.to_dict(), fallback)
    if is_dataclass(value) and not isinstance(value, type):
        return {
            item.name: to_jsonable(getattr(value, item.name), fallback) for item in fields(value)
        }
    if fallback is not None:
        return to_jsonable(fallback(value), fallback)
    raise TypeError(f"cannot convert {type(value).__name__} to JSON data")


class Serialisable:
    """Mixin giving a frozen dataclass result a ``to_dict()`` built from its fields.

    Every field is converted by :func:`to_jsonable`, in declaration order. Class attributes
    shape the layout where the documented JSON differs from the attribute names:

    ``json_keys``
        Field name → JSON key, for fields published under another name.
    ``json_omitted``
        Fields left out (arrays too large for JSON, back references).
    ``json_optional``
        Fields left out while they are None (an analysis that was not asked for).
    ``json_keyed``
        Field → attribute of its items: a sequence published as a mapping keyed by that
        attribute (per-axis results keyed by ``axis``).
    ``json_properties``
        Computed attributes appended after the fields, under their own names.
    ``json_fallback``
        Conversion of objects :func:`to_jsonable` does not know (``str`` for expressions).

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Peak(Serialisable):
    ...     json_keys = {"value": "peak"}
    ...     value: float
    ...     unit: str
    >>> Peak(float("nan"), "rad").to_dict()
    {'peak': None, 'unit': 'rad'}
    """

    json_keys: ClassVar[Mapping[str, str]] = {}
    json_omitted: ClassVar[frozenset[str]] = frozenset()
    json_optional: ClassVar[frozenset[str]] = frozenset()
    json_keyed: ClassVar[Mapping[str, str]] = {}
    json_properties: ClassVar[tuple[str, ...]] = ()
    json_fallback: ClassVar[Callable[[Any], Any] | None] = None

    def to_dict(self) -> dict[str, Any]:
        """Return the result as plain JSON data (no NaN or infinity)."""
        convert = type(self).json_fallback
        names = [
            item.name
            for item in fields(self)  # type: ignore[arg-type]
            if item.name not in self.json_omitted
            and not (item.name in self.json_optional and getattr(self, item.name) is None)
        ]
        names.extend(self.json_properties)
        data = {}
        for name in names:
            value = getattr(self, name)
            if name in self.json_keyed:
                value = {getattr(item, self.json_keyed[name]): item for item in value}
            data[self.json_keys.get(name, name)] = to_jsonable(value, convert)
        return data


def csv_text(names: Iterable[str], table: Any) -> str:
    """A numeric table as CSV text: a header of ``names``, then one line per row.

    Values are written with 12 significant digits (``nan`` and ``inf`` as Python spells
    them), so a trace read back matches the run to about 1e-12 relative.

    Examples
    --------
    >>> print(csv_text(["time", "roll"], [[0.0, 0.1], [0.004, 0.0999]]), end="")
    time,roll
    0,0.1
    0.004,0.0999
    """
    lines = [",".join(names)]
    lines += [",".join(f"{value:.12g}" for value in row) for row in np.asarray(table, dtype=float)]
    return "\n".join(lines) + "\n"


def data_frame(columns: Iterable[tuple[str, Any]], index: str | None = None) -> Any:
    """A ``pandas.DataFrame`` of named columns, for the results' ``to_pandas()``.

    Parameters
    ----------
    columns : iterable of (name, values)
        Equal-length 1-D columns, in order.
    index : str, optional
        Column to use as the index.

    Raises
    ------
    ImportError
        With an installation hint when pandas is not installed (it is optional).
    """
    try:
        import pandas
    except ImportError as error:  # pragma: no cover - pandas is a dev dependency
        raise ImportError(
            "to_pandas() needs pandas, which is not installed: pip install pandas"
        ) from error
    frame = pandas.DataFrame({name: np.asarray(values) for name, values in columns})
    return frame.set_index(index) if index is not None else frame
