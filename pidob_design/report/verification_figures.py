"""Figures of the time-domain verification section (drawn from the simulation runs)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from pidob_design.report.figures import (
    AXIS_COLOURS,
    AXIS_NAMES,
    SERIES_COLOURS,
    Figure,
    decimate,
    finish,
    new_figure,
)

if TYPE_CHECKING:  # the artifacts type lives in the section module, which imports this one
    from pidob_design.report.sections.verification import VerificationArtifacts

__all__ = ["verification_figures"]

_RUNS = (
    ("attitude_no_compensation", "no compensation", "#8a929c", (0, (4, 2))),
    ("attitude_nominal", "composite, Ĵ = J", SERIES_COLOURS[0], "-"),
    ("attitude_mismatch", "composite, with mismatch", SERIES_COLOURS[1], "-"),
    ("attitude_ideal", "ideal (knows d)", SERIES_COLOURS[2], (0, (1, 1.5))),
)


def _figure3(artifacts: VerificationArtifacts) -> Figure:
    paper = artifacts.paper
    figure, grid = new_figure(3, 2, height=4.8, sharex=True)
    for row, axis in enumerate(AXIS_NAMES):
        left, right = grid[row, 0], grid[row, 1]
        time, values = decimate(
            paper.time,
            np.column_stack(
                (
                    paper.disturbance_mismatch[:, row],
                    paper.disturbance_estimate_mismatch[:, row],
                    paper.disturbance_estimate_nominal[:, row],
                )
            ),
        )
        left.plot(time, values[:, 0], color="#23272e", label="d")
        left.plot(time, values[:, 1], color=SERIES_COLOURS[1], label=r"$\hat{d}$, with mismatch")
        left.plot(
            time,
            values[:, 2],
            color=SERIES_COLOURS[0],
            linestyle=(0, (4, 2)),
            label=r"$\hat{d}$, Ĵ = J",
        )
        left.set_ylabel(f"{axis}  [rad/s²]")
        time, errors = decimate(
            paper.time,
            np.column_stack(
                (paper.estimation_error_mismatch[:, row], paper.estimation_error_nominal[:, row])
            ),
        )
        right.plot(time, errors[:, 0], color=SERIES_COLOURS[1], label="with mismatch")
        right.plot(
            time, errors[:, 1], color=SERIES_COLOURS[0], linestyle=(0, (4, 2)), label="Ĵ = J"
        )
        right.set_ylabel(r"$e = d - \hat{d}$")
        right.axvline(paper.transient, color="#b9c0c9", linewidth=0.7)
    grid[0, 0].set_title("Disturbance and its estimate")
    grid[0, 1].set_title("Estimation error")
    grid[0, 0].legend(loc="upper right", fontsize=6.5)
    grid[0, 1].legend(loc="upper right", fontsize=6.5)
    grid[2, 0].set_xlabel("t  [s]")
    grid[2, 1].set_xlabel("t  [s]")
    return finish(
        figure,
        "verification-fig3",
        "Recomputed Fig. 3: disturbance d and estimate d̂ per axis (left), and the estimation "
        "error (right), with the mismatched observer and with Ĵ = J.",
        "disturbance, estimate and estimation error per axis",
    )


def _figure4(artifacts: VerificationArtifacts) -> Figure:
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
    grid[0, 2].legend(loc="upper right", fontsize=6.5)
    return finish(
        figure,
        "verification-fig4",
        "Recomputed Fig. 4: attitude per axis (top) and its magnitude on a log scale (bottom), "
        "without compensation, with the composite controller (with and without mismatch) and "
        "with the ideal controller. Grey line: end of the transient.",
        "attitude per axis for four controllers",
    )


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
    plot.legend(loc="upper right")
    if rotors:
        plot = grid[0, 1]
        time, speed = decimate(nominal.time, nominal.rotor_speed)
        for index in range(speed.shape[1]):
            plot.plot(
                time, speed[:, index], color=SERIES_COLOURS[index], label=f"rotor {index + 1}"
            )
        plot.set_xlabel("t  [s]")
        plot.set_ylabel("rotor speed  [rad/s]")
        plot.set_title("Rotor speeds")
        plot.legend(loc="upper right", fontsize=6.5)
    return finish(
        figure,
        "verification-torque",
        "Torques of the nominal run" + (" and the rotor speeds of the mixer." if rotors else "."),
        "torque per axis over time",
    )


def _montecarlo(artifacts: VerificationArtifacts) -> Figure:
    figure, grid = new_figure(1, 3, height=2.5, sharey=True)
    campaigns = (
        (artifacts.envelope, "#c9d6e6", "#9fb6d4"),
        (artifacts.montecarlo, "#7fa4cf", "#0b5fa5"),
    )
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
        if worst is not None and worst.axis == axis:
            plot.annotate(
                "worst case",
                xy=(0.98, 0.92),
                xycoords="axes fraction",
                ha="right",
                fontsize=6.5,
                color="#5b6470",
            )
    grid[0, 0].set_ylabel("attitude  [rad]")
    grid[0, 0].legend(loc="upper right", fontsize=6)
    return finish(
        figure,
        "verification-montecarlo",
        "Monte Carlo envelopes of the attitude over the observer mismatch ε: the design "
        "interval (dark) and the wider envelope interval (light); bands are min–max, lines the "
        "median.",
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
    plot.legend(loc="upper left")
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
    figures = [_figure3(artifacts), _figure4(artifacts), _torque(artifacts), _montecarlo(artifacts)]
    switching = _switching(artifacts)
    if switching is not None:
        figures.append(switching)
    return figures
