"""The sweep's driver: submits cells' cases to an engine, retries failures once, advances bisections, and
writes each finished case's row at once.

A cell is one case (a point of the cartesian product or of the explicit list) or a bisection: the largest
value of one quantity in ``[lo, hi]`` at which the walk survives, to ``tol``, probed one walk after another
(the cells run in parallel). A case whose configuration hash already has a finished row in the results
folder, written by the same code (``version.code_version``), is not run again; a rerun so resumes where an
interruption left off, and after a code change runs the cases again instead of mixing two programs' rows.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Future, wait
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from controller.study.cases import CaseFunction, CaseOutcome, CaseTask, run_walk_case
from controller.study.engines import Engine
from controller.study.fields import config_hash, flatten_config, stable_hash
from controller.study.isolate import execute
from controller.study.results import finished_rows, write_case_row, write_cells
from controller.study.version import code_version
from reference.errors import InvalidParameterError

__all__ = ["Bisection", "Cell", "RunOptions", "SweepReport", "run_cells", "survived"]


def survived(row: Mapping[str, Any]) -> bool:
    """A walk survived when it ran, did not fall, completed every planned step and finished standing: its own
    status (``walk_status``, the summary's) ``completed``, not a controller failure in the final stop."""
    return (row.get("status") == "done" and not row.get("fell")
            and row.get("walk_status") in (None, "completed")
            and (row.get("steps_completed") or 0) >= (row.get("steps_planned") or 0))


@dataclass(frozen=True)
class Bisection:
    """The largest ``value`` in [lo, hi] at which ``config_at(value)`` survives, to ``tol`` (same unit).

    ``lo`` is taken as survived and ``hi`` as fatal without walking them; the result is the last survived
    probe (``lo`` if none was).
    """

    name: str
    lo: float
    hi: float
    tol: float
    config_at: Callable[[float], Any]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo):
            raise InvalidParameterError(f"bisect {self.name}", (self.lo, self.hi), "finite lo < hi")
        if not (math.isfinite(self.tol) and self.tol > 0):
            raise InvalidParameterError(f"bisect {self.name} tol", self.tol, "a number > 0")

    @property
    def iterations(self) -> int:
        return max(1, math.ceil(math.log2((self.hi - self.lo) / self.tol) - 1e-9))


@dataclass(frozen=True)
class Cell:
    """One cell of a study: its labels (extra columns ``cell.<name>``) and a case or a bisection."""

    labels: Mapping[str, Any]
    config: Any = None
    bisection: Bisection | None = None

    @property
    def cell_id(self) -> str:
        if self.bisection is None:
            return config_hash(self.config)
        b = self.bisection
        probe = config_hash(b.config_at(0.5 * (b.lo + b.hi)))
        return stable_hash({"probe": probe, "labels": dict(self.labels), "lo": b.lo, "hi": b.hi,
                            "tol": b.tol})


@dataclass(frozen=True)
class RunOptions:
    """How cases run: ``timeout_s`` [s] per case (checked by the walk at every footstep; its process is
    killed ``kill_grace_s`` [s] later), ``retries`` after a failure (crash, timeout, lost worker),
    ``keep_logs`` (each run's log and plot under ``RESULTS/logs/<case_id>``), the case function, and the
    ``code_version`` stamped on each row and required of a row to reuse it (None: the fingerprint of this
    process' code, :func:`controller.study.version.code_version`)."""

    timeout_s: float = 900.0
    retries: int = 1
    keep_logs: bool = False
    case_fn: CaseFunction = run_walk_case
    kill_grace_s: float = 5.0
    code_version: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.timeout_s, (int, float)) and self.timeout_s > 0):
            raise InvalidParameterError("timeout_s", self.timeout_s, "a number > 0 [s]")
        if isinstance(self.retries, bool) or not isinstance(self.retries, int) or self.retries < 0:
            raise InvalidParameterError("retries", self.retries, "an integer >= 0")


@dataclass(frozen=True)
class SweepReport:
    """What a run did: cases run, skipped (finished before), fallen, errors; one dict per cell; wall time;
    ``n_stale``: the folder's finished rows written by other code (run again where a cell needed them)."""

    results_dir: Path
    n_run: int
    n_skipped: int
    n_fell: int
    n_errors: int
    cells: list[dict[str, Any]]
    wall_s: float
    engine: str
    n_stale: int = 0


@dataclass
class _CellState:
    """Driver-side progress of one cell (mutable; never leaves the driver)."""

    cell: Cell
    cell_id: str
    lo: float = 0.0
    hi: float = 0.0
    iteration: int = 0
    rows: list[dict[str, Any]] = field(default_factory=list)
    done: bool = False
    error: str = ""

    def __post_init__(self) -> None:
        if self.cell.bisection is not None:
            self.lo, self.hi = self.cell.bisection.lo, self.cell.bisection.hi

    def next_probe(self) -> tuple[Any, float | None] | None:
        """The next configuration to walk (and its bisected value), or None when the cell is finished."""
        if self.done:
            return None
        b = self.cell.bisection
        if b is None:
            return self.cell.config, None
        if self.iteration >= b.iterations:
            self.done = True
            return None
        value = 0.5 * (self.lo + self.hi)
        return b.config_at(value), value

    def record(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        if row["status"] != "done":
            self.done, self.error = True, row["error"]
            return
        if self.cell.bisection is None:
            self.done = True
            return
        self.iteration += 1
        if survived(row):
            self.lo = row["bisect_value"]
        else:
            self.hi = row["bisect_value"]

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"cell_id": self.cell_id}
        out.update({f"cell.{k}": v for k, v in self.cell.labels.items()})
        out["status"] = "error" if self.error else "done"
        out["error"] = self.error
        out["n_walks"] = len(self.rows)
        out["n_fell"] = sum(bool(r.get("fell")) for r in self.rows)
        if self.cell.bisection is not None:
            out["bisect_name"] = self.cell.bisection.name
            out["bisect_survived"] = None if self.error else self.lo
            out["bisect_fell"] = None if self.error else self.hi
        elif self.rows:
            out["case_id"] = self.rows[-1]["case_id"]
            out["survived"] = survived(self.rows[-1])
        return out


