"""Sections computed in a forked process beside the others.

Reference: the same computation run in this process (the outcome must be the same, and a
report's ``results.json`` the same bytes, whether a section ran beside the others or not).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.errors import PidobError, UsageError
from pidob_design.report.background import BackgroundCompute
from pidob_design.report.builder import Stopwatch
from tests.report_support import compute_sections

SHORT = ["simulation.duration=1.5", "simulation.transient=1.0", "montecarlo.samples=4"]


def _square_sum(count: int) -> int:
    return sum(value * value for value in range(count))


def _refuse() -> None:
    raise UsageError("gains: k2 must be positive")


def _crash() -> None:
    raise ZeroDivisionError("a bug")


def test_the_value_comes_back_with_its_cost():
    done = BackgroundCompute(lambda: _square_sum(20_000)).result()
    assert done.value == _square_sum(20_000)
    assert done.seconds >= 0.0 and done.cpu_seconds >= 0.0


@pytest.mark.parametrize(
    ("compute", "error", "text"),
    [
        (_refuse, PidobError, "gains: k2 must be positive"),
        (_crash, RuntimeError, "ZeroDivisionError"),
    ],
    ids=["refused-input", "bug"],
)
def test_failures_come_back_as_errors(compute, error, text):
    with pytest.raises(error, match=text):
        BackgroundCompute(compute).result()


def test_a_cancelled_computation_stops():
    # a SIGTERM handler that only returns (as some libraries install) must not keep it alive
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: None)
    try:
        running = BackgroundCompute(lambda: time.sleep(600))
    finally:
        signal.signal(signal.SIGTERM, previous)
    running.cancel()
    assert not running._process.is_alive()
    assert running._process.exitcode == -signal.SIGTERM  # ended by the signal itself


ORPHAN = """
import os, sys, time
from pidob_design.report.background import BackgroundCompute

def large():
    time.sleep(0.5)
    return bytes(4_000_000)  # far more than a pipe holds

running = BackgroundCompute(large)
print(running._process.pid, flush=True)
os._exit(0)  # the parent dies as if killed: no clean-up, nobody reads the pipe
"""


def test_a_computation_whose_parent_died_ends():
    with subprocess.Popen(
        [sys.executable, "-c", ORPHAN], stdout=subprocess.PIPE, text=True
    ) as parent:
        assert parent.stdout is not None
        child = int(parent.stdout.readline())  # the orphan keeps the pipe: read one line only
        assert parent.wait(timeout=60) == 0
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return  # ended (it was no child of this process, so nothing is left to reap)
        time.sleep(0.1)
    os.kill(child, signal.SIGKILL)
    pytest.fail("the orphaned computation blocked on its pipe instead of ending")


@pytest.mark.slow
def test_the_flight_beside_the_others_gives_the_same_results():
    design = load_design("paper", SHORT)
    reports = {}
    for workers in (1, 2):
        stopwatch = Stopwatch("t", None)
        reports[workers] = compute_sections(
            design, ("model", "independent_plant"), stopwatch=stopwatch, workers=workers
        )
        stages = [timing.stage for timing in stopwatch.timings]
        flight = "rotorpy flight (in parallel)" if workers == 2 else "rotorpy flight"
        assert flight in stages
        parallel = [timing.stage for timing in stopwatch.timings if timing.in_parallel]
        assert parallel == ([flight] if workers == 2 else [])
        assert ("rotorpy flight (waiting)" in stages) == (workers == 2)
        assert ("rotorpy flight" in stages) == (workers == 1)  # computed once, not twice
    assert reports[2].results_text == reports[1].results_text
    flown = reports[2].outcomes["independent_plant"].artifacts.flight
    alone = reports[1].outcomes["independent_plant"].artifacts.flight
    np.testing.assert_array_equal(flown.attitude, alone.attitude)
