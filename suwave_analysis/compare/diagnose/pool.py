"""Independent fits of a diagnosis on a small process pool (2 workers by default; 1 = in this process).

The candidates' refits, a ladder rung's trial fits and the discovered terms' refits do not depend on
each other: each is a pure function of its problem, start and free parameters. :class:`FitPool` runs
such a batch on ``workers`` forked processes and hands the results back in the order of the batch, so
the caller decides exactly as it would in one process: the results are the same with 1 or 2 workers
(the workers are forks of this process, with the same data, code and one-thread BLAS, and compute the
same numbers).

* The tasks are closures, never pickled: they are registered before the workers are forked (one pool
  per batch), and only their results (fits: arrays and dicts) travel back.
* A task's exception travels back too and is raised where the serial code would have raised it; a
  task whose worker died or whose result cannot be pickled is run again in this process.
* ``workers`` defaults to the environment variable ``SUWAVE_WORKERS`` (``1`` turns the pool off: in this
  process, for determinism checks and debugging), else 2 (at most the CPU count). The pool is used only
  where forking is safe: Linux, the main thread of a non-daemon process (never inside a Dask or
  multiprocessing worker), and a batch of at least two tasks; elsewhere the tasks run in this process.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import threading
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, Callable, Sequence

from ...errors import ParameterError

__all__ = ["WORKERS_ENV", "default_workers", "FitPool", "pool_map"]

WORKERS_ENV = "SUWAVE_WORKERS"  #: number of worker processes of a diagnosis (1: none, in this process)

_TASKS: list[Callable[[], Any]] = []  # the batch being run, inherited by the forked workers


def default_workers() -> int:
    """``$SUWAVE_WORKERS`` when set (a positive integer), else 2 (at most the CPU count)."""
    raw = os.environ.get(WORKERS_ENV)
    if raw is None or not raw.strip():
        return max(1, min(2, os.cpu_count() or 1))
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ParameterError(f"environment variable {WORKERS_ENV}={raw!r}: expected a positive integer "
                             "(1 = no worker processes)", name=WORKERS_ENV)
    return n


def _fork_safe() -> bool:
    # Linux only: on macOS a fork after system frameworks are loaded may crash (Python's default is spawn there)
    return (sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()
            and threading.current_thread() is threading.main_thread() and not mp.current_process().daemon)


def _run(i: int) -> tuple[bool, Any]:
    """In a worker: run task ``i`` of the inherited batch; ``(True, result)`` or ``(False, exception)``."""
    try:
        return True, _TASKS[i]()
    except Exception as exc:  # noqa: BLE001 - raised again in the parent, where the serial code raises
        return False, exc


class _Done:
    """A finished task (serial mode), with the interface of a future."""

    def __init__(self, fn: Callable[[], Any]) -> None:
        try:
            self._out: tuple[bool, Any] = (True, fn())
        except Exception as exc:  # noqa: BLE001 - raised in result(), as a future does
            self._out = (False, exc)


class FitPool:
    """Run a batch of independent tasks (closures without arguments) on forked workers.

    Parameters
    ----------
    tasks : sequence of callable
        Closures without arguments, independent of each other.
    workers : int, optional
        Worker processes (default :func:`default_workers`; 1: in this process).

    Use as a context manager: ``with FitPool(tasks, workers) as pool: pool.result(i)``. Task ``i`` is
    started in the order of the batch; :meth:`result` waits for it and returns its value or raises its
    exception; :meth:`cancel` drops a task not started yet. With one worker (or where forking is not
    safe) every task runs lazily in this process when its result is asked for.
    """

    def __init__(self, tasks: Sequence[Callable[[], Any]], workers: int | None = None) -> None:
        self.tasks = list(tasks)
        n = default_workers() if workers is None else int(workers)
        self.workers = min(n, len(self.tasks)) if len(self.tasks) >= 2 and _fork_safe() else 1
        self._ex: ProcessPoolExecutor | None = None
        self._futures: list[Future | None] = []
        self._done: dict[int, _Done] = {}

    def __enter__(self) -> "FitPool":
        if self.workers > 1:
            global _TASKS
            _TASKS = self.tasks  # before the fork: the workers inherit the batch
            self._ex = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"))
            self._futures = [self._ex.submit(_run, i) for i in range(len(self.tasks))]
        return self

    def __exit__(self, *exc: Any) -> None:
        global _TASKS
        if self._ex is not None:
            busy = any(not f.done() for f in self._futures if f is not None)
            procs = list((getattr(self._ex, "_processes", None) or {}).values())
            self._ex.shutdown(wait=not busy, cancel_futures=True)
            if busy:  # tasks whose results are not needed (skipped by a later decision): stop them
                for proc in procs:
                    proc.terminate()
                for proc in procs:
                    proc.join()
            self._ex = None
        _TASKS = []

    def cancel(self, i: int) -> None:
        """Drop task ``i`` if it has not started (its result is not needed).

        Parameters
        ----------
        i : int
            The task's index in the batch.
        """
        if self._futures and self._futures[i] is not None:
            self._futures[i].cancel()

    def result(self, i: int) -> Any:
        """Task ``i``'s value (its exception is raised here).

        Parameters
        ----------
        i : int
            The task's index in the batch.

        Returns
        -------
        object
            What the task returned.
        """
        if self._ex is None or i in self._done:
            if i not in self._done:
                self._done[i] = _Done(self.tasks[i])
            ok, value = self._done[i]._out
        else:
            try:
                ok, value = self._futures[i].result()
            except Exception:  # noqa: BLE001 - a worker that died, a result that cannot be pickled
                self._done[i] = _Done(self.tasks[i])  # the task is run here instead (same result)
                ok, value = self._done[i]._out
        if not ok:
            raise value
        return value


def pool_map(tasks: Sequence[Callable[[], Any]], workers: int | None = None) -> list[tuple[bool, Any]]:
    """Every task's ``(True, value)`` or ``(False, exception)``, in order (see :class:`FitPool`).

    Parameters
    ----------
    tasks : sequence of callable
        Closures without arguments, independent of each other.
    workers : int, optional
        Worker processes (default :func:`default_workers`; 1: in this process).

    Returns
    -------
    list of (bool, object)
        Per task, in order: ``(True, its value)`` or ``(False, the exception it raised)``.
    """
    out: list[tuple[bool, Any]] = []
    with FitPool(tasks, workers) as pool:
        for i in range(len(tasks)):
            try:
                out.append((True, pool.result(i)))
            except Exception as exc:  # noqa: BLE001 - the caller decides, as the serial code would
                out.append((False, exc))
    return out
