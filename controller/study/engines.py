"""Where the cases run: a local :class:`concurrent.futures.ProcessPoolExecutor`, or an existing Dask cluster.

Both are used through the ``concurrent.futures.Executor`` interface (Dask's ``Client.get_executor``), so the
sweep's driver is the same for one laptop and for a cluster.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

from reference.errors import InvalidParameterError

__all__ = ["Engine", "open_engine"]

#: Seconds to wait for a Dask scheduler to answer.
DASK_CONNECT_TIMEOUT_S = 30.0


class Engine:
    """An executor and what it is: ``kind`` "local" or "dask", ``workers`` how many cases run at once.

    :meth:`renew` replaces a local pool that broke (one of its processes was killed from outside); a Dask
    cluster reschedules the tasks of a lost worker by itself.
    """

    def __init__(self, executor: Executor, kind: str, workers: int, address: str = "") -> None:
        self.executor, self.kind, self.workers, self.address = executor, kind, workers, address
        self.generation = 0  # counts the local pools that replaced a broken one

    @property
    def max_in_flight(self) -> int:
        """Cases submitted at once: one per local worker (so a broken pool loses only running cases); twice
        the cluster's threads on Dask (so no worker waits for the driver)."""
        return self.workers if self.kind == "local" else 2 * self.workers

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Future:
        return self.executor.submit(fn, arg)

    def renew(self, generation: int) -> None:
        """A fresh local pool in place of the broken pool ``generation`` (once: later calls for the same
        broken pool do nothing)."""
        if self.kind == "local" and generation == self.generation:
            self.executor.shutdown(wait=False, cancel_futures=True)
            self.executor = _local_pool(self.workers)
            self.generation += 1

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)


def _local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool whose processes are forked from this one while it has no other thread (so they start at once,
    with the walking stack already imported); spawned where fork is missing or threads already run."""
    fork_ok = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("fork" if fork_ok else "spawn"))
    for future in [pool.submit(os.getpid) for _ in range(workers)]:
        future.result()  # start the processes now, before the driver starts threads (progress bar, ...)
    return pool


def default_workers() -> int:
    return os.cpu_count() or 1


@contextmanager
def open_engine(*, workers: int | None = None, scheduler: str | None = None) -> Iterator[Engine]:
    """A local process pool of ``workers`` processes (default: the CPU count), or a client of the Dask
    scheduler at ``scheduler`` (``tcp://HOST:PORT``); closed (pool shut down, client disconnected) on exit.

    Raises:
        InvalidParameterError: ``workers`` < 1, or an address that is not ``tcp://HOST:PORT``.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidParameterError("workers", workers, "an integer >= 1")
    if scheduler is None:
        engine = Engine(_local_pool(workers or default_workers()), "local", workers or default_workers())
        try:
            yield engine
        finally:
            engine.close()
        return
    if not scheduler.startswith("tcp://") or ":" not in scheduler[len("tcp://"):]:
        raise InvalidParameterError("scheduler", scheduler, "an address tcp://HOST:PORT")
    from distributed import Client

    with Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S) as client:
        n = sum(client.nthreads().values())
        yield Engine(client.get_executor(pure=False), "dask", max(n, 1), scheduler)
