"""Figures of the time-domain verification section (drawn from the simulation runs)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pidob_design.display import format_number
from pidob_design.report.figures import (
    AXIS_COLOURS,
    AXIS_NAMES,
    SERIES_COLOURS,
    Figure,
    decimate,
    finish,
    legend_outside,
    new_figure,
    zero_phase_lowpass,
)
from pidob_design.report.sections import includes_paper_sections
from pidob_design.sim.montecarlo import MonteCarloResult
from pidob_design.sim.paper import PaperFigureData
from pidob_design.sim.results import SimulationResult

__all__ = ["VerificationArtifacts", "verification_figures"]


@dataclass(frozen=True)
class VerificationArtifacts:
    """The runs of the verification section, for its figures and its trace files.

    Attributes
    ----------
    nominal : SimulationResult
        The design's run with Ĵ = J.
    mismatch : SimulationResult or None
        The run with the design's mismatch ε (None when ε = 0).
    paper : PaperFigureData
        The runs of the paper's Fig. 3 and Fig. 4 (in the design's own scenario).
    montecarlo, envelope : MonteCarloResult
        Monte Carlo over the design interval of ε and over the envelope interval.
    switching : SimulationResult or None
        The proof's switching law from the same initial state (None unless the design uses the
        constant law).
    """

    nominal: SimulationResult
    mismatch: SimulationResult | None
    paper: PaperFigureData
    montecarlo: MonteCarloResult
    envelope: MonteCarloResult
    switching: SimulationResult | None


_RUNS = (
    ("attitude_no_compensation", "no compensation", "#8a929c", (0, (4, 2))),
    ("attitude_nominal", "composite, Ĵ = J", SERIES_COLOURS[0], "-"),
    ("attitude_mismatch", "composite, with mismatch", SERIES_COLOURS[1], "-"),
    ("attitude_ideal", "ideal (knows d)", SERIES_COLOURS[2], (0, (1, 1.5))),
)


SMOOTHING_CUTOFF = 2.0
"""Cut-off (Hz) of the zero-phase low-pass drawn over noisy traces (a reading aid only)."""


def noise_present(parameters: Mapping[str, Any]) -> bool:
    """Whether the design's runs have sensor noise (``simulation.noise``)."""
    noise = parameters["simulation"]["noise"]
    return any(bool(value) for value in noise.values() if isinstance(value, int | float))


def _trace(
    plot: Any,
    time: np.ndarray,
    values: np.ndarray,
    *,
    noisy: bool,
    colour: str,
    label: str,
    linestyle: Any = "-",
) -> None:
    """One trace: as it is, or, when noisy, a light raw line under a zero-phase filtered one."""
    if noisy:
        raw_time, raw = decimate(time, values)
        plot.plot(raw_time, raw, color=colour, linewidth=0.5, alpha=0.4)
        values = zero_phase_lowpass(time, values, SMOOTHING_CUTOFF)
    thin_time, thin = decimate(time, values)
    plot.plot(thin_time, thin, color=colour, linestyle=linestyle, label=label)


def _figure3(artifacts: VerificationArtifacts, noisy: bool, paper_facing: bool) -> Figure:
    paper = artifacts.paper
    figure, grid = new_figure(3, 2, height=5.0, sharex=True)
    dashed = (0, (4, 2))
    for row, axis in enumerate(AXIS_NAMES):
        left, right = grid[row, 0], grid[row, 1]
        for values, colour, label, style in (
            (
                paper.disturbance_estimate_mismatch,
                SERIES_COLOURS[1],
                "d̂ and e, with mismatch",
                "-",
            ),
            (paper.disturbance_estimate_nominal, SERIES_COLOURS[0], "d̂ and e, Ĵ = J", dashed),
        ):
            _trace(
                left,
                paper.time,
                values[:, row],
                noisy=noisy,
                colour=colour,
                label=label,
                linestyle=style,
            )
        time, disturbance = decimate(paper.time, paper.disturbance_mismatch[:, row])
        left.plot(time, disturbance, color="#23272e", linewidth=1.0, label="d", zorder=3)
        left.set_ylabel(f"{axis}  [rad/s²]")
        for values, colour, label, style in (
            (paper.estimation_error_mismatch, SERIES_COLOURS[1], "d̂ and e, with mismatch", "-"),
            (paper.estimation_error_nominal, SERIES_COLOURS[0], "d̂ and e, Ĵ = J", dashed),
        ):
            _trace(
                right,
                paper.time,
                values[:, row],
                noisy=noisy,
                colour=colour,
                label=label,
                linestyle=style,
            )
        right.set_ylabel(r"$e = d - \hat{d}$")
        right.axvline(paper.transient, color="#b9c0c9", linewidth=0.7)
    grid[0, 0].set_title("Disturbance and its estimate")
    grid[0, 1].set_title("Estimation error")
    grid[2, 0].set_xlabel("t  [s]")
    grid[2, 1].set_xlabel("t  [s]")
    legend_outside(figure, grid, columns=5)
    smoothing = (
        f" With sensor noise: light lines are the raw traces, solid and dashed lines the same "
        f"traces low-pass filtered forward and backward at {SMOOTHING_CUTOFF:g} Hz (no phase "
        "lag; for reading only, no number is computed from them)."
        if noisy
        else ""
    )
    return finish(
        figure,
        "verification-fig3",
        "Disturbance d and estimate d̂ per axis (left), and the estimation error (right), with "
        "the mismatched observer and with Ĵ = J"
        + (" (as the paper's Fig. 3)" if paper_facing else "")
        + ". Grey line: end of the transient."
        + smoothing,
        "disturbance, estimate and estimation error per axis",
    )


