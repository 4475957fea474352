"""Section 5, ρ-scaling study: the linear (paper eq. 5), high-gain and bandwidth laws side by side.

Root loci, bandwidth, exact error bound ‖h‖₁ and noise gain against ρ come from
:func:`pidob_design.lti.sweep.sweep_design` from the design's base gains; the ρ → ∞ limits are
the sweep's closed-form asymptotes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design.schema import SCALING_LAWS
from pidob_design.display import format_number, format_quantity
from pidob_design.lti.sweep import DesignSweep, design_base_gains, rho_values, sweep_design
from pidob_design.report.blocks import Callout, Cell, SectionContext, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import (
    LAW_COLOURS,
    Figure,
    finish,
    legend_outside,
    new_figure,
    symlog_decade_ticks,
)
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome

__all__ = ["RHO_RANGE", "SECTION", "TABLE_RHO", "ScalingArtifacts"]

RHO_RANGE: tuple[float, float, int] = (0.1, 100.0, 241)
"""ρ range and number of points of the figures (log spaced)."""
TABLE_RHO: tuple[float, ...] = (1.0, 10.0, 100.0)
"""ρ values tabulated next to the ρ → ∞ limit."""

_LAW_NAMES = {"linear": "linear (paper eq. 5)", "high-gain": "high-gain", "bandwidth": "bandwidth"}
_FIGURE_TITLES = {
    "bandwidth": r"Bandwidth $d \to \hat{d}$",
    "ramp_error": "Ramp error per unit slope",
    "peak_gain_zeta_to_e": r"Exact error bound $\|h\|_1$ per unit $b_\zeta$",
    "noise_peak_gain": r"Peak noise gain $n \to \hat{d}$",
}
_QUANTITIES: tuple[tuple[str, str, str], ...] = (
    ("bandwidth", "Bandwidth d → d̂", "rad/s"),
    ("ramp_error", "Ramp error per unit slope", "s"),
    ("peak_gain_zeta_to_e", "Exact error bound ‖h‖₁ per unit b_ζ", "s"),
    ("noise_peak_gain", "Peak noise gain n → d̂", "1/s"),
)


@dataclass(frozen=True)
class ScalingArtifacts:
    """The full sweeps, for the figures and the CSV attachments."""

    sweeps: dict[str, DesignSweep]


def _value(array: np.ndarray) -> float | None:
    number = float(array)
    return number if math.isfinite(number) else None


def _at(points: list[dict[str, Any]], rho: float) -> dict[str, Any]:
    return next(point for point in points if point["rho"] == rho)


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Sweep every law over ρ; tabulate ρ = 1, 10, 100 and the ρ → ∞ limits (roll axis)."""
    design = inputs.design
    rho = rho_values(*RHO_RANGE)
    sweeps = {law: sweep_design(design, law, rho) for law in SCALING_LAWS}
    scaling = design.observer.scaling
    design_point = {"law": scaling.law, "rho": scaling.rho} if scaling else None
    table_rho = sorted({*TABLE_RHO, *([scaling.rho] if scaling else [])})
    table_sweeps = {law: sweep_design(design, law, np.array(table_rho)) for law in SCALING_LAWS}
    k1_base, k2_base = design_base_gains(design)
    laws = {}
    for law in SCALING_LAWS:
        roll = table_sweeps[law].axes[0]
        metrics = roll.metrics
        points = []
        for index, value in enumerate(table_rho):
            entry = {"rho": value, "k1": float(metrics.k1[index]), "k2": float(metrics.k2[index])}
            entry["design"] = design_point == {"law": law, "rho": value}
            slow = metrics.poles[index][np.argmax(metrics.poles[index].real)]
            entry["slow_pole"] = [float(slow.real), float(slow.imag)]
            entry["poles"] = [[float(p.real), float(p.imag)] for p in metrics.poles[index]]
            for key, _, _ in _QUANTITIES:
                entry[key] = _value(getattr(metrics, key)[index])
            points.append(entry)
        laws[law] = {"points": points, "asymptotes": roll.asymptotes.to_dict()}
    linear = laws["linear"]
    results = {
        "axis": "roll",
        "axes_identical": len({(a, b) for a, b in zip(k1_base, k2_base, strict=True)}) == 1,
        "k1_base": k1_base[0],
        "k2_base": k2_base[0],
        "rho_range": [RHO_RANGE[0], RHO_RANGE[1]],
        "design_point": design_point,
        "laws": laws,
        "linear_saturation": {
            "bandwidth_at_rho_1": _at(linear["points"], 1.0)["bandwidth"],
            "bandwidth_at_rho_100": _at(linear["points"], 100.0)["bandwidth"],
            "bandwidth_limit": linear["asymptotes"]["bandwidth"],
            "slow_pole_limit": linear["asymptotes"]["slow_pole"],
            "ramp_error_limit": linear["asymptotes"]["ramp_error"],
        },
    }
    return SectionOutcome(results, ScalingArtifacts(sweeps))


