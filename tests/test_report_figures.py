"""Report figures (pidob_design.report.figures): deterministic SVG/PNG/PDF, decimation."""

from __future__ import annotations

import base64
import io
import re

import matplotlib.image
import numpy as np
import pikepdf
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
    assert first.pdf == second.pdf
    assert b"<dc:date>" not in first.svg
    assert b"/CreationDate" not in first.pdf


def test_fast_png_compression_keeps_every_pixel(monkeypatch: pytest.MonkeyPatch) -> None:
    fast = _draw("fast").png
    monkeypatch.setattr("pidob_design.report.figures.PNG_COMPRESSION", 6)  # PIL's default
    default = _draw("fast").png
    assert fast != default  # a different encoding ...
    pixels = [matplotlib.image.imread(io.BytesIO(data), format="png") for data in (fast, default)]
    np.testing.assert_array_equal(*pixels)  # ... of the same image


def test_figure_outputs_are_svg_and_png() -> None:
    figure = _draw("kinds")
    assert figure.svg.lstrip().startswith(b"<?xml")
    assert figure.png.startswith(b"\x89PNG\r\n\x1a\n")
    prefix = "data:image/svg+xml;base64,"
    assert figure.data_uri.startswith(prefix)
    assert base64.b64decode(figure.data_uri[len(prefix) :]) == figure.svg


def test_the_pdf_is_one_page_of_the_svg_size_with_the_text_as_outlines() -> None:
    figure = _draw("pdf")
    opening = re.search(rb"<svg\b[^>]*>", figure.svg).group(0)
    width, height = (
        float(re.search(rb'\s%s="([0-9.]+)pt"' % name, opening).group(1))
        for name in (b"width", b"height")
    )
    with pikepdf.open(io.BytesIO(figure.pdf)) as document:
        assert len(document.pages) == 1
        page = document.pages[0]
        np.testing.assert_allclose([float(value) for value in page.mediabox], [0, 0, width, height])
        assert not page.resources.get("/Font", {})  # glyph outlines, as in the SVG: no font
        assert len(page.Contents.read_bytes()) > 1000  # and something is drawn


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


@pytest.mark.parametrize(
    ("time_points", "value_points"),
    [(5000, 4999), (5000, 618), (618, 5000), (3, 2)],
    ids=["one-short", "diverged-early", "time-short", "tiny"],
)
def test_decimate_cuts_a_truncated_run_to_the_common_length(
    time_points: int, value_points: int
) -> None:
    time = np.linspace(0.0, 10.0, time_points)
    values = np.cos(np.arange(value_points) / 50.0)
    kept_time, kept = decimate(time, values, max_points=200)
    common = min(time_points, value_points)
    assert kept_time.shape == kept.shape and kept.size <= min(common, 202)
    assert kept_time[-1] == time[common - 1]
    assert set(np.round(kept, 15)) <= set(np.round(values[:common], 15))


def test_zero_phase_lowpass_has_the_squared_butterworth_gain_and_no_lag() -> None:
    # Forward-backward filtering applies |H(f)|² with zero phase; for a Butterworth of order n,
    # |H(f)|² = 1 / (1 + (f/fc)^(2n)) (Oppenheim & Schafer, Discrete-Time Signal Processing,
    # section 7.1). A 0.5 Hz sine through fc = 2 Hz, n = 2 keeps 1/(1 + 0.25⁴) of its
    # amplitude, in phase (checked away from the ends, where the padding acts).
    from pidob_design.report.figures import zero_phase_lowpass

    time = np.arange(0.0, 20.0, 1e-3)
    rng = np.random.default_rng(4)
    sine = np.sin(2 * np.pi * 0.5 * time)
    noisy = sine + 0.3 * rng.standard_normal(time.size)
    gain = 1.0 / (1.0 + 0.25**4)
    filtered = zero_phase_lowpass(time, sine, 2.0)
    middle = slice(2000, -2000)
    np.testing.assert_allclose(filtered[middle], gain * sine[middle], atol=2e-4)
    smoothed = zero_phase_lowpass(time, noisy, 2.0)
    assert np.std(smoothed[middle] - gain * sine[middle]) < 0.1 * np.std(noisy - sine)


