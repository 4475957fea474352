"""The campaign schema: frozen dataclasses for a grid, its random factors and metrics.

A campaign names a base design, the grid of design keys to vary, the random factors drawn for
every sample of every grid cell, and the metrics to collect with the limit each is judged
against. :mod:`pidob_design.campaign.loader` reads campaign files into these classes.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pidob_design import __version__
from pidob_design.design import Design, load_design
from pidob_design.design.requirements import REQUIREMENTS
from pidob_design.design.schema import AXES, Requirements
from pidob_design.design.tables import locate_error
from pidob_design.errors import DesignError
from pidob_design.serialisation import to_jsonable
from pidob_design.sim.metrics import Metrics

__all__ = [
    "BASELINE_METRICS",
    "ENGINE_METRICS",
    "METRIC_AXES",
    "REQUIREMENT_NAMES",
    "STREAM_MODES",
    "CampaignSpec",
    "GridAxis",
    "GridCell",
    "MetricSpec",
    "RandomFactors",
    "format_toml_value",
]

STREAM_MODES: tuple[str, ...] = ("common", "independent")
METRIC_AXES: tuple[str, ...] = ("all", *AXES)
SPACINGS: tuple[str, ...] = ("linear", "log")
REQUIREMENT_NAMES = tuple(Requirements.__dataclass_fields__)
ROTOR_METRICS: tuple[str, ...] = ("peak_rotor_speed", "time_saturated")
BASELINE_METRICS: tuple[str, ...] = ("improvement", "baseline_max_error_after_transient")
ENGINE_METRICS: dict[str, bool] = {
    **{name: True for name in Metrics.PER_AXIS},
    **{name: False for name in ROTOR_METRICS},
}
"""Metric names of the simulation engine, mapped to whether they are per body axis (else per
rotor); see :mod:`pidob_design.sim.metrics` for their definitions and units."""


def format_toml_value(value: Any) -> str:
    """Write ``value`` as TOML value text that :func:`apply_override` reads back exactly.

    Floats use ``repr`` (shortest round-trip form), so ``--set key=<text>`` reproduces the
    value bit for bit.

    Examples
    --------
    >>> format_toml_value([0.1, -2.5e-07, 3])
    '[0.1, -2.5e-07, 3]'
    >>> format_toml_value("high-gain")
    '"high-gain"'
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        number = float(value)
        if math.isnan(number):
            return "nan"
        if math.isinf(number):
            return "inf" if number > 0 else "-inf"
        return repr(number)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_toml_value(item) for item in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(
            f"{json.dumps(str(k))} = {format_toml_value(v)}" for k, v in value.items()
        )
        return "{" + items + "}"
    raise TypeError(f"cannot write {type(value).__name__} as a TOML value")


@dataclass(frozen=True)
class GridAxis:
    """One axis of the campaign grid: a dotted design key and the values it takes.

    Attributes
    ----------
    key : str
        Dotted design key such as ``"observer.k1"`` or ``"observer.scaling.law"``; each value
        is applied as ``--set key=value``.
    values : tuple
        The values in grid order (numbers, strings, arrays or tables, as TOML allows).
    label : str
        Axis title for the report; defaults to the key.
    """

    key: str
    values: tuple[Any, ...]
    label: str = ""

    @property
    def title(self) -> str:
        """The label, or the key when no label was given."""
        return self.label or self.key


@dataclass(frozen=True)
class RandomFactors:
    """The random factors drawn for each Monte Carlo sample, and how the work is cut up.

    Attributes
    ----------
    samples : int
        Monte Carlo samples per grid cell.
    seed : int
        Entropy of the root :class:`numpy.random.SeedSequence`.
    chunk_size : int
        Samples per chunk: the unit of scheduling, storage and resumption. Results do not
        depend on it.
    streams : {"common", "independent"}
        ``common``: sample j draws the same ε and noise seed in every cell (common random
        numbers, so cells differ only by design); ``independent``: every (cell, sample) pair
        has its own stream.
    epsilon : tuple of two floats or None
        Interval of each mismatch component ε_i ~ U(low, high), dimensionless
        (Ĵ = J(I + diag ε), paper eq. 16); ``None`` takes the design's ``mismatch.interval``.
    disturbance_scale : tuple of two floats or None
        Interval of a per-axis factor s_i ~ U(low, high) on the disturbance,
        d_sample = s ⊙ d + b (dimensionless); ``None``: no dispersion.
    disturbance_bias : tuple of two floats or None
        Interval of a per-axis bias b_i ~ U(low, high) added to it, rad/s²; ``None``: none.
    """

    samples: int
    seed: int
    chunk_size: int
    streams: str = "common"
    epsilon: tuple[float, float] | None = None
    disturbance_scale: tuple[float, float] | None = None
    disturbance_bias: tuple[float, float] | None = None