def figures(results: Mapping[str, Any], artifacts: ScalingArtifacts) -> list[Figure]:
    """Root loci per law, and the four metrics against ρ."""
    data = results["scaling"]
    figure, grid = new_figure(1, 3, height=2.9, sharey=True)
    for column, law in enumerate(SCALING_LAWS):
        sweep = artifacts.sweeps[law].axes[0]
        poles = sweep.metrics.poles
        plot = grid[0, column]
        for branch in range(2):
            plot.plot(poles[:, branch].real, poles[:, branch].imag, color=LAW_COLOURS[law])
        for value, marker in zip(TABLE_RHO, ("o", "s", "D"), strict=True):
            index = int(np.argmin(np.abs(sweep.rho - value)))
            plot.plot(
                poles[index].real,
                poles[index].imag,
                linestyle="none",
                marker=marker,
                markersize=4,
                color="#23272e",
                label=f"ρ = {value:g}",
            )
        slow = data["laws"][law]["asymptotes"]["slow_pole"]
        if slow is not None:
            plot.axvline(slow, color="#8a929c", linestyle=(0, (4, 3)), linewidth=0.8)
        for point in data["laws"][law]["points"]:
            if point["design"]:
                here = np.array([complex(*pole) for pole in point["poles"]])
                plot.plot(
                    here.real,
                    here.imag,
                    linestyle="none",
                    marker="*",
                    markersize=9,
                    color="#e09f1f",
                    markeredgecolor="#23272e",
                    markeredgewidth=0.5,
                    label=f"this design, ρ = {point['rho']:g}",
                    zorder=4,
                )
        plot.set_xscale("symlog", linthresh=1.0)
        plot.set_yscale("symlog", linthresh=1.0)
        plot.axvline(0.0, color="#4a4f57", linewidth=0.7)
        plot.set_title(_LAW_NAMES[law])
        plot.set_xlabel("Re s  [rad/s]")
        left = 2.0 * min(float(np.min(poles.real)), -1.0)
        plot.set_xlim(left, 1.0)
        symlog_decade_ticks(plot, "x", left, 1.0, max_labels=2)
    reach = 2.0 * max(
        1.0,
        *(
            float(np.max(np.abs(artifacts.sweeps[law].axes[0].metrics.poles.imag)))
            for law in SCALING_LAWS
        ),
    )
    grid[0, 0].set_ylim(-reach, reach)
    symlog_decade_ticks(grid[0, 0], "y", -reach, reach, max_labels=3)
    grid[0, 0].set_ylabel("Im s  [rad/s]")
    legend_outside(figure, grid)
    loci = finish(
        figure,
        "scaling-root-loci",
        f"Parameter root loci over ρ ∈ [{RHO_RANGE[0]:g}, {RHO_RANGE[1]:g}] (symmetric-log "
        "axes). Dashed: the linear law's slow-pole limit −k₂⁰/k₁⁰.",
        "root loci of the observer poles under the three scaling laws",
    )

    figure, grid = new_figure(2, 2, height=4.2, sharex=True)
    for index, (key, _, unit) in enumerate(_QUANTITIES):
        plot = grid.flat[index]
        for law in SCALING_LAWS:
            sweep = artifacts.sweeps[law].axes[0]
            plot.loglog(sweep.rho, getattr(sweep.metrics, key), color=LAW_COLOURS[law], label=law)
        limit = data["laws"]["linear"]["asymptotes"][key]
        if limit:
            plot.axhline(limit, color=LAW_COLOURS["linear"], linestyle=(0, (4, 3)), linewidth=0.8)
        design = data["design_point"]
        if design is not None:
            point = next(p for p in data["laws"][design["law"]]["points"] if p["design"])
            plot.plot(
                point["rho"],
                point[key],
                linestyle="none",
                marker="*",
                markersize=9,
                color="#e09f1f",
                markeredgecolor="#23272e",
                markeredgewidth=0.5,
                label="this design",
            )
        plot.set_title(_FIGURE_TITLES[key])
        plot.set_ylabel(unit)
    for plot in grid[1]:
        plot.set_xlabel("ρ")
    legend_outside(figure, grid)
    metrics = finish(
        figure,
        "scaling-metrics",
        "Bandwidth, ramp error, exact error bound and noise gain against ρ. Dashed: the "
        "linear law's limit as ρ → ∞, where bandwidth and ramp error saturate.",
        "observer metrics against rho for the three scaling laws",
    )
    return [loci, metrics]


