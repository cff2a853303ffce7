"""One case of a study, as the worker sees it: :class:`CaseTask` in, :class:`CaseOutcome` out.

The default case function walks the configuration through the public API (``run_walk``, ``summarize``,
``save_outputs``) and returns the summary's fields. The timeout is checked at every footstep through the
walk's progress callback; :mod:`controller.study.isolate` adds a hard limit by killing the case's process.
"""

from __future__ import annotations

import dataclasses
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reference.errors import SaddlewalkError

__all__ = ["CaseFunction", "CaseOutcome", "CaseTask", "CaseTimeoutError", "flatten_summary", "run_walk_case"]

#: ``case_fn(config, deadline_monotonic_s, outputs_dir) -> summary dict``.
CaseFunction = Callable[[Any, float, "Path | None"], dict[str, Any]]


class CaseTimeoutError(SaddlewalkError, TimeoutError):
    """A case ran past its time limit."""


@dataclass(frozen=True)
class CaseTask:
    """What a worker runs: ``case_fn(config, deadline, outputs_dir)`` within ``timeout_s`` [s] of wall time;
    its process is killed ``kill_grace_s`` [s] later if it has not returned by then.

    ``case_fn`` must be a module-level function (it is pickled by reference to reach other processes).
    """

    case_id: str
    config: Any
    timeout_s: float
    case_fn: CaseFunction
    outputs_dir: str | None = None
    kill_grace_s: float = 5.0


@dataclass(frozen=True)
class CaseOutcome:
    """What a case produced: ``status`` "done" (with a summary) or "error" (with a message)."""

    case_id: str
    status: str
    summary: dict[str, Any] | None
    error: str
    wall_s: float
    host: str
    outputs: str | None

    @classmethod
    def failed(cls, task: CaseTask, error: str, wall_s: float) -> CaseOutcome:
        return cls(task.case_id, "error", None, error, wall_s, socket.gethostname(), None)


def flatten_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """Nested dicts of a summary (``time_split_s``) as dotted keys."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in flatten_summary(value).items()})
        else:
            out[key] = value
    return out


def run_case(task: CaseTask) -> CaseOutcome:
    """Run ``task`` in this process; any exception becomes an error outcome (the sweep goes on)."""
    t0 = time.monotonic()
    try:
        summary = task.case_fn(task.config, t0 + task.timeout_s, Path(task.outputs_dir) if task.outputs_dir
                               else None)
    except Exception as err:  # a study records the failure of one case and goes on with the others
        return CaseOutcome.failed(task, f"{type(err).__name__}: {err}", time.monotonic() - t0)
    return CaseOutcome(task.case_id, "done", flatten_summary(summary), "", time.monotonic() - t0,
                       socket.gethostname(), task.outputs_dir)


def run_walk_case(config: Any, deadline_monotonic_s: float, outputs_dir: Path | None) -> dict[str, Any]:
    """Walk ``config`` in MuJoCo; return the :class:`controller.walk.WalkSummary` fields.

    Raises:
        CaseTimeoutError: the walk was still running at ``deadline_monotonic_s`` (checked at every footstep).
    """
    from controller.walk import run_walk, save_outputs, summarize

    def check_deadline(_line: str) -> None:
        if time.monotonic() > deadline_monotonic_s:
            raise CaseTimeoutError(f"still walking at the time limit (last: {_line.strip()})")

    result = run_walk(config, progress=check_deadline)
    summary = summarize(result)
    if outputs_dir is not None:
        save_outputs(result, outputs_dir, summary=summary, replay=False)
    return dataclasses.asdict(summary)
