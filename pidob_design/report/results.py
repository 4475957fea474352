"""``results.json``: the single source of every number the report shows.

The builder computes every section, converts the outcome with :func:`json_ready`, writes it
with :func:`dumps` and renders the HTML and PDF from :func:`loads` of that same text, so what a
reader sees and what a program reads cannot disagree.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

__all__ = ["RESULTS_SCHEMA", "dumps", "json_ready", "loads"]

RESULTS_SCHEMA = "pidob-design/report-results/1"


def json_ready(value: Any) -> Any:
    """Convert ``value`` to plain JSON data.

    Dataclasses with ``to_dict`` use it (other dataclasses are expanded field by field), numpy
    scalars and arrays become floats and lists, complex numbers become ``[re, im]`` pairs,
    tuples become lists and NaN or infinite floats become ``None``.
    """
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, complex | np.complexfloating):
        return [json_ready(value.real), json_ready(value.imag)]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, Mapping):
        return {str(key): json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        items = sorted(value) if isinstance(value, set | frozenset) else value
        return [json_ready(item) for item in items]
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return json_ready(value.to_dict())
    if is_dataclass(value) and not isinstance(value, type):
        return {item.name: json_ready(getattr(value, item.name)) for item in fields(value)}
    raise TypeError(f"cannot store {type(value).__name__} in results.json")


def dumps(results: Mapping[str, Any]) -> str:
    """Serialise results as indented UTF-8 JSON (NaN and infinity refused)."""
    return json.dumps(json_ready(results), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def loads(text: str) -> dict[str, Any]:
    """Parse results written by :func:`dumps`."""
    return json.loads(text)
