"""Running a campaign: plan the chunks, run them on an executor, store each, aggregate.

A *chunk* is samples ``start … stop − 1`` of one grid cell, run as one batched call of
:func:`pidob_design.sim.simulate_batch` (vectorised over its samples). A chunk task carries the
cell's resolved design as plain data, so a worker on another machine needs the package but
not the campaign or design files. The plan resolves each cell's integration step once
(:func:`~pidob_design.sim.step_selection.resolve_step`, docs/theory.md section 14) and pins it
in the task's design, so every chunk of a cell runs at the step its metadata records and no
worker repeats the step search; the client writes every result to the
:class:`~pidob_design.campaign.store.ChunkStore` the moment it arrives, so an interruption
loses only the chunks in flight, and ``resume=True`` runs only the missing ones.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pidob_design import __version__
from pidob_design.atomic import exclusive_folder, publish_directory
from pidob_design.campaign.aggregate import CampaignResult, RunStatistics, aggregate_campaign
from pidob_design.campaign.executors import Executor, LocalExecutor
from pidob_design.campaign.sampling import MonteCarloSamples, draw_samples
from pidob_design.campaign.spec import BASELINE_METRICS, ENGINE_METRICS, CampaignSpec, GridCell
from pidob_design.campaign.steps import step_record
from pidob_design.campaign.store import STORE_FORMAT, ChunkStore
from pidob_design.design import design_from_dict
from pidob_design.design.schema import AXES, Design
from pidob_design.errors import DesignError
from pidob_design.sim.engine import simulate_batch
from pidob_design.sim.results import BatchResult
from pidob_design.sim.step_selection import resolve_step

__all__ = [
    "CampaignPlan",
    "ChunkTask",
    "plan_campaign",
    "run_campaign",
    "run_chunk",
]

Progress = Callable[[int, int], None]


def _at_step(design: Design, step: float) -> Design:
    """``design`` with its integration step given explicitly (the same runs, bit for bit:
    the engine's step plan depends on the step alone)."""
    return replace(design, simulation=replace(design.simulation, step=step))


@dataclass(frozen=True)
class ChunkTask:
    """One unit of work: samples ``start … stop − 1`` of grid cell ``cell``.

    Attributes
    ----------
    index : int
        Chunk index (file name in the store).
    cell : int
        Grid cell index.
    start, stop : int
        Sample range within the cell.
    design : dict
        The cell's resolved design as plain data (``Design.to_dict()``), its
        ``simulation.step`` pinned to the cell's step.
    seed : int
        Root entropy of the campaign.
    independent : bool
        Independent per-cell streams (else common random numbers across cells).
    epsilon : tuple of two floats
        ε interval.
    disturbance_scale, disturbance_bias : tuple of two floats or None
        Dispersion intervals of the disturbance (dimensionless, rad/s²).
    controller : str
        Compensation ("composite", "none", "ideal").
    baseline : bool
        Also run the no-compensation baseline (for ``improvement``).
    duration : float
        Simulated time per sample in s (for throughput figures).
    step : dict
        The cell's integration step and what set it
        (:func:`~pidob_design.campaign.steps.step_record`).
    """

    index: int
    cell: int
    start: int
    stop: int
    design: dict[str, Any] = field(repr=False)
    seed: int
    independent: bool
    epsilon: tuple[float, float]
    disturbance_scale: tuple[float, float] | None
    disturbance_bias: tuple[float, float] | None
    controller: str
    baseline: bool
    duration: float
    step: dict[str, Any] = field(repr=False)

    def metadata(self, fingerprint: str) -> dict[str, Any]:
        """What a stored chunk must say about itself to be reused by ``--resume``: a chunk
        run at another step (say, after a change to the step search) is run again."""
        return {
            "fingerprint": fingerprint,
            "chunk": self.index,
            "cell": self.cell,
            "start": self.start,
            "stop": self.stop,
            "step": dict(self.step),
        }


def _columns_of(
    task: ChunkTask, draws: MonteCarloSamples, batch: BatchResult, count: int
) -> dict[str, NDArray]:
    """One column per input, flag and metric component (``count`` rows)."""
    columns: dict[str, NDArray] = {
        "cell": np.full(count, task.cell, dtype=np.int64),
        "sample": np.array(draws.indices),
        "noise_seed": np.array(draws.noise_seeds),
    }
    for axis, name in enumerate(AXES):
        columns[f"epsilon.{name}"] = draws.epsilon[:, axis]
    for label, values, interval in (
        ("disturbance_scale", draws.disturbance_scale, draws.scale_interval),
        ("disturbance_bias", draws.disturbance_bias, draws.bias_interval),
    ):
        if interval is not None:
            for axis, name in enumerate(AXES):
                columns[f"{label}.{name}"] = values[:, axis]
    columns["diverged"] = np.asarray(batch.diverged, dtype=bool)
    columns["diverged_at"] = np.asarray(batch.diverged_at, dtype=float)
    for name, per_axis in ENGINE_METRICS.items():
        values = getattr(batch.metrics, name)
        if values is None:
            continue
        values = np.asarray(values, dtype=float).reshape(count, -1)
        labels = AXES if per_axis else tuple(f"rotor{k + 1}" for k in range(values.shape[1]))
        for position, label in enumerate(labels):
            columns[f"{name}.{label}"] = values[:, position]
    return columns


def run_chunk(task: ChunkTask) -> dict[str, NDArray]:
    """Run one chunk and return its columns (one row per sample).

    The samples' random factors come from their own seed sequences
    (:func:`~pidob_design.campaign.sampling.draw_samples`), so the result does not depend on
    which process runs the chunk or on how the cell's samples were cut into chunks.
    """
    design = design_from_dict(task.design)
    draws = draw_samples(
        task.seed,
        task.start,
        task.stop,
        epsilon=task.epsilon,
        cell=task.cell if task.independent else None,
        disturbance_scale=task.disturbance_scale,
        disturbance_bias=task.disturbance_bias,
    )
    count = task.stop - task.start
    batch = simulate_batch(
        design,
        draws.epsilon,
        draws.noise_seeds,
        draws.disturbance_parameters(),
        task.controller,
        record=(),
        baseline=task.baseline,
    )
    return _columns_of(task, draws, batch, count)


@dataclass(frozen=True)
class CampaignPlan:
    """A campaign resolved into validated cells and chunk tasks.

    Attributes
    ----------
    spec : CampaignSpec
    cells : tuple of GridCell
    fingerprint : str
        SHA-256 of everything that decides the chunks' contents.
    tasks : tuple of ChunkTask
        Every chunk, cell by cell.
    steps : tuple of dict
        Each cell's integration step and what set it
        (:func:`~pidob_design.campaign.steps.step_record`), by cell index.
    """

    spec: CampaignSpec
    cells: tuple[GridCell, ...] = field(repr=False)
    fingerprint: str
    tasks: tuple[ChunkTask, ...] = field(repr=False)
    steps: tuple[dict[str, Any], ...] = field(repr=False)

    @property
    def sample_seconds(self) -> float:
        """Closed-loop seconds simulated by the whole campaign (samples × duration), s."""
        return float(sum((task.stop - task.start) * task.duration for task in self.tasks))

    def manifest(self) -> dict[str, Any]:
        """The store manifest: format, fingerprint, chunk count and the campaign."""
        return {
            "format": STORE_FORMAT,
            "pidob_version": __version__,
            "fingerprint": self.fingerprint,
            "chunks": len(self.tasks),
            "cells": len(self.cells),
            "samples_per_cell": self.spec.random.samples,
            "campaign": self.spec.to_dict(),
        }


def plan_campaign(spec: CampaignSpec) -> CampaignPlan:
    """Validate every cell's design, resolve its integration step, cut it into chunks.

    Raises
    ------
    DesignError
        If a cell's design is refused, or no step meets its ``simulation.tolerance`` (the
        error names the grid axis and value).
    """
    cells = spec.cells()
    random = spec.random
    baseline = any(metric.name in BASELINE_METRICS for metric in spec.metrics)
    fingerprint = spec.fingerprint(cells, extra={"baseline": baseline})
    tasks = []
    steps = []
    for cell in cells:
        try:
            choice = resolve_step(cell.design)
        except DesignError as error:
            raise spec.cell_error(error, cell.position) from None
        step = step_record(choice)
        steps.append(step)
        data = _at_step(cell.design, choice.step).to_dict()
        for start in range(0, random.samples, random.chunk_size):
            tasks.append(
                ChunkTask(
                    index=len(tasks),
                    cell=cell.index,
                    start=start,
                    stop=min(start + random.chunk_size, random.samples),
                    design=data,
                    seed=random.seed,
                    independent=random.streams == "independent",
                    epsilon=spec.epsilon_interval(cell.design),
                    disturbance_scale=random.disturbance_scale,
                    disturbance_bias=random.disturbance_bias,
                    controller=spec.controller,
                    baseline=baseline,
                    duration=cell.design.simulation.duration,
                    step=step,
                )
            )
    return CampaignPlan(spec, cells, fingerprint, tuple(tasks), tuple(steps))


def run_campaign(
    campaign: CampaignSpec | CampaignPlan,
    folder: str | Path,
    executor: Executor | None = None,
    *,
    resume: bool = False,
    progress: Progress | None = None,
) -> CampaignResult:
    """Run a campaign into ``folder`` and aggregate it per grid cell.

    Parameters
    ----------
    campaign : CampaignSpec or CampaignPlan
        The campaign (planned here when a spec is given).
    folder : path-like
        Output folder: ``manifest.json``, ``chunks/`` and ``results.json``.
    executor : Executor, optional
        Where chunks run; default :class:`~pidob_design.campaign.executors.LocalExecutor`.
    resume : bool
        Reuse the chunks already stored for this campaign (same fingerprint) and run only the
        others; the aggregate is identical to an uninterrupted run.
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk is stored (and once before the
        first, with the chunks reused).

    Returns
    -------
    CampaignResult
    """
    plan = campaign if isinstance(campaign, CampaignPlan) else plan_campaign(campaign)
    executor = executor or LocalExecutor()
    target = Path(folder)
    work = working_folder(target, plan.fingerprint, resume=resume)
    with exclusive_folder(work):
        result = _run_in(plan, work, executor, resume=resume, progress=progress)
    if work != target:
        publish_directory(work, target)
    return result


def working_folder(folder: Path, fingerprint: str, *, resume: bool) -> Path:
    """Where a run into ``folder`` stores its chunks: ``folder`` itself, or beside it.

    A run without ``resume`` into a folder that already holds results builds in the sibling
    ``.NAME.rerun`` (started afresh) and replaces ``folder`` only when it has finished, so an
    interrupted rerun leaves the previous results whole. ``resume`` continues that sibling
    when it holds the same campaign (same fingerprint), and otherwise ``folder``.
    """
    rerun = folder.parent / f".{folder.name}.rerun"
    if resume:
        manifest = ChunkStore(rerun).read_manifest() if rerun.is_dir() else None
        if manifest is not None and manifest.get("fingerprint") == fingerprint:
            return rerun
        return folder
    if not folder.is_dir() or not any(folder.iterdir()):
        return folder
    if rerun.exists():
        with exclusive_folder(rerun):
            shutil.rmtree(rerun)
    return rerun


def _run_in(
    plan: CampaignPlan,
    folder: Path,
    executor: Executor,
    *,
    resume: bool,
    progress: Progress | None,
) -> CampaignResult:
    store = ChunkStore(folder)
    store.start(plan.manifest(), resume=resume)
    expected = {task.index: task.metadata(plan.fingerprint) for task in plan.tasks}
    reused = store.completed(expected) if resume else set()
    pending = [task for task in plan.tasks if task.index not in reused]
    total = len(plan.tasks)
    done = len(reused)
    if progress is not None:
        progress(done, total)
    began = time.perf_counter()
    for task, columns in executor.run(run_chunk, pending):
        store.write_chunk(task.index, columns, task.metadata(plan.fingerprint))
        done += 1
        if progress is not None:
            progress(done, total)
    wall = time.perf_counter() - began
    columns = store.read_all(task.index for task in plan.tasks)
    statistics = RunStatistics(
        executor=executor.name,
        workers=executor.workers,
        chunks=total,
        chunks_run=len(pending),
        chunks_reused=len(reused),
        wall_time=wall,
        sample_seconds_run=float(sum((t.stop - t.start) * t.duration for t in pending)),
    )
    result = aggregate_campaign(
        plan.spec, plan.cells, plan.fingerprint, columns, statistics, steps=plan.steps
    )
    result.write_json(Path(folder) / "results.json")
    return result
