"""Report figures with matplotlib (Agg, no pyplot state): deterministic SVG, PNG and PDF.

A section draws on a :class:`matplotlib.figure.Figure` from :func:`new_figure` and turns it
into a :class:`Figure` with :func:`finish`. Two runs on the same inputs give byte-identical
drawings: the hash salt is fixed and the date metadata is dropped. The SVG goes into the HTML
page, the PNG beside it, and the PDF into the printed report
(:func:`pidob_design.report.pdf.html_to_pdf` stamps it where the page shows the SVG).
"""

from __future__ import annotations

import base64
import contextlib
import io
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure as MatplotlibFigure
from matplotlib.patheffects import Normal
from matplotlib.text import Text
from matplotlib.ticker import FixedLocator, LogFormatterSciNotation, NullLocator
from numpy.typing import ArrayLike, NDArray
from scipy import signal

__all__ = [
    "AXIS_COLOURS",
    "AXIS_NAMES",
    "LAW_COLOURS",
    "PNG_COMPRESSION",
    "PNG_DPI",
    "SERIES_COLOURS",
    "TEXT_WIDTH",
    "Figure",
    "PlainPowerFormatter",
    "decimate",
    "finish",
    "legend_outside",
    "new_figure",
    "plot_pole_map",
    "power_label",
    "report_style",
    "style_axes",
    "symlog_decade_ticks",
    "zero_phase_lowpass",
]

TEXT_WIDTH = 6.7
"""Width of the A4 text block in inches (figures are drawn at this width)."""

PNG_DPI = 150
"""Resolution of the PNG copies, dots per inch. Figures are created at it, so that the layout
and the PNG share one renderer and its measures of the text."""

PNG_COMPRESSION = 1
"""zlib level of the PNG copies: level 1 encodes in about a third of the time of the default 6,
for files about a quarter larger (the same pixels)."""

AXIS_NAMES: tuple[str, str, str] = ("roll", "pitch", "yaw")
AXIS_COLOURS: dict[str, str] = {"roll": "#0b5fa5", "pitch": "#c8553d", "yaw": "#2a9d6f"}
"""One colour per body axis, the same in every figure (Okabe–Ito inspired, colour-blind safe)."""
LAW_COLOURS: dict[str, str] = {"linear": "#b8336a", "high-gain": "#0b5fa5", "bandwidth": "#e09f1f"}
"""One colour per ρ-scaling law."""
SERIES_COLOURS: tuple[str, ...] = ("#0b5fa5", "#c8553d", "#2a9d6f", "#7a4fa3", "#e09f1f")
"""Colours for designs or cases overlaid in one axes (A, B, ...)."""

_STYLE = {
    "svg.hashsalt": "pidob-design-report",
    "svg.fonttype": "path",
    "font.family": "DejaVu Sans",
    "font.size": 8.5,
    "axes.titlesize": 9.0,
    "axes.titleweight": "bold",
    "axes.titlelocation": "left",
    "axes.labelsize": 8.5,
    "axes.linewidth": 0.7,
    "axes.edgecolor": "#4a4f57",
    "axes.labelcolor": "#23272e",
    "axes.grid": True,
    "axes.axisbelow": True,
    "grid.color": "#dde1e6",
    "grid.linewidth": 0.6,
    "xtick.color": "#4a4f57",
    "ytick.color": "#4a4f57",
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "lines.linewidth": 1.3,
    "path.simplify": True,
}

_PDF_METADATA = {"CreationDate": None, "Creator": None, "Producer": None}
"""No date or version in a figure's PDF, so that the same figure is the same bytes."""
_OUTLINED = [Normal()]
"""Path effect under which matplotlib draws text as the glyphs' outlines, as its SVG does
(``svg.fonttype = "path"``): the PDF then holds the shapes the SVG holds, not a Type 3 font
that viewers place on whole pixels."""

