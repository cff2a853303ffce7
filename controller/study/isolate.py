"""Each case in its own process: forked, killed at its hard time limit.

A case that segfaults, is killed or overruns takes only its own process with it; the worker that waits for
it (a local pool process or a Dask worker) reports an error outcome and stays up. A single-threaded worker
(a local pool process) forks itself; a threaded one (a Dask worker) forks from a fork server
(``multiprocessing``'s ``forkserver``, which imports the walking stack once per worker), since forking a
threaded process is unsafe. Either way a case costs a fork, not a fresh interpreter.

A daemonic process may not have children (Dask workers are daemonic unless ``distributed.worker.daemon`` is
False): there the case runs in the worker itself and only the per-footstep timeout applies.
"""

from __future__ import annotations

import multiprocessing
import threading
import time
from multiprocessing.connection import Connection

from controller.study.cases import CaseOutcome, CaseTask, run_case

__all__ = ["PRELOAD_MODULES", "execute"]

#: Imported once by each worker's fork server, inherited by every case's process.
PRELOAD_MODULES = ["controller.study.cases", "controller.walk"]

_FORKSERVER = multiprocessing.get_context("forkserver")
_FORKSERVER.set_forkserver_preload(PRELOAD_MODULES)


def _context() -> multiprocessing.context.BaseContext:
    return multiprocessing.get_context("fork") if threading.active_count() == 1 else _FORKSERVER


def _child(task: CaseTask, conn: Connection) -> None:
    outcome = run_case(task)
    try:
        conn.send(outcome)
    except BrokenPipeError:  # nobody waits any more: its worker was killed (a rerun will run it)
        return
    conn.close()


def execute(task: CaseTask) -> CaseOutcome:
    """Run ``task`` in a child process (in this one if it is daemonic); never raises for the case."""
    if multiprocessing.current_process().daemon:
        return run_case(task)
    t0 = time.monotonic()
    context = _context()
    recv, send = context.Pipe(duplex=False)
    proc = context.Process(target=_child, args=(task, send), name=f"case-{task.case_id}")
    proc.start()
    send.close()
    limit_s = task.timeout_s + task.kill_grace_s
    outcome: CaseOutcome | None = None
    try:
        if not recv.poll(limit_s):
            proc.kill()
            proc.join()
            return CaseOutcome.failed(task, f"timeout: killed after {limit_s:.0f} s", time.monotonic() - t0)
        try:
            outcome = recv.recv()
        except EOFError:
            outcome = None  # the process died before it could answer
    finally:
        recv.close()
    proc.join()
    if outcome is None:
        return CaseOutcome.failed(task, f"crash: the case's process died (exit code {proc.exitcode})",
                                  time.monotonic() - t0)
    return outcome
