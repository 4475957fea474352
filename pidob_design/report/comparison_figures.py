"""Overlaid figures of a comparison: pole maps, Bode magnitudes and time responses of A and B."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from pidob_design.report.figures import (
    AXIS_NAMES,
    SERIES_COLOURS,
    Figure,
    decimate,
    finish,
    new_figure,
    plot_pole_map,
)
from pidob_design.report.sections import section_usable
from pidob_design.report.sections.observer import BODE_RESPONSES

if TYPE_CHECKING:
    from pidob_design.report.builder import ComputedReport

__all__ = ["DESIGN_COLOURS", "comparison_figures"]

DESIGN_COLOURS: dict[str, str] = {"A": SERIES_COLOURS[0], "B": SERIES_COLOURS[1]}
_STYLES = {"A": "-", "B": (0, (5, 2))}


def _names(results: Mapping[str, Any]) -> dict[str, str]:
    return {label: results["designs"][label]["design"]["name"] for label in ("A", "B")}


def _poles(results: Mapping[str, Any]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(1, 1, height=2.8, width=4.2)
    series = []
    for label in ("A", "B"):
        observer = results["designs"][label]["observer"]
        poles = [
            complex(*pole)
            for axis in AXIS_NAMES
            for pole in observer["analysis"]["axes"][axis]["poles"]
        ]
        series.append((f"{label}: {names[label]}", poles, DESIGN_COLOURS[label]))
    plot_pole_map(grid[0, 0], series)
    grid[0, 0].get_lines()[-1].set_marker("+")
    grid[0, 0].legend(loc="upper left", fontsize=6.5)
    grid[0, 0].set_title("Observer poles, all axes")
    return finish(
        figure,
        "compare-poles",
        "Observer poles of design A (×) and design B (+), every axis.",
        "overlaid pole maps of the two designs",
        width_percent=64,
    )


def _bode(results: Mapping[str, Any], computed: Sequence[ComputedReport]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(1, 3, height=2.4)
    for column, (name, title) in enumerate(BODE_RESPONSES):
        plot = grid[0, column]
        for label, report in zip(("A", "B"), computed, strict=True):
            artifacts = report.outcomes["observer"].artifacts
            plot.loglog(
                artifacts.frequencies,
                artifacts.magnitudes["roll"][name],
                color=DESIGN_COLOURS[label],
                linestyle=_STYLES[label],
                label=f"{label}: {names[label]}",
            )
        plot.set_title(title)
        plot.set_xlabel("ω  [rad/s]")
    grid[0, 0].set_ylabel("magnitude")
    grid[0, 0].legend(loc="lower left", fontsize=6.5)
    return finish(
        figure,
        "compare-bode",
        "Bode magnitudes of the roll observer, A (solid) and B (dashed).",
        "overlaid Bode magnitude plots",
    )


def _time(results: Mapping[str, Any], computed: Sequence[ComputedReport]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(2, 3, height=3.6, sharex=True)
    for label, report in zip(("A", "B"), computed, strict=True):
        nominal = report.outcomes["verification"].artifacts.nominal
        for column, axis in enumerate(AXIS_NAMES):
            time, attitude = decimate(nominal.time, nominal.attitude[:, column])
            grid[0, column].plot(
                time,
                attitude,
                color=DESIGN_COLOURS[label],
                linestyle=_STYLES[label],
                label=f"{label}: {names[label]}",
            )
            time, error = decimate(nominal.time, np.abs(nominal.estimation_error[:, column]))
            grid[1, column].semilogy(
                time,
                np.where(error > 0, error, np.nan),
                color=DESIGN_COLOURS[label],
                linestyle=_STYLES[label],
            )
            grid[0, column].set_title(axis)
            grid[1, column].set_xlabel("t  [s]")
    grid[0, 0].set_ylabel("attitude  [rad]")
    grid[1, 0].set_ylabel(r"$|d - \hat{d}|$  [rad/s²]")
    grid[0, 2].legend(loc="upper right", fontsize=6.5)
    return finish(
        figure,
        "compare-time",
        "Nominal closed-loop runs (Ĵ = J) of A (solid) and B (dashed): attitude (top) and "
        "estimation error (bottom, log scale).",
        "overlaid time responses of the two designs",
    )


def comparison_figures(
    results: Mapping[str, Any], computed: Sequence[ComputedReport]
) -> list[Figure]:
    """The overlaid figures the comparison's sections place (those whose data exist)."""
    designs = [results["designs"][label] for label in ("A", "B")]
    figures = []
    if all(section_usable(item, "observer") for item in designs):
        figures += [_poles(results), _bode(results, computed)]
    if all(section_usable(item, "verification") for item in designs):
        figures.append(_time(results, computed))
    return figures