_SUPERSCRIPTS = str.maketrans("0123456789-−", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁻")
_MATHTEXT_POWER = re.compile(
    r"\$\\mathdefault\{(?P<sign>-?)(?:(?P<coefficient>[0-9.]+)\\times)?"
    r"(?P<base>[0-9.]+)\^\{(?P<exponent>-?[0-9]+)\}\}\$"
)


def power_label(base: str, exponent: int, coefficient: str = "", negative: bool = False) -> str:
    """A power such as ``10⁻³`` (or ``−2×10⁵``) in plain text, with superscript digits."""
    sign = "−" if negative else ""
    times = f"{coefficient}×" if coefficient else ""
    return f"{sign}{times}{base}{str(exponent).translate(_SUPERSCRIPTS)}"


class PlainPowerFormatter(LogFormatterSciNotation):
    """Log-axis labels as matplotlib's (``10⁻³``, ``2×10⁻³``), in plain text, not mathtext.

    A figure is drawn three times (layout, SVG and PDF at 72 dpi, PNG at 150 dpi), and every
    label in mathtext is parsed again for each size and resolution: the tick labels of the log
    axes were most of a report's parses. The text is the same powers, set in the font's
    superscript digits.
    """

    def __call__(self, x: float, pos: int | None = None) -> str:
        text = super().__call__(x, pos)
        match = _MATHTEXT_POWER.fullmatch(text)
        if match is None:
            return text
        return power_label(
            match["base"],
            int(match["exponent"]),
            match["coefficient"] or "",
            negative=bool(match["sign"]),
        )


def _plain_log_labels(figure: MatplotlibFigure) -> None:
    """Give every log axis of ``figure`` still labelled by matplotlib's default formatter the
    same labels in plain text (:class:`PlainPowerFormatter`)."""
    for axes in figure.axes:
        for axis in (axes.xaxis, axes.yaxis):
            for read, write in (
                (axis.get_major_formatter, axis.set_major_formatter),
                (axis.get_minor_formatter, axis.set_minor_formatter),
            ):
                formatter = read()
                if type(formatter) is LogFormatterSciNotation:
                    base, only_base = formatter._base, formatter.labelOnlyBase
                    write(PlainPowerFormatter(base=base, labelOnlyBase=only_base))


@dataclass(frozen=True)
class Figure:
    """One rendered figure.

    Attributes
    ----------
    key : str
        File stem (``observer-bode``): ``figures/<key>.svg`` and ``.png``.
    caption : str
        Caption, printed after "Figure N.".
    alt : str
        Short text alternative.
    svg, png : bytes
        The drawings.
    width_percent : int
        Width in the page, as a percentage of the text block.
    pdf : bytes
        The same drawing as a one-page PDF of the figure's size, drawn by matplotlib's PDF
        backend at the positions the SVG has; empty when not drawn (the printed report then
        draws the SVG).
    """

    key: str
    caption: str
    alt: str
    svg: bytes
    png: bytes
    width_percent: int = 100
    pdf: bytes = b""

    @property
    def data_uri(self) -> str:
        """The SVG as a ``data:`` URI, for a self-contained HTML page."""
        return "data:image/svg+xml;base64," + base64.b64encode(self.svg).decode("ascii")


def report_style() -> contextlib.AbstractContextManager:
    """Context in which figures are drawn in the report style (fonts, grid, hash salt).

    Text properties are fixed when an artist is created, so the whole drawing, not only the
    figure's creation, must run inside it; :func:`pidob_design.report.builder.draw_figures`
    does that for every section.
    """
    return matplotlib.rc_context(_STYLE)


def new_figure(
    rows: int = 1, columns: int = 1, height: float = 2.6, width: float = TEXT_WIDTH, **kwargs
) -> tuple[MatplotlibFigure, NDArray]:
    """Create a figure and a (rows, columns) array of axes in the report style.

    Parameters
    ----------
    rows, columns : int
        Subplot grid.
    height, width : float
        Size in inches.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``sharex`` and the like).
    """
    with matplotlib.rc_context(_STYLE):
        figure = MatplotlibFigure(figsize=(width, height), dpi=PNG_DPI, layout="constrained")
        FigureCanvasAgg(figure)
        axes = figure.subplots(rows, columns, squeeze=False, **kwargs)
        for item in axes.flat:
            style_axes(item)
    return figure, axes


def style_axes(axes: Axes) -> None:
    """Apply the report style to one axes (light frame, grid, tick sizes)."""
    with matplotlib.rc_context(_STYLE):
        for side in ("top", "right"):
            axes.spines[side].set_visible(False)
        axes.tick_params(length=2.5, width=0.6)
        axes.grid(True, color=_STYLE["grid.color"], linewidth=0.6)
        axes.set_axisbelow(True)


def finish(
    figure: MatplotlibFigure, key: str, caption: str, alt: str, width_percent: int = 100
) -> Figure:
    """Render ``figure`` to SVG, PNG and PDF deterministically and release it.

    The constrained layout runs once; every format is then drawn at the positions it set
    (with a layout engine, every ``savefig`` would draw the figure twice, once to lay it out).
    """
    with matplotlib.rc_context(_STYLE):
        svg_buffer, png_buffer, pdf_buffer = io.BytesIO(), io.BytesIO(), io.BytesIO()
        _plain_log_labels(figure)
        engine = figure.get_layout_engine()
        if engine is not None:
            engine.execute(figure)
            figure.set_layout_engine(None)
        figure.savefig(svg_buffer, format="svg", metadata={"Date": None, "Creator": None})
        figure.savefig(
            png_buffer,
            format="png",
            dpi=PNG_DPI,
            metadata={"Software": None},
            pil_kwargs={"compress_level": PNG_COMPRESSION},
        )
        for text in figure.findobj(Text):
            if not text.get_path_effects():
                text.set_path_effects(_OUTLINED)
        figure.savefig(pdf_buffer, format="pdf", metadata=_PDF_METADATA)
    figure.clear()
    return Figure(
        key=key,
        caption=caption,
        alt=alt,
        svg=svg_buffer.getvalue(),
        png=png_buffer.getvalue(),
        width_percent=width_percent,
        pdf=pdf_buffer.getvalue(),
    )


def legend_outside(
    figure: MatplotlibFigure,
    axes: Sequence[Axes] | NDArray,
    *,
    columns: int | None = None,
    fontsize: float = 7.0,
) -> None:
    """One legend for the whole figure, below the axes, so that no line is hidden by it.

    Entries of every axes are gathered in order and each label is kept once. Needs the
    constrained layout of :func:`new_figure` (``loc="outside lower center"``).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    axes : sequence of Axes
        The axes whose labelled artists make the legend.
    columns : int, optional
        Legend columns (default: every entry on one row, at most 5 per row).
    fontsize : float
        In pt.
    """
    entries: dict[str, Any] = {}
    for item in np.asarray(axes, dtype=object).ravel():
        for handle, label in zip(*item.get_legend_handles_labels(), strict=True):
            if not label.startswith("_"):
                entries.setdefault(label, handle)
    if not entries:
        return
    figure.legend(
        list(entries.values()),
        list(entries),
        loc="outside lower center",
        ncol=columns or min(len(entries), 5),
        fontsize=fontsize,
        frameon=False,
    )


def symlog_decade_ticks(
    axes: Axes, which: str, low: float, high: float, *, max_labels: int = 4
) -> None:
    """Readable ticks for a symmetric-log axis (``linthresh`` = 1): 0 and a few decades.

    Matplotlib labels every decade, which on a narrow panel runs the labels together
    ("−10³−10²−10¹"). This keeps 0 and, on each side of it, at most ``max_labels`` decades
    evenly thinned (always the outermost), labelled as powers of ten.

    Parameters
    ----------
    axes : Axes
    which : {"x", "y"}
    low, high : float
        The axis limits, in data units.
    max_labels : int
        Most decades labelled on each side of 0.
    """

    def decades(reach: float) -> list[int]:
        if reach <= 1.0:
            return []
        top = math.floor(math.log10(reach))
        exponents = list(range(0, top + 1))
        step = max(1, math.ceil(len(exponents) / max_labels))
        return exponents[::-1][::step][::-1]

    ticks = [-(10.0**k) for k in reversed(decades(-low))] if low < 0 else []
    ticks += [0.0] if low <= 0.0 <= high else []
    ticks += [10.0**k for k in decades(high)] if high > 0 else []

    def label(value: float) -> str:
        if value == 0.0:
            return "0"
        return power_label("10", round(math.log10(abs(value))), negative=value < 0)

    axis = axes.xaxis if which == "x" else axes.yaxis
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_minor_locator(NullLocator())
    axis.set_ticklabels([label(value) for value in ticks])


def zero_phase_lowpass(
    time: ArrayLike, values: ArrayLike, cutoff: float, *, order: int = 2
) -> NDArray[np.float64]:
    """A noisy trace low-pass filtered forward and backward (no phase lag), for drawing only.

    A Butterworth filter of ``order`` at ``cutoff`` Hz, applied by
    :func:`scipy.signal.sosfiltfilt`; the trace must be uniformly sampled. The filtered line
    is a reading aid beside the raw one: no number of the report is computed from it.

    Parameters
    ----------
    time : array_like, shape (n,)
        Uniform sample times, s.
    values : array_like, shape (n,) or (n, m)
        One or more series; filtered along the first axis.
    cutoff : float
        Cut-off frequency, Hz (below half the sample rate).
    order : int
        Filter order.

    Returns
    -------
    ndarray
        Same shape as ``values``; returned unchanged when too short to filter or when the
        cut-off is not below the Nyquist frequency.
    """
    time_array = np.asarray(time, dtype=float)
    value_array = np.asarray(values, dtype=float)
    count = min(time_array.shape[0], value_array.shape[0])
    value_array = value_array[:count]
    if count < 16:
        return value_array
    rate = (count - 1) / float(time_array[count - 1] - time_array[0])
    if not 0.0 < cutoff < 0.5 * rate:
        return value_array
    sections = signal.butter(order, cutoff, fs=rate, output="sos")
    finite = np.all(np.isfinite(value_array.reshape(count, -1)), axis=1)
    last = count if finite.all() else int(np.argmin(finite))
    filtered = value_array.copy()
    if last > 3 * (2 * sections.shape[0] + 1):  # sosfiltfilt's default padding length
        filtered[:last] = signal.sosfiltfilt(sections, value_array[:last], axis=0)
    return filtered


def decimate(
    time: ArrayLike, values: ArrayLike, max_points: int = 1600
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Thin a trace for drawing, keeping each bucket's minimum and maximum (peaks survive).

    Parameters
    ----------
    time : array_like, shape (n,)
    values : array_like, shape (n,) or (n, m)
        One or more series sampled at ``time``.
    max_points : int
        Upper bound on the points kept.

    Returns
    -------
    time, values : ndarray
        The kept samples, in time order; ``values`` keeps its trailing shape. A trace and a
        time axis of different lengths (a run stopped early by divergence beside one that
        ran on) are cut to the shorter of the two first.
    """
    time_array = np.asarray(time, dtype=float)
    value_array = np.asarray(values, dtype=float)
    count = min(time_array.shape[0], value_array.shape[0])
    time_array, value_array = time_array[:count], value_array[:count]
    if count <= max_points:
        return time_array, value_array
    buckets = max(1, max_points // 2)
    edges = np.linspace(0, count, buckets + 1).astype(int)
    flat = value_array.reshape(count, -1)
    keep = {0, count - 1}
    for start, stop in itertools.pairwise(edges):
        if stop <= start:
            continue
        chunk = flat[start:stop]
        keep.update((start + np.argmin(chunk, axis=0)).tolist())
        keep.update((start + np.argmax(chunk, axis=0)).tolist())
    index = np.array(sorted(keep))
    return time_array[index], value_array[index]


def plot_pole_map(
    axes: Axes,
    poles: Sequence[tuple[str, Sequence[complex], str]],
    *,
    marker: str = "x",
    damping_lines: Sequence[float] = (0.3, 0.5, 0.7, 1.0),
) -> None:
    """Draw poles in the s-plane with constant-damping rays.

    Parameters
    ----------
    axes : Axes
    poles : sequence of (label, poles, colour)
        Each entry is drawn as one marker series.
    marker : str
        Marker of the poles.
    damping_lines : sequence of float
        Damping ratios whose rays ζ = cos θ are drawn for reference.
    """
    every = np.array([complex(p) for _, series, _ in poles for p in series])
    reach = max(1.0, float(np.max(np.abs(every)))) * 1.25 if every.size else 1.0
    for damping in damping_lines:
        angle = math.acos(min(max(damping, 0.0), 1.0))
        x, y = -reach * math.cos(angle), reach * math.sin(angle)
        for sign in (1.0, -1.0):
            axes.plot(
                [0, 2 * x],
                [0, 2 * sign * y],
                color="#c3c9d1",
                linewidth=0.6,
                linestyle=(0, (3, 3)),
                zorder=1,
            )
        if 0.0 < damping < 1.0:
            # beyond the outermost pole (at reach / 1.25) and inside the axes
            radius = min(0.9 * reach, 0.8 * reach / max(math.sin(angle), 1e-9))
            axes.annotate(
                f"ζ = {damping:g}",
                (-radius * math.cos(angle), -radius * math.sin(angle)),
                fontsize=6.5,
                color="#8a929c",
                ha="right",
                va="center",
            )
    axes.axvline(0.0, color="#4a4f57", linewidth=0.7)
    axes.axhline(0.0, color="#4a4f57", linewidth=0.5)
    for label, series, colour in poles:
        values = np.array([complex(p) for p in series])
        axes.plot(
            values.real,
            values.imag,
            linestyle="none",
            marker=marker,
            markersize=7,
            markeredgewidth=1.6,
            color=colour,
            label=label,
            zorder=3,
        )
    axes.set_xlim(-reach, reach * 0.15)
    axes.set_ylim(-reach * 0.85, reach * 0.85)
    axes.set_xlabel("Re s  [rad/s]")
    axes.set_ylabel("Im s  [rad/s]")
