"""The one pass/fail rule of the toolbox: four verdicts, and how a value is judged.

Every verdict is one of four :class:`Verdict` values, produced by :func:`judge` (one value
against one limit) or :func:`judge_worst` (the worst of several labelled values: axes, runs),
or stated directly by :func:`not_evaluated` and :func:`not_applicable`. A check with nothing
to compare (a missing or NaN value, an empty table) is *not evaluated*, with its reason, and
never a pass; a check of something the design does not use, or of a figure that decides
nothing (an estimate), is *not applicable*, never a failure. :func:`combine_verdicts` gives
the verdict of several checks together, and :func:`passes` is the comparison itself,
elementwise on arrays (a design-space map). The requirements judged this way are catalogued
in :mod:`pidob_design.design.requirements`, which re-exports every name of this module.

Examples
--------
>>> judge(5.077e-3, 5e-3, "max", unit="rad").verdict
<Verdict.FAIL: 'fail'>
>>> judge(None, 5e-3, "max", reason="no run").describe()
'not evaluated: no run'
>>> judge_worst({"nominal": 2.155e-3, "mismatch": 5.077e-3}, 5e-3, "max").worst
'mismatch'
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Literal, TypedDict, Unpack

import numpy as np

from pidob_design.display import format_number, format_quantity
from pidob_design.serialisation import Serialisable

__all__ = [
    "DIRECTIONS",
    "Direction",
    "JudgeOptions",
    "Judgement",
    "Verdict",
    "combine_verdicts",
    "judge",
    "judge_condition",
    "judge_worst",
    "limit_text",
    "not_applicable",
    "not_evaluated",
    "passes",
]

Direction = Literal["max", "min", "interval"]
"""``max``: value ≤ limit; ``min``: value ≥ limit; ``interval``: the limit is (low, high)."""
DIRECTIONS: tuple[str, ...] = ("max", "min", "interval")


class Verdict(StrEnum):
    """The four outcomes of a check; the value is the word shown to the user."""

    PASS = "pass"
    FAIL = "fail"
    NOT_EVALUATED = "not evaluated"
    NOT_APPLICABLE = "not applicable"

    @property
    def passed(self) -> bool | None:
        """True for PASS, False for FAIL, None for the two verdicts that decide nothing."""
        if self is Verdict.PASS:
            return True
        if self is Verdict.FAIL:
            return False
        return None


def limit_text(limit: float | tuple[float, float], direction: str, unit: str = "") -> str:
    """A limit as the user reads it: ``"≤ 0.005 rad"``, ``"≥ 2"``, ``"∈ [−0.3, 0.3]"``.

    Numbers are written by :func:`pidob_design.display.format_quantity`, as everywhere else.

    Examples
    --------
    >>> limit_text(0.005, "max", "rad").replace("\\xa0", " ")
    '≤ 0.005 rad'
    >>> limit_text((-0.3, 0.3), "interval")
    '∈ [−0.3, 0.3]'
    """
    if direction == "interval":
        low, high = limit  # type: ignore[misc]
        return f"∈ [{format_number(low)}, {format_number(high)}] {unit}".rstrip()
    return f"{'≥' if direction == 'min' else '≤'} {format_quantity(limit, unit)}"


@dataclass(frozen=True)
class Judgement(Serialisable):
    """The verdict of one check, with the numbers that decided it and the reason in words.

    Attributes
    ----------
    verdict : Verdict
    reason : str
        Why, in words: the comparison made, or why none could be.
    value : float or tuple of two floats or None
        The value compared (the worst one for :func:`judge_worst`).
    limit : float or tuple of two floats or None
    slack : float or None
        Signed distance to the limit in the passing direction, in the unit of the value
        (positive passes); for an interval, the smaller distance to its ends.
    margin : float or None
        ``slack / |limit|`` (None for a zero or an interval limit).
    worst : str or None
        Label of the value that decided it (an axis, a run, "mismatch run, pitch").
    """

    verdict: Verdict
    reason: str
    value: float | tuple[float, float] | None = None
    limit: float | tuple[float, float] | None = None
    slack: float | None = None
    margin: float | None = None
    worst: str | None = None

    json_properties = ("passed",)

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure, None when nothing was decided."""
        return self.verdict.passed

    def describe(self) -> str:
        """``"<verdict>: <reason>"``, the one-line form for text output."""
        return f"{self.verdict.value}: {self.reason}" if self.reason else self.verdict.value


