"""Trace arrays shared by batches: points kept, channel columns and a batch's target.

References: the engines' own fresh trace arrays (a batch written into a shared target must
give the same traces to the bit), and the compiled kernel's signal offsets.
"""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design.loader import load_design
from pidob_design.errors import UsageError
from pidob_design.sim import engine
from pidob_design.sim.closedloop import CHANNELS
from pidob_design.sim.compiled_engine import _offsets
from pidob_design.sim.engine import simulate_batch
from pidob_design.sim.trace_buffer import (
    TraceTarget,
    batch_traces,
    channel_slices,
    recorded_points,
)

SHORT = ["simulation.duration=1.0", "simulation.transient=0.5", "simulation.step=0.01"]
RECORD = ("attitude", "estimation_error")


@pytest.mark.parametrize(
    ("steps", "every", "expected"),
    [(10, 1, list(range(11))), (10, 3, [0, 3, 6, 9, 10]), (10, 20, [0, 10])],
    ids=["all", "with-last", "first-and-last"],
)
def test_recorded_points_keep_every_nth_and_the_last(steps, every, expected):
    assert recorded_points(steps, every).tolist() == expected


@pytest.mark.parametrize(
    "record", [RECORD, ("torque", "attitude", "rates"), tuple(CHANNELS)], ids=["mc", "three", "all"]
)
def test_channel_columns_match_the_kernel_offsets(record):
    wanted = [name for name in CHANNELS if name in record]
    offsets, kernel_slices = _offsets(wanted)
    assert channel_slices(CHANNELS, record) == kernel_slices
    # every kept trace column is fed by exactly one signal column, in the slices' order
    kept = offsets[offsets >= 0]
    assert kept.tolist() == list(range(sum(CHANNELS[name] for name in wanted)))


def _batches(design, epsilon, target_of):
    first = simulate_batch(design, epsilon[:3], record=RECORD, record_every=4,
                           trace_target=target_of(0))  # fmt: skip
    second = simulate_batch(design, epsilon[3:], record=RECORD, record_every=4,
                            trace_target=target_of(3))  # fmt: skip
    return first, second


@pytest.mark.parametrize("compiled", [True, False], ids=["kernel", "numpy-engine"])
@pytest.mark.parametrize("source", ["paper", "analysis/small-quad.toml"], ids=["paper", "small"])
def test_batches_write_their_columns_of_a_shared_target(monkeypatch, compiled, source):
    if not compiled:
        monkeypatch.setattr(engine, "compiled_unavailable", lambda model: "numpy engine (test)")
    design = load_design(source, SHORT)
    epsilon = np.random.default_rng(3).uniform(-0.2, 0.2, (5, 3))
    alone = simulate_batch(design, epsilon, record=RECORD, record_every=4)
    points = alone.time.size
    shared = np.empty((points, 6, 5))
    first, second = _batches(design, epsilon, lambda column: TraceTarget(shared, column))
    for name, part in channel_slices(CHANNELS, RECORD).items():
        np.testing.assert_array_equal(shared[:, part].transpose(2, 0, 1), alone.traces[name])
        joined = np.concatenate([first.traces[name], second.traces[name]])
        np.testing.assert_array_equal(joined, alone.traces[name])


@pytest.mark.parametrize(
    ("array", "first"),
    [
        (np.empty((101, 6, 5)), 3),  # too few columns after the first
        (np.empty((100, 6, 5)), 0),  # wrong number of points
        (np.empty((101, 3, 5)), 0),  # wrong width
        (np.empty((101, 6, 5), dtype=np.float32), 0),
        (np.empty((5, 6, 101)).transpose(2, 1, 0), 0),  # not C-contiguous
    ],
    ids=["columns", "points", "width", "dtype", "layout"],
)
def test_a_target_that_cannot_hold_the_batch_is_refused(array, first):
    design = load_design("paper", SHORT)
    with pytest.raises(UsageError, match="trace_target"):
        simulate_batch(design, np.zeros((3, 3)), record=RECORD, record_every=1,
                       trace_target=TraceTarget(array, first))  # fmt: skip


def test_a_batch_claims_its_columns_filled_with_nan():
    own, view = batch_traces(None, 4, 6, 3)
    assert own.array.shape == (4, 6, 3) and own.first == 0 and np.isnan(view).all()
    shared = np.zeros((4, 6, 5))
    target, view = batch_traces(TraceTarget(shared, 2), 4, 6, 3)
    assert target.array is shared and np.shares_memory(view, shared)
    assert np.isnan(shared[:, :, 2:]).all() and not np.isnan(shared[:, :, :2]).any()
