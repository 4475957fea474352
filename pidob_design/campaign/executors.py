"""Executors: run campaign chunks in-process, on local cores, or on a dask.distributed cluster.

Every executor has one job: apply a picklable, module-level function to each task and yield
``(task, result)`` pairs *as they complete* (in any order), so that the caller can store each
result the moment it exists. None of them schedules work itself beyond what the standard
library or dask provide.

- :class:`LocalExecutor`: in the calling process, one chunk after another (the default; each
  chunk is already vectorised over its samples).
- :class:`ProcessExecutor`: :class:`concurrent.futures.ProcessPoolExecutor` over the local
  cores, with the ``spawn`` start method (safe with threads, the same on every platform).
- :class:`DaskExecutor`: a :class:`distributed.LocalCluster` when no address is given, or the
  existing scheduler at ``tcp://HOST:PORT``. dask is imported only here, when one is built.
  A worker that dies mid-chunk has its chunk rescheduled by dask; the LocalCluster it builds
  allows :data:`ALLOWED_FAILURES` such losses per chunk (``distributed.scheduler.allowed-
  failures``). A remote scheduler applies its own setting. A cluster left with no workers for
  ``worker_timeout`` seconds stops the campaign with one line; its stored chunks are kept for
  ``--resume``.

Worker processes die with their client: :class:`ProcessExecutor` workers ask Linux to kill
them when their parent dies (``prctl(PR_SET_PDEATHSIG)``) and, everywhere, watch their
parent's pid and exit when it changes.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import ctypes
import itertools
import logging
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, TypeVar

from pidob_design.errors import UsageError
from pidob_design.report.background import available_cpus

__all__ = [
    "ALLOWED_FAILURES",
    "EXECUTOR_NAMES",
    "WORKER_TIMEOUT",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "ProcessExecutor",
    "check_scheduler_address",
    "in_flight",
    "make_executor",
]

Task = TypeVar("Task")
Result = TypeVar("Result")

EXECUTOR_NAMES: tuple[str, ...] = ("local", "processes", "dask")
ALLOWED_FAILURES = 6
"""Worker losses tolerated per chunk on a LocalCluster built here before it is abandoned."""
WORKER_TIMEOUT = 60.0
"""Seconds a dask cluster may have no workers before the campaign stops (default)."""

_PR_SET_PDEATHSIG = 1
_PARENT_POLL = 0.5
_ADDRESS = re.compile(
    r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$"
)


def check_scheduler_address(address: str) -> str:
    """Return ``address`` if it reads as ``[PROTOCOL://]HOST:PORT``, else refuse it.

    Raises
    ------
    UsageError
        Naming ``--scheduler`` and the address.
    """
    match = _ADDRESS.match(address)
    if match is None or not 0 < int(match.group(1)) < 65536:
        raise UsageError(
            f"--scheduler: {address!r} is not a scheduler address; expected "
            "[tcp://]HOST:PORT, e.g. tcp://10.0.0.5:8786"
        )
    return address


def _die_with_parent(parent: int) -> None:
    """Worker initializer: end this process when the process ``parent`` ends."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="pidob-parent-watch", daemon=True).start()


class Executor(Protocol):
    """What the campaign runner needs from an executor."""

    name: str
    workers: int

    def run(
        self, function: Callable[[Task], Result], tasks: Sequence[Task]
    ) -> Iterator[tuple[Task, Result]]:
        """Yield ``(task, function(task))`` for every task, in completion order."""
        ...

    def close(self) -> None:
        """Release processes, clients and clusters."""
        ...


class _Closing:
    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release resources (nothing to release by default)."""


class LocalExecutor(_Closing):
    """Run chunks one after another in the calling process."""

    name = "local"
    workers = 1

    def run(
        self, function: Callable[[Task], Result], tasks: Sequence[Task]
    ) -> Iterator[tuple[Task, Result]]:
        """Yield ``(task, function(task))`` in task order."""
        for task in tasks:
            yield task, function(task)


class ProcessExecutor(_Closing):
    """Run chunks on a pool of local worker processes.

    Parameters
    ----------
    workers : int, optional
        Number of processes; default: the CPUs available to this process.
    """

    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or available_cpus()
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_die_with_parent,
            initargs=(os.getpid(),),
        )

    def run(
        self, function: Callable[[Task], Result], tasks: Sequence[Task]
    ) -> Iterator[tuple[Task, Result]]:
        """Keep :func:`in_flight` tasks submitted and yield results as they complete.

        Raises
        ------
        UsageError
            If a worker process died (completed chunks are already stored; ``--resume``).
        """
        waiting = iter(tasks)
        futures: dict[concurrent.futures.Future, Task] = {}

        def submit() -> None:
            for task in itertools.islice(waiting, in_flight(self.workers) - len(futures)):
                futures[self._pool.submit(function, task)] = task

        submit()
        try:
            while futures:
                done, _ = concurrent.futures.wait(
                    futures, return_when=concurrent.futures.FIRST_COMPLETED
                )
                for future in done:
                    task = futures.pop(future)
                    try:
                        result = future.result()
                    except concurrent.futures.process.BrokenProcessPool:
                        raise UsageError(
                            "a worker process died; completed chunks are stored, "
                            "rerun with --resume"
                        ) from None
                    yield task, result
                submit()
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        """Shut the pool down, cancelling chunks that have not started."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(_Closing):
    """Run chunks on dask.distributed.

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing scheduler, e.g. ``"tcp://10.0.0.5:8786"``. Without one a
        :class:`distributed.LocalCluster` of worker processes is started and closed here.
    workers : int, optional
        Worker processes of the LocalCluster (one thread each); default: the CPUs available.
        Ignored with ``scheduler``.
    client : distributed.Client, optional
        Use this client (for example one already open in a notebook); it is not closed.
    connect_timeout : str
        How long to try reaching ``scheduler``, as a dask time string.
    worker_timeout : float
        Seconds the cluster may have no workers before :meth:`run` stops with a
        :class:`~pidob_design.errors.UsageError`.
    """

    name = "dask"

    def __init__(
        self,
        scheduler: str | None = None,
        workers: int | None = None,
        *,
        client: Any = None,
        connect_timeout: str = "10s",
        worker_timeout: float = WORKER_TIMEOUT,
    ) -> None:
        if not worker_timeout > 0:
            raise UsageError(f"--worker-timeout: must be positive, got {worker_timeout}")
        self.worker_timeout = float(worker_timeout)
        try:
            import dask
            import distributed
        except ImportError:
            raise UsageError(
                "--executor dask needs dask.distributed: pip install 'pidob-design[dask]'"
            ) from None
        self._distributed = distributed
        self._cluster = None
        self._owns_client = client is None
        if client is not None:
            self._client = client
        elif scheduler is not None:
            check_scheduler_address(scheduler)
            try:
                self._client = distributed.Client(scheduler, timeout=connect_timeout)
            except (OSError, TimeoutError, ValueError) as error:
                raise UsageError(f"--scheduler {scheduler}: cannot connect ({error})") from None
        else:
            with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
                self._cluster = distributed.LocalCluster(
                    n_workers=workers or available_cpus(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
            self._client = distributed.Client(self._cluster)
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    @property
    def client(self) -> Any:
        """The :class:`distributed.Client` in use."""
        return self._client

    def run(
        self, function: Callable[[Task], Result], tasks: Sequence[Task]
    ) -> Iterator[tuple[Task, Result]]:
        """Keep :func:`in_flight` tasks on the cluster and yield results as they complete.

        A chunk lost with its worker is rescheduled by dask on another one.

        Raises
        ------
        UsageError
            When the cluster has had no workers for ``worker_timeout`` seconds (the chunks
            already yielded are stored by the caller; ``--resume`` continues).
        """
        token = uuid.uuid4().hex[:8]
        waiting = enumerate(tasks)
        futures: dict[str, tuple[Any, Task]] = {}
        window = in_flight(max(self.workers, sum(self._client.nthreads().values())))

        def submit() -> None:
            for number, task in itertools.islice(waiting, max(0, window - len(futures))):
                future = self._client.submit(
                    function, task, key=f"pidob-chunk-{number:06d}-{token}", pure=False
                )
                futures[future.key] = (future, task)

        submit()
        poll = min(1.0, self.worker_timeout / 4)
        idle_since: float | None = None
        try:
            while futures:
                pending = [future for future, _ in futures.values()]
                try:
                    done = self._distributed.wait(
                        pending, timeout=poll, return_when="FIRST_COMPLETED"
                    ).done
                except TimeoutError:
                    done = set()
                if not done:
                    idle_since = self._check_workers(idle_since)
                    continue
                idle_since = None
                for future in done:
                    _, task = futures.pop(future.key)
                    yield task, future.result()
                submit()
        finally:
            remaining = [future for future, _ in futures.values()]
            if remaining:
                self._client.cancel(remaining)

    def _check_workers(self, idle_since: float | None) -> float | None:
        """Track how long the cluster has had no workers; stop after ``worker_timeout`` s."""
        if self._client.nthreads():
            return None
        now = time.monotonic()
        if idle_since is None:
            return now
        if now - idle_since >= self.worker_timeout:
            raise UsageError(
                f"the dask cluster has had no workers for {self.worker_timeout:g} s; stopped "
                "(completed chunks are stored: rerun with --resume when workers are back)"
            )
        return idle_since

    def close(self) -> None:
        """Close the client and the LocalCluster started here."""
        if self._owns_client:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def in_flight(workers: int) -> int:
    """Tasks kept submitted at once: enough to keep every worker busy, bounded in memory.

    Submitting a whole campaign (up to millions of chunks) at once would hold every task in
    the client and the scheduler; four per worker keeps the queues full without that.
    """
    return max(8, 4 * workers)


def make_executor(
    name: str,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    worker_timeout: float = WORKER_TIMEOUT,
) -> LocalExecutor | ProcessExecutor | DaskExecutor:
    """Build the executor called ``name`` ("local", "processes" or "dask").

    Raises
    ------
    UsageError
        For an unknown name, a ``scheduler`` with a non-dask executor or that is not an
        address, or workers < 1.
    """
    if name not in EXECUTOR_NAMES:
        raise UsageError(f"--executor: expected one of {', '.join(EXECUTOR_NAMES)}, got {name!r}")
    if workers is not None and workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {workers}")
    if scheduler is not None and name != "dask":
        raise UsageError("--scheduler needs --executor dask")
    if scheduler is not None:
        check_scheduler_address(scheduler)
    if name == "local":
        return LocalExecutor()
    if name == "processes":
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers, worker_timeout=worker_timeout)