@dataclass(frozen=True)
class _Job:
    state: _CellState
    task: CaseTask
    value: float | None
    attempt: int
    generation: int = 0  # of the engine's executor it was submitted to


def _row(job: _Job, outcome: CaseOutcome, version: str) -> dict[str, Any]:
    cell = job.state.cell
    row: dict[str, Any] = {"case_id": job.task.case_id, "cell_id": job.state.cell_id}
    row.update({f"cell.{k}": v for k, v in cell.labels.items()})
    row["bisect_name"] = cell.bisection.name if cell.bisection else None
    row["bisect_value"] = job.value
    row["bisect_iteration"] = job.state.iteration if cell.bisection else None
    row.update(flatten_config(job.task.config))
    row.update(outcome.summary or {})
    row["walk_status"] = (outcome.summary or {}).get("status")  # the walk's; "status" is the case's below
    row.update(status=outcome.status, error=outcome.error, attempts=job.attempt, case_wall_s=outcome.wall_s,
               host=outcome.host, outputs=outcome.outputs, code_version=version)
    row["survived"] = survived(row)
    return row


def _outcome(future: Future, job: _Job) -> CaseOutcome:
    try:
        return future.result()
    except Exception as err:  # the worker was lost (pool broken, Dask KilledWorker, ...)
        return CaseOutcome.failed(job.task, f"lost worker: {type(err).__name__}: {err}", float("nan"))


def run_cells(cells: Sequence[Cell], results_dir: Path, engine: Engine, options: RunOptions | None = None, *,
              progress: bool = True, on_row: Callable[[dict[str, Any]], None] | None = None) -> SweepReport:
    """Run every cell on ``engine``, writing each finished case's row to ``results_dir`` as it finishes.

    A case that fails (its walk raised, its process crashed or ran out of time, its worker was lost) is run
    ``options.retries`` more times, then recorded as an error row; the other cases go on. ``on_row`` is
    called with every row written (in the driver).
    """
    from tqdm.auto import tqdm

    class Bar(tqdm):
        """No monitor thread: tqdm's would outlive the bar, and a process with a second thread spawns its
        next local pool (a replacement after a lost worker, the next sweep's) instead of forking it
        (``engines._local_pool``): about 2 s of CPU per pool process. The bar refreshes at every walk."""

        monitor_interval = 0

    t0 = time.monotonic()
    options = options or RunOptions()
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    version = options.code_version if options.code_version is not None else code_version()
    finished, n_stale = finished_rows(results_dir, version)
    states = [_CellState(c, c.cell_id) for c in cells]
    total = sum(c.bisection.iterations if c.bisection else 1 for c in cells)
    counts = {"run": 0, "skipped": 0, "fell": 0, "errors": 0}
    in_flight: dict[Future, _Job] = {}
    ready: deque[_Job] = deque()  # at most engine.max_in_flight are submitted: a broken pool loses no more
    bar = Bar(total=total, unit="walk", disable=not progress, dynamic_ncols=True, miniters=1)

    def submit(job: _Job) -> None:
        ready.append(job)
        drain()

    def drain() -> None:
        while ready and len(in_flight) < engine.max_in_flight:
            job = ready.popleft()
            try:
                future = engine.submit(execute, job.task)
            except BrokenExecutor:
                engine.renew(engine.generation)
                future = engine.submit(execute, job.task)
            in_flight[future] = replace(job, generation=engine.generation)

    def advance(state: _CellState) -> None:
        while (probe := state.next_probe()) is not None:
            config, value = probe
            case_id = config_hash(config)
            if case_id in finished:
                state.record({**finished[case_id], "bisect_value": value})
                counts["skipped"] += 1
                bar.update()
                continue
            outputs = str(results_dir / "logs" / case_id) if options.keep_logs else None
            task = CaseTask(case_id, config, options.timeout_s, options.case_fn, outputs,
                            options.kill_grace_s)
            submit(_Job(state, task, value, 1))
            return

    try:
        for state in states:
            advance(state)
        while in_flight:
            done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
            for future in done:
                job = in_flight.pop(future)
                outcome = _outcome(future, job)
                if not future.cancelled() and isinstance(future.exception(), BrokenExecutor):
                    engine.renew(job.generation)
                if outcome.status != "done" and job.attempt <= options.retries:
                    submit(_Job(job.state, job.task, job.value, job.attempt + 1))
                    continue
                row = _row(job, outcome, version)
                write_case_row(results_dir, row)
                counts["run"] += 1
                counts["fell"] += bool(row.get("fell"))
                counts["errors"] += outcome.status != "done"
                job.state.record(row)
                if on_row is not None:
                    on_row(row)
                bar.update()
                bar.set_postfix(fell=counts["fell"], errors=counts["errors"], skipped=counts["skipped"])
                advance(job.state)
            drain()
    finally:
        bar.close()
    cell_rows = [s.summary() for s in states]
    write_cells(results_dir, cell_rows)
    return SweepReport(results_dir, counts["run"], counts["skipped"], counts["fell"], counts["errors"],
                       cell_rows, time.monotonic() - t0, engine.kind, n_stale)