def _figure4(artifacts: VerificationArtifacts, paper_facing: bool) -> Figure:
    paper = artifacts.paper
    figure, grid = new_figure(2, 3, height=3.7, sharex=True)
    for column, axis in enumerate(AXIS_NAMES):
        top, bottom = grid[0, column], grid[1, column]
        for name, label, colour, style in _RUNS:
            time, values = decimate(paper.time, getattr(paper, name)[:, column])
            top.plot(time, values, color=colour, linestyle=style, label=label)
            magnitude = np.abs(values)
            magnitude = np.where(magnitude > 0, magnitude, np.nan)
            bottom.semilogy(time, magnitude, color=colour, linestyle=style, linewidth=1.0)
        top.set_title(axis)
        bottom.axvline(paper.transient, color="#b9c0c9", linewidth=0.7)
        bottom.set_ylim(1e-7, 1.0)
        bottom.set_xlabel("t  [s]")
    grid[0, 0].set_ylabel("attitude  [rad]")
    grid[1, 0].set_ylabel("|attitude error|  [rad]")
    legend_outside(figure, grid)
    return finish(
        figure,
        "verification-fig4",
        "Attitude per axis (top) and its magnitude on a log scale (bottom), without "
        "compensation, with the composite controller (with and without mismatch) and with the "
        "ideal controller"
        + (" (as the paper's Fig. 4)" if paper_facing else "")
        + ". Grey line: end of the transient.",
        "attitude per axis for four controllers",
    )


_ROTOR_COLOURS = ("#7a4fa3", "#e09f1f", "#23272e", "#8a929c")
"""Rotor colours, distinct from the axis colours the torques use."""


def _torque(artifacts: VerificationArtifacts) -> Figure:
    nominal = artifacts.nominal
    rotors = nominal.rotor_speed is not None
    figure, grid = new_figure(1, 2 if rotors else 1, height=2.4)
    plot = grid[0, 0]
    time, torque = decimate(nominal.time, nominal.torque)
    for index, axis in enumerate(AXIS_NAMES):
        plot.plot(time, torque[:, index], color=AXIS_COLOURS[axis], label=axis)
    plot.set_xlabel("t  [s]")
    plot.set_ylabel("torque  [N·m]")
    plot.set_title("Applied torque (composite, Ĵ = J)")
    if rotors:
        plot = grid[0, 1]
        time, speed = decimate(nominal.time, nominal.rotor_speed)
        for index in range(speed.shape[1]):
            plot.plot(
                time,
                speed[:, index],
                color=_ROTOR_COLOURS[index % len(_ROTOR_COLOURS)],
                label=f"rotor {index + 1}",
            )
        plot.set_xlabel("t  [s]")
        plot.set_ylabel("rotor speed  [rad/s]")
        plot.set_title("Rotor speeds")
    legend_outside(figure, grid, columns=7)
    return finish(
        figure,
        "verification-torque",
        "Torques of the nominal run" + (" and the rotor speeds of the mixer." if rotors else "."),
        "torque per axis over time",
    )


def _survivor_limits(*envelopes: np.ndarray) -> tuple[float, float] | None:
    """y-limits (5 % margin) spanning the finite survivor envelopes; None if none is finite."""
    values = np.concatenate([envelope[np.isfinite(envelope)] for envelope in envelopes])
    if values.size == 0:
        return None
    low, high = float(values.min()), float(values.max())
    margin = 0.05 * (high - low) or 0.05 * max(abs(high), 1e-12)
    return low - margin, high + margin


