"""Percentile envelopes over samples, computed by one sort per time column.

A Monte Carlo run keeps, for each recorded time and axis, the percentiles of a trace over the
surviving samples. :func:`numpy.percentile` along the sample axis moves that axis last, copies
the array and runs one selection per requested order statistic. Here the traces already lie
samples-last, one row per time and axis (:mod:`pidob_design.sim.trace_buffer`), and every row
is sorted in place (numpy's vectorised sort). The percentiles are then read from the sorted
columns with numpy's own "linear" rule (Hyndman and Fan's method 7, docs/theory.md §15),
evaluated in the same floating-point order, so the result equals :func:`numpy.percentile` to
the bit.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["percentiles_over_samples", "sorted_percentiles", "survivor_percentiles"]

Array = NDArray[np.float64]


def sorted_percentiles(ordered: Array, percentiles: Sequence[float]) -> Array:
    """Percentiles along the last axis of an array already sorted along it.

    Parameters
    ----------
    ordered : ndarray, shape (columns, n)
        Each row sorted ascending and free of NaN; ``n ≥ 1``.
    percentiles : sequence of float
        Percentiles in [0, 100].

    Returns
    -------
    ndarray, shape (len(percentiles), columns)
        Equal to the bit to ``numpy.percentile(ordered, percentiles, axis=1)``: numpy's
        virtual index (n − 1)·q, its floor and the next index (both the last sample from the
        last index on), and numpy's two-sided linear interpolation (from the lower neighbour
        below γ = ½, from the upper one from γ = ½ on).
    """
    count = ordered.shape[-1]
    quantiles = np.true_divide(np.asarray(percentiles, dtype=float), 100)
    if not np.all((quantiles >= 0.0) & (quantiles <= 1.0)):
        raise ValueError("percentiles must be in the range [0, 100]")
    virtual = (count - 1) * quantiles
    previous = np.floor(virtual)
    gamma = (virtual - previous)[:, None]
    previous = previous.astype(np.intp)
    following = previous + 1
    last = virtual >= count - 1
    previous[last] = following[last] = count - 1
    below = ordered[:, previous].T
    above = ordered[:, following].T
    difference = above - below
    result = np.add(below, difference * gamma)
    np.subtract(above, difference * (1 - gamma), out=result, where=gamma >= 0.5)
    return result


def survivor_percentiles(
    traces: Array, survivors: NDArray[np.bool_], percentiles: Sequence[float]
) -> Array:
    """Percentiles over the surviving samples of traces held samples-last.

    Parameters
    ----------
    traces : ndarray, shape (points, width, samples)
        C-contiguous (:mod:`pidob_design.sim.trace_buffer`). When every sample survives its
        rows are sorted in place, so the caller gives up the array; otherwise the survivors
        are copied out first.
    survivors : ndarray of bool, shape (samples,)
        The samples to take the percentiles over.
    percentiles : sequence of float
        Percentiles in [0, 100].

    Returns
    -------
    ndarray, shape (len(percentiles), points, width)
        Equal to the bit to ``numpy.percentile(traces[:, :, survivors], percentiles, axis=2)``;
        a row holding NaN is taken by :func:`numpy.nanpercentile` (NaN where all are NaN), and
        everything is NaN when no sample survived.
    """
    points, width, _ = traces.shape
    count = int(np.count_nonzero(survivors))
    if count == 0:
        return np.full((len(percentiles), points, width), np.nan)
    rows = traces if count == survivors.size else traces[:, :, survivors]
    columns = rows.reshape(points * width, count)
    columns.sort(axis=1)
    with_nan = np.isnan(columns[:, -1])  # NaN sorts last
    if not with_nan.any():
        result = sorted_percentiles(columns, percentiles)
    else:
        result = np.empty((len(percentiles), points * width))
        finite = ~with_nan
        result[:, finite] = sorted_percentiles(columns[finite], percentiles)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="All-NaN slice", category=RuntimeWarning)
            result[:, with_nan] = np.nanpercentile(columns[with_nan], percentiles, axis=1)
    return result.reshape(len(percentiles), points, width)


def percentiles_over_samples(values: Array, percentiles: Sequence[float]) -> Array:
    """Percentiles along axis 0 (the samples) of ``values``, NaN ignored.

    Returns
    -------
    ndarray, shape (len(percentiles), *values.shape[1:])
        Equal to the bit to ``numpy.nanpercentile(values, percentiles, axis=0)``, by
        :func:`survivor_percentiles` on a samples-last copy.
    """
    values = np.asarray(values, dtype=float)
    rest = values.shape[1:]
    rows = np.ascontiguousarray(np.moveaxis(values, 0, -1)).reshape(1, -1, values.shape[0])
    result = survivor_percentiles(rows, np.ones(values.shape[0], dtype=bool), percentiles)
    return result.reshape(len(percentiles), *rest)
