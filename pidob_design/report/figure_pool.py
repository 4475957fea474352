"""Draw the figures of several sections at once, in forked worker processes, when cores are free.

Matplotlib draws on one core; a report's sections draw their figures independently of one
another, so a report built alone can spread them over the cores it may use. The figures are the
same bytes either way (:func:`pidob_design.report.figures.finish` is deterministic), and they
come back in the order of the tasks. A report built inside a worker of
:func:`pidob_design.report.builder.build_reports` draws serially: its siblings already keep the
other cores busy, and a daemonic process may not start children.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence

from pidob_design.report.figures import Figure, report_style

__all__ = ["FigureTask", "draw_tasks", "free_cores"]

FigureTask = Callable[[], Sequence[Figure]]
"""Draws the figures of one section (called inside :func:`report_style`)."""

_TASKS: tuple[FigureTask, ...] = ()
"""The tasks of the pool being run; forked workers inherit them and receive only an index."""


def free_cores() -> int:
    """How many processes this one may draw figures in: 1 inside a daemonic worker or without fork.

    Returns
    -------
    int
        The number of CPUs this process may run on (at least 1).
    """
    if multiprocessing.current_process().daemon:
        return 1
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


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
        Processes to draw in; 1 (or a single task) draws here, one task after the other.

    Returns
    -------
    list of list of Figure
        ``result[i]`` holds the figures of ``tasks[i]``.
    """
    global _TASKS
    count = min(workers, len(tasks))
    if count <= 1:
        with report_style():
            return [list(task()) for task in tasks]
    _TASKS = tuple(tasks)
    try:
        with multiprocessing.get_context("fork").Pool(count) as pool:
            return pool.map(_draw, range(len(tasks)), chunksize=1)
    finally:
        _TASKS = ()
