"""Monte Carlo over observer mismatch, disturbance dispersion and sensor-noise seeds.

The samples come from :func:`pidob_design.sim.sampling.draw_samples`, the sampler campaigns use
too: reproducible, attached to the sample and independent of the batch size. Sample i can be
re-run alone with ``simulate(design, epsilon=result.samples.epsilon[i],
noise_seed=result.samples.noise_seeds[i], disturbance_parameters=...)``. All samples of a
batch are integrated in one vectorised RK4.

Samples that diverge (:mod:`pidob_design.sim.divergence`: attitude envelope, torque limit,
exponential growth, non-finite state) are counted, listed with when and why, and left out of
every percentile, envelope and worst case, which are over the survivors only.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from pidob_design.design.limits import check_run_size
from pidob_design.design.schema import AXES, Design
from pidob_design.display import format_number, html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.serialisation import Serialisable, data_frame, finite_or_none, to_jsonable
from pidob_design.sim.closedloop import CHANNELS
from pidob_design.sim.divergence import CAUSES, DivergenceRule
from pidob_design.sim.engine import simulate_batch
from pidob_design.sim.envelopes import percentiles_over_samples, survivor_percentiles
from pidob_design.sim.integrator import plan_steps
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.results import read_only
from pidob_design.sim.sampling import MonteCarloSamples, draw_samples
from pidob_design.sim.step_choice import StepChoice
from pidob_design.sim.step_selection import resolve_step
from pidob_design.sim.trace_buffer import TraceTarget, channel_slices, recorded_points

__all__ = [
    "ENVELOPE_PERCENTILES",
    "MonteCarloResult",
    "MonteCarloSamples",
    "ProgressBar",
    "WorstCase",
    "divergence_summary",
    "draw_samples",
    "run_montecarlo",
]

Array = NDArray[np.float64]

ENVELOPE_PERCENTILES: tuple[float, ...] = (0.0, 5.0, 50.0, 95.0, 100.0)
"""Percentiles of the envelopes over samples (0 and 100 are the min and max)."""

SUMMARY_METRICS = (
    "settling_time",
    "max_error_after_transient",
    "rms_error",
    "peak_torque",
    "max_estimation_error_after_te",
)


class ProgressBar:
    """A one-line progress bar on a terminal stream; silent when the stream is not a TTY."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label = label
        self.width = width
        self.start = time.monotonic()
        self.shown = -1

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        percent = int(100 * min(max(fraction, 0.0), 1.0))
        if percent == self.shown:
            return
        self.shown = percent
        filled = self.width * percent // 100
        elapsed = time.monotonic() - self.start
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {percent:3d}% {elapsed:6.1f} s")
        if percent == 100:
            self.stream.write("\n")
        self.stream.flush()


@dataclass(frozen=True)
class WorstCase(Serialisable):
    """The sample with the largest attitude error after the transient.

    Attributes
    ----------
    sample : int
        Its index.
    noise_seed : int
        Its noise seed.
    epsilon, disturbance_scale, disturbance_bias : ndarray, shape (3,)
        Its inputs.
    axis : str
        The axis of the largest error.
    max_error_after_transient : float
        That error in rad.
    """

    sample: int
    noise_seed: int
    epsilon: Array
    disturbance_scale: Array
    disturbance_bias: Array
    axis: str
    max_error_after_transient: float