def not_evaluated(reason: str, *, limit: float | tuple[float, float] | None = None) -> Judgement:
    """A check that could not be made (nothing to compare); ``reason`` says why."""
    if not reason:
        raise ValueError("a check that is not evaluated needs its reason")
    return Judgement(Verdict.NOT_EVALUATED, reason, limit=limit)


def not_applicable(reason: str, *, value: float | None = None) -> Judgement:
    """A check of something the design does not use (informational); ``reason`` says why."""
    if not reason:
        raise ValueError("a check that is not applicable needs its reason")
    return Judgement(Verdict.NOT_APPLICABLE, reason, value=value)


def combine_verdicts(verdicts: Iterable[Verdict]) -> Verdict:
    """The verdict of a set of checks: any failure fails; else anything not evaluated leaves
    the set not evaluated; else it passes. Checks not applicable do not count; a set of none
    but those is not applicable, and an empty set is not evaluated (nothing was compared).

    Examples
    --------
    >>> combine_verdicts([Verdict.PASS, Verdict.NOT_APPLICABLE]).value
    'pass'
    >>> combine_verdicts([Verdict.PASS, Verdict.NOT_EVALUATED]).value
    'not evaluated'
    >>> combine_verdicts([]).value
    'not evaluated'
    """
    items = list(verdicts)
    for verdict in (Verdict.FAIL, Verdict.NOT_EVALUATED, Verdict.PASS):
        if verdict in items:
            return verdict
    return Verdict.NOT_APPLICABLE if items else Verdict.NOT_EVALUATED


def judge_condition(holds: bool | None, reason: str) -> Judgement:
    """Judge a qualitative check (a condition such as "the observer is stable").

    ``holds`` None means the condition could not be decided: *not evaluated*. ``reason``
    states the condition or what was found, in words.
    """
    if holds is None:
        return not_evaluated(reason)
    return Judgement(Verdict.PASS if holds else Verdict.FAIL, reason)


def _missing(value: Any) -> bool:
    if value is None:
        return True
    if isinstance(value, tuple | list):
        return any(_missing(item) for item in value)
    return math.isnan(float(value))


def passes(
    value: Any, limit: float | tuple[float, float], direction: str, *, strict: bool = False
) -> Any:
    """Whether ``value`` meets ``limit``: the comparison at the heart of :func:`judge`.

    Works elementwise on numpy arrays (a design-space map); NaN never meets a limit.
    ``max``: value ≤ limit; ``min``: value ≥ limit (``<``, ``>`` when ``strict``);
    ``interval``: low ≤ value ≤ high.

    Examples
    --------
    >>> import numpy as np
    >>> passes(np.array([1.0, 2.0, np.nan]), 1.5, "max").tolist()
    [True, False, False]
    """
    if direction == "interval":
        low, high = limit  # type: ignore[misc]
        return (value >= low) & (value <= high)
    if direction == "min":
        return value > limit if strict else value >= limit
    return value < limit if strict else value <= limit


