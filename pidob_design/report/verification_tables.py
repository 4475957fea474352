"""Tables of the time-domain verification section, built from its results read back.

Each function turns the section's JSON-ready ``results`` (see
:mod:`pidob_design.report.sections.verification`) into a numbered :class:`Table`: simulated
metrics per axis, the Monte Carlo percentiles, and the closed-loop check of simulated peaks
against the a-priori bounds (docs/theory.md §7).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.design.requirements import METRIC_UNITS, Verdict
from pidob_design.display import format_number, format_quantity
from pidob_design.report.blocks import Cell, Status, Table
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_NAMES
from pidob_design.sim.montecarlo import divergence_summary

__all__ = [
    "LISTED_DIVERGENCES",
    "bounds_table",
    "metrics_table",
    "montecarlo_table",
    "validation_rows",
]


_SHOWN_KINDS = ("guaranteed", "assumption")
"""Comparisons of the closed-loop bound check shown in the table (empirical ones stay in JSON)."""


def validation_rows(scenario: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The guaranteed comparisons of every axis, then the envelope assumptions."""
    rows = [
        item
        for axis in AXIS_NAMES
        for item in scenario["axes"][axis]["comparisons"]
        if item["kind"] in _SHOWN_KINDS
    ]
    return rows + [item for item in scenario["envelope"] if item["kind"] in _SHOWN_KINDS]


def _metric(axes: Mapping[str, Any], key: str) -> dict[str, Any]:
    """The per-axis values of metric ``key`` of a run's JSON ``axes``."""
    return {axis: axes[axis][key] for axis in AXIS_NAMES}


def metrics_table(data: Mapping[str, Any], context: RenderContext) -> Table:
    """Simulated metrics per axis: late errors of the four runs, improvement, settling, torque."""
    nominal = data["nominal"]["axes"]
    settings = data["nominal"]
    late = data["paper_figures"]["late_error"]
    late_error = "max_error_after_transient"
    rows = [
        ("Late attitude error, no compensation", late_error, late["no_compensation"]),
        ("Late attitude error, composite (Ĵ = J)", late_error, _metric(nominal, late_error)),
        ("Late attitude error, composite with mismatch", late_error, late["mismatch"]),
        ("Late attitude error, ideal (knows d)", late_error, late["ideal"]),
        ("Improvement over no compensation", "improvement", _metric(nominal, "improvement")),
        ("2 % settling time", "settling_time", _metric(nominal, "settling_time")),
        ("RMS attitude error", "rms_error", _metric(nominal, "rms_error")),
        ("Peak torque", "peak_torque", _metric(nominal, "peak_torque")),
        (
            "Max |d − d̂| after t = {}".format(
                format_quantity(settings["estimation_settling_time"], "s")
            ),
            "max_estimation_error_after_te",
            _metric(nominal, "max_estimation_error_after_te"),
        ),
    ]
    return context.table(
        Markup("Simulated metrics per axis (late = after t = {}).").format(
            format_quantity(settings["transient"], "s")
        ),
        ("Metric", "Unit", "Roll", "Pitch", "Yaw"),
        [
            (
                Cell(label),
                Cell(METRIC_UNITS[metric]),
                *(Cell(format_number(values[axis]), numeric=True) for axis in AXIS_NAMES),
            )
            for label, metric, values in rows
        ],
        widths=("40%", "9%", "17%", "17%", "17%"),
        compact=True,
    )


LISTED_DIVERGENCES = 5
"""Diverged Monte Carlo samples named in the report text (all are in results.json)."""


def montecarlo_table(data: Mapping[str, Any], context: RenderContext) -> Table:
    """Late attitude error percentiles of both Monte Carlo campaigns, with divergences."""
    rows = []
    for key, label in (("montecarlo", "design interval"), ("montecarlo_envelope", "envelope")):
        campaign = data[key]
        interval = "U({}, {})".format(*(format_number(v) for v in campaign["epsilon_interval"]))
        for axis in AXIS_NAMES:
            late = campaign["axes"][axis]["max_error_after_transient"]
            rows.append(
                (
                    Cell(f"{interval}, {label}"),
                    Cell(axis),
                    Cell(f"{campaign['diverged_count']} of {campaign['samples']}", numeric=True),
                    *(
                        Cell(format_number(late[p]), numeric=True)
                        for p in ("p5", "p50", "p95", "p100")
                    ),
                )
            )
    design, wide = data["montecarlo"], data["montecarlo_envelope"]
    return context.table(
        "Monte Carlo: late attitude error (rad) over the samples that did not diverge, by "
        "mismatch interval and axis, beside the count of diverged samples.",
        ("ε interval", "Axis", "Diverged", "5 %", "Median", "95 %", "Worst survivor"),
        rows,
        widths=("27%", "9%", "12%", "13%", "13%", "13%", "13%"),
        compact=True,
        notes=Markup(
            "{} samples per campaign, seed {}. Design interval: {}; envelope interval: {}. "
            "Percentiles and the worst case are over the survivors only; a run diverges when "
            "|φ| or |θ| leaves {} rad, the torque exceeds what the vehicle can deliver, the "
            "late error grows exponentially, or a state becomes non-finite."
        ).format(
            design["samples"],
            design["seed"],
            divergence_summary(design),
            divergence_summary(wide),
            format_number(design["divergence_rule"]["attitude_limit"], 4),
        ),
    )


_COMPARISON_STATUS = {
    Verdict.PASS.value: Status("within", "pass"),
    Verdict.FAIL.value: Status("exceeds", "fail"),
    Verdict.NOT_EVALUATED.value: Status("not evaluated", "neutral"),
    Verdict.NOT_APPLICABLE.value: Status("not applicable", "info"),
}


def bounds_table(data: Mapping[str, Any], context: RenderContext) -> Table:
    """Simulated peaks of the nominal run against the a-priori bounds, one row each."""
    scenario = data["bound_validation"]["scenario"]
    rows = [
        (
            Cell(item["name"]),
            Cell(item["kind"]),
            Cell(format_quantity(item["simulated"], item["unit"]), numeric=True),
            Cell(format_quantity(item["bound"], item["unit"]), numeric=True),
            Cell(_COMPARISON_STATUS[item["verdict"]]),
        )
        for item in validation_rows(scenario)
    ]
    return context.table(
        "Closed-loop check: simulated peaks of the nominal run against the a-priori bounds "
        "(sim.bound_check).",
        ("Comparison", "Kind", "Simulated", "Bound", "Verdict"),
        rows,
        widths=("38%", "12%", "19%", "19%", "12%"),
        compact=True,
        notes=Markup(
            "{} Bounds recomputed with the rate measured along the run (empirical, not "
            "guarantees) are in results.json."
        ).format("; ".join(data["bound_validation"]["notes"][:2]).capitalize() + "."),
    )