@dataclass(frozen=True)
class MetricSpec:
    """A metric to collect, and the limit it is judged against.

    Attributes
    ----------
    name : str
        Engine metric name, for example ``"max_error_after_transient"`` (rad).
    axis : {"all", "roll", "pitch", "yaw"}
        For a per-axis metric: one axis, or ``all``, the worst over the three axes.
    upper, lower : float or None
        Pass when value ≤ upper, or when value ≥ lower, in the metric's units.
    requirement : str or None
        Name of a design requirement (``[requirements]``) that supplies the limit instead;
        ``max_*`` requirements are upper limits and ``min_*`` lower ones.
    label : str
        Title for the report.
    """

    name: str
    axis: str = "all"
    upper: float | None = None
    lower: float | None = None
    requirement: str | None = None
    label: str = ""

    @property
    def column(self) -> str:
        """Identifier of this metric in results: ``name`` or ``name.axis``."""
        return self.name if self.axis == "all" else f"{self.name}.{self.axis}"

    @property
    def title(self) -> str:
        """The label, or the column name when no label was given."""
        return self.label or self.column

    @property
    def lower_is_better(self) -> bool:
        """Whether the worst sample is the largest value (true unless a lower limit is set)."""
        if self.lower is not None:
            return False
        if self.requirement is None:
            return True
        return REQUIREMENTS[self.requirement].direction != "min"

    def limit(self, design: Design) -> float | None:
        """The limit in force for ``design``, or ``None`` when the metric is only collected."""
        if self.requirement is not None:
            return getattr(design.requirements, self.requirement)
        return self.upper if self.upper is not None else self.lower