def test_zero_phase_lowpass_keeps_what_it_cannot_filter() -> None:
    from pidob_design.report.figures import zero_phase_lowpass

    time = np.linspace(0.0, 1.0, 101)  # 100 Hz: a 60 Hz cut-off is above Nyquist
    values = np.cos(time)
    np.testing.assert_array_equal(zero_phase_lowpass(time, values, 60.0), values)
    trace = np.column_stack((values, values))
    trace[60:, 1] = np.nan  # a run stopped by divergence: filtered up to where it stops
    result = zero_phase_lowpass(time, trace, 5.0)
    assert np.all(np.isnan(result[60:, 1])) and np.all(np.isfinite(result[:60]))


@pytest.mark.parametrize(
    ("low", "high", "expected"),
    [
        pytest.param(-3000.0, 1.0, [-1000.0, -10.0, 0.0], id="root-locus-x"),
        pytest.param(-5000.0, 5000.0, [-1000.0, -10.0, 0.0, 10.0, 1000.0], id="symmetric"),
        pytest.param(-50.0, 0.5, [-10.0, -1.0, 0.0], id="two-decades"),
    ],
)
def test_symlog_ticks_label_few_decades(low: float, high: float, expected: list[float]) -> None:
    from pidob_design.report.figures import symlog_decade_ticks

    _, grid = new_figure(1, 1)
    axes = grid[0, 0]
    axes.set_xscale("symlog", linthresh=1.0)
    axes.set_xlim(low, high)
    symlog_decade_ticks(axes, "x", low, high, max_labels=2)
    assert list(axes.get_xticks()) == expected
    labels = [item.get_text() for item in axes.get_xticklabels()]
    assert labels[expected.index(0.0)] == "0"
    assert all(("−" in text) == (value < 0) for text, value in zip(labels, expected, strict=True))


def test_legend_outside_gathers_each_label_once_below_the_axes() -> None:
    from pidob_design.report.figures import legend_outside

    figure, grid = new_figure(1, 2)
    for plot in grid.flat:
        plot.plot([0, 1], [0, 1], label="roll")
        plot.plot([0, 1], [1, 0], label="pitch")
    legend_outside(figure, grid)
    (legend,) = figure.legends
    assert [text.get_text() for text in legend.get_texts()] == ["roll", "pitch"]
    assert all(plot.get_legend() is None for plot in grid.flat)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        pytest.param(1e-3, "10⁻³", id="negative-exponent"),
        pytest.param(1.0, "10⁰", id="one"),
        pytest.param(1e5, "10⁵", id="positive-exponent"),
        pytest.param(2e-3, "", id="minor-unlabelled"),
    ],
)
def test_log_labels_are_matplotlibs_powers_in_plain_text(value: float, expected: str) -> None:
    """The labels matplotlib writes in mathtext ($\\mathdefault{10^{-3}}$), in superscripts."""
    from pidob_design.report.figures import PlainPowerFormatter

    _, grid = new_figure(1, 1)
    axes = grid[0, 0]
    axes.loglog([1e-4, 1e6], [1.0, 2.0])
    axes.figure.canvas.draw()
    formatter = PlainPowerFormatter()
    formatter.set_axis(axes.xaxis)
    formatter.set_locs(axes.xaxis.get_majorticklocs())
    assert formatter(value) == expected


def test_a_finished_log_figure_parses_no_mathtext_for_its_ticks(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Only the title is mathtext: the log ticks of both axes are drawn as plain text."""
    import matplotlib.mathtext

    parsed: list[str] = []
    parse = matplotlib.mathtext.MathTextParser.parse

    def recorded(self, text, *args, **kwargs):
        parsed.append(text)
        return parse(self, text, *args, **kwargs)

    monkeypatch.setattr(matplotlib.mathtext.MathTextParser, "parse", recorded)
    figure = _draw("plain-ticks")
    assert set(parsed) == {r"$|\hat{d}/d|$"}
    assert "10⁻¹".encode() in figure.svg  # matplotlib notes the text beside its outlines