def _montecarlo(artifacts: VerificationArtifacts) -> Figure:
    figure, grid = new_figure(1, 3, height=2.5, sharey=True)
    campaigns = (
        (artifacts.envelope, "#c9d6e6", "#9fb6d4"),
        (artifacts.montecarlo, "#7fa4cf", "#0b5fa5"),
    )
    # the envelopes are over the survivors only, and so are the axis limits
    limits = _survivor_limits(*(result.attitude_envelope for result, _, _ in campaigns))
    for column, axis in enumerate(AXIS_NAMES):
        plot = grid[0, column]
        for result, band, line in campaigns:
            envelope = result.attitude_envelope
            low, median, high = (envelope[i][:, column] for i in (0, 2, len(envelope) - 1))
            label = "ε ~ U({:g}, {:g})".format(*result.samples.epsilon_interval)
            plot.fill_between(
                result.time, low, high, color=band, linewidth=0, label=f"{label}, min–max"
            )
            plot.plot(result.time, median, color=line, linewidth=0.9, label=f"{label}, median")
        worst = artifacts.montecarlo.worst
        plot.set_title(axis)
        plot.set_xlabel("t  [s]")
        plot.set_xlim(0, float(artifacts.montecarlo.time[-1]))
        if limits is not None:
            plot.set_ylim(*limits)
        if worst is not None and worst.axis == axis:
            plot.annotate(
                "worst sample",
                xy=(0.98, 0.92),
                xycoords="axes fraction",
                ha="right",
                fontsize=6.5,
                color="#5b6470",
            )
    grid[0, 0].set_ylabel("attitude  [rad]")
    legend_outside(figure, grid, columns=2)
    design, wide = artifacts.montecarlo, artifacts.envelope
    worst = design.worst
    marked = (
        ""
        if worst is None
        else f" The design interval's worst sample (sample {worst.sample}, late |error| "
        f"{format_number(worst.max_error_after_transient, 3)} rad) is on the {worst.axis} "
        "axis, marked “worst sample”."
    )
    return finish(
        figure,
        "verification-montecarlo",
        "Monte Carlo envelopes of the attitude over the observer mismatch ε: the design "
        "interval (dark) and the wider envelope interval (light); bands are min–max, lines the "
        "median, over the samples that did not diverge "
        f"(design interval: {design.divergence_summary()}; envelope interval: "
        f"{wide.divergence_summary()}; diverged samples are left out).{marked}",
        "Monte Carlo attitude envelopes per axis",
    )


def _switching(artifacts: VerificationArtifacts) -> Figure | None:
    run = artifacts.switching
    if run is None:
        return None
    figure, grid = new_figure(1, 1, height=2.3)
    plot = grid[0, 0]
    constant_time, constant = decimate(
        artifacts.nominal.time, np.abs(artifacts.nominal.attitude[:, 0])
    )
    switching_time, switching = decimate(run.time, np.abs(run.attitude[:, 0]))
    plot.semilogy(
        constant_time,
        np.where(constant > 0, constant, np.nan),
        color=SERIES_COLOURS[0],
        label="constant α₂ (the design)",
    )
    plot.semilogy(
        switching_time,
        np.where(switching > 0, switching, np.nan),
        color=SERIES_COLOURS[1],
        label="α₂ = β/|z₂| (the proof)",
    )
    if run.diverged_at is not None:
        plot.axvline(run.diverged_at, color=SERIES_COLOURS[1], linewidth=0.7, linestyle=(0, (3, 2)))
    plot.set_xlabel("t  [s]")
    plot.set_ylabel("|roll|  [rad]")
    legend_outside(figure, grid)
    return finish(
        figure,
        "verification-switching",
        "Roll angle magnitude with the design's constant law and with the proof's switching law "
        "from the same initial state (log scale); dashed: divergence detected.",
        "roll angle under the constant and the switching law",
    )


def verification_figures(
    results: Mapping[str, Any], artifacts: VerificationArtifacts
) -> list[Figure]:
    """Every figure of the verification section."""
    parameters = results["design"]["parameters"]
    paper_facing = includes_paper_sections(parameters)
    figures = [
        _figure3(artifacts, noise_present(parameters), paper_facing),
        _figure4(artifacts, paper_facing),
        _torque(artifacts),
        _montecarlo(artifacts),
    ]
    switching = _switching(artifacts)
    if switching is not None:
        figures.append(switching)
    return figures
