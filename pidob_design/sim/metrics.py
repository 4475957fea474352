"""Time-domain metrics per axis, from full traces or accumulated chunk by chunk.

Definitions (every array has a trailing axis (roll, pitch, yaw) or the four rotors):

- **settling_time**: the first time after which |x1ᵈ − x1| stays within the 2 % band for the
  rest of the run. The band is 2 % of the largest initial attitude error over the axes (the
  manoeuvre size), the same for every axis; NaN when the error never settles, and undefined
  (NaN) when the run starts on target.
- **max_error_after_transient**: max |x1ᵈ − x1| for t ≥ transient (``design.simulation``).
- **rms_error**, **rms_error_after_transient**: root mean square of the attitude error over the
  recorded points of the run, or of those with t ≥ transient.
- **peak_torque**: max |τ| of the applied torque, in N·m.
- **max_estimation_error_after_te**: max |d − d̂| for t ≥ t_e (the observer's settling time,
  by default the transient time), with d the true disturbance, in rad/s².
- **chattering_rate**: sign changes of z2 per second for t ≥ transient (the switching law's
  chattering; a smooth loop shows a handful over the whole run).
- **peak_rotor_speed**, **time_saturated**: per rotor, max Ω in rad/s and the time its thrust
  command lay outside the limits, in s (None without an actuator model).
- **improvement**: the baseline's (no compensation) max_error_after_transient divided by this
  run's, when a baseline was run.

:class:`MetricAccumulator` computes the same numbers chunk by chunk, so a batch of thousands
of samples never has to keep full traces; the tests check it against the functions below.
Its results for one sample are bit for bit the same whatever the batch size and chunking: the
square sums are added point by point in time order and the saturated time is counted in points.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES
from pidob_design.serialisation import finite_or_none

__all__ = [
    "METRIC_LABELS",
    "SETTLING_FRACTION",
    "SUMMARY_METRICS",
    "MetricAccumulator",
    "Metrics",
    "settling_band",
    "settling_time",
]

Array = NDArray[np.float64]
SETTLING_FRACTION = 0.02
SUMMARY_METRICS: tuple[str, ...] = (
    "settling_time",
    "max_error_after_transient",
    "rms_error",
    "peak_torque",
    "max_estimation_error_after_te",
    "improvement",
)
"""The per-axis metrics a run is summarised by: its notebook table and the flight comparison."""
METRIC_LABELS: dict[str, str] = {
    "settling_time": "settling time (2 %)",
    "max_error_after_transient": "max |error| after transient",
    "rms_error": "RMS error",
    "peak_torque": "peak torque",
    "max_estimation_error_after_te": "max |d − d̂| after t_e",
    "improvement": "improvement over no compensation",
    "chattering_rate": "z2 sign changes after transient",
}
"""Short labels of the per-axis metrics for terminal tables; the units are those of
:data:`pidob_design.design.requirements.METRIC_UNITS`."""


def settling_band(initial_error: ArrayLike) -> Array:
    """Return 2 % of the largest initial |attitude error| over the axes (shape (...,)), rad."""
    return SETTLING_FRACTION * np.max(np.abs(np.asarray(initial_error)), axis=-1)


def settling_time(times: ArrayLike, error: ArrayLike, band: ArrayLike) -> Array:
    """Return the 2 % settling time per trailing component.

    Parameters
    ----------
    times : array_like, shape (points,)
        Time in s.
    error : array_like, shape (..., points, components)
        Signal whose magnitude must settle.
    band : array_like, shape (...)
        Band half-width; a band of 0 gives NaN.
    """
    times = np.asarray(times, dtype=float)
    error = np.abs(np.asarray(error, dtype=float))
    band = np.asarray(band, dtype=float)[..., None, None]
    outside = error > band
    reversed_first = np.argmax(outside[..., ::-1, :], axis=-2)
    last = np.where(outside.any(axis=-2), outside.shape[-2] - 1 - reversed_first, -1)
    result = np.where(last < 0, times[0], times[np.minimum(last + 1, times.size - 1)])
    result = np.where(last == times.size - 1, np.nan, result)
    return np.where(band[..., 0, :] > 0, result, np.nan)


def _add_in_time_order(total: Array, values: Array) -> None:
    """Add ``values`` (samples, points, 3) into ``total`` (samples, 3) one point at a time.

    A numpy sum over the points axis is not one fixed sequence of roundings: it runs
    sequentially when the samples are the contiguous axis but pairwise when the points are (a
    one-sample batch), and its partial sums follow the chunk boundaries, which depend on the
    batch size. Adding each point onto the running total gives every sample the same rounding
    sequence, ((t + v₀) + v₁) + …, whatever the batch size and chunking.
    """
    for point in range(values.shape[1]):
        total += values[:, point]


def _plain(array: Array | None) -> Any:
    if array is None:
        return None
    data = np.asarray(array, dtype=float)
    if data.ndim == 0:
        return finite_or_none(data)
    return [_plain(item) for item in data]


@dataclass(frozen=True)
class Metrics:
    """Per-axis metrics of one run (arrays (3,)) or of a batch (arrays (samples, 3)).

    See the module docstring for the definitions. NaN marks "not settled" or a diverged
    sample; :meth:`to_dict` turns it into ``None``.
    """

    settling_time: Array
    max_error_after_transient: Array
    rms_error: Array
    rms_error_after_transient: Array
    peak_torque: Array
    max_estimation_error_after_te: Array
    chattering_rate: Array
    settling_band: Array
    transient: float
    estimation_settling_time: float
    peak_rotor_speed: Array | None = None
    time_saturated: Array | None = None
    improvement: Array | None = None
    baseline_max_error_after_transient: Array | None = None

    PER_AXIS = (
        "settling_time",
        "max_error_after_transient",
        "rms_error",
        "rms_error_after_transient",
        "peak_torque",
        "max_estimation_error_after_te",
        "chattering_rate",
        "improvement",
        "baseline_max_error_after_transient",
    )

    def sample(self, index: int) -> Metrics:
        """Return the metrics of one sample of a batch."""
        values = {}
        for name in (*self.PER_AXIS, "settling_band", "peak_rotor_speed", "time_saturated"):
            array = getattr(self, name)
            values[name] = None if array is None else np.asarray(array)[index]
        return replace(self, **values)

    def with_baseline(self, baseline_error: ArrayLike) -> Metrics:
        """Return a copy with the improvement over a baseline's max_error_after_transient."""
        baseline_error = np.asarray(baseline_error, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = baseline_error / self.max_error_after_transient
        return replace(self, improvement=ratio, baseline_max_error_after_transient=baseline_error)

    def summary_rows(self, keys: tuple[str, ...] = SUMMARY_METRICS) -> list[list[Any]]:
        """Rows ``[metric, roll, pitch, yaw]`` of the JSON-ready values of ``keys``."""
        axes = self.to_dict()["axes"]
        return [[key, *(axes[axis][key] for axis in AXES)] for key in keys]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready metrics: the per-axis ones under ``axes`` → roll, pitch, yaw (lists over
        samples for a batch), then the run-wide settings and the rotor summary."""
        data: dict[str, Any] = {"axes": {}}
        for axis, name in enumerate(AXES):
            data["axes"][name] = {
                item: None
                if getattr(self, item) is None
                else _plain(np.asarray(getattr(self, item))[..., axis])
                for item in self.PER_AXIS
            }
        data["settling_band"] = _plain(self.settling_band)
        data["transient"] = float(self.transient)
        data["estimation_settling_time"] = float(self.estimation_settling_time)
        data["rotors"] = {
            "available": self.peak_rotor_speed is not None,
            "peak_speed": _plain(self.peak_rotor_speed),
            "time_saturated": _plain(self.time_saturated),
        }
        return data


class MetricAccumulator:
    """Streaming twin of the metric functions, fed one chunk of recorded points at a time.

    Parameters
    ----------
    samples : int
        Batch size.
    band : array_like, shape (samples,)
        Settling band per sample, rad.
    transient : float
        Start of the "late" window, s.
    estimation_start : float
        t_e, start of the estimation-error window, s.
    step : float
        Integration step, s (weight of each point in the saturated time).
    rotors : bool
        Whether rotor channels are fed.
    """

    def __init__(
        self,
        samples: int,
        band: ArrayLike,
        transient: float,
        estimation_start: float,
        step: float,
        rotors: bool,
    ) -> None:
        self.band = np.broadcast_to(np.asarray(band, dtype=float), (samples,)).copy()
        self.transient = transient
        self.estimation_start = estimation_start
        self.step = step
        shape = (samples, 3)
        self.settle_time = np.zeros(shape)
        self.pending = np.zeros(shape, dtype=bool)
        self.max_late = np.zeros(shape)
        self.square_sum = np.zeros(shape)
        self.square_sum_late = np.zeros(shape)
        self.count = 0
        self.count_late = 0
        self.peak_torque = np.zeros(shape)
        self.max_estimation = np.zeros(shape)
        self.sign_changes = np.zeros(shape)
        self.previous_sign: Array | None = None
        self.first_late_time: float | None = None
        self.last_time = 0.0
        self.rotors = rotors
        self.peak_speed = np.zeros((samples, 4)) if rotors else None
        self.saturated_points = np.zeros((samples, 4)) if rotors else None
        self._pending_saturated: Array | None = None

    def update(
        self,
        times: Array,
        attitude_error: Array,
        torque: Array,
        estimation_error: Array,
        rate_error: Array,
        rotor_speed: Array | None = None,
        rotor_saturated: Array | None = None,
    ) -> None:
        """Add recorded points: ``times`` (K,), signals (samples, K, components)."""
        magnitude = np.abs(attitude_error)
        self.settle_time = np.where(self.pending, times[0], self.settle_time)
        self.pending[:] = False
        outside = magnitude > self.band[:, None, None]
        any_outside = outside.any(axis=1)
        if any_outside.any():
            last = times.size - 1 - np.argmax(outside[:, ::-1, :], axis=1)
            at_end = last == times.size - 1
            following = times[np.minimum(last + 1, times.size - 1)]
            self.settle_time = np.where(
                any_outside, np.where(at_end, np.nan, following), self.settle_time
            )
            self.pending = any_outside & at_end
        late = slice(int(np.searchsorted(times, self.transient)), None)
        squared = attitude_error**2
        _add_in_time_order(self.square_sum, squared)
        self.count += times.size
        if times[late].size:
            if self.first_late_time is None:
                self.first_late_time = float(times[late][0])
            self.max_late = np.maximum(self.max_late, magnitude[:, late].max(axis=1))
            _add_in_time_order(self.square_sum_late, squared[:, late])
            self.count_late += times[late].size
            signs = np.sign(rate_error[:, late])
            if self.previous_sign is not None:
                signs = np.concatenate((self.previous_sign[:, None], signs), axis=1)
            self.sign_changes += (signs[:, 1:] * signs[:, :-1] < 0).sum(axis=1)
            self.previous_sign = signs[:, -1]
        self.peak_torque = np.maximum(
            self.peak_torque, np.maximum(torque.max(axis=1), -torque.min(axis=1))
        )
        estimating = slice(int(np.searchsorted(times, self.estimation_start)), None)
        if times[estimating].size:
            error = estimation_error[:, estimating]
            self.max_estimation = np.maximum(
                self.max_estimation, np.maximum(error.max(axis=1), -error.min(axis=1))
            )
        if self.rotors:
            self.peak_speed = np.maximum(self.peak_speed, rotor_speed.max(axis=1))
            # each point's saturation lasts until the next point (the last point adds nothing);
            # counted in points (exact in any order) and scaled by the step once, in result()
            flags = rotor_saturated.astype(float)
            if self._pending_saturated is not None:
                flags = np.concatenate((self._pending_saturated[:, None], flags), axis=1)
            self.saturated_points += flags[:, :-1].sum(axis=1)
            self._pending_saturated = flags[:, -1]
        self.last_time = float(times[-1])

    def result(self) -> Metrics:
        """Return the metrics of everything fed so far."""
        settled = np.where(self.pending, np.nan, self.settle_time)
        settled = np.where(self.band[:, None] > 0, settled, np.nan)
        span = self.last_time - (self.first_late_time or self.last_time)
        with np.errstate(invalid="ignore", divide="ignore"):
            chattering = self.sign_changes / span if span > 0 else np.zeros_like(self.sign_changes)
        late_count = max(self.count_late, 1)
        return Metrics(
            settling_time=settled,
            max_error_after_transient=self.max_late,
            rms_error=np.sqrt(self.square_sum / max(self.count, 1)),
            rms_error_after_transient=np.sqrt(self.square_sum_late / late_count),
            peak_torque=self.peak_torque,
            max_estimation_error_after_te=self.max_estimation,
            chattering_rate=chattering,
            settling_band=self.band,
            transient=self.transient,
            estimation_settling_time=self.estimation_start,
            peak_rotor_speed=self.peak_speed,
            time_saturated=None
            if self.saturated_points is None
            else self.saturated_points * self.step,
        )
