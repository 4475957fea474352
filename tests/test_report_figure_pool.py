"""Figures drawn in worker processes (pidob_design.report.figure_pool): same bytes, same order."""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Callable

import numpy as np
import pytest

from pidob_design.report.figure_pool import draw_tasks, free_cores
from pidob_design.report.figures import Figure, finish, new_figure

pytestmark = pytest.mark.skipif(
    "fork" not in multiprocessing.get_all_start_methods(), reason="needs the fork start method"
)


def _section(seed: int, count: int) -> Callable[[], list[Figure]]:
    """A stand-in for a section's figure function: ``count`` seeded random figures."""

    def draw() -> list[Figure]:
        rng = np.random.default_rng(seed)
        drawn = []
        for index in range(count):
            figure, grid = new_figure(1, 1, height=1.6)
            grid[0, 0].semilogx(np.logspace(-1, 2, 40), rng.normal(size=40), label="trace")
            grid[0, 0].set_title(f"section {seed}, figure {index}")
            drawn.append(finish(figure, f"s{seed}-f{index}", "caption", "alt"))
        return drawn

    return draw


TASKS = [_section(seed, count) for seed, count in ((1, 2), (2, 1), (3, 3), (4, 1))]


@pytest.mark.parametrize("workers", [2, 3], ids=["two-workers", "three-workers"])
def test_pool_draws_the_same_bytes_in_task_order(workers: int) -> None:
    serial = draw_tasks(TASKS, workers=1)
    pooled = draw_tasks(TASKS, workers=workers)
    assert [[item.key for item in drawn] for drawn in pooled] == [
        ["s1-f0", "s1-f1"],
        ["s2-f0"],
        ["s3-f0", "s3-f1", "s3-f2"],
        ["s4-f0"],
    ]
    assert [[(item.svg, item.png) for item in drawn] for drawn in pooled] == [
        [(item.svg, item.png) for item in drawn] for drawn in serial
    ]


def test_an_error_in_a_worker_reaches_the_caller() -> None:
    def broken() -> list[Figure]:
        raise ValueError("figure data missing")

    with pytest.raises(ValueError, match="figure data missing"):
        draw_tasks([TASKS[1], broken], workers=2)


def _report_cores(queue: multiprocessing.Queue) -> None:
    queue.put(free_cores())


def test_free_cores_is_one_inside_a_daemonic_worker() -> None:
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    process = context.Process(target=_report_cores, args=(queue,), daemon=True)
    process.start()
    inside = queue.get(timeout=30)
    process.join()
    assert inside == 1
    available = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert 1 <= free_cores() <= available


@pytest.mark.parametrize(
    ("elsewhere", "expected"),
    [(0, "all"), (1, "all but one"), (64, "one")],
    ids=["idle", "one-busy", "all-busy"],
)
def test_free_cores_counts_what_runs_now(monkeypatch, elsewhere, expected) -> None:
    """Reference: the CPUs this process may use less the tasks running elsewhere now."""
    from pidob_design.report import background, figure_pool

    monkeypatch.setattr(figure_pool, "_runnable_elsewhere", lambda: elsewhere)
    monkeypatch.setattr(background.threading, "active_count", lambda: 1)  # a lone thread
    available = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    wanted = {"all": available, "all but one": max(1, available - 1), "one": 1}[expected]
    assert free_cores() == wanted


def test_runnable_tasks_are_read_from_proc_loadavg(monkeypatch, tmp_path) -> None:
    """Reference: the fourth field of /proc/loadavg, "running/total" (proc(5))."""
    from pidob_design.report import figure_pool

    sample = tmp_path / "loadavg"
    sample.write_text("0.50 0.40 0.30 3/345 12345\n", encoding="ascii")
    real_path = figure_pool.Path
    monkeypatch.setattr(
        figure_pool, "Path", lambda name: sample if name == "/proc/loadavg" else real_path(name)
    )
    assert figure_pool._runnable_elsewhere() == 2  # this process is one of the three
    sample.write_text("garbled\n", encoding="ascii")
    assert figure_pool._runnable_elsewhere() is None


def test_free_cores_is_one_while_other_threads_run(monkeypatch) -> None:
    """A fork copies only the calling thread; with others alive nothing is forked."""
    import threading

    from pidob_design.report import figure_pool

    monkeypatch.setattr(figure_pool, "_runnable_elsewhere", lambda: 0)
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        assert free_cores() == 1
    finally:
        release.set()
        other.join()


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _termination_handler() -> list[Figure]:
    """A task that reports, as its caption, what SIGTERM does in the worker."""
    handler = signal.getsignal(signal.SIGTERM)
    state = "default" if handler is signal.SIG_DFL else "inherited"
    return [Figure(key=f"worker-{os.getpid()}", caption=state, alt="", svg=b"", png=b"")]


def test_workers_end_quietly_on_sigterm() -> None:
    """The pool ends idle workers with SIGTERM: an inherited handler that raises (the CLI's)
    would print a traceback from each."""
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        drawn = draw_tasks([_termination_handler, _termination_handler], workers=2)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert [figure.caption for figures in drawn for figure in figures] == ["default", "default"]


def _where(index: int) -> Callable[[], list[Figure]]:
    """A task of 50 ms that says which process drew it."""

    def draw() -> list[Figure]:
        time.sleep(0.05)
        return [Figure(key=f"t{index}", caption=str(os.getpid()), alt="", svg=b"", png=b"")]

    return draw


@pytest.mark.parametrize(
    ("free", "first_helped", "most_helped"),
    [
        pytest.param([1], None, 0, id="no-core-free"),
        pytest.param([2], 5, 5, id="a-core-free-throughout"),
        pytest.param([1, 1, 2], 5, 3, id="a-core-freed-before-the-third-task"),
    ],
)
def test_one_worker_takes_a_helper_from_the_last_task_while_a_core_is_free(
    monkeypatch: pytest.MonkeyPatch, free: list[int], first_helped: int | None, most_helped: int
) -> None:
    """Asked before each task drawn here: the helper draws from the last task down, one at a
    time, and the results come back in task order whoever drew them."""
    answers = iter(free + [free[-1]] * 10)
    monkeypatch.setattr("pidob_design.report.figure_pool.free_cores", lambda: next(answers))
    drawn = draw_tasks([_where(index) for index in range(6)], workers=1)
    assert [figures[0].key for figures in drawn] == [f"t{index}" for index in range(6)]
    here = str(os.getpid())
    helped = [index for index, figures in enumerate(drawn) if figures[0].caption != here]
    assert helped == list(range(6 - len(helped), 6))  # a block of the last tasks
    assert len(helped) <= most_helped
    assert (helped[-1] if helped else None) == first_helped


def test_an_error_in_the_helper_reaches_the_caller(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken() -> list[Figure]:
        raise ValueError("figure data missing")

    monkeypatch.setattr("pidob_design.report.figure_pool.free_cores", lambda: 2)
    with pytest.raises(RuntimeError, match="figure data missing"):
        draw_tasks([TASKS[1], broken], workers=1)
