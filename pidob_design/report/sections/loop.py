"""Loop analysis section: margins, poles, disturbance rejection, ε interval, limiting factor.

Every number comes from :func:`pidob_design.lti.loop.analyze_loop`, the simulator's closed
loop linearised about the set-point with its motor lag and sample rate; the figure is the
analysis' own disturbance-to-attitude frequency response.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.design.requirements import METRIC_UNITS
from pidob_design.display import format_number, format_quantity
from pidob_design.errors import PidobError
from pidob_design.lti.loop import FACTORS, LoopAnalysis, analyze_loop
from pidob_design.report.blocks import Callout, Cell, Paragraph, SectionContext, Subsection
from pidob_design.report.checks import requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import (
    AXIS_COLOURS,
    AXIS_NAMES,
    Figure,
    finish,
    legend_outside,
    new_figure,
)
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome

__all__ = ["SECTION", "gain_margin_factor", "loop_requirement_values"]

_ROWS: tuple[tuple[str, str], ...] = (
    ("gain_margin", "Gain margin"),
    ("phase_margin", "Phase margin"),
    ("crossover_frequency", "Crossover frequency"),
    ("delay_margin", "Delay margin"),
    ("sensitivity_peak", "Sensitivity peak Ms"),
    ("complementary_peak", "Complementary peak Mt"),
    ("disturbance_peak_gain", "Peak |x/d|"),
)
"""Rows of the margins table: metric (its unit from METRIC_UNITS) and label."""

_STABLE_INTERVALS: tuple[tuple[str, str, str], ...] = (
    ("ε with a stable loop", "", "epsilon_stable"),
    ("Motor lag with a stable loop", "s", "motor_time_constant_stable"),
    ("Sample period with a stable loop", "s", "sample_period_stable"),
)
"""Rows of the stability intervals per axis: label, unit and the loop analysis's key."""


def gain_margin_factor(gain_margin: float) -> float:
    """max(gm, 1/gm): the factor by which the loop gain may change either way before the
    margin's crossing destabilises it (python-control reports gm < 1 for a reduction)."""
    if not gain_margin > 0.0:
        return math.nan
    return max(gain_margin, 1.0 / gain_margin)