def judge(
    value: float | tuple[float, float] | None,
    limit: float | tuple[float, float],
    direction: str,
    *,
    unit: str = "",
    strict: bool = False,
    relative_tolerance: float = 0.0,
    absolute_tolerance: float = 0.0,
    reason: str = "",
) -> Judgement:
    """Judge one value against one limit: the single pass/fail rule of the toolbox.

    Parameters
    ----------
    value : float, (low, high) or None
        The computed quantity; None or NaN means there is nothing to compare, and the check
        is *not evaluated* (never a pass). An infinite value is compared like any other
        (an unbounded error fails an upper limit).
    limit : float or (low, high)
        The limit, in the unit of ``value``; a pair for ``direction="interval"``.
    direction : {"max", "min", "interval"}
        ``max`` passes when value ≤ limit, ``min`` when value ≥ limit; ``interval`` when a
        scalar value lies in [low, high], or a measured interval (lo, hi) covers it
        (lo ≤ low and high ≤ hi).
    unit : str
        Unit, for the reason text.
    strict : bool
        Equality fails (a strict inequality such as β > b_e).
    relative_tolerance, absolute_tolerance : float
        The limit is relaxed by ``|limit|·relative_tolerance + absolute_tolerance`` in the
        passing direction (room for integration error when a simulated peak meets a bound).
    reason : str
        Why a missing value is missing (the reason of a *not evaluated* verdict).

    Returns
    -------
    Judgement
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: expected one of {', '.join(DIRECTIONS)}, got {direction!r}")
    if _missing(limit):
        return not_evaluated(reason or "no limit to compare with")
    if _missing(value):
        return not_evaluated(reason or "no value to compare", limit=limit)
    if direction == "interval":
        return _judge_interval(value, limit, unit)  # type: ignore[arg-type]
    number, bound = float(value), float(limit)  # type: ignore[arg-type]
    allowance = abs(bound) * relative_tolerance + absolute_tolerance
    slack = bound - number if direction == "max" else number - bound
    relaxed = bound + allowance if direction == "max" else bound - allowance
    with np.errstate(invalid="ignore"):
        passed = bool(passes(number, relaxed, direction, strict=strict))
    if passed:
        sign = {"max": "<" if strict else "≤", "min": ">" if strict else "≥"}[direction]
    else:
        sign = "=" if slack == 0.0 else {"max": ">", "min": "<"}[direction]
    finite_slack = slack if math.isfinite(slack) else None
    return Judgement(
        Verdict.PASS if passed else Verdict.FAIL,
        f"{format_quantity(number, unit)} {sign} {format_quantity(bound, unit)}",
        value=number,
        limit=bound,
        slack=finite_slack,
        margin=finite_slack / abs(bound) if finite_slack is not None and bound != 0 else None,
    )


def _judge_interval(
    value: float | tuple[float, float], limit: tuple[float, float], unit: str
) -> Judgement:
    low, high = (float(item) for item in limit)
    if isinstance(value, tuple | list):
        measured_low, measured_high = (float(item) for item in value)
        slack = min(low - measured_low, measured_high - high)
        text = (
            f"[{format_number(measured_low)}, {format_number(measured_high)}] "
            f"{'covers' if slack >= 0 else 'does not cover'} "
            f"[{format_number(low)}, {format_number(high)}] {unit}"
        ).rstrip()
        shown: float | tuple[float, float] = (measured_low, measured_high)
    else:
        number = float(value)
        slack = min(number - low, high - number)
        text = (
            f"{format_number(number)} {'∈' if slack >= 0 else '∉'} "
            f"[{format_number(low)}, {format_number(high)}] {unit}"
        ).rstrip()
        shown = number
    return Judgement(
        Verdict.PASS if slack >= 0.0 else Verdict.FAIL,
        text,
        value=shown,
        limit=(low, high),
        slack=float(slack) if math.isfinite(slack) else None,
    )


class JudgeOptions(TypedDict, total=False):
    """The keyword options of :func:`judge`, which :func:`judge_worst` passes on unchanged."""

    unit: str
    strict: bool
    relative_tolerance: float
    absolute_tolerance: float
    reason: str


def judge_worst(
    values: Mapping[str, float | None] | Iterable[tuple[str, float | None]],
    limit: float | tuple[float, float],
    direction: str,
    **options: Unpack[JudgeOptions],
) -> Judgement:
    """Judge several labelled values (axes, runs) against one limit: the worst decides.

    A failing value fails the check, the one farthest outside the limit being reported;
    otherwise a missing value (None or NaN) leaves it *not evaluated*, naming the label;
    otherwise it passes, reporting the value closest to the limit. With no values at all
    the check is *not evaluated*. ``reason`` explains missing values.

    Parameters
    ----------
    values : mapping or iterable of (label, value)
        The labelled values; a value is a float, (low, high) or None.
    limit : float or (low, high)
        The limit, as for :func:`judge`.
    direction : {"max", "min", "interval"}
        As for :func:`judge`.
    **options
        ``unit``, ``strict``, ``relative_tolerance``, ``absolute_tolerance`` and ``reason``,
        passed to :func:`judge` (:class:`JudgeOptions`).

    Returns
    -------
    Judgement
        With ``worst`` the label of the deciding value.
    """
    pairs = list(values.items()) if isinstance(values, Mapping) else list(values)
    if not pairs:
        return not_evaluated(options.get("reason") or "nothing to compare", limit=limit)
    judged = [(label, judge(value, limit, direction, **options)) for label, value in pairs]

    def tightness(item: tuple[str, Judgement]) -> float:
        slack = item[1].slack
        return -math.inf if slack is None else slack

    for verdict in (Verdict.FAIL, Verdict.NOT_EVALUATED, Verdict.PASS):
        chosen = [item for item in judged if item[1].verdict is verdict]
        if not chosen:
            continue
        label, judgement = min(chosen, key=tightness)
        text = f"{label}: {judgement.reason}" if label else judgement.reason
        return Judgement(
            verdict,
            text,
            value=judgement.value,
            limit=judgement.limit if judgement.limit is not None else limit,
            slack=judgement.slack,
            margin=judgement.margin,
            worst=label,
        )
    raise AssertionError("unreachable: every judgement has one of the three verdicts")
