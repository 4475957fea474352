"""Numbers for JSON: every result's ``to_dict`` reports a missing or non-finite value as None."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["finite_or_none"]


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
