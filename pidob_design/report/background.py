"""Compute a long, self-contained section in a forked process while the others compute here.

A report built alone on a machine with a free core can overlap its longest section (the rotorpy
flight) with the rest of the computation. Only a section whose ``compute`` reads the design
alone, not another section's outcome, qualifies (``Section.background``). The forked process
runs the same code on the same inherited state, so the outcome is the one the section would
compute here; it comes back pickled through a pipe, with the wall and CPU time the process
spent. :func:`pidob_design.report.figure_pool.free_cores` decides whether a core is free.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from pidob_design.errors import PidobError

__all__ = ["BackgroundCompute", "BackgroundOutcome", "available_cpus", "may_fork"]


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity where the system tells it), at least 1."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def may_fork() -> bool:
    """Whether this process can fork a :class:`BackgroundCompute` or a pool safely.

    Not without the fork start method, nor inside a daemonic process (it may not have
    children), nor while other threads run (a fork copies only the calling thread, and a lock
    another thread holds would stay locked in the child).
    """
    return (
        "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
        and threading.active_count() == 1
    )


@dataclass(frozen=True)
class BackgroundOutcome:
    """What a background computation returned, and what it cost.

    Attributes
    ----------
    value : object
        The computation's return value.
    seconds, cpu_seconds : float
        Wall and CPU time of the computation in its process, s.
    """

    value: Any
    seconds: float
    cpu_seconds: float


def _run(compute: Callable[[], Any], connection: Any, receiver: Any) -> None:
    # The fork copied the pipe's reading end too. Closed here, it is open in the parent alone,
    # so that if the parent dies the send below fails instead of blocking on a full pipe
    # forever (a result larger than the pipe's buffer, such as a flight).
    receiver.close()
    start, cpu = time.perf_counter(), time.process_time()
    try:
        value = compute()
    except PidobError as error:
        message: tuple[Any, ...] = ("refused", None, str(error))
    except BaseException:  # every failure goes back to the parent
        message = ("crash", None, traceback.format_exc())
    else:
        message = ("ok", value, None)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    with contextlib.suppress(BrokenPipeError):  # the parent has gone: nobody to tell
        connection.send((*message, seconds, cpu))
    connection.close()


@contextlib.contextmanager
def _default_termination() -> Iterator[None]:
    """Fork with SIGTERM's default action: this process's handler (if any) is for its own
    clean-up, and the child must end when :meth:`BackgroundCompute.cancel` signals it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class BackgroundCompute:
    """``compute()`` started in a forked process; :meth:`result` waits for it.

    Parameters
    ----------
    compute : callable
        Takes no argument; its return value must pickle.
    """

    def __init__(self, compute: Callable[[], Any]) -> None:
        context = multiprocessing.get_context("fork")
        self._receiver, sender = context.Pipe(duplex=False)
        self._process = context.Process(
            target=_run, args=(compute, sender, self._receiver), daemon=True
        )
        with _default_termination():
            self._process.start()
        sender.close()

    def ready(self) -> bool:
        """Whether :meth:`result` would return at once (the computation ended, or failed)."""
        return self._receiver.poll() or not self._process.is_alive()

    def result(self) -> BackgroundOutcome:
        """Wait for the computation and return its outcome.

        Raises
        ------
        PidobError
            The computation refused its input (with its message).
        RuntimeError
            It failed otherwise (the message holds its traceback), or its process died.
        """
        try:
            status, payload, text, seconds, cpu = self._receiver.recv()
        except EOFError:
            self._process.join()
            raise RuntimeError(
                f"a background computation died (exit code {self._process.exitcode})"
            ) from None
        finally:
            self._receiver.close()
        self._process.join()
        if status == "refused":
            raise PidobError(text)
        if status == "crash":
            raise RuntimeError(f"a background computation failed:\n{text}")
        return BackgroundOutcome(payload, seconds, cpu)

    def cancel(self) -> None:
        """Stop the computation if it still runs (an interrupted report)."""
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(timeout=10.0)
            if self._process.is_alive():
                self._process.kill()
        self._process.join()
        self._receiver.close()