@dataclass(frozen=True)
class MonteCarloResult:
    """Monte Carlo outcome: per-sample metrics, envelopes over time and the worst case.

    Attributes
    ----------
    design_name, controller : str
    samples : MonteCarloSamples
        The drawn inputs.
    metrics : Metrics
        Per-sample metrics, arrays (samples, 3).
    diverged : ndarray of bool, shape (samples,)
    diverged_at : ndarray, shape (samples,)
        When each sample diverged in s, NaN where it did not.
    time : ndarray, shape (points,)
        Times of the envelopes, s.
    percentiles : tuple of float
        Percentiles of the envelopes.
    attitude_envelope : ndarray, shape (percentiles, points, 3)
        Percentiles over the surviving (non-diverged) samples of the attitude, rad.
    estimation_error_envelope : ndarray, shape (percentiles, points, 3)
        Percentiles over the survivors of |d − d̂|, rad/s².
    worst : WorstCase or None
        The worst survivor; None when every sample diverged.
    step : float
        Integration step, s.
    elapsed : float
        Wall time in s (not part of :meth:`to_dict`, which is reproducible).
    notes : tuple of str
    divergence_cause, divergence_reason : tuple of (str or None)
        Per sample, why it diverged: the cause (one of
        :data:`pidob_design.sim.divergence.CAUSES`) and one sentence; None for survivors.
    diverged_axis : ndarray of int, shape (samples,)
        Axis of the divergence (0 roll, 1 pitch, 2 yaw; −1 none or a rotor).
    divergence_rule : DivergenceRule or None
        The rule the samples were judged by.
    step_choice : StepChoice or None
        How the step was found: explicit or chosen by accuracy, and what limited it.
    """

    design_name: str
    controller: str
    samples: MonteCarloSamples
    metrics: Metrics
    diverged: NDArray[np.bool_]
    diverged_at: Array
    time: Array
    percentiles: tuple[float, ...]
    attitude_envelope: Array
    estimation_error_envelope: Array
    worst: WorstCase | None
    step: float
    elapsed: float
    notes: tuple[str, ...] = ()
    divergence_cause: tuple[str | None, ...] = ()
    divergence_reason: tuple[str | None, ...] = ()
    diverged_axis: NDArray[np.int64] | None = None
    divergence_rule: DivergenceRule | None = None
    step_choice: StepChoice | None = None

    @property
    def diverged_count(self) -> int:
        """Number of samples that diverged."""
        return int(self.diverged.sum())

    @property
    def survivor_count(self) -> int:
        """Number of samples that did not diverge: every statistic is over these."""
        return self.samples.count - self.diverged_count

    def divergence_summary(self) -> str:
        """The divergence count in words, e.g. ``"3 of 200 diverged (3 exponential growth)"``."""
        return divergence_summary(
            {
                "samples": self.samples.count,
                "diverged_count": self.diverged_count,
                "divergence_causes": _counts(self.divergence_cause, self.diverged),
            }
        )

    def divergences(self) -> list[dict[str, Any]]:
        """One entry per diverged sample: sample, time (s), cause, axis and reason."""
        entries = []
        for index in np.flatnonzero(self.diverged):
            axis = -1 if self.diverged_axis is None else int(self.diverged_axis[index])
            entries.append(
                {
                    "sample": int(index),
                    "at": finite_or_none(self.diverged_at[index]),
                    "cause": _item(self.divergence_cause, index),
                    "axis": AXES[axis] if axis >= 0 else None,
                    "reason": _item(self.divergence_reason, index),
                }
            )
        return entries

    def metric_percentiles(self, name: str) -> Array:
        """Percentiles (rows) per axis (columns) of a per-sample metric over the survivors."""
        values = np.asarray(getattr(self.metrics, name), dtype=float)
        valid = values[~self.diverged]
        if valid.size == 0:
            return np.full((len(self.percentiles), 3), np.nan)
        return percentiles_over_samples(valid, self.percentiles)

    def to_dict(self) -> dict[str, Any]:
        """Summary, JSON-ready: the ``pidob montecarlo --json`` layout."""
        data: dict[str, Any] = {
            "design": self.design_name,
            "controller": self.controller,
            "samples": self.samples.count,
            "seed": self.samples.seed,
            "epsilon_interval": list(self.samples.epsilon_interval),
            "disturbance_scale_interval": to_jsonable(self.samples.scale_interval),
            "disturbance_bias_interval": to_jsonable(self.samples.bias_interval),
            "step": self.step,
            "diverged_count": self.diverged_count,
            "survivor_count": self.survivor_count,
            "diverged_samples": [int(index) for index in np.flatnonzero(self.diverged)],
            "divergence_causes": _counts(self.divergence_cause, self.diverged),
            "divergence": self.divergences(),
            "divergence_rule": None
            if self.divergence_rule is None
            else self.divergence_rule.to_dict(),
            "statistics_over": "survivors",
            "percentiles": list(self.percentiles),
        }
        labels = [f"p{value:g}" for value in self.percentiles]
        data["axes"] = {}
        for axis, name in enumerate(AXES):
            entry = {}
            for metric in SUMMARY_METRICS:
                table = self.metric_percentiles(metric)[:, axis]
                entry[metric] = {
                    label: finite_or_none(value) for label, value in zip(labels, table, strict=True)
                }
                if metric == "settling_time":
                    settled = np.isfinite(np.asarray(self.metrics.settling_time)[:, axis])
                    entry["settled_fraction"] = float(np.mean(settled & ~self.diverged))
            data["axes"][name] = entry
        data["worst_case"] = None if self.worst is None else self.worst.to_dict()
        data["notes"] = list(self.notes)
        data["step_choice"] = None if self.step_choice is None else self.step_choice.to_dict()
        return data

    def _repr_html_(self) -> str:
        late = self.metric_percentiles("max_error_after_transient")
        rows = [[axis, *late[:, index]] for index, axis in enumerate(AXES)]
        columns = ("", *(f"p{value:g}" for value in self.percentiles))
        title = (
            f"{self.design_name}: {self.samples.count} samples, {self.diverged_count} diverged; "
            f"max error after transient (rad) over the {self.survivor_count} survivors"
        )
        worst = self.worst
        notes = (
            []
            if worst is None
            else [
                f"worst: sample {worst.sample} (seed {worst.noise_seed}), {worst.axis} "
                f"{format_number(worst.max_error_after_transient, 3)} rad"
            ]
        )
        return html_block(title, html_table(columns, rows, digits=3), notes=notes)

    def to_pandas(self, table: str = "samples") -> Any:
        """A ``pandas.DataFrame`` of the samples or of the envelopes.

        Parameters
        ----------
        table : {"samples", "envelope"}
            ``samples``: one row per sample (index ``sample``): noise seed, divergence, ε,
            disturbance scale and bias, and every per-axis metric as ``<metric>_<axis>``.
            ``envelope``: one row per time (index ``time``, s), columns
            ``attitude_<axis>_p<percentile>`` (rad) and ``estimation_error_<axis>_p<percentile>``
            (rad/s²).
        """
        if table == "envelope":
            columns: list[tuple[str, Any]] = [("time", self.time)]
            for name, envelope in (
                ("attitude", self.attitude_envelope),
                ("estimation_error", self.estimation_error_envelope),
            ):
                columns += [
                    (f"{name}_{axis}_p{value:g}", envelope[level, :, index])
                    for level, value in enumerate(self.percentiles)
                    for index, axis in enumerate(AXES)
                ]
            return data_frame(columns, index="time")
        if table != "samples":
            raise UsageError(f"table: expected 'samples' or 'envelope', got {table!r}")
        count = self.samples.count
        causes = self.divergence_cause if len(self.divergence_cause) == count else (None,) * count
        columns = [
            ("sample", np.arange(count)),
            ("noise_seed", self.samples.noise_seeds),
            ("diverged", self.diverged),
            ("diverged_at", self.diverged_at),
            ("divergence_cause", np.array(causes, dtype=object)),
        ]
        per_axis = [
            (name, getattr(self.samples, name))
            for name in ("epsilon", "disturbance_scale", "disturbance_bias")
        ]
        per_axis += [(name, getattr(self.metrics, name)) for name in self.metrics.PER_AXIS]
        for name, values in per_axis:
            if values is not None:
                array = np.asarray(values, dtype=float)
                columns += [(f"{name}_{axis}", array[:, index]) for index, axis in enumerate(AXES)]
        return data_frame(columns, index="sample")

    def plot(self, axes: Any = None) -> Any:
        """Plot the attitude error envelope per axis; returns the matplotlib axes.

        See :func:`pidob_design.report.result_plots.plot_montecarlo` (needs matplotlib).
        """
        from pidob_design.report.result_plots import plot_montecarlo

        return plot_montecarlo(self, axes)