def loop_requirement_values(analysis: LoopAnalysis) -> dict[str, list[Any]]:
    """Per-axis values of the loop requirements (ε intervals with their infinite ends)."""
    return {
        "min_phase_margin": [item.margins.phase_margin for item in analysis.axes],
        "min_gain_margin": [gain_margin_factor(item.margins.gain_margin) for item in analysis.axes],
        "min_delay_margin": [item.margins.delay_margin for item in analysis.axes],
        "max_sensitivity_peak": [item.margins.sensitivity_peak for item in analysis.axes],
        "epsilon_interval_stable": [item.epsilon_stable for item in analysis.axes],
    }


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Analyse the loop; judge the loop requirements."""
    design = inputs.design
    try:
        analysis = analyze_loop(design)
    except PidobError as error:
        return SectionOutcome({"unavailable": str(error)})
    results = analysis.to_dict()
    for item in results["axes"].values():
        item["gain_margin_factor"] = (
            None if item["gain_margin"] is None else gain_margin_factor(item["gain_margin"])
        )
    values = loop_requirement_values(analysis)
    results["requirement_values"] = {
        key: [None if value is None or not math.isfinite(value) else value for value in entry]
        for key, entry in values.items()
        if key != "epsilon_interval_stable"
    }
    results["checks"] = requirement_checks(
        loop_requirement_values(analysis),
        design.requirements.active(),
        AXIS_NAMES,
        source="loop",
        reasons={"epsilon_interval_stable": "the loop is unstable at ε = 0"},
    )
    return SectionOutcome(results, analysis)


def figures(results: Mapping[str, Any], artifacts: LoopAnalysis | None) -> list[Figure]:
    """|x/d| of the whole loop per axis (Bode magnitude)."""
    data = results["loop"]
    if "unavailable" in data:
        return []
    figure, grid = new_figure(1, 1, height=2.6)
    plot = grid[0, 0]
    for axis in AXIS_NAMES:
        response = data["axes"][axis]["disturbance_response"]
        plot.loglog(
            response["frequency"], response["magnitude"], color=AXIS_COLOURS[axis], label=axis
        )
    if data["sample_period"] is not None:
        plot.axvline(math.pi / data["sample_period"], color="#8a929c", linestyle=(0, (4, 3)))
    plot.set_xlabel("ω  [rad/s]")
    plot.set_ylabel("|x/d|  [rad per rad/s²]")
    plot.set_title("Disturbance to attitude error, whole loop")
    peak = max(max(data["axes"][axis]["disturbance_response"]["magnitude"]) for axis in AXIS_NAMES)
    plot.set_ylim(bottom=peak * 1e-5)  # a notch at the Nyquist frequency would set the scale
    legend_outside(figure, grid)
    timing = (
        "continuous loop"
        if data["sample_period"] is None
        else "sampled loop with the disturbance held over each tick; dashed: Nyquist frequency"
    )
    return [
        finish(
            figure,
            "loop-disturbance",
            f"Magnitude of the disturbance-to-attitude response of the closed loop ({timing}).",
            "Bode magnitude of disturbance to attitude error per axis",
        )
    ]


def _interval_text(pair: list[float | None], unit: str = "") -> str:
    if pair[0] is None:
        return "none"
    high = "∞" if pair[1] is None else format_number(pair[1])
    return f"({format_number(pair[0])}, {high})" + (f" {unit}" if unit else "")


def _poles_text(poles: list[list[float]]) -> str:
    parts = []
    for real, imaginary in sorted(poles):
        if imaginary < 0:
            continue
        if imaginary > 0:
            parts.append(f"{format_number(real)} ± {format_number(imaginary)}j")
        else:
            parts.append(format_number(real))
    return ", ".join(parts)


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Margins table, poles, the figure, intervals and the limiting factor."""
    data = results["loop"]
    if "unavailable" in data:
        return SectionContext(
            key="loop",
            title="Loop analysis",
            lead=Markup("The loop analysis does not apply to this design: {}.").format(
                data["unavailable"]
            ),
            blocks=(),
        )
    axes = data["axes"]
    rows = []
    for key, label in _ROWS:
        rows.append(
            (
                Cell(label),
                Cell(METRIC_UNITS[key]),
                *(Cell(format_number(axes[axis][key]), numeric=True) for axis in AXIS_NAMES),
            )
        )
    for label, unit, key in _STABLE_INTERVALS:
        rows.append(
            (
                Cell(label),
                Cell(unit),
                *(Cell(_interval_text(axes[axis][key]), numeric=True) for axis in AXIS_NAMES),
            )
        )
    rows.append(
        (
            Cell("Limiting factor"),
            Cell(""),
            *(Cell(FACTORS.get(axes[axis]["limiting_factor"], "—")) for axis in AXIS_NAMES),
        )
    )
    timing = (
        "in continuous time"
        if data["sample_period"] is None
        else Markup("sampled at T = {}").format(format_quantity(data["sample_period"], "s"))
    )
    table = context.table(
        Markup("Margins with the loop broken at the torque input, {}.").format(timing),
        ("Quantity", "Unit", *AXIS_NAMES),
        rows,
        widths=("30%", "10%", "20%", "20%", "20%"),
        compact=True,
        notes="Gain margin as python-control's stability_margins gives it: below 1 the loop "
        "goes unstable when its gain is lowered by that factor. Intervals are open: at their "
        "ends a closed-loop pole is on the stability boundary; ∞ means no end.",
    )
    plane = axes["roll"]["pole_plane"]
    poles = Paragraph(
        Markup("Closed-loop poles ({}-plane{}): {}").format(
            plane,
            ", dimensionless" if plane == "z" else ", rad/s",
            Markup("; ").join(
                Markup("{} {}").format(axis, _poles_text(axes[axis]["poles"]))
                for axis in AXIS_NAMES
            ),
        )
    )
    limiting = Callout(
        Markup("Limiting factor: {}.").format(data["limiting_text"]),
        "finding" if data["stable"] else "warning",
        "What binds first",
    )
    notes = Paragraph(Markup(" ").join(Markup("{}.").format(note) for note in data["notes"]))
    return SectionContext(
        key="loop",
        title="Loop analysis",
        lead=Markup(
            "The whole closed loop, linearised about the set-point with the simulator's "
            "semantics: the law with the true J, the observer with Ĵ = J(1 + ε) told the "
            "commanded torque, the motor lag on the applied torque and the sample rate's "
            "zero-order hold. The ε interval is exact (a root crossing of the characteristic "
            "polynomial); the lag and period intervals are located by bisection."
        ),
        blocks=(
            limiting,
            Subsection("Margins and robustness", (table, poles, notes), anchor="sec-loop-margins"),
            Subsection(
                "Disturbance rejection",
                (context.figure("loop-disturbance"),),
                anchor="sec-loop-disturbance",
            ),
        ),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """The worst margin and the ε bound, for the summary (which names the limiting factor on
    its own, :func:`~pidob_design.report.sections.summary.limiting_factor`)."""
    data = results["loop"]
    if "unavailable" in data:
        return []
    axes = data["axes"]
    phase = (
        min(
            (axes[axis]["phase_margin"], axis)
            for axis in AXIS_NAMES
            if axes[axis]["phase_margin"] is not None
        )
        if any(axes[axis]["phase_margin"] is not None for axis in AXIS_NAMES)
        else None
    )
    lows = [axes[axis]["epsilon_stable"][0] for axis in AXIS_NAMES]
    if phase is None or not all(low is not None for low in lows):
        return []
    return [
        Markup("Loop: smallest phase margin {} ({}); the loop stays stable for ε > {}.").format(
            format_quantity(phase[0], "deg"), phase[1], format_number(max(lows))
        )
    ]


SECTION = Section(
    key="loop",
    title="Loop analysis",
    compute=compute,
    render=render,
    figures=figures,
    stage="loop analysis",
    findings=findings,
)
