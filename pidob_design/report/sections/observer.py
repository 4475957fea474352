"""Section 4, observer analysis: poles, ωn and ζ, bandwidths, Bode plots, ramp error, noise, Ts.

Every number comes from :func:`pidob_design.lti.observer_analysis.analyze_observer`; the Bode
curves are python-control's frequency responses of the analysis' own transfer functions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from markupsafe import Markup

from pidob_design.design.requirements import judge_condition, requirements_of_basis
from pidob_design.display import format_number, format_pole_pair, format_quantity
from pidob_design.lti.observer_analysis import ObserverAnalysis, analyze_observer
from pidob_design.report.blocks import Cell, Paragraph, SectionContext, Status, Subsection
from pidob_design.report.checks import check_item, requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import (
    AXIS_COLOURS,
    AXIS_NAMES,
    Figure,
    finish,
    legend_outside,
    new_figure,
    plot_pole_map,
)
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.sim.step_selection import resolve_step
from pidob_design.symbolic import bridge

__all__ = ["BODE_RESPONSES", "SECTION", "ObserverArtifacts", "frequency_responses"]

BODE_RESPONSES: tuple[tuple[str, str], ...] = (
    ("d_to_dhat", r"$|\hat{d}/d|$, tracking"),
    ("d_to_e", r"$|e/d|$, rejection"),
    ("noise_to_dhat", r"$|\hat{d}/n|$, rate noise  [1/s]"),
)

_LOOP_COLOURS = ("#7a4fa3", "#e09f1f", "#2a9d6f")


@dataclass(frozen=True)
class ObserverArtifacts:
    """Frequency responses and poles for the figures (never rendered as text).

    Attributes
    ----------
    analysis : ObserverAnalysis
    frequencies : ndarray
        rad/s.
    magnitudes : dict
        ``magnitudes[axis][name]``: |G(jω)| on ``frequencies``.
    loop_poles : dict
        Backstepping e → z1 poles per axis (rad/s), from the symbolic bridge.
    """

    analysis: ObserverAnalysis
    frequencies: np.ndarray
    magnitudes: dict[str, dict[str, np.ndarray]]
    loop_poles: dict[str, np.ndarray]


def frequency_responses(
    analysis: ObserverAnalysis, frequencies: np.ndarray
) -> dict[str, dict[str, np.ndarray]]:
    """|G(jω)| of every Bode response and axis, from the analysis' transfer functions."""
    responses: dict[str, dict[str, np.ndarray]] = {}
    for axis in analysis.axes:
        functions = axis.transfer_functions()
        responses[axis.axis] = {
            name: np.asarray(
                control.frequency_response(functions[name], frequencies).magnitude
            ).reshape(-1)
            for name, _ in BODE_RESPONSES
        }
    return responses