@dataclass(frozen=True)
class GridCell:
    """One cell of the grid: its index, the overrides that define it and its design.

    Attributes
    ----------
    index : int
        Flat index, C order over the axes (the first axis varies slowest).
    position : tuple of int
        Index along each axis.
    overrides : tuple of str
        The campaign's base overrides followed by this cell's ``key=value`` overrides.
    design : Design
        The validated design of the cell.
    """

    index: int
    position: tuple[int, ...]
    overrides: tuple[str, ...]
    design: Design = field(compare=False, repr=False)


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign: base design, grid, random factors, metrics and report options.

    Attributes
    ----------
    name : str
        Campaign name (used for the output folder and the report title).
    description : str
        Free text for the report.
    design_reference : str
        Preset name, or the design file path resolved against the campaign file's folder.
    overrides : tuple of str
        ``--set`` overrides applied to the base design before each cell's own.
    axes : tuple of GridAxis
        The grid, one to three axes; the grid is their Cartesian product.
    random : RandomFactors
        Sample counts, seeds and chunking.
    controller : {"composite", "none", "ideal"}
        Compensation simulated: the observer estimate (eqs. 11–13), none, or the true d.
    metrics : tuple of MetricSpec
        The metrics; a sample passes when every limited metric passes and it did not diverge.
    percentiles : tuple of float
        Percentiles reported per cell, in percent.
    best_cells : int
        How many best cells the report lists.
    origin : str
        The campaign file path (or ``"<data>"``).
    text : str
        The campaign file as given.
    """

    name: str
    design_reference: str
    axes: tuple[GridAxis, ...]
    random: RandomFactors
    metrics: tuple[MetricSpec, ...]
    description: str = ""
    controller: str = "composite"
    overrides: tuple[str, ...] = ()
    percentiles: tuple[float, ...] = (5.0, 50.0, 95.0)
    best_cells: int = 5
    origin: str = "<data>"
    text: str = field(default="", repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of values along each axis."""
        return tuple(len(axis.values) for axis in self.axes)

    @property
    def cell_count(self) -> int:
        """Number of grid cells."""
        return math.prod(self.shape)

    @property
    def slug(self) -> str:
        """File-system-safe form of the name."""
        safe = "".join(ch if ch.isalnum() or ch in "._-" else "-" for ch in self.name)
        return safe.strip("-.") or "campaign"

    def cell_overrides(self, index: int) -> tuple[str, ...]:
        """The ``key=value`` overrides of cell ``index`` (base overrides first)."""
        position = np.unravel_index(index, self.shape)
        own = (
            f"{axis.key}={format_toml_value(axis.values[int(at)])}"
            for axis, at in zip(self.axes, position, strict=True)
        )
        return (*self.overrides, *own)

    def cells(self) -> tuple[GridCell, ...]:
        """Build and validate every cell's design.

        Raises
        ------
        DesignError
            If a cell's design is refused; the error names the grid axis and value.
        """
        cells = []
        for index, position in enumerate(itertools.product(*(range(n) for n in self.shape))):
            overrides = self.cell_overrides(index)
            try:
                design = load_design(self.design_reference, overrides)
            except DesignError as error:
                raise self.cell_error(error, position) from None
            cells.append(GridCell(index, tuple(position), overrides, design))
        for number, metric in enumerate(self.metrics):
            if metric.requirement is not None and metric.limit(cells[0].design) is None:
                raise DesignError(
                    f"metrics[{number}].requirement",
                    f'"{metric.requirement}" is not set in the design\'s [requirements]',
                    self.origin,
                    _line_of(self.text, f"metrics[{number}].requirement"),
                )
        return tuple(cells)

    def cell_error(self, error: DesignError, position: tuple[int, ...]) -> DesignError:
        """``error`` of the cell at ``position`` in campaign terms: the grid axis and value
        whose key it names, else the base design, located in the campaign file."""
        for number, (axis, at) in enumerate(zip(self.axes, position, strict=True)):
            if error.key == axis.key or error.key.startswith(axis.key + "."):
                value = format_toml_value(axis.values[at])
                return DesignError(
                    f"axes[{number}].values",
                    f"{axis.key} = {value} gives a refused design: {error.message}",
                    self.origin,
                    _line_of(self.text, f"axes[{number}]"),
                )
        return DesignError(
            "design",
            f"the base design is refused: {error}",
            self.origin,
            _line_of(self.text, "design"),
        )

    def fingerprint(self, cells: tuple[GridCell, ...], extra: dict[str, Any] | None = None) -> str:
        """SHA-256 of everything that decides a chunk's contents (for ``--resume``).

        It covers the package version, each cell's resolved design, the random factors and
        the chunking, but not the metrics, limits or report options, which only affect the
        aggregation. ``extra`` adds engine options that change the chunks (for example whether
        a baseline runs). ``format`` is the version of the sampling and divergence rules
        (2: the one Monte Carlo sampler and the physical divergence rule), so chunks drawn or
        judged by an earlier rule are never reused.
        """
        data = {
            "format": 2,
            "version": __version__,
            "controller": self.controller,
            "extra": extra or {},
            "designs": [cell.design.to_dict() for cell in cells],
            "random": {
                "samples": self.random.samples,
                "seed": self.random.seed,
                "chunk_size": self.random.chunk_size,
                "streams": self.random.streams,
                "epsilon": [list(self.epsilon_interval(cell.design)) for cell in cells],
                "disturbance_scale": self.random.disturbance_scale,
                "disturbance_bias": self.random.disturbance_bias,
            },
        }
        text = json.dumps(data, sort_keys=True, allow_nan=True, default=str)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def epsilon_interval(self, design: Design) -> tuple[float, float]:
        """The ε interval in force: the campaign's, else the design's ``mismatch.interval``."""
        return self.random.epsilon or design.mismatch.interval

    def to_dict(self) -> dict[str, Any]:
        """The campaign as plain JSON-safe data."""
        return {
            "name": self.name,
            "description": self.description,
            "design": self.design_reference,
            "overrides": list(self.overrides),
            "controller": self.controller,
            "axes": [
                {"key": axis.key, "label": axis.title, "values": list(axis.values)}
                for axis in self.axes
            ],
            "random": {
                "samples": self.random.samples,
                "seed": self.random.seed,
                "chunk_size": self.random.chunk_size,
                "streams": self.random.streams,
                "epsilon": to_jsonable(self.random.epsilon),
                "disturbance_scale": to_jsonable(self.random.disturbance_scale),
                "disturbance_bias": to_jsonable(self.random.disturbance_bias),
            },
            "metrics": [
                {
                    "name": metric.name,
                    "axis": metric.axis,
                    "column": metric.column,
                    "label": metric.title,
                    "upper": metric.upper,
                    "lower": metric.lower,
                    "requirement": metric.requirement,
                }
                for metric in self.metrics
            ],
            "percentiles": list(self.percentiles),
            "best_cells": self.best_cells,
            "origin": self.origin,
        }


def _line_of(text: str, key: str) -> int | None:
    located = locate_error(DesignError(key, ""), text, "")
    return located.line
