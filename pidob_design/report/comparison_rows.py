"""What a fair comparison of N designs says: where they differ, and what separates them.

Every function here reads the ``results.json`` documents of the designs (as
:func:`~pidob_design.report.builder.compute_report` makes them) and returns plain data:

- :func:`comparability`: the differences of vehicle, scenario, sampling, noise, Monte Carlo
  settings and requirement limits, each with the bases of results it makes unlike;
- :func:`requirement_rows`: every requirement a design states, judged for each design;
  "better" only where the requirement separates the designs (some pass, others fail, on the
  same limit and like conditions), otherwise the signed difference to design A;
- :func:`loop_rows`, :func:`montecarlo_rows`, :func:`guarantee_rows`: loop margins, Monte
  Carlo statistics and divergence counts, and the guarantees of the bounds, design by design.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from pidob_design.design.requirements import REQUIREMENTS, Verdict, judge_worst
from pidob_design.display import format_number

__all__ = [
    "ASPECTS",
    "LETTERS",
    "MAX_DESIGNS",
    "comparability",
    "flatten_parameters",
    "format_parameter",
    "guarantee_rows",
    "loop_rows",
    "misleading_differences",
    "montecarlo_rows",
    "parameter_differences",
    "requirement_rows",
]

LETTERS = "ABCDEFGH"
MAX_DESIGNS = len(LETTERS)
"""Most designs one comparison holds (labelled A, B, …)."""

ASPECTS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("vehicle", ("vehicle.",), ("bound", "loop", "simulation", "monte carlo")),
    (
        "scenario",
        (
            "disturbance.",
            "mismatch.",
            "simulation.initial_",
            "simulation.target",
            "simulation.duration",
            "simulation.transient",
            "simulation.kinematics",
            "simulation.divergence.",
        ),
        ("simulation", "monte carlo", "bound"),
    ),
    (
        "sampling",
        ("simulation.sample_rate", "simulation.step", "simulation.tolerance"),
        ("loop", "simulation", "monte carlo"),
    ),
    ("noise", ("simulation.noise.",), ("simulation", "monte carlo")),
    ("Monte Carlo settings", ("montecarlo.",), ("monte carlo",)),
    ("requirement limits", ("requirements.",), ()),
)
"""Aspects a comparison checks: (name, parameter prefixes, result bases it makes unlike)."""

_MISLEADING = ("vehicle.inertia", "vehicle.mass")
"""Parameters whose difference makes a ranking mislead: the designs are of other vehicles."""


def flatten_parameters(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a resolved design: ``{"observer.k1": [10, 10, 10], ...}``."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping):
            flat.update(flatten_parameters(value, name))
        else:
            flat[name] = value
    return flat


def format_parameter(value: Any) -> str:
    """A design parameter as text: equal vectors collapsed, numbers formatted, None as "—"."""
    if value is None:
        return "—"
    if isinstance(value, bool | int | float):
        return format_number(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list):
        if value and all(
            isinstance(item, int | float) and not isinstance(item, bool) for item in value
        ):
            texts = [format_number(item) for item in value]
            if len(texts) == 3 and len(set(texts)) == 1:
                return texts[0]
            return "(" + ", ".join(texts) + ")"
        return "[" + ", ".join(format_parameter(item) for item in value) + "]"
    return str(value)


def _labels(documents: Sequence[Mapping[str, Any]]) -> list[str]:
    return list(LETTERS[: len(documents)])


def parameter_differences(parameters: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Every parameter of any design with each design's value and whether they differ."""
    flat = [flatten_parameters(item) for item in parameters]
    keys = list(dict.fromkeys(key for item in flat for key in item))
    rows = []
    for key in keys:
        values = [item.get(key) for item in flat]
        rows.append(
            {
                "key": key,
                "values": dict(zip(LETTERS, values, strict=False)),
                "differs": any(value != values[0] for value in values[1:]),
            }
        )
    return rows


