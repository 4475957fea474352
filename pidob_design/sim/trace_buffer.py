"""Where a batch keeps its recorded traces: one array, times first and samples contiguous.

Both engines write the decimated traces of a batch into an array of shape
(points, width, samples): one row per recorded time and channel column, the samples of that row
side by side. A batch's :class:`~pidob_design.sim.results.BatchResult` holds
(samples, points, width) views of it. A caller that runs several batches, such as a Monte Carlo
run, can hand every batch a :class:`TraceTarget` in one shared array, so that the traces of all
samples land in place and the percentiles over samples are taken from contiguous rows without a
copy (:mod:`pidob_design.sim.envelopes`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pidob_design.errors import UsageError

__all__ = ["TraceTarget", "batch_traces", "channel_slices", "recorded_points"]


def recorded_points(steps: int, record_every: int) -> NDArray[np.int64]:
    """Indices of the integration points a batch keeps: every ``record_every``-th and the last.

    Examples
    --------
    >>> recorded_points(10, 4).tolist()
    [0, 4, 8, 10]
    """
    return np.unique(np.append(np.arange(0, steps + 1, record_every), steps))


def channel_slices(channels: Mapping[str, int], record: Sequence[str]) -> dict[str, slice]:
    """Columns of each recorded channel in a trace array, in the order of ``channels``.

    Examples
    --------
    >>> channel_slices({"attitude": 3, "rates": 3, "estimation_error": 3},
    ...                ("estimation_error", "attitude"))
    {'attitude': slice(0, 3, None), 'estimation_error': slice(3, 6, None)}
    """
    slices: dict[str, slice] = {}
    used = 0
    for name, width in channels.items():
        if name in record:
            slices[name] = slice(used, used + width)
            used += width
    return slices


@dataclass(frozen=True)
class TraceTarget:
    """Columns ``first … first + samples − 1`` of a shared trace array, for one batch.

    Attributes
    ----------
    array : ndarray, shape (points, width, total)
        C-contiguous float64: ``points`` the size of :func:`recorded_points` for the run, and
        ``width`` the summed widths of the recorded channels (:func:`channel_slices`).
    first : int
        Column of the batch's first sample.
    """

    array: NDArray[np.float64]
    first: int = 0

    def batch(self, points: int, width: int, samples: int) -> NDArray[np.float64]:
        """The batch's (points, width, samples) view, checked against the run's shape."""
        array = self.array
        if (
            array.ndim != 3
            or array.dtype != np.float64
            or not array.flags.c_contiguous
            or not array.flags.writeable
        ):
            raise UsageError("trace_target: expected a writable C-contiguous float64 3-D array")
        if array.shape[:2] != (points, width) or not 0 <= self.first <= array.shape[2] - samples:
            raise UsageError(
                f"trace_target: shape {array.shape} with first column {self.first} cannot hold "
                f"({points}, {width}, {samples})"
            )
        return array[:, :, self.first : self.first + samples]


def batch_traces(
    target: TraceTarget | None, points: int, width: int, samples: int
) -> tuple[TraceTarget, NDArray[np.float64]]:
    """The target a batch writes into and the batch's (points, width, samples) view of it.

    A fresh array of the batch's own when ``target`` is None. The view is filled with NaN, so a
    point the run never reaches stays NaN.
    """
    if target is None:
        target = TraceTarget(np.empty((points, width, samples)))
    view = target.batch(points, width, samples)
    view[...] = np.nan
    return target, view
