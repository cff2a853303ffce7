"""A study's results folder: one Parquet file per finished case, written atomically as the case finishes.

Layout: ``RESULTS/cases/<case_id>.parquet`` (one row each: every config field by dotted path, every summary
key, and the run's ``status``, ``error``, ``attempts``, ``case_wall_s``, ``host``, ``outputs``,
``code_version`` (the fingerprint of the code that ran it, ``controller.study.version``), plus the
cell's columns ``cell_id``, ``cell.*`` and ``bisect_*``), ``RESULTS/cells.parquet`` (one row per cell, with
the bisection's result), ``RESULTS/logs/<case_id>/`` with ``--keep-logs``. Rows are read back with
:func:`load_cases` (a :class:`pyarrow.Table`; ``.to_pandas()`` for a DataFrame).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["CASES_DIR", "CELLS_FILE", "finished_rows", "load_cases", "load_cells", "write_case_row",
           "write_cells"]

CASES_DIR = "cases"
CELLS_FILE = "cells.parquet"
#: Statuses a rerun keeps (an ``error`` row is run again).
FINISHED = ("done",)


def _write_atomic(table: pa.Table, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def write_case_row(results_dir: Path, row: dict[str, Any]) -> Path:
    """Write one case's row to ``cases/<case_id>.parquet`` (replacing an earlier attempt's error row)."""
    path = Path(results_dir) / CASES_DIR / f"{row['case_id']}.parquet"
    _write_atomic(pa.Table.from_pylist([row]), path)
    return path


def write_cells(results_dir: Path, rows: list[dict[str, Any]]) -> Path:
    """Write the per-cell table (rewritten whole at the end of a run)."""
    path = Path(results_dir) / CELLS_FILE
    _write_atomic(pa.Table.from_pylist(rows), path)
    return path


def _concat(tables: list[pa.Table]) -> pa.Table:
    if not tables:
        return pa.table({})
    return pa.concat_tables(tables, promote_options="permissive")


def load_cases(results_dir: Path) -> pa.Table:
    """Every case row of a results folder (columns unified across rows; missing values are null)."""
    folder = Path(results_dir) / CASES_DIR
    files = sorted(folder.glob("*.parquet")) if folder.is_dir() else []
    return _concat([pq.read_table(f) for f in files])


def load_cells(results_dir: Path) -> pa.Table:
    """The per-cell table of a results folder (empty if the run has not finished a cell yet)."""
    path = Path(results_dir) / CELLS_FILE
    return pq.read_table(path) if path.exists() else pa.table({})


def finished_rows(results_dir: Path, code_version: str) -> tuple[dict[str, dict[str, Any]], int]:
    """Rows of the cases a rerun skips, by case id: finished, and written by ``code_version``
    (``controller.study.version``); second, how many finished rows were written by other code (or before
    rows carried a version) and so are not reused."""
    table = load_cases(results_dir)
    if table.num_rows == 0:
        return {}, 0
    done = [r for r in table.to_pylist() if r["status"] in FINISHED]
    same = {r["case_id"]: r for r in done if r.get("code_version") == code_version}
    return same, len(done) - len(same)
