"""Sections computed in a forked process beside the others.

Reference: the same computation run in this process (the outcome must be the same, and a
report's ``results.json`` the same bytes, whether a section ran beside the others or not).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import Design, load_design
from pidob_design.errors import PidobError, UsageError
from pidob_design.report.background import BackgroundCompute
from pidob_design.report.builder import Stopwatch
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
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


# ----------------------------------------------------------------------------- prefetch


def _prefetch_marker(folder: Path) -> Path:
    return folder / "prefetch.pid"


def _section_with_prefetch(folder: Path, wait: float) -> Section:
    """A section whose prefetch says where it runs and then outlives the report."""

    def prefetch(design: Design) -> None:
        _prefetch_marker(folder).write_text(str(os.getpid()))
        time.sleep(60.0)

    def compute(inputs: SectionInputs) -> SectionOutcome:
        deadline = time.monotonic() + wait
        while not _prefetch_marker(folder).exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        return SectionOutcome({"prefetched": _prefetch_marker(folder).exists()})

    return Section(
        key="prefetching",
        title="Prefetching",
        compute=compute,
        render=lambda results, context: None,
        prefetch=prefetch,
    )


PREFETCHING = """
import json, os, sys
from pathlib import Path
from pidob_design.design import load_design
from pidob_design.report.builder import Stopwatch, compute_report
from tests.test_report_background import _section_with_prefetch

folder = Path(sys.argv[1])
section = _section_with_prefetch(folder, wait=float(sys.argv[2]))
computed = compute_report(
    load_design("paper"), Stopwatch("t", None), sections=[section], companions=()
)
print(json.dumps(computed.outcomes["prefetching"].results))
"""


@pytest.mark.parametrize("cache", ["cache-on", "cache-off"])
def test_a_prefetch_runs_beside_the_sections_and_ends_with_them(
    cache: str, tmp_path: Path, repository: Path
) -> None:
    """Beside: the section sees the prefetch's mark while it computes, written by another
    process; it ends with the computation. With the cache off it has nowhere to keep its
    result, and does not run. (In a fresh process: this one may run threads, and then forks
    nothing.)"""
    environment = dict(
        os.environ, **{CACHE_ENVIRONMENT: "" if cache == "cache-off" else str(tmp_path)}
    )
    wait = "20" if cache == "cache-on" else "1"
    finished = subprocess.run(
        [sys.executable, "-c", PREFETCHING, str(tmp_path), wait],
        capture_output=True,
        text=True,
        cwd=repository,
        env=environment,
        timeout=120,
        check=True,
    )
    assert json.loads(finished.stdout) == {"prefetched": cache == "cache-on"}
    if cache == "cache-on":
        process = int(_prefetch_marker(tmp_path).read_text())
        with pytest.raises(ProcessLookupError):
            os.kill(process, 0)  # stopped once the sections were computed
