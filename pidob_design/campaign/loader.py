"""Campaign files: TOML in, a validated frozen :class:`CampaignSpec` out.

A campaign names a base design, the grid of design keys to vary, the random factors drawn for
every sample of every grid cell, and the metrics to collect with the limit each is judged
against. Every refusal is a :class:`~pidob_design.errors.DesignError` naming the dotted key
path, the value, and the file and line, exactly like a design-file error.

Example
-------
.. code-block:: toml

    name = "robustness"
    design = "paper"                       # preset name, or a path relative to this file
    overrides = ["simulation.duration=6"]  # --set overrides applied to every cell

    [[axes]]
    key = "observer.k1"                    # any dotted design key
    start = 5.0
    stop = 20.0
    count = 10
    spacing = "linear"                     # or "log"; or give values = [...] instead

    [random]
    samples = 100                          # Monte Carlo samples per cell
    seed = 20240611                        # root of numpy.random.SeedSequence
    chunk_size = 100                       # samples per chunk (unit of work and of storage)
    epsilon = [-0.2, 0.2]                  # ε_i ~ U(low, high), per axis

    [[metrics]]
    name = "max_error_after_transient"     # an engine metric
    axis = "all"                           # largest over roll, pitch, yaw (or one axis)
    requirement = "max_attitude_error"     # limit read from the design; or upper/lower = ...
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pidob_design.campaign.spec import (
    ENGINE_METRICS,
    METRIC_AXES,
    REQUIREMENT_NAMES,
    SPACINGS,
    STREAM_MODES,
    CampaignSpec,
    GridAxis,
    MetricSpec,
    RandomFactors,
)
from pidob_design.design.limits import (
    MAX_CAMPAIGN_CELLS,
    MAX_CAMPAIGN_SAMPLES,
    MAX_SEED,
    check_campaign_size,
)
from pidob_design.design.loader import apply_override
from pidob_design.design.tables import (
    TableReader,
    describe_value,
    locate_error,
    read_file,
    read_toml,
)
from pidob_design.errors import DesignError
from pidob_design.sim.controllers import COMPENSATIONS

__all__ = ["campaign_from_dict", "load_campaign"]


def _axis(table: TableReader) -> GridAxis:
    key = table.text("key")
    if not key:
        raise DesignError(table.key("key"), "required but missing or empty")
    try:
        apply_override({}, f"{key}=0")
    except DesignError:
        raise DesignError(table.key("key"), f'"{key}" is not a dotted key path') from None
    label = table.text("label")
    if table.has("values"):
        values = table.raw("values")
        if not isinstance(values, list) or not values:
            raise DesignError(
                table.key("values"), f"expected a non-empty array, got {describe_value(values)}"
            )
        for name in ("start", "stop", "count", "spacing"):
            if table.has(name):
                raise DesignError(table.key(name), "give either values or start/stop/count")
        table.finish()
        return GridAxis(key=key, values=tuple(values), label=label)
    start = table.number("start", required=True)
    stop = table.number("stop", required=True)
    count = table.integer("count", 0, minimum=1, maximum=MAX_CAMPAIGN_CELLS)
    if not table.has("count"):
        raise DesignError(table.key("count"), "required but missing")
    spacing = table.choice("spacing", "linear", SPACINGS)
    table.finish()
    if spacing == "log":
        if start <= 0 or stop <= 0:
            raise DesignError(table.key("start"), "log spacing needs positive start and stop")
        points = np.geomspace(start, stop, count)
    else:
        points = np.linspace(start, stop, count)
    return GridAxis(key=key, values=tuple(float(item) for item in points), label=label)


def _random(table: TableReader) -> RandomFactors:
    samples = table.integer("samples", 100, minimum=1, maximum=MAX_CAMPAIGN_SAMPLES)
    chunk_size = table.integer("chunk_size", min(samples, 100), minimum=1)
    epsilon = table.interval("epsilon", None) if table.has("epsilon") else None
    if epsilon is not None and epsilon[0] <= -1.0:
        raise DesignError(table.key("epsilon"), "ε ≤ −1 makes the observer inertia non-positive")
    scale = table.interval("disturbance_scale", None) if table.has("disturbance_scale") else None
    bias = table.interval("disturbance_bias", None) if table.has("disturbance_bias") else None
    factors = RandomFactors(
        samples=samples,
        seed=table.integer("seed", 0, maximum=MAX_SEED),
        chunk_size=min(chunk_size, samples),
        streams=table.choice("streams", "common", STREAM_MODES),
        epsilon=epsilon,
        disturbance_scale=scale,
        disturbance_bias=bias,
    )
    table.finish()
    return factors


def _metric(table: TableReader, known: Mapping[str, bool]) -> MetricSpec:
    name = table.text("name")
    if name not in known:
        allowed = ", ".join(f'"{item}"' for item in known)
        raise DesignError(
            table.key("name"), f"expected one of {allowed}, got {describe_value(name)}"
        )
    requirement = table.raw("requirement")
    if requirement is not None and requirement not in REQUIREMENT_NAMES:
        raise DesignError(
            table.key("requirement"), f"unknown requirement {describe_value(requirement)}"
        )
    metric = MetricSpec(
        name=name,
        axis=table.choice("axis", "all", METRIC_AXES),
        upper=table.number("upper"),
        lower=table.number("lower"),
        requirement=requirement,
        label=table.text("label"),
    )
    if metric.axis != "all" and not known[name]:
        raise DesignError(table.key("axis"), f'"{name}" is per rotor: only "all" applies')
    given = [item for item in ("upper", "lower", "requirement") if table.has(item)]
    if len(given) > 1:
        raise DesignError(table.key(given[1]), "give only one of upper, lower, requirement")
    table.finish()
    return metric


def campaign_from_dict(
    data: dict[str, Any],
    *,
    origin: str = "<data>",
    text: str = "",
    folder: Path | None = None,
) -> CampaignSpec:
    """Validate plain data (a parsed campaign TOML document) and build a :class:`CampaignSpec`.

    Parameters
    ----------
    data : dict
        The parsed document.
    origin, text : str
        File path and text, for error locations and provenance.
    folder : Path, optional
        Folder that a relative design path is resolved against.
    """
    root = TableReader(data, "")
    name = root.text("name")
    if not name.strip():
        raise DesignError("name", "required but missing or empty")
    reference = root.text("design", "paper")
    if reference.endswith(".toml") or "/" in reference:
        path = Path(reference)
        if not path.is_absolute() and folder is not None:
            path = folder / path
        reference = str(path)
    overrides = root.raw("overrides", [])
    if not isinstance(overrides, list) or not all(isinstance(item, str) for item in overrides):
        raise DesignError(
            "overrides", f"expected an array of strings, got {describe_value(overrides)}"
        )
    raw_axes = root.raw("axes")
    if not isinstance(raw_axes, list) or not raw_axes:
        raise DesignError("axes", "expected a non-empty array of tables ([[axes]])")
    if len(raw_axes) > 3:
        raise DesignError("axes", f"at most three axes, got {len(raw_axes)}")
    axes = tuple(_axis(TableReader(item, f"axes[{index}]")) for index, item in enumerate(raw_axes))
    keys = [axis.key for axis in axes]
    for index, key in enumerate(keys):
        if key in keys[:index]:
            raise DesignError(f"axes[{index}].key", f'"{key}" is already an axis')
    raw_metrics = root.raw("metrics")
    if not isinstance(raw_metrics, list) or not raw_metrics:
        raise DesignError("metrics", "expected a non-empty array of tables ([[metrics]])")
    metrics = tuple(
        _metric(TableReader(item, f"metrics[{index}]"), ENGINE_METRICS)
        for index, item in enumerate(raw_metrics)
    )
    columns = [metric.column for metric in metrics]
    for index, column in enumerate(columns):
        if column in columns[:index]:
            raise DesignError(f"metrics[{index}]", f'"{column}" is already collected')
    report = root.table("report")
    percentiles = report.raw("percentiles", [5.0, 50.0, 95.0])
    if (
        not isinstance(percentiles, list)
        or not percentiles
        or not all(
            isinstance(item, int | float) and not isinstance(item, bool) and 0 <= item <= 100
            for item in percentiles
        )
    ):
        raise DesignError(
            report.key("percentiles"),
            f"expected an array of numbers in [0, 100], got {describe_value(percentiles)}",
        )
    percentiles = [float(item) for item in percentiles]
    best = report.integer("best_cells", 5, minimum=1)
    report.finish()
    spec = CampaignSpec(
        name=name,
        description=root.text("description"),
        controller=root.choice("controller", "composite", COMPENSATIONS),
        design_reference=reference,
        overrides=tuple(overrides),
        axes=axes,
        random=_random(root.table("random")),
        metrics=metrics,
        percentiles=tuple(percentiles),
        best_cells=best,
        origin=origin,
        text=text,
    )
    check_campaign_size(spec.cell_count, spec.random.samples, spec.random.chunk_size)
    root.finish()
    return spec


def load_campaign(path: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> CampaignSpec:
    """Read and validate a campaign file, applying ``key=value`` overrides to it.

    Parameters
    ----------
    path : str or Path
        The campaign TOML file.
    overrides : sequence of str
        Dotted-key overrides of campaign entries, e.g. ``"random.samples=10"``.

    Raises
    ------
    DesignError
        Naming the key, the value, the file and the line.
    """
    origin = str(path)
    text = read_file(path, "campaign")
    data = read_toml(text, origin)
    for override in overrides:
        data = apply_override(data, override)
    try:
        return campaign_from_dict(
            data,
            origin=origin,
            text=text,
            folder=Path(path).resolve().parent,
        )
    except DesignError as error:
        if overrides and any(item.split("=", 1)[0].strip() == error.key for item in overrides):
            raise error.located(f"--set {error.key}", None) from None
        raise locate_error(error, text, origin) from None