def _finite(value: float | None) -> float | None:
    """A metric as a requirement reads it: None when it does not exist (NaN)."""
    return None if value is None or not np.isfinite(value) else float(value)


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Analyse the observer; check it at the controller rate (or the integration step)."""
    design = inputs.design
    sampled = design.simulation.sample_rate is not None
    period = 1.0 / design.simulation.sample_rate if sampled else resolve_step(design).step
    analysis = analyze_observer(design, sample_period=period)
    data = analysis.to_dict()
    axes = data["axes"]
    unstable = [axis.axis for axis in analysis.axes if not axis.stable]
    checks = [
        check_item(
            "observer_stable",
            "Observer error dynamics stable on every axis",
            judge_condition(
                analysis.stable,
                "k1 > 0 and k2 > 0 on every axis"
                if analysis.stable
                else f"unstable on {', '.join(unstable)}",
            ),
            source="observer",
        )
    ]
    values = {
        requirement.key: [_finite(getattr(axis, requirement.metric)) for axis in analysis.axes]
        for requirement in requirements_of_basis("analysis")
    }
    checks += requirement_checks(
        values,
        design.requirements.active(),
        AXIS_NAMES,
        source="observer",
        reasons=dict.fromkeys(
            values,
            f"no finite value: the observer is unstable on {', '.join(unstable)}"
            if unstable
            else "no finite value on that axis",
        ),
    )
    euler_unstable = [a for a in AXIS_NAMES if not axes[a]["discrete"]["euler"]["stable"]]
    checks.append(
        check_item(
            "observer_discrete_euler",
            "Forward-Euler observer stable at Ts",
            judge_condition(
                not euler_unstable,
                f"|1 + Ts·λ| < 1 at Ts = {period:.4g} s"
                if not euler_unstable
                else f"|1 + Ts·λ| ≥ 1 at Ts = {period:.4g} s on {', '.join(euler_unstable)}",
            ),
            source="observer",
        )
    )
    low = min(axis.natural_frequency or 1.0 for axis in analysis.axes)
    high = max(axis.natural_frequency or 1.0 for axis in analysis.axes)
    frequencies = np.logspace(np.log10(low) - 2.0, np.log10(high) + 2.0, 400)
    loop_poles = {
        axis: np.asarray(bridge.backstepping_poles(*design.controller.axis_gains(index)))
        for index, axis in enumerate(AXIS_NAMES)
    }
    results = {
        "analysis": data,
        "discrete_basis": "controller sample rate" if sampled else "integration step",
        "loop_poles": {axis: poles.tolist() for axis, poles in loop_poles.items()},
        "requirement_values": values,
        "checks": checks,
    }
    artifacts = ObserverArtifacts(
        analysis, frequencies, frequency_responses(analysis, frequencies), loop_poles
    )
    return SectionOutcome(results, artifacts)


def _distinct_axes(analysis: Mapping[str, Any]) -> list[str]:
    """Axes with distinct gains (roll first): identical axes are drawn once."""
    seen: dict[tuple[float, float], str] = {}
    for axis in AXIS_NAMES:
        gains = (analysis["axes"][axis]["k1"], analysis["axes"][axis]["k2"])
        seen.setdefault(gains, axis)
    return list(seen.values())


def _axis_label(axes: list[str], axis: str) -> str:
    return "all axes" if len(axes) == 1 else axis


def figures(results: Mapping[str, Any], artifacts: ObserverArtifacts) -> list[Figure]:
    """Pole map and Bode magnitudes."""
    analysis = results["observer"]["analysis"]
    axes = _distinct_axes(analysis)
    figure, grid = new_figure(1, 2, height=2.9)
    observer_series = [
        (
            f"observer, {_axis_label(axes, axis)}",
            [complex(*pole) for pole in analysis["axes"][axis]["poles"]],
            AXIS_COLOURS[axis],
        )
        for axis in axes
    ]
    plot_pole_map(grid[0, 0], observer_series)
    grid[0, 0].set_title("Observer poles")
    loop_sets: dict[tuple, list[str]] = {}
    for axis in AXIS_NAMES:
        poles = tuple(results["observer"]["loop_poles"][axis])
        loop_sets.setdefault(poles, []).append(axis)
    loop_series = [
        (f"loop, {' & '.join(names)}", [complex(p) for p in poles], colour)
        for (poles, names), colour in zip(loop_sets.items(), _LOOP_COLOURS, strict=False)
    ]
    plot_pole_map(grid[0, 1], observer_series + loop_series, damping_lines=())
    for line in grid[0, 1].get_lines()[-len(loop_series) :]:
        line.set_marker("o")
        line.set_markerfacecolor("none")
    grid[0, 1].set_title("With the backstepping loop (○)")
    legend_outside(figure, grid)
    pole_map = finish(
        figure,
        "observer-poles",
        "Observer error poles in the s-plane with constant-damping rays (left), and next to "
        "the backstepping loop's poles (right): the separation the cascade relies on.",
        "s-plane pole map of the observer and backstepping poles",
    )

    figure, grid = new_figure(1, 3, height=2.5)
    for column, (name, title) in enumerate(BODE_RESPONSES):
        plot = grid[0, column]
        for axis in axes:
            magnitude = artifacts.magnitudes[axis][name]
            plot.loglog(
                artifacts.frequencies,
                magnitude,
                color=AXIS_COLOURS[axis],
                label=_axis_label(axes, axis),
            )
        if name != "noise_to_dhat":
            plot.axhline(2**-0.5, color="#8a929c", linewidth=0.7, linestyle=(0, (4, 3)))
        plot.set_title(title)
        plot.set_xlabel("ω  [rad/s]")
    grid[0, 0].set_ylabel("magnitude")
    legend_outside(figure, grid)
    bode = finish(
        figure,
        "observer-bode",
        "Bode magnitudes per axis: disturbance tracking d → d̂, rejection e/d = 1 − d̂/d and "
        "rate-noise amplification n → d̂. Dashed: −3 dB.",
        "Bode magnitude plots of the observer transfer functions",
    )
    return [pole_map, bode]


_ROWS: tuple[tuple[str, str, str], ...] = (
    ("k1", "k₁", "1/s"),
    ("k2", "k₂", "1/s²"),
    ("poles", "Poles", "rad/s"),
    ("wn", "Natural frequency ωₙ", "rad/s"),
    ("zeta", "Damping ratio ζ", ""),
    ("bandwidth", "Bandwidth d → d̂ (−3 dB)", "rad/s"),
    ("rejection_bandwidth", "Rejection bandwidth |e/d| = −3 dB", "rad/s"),
    ("ramp_error", "Steady error per unit ramp slope", "s"),
    ("noise_peak_gain", "Peak noise gain n → d̂", "1/s"),
    ("noise_peak_frequency", "Frequency of the noise peak", "rad/s"),
    ("peak_gain_zeta_to_e", "Peak-to-peak gain ‖h‖₁, ζ → e", "s"),
    ("settling_time", "2 % settling time of e", "s"),
    ("dhat_peaking", "d̂ peaking per unit η(0)", "1/s"),
    ("controller_bandwidth", "Backstepping loop bandwidth", "rad/s"),
    ("separation_ratio", "Separation ratio", ""),
)


def _cell(key: str, value: Any) -> Cell:
    if key == "poles":
        return Cell(format_pole_pair(value), numeric=True)
    return Cell(format_number(value), numeric=True)


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Per-axis table, pole map, Bode plots, ramp and noise, discrete-time check."""
    section = results["observer"]
    analysis = section["analysis"]
    axes = analysis["axes"]
    roll = axes["roll"]
    rows = [
        (Cell(label), Cell(unit), *(_cell(key, axes[axis][key]) for axis in AXIS_NAMES))
        for key, label, unit in _ROWS
    ]
    table = context.table(
        "Observer figures of merit per axis (lti.observer_analysis).",
        ("Quantity", "Unit", "Roll", "Pitch", "Yaw"),
        rows,
        widths=("37%", "10%", "17.7%", "17.7%", "17.6%"),
        compact=True,
        notes="Bandwidth as python-control and MATLAB define it (−3 dB of d → d̂). ‖h‖₁ is the "
        "exact worst-case |e| per unit bound on |ḋ|.",
    )
    poles = context.figure("observer-poles")
    bode = context.figure("observer-bode")
    stable_text = "stable on every axis" if analysis["stable"] else "NOT stable on every axis"
    overview = Paragraph(
        Markup(
            "The error dynamics are <strong>{}</strong>. On the roll axis the poles are {} rad/s "
            "(ωₙ = {}, ζ = {}), and disturbances are tracked up to {} (Figure {})."
        ).format(
            stable_text,
            format_pole_pair(roll["poles"]),
            format_quantity(roll["wn"], "rad/s"),
            format_number(roll["zeta"]),
            format_quantity(roll["bandwidth"], "rad/s"),
            bode.number,
        )
    )
    ramp_noise = Paragraph(
        Markup(
            "A ramp disturbance of slope a leaves a steady estimation error of {}·a on roll: "
            "faster tracking needs a larger k₂/k₁. The same ratio is the peak gain from rate-gyro "
            "noise to the estimate, {} at {}: the bandwidth bought by k₂ is paid for in noise. "
            "For white rate noise of intensity {} (rad/s)²·s the variance of d̂ is {} (rad/s²)²."
        ).format(
            format_quantity(roll["ramp_error"], "s"),
            format_quantity(roll["noise_peak_gain"], "1/s"),
            format_quantity(roll["noise_peak_frequency"], "rad/s"),
            format_number(analysis["noise_intensity"]),
            format_number(roll["noise_variance"]),
        )
    )
    separation = Paragraph(
        Markup(
            "The backstepping loop e → z₁ has a bandwidth of {} on roll, so the observer is {} "
            "times faster than the loop it feeds (Figure {}, right)."
        ).format(
            format_quantity(roll["controller_bandwidth"], "rad/s"),
            format_number(roll["separation_ratio"], 3),
            poles.number,
        )
    )
    discrete_rows = []
    for axis in AXIS_NAMES:
        block = axes[axis]["discrete"]
        euler, zoh = block["euler"], block["zoh"]
        discrete_rows.append(
            (
                Cell(axis),
                Cell(format_number(euler["spectral_radius"], 6), numeric=True),
                Cell(Status("stable", "pass") if euler["stable"] else Status("unstable", "fail")),
                Cell(format_quantity(euler["largest_stable_ts"], "s"), numeric=True),
                Cell(format_number(zoh["spectral_radius"], 6), numeric=True),
                Cell(Status("stable", "pass") if zoh["stable"] else Status("unstable", "fail")),
            )
        )
    ts = axes["roll"]["discrete"]["ts"]
    discrete = context.table(
        Markup("Discrete-time check at T<sub>s</sub> = {} ({}).").format(
            format_quantity(ts, "s"), section["discrete_basis"]
        ),
        ("Axis", "Euler |z|max", "Euler", "Largest stable Ts", "ZOH |z|max", "ZOH"),
        discrete_rows,
        widths=("12%", "18%", "14%", "22%", "18%", "16%"),
        compact=True,
        notes="Forward Euler maps λ to 1 + Ts·λ; the zero-order-hold (exact) discretisation maps "
        "it to exp(λ·Ts) and is stable for every Ts when the continuous observer is.",
    )
    explorer = results["companions"].get("explorer")
    if explorer:
        overview_blocks = (
            overview,
            table,
            poles,
            separation,
            Paragraph(
                Markup(
                    'To try other gains, open the offline <a href="{}">{}</a> ({}) next to '
                    "this report: it recomputes these figures live."
                ).format(explorer["file"], explorer["label"].lower(), explorer["file"])
            ),
        )
    else:
        overview_blocks = (overview, table, poles, separation)
    return SectionContext(
        key="observer",
        title="Observer analysis",
        lead="The PI observer of this design, axis by axis: where its poles are, how fast it "
        "tracks, what it lets through, and whether it survives sampling.",
        blocks=(
            Subsection(
                "Poles, bandwidth and figures of merit",
                overview_blocks,
                anchor="sec-observer-poles",
            ),
            Subsection(
                "Frequency response, ramp error and noise",
                (bode, ramp_noise),
                anchor="sec-observer-bode",
            ),
            Subsection("Discrete-time check", (discrete,), anchor="sec-observer-discrete"),
        ),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """Headline findings for the summary."""
    roll = results["observer"]["analysis"]["axes"]["roll"]
    return [
        Markup("Observer poles (roll) {} rad/s: ωₙ = {}, ζ = {}, bandwidth d → d̂ {}.").format(
            format_pole_pair(roll["poles"]),
            format_quantity(roll["wn"], "rad/s"),
            format_number(roll["zeta"]),
            format_quantity(roll["bandwidth"], "rad/s"),
        )
    ]


SECTION = Section(
    key="observer",
    title="Observer analysis",
    compute=compute,
    render=render,
    figures=figures,
    stage="observer analysis",
    findings=findings,
)
