"""Report figures (pidob_design.report.figures): deterministic SVG/PNG, decimation."""

from __future__ import annotations

import base64

import numpy as np
import pytest

from pidob_design.report.figures import (
    Figure,
    decimate,
    finish,
    new_figure,
    plot_pole_map,
    report_style,
)


def _draw(key: str) -> Figure:
    with report_style():
        figure, grid = new_figure(1, 2, height=2.0)
        rng = np.random.default_rng(7)
        grid[0, 0].loglog(np.logspace(-1, 2, 50), rng.uniform(0.5, 2.0, 50), label="a")
        grid[0, 0].set_title(r"$|\hat{d}/d|$")
        grid[0, 0].legend()
        plot_pole_map(grid[0, 1], [("poles", [complex(-5, 8.66), complex(-5, -8.66)], "#123456")])
        return finish(figure, key, "caption", "alt text")


def test_two_renders_are_byte_identical() -> None:
    first, second = _draw("same"), _draw("same")
    assert first.svg == second.svg
    assert first.png == second.png
    assert b"<dc:date>" not in first.svg


def test_figure_outputs_are_svg_and_png() -> None:
    figure = _draw("kinds")
    assert figure.svg.lstrip().startswith(b"<?xml")
    assert figure.png.startswith(b"\x89PNG\r\n\x1a\n")
    prefix = "data:image/svg+xml;base64,"
    assert figure.data_uri.startswith(prefix)
    assert base64.b64decode(figure.data_uri[len(prefix) :]) == figure.svg


def test_decimate_keeps_extremes_and_order() -> None:
    time = np.linspace(0.0, 10.0, 100_001)
    values = np.sin(3.0 * time)
    values[54_321] = 7.5  # a single-sample spike must survive
    kept_time, kept = decimate(time, values, max_points=1000)
    assert kept.size <= 1002
    assert np.all(np.diff(kept_time) > 0)
    assert kept.max() == pytest.approx(7.5, rel=0, abs=0)
    assert kept.min() == pytest.approx(values.min(), rel=0, abs=0)
    assert kept_time[0] == 0.0 and kept_time[-1] == 10.0


def test_decimate_is_identity_for_short_traces() -> None:
    time = np.arange(10.0)
    values = np.column_stack((time, -time))
    kept_time, kept = decimate(time, values, max_points=100)
    np.testing.assert_array_equal(kept_time, time)
    np.testing.assert_array_equal(kept, values)
