"""Per-cell statistics of a campaign: percentiles, worst case, pass rate and replayable seeds.

Reduction rules:

- A metric with ``axis = "all"`` is reduced over roll, pitch and yaw (or the four rotors) to the
  worst value: the largest for a lower-is-better metric, the smallest for one judged against a
  lower limit.
- NaN (a diverged sample, or a settling time that never came) counts as the worst possible
  value, +∞ (−∞ for a lower limit), so it fails its limit and ranks as the worst case.
- Percentiles are numpy's default (linear interpolation between order statistics); where that
  meets two infinities it takes the lower order statistic instead of NaN.
- A sample passes when it did not diverge and every limited metric passes; the pass rate is
  the fraction of the cell's samples that pass.
"""

from __future__ import annotations

import json
import os
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pidob_design.atomic import atomic_write_text
from pidob_design.campaign.spec import (
    ENGINE_METRICS,
    CampaignSpec,
    GridCell,
    MetricSpec,
    format_toml_value,
)
from pidob_design.campaign.steps import StepGroup, group_steps
from pidob_design.design.requirements import passes
from pidob_design.design.schema import AXES
from pidob_design.display import format_number, html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.serialisation import Serialisable, finite_or_none
from pidob_design.sim.step_choice import describe_step

__all__ = [
    "CampaignResult",
    "MetricSummary",
    "RunStatistics",
    "SampleRecord",
    "aggregate_campaign",
    "replay_command",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RunStatistics(Serialisable):
    """How a campaign run went (not part of the results: it varies between runs).

    Attributes
    ----------
    executor : str
        "local", "processes" or "dask".
    workers : int
        Worker processes (1 for local).
    chunks, chunks_run, chunks_reused : int
        All chunks; those run now; those reused from the store by ``--resume``.
    wall_time : float
        Wall time of the chunks run now, s.
    sample_seconds_run : float
        Closed-loop seconds simulated now (samples × duration), s.
    """

    executor: str
    workers: int
    chunks: int
    chunks_run: int
    chunks_reused: int
    wall_time: float
    sample_seconds_run: float

    json_properties = ("throughput",)

    @property
    def throughput(self) -> float | None:
        """Closed-loop sample-seconds per wall-second (``None`` when nothing ran)."""
        if self.chunks_run == 0 or self.wall_time <= 0:
            return None
        return self.sample_seconds_run / self.wall_time


@dataclass(frozen=True)
class SampleRecord(Serialisable):
    """One sample's random inputs and how to replay it with ``pidob simulate``.

    Attributes
    ----------
    cell, sample : int
        Grid cell and sample index within it.
    epsilon : tuple of three floats
        Inertia mismatch ε (dimensionless).
    noise_seed : int
        Seed of its sensor noise (``--noise-seed``, or ``simulation.seed``).
    disturbance_scale, disturbance_bias : tuple of three floats or None
        Its disturbance dispersion, when the campaign draws one.
    value : float or None
        The metric value (``None`` for a diverged or unsettled run).
    replay : str
        A ``pidob simulate`` command line for this run.
    replay_exact : bool
        Whether the command reproduces every random factor (ε, noise seed and disturbance
        scale and bias; always true since ``pidob simulate`` takes the disturbance flags).
    """

    cell: int
    sample: int
    epsilon: tuple[float, float, float]
    noise_seed: int
    disturbance_scale: tuple[float, float, float] | None
    disturbance_bias: tuple[float, float, float] | None
    value: float | None
    replay: str
    replay_exact: bool


@dataclass(frozen=True)
class MetricSummary:
    """The per-cell statistics of one metric.

    Attributes
    ----------
    metric : MetricSpec
    values : ndarray, shape (cells, samples)
        The reduced per-sample values, NaN replaced by the worst infinity.
    limit : ndarray, shape (cells,)
        The limit in force per cell (NaN where the metric is only collected).
    percentiles : ndarray, shape (cells, len(spec.percentiles))
    worst : ndarray, shape (cells,)
        Largest value (smallest for a lower limit).
    worst_sample : ndarray of int, shape (cells,)
        Sample index of the worst value (the first one on ties).
    pass_rate : ndarray, shape (cells,) or None
        Fraction of samples within the limit; ``None`` without a limit.
    worst_records : tuple of SampleRecord
        The worst sample of every cell, replayable.
    """

    metric: MetricSpec
    values: Array = field(repr=False)
    limit: Array
    percentiles: Array
    worst: Array
    worst_sample: NDArray[np.int64]
    pass_rate: Array | None
    worst_records: tuple[SampleRecord, ...] = field(repr=False)

    def to_dict(self, percentiles: tuple[float, ...]) -> dict[str, Any]:
        """JSON-ready summary, one entry per cell."""
        cells = []
        for cell in range(self.worst.size):
            cells.append(
                {
                    "limit": finite_or_none(self.limit[cell]),
                    "percentiles": {
                        f"p{item:g}": finite_or_none(value)
                        for item, value in zip(percentiles, self.percentiles[cell], strict=True)
                    },
                    "worst": finite_or_none(self.worst[cell]),
                    "worst_sample": int(self.worst_sample[cell]),
                    "pass_rate": None if self.pass_rate is None else float(self.pass_rate[cell]),
                    "worst_record": self.worst_records[cell].to_dict(),
                }
            )
        return {
            "column": self.metric.column,
            "label": self.metric.title,
            "lower_is_better": self.metric.lower_is_better,
            "requirement": self.metric.requirement,
            "cells": cells,
        }


def replay_command(
    spec: CampaignSpec,
    overrides: tuple[str, ...],
    epsilon: Any,
    noise_seed: int,
    disturbance_scale: Any | None = None,
    disturbance_bias: Any | None = None,
    step: float | None = None,
) -> str:
    """The ``pidob simulate`` command that reruns one campaign sample.

    The cell's overrides go in as ``--set``, ε as ``--epsilon``, a dispersed disturbance as
    ``--disturbance-scale`` (dimensionless) and ``--disturbance-bias`` (rad/s²), all as
    shortest round-trip floats so the rerun sees the same numbers bit for bit, and the noise
    seed as ``--noise-seed``. A ``step`` (s, the step the cell's automatic search chose) goes
    in as ``--set simulation.step=…`` in place of the cell's own ``simulation.step``, so the
    rerun integrates at it whatever a later search would choose.
    """
    reference = spec.design_reference
    path = Path(reference)
    if path.is_absolute():
        relative = os.path.relpath(path)
        reference = relative if not relative.startswith("..") else str(path)
    arguments = ["pidob", "simulate", reference]
    for item in overrides:
        if step is None or item.partition("=")[0].strip() != "simulation.step":
            arguments += ["--set", item]
    if step is not None:
        arguments += ["--set", f"simulation.step={float(step)!r}"]
    arguments += ["--epsilon", *(repr(float(value)) for value in epsilon)]
    for flag, values in (
        ("--disturbance-scale", disturbance_scale),
        ("--disturbance-bias", disturbance_bias),
    ):
        if values is not None:
            arguments += [flag, *(repr(float(value)) for value in values)]
    arguments += ["--noise-seed", str(int(noise_seed))]
    if spec.controller != "composite":
        arguments += ["--controller", spec.controller]
    return shlex.join(arguments)


def _searched_step(steps: Sequence[Mapping[str, Any]] | None, cell: int) -> float | None:
    """The step the automatic search chose for ``cell``; None when given or not recorded."""
    if steps is None or steps[cell].get("source") != "auto":
        return None
    return float(steps[cell]["step"])


def _reduced_values(metric: MetricSpec, columns: Mapping[str, NDArray]) -> Array:
    prefix = f"{metric.name}."
    if metric.axis != "all":
        names = [prefix + metric.axis]
    elif ENGINE_METRICS[metric.name]:
        names = [prefix + axis for axis in AXES]
    else:
        names = sorted(name for name in columns if name.startswith(prefix))
    missing = [name for name in names if name not in columns] or ([] if names else [metric.name])
    if missing:
        raise UsageError(
            f"metric {metric.name!r} is not available from these runs "
            "(rotor metrics need vehicle.mass and vehicle.rotor; improvement needs a baseline)"
        )
    stacked = np.stack([np.asarray(columns[name], dtype=float) for name in names], axis=-1)
    worst = np.inf if metric.lower_is_better else -np.inf
    stacked = np.where(np.isnan(stacked), worst, stacked)
    return stacked.max(axis=-1) if metric.lower_is_better else stacked.min(axis=-1)


def _percentiles(values: Array, percentiles: tuple[float, ...]) -> Array:
    with np.errstate(invalid="ignore"):
        linear = np.percentile(values, percentiles, axis=1).T
    if np.isnan(linear).any():
        lower = np.percentile(values, percentiles, axis=1, method="lower").T
        linear = np.where(np.isnan(linear), lower, linear)
    return linear


def _triple(columns: Mapping[str, NDArray], prefix: str, row: int) -> tuple | None:
    names = [f"{prefix}.{axis}" for axis in AXES]
    if names[0] not in columns:
        return None
    return tuple(float(columns[name][row]) for name in names)


@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign, aggregated per grid cell.

    Attributes
    ----------
    spec : CampaignSpec
    fingerprint : str
    cell_overrides : tuple of tuple of str
        The overrides defining each cell.
    columns : dict of str to ndarray
        Every sample's inputs and raw metrics, ordered by (cell, sample).
    metrics : tuple of MetricSummary
        In the order of the campaign's ``[[metrics]]``; the first is the primary metric.
    pass_rate : ndarray, shape (cells,)
        Fraction of samples that passed every limit and did not diverge.
    diverged : ndarray of int, shape (cells,)
        Diverged samples per cell.
    statistics : RunStatistics
    steps : tuple of dict or None
        Each cell's integration step and what set it
        (:func:`~pidob_design.campaign.steps.step_record`), by cell index; ``None`` when the
        result was aggregated from columns without a plan.
    """

    spec: CampaignSpec
    fingerprint: str
    cell_overrides: tuple[tuple[str, ...], ...]
    columns: dict[str, NDArray] = field(repr=False)
    metrics: tuple[MetricSummary, ...]
    pass_rate: Array
    diverged: NDArray[np.int64]
    statistics: RunStatistics = field(compare=False)
    steps: tuple[dict[str, Any], ...] | None = None

    @property
    def primary(self) -> MetricSummary:
        """The first metric of the campaign."""
        return self.metrics[0]

    def grid(self, values: NDArray) -> NDArray:
        """Reshape per-cell values (cells, ...) to the grid (n₁, n₂, ..., ...)."""
        values = np.asarray(values)
        return values.reshape(self.spec.shape + values.shape[1:])

    def cell_values(self, cell: int) -> dict[str, Any]:
        """The axis values of a cell, by design key."""
        position = np.unravel_index(cell, self.spec.shape)
        return {
            axis.key: axis.values[int(at)]
            for axis, at in zip(self.spec.axes, position, strict=True)
        }

    def step_groups(self) -> tuple[StepGroup, ...]:
        """The cells grouped by the step they ran at (:func:`group_steps`); empty when no step
        was recorded."""
        return group_steps(self.steps or ())

    def best_cells(self, count: int | None = None) -> tuple[int, ...]:
        """Cells ranked by pass rate (high first), then by the primary metric's worst case."""
        primary = self.primary
        worst = primary.worst if primary.metric.lower_is_better else -primary.worst
        order = np.lexsort((np.arange(self.pass_rate.size), worst, -self.pass_rate))
        return tuple(int(item) for item in order[: count or self.spec.best_cells])

    def to_dict(self) -> dict[str, Any]:
        """Every aggregate number, JSON-ready (no NaN or infinity)."""
        best = self.best_cells()
        return {
            "campaign": self.spec.to_dict(),
            "fingerprint": self.fingerprint,
            "shape": list(self.spec.shape),
            "samples_per_cell": self.spec.random.samples,
            "cells": [
                {
                    "index": cell,
                    "values": self.cell_values(cell),
                    "overrides": list(self.cell_overrides[cell]),
                    "pass_rate": float(self.pass_rate[cell]),
                    "diverged": int(self.diverged[cell]),
                    "step": None if self.steps is None else dict(self.steps[cell]),
                }
                for cell in range(self.pass_rate.size)
            ],
            "metrics": [summary.to_dict(self.spec.percentiles) for summary in self.metrics],
            "best_cells": list(best),
            "statistics": self.statistics.to_dict(),
        }

    def write_json(self, path: str | Path) -> Path:
        """Write :meth:`to_dict` atomically as ``path``."""
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False, ensure_ascii=False)
        return atomic_write_text(path, text + "\n")

    def _repr_html_(self) -> str:
        primary = self.primary
        rows = []
        for cell in self.best_cells():
            values = ", ".join(
                f"{key} = {format_toml_value(value)}"
                for key, value in self.cell_values(cell).items()
            )
            worst = finite_or_none(primary.worst[cell])
            rate = format_number(100.0 * float(self.pass_rate[cell]), 3)
            step = "not recorded" if self.steps is None else describe_step(self.steps[cell])
            worst_text = "diverged" if worst is None else worst
            rows.append([str(cell), values, f"{rate} %", worst_text, step])
        title = (
            f"Campaign {self.spec.name}: {self.pass_rate.size} cells × "
            f"{self.spec.random.samples} samples"
        )
        columns = ("cell", "values", "pass rate", f"worst {primary.metric.title}", "step")
        return html_block(title, html_table(columns, rows))