def divergence_summary(data: Mapping[str, Any]) -> str:
    """The divergence count of a Monte Carlo summary (its :meth:`~MonteCarloResult.to_dict`)
    in words: ``"none of 200 diverged"`` or ``"3 of 200 diverged (2 exponential growth, 1
    attitude envelope)"``.

    Examples
    --------
    >>> divergence_summary({"samples": 5, "diverged_count": 0, "divergence_causes": {}})
    'none of 5 diverged'
    """
    count, total = data["diverged_count"], data["samples"]
    if count == 0:
        return f"none of {total} diverged"
    causes = ", ".join(f"{number} {cause}" for cause, number in data["divergence_causes"].items())
    return f"{count} of {total} diverged ({causes})"


def _item(values: tuple[str | None, ...], index: int) -> str | None:
    return values[index] if index < len(values) else None


def _counts(causes: tuple[str | None, ...], diverged: NDArray[np.bool_]) -> dict[str, int]:
    """Diverged samples per cause, in the order of :data:`CAUSES`."""
    found = [causes[index] for index in np.flatnonzero(diverged) if index < len(causes)]
    return {cause: found.count(cause) for cause in CAUSES if cause in found}


def run_montecarlo(
    design: Design,
    samples: int | None = None,
    seed: int | None = None,
    *,
    controller: str = "composite",
    epsilon_interval: tuple[float, float] | None = None,
    disturbance_scale: tuple[float, float] | None = None,
    disturbance_bias: tuple[float, float] | None = None,
    batch_size: int = 1000,
    record_every: int | None = None,
    percentiles: tuple[float, ...] = ENVELOPE_PERCENTILES,
    progress: Callable[[float], None] | bool | None = None,
) -> MonteCarloResult:
    """Run a Monte Carlo campaign of the design.

    Parameters
    ----------
    design : Design
        The design (its simulation settings apply to every sample).
    samples, seed : int, optional
        Count and root seed; default ``design.montecarlo``.
    controller : {"composite", "none", "ideal"}
        Compensation.
    epsilon_interval : tuple of two floats, optional
        Range of each ε_i; default ``design.mismatch.interval`` (use
        ``design.mismatch.envelope_interval`` for the wide envelope study).
    disturbance_scale, disturbance_bias : tuple of two floats, optional
        Ranges of the per-axis disturbance scale (dimensionless) and bias (rad/s²); default
        ``design.montecarlo.disturbance_scale`` and ``disturbance_bias``.
    batch_size : int
        Samples integrated together (memory bound); results do not depend on it.
    record_every : int, optional
        Decimation of the envelope traces; default about 1000 points per run.
    percentiles : tuple of float
        Envelope percentiles.
    progress : callable or bool, optional
        A callable receiving the completed fraction, ``True`` for a progress bar on stderr
        (shown only when stderr is a terminal), or None/False for none.

    Returns
    -------
    MonteCarloResult
    """
    count = design.montecarlo.samples if samples is None else int(samples)
    root = design.montecarlo.seed if seed is None else int(seed)
    if batch_size < 1:
        raise UsageError(f"batch_size: must be at least 1, got {batch_size}")
    if count < 1:
        raise UsageError(f"samples: must be at least 1, got {count}")
    if not percentiles or not all(0.0 <= float(value) <= 100.0 for value in percentiles):
        raise UsageError(f"percentiles: expected values in [0, 100], got {list(percentiles)}")
    drawn = draw_samples(
        root,
        0,
        count,
        epsilon=epsilon_interval or design.mismatch.interval,
        disturbance_scale=design.montecarlo.disturbance_scale
        if disturbance_scale is None
        else disturbance_scale,
        disturbance_bias=design.montecarlo.disturbance_bias
        if disturbance_bias is None
        else disturbance_bias,
    )
    simulation = design.simulation
    choice = resolve_step(design)
    check_run_size(simulation.duration, choice.step, simulation.sample_rate, count)
    if record_every is None:
        record_every = max(1, round(simulation.duration / choice.step / 1000))
    report = ProgressBar("montecarlo") if progress is True else (progress or None)
    # every batch writes its traces into one (points, width, samples) array, which the
    # envelopes then sort in place
    record = ("attitude", "estimation_error")
    plan = plan_steps(simulation.duration, choice.step, simulation.sample_rate)
    slices = channel_slices(CHANNELS, record)
    width = sum(part.stop - part.start for part in slices.values())
    traces = np.empty((recorded_points(plan.steps, record_every).size, width, count))
    start = time.monotonic()
    parts = []
    for first in range(0, count, batch_size):
        rows = slice(first, min(count, first + batch_size))
        size = rows.stop - rows.start

        def forward(fraction: float, first: int = first, size: int = size) -> None:
            if report is not None:
                report((first + fraction * size) / count)

        parts.append(
            simulate_batch(
                design,
                drawn.epsilon[rows],
                drawn.noise_seeds[rows],
                drawn.disturbance_parameters(rows),
                controller,
                record=record,
                record_every=record_every,
                progress=forward,
                trace_target=TraceTarget(traces, first),
            )
        )
    elapsed = time.monotonic() - start
    metrics = _concatenate_metrics([part.metrics for part in parts])
    diverged = np.concatenate([part.diverged for part in parts])
    diverged_at = np.concatenate([part.diverged_at for part in parts])
    diverged_axis = np.concatenate([part.diverged_axis for part in parts])
    causes = tuple(cause for part in parts for cause in part.divergence_cause)
    reasons = tuple(reason for part in parts for reason in part.divergence_reason)
    points = min(part.time.size for part in parts)
    valid = ~diverged
    error = traces[:, slices["estimation_error"]]
    np.abs(error, out=error)
    envelopes = survivor_percentiles(traces[:points], valid, percentiles)
    worst = None
    if valid.any():
        late = np.where(valid[:, None], np.asarray(metrics.max_error_after_transient), -np.inf)
        index, axis = np.unravel_index(int(np.argmax(late)), late.shape)
        worst = WorstCase(
            sample=int(index),
            noise_seed=int(drawn.noise_seeds[index]),
            epsilon=read_only(drawn.epsilon[index]),
            disturbance_scale=read_only(drawn.disturbance_scale[index]),
            disturbance_bias=read_only(drawn.disturbance_bias[index]),
            axis=AXES[axis],
            max_error_after_transient=float(late[index, axis]),
        )
    return MonteCarloResult(
        design_name=design.name,
        controller=controller,
        samples=drawn,
        metrics=metrics,
        diverged=read_only(diverged),
        diverged_at=read_only(diverged_at),
        time=read_only(parts[0].time[:points]),
        percentiles=tuple(float(value) for value in percentiles),
        attitude_envelope=read_only(envelopes[:, :, slices["attitude"]]),
        estimation_error_envelope=read_only(envelopes[:, :, slices["estimation_error"]]),
        worst=worst,
        step=parts[0].step,
        elapsed=elapsed,
        notes=parts[0].notes,
        divergence_cause=causes,
        divergence_reason=reasons,
        diverged_axis=read_only(diverged_axis),
        divergence_rule=DivergenceRule.from_design(design),
        step_choice=choice,
    )


def _concatenate_metrics(parts: list[Metrics]) -> Metrics:
    first = parts[0]
    values: dict[str, Any] = {}
    for name in first.__dataclass_fields__:
        value = getattr(first, name)
        if isinstance(value, np.ndarray):
            values[name] = read_only(np.concatenate([getattr(part, name) for part in parts]))
        else:
            values[name] = value
    return Metrics(**values)
