"""Monte Carlo over observer mismatch, disturbance dispersion and sensor-noise seeds.

Sampling is reproducible and independent of batch size: the root
``numpy.random.SeedSequence(seed)`` is spawned into one child per sample; child i spawns
(a) the generator of its ε (uniform on the interval, per axis), disturbance scale and bias, and
(b) its 63-bit noise seed. Sample i can therefore be re-run alone with
``simulate(design, epsilon=result.samples.epsilon[i], noise_seed=result.samples.noise_seeds[i],
disturbance_parameters=...)``. All samples of a batch are integrated in one vectorised RK4.
"""

from __future__ import annotations

import html
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from pidob_design.design.schema import AXES, Design
from pidob_design.errors import UsageError
from pidob_design.serialisation import finite_or_none
from pidob_design.sim.disturbances import DisturbanceParameters
from pidob_design.sim.engine import simulate_batch
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.results import read_only

__all__ = [
    "ENVELOPE_PERCENTILES",
    "MonteCarloResult",
    "MonteCarloSamples",
    "ProgressBar",
    "WorstCase",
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


def _interval(value: tuple[float, float], name: str) -> tuple[float, float]:
    low, high = (float(item) for item in value)
    if not (np.isfinite(low) and np.isfinite(high)) or low > high:
        raise UsageError(f"{name}: expected finite LOW ≤ HIGH, got [{low:g}, {high:g}]")
    return low, high


@dataclass(frozen=True)
class MonteCarloSamples:
    """The drawn inputs of every sample.

    Attributes
    ----------
    seed : int
        Root seed.
    epsilon : ndarray, shape (samples, 3)
        Observer mismatch ε (Ĵ = J (I + diag ε)).
    noise_seeds : ndarray of int64, shape (samples,)
        Sensor-noise seed per sample.
    disturbance_scale, disturbance_bias : ndarray, shape (samples, 3)
        Disturbance dispersion d_sample = scale ⊙ d + bias (bias in rad/s²).
    epsilon_interval, scale_interval, bias_interval : tuple of two floats
        The ranges they were drawn from (uniform).
    """

    seed: int
    epsilon: Array
    noise_seeds: NDArray[np.int64]
    disturbance_scale: Array
    disturbance_bias: Array
    epsilon_interval: tuple[float, float]
    scale_interval: tuple[float, float]
    bias_interval: tuple[float, float]

    @property
    def count(self) -> int:
        """Number of samples."""
        return int(self.epsilon.shape[0])

    def disturbance_parameters(self, rows: slice | NDArray | None = None) -> DisturbanceParameters:
        """The disturbance dispersion of all samples, or of ``rows``."""
        rows = slice(None) if rows is None else rows
        return DisturbanceParameters(
            np.array(self.disturbance_scale[rows]), np.array(self.disturbance_bias[rows])
        )


def draw_samples(
    count: int,
    seed: int,
    epsilon_interval: tuple[float, float],
    scale_interval: tuple[float, float] = (1.0, 1.0),
    bias_interval: tuple[float, float] = (0.0, 0.0),
) -> MonteCarloSamples:
    """Draw ``count`` samples reproducibly from ``seed`` (see the module docstring)."""
    if count < 1:
        raise UsageError(f"samples: must be at least 1, got {count}")
    epsilon_interval = _interval(epsilon_interval, "epsilon_interval")
    if epsilon_interval[0] <= -1.0:
        raise UsageError("epsilon_interval: ε ≤ −1 makes the observer inertia non-positive")
    scale_interval = _interval(scale_interval, "scale_interval")
    bias_interval = _interval(bias_interval, "bias_interval")
    epsilon = np.empty((count, 3))
    scale = np.empty((count, 3))
    bias = np.empty((count, 3))
    seeds = np.empty(count, dtype=np.int64)
    for index, child in enumerate(np.random.SeedSequence(seed).spawn(count)):
        parameters, noise = child.spawn(2)
        generator = np.random.default_rng(parameters)
        epsilon[index] = generator.uniform(*epsilon_interval, 3)
        scale[index] = generator.uniform(*scale_interval, 3)
        bias[index] = generator.uniform(*bias_interval, 3)
        words = noise.generate_state(2, np.uint32)
        seeds[index] = (int(words[0]) << 31) | (int(words[1]) >> 1)
    return MonteCarloSamples(
        seed=int(seed),
        epsilon=read_only(epsilon),
        noise_seeds=read_only(seeds),
        disturbance_scale=read_only(scale),
        disturbance_bias=read_only(bias),
        epsilon_interval=epsilon_interval,
        scale_interval=scale_interval,
        bias_interval=bias_interval,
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
class WorstCase:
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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "sample": self.sample,
            "noise_seed": self.noise_seed,
            "epsilon": self.epsilon.tolist(),
            "disturbance_scale": self.disturbance_scale.tolist(),
            "disturbance_bias": self.disturbance_bias.tolist(),
            "axis": self.axis,
            "max_error_after_transient": self.max_error_after_transient,
        }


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
        NaN where a sample did not diverge.
    time : ndarray, shape (points,)
        Times of the envelopes, s.
    percentiles : tuple of float
        Percentiles of the envelopes.
    attitude_envelope : ndarray, shape (percentiles, points, 3)
        Percentiles over non-diverged samples of the attitude, rad.
    estimation_error_envelope : ndarray, shape (percentiles, points, 3)
        Percentiles of |d − d̂|, rad/s².
    worst : WorstCase or None
        None when every sample diverged.
    step : float
        Integration step, s.
    elapsed : float
        Wall time in s (not part of :meth:`to_dict`, which is reproducible).
    notes : tuple of str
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

    def metric_percentiles(self, name: str) -> Array:
        """Percentiles (rows) per axis (columns) of a per-sample metric over valid samples."""
        values = np.asarray(getattr(self.metrics, name), dtype=float)
        valid = values[~self.diverged]
        if valid.size == 0:
            return np.full((len(self.percentiles), 3), np.nan)
        return _nan_percentiles(valid, self.percentiles)

    def to_dict(self) -> dict[str, Any]:
        """Summary, JSON-ready: the ``pidob montecarlo --json`` layout."""
        data: dict[str, Any] = {
            "design": self.design_name,
            "controller": self.controller,
            "samples": self.samples.count,
            "seed": self.samples.seed,
            "epsilon_interval": list(self.samples.epsilon_interval),
            "disturbance_scale_interval": list(self.samples.scale_interval),
            "disturbance_bias_interval": list(self.samples.bias_interval),
            "step": self.step,
            "diverged_count": int(self.diverged.sum()),
            "diverged_samples": [int(index) for index in np.flatnonzero(self.diverged)],
            "percentiles": list(self.percentiles),
        }
        labels = [f"p{value:g}" for value in self.percentiles]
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
            data[name] = entry
        data["worst_case"] = None if self.worst is None else self.worst.to_dict()
        data["notes"] = list(self.notes)
        return data

    def _repr_html_(self) -> str:
        data = self.to_dict()
        rows = "".join(
            f"<tr><th>{axis}</th>"
            + "".join(
                "<td>—</td>" if value is None else f"<td>{value:.3g}</td>"
                for value in data[axis]["max_error_after_transient"].values()
            )
            + "</tr>"
            for axis in AXES
        )
        header = "".join(f"<th>p{value:g}</th>" for value in self.percentiles)
        worst = (
            ""
            if self.worst is None
            else (
                f"<p>worst: sample {self.worst.sample} (seed {self.worst.noise_seed}), "
                f"{html.escape(self.worst.axis)} {self.worst.max_error_after_transient:.3g} rad</p>"
            )
        )
        return (
            f"<div><p><b>{html.escape(self.design_name)}</b>: {self.samples.count} samples, "
            f"{int(self.diverged.sum())} diverged; max error after transient (rad)</p>"
            f"<table><tr><th></th>{header}</tr>{rows}</table>{worst}</div>"
        )


def _nan_percentiles(values: Array, percentiles: tuple[float, ...]) -> Array:
    """Percentiles along axis 0 ignoring NaN; NaN where a column is all NaN (never settled)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="All-NaN slice", category=RuntimeWarning)
        return np.nanpercentile(values, percentiles, axis=0)


def _envelope(values: Array, valid: NDArray[np.bool_], percentiles: tuple[float, ...]) -> Array:
    if not valid.any():
        return np.full((len(percentiles), *values.shape[1:]), np.nan)
    return _nan_percentiles(values[valid], percentiles)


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
    drawn = draw_samples(
        count,
        root,
        epsilon_interval or design.mismatch.interval,
        design.montecarlo.disturbance_scale if disturbance_scale is None else disturbance_scale,
        design.montecarlo.disturbance_bias if disturbance_bias is None else disturbance_bias,
    )
    simulation = design.simulation
    if record_every is None:
        record_every = max(1, round(simulation.duration / simulation.step / 1000))
    report = ProgressBar("montecarlo") if progress is True else (progress or None)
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
                record=("attitude", "estimation_error"),
                record_every=record_every,
                progress=forward,
            )
        )
    elapsed = time.monotonic() - start
    metrics = _concatenate_metrics([part.metrics for part in parts])
    diverged = np.concatenate([part.diverged for part in parts])
    diverged_at = np.concatenate([part.diverged_at for part in parts])
    points = min(part.time.size for part in parts)
    attitude = np.concatenate([part.traces["attitude"][:, :points] for part in parts])
    error = np.concatenate([np.abs(part.traces["estimation_error"][:, :points]) for part in parts])
    valid = ~diverged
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
        attitude_envelope=read_only(_envelope(attitude, valid, percentiles)),
        estimation_error_envelope=read_only(_envelope(error, valid, percentiles)),
        worst=worst,
        step=parts[0].step,
        elapsed=elapsed,
        notes=parts[0].notes,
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
