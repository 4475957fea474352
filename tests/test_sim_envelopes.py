"""Percentiles over samples from sorted rows.

Reference: :func:`numpy.percentile` and :func:`numpy.nanpercentile` ("linear" method, Hyndman
and Fan's method 7), compared to the bit (tolerance 0).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pidob_design.sim.envelopes import (
    percentiles_over_samples,
    sorted_percentiles,
    survivor_percentiles,
)

ENVELOPE = (0.0, 5.0, 50.0, 95.0, 100.0)
FINE = (0.0, 1.0, 2.5, 10.0, 25.0, 33.3, 50.0, 66.7, 75.0, 90.0, 97.5, 99.0, 100.0)


@pytest.mark.parametrize("count", [1, 2, 3, 7, 20, 21, 100, 101, 1000], ids=lambda n: f"n{n}")
@pytest.mark.parametrize("percentiles", [ENVELOPE, FINE, (12.5,)], ids=["envelope", "fine", "one"])
@pytest.mark.parametrize("values", ["normal", "ties", "subnormal-scale"])
def test_sorted_rows_give_numpy_percentile_to_the_bit(count, percentiles, values):
    rng = np.random.default_rng(count)
    data = rng.standard_normal((40, count))
    if values == "ties":
        data = np.round(data, 1)
    elif values == "subnormal-scale":
        data *= 1e-300
    expected = np.percentile(data, percentiles, axis=1)
    actual = sorted_percentiles(np.sort(data, axis=1), percentiles)
    np.testing.assert_array_equal(actual, expected)


def _traces(rng, samples=30, points=9, width=6):
    return rng.standard_normal((points, width, samples))


def test_survivors_only_with_numpy_as_reference():
    rng = np.random.default_rng(5)
    traces = _traces(rng)
    survivors = rng.random(traces.shape[2]) > 0.3
    expected = np.percentile(traces[:, :, survivors], ENVELOPE, axis=2)
    actual = survivor_percentiles(traces.copy(), survivors, ENVELOPE)
    np.testing.assert_array_equal(actual, expected)


def test_all_survive_sorts_in_place_and_matches_numpy():
    rng = np.random.default_rng(6)
    traces = _traces(rng)
    expected = np.percentile(traces, ENVELOPE, axis=2)
    actual = survivor_percentiles(traces, np.ones(traces.shape[2], bool), ENVELOPE)
    np.testing.assert_array_equal(actual, expected)
    assert np.all(np.diff(traces, axis=2) >= 0)  # the caller gave the array up


def test_rows_with_nan_follow_nanpercentile():
    rng = np.random.default_rng(7)
    traces = _traces(rng)
    traces[2, 1, 4] = np.nan
    traces[3, 0, :] = np.nan
    survivors = np.ones(traces.shape[2], bool)
    with pytest.warns(RuntimeWarning, match="All-NaN"):
        expected = np.nanpercentile(traces, ENVELOPE, axis=2)
    actual = survivor_percentiles(traces.copy(), survivors, ENVELOPE)
    np.testing.assert_array_equal(actual, expected)
    assert np.isnan(actual[:, 3, 0]).all() and np.isfinite(actual[:, 2, 1]).all()


def test_no_survivor_gives_nan():
    traces = _traces(np.random.default_rng(8))
    actual = survivor_percentiles(traces, np.zeros(traces.shape[2], bool), ENVELOPE)
    assert actual.shape == (len(ENVELOPE), *traces.shape[:2]) and np.isnan(actual).all()


@pytest.mark.parametrize("percentiles", [(-1.0,), (50.0, 100.5), (float("nan"),)],
                         ids=["below", "above", "nan"])  # fmt: skip
def test_percentiles_outside_0_to_100_are_refused_as_numpy_does(percentiles):
    ordered = np.sort(np.random.default_rng(9).standard_normal((4, 10)), axis=1)
    with pytest.raises(ValueError, match=r"range \[0, 100\]"):
        np.percentile(ordered, percentiles, axis=1)  # the reference refuses them too
    with pytest.raises(ValueError, match=r"range \[0, 100\]"):
        sorted_percentiles(ordered, percentiles)


@pytest.mark.parametrize("with_nan", [False, True], ids=["finite", "with-nan"])
def test_percentiles_over_samples_equal_numpy_nanpercentile_to_the_bit(with_nan: bool) -> None:
    """The fast path without NaN must give numpy.nanpercentile's numbers exactly (reference:
    numpy.nanpercentile, linear interpolation, column by column)."""
    values = np.random.default_rng(11).normal(size=(257, 40, 3))
    if with_nan:
        values[::7, 3, 1] = np.nan
        values[:, 5, 2] = np.nan
    percentiles = (5.0, 50.0, 95.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        reference = np.nanpercentile(values, percentiles, axis=0)
    np.testing.assert_array_equal(percentiles_over_samples(values, percentiles), reference)
