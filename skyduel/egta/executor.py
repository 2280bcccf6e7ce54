"""The ``Executor`` seam: run independent jobs (matchup chunks, the two roles' oracles) locally or elsewhere.

Anything with ``map(fn, jobs) -> list`` (results in job order) is an executor, so a Ray executor can be
added beside these without touching the callers.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypeVar, runtime_checkable

from skyduel.errors import ConfigError

__all__ = ["Executor", "LocalExecutor", "ProcessExecutor"]

JobT = TypeVar("JobT")
ResultT = TypeVar("ResultT")


@runtime_checkable
class Executor(Protocol):
    """Runs ``fn`` on every job, possibly in parallel, and returns the results in job order."""

    def map(self, fn: Callable[[JobT], ResultT], jobs: Sequence[JobT]) -> list[ResultT]:
        """Return ``[fn(job) for job in jobs]``."""
        ...


class LocalExecutor:
    """Runs jobs one after another in this process."""

    def map(self, fn: Callable[[JobT], ResultT], jobs: Sequence[JobT]) -> list[ResultT]:
        """Return ``[fn(job) for job in jobs]``."""
        return [fn(job) for job in jobs]

    def __repr__(self) -> str:
        """Name the executor."""
        return "LocalExecutor()"


def _exit_with_parent(parent: int, interval: float = 0.5) -> None:
    """Worker initializer: a daemon thread ends this worker once its parent process has died.

    A driver killed with SIGKILL cannot shut its pool down; without this its workers would live on (and
    keep its output pipes open), so ``kill -9`` of a run would leave orphans behind."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(interval)
        os._exit(1)

    threading.Thread(target=watch, name="skyduel-parent-watch", daemon=True).start()


def _start_worker(parent: int, records: Any, counter: Any) -> None:
    """Worker initializer: end with the parent; with ``records`` (a queue), relay progress bars to it as
    worker number ``counter`` (0, 1, ... in start order)."""
    _exit_with_parent(parent)
    if records is not None:
        from skyduel.progress import install_relay

        with counter.get_lock():
            index = counter.value
            counter.value += 1
        install_relay(records.put, index)


class ProcessExecutor:
    """Runs jobs in a pool of worker processes; ``fn`` and the jobs must be picklable."""

    def __init__(self, max_workers: int = 2, mp_context: str = "spawn", progress: bool = False) -> None:
        """Create a pool of ``max_workers`` processes started with ``mp_context`` ("spawn" is torch-safe);
        with ``progress`` the workers' progress bars reach this process's stderr (``skyduel.progress``:
        whole lines per worker in a log, one bar per worker on a terminal)."""
        if isinstance(max_workers, bool) or not isinstance(max_workers, int) or max_workers < 1:
            raise ConfigError(f"max_workers: must be an integer >= 1, got {max_workers!r}")
        if mp_context not in multiprocessing.get_all_start_methods():
            raise ConfigError(f"mp_context: {mp_context!r} is not one of "
                              f"{', '.join(multiprocessing.get_all_start_methods())}")
        self.max_workers = max_workers
        context = multiprocessing.get_context(mp_context)
        self._printer = None
        records = counter = None
        if progress:
            from skyduel.progress import ProgressPrinter

            records, counter = context.Queue(), context.Value("i", 0)
            self._printer = ProgressPrinter(records)
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=max_workers, mp_context=context, initializer=_start_worker,
            initargs=(os.getpid(), records, counter))

    def map(self, fn: Callable[[JobT], ResultT], jobs: Sequence[JobT]) -> list[ResultT]:
        """Return ``[fn(job) for job in jobs]``, computed by the worker processes."""
        return list(self._pool.map(fn, jobs))

    def close(self) -> None:
        """Shut the worker processes down (after them, the progress printer)."""
        self._pool.shutdown(wait=True)
        if self._printer is not None:
            self._printer.close()
            self._printer = None

    def __enter__(self) -> ProcessExecutor:
        """Use as a context manager that closes the pool."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Close the pool."""
        self.close()

    def __repr__(self) -> str:
        """Name the executor and its size."""
        return f"ProcessExecutor(max_workers={self.max_workers})"