def comparability(documents: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The aspects in which the designs differ beyond their gains, each with what it affects.

    Returns
    -------
    list of dict
        ``aspect``, ``keys`` (the differing parameters), ``values`` (per key, per design
        label), ``unlike_bases`` (the result bases that no longer compare like for like) and
        ``misleading`` (True when the designs are of different vehicles).
    """
    differing = [
        row
        for row in parameter_differences([item["design"]["parameters"] for item in documents])
        if row["differs"]
    ]
    found = []
    for aspect, prefixes, bases in ASPECTS:
        rows = [row for row in differing if row["key"].startswith(prefixes)]
        if not rows:
            continue
        found.append(
            {
                "aspect": aspect,
                "keys": [row["key"] for row in rows],
                "values": {row["key"]: row["values"] for row in rows},
                "unlike_bases": list(bases),
                "misleading": any(row["key"] in _MISLEADING for row in rows),
            }
        )
    return found


def misleading_differences(differences: Sequence[Mapping[str, Any]]) -> list[str]:
    """The parameters that make a ranking mislead (the designs are of different vehicles)."""
    return [
        key
        for item in differences
        if item["misleading"]
        for key in item["keys"]
        if key in _MISLEADING
    ]


def _unlike(differences: Sequence[Mapping[str, Any]]) -> set[str]:
    return {basis for item in differences for basis in item["unlike_bases"]}


def _requirement_values(results: Mapping[str, Any]) -> dict[str, list[float | None]]:
    """Per requirement, every value a section computed: each axis of each run."""
    merged: dict[str, list[float | None]] = {}
    for key in results["sections"]:
        for name, values in results.get(key, {}).get("requirement_values", {}).items():
            runs = values.values() if isinstance(values, Mapping) else [values]
            merged[name] = [value for run in runs for value in run]
    return merged


def _difference(value: Any, reference: Any) -> float | None:
    numbers = (value, reference)
    if all(
        isinstance(item, int | float) and not isinstance(item, bool) and math.isfinite(item)
        for item in numbers
    ):
        return float(value) - float(reference)
    return None


def requirement_rows(
    documents: Sequence[Mapping[str, Any]], differences: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """Each requirement any design states, judged for every design.

    A design is judged against its own limit when it states one, else against the first
    stating design's limit, by :func:`~pidob_design.design.requirements.judge_worst` over
    every axis and run. ``better`` lists the designs that pass where others fail, and only
    when every design is judged on the same limit and the requirement's basis compares like
    for like (see :func:`comparability`); otherwise it is empty and ``difference`` gives
    each design's signed difference to design A (value − value of A).
    """
    labels = _labels(documents)
    limits = [item["design"]["parameters"].get("requirements", {}) for item in documents]
    values = [_requirement_values(item) for item in documents]
    unlike = _unlike(differences)
    names = [name for name in REQUIREMENTS if any(name in own for own in limits)]
    rows = []
    for name in names:
        info = REQUIREMENTS[name]
        fallback = next(own[name] for own in limits if name in own)
        entries: dict[str, dict[str, Any]] = {}
        for label, own, table in zip(labels, limits, values, strict=True):
            limit = own.get(name, fallback)
            computed = name in table
            judgement = judge_worst(
                [("", value) for value in table.get(name, [])],
                limit,
                info.direction,
                unit=info.unit,
                reason="no finite value" if computed else "not computed for this design",
            )
            entries[label] = {
                "value": judgement.value if judgement.passed is not None else None,
                "limit": limit,
                "own_limit": name in own,
                "verdict": judgement.verdict.value,
                "reason": judgement.reason,
                "margin": judgement.margin,
            }
        same_limit = all(entry["limit"] == entries["A"]["limit"] for entry in entries.values())
        like = info.basis not in unlike
        verdicts = {entry["verdict"] for entry in entries.values()}
        separates = {Verdict.PASS.value, Verdict.FAIL.value} <= verdicts
        better = (
            [label for label, entry in entries.items() if entry["verdict"] == Verdict.PASS.value]
            if separates and same_limit and like
            else []
        )
        reference = entries["A"]["value"]
        rows.append(
            {
                "id": name,
                "label": info.label,
                "unit": info.unit,
                "direction": info.direction,
                "basis": info.basis,
                "entries": entries,
                "better": better,
                "comparable": same_limit and like,
                "why_not_comparable": (
                    ""
                    if same_limit and like
                    else "limits differ"
                    if not same_limit
                    else f"the designs' {info.basis} conditions differ"
                ),
                "difference": {
                    label: _difference(entry["value"], reference)
                    for label, entry in entries.items()
                    if label != "A"
                },
            }
        )
    return rows


def _worst(loop: Mapping[str, Any], key: str, pick: Any) -> float | None:
    values = [item.get(key) for item in loop["axes"].values()]
    known = [value for value in values if value is not None]
    return pick(known) if known and len(known) == len(values) else None


def _epsilon(loop: Mapping[str, Any], end: int) -> float | None:
    ends = [item["epsilon_stable"][end] for item in loop["axes"].values()]
    if any(value is None for value in ends):
        return None
    return max(ends) if end == 0 else min(ends)


_LOOP_QUANTITIES: tuple[tuple[str, str, str, Any], ...] = (
    (
        "phase_margin",
        "Smallest phase margin",
        "deg",
        lambda loop: _worst(loop, "phase_margin", min),
    ),
    (
        "gain_margin_factor",
        "Smallest gain-margin factor",
        "",
        lambda loop: _worst(loop, "gain_margin_factor", min),
    ),
    ("delay_margin", "Smallest delay margin", "s", lambda loop: _worst(loop, "delay_margin", min)),
    (
        "sensitivity_peak",
        "Largest sensitivity peak Ms",
        "",
        lambda loop: _worst(loop, "sensitivity_peak", max),
    ),
    ("epsilon_low", "Stable for ε above", "", lambda loop: _epsilon(loop, 0)),
    ("epsilon_high", "Stable for ε below", "", lambda loop: _epsilon(loop, 1)),
)


def _covers(loop: Mapping[str, Any], interval: Sequence[float]) -> bool:
    low, high = _epsilon(loop, 0), _epsilon(loop, 1)
    return (low is None or low < interval[0]) and (high is None or high > interval[1])


def loop_rows(
    documents: Sequence[Mapping[str, Any]], differences: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """Loop margins of every design (worst axis), and what separates them.

    A margin separates the designs when one loop is stable at its design point and another
    is not, or (on like vehicles and sampling) when one tolerates the whole design interval of
    ε and another does not; the loop requirements themselves are rows of
    :func:`requirement_rows`. Otherwise the signed difference to design A is given.
    """
    labels = _labels(documents)
    loops = {
        label: item["loop"]
        for label, item in zip(labels, documents, strict=True)
        if "loop" in item.get("sections", ()) and "axes" in item.get("loop", {})
    }
    rows = []
    for key, label, unit, getter in _LOOP_QUANTITIES:
        values = {name: getter(loop) for name, loop in loops.items()}
        reference = values.get("A")
        rows.append(
            {
                "id": key,
                "label": label,
                "unit": unit,
                "values": values,
                "difference": {
                    name: _difference(value, reference)
                    for name, value in values.items()
                    if name != "A"
                },
            }
        )
    stable = {name: bool(loop["stable"]) for name, loop in loops.items()}
    covers = {
        name: _covers(
            loop, documents[labels.index(name)]["design"]["parameters"]["mismatch"]["interval"]
        )
        for name, loop in loops.items()
    }
    like = "loop" not in _unlike(differences)
    separation: list[str] = []
    reason = ""
    if len(set(stable.values())) > 1:
        separation = [name for name, value in stable.items() if value]
        reason = "only these loops are stable at the design point"
    elif like and len(set(covers.values())) > 1:
        separation = [name for name, value in covers.items() if value]
        reason = "only these loops stay stable over the whole design interval of ε"
    return {
        "designs": list(loops),
        "rows": rows,
        "stable": stable,
        "covers_design_interval": covers,
        "limiting": {name: loop.get("limiting_text", "") for name, loop in loops.items()},
        "better": separation,
        "better_reason": reason,
    }


def montecarlo_rows(documents: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Monte Carlo statistics and divergence counts of every design (design and envelope ε)."""
    labels = _labels(documents)
    table: dict[str, dict[str, Any]] = {}
    for label, item in zip(labels, documents, strict=True):
        verification = item.get("verification", {})
        if "verification" not in item.get("sections", ()) or "montecarlo" not in verification:
            continue
        entry = {}
        for key in ("montecarlo", "montecarlo_envelope"):
            campaign = verification.get(key)
            if not campaign:
                continue
            axes = campaign["axes"]
            p95 = [
                axes[axis]["max_error_after_transient"].get("p95")
                for axis in ("roll", "pitch", "yaw")
            ]
            known = [value for value in p95 if value is not None]
            entry[key] = {
                "epsilon_interval": campaign["epsilon_interval"],
                "samples": campaign["diverged_count"] + campaign["survivor_count"],
                "diverged": campaign["diverged_count"],
                "p95_worst_axis": max(known) if known else None,
                "worst_case": (campaign.get("worst_case") or {}).get("max_error_after_transient"),
            }
        table[label] = entry
    return {"designs": list(table), "campaigns": table}


def guarantee_rows(documents: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Whether each design's bounds are guaranteed, and the assumptions it breaks."""
    labels = _labels(documents)
    table = {}
    for label, item in zip(labels, documents, strict=True):
        bounds = item.get("bounds", {})
        if "bounds" not in item.get("sections", ()) or "unavailable" in bounds:
            continue
        broken = sorted(
            {
                entry
                for entries in bounds.get("broken_assumptions", {}).values()
                for entry in entries
            }
        )
        table[label] = {
            "guaranteed": bool(bounds.get("guaranteed")),
            "broken_assumptions": broken,
            "attitude_bound": [
                bounds["axes"][axis].get("attitude_bound") for axis in ("roll", "pitch", "yaw")
            ],
        }
    return {"designs": list(table), "bounds": table}
