"""What the numpy engine keeps of each step: metrics fed chunk by chunk, traces decimated."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.integrator import StepPlan
from pidob_design.sim.metrics import MetricAccumulator
from pidob_design.sim.trace_buffer import (
    TraceTarget,
    batch_traces,
    channel_slices,
    recorded_points,
)

__all__ = ["METRIC_CHANNELS", "StepRecorder"]

Array = NDArray[np.float64]

METRIC_CHANNELS = (
    "attitude",
    "torque",
    "estimation_error",
    "rate_tracking_error",
    "rotor_speed",
    "rotor_saturated",
)
"""The channels the metrics read, recorded whether or not their traces are kept."""


class StepRecorder:
    """Collects signals per step in chunks, feeds the metrics and keeps decimated traces.

    Chunk buffers are (width, chunk, samples) so that a Fortran-ordered (samples, width)
    signal is copied in as contiguous rows.
    """

    def __init__(
        self,
        model: ClosedLoopModel,
        plan: StepPlan,
        record: Sequence[str],
        record_every: int,
        accumulator: MetricAccumulator,
        trace_target: TraceTarget | None,
    ) -> None:
        samples, channels = model.samples, model.channels
        self.wanted = [name for name in channels if name in {*record, *METRIC_CHANNELS}]
        width = sum(channels[name] for name in self.wanted)
        self.chunk = int(max(16, min(512, 4e6 // max(1, samples * width))))
        self.times = plan.times
        self.stored_index = recorded_points(plan.steps, record_every)
        slices = channel_slices(channels, record)
        self.stored: dict[str, Array] = {}
        if slices:
            traced = sum(channels[name] for name in slices)
            _, traces = batch_traces(trace_target, self.stored_index.size, traced, samples)
            self.stored = {
                name: traces[:, columns].transpose(2, 0, 1) for name, columns in slices.items()
            }
        self.buffers = {
            name: np.empty((channels[name], self.chunk, samples)) for name in self.wanted
        }
        self.target = np.asarray(model.design.simulation.target)
        self.accumulator = accumulator
        self.position = 0
        self.start = 0
        self.cursor = 0

    def add(self, signals: dict[str, Array], frozen: NDArray[np.bool_] | None) -> None:
        for name in self.wanted:
            column = self.buffers[name][:, self.position]
            column[...] = signals[name].T
            if frozen is not None:
                column[:, frozen] = np.nan
        self.position += 1
        if self.position == self.chunk:
            self.flush()

    def flush(self) -> None:
        count = self.position
        if count == 0:
            return
        # (samples, count, width) views of channel-major buffers: the reductions over the time
        # axis then run with the samples contiguous, faster than on a C-ordered copy
        part = {name: self.buffers[name][:, :count].transpose(2, 1, 0) for name in self.wanted}
        self.accumulator.update(
            self.times[self.start : self.start + count],
            self.target - part["attitude"],
            part["torque"],
            part["estimation_error"],
            part["rate_tracking_error"],
            part.get("rotor_speed"),
            part.get("rotor_saturated"),
        )
        index = self.stored_index
        select = index[(index >= self.start) & (index < self.start + count)]
        for name, array in self.stored.items():
            array[:, self.cursor : self.cursor + select.size] = part[name][:, select - self.start]
        self.cursor += select.size
        self.start += count
        self.position = 0