def aggregate_campaign(
    spec: CampaignSpec,
    cells: tuple[GridCell, ...],
    fingerprint: str,
    columns: Mapping[str, NDArray],
    statistics: RunStatistics,
    *,
    steps: Sequence[Mapping[str, Any]] | None = None,
) -> CampaignResult:
    """Compute every cell's statistics from the stored per-sample columns.

    Parameters
    ----------
    spec : CampaignSpec
    cells : tuple of GridCell
    fingerprint : str
    columns : mapping of str to ndarray
        The chunks' columns concatenated in chunk order (cell by cell, samples ascending).
    statistics : RunStatistics
    steps : sequence of mapping, optional
        Each cell's recorded integration step (the plan's, which every chunk's metadata
        repeats), one per cell.
    """
    count, samples = len(cells), spec.random.samples
    if steps is not None and len(steps) != count:
        raise ValueError(f"steps: {len(steps)} entries for {count} cells")
    expected_cells = np.repeat(np.arange(count), samples)
    expected_samples = np.tile(np.arange(samples), count)
    if not (
        np.array_equal(columns["cell"], expected_cells)
        and np.array_equal(columns["sample"], expected_samples)
    ):
        raise UsageError("the stored chunks do not cover every (cell, sample) exactly once")
    diverged = np.asarray(columns["diverged"], dtype=bool).reshape(count, samples)
    passed = ~diverged
    summaries = []
    for metric in spec.metrics:
        values = _reduced_values(metric, columns).reshape(count, samples)
        limits = np.array(
            [np.nan if (value := metric.limit(cell.design)) is None else value for cell in cells]
        )
        pass_rate = None
        if np.isfinite(limits).any():
            direction = "max" if metric.lower_is_better else "min"
            with np.errstate(invalid="ignore"):
                within = passes(values, limits[:, None], direction)
            within |= np.isnan(limits)[:, None]
            within &= ~diverged
            passed &= within
            pass_rate = within.mean(axis=1)
        worst_sample = (
            values.argmax(axis=1) if metric.lower_is_better else values.argmin(axis=1)
        ).astype(np.int64)
        worst = values[np.arange(count), worst_sample]
        records = []
        for cell, sample in enumerate(worst_sample):
            row = cell * samples + int(sample)
            epsilon = _triple(columns, "epsilon", row)
            seed = int(columns["noise_seed"][row])
            scale = _triple(columns, "disturbance_scale", row)
            bias = _triple(columns, "disturbance_bias", row)
            records.append(
                SampleRecord(
                    cell=cell,
                    sample=int(sample),
                    epsilon=epsilon,
                    noise_seed=seed,
                    disturbance_scale=scale,
                    disturbance_bias=bias,
                    value=finite_or_none(worst[cell]),
                    replay=replay_command(
                        spec,
                        cells[cell].overrides,
                        epsilon,
                        seed,
                        scale,
                        bias,
                        _searched_step(steps, cell),
                    ),
                    replay_exact=True,
                )
            )
        summaries.append(
            MetricSummary(
                metric=metric,
                values=values,
                limit=limits,
                percentiles=_percentiles(values, spec.percentiles),
                worst=worst,
                worst_sample=worst_sample,
                pass_rate=pass_rate,
                worst_records=tuple(records),
            )
        )
    return CampaignResult(
        spec=spec,
        fingerprint=fingerprint,
        cell_overrides=tuple(cell.overrides for cell in cells),
        columns={name: np.asarray(value) for name, value in columns.items()},
        metrics=tuple(summaries),
        pass_rate=passed.mean(axis=1),
        diverged=diverged.sum(axis=1).astype(np.int64),
        statistics=statistics,
        steps=None if steps is None else tuple(dict(step) for step in steps),
    )
