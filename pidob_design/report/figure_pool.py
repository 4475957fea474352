"""Draw the figures of several sections at once, in forked worker processes, when cores are free.

Matplotlib draws on one core; a report's sections draw their figures independently of one
another, so a report built alone can spread them over the cores it may use. The figures are the
same bytes either way (:func:`pidob_design.report.figures.finish` is deterministic), and they
come back in the order of the tasks. A report built inside a worker of
:func:`pidob_design.report.builder.build_reports` draws serially while its siblings keep the
other cores busy; should a sibling end meanwhile, a helper process takes the remaining tasks
from the last while this one goes on from the first.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

from pidob_design.report.background import BackgroundCompute, available_cpus, may_fork
from pidob_design.report.figures import Figure, report_style

__all__ = ["FigureTask", "draw_tasks", "free_cores"]

FigureTask = Callable[[], Sequence[Figure]]
"""Draws the figures of one section (called inside :func:`report_style`)."""

_LOAD_AVERAGE_WINDOW = 60.0
"""Time constant of the one-minute load average, s."""

_TASKS: tuple[FigureTask, ...] = ()
"""The tasks of the pool being run; forked workers inherit them and receive only an index."""


def _runnable_elsewhere() -> int | None:
    """Tasks running or ready to run now besides this one (Linux ``/proc/loadavg``), or None."""
    try:
        fields = Path("/proc/loadavg").read_text(encoding="ascii").split()
        runnable = int(fields[3].split("/")[0])
    except (OSError, IndexError, ValueError, UnicodeDecodeError):
        return None
    return max(0, runnable - 1)  # this process runs while it reads the file


def free_cores() -> int:
    """How many processes this one may compute or draw in, counting itself.

    The CPUs this process may run on, less those busy with other work: the tasks running or
    ready to run at this moment where Linux tells them (``/proc/loadavg``), else the one-minute
    load average. The moment matters more than the minute's average, which still counts
    commands that have ended. The load average also counts this process's own recent running;
    that share is estimated from its CPU time as the average accumulates it (an exponential
    average of time constant 60 s), so an otherwise idle machine counts every CPU free. 1
    inside a daemonic worker, where processes cannot be forked, and while this process runs
    other threads (a fork copies only the calling thread, and a lock another thread holds
    would stay locked in the child).

    Returns
    -------
    int
        At least 1, at most the number of CPUs available to this process.
    """
    if not may_fork():
        return 1
    cpus = available_cpus()
    busy_elsewhere: float | None = _runnable_elsewhere()
    if busy_elsewhere is None:
        own_share = 1.0 - math.exp(-time.process_time() / _LOAD_AVERAGE_WINDOW)
        try:
            busy_elsewhere = max(0.0, os.getloadavg()[0] - own_share)
        except OSError:  # no load average on this platform
            busy_elsewhere = 0.0
    return max(1, min(cpus, math.floor(cpus - busy_elsewhere + 0.5)))


def _default_termination() -> None:
    """Worker start-up: SIGTERM ends the worker quietly.

    A worker inherits the handler of the process that forked it (the CLI turns SIGTERM into
    KeyboardInterrupt, to clean up a staging folder it does not own here); the pool ends its
    idle workers with SIGTERM, which would then print a traceback.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _draw(index: int) -> list[Figure]:
    with report_style():
        return list(_TASKS[index]())


def draw_tasks(tasks: Sequence[FigureTask], workers: int = 1) -> list[list[Figure]]:
    """Run every task and return their figures, task by task in the given order.

    Parameters
    ----------
    tasks : sequence of callable
        One per section; each returns that section's figures.
    workers : int
        Processes to draw in; 1 (or a single task) draws here, one task after the other, and
        in a helper too from when a core is free (:func:`free_cores`, asked before each task).

    Returns
    -------
    list of list of Figure
        ``result[i]`` holds the figures of ``tasks[i]``.
    """
    global _TASKS
    count = min(workers, len(tasks))
    if count <= 1:
        return _draw_with_a_helper(tasks)
    _TASKS = tuple(tasks)
    try:
        context = multiprocessing.get_context("fork")
        with context.Pool(count, initializer=_default_termination) as pool:
            return pool.map(_draw, range(len(tasks)), chunksize=1)
    finally:
        _TASKS = ()


def _draw_with_a_helper(tasks: Sequence[FigureTask]) -> list[list[Figure]]:
    """Draw the tasks here from the first; while a core is free, a forked helper draws them
    one at a time from the last. Results in the order of the tasks."""
    global _TASKS
    drawn: dict[int, list[Figure]] = {}
    helper: tuple[int, BackgroundCompute] | None = None
    front, back = 0, len(tasks) - 1
    _TASKS = tuple(tasks)
    try:
        with report_style():
            while front <= back:
                if helper is None and front < back and free_cores() >= 2:
                    helper = (back, BackgroundCompute(partial(_draw, back)))
                    back -= 1
                drawn[front] = list(tasks[front]())
                front += 1
                if helper is not None and (helper[1].ready() or front > back):
                    index, running = helper
                    helper = None
                    drawn[index] = running.result().value
    finally:
        if helper is not None:
            helper[1].cancel()
        _TASKS = ()
    return [drawn[index] for index in range(len(tasks))]
