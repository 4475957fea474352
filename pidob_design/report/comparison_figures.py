"""Overlaid figures of a comparison: pole maps, Bode magnitudes and time responses of N designs."""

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
    legend_outside,
    new_figure,
    plot_pole_map,
)
from pidob_design.report.sections import section_usable
from pidob_design.report.sections.observer import BODE_RESPONSES

if TYPE_CHECKING:
    from pidob_design.report.builder import ComputedReport

__all__ = ["comparison_figures", "design_colour"]

_LINE_STYLES = ("-", (0, (5, 2)), (0, (1, 1.5)), (0, (6, 2, 1, 2)), (0, (3, 1)))
_MARKERS = ("x", "+", "1", "2", "3")


def _labels(results: Mapping[str, Any]) -> list[str]:
    return list(results.get("labels") or results["designs"])


def design_colour(index: int) -> str:
    """Colour of the design at ``index`` (A = 0) in every overlaid figure."""
    return SERIES_COLOURS[index % len(SERIES_COLOURS)]


def _style(index: int) -> Any:
    return _LINE_STYLES[index % len(_LINE_STYLES)]


def _names(results: Mapping[str, Any]) -> dict[str, str]:
    return {label: results["designs"][label]["design"]["name"] for label in _labels(results)}


def _poles(results: Mapping[str, Any]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(1, 1, height=2.8, width=4.2)
    series = []
    for index, label in enumerate(_labels(results)):
        observer = results["designs"][label]["observer"]
        poles = [
            complex(*pole)
            for axis in AXIS_NAMES
            for pole in observer["analysis"]["axes"][axis]["poles"]
        ]
        series.append((f"{label}: {names[label]}", poles, design_colour(index)))
    plot_pole_map(grid[0, 0], series)
    for index, line in enumerate(grid[0, 0].get_lines()[-len(series) :]):
        line.set_marker(_MARKERS[index % len(_MARKERS)])
    legend_outside(figure, grid, columns=2)
    grid[0, 0].set_title("Observer poles, all axes")
    return finish(
        figure,
        "compare-poles",
        "Observer poles of every design (one marker each), every axis.",
        "overlaid pole maps of the two designs",
        width_percent=64,
    )


def _bode(results: Mapping[str, Any], computed: Sequence[ComputedReport]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(1, 3, height=2.4)
    for column, (name, title) in enumerate(BODE_RESPONSES):
        plot = grid[0, column]
        for index, (label, report) in enumerate(zip(_labels(results), computed, strict=True)):
            artifacts = report.outcomes["observer"].artifacts
            plot.loglog(
                artifacts.frequencies,
                artifacts.magnitudes["roll"][name],
                color=design_colour(index),
                linestyle=_style(index),
                label=f"{label}: {names[label]}",
            )
        plot.set_title(title)
        plot.set_xlabel("ω  [rad/s]")
    grid[0, 0].set_ylabel("magnitude")
    legend_outside(figure, grid)
    return finish(
        figure,
        "compare-bode",
        "Bode magnitudes of the roll observer of every design (A solid, then dashed, dotted).",
        "overlaid Bode magnitude plots",
    )


def _time(results: Mapping[str, Any], computed: Sequence[ComputedReport]) -> Figure:
    names = _names(results)
    figure, grid = new_figure(2, 3, height=3.6, sharex=True)
    for index, (label, report) in enumerate(zip(_labels(results), computed, strict=True)):
        nominal = report.outcomes["verification"].artifacts.nominal
        for column, axis in enumerate(AXIS_NAMES):
            time, attitude = decimate(nominal.time, nominal.attitude[:, column])
            grid[0, column].plot(
                time,
                attitude,
                color=design_colour(index),
                linestyle=_style(index),
                label=f"{label}: {names[label]}",
            )
            time, error = decimate(nominal.time, np.abs(nominal.estimation_error[:, column]))
            grid[1, column].semilogy(
                time,
                np.where(error > 0, error, np.nan),
                color=design_colour(index),
                linestyle=_style(index),
            )
            grid[0, column].set_title(axis)
            grid[1, column].set_xlabel("t  [s]")
    grid[0, 0].set_ylabel("attitude  [rad]")
    grid[1, 0].set_ylabel(r"$|d - \hat{d}|$  [rad/s²]")
    legend_outside(figure, grid)
    return finish(
        figure,
        "compare-time",
        "Nominal closed-loop runs (Ĵ = J) of every design (A solid, then dashed, dotted): "
        "attitude (top) and estimation error (bottom, log scale).",
        "overlaid time responses of the two designs",
    )


def comparison_figures(
    results: Mapping[str, Any], computed: Sequence[ComputedReport]
) -> list[Figure]:
    """The overlaid figures the comparison's sections place (those whose data exist)."""
    designs = [results["designs"][label] for label in _labels(results)]
    figures = []
    if all(section_usable(item, "observer") for item in designs):
        figures += [_poles(results), _bode(results, computed)]
    if all(section_usable(item, "verification") for item in designs):
        figures.append(_time(results, computed))
    return figures
