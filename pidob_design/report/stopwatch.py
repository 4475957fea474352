"""Stage timing of a report build: each stage timed, announced by one progress line.

A report's stages are timed by a :class:`Stopwatch`, wall and CPU time (this process and its
finished children), and announced as they end; the lines of reports building in parallel
processes never run into each other (:func:`stderr_progress`).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["ProgressCallback", "StageTiming", "Stopwatch", "stderr_progress"]

ProgressCallback = Callable[[str], None]


def stderr_progress(line: str) -> None:
    """Print one progress line on stderr (the CLI's default).

    The line and its newline go out in one write, so that the lines of reports building in
    parallel processes never run into each other.
    """
    sys.stderr.write(line + "\n")
    sys.stderr.flush()


@dataclass(frozen=True)
class StageTiming:
    """Wall and CPU time of one stage, in s (CPU of this process and its figure workers).

    ``in_parallel`` marks a stage computed in another process beside the others: its time is
    not on the report's own path.
    """

    stage: str
    seconds: float
    cpu_seconds: float = 0.0
    in_parallel: bool = False


def _cpu_seconds() -> float:
    """CPU time of this process and of its finished children (figure workers), in s."""
    times = os.times()
    return time.process_time() + times.children_user + times.children_system


class Stopwatch:
    """Times named stages and announces each one as it ends.

    Parameters
    ----------
    label : str
        Prefix of the progress lines (the design's slug).
    progress : callable or None
        Receives one line per stage; ``None`` is silent.
    """

    def __init__(self, label: str, progress: ProgressCallback | None) -> None:
        self.label = label
        self.progress = progress
        self.timings: list[StageTiming] = []

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the body as stage ``name``."""
        start, cpu = time.perf_counter(), _cpu_seconds()
        yield
        self.record(name, time.perf_counter() - start, _cpu_seconds() - cpu)

    def record(
        self, name: str, seconds: float, cpu_seconds: float, *, in_parallel: bool = False
    ) -> None:
        """Record and announce a stage (one timed elsewhere, such as in a background
        process, with ``in_parallel``), s."""
        self.timings.append(StageTiming(name, seconds, cpu_seconds, in_parallel))
        if self.progress is not None:
            self.progress(
                f"report {self.label}: {name:<26} {seconds:6.2f} s  (cpu {cpu_seconds:5.2f} s)"
            )