def attachments(results: Mapping[str, Any], artifacts: ScalingArtifacts) -> dict[str, bytes]:
    """The full sweeps as CSV (one file per law, every axis)."""
    return {
        f"sweeps/rho-{law}.csv": sweep.to_csv().encode("utf-8")
        for law, sweep in artifacts.sweeps.items()
    }


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Loci, metrics against ρ, the table, and where the paper's law saturates."""
    data = results["scaling"]
    saturation = data["linear_saturation"]
    loci = context.figure("scaling-root-loci")
    metrics = context.figure("scaling-metrics")
    rows = []
    for law in SCALING_LAWS:
        entry = data["laws"][law]
        for point in entry["points"]:
            label = _LAW_NAMES[law] + (" — this design" if point["design"] else "")
            rows.append(
                (
                    Cell(label, highlight=point["design"]),
                    Cell(format_number(point["rho"]), numeric=True),
                    Cell(format_number(point["k1"]), numeric=True),
                    Cell(format_number(point["k2"]), numeric=True),
                    *(Cell(format_number(point[key]), numeric=True) for key, _, _ in _QUANTITIES),
                )
            )
        limits = entry["asymptotes"]
        rows.append(
            (
                Cell(_LAW_NAMES[law]),
                Cell("→ ∞", numeric=True),
                Cell("∞", numeric=True),
                Cell("∞", numeric=True),
                *(
                    Cell(
                        format_number(limits[key]) if limits[key] is not None else "∞",
                        numeric=True,
                        highlight=law == "linear" and key in ("bandwidth", "ramp_error"),
                    )
                    for key, _, _ in _QUANTITIES
                ),
            )
        )
    table = context.table(
        Markup(
            "The three laws at ρ = 1, 10, 100 and in the limit (roll axis, k₁⁰ = {}, k₂⁰ = {})."
        ).format(format_number(data["k1_base"]), format_number(data["k2_base"])),
        ("Law", "ρ", "k₁", "k₂", "Bandwidth", "Ramp error", "‖h‖₁", "Noise peak"),
        rows,
        widths=("20%", "8%", "10%", "11%", "13%", "13%", "12%", "13%"),
        compact=True,
        notes="Units: k₁ 1/s, k₂ 1/s², bandwidth rad/s, ramp error and ‖h‖₁ s, noise peak 1/s. "
        "Highlighted: this design's own law and ρ, and the linear law's finite limits.",
    )
    callout = Callout(
        Markup(
            "Under the paper's linear law L = ρ·(k₁⁰, k₂⁰), raising ρ from 1 to 100 moves the "
            "d → d̂ bandwidth only from {} to {}; it saturates at {}, the slow pole tends to {} "
            "and the ramp error stays at {} per unit slope. The estimates do not converge as "
            "ρ → ∞. The high-gain and bandwidth laws scale both poles with ρ."
        ).format(
            format_quantity(saturation["bandwidth_at_rho_1"], "rad/s"),
            format_quantity(saturation["bandwidth_at_rho_100"], "rad/s"),
            format_quantity(saturation["bandwidth_limit"], "rad/s"),
            format_quantity(saturation["slow_pole_limit"], "rad/s"),
            format_quantity(saturation["ramp_error_limit"], "s"),
        ),
        "warning",
        "Where the paper's law saturates",
    )
    axes_note = (
        "All axes have the same base gains; the roll axis is shown."
        if data["axes_identical"]
        else "The axes have different base gains; the roll axis is shown (the CSV sweeps hold "
        "every axis)."
    )
    return SectionContext(
        key="scaling",
        title="ρ-scaling study",
        lead=Markup(
            "What happens when the observer is made faster by one parameter ρ, under the "
            "paper's law and under the two laws that do scale. {}"
        ).format(axes_note),
        blocks=(
            callout,
            Subsection("Root loci", (loci,), anchor="sec-scaling-loci"),
            Subsection(
                "Bandwidth, error bound and noise against ρ",
                (metrics, table),
                anchor="sec-scaling-metrics",
            ),
        ),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """The saturation of the linear law, for the summary."""
    saturation = results["scaling"]["linear_saturation"]
    return [
        Markup(
            "The paper's linear ρ-scaling does not make the observer converge: the bandwidth "
            "saturates at {} and the ramp error stays at {}."
        ).format(
            format_quantity(saturation["bandwidth_limit"], "rad/s"),
            format_quantity(saturation["ramp_error_limit"], "s"),
        )
    ]


SECTION = Section(
    key="scaling",
    title="ρ-scaling study",
    compute=compute,
    render=render,
    figures=figures,
    attachments=attachments,
    stage="rho sweeps",
    findings=findings,
)
