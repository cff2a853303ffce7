"""The table printed at the end of a sweep: one line per cell (or fall rates by axis value when many)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

from controller.study.runner import SweepReport

__all__ = ["format_report"]

#: Above this many cells the table shows fall rates by axis value instead of one line per cell.
MAX_CELL_LINES = 40


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ",".join(_fmt(v) for v in value) + "]"
    return str(value)


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[_fmt(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    return "\n".join(lines)


def _outcome(cell: dict[str, Any]) -> str:
    if cell["status"] != "done":
        return "ERROR: " + cell["error"][:60]
    if "bisect_name" in cell:
        return f"largest survived {_fmt(cell['bisect_survived'])} (fell at {_fmt(cell['bisect_fell'])})"
    return "survived" if cell.get("survived") else "FELL"


def format_report(report: SweepReport) -> str:
    """Counts, then one line per cell with its labels and outcome (or fall rates by axis value)."""
    head = (f"{len(report.cells)} cells, {report.n_run} walks run, {report.n_skipped} already done, "
            f"{report.n_fell} fell, {report.n_errors} errors, {report.wall_s:.1f} s on {report.engine}"
            + (f" ({report.n_stale} finished rows of other code not reused)" if report.n_stale else ""))
    label_keys = sorted({k for c in report.cells for k in c if k.startswith("cell.")})
    if len(report.cells) <= MAX_CELL_LINES:
        rows = [[*(c.get(k) for k in label_keys), c["n_walks"], _outcome(c)] for c in report.cells]
        return head + "\n" + _table([k[len("cell."):] for k in label_keys] + ["walks", "outcome"], rows)
    lines = [head]
    for key in label_keys:
        fell: dict[str, list[bool]] = defaultdict(list)
        for c in report.cells:
            fell[_fmt(c.get(key))].append(c["n_fell"] > 0 or c["status"] != "done")
        rows = [[v, len(f), f"{100 * sum(f) / len(f):.0f} %"] for v, f in fell.items()]
        lines.append(_table([key[len("cell."):], "cells", "with a fall or error"], rows))
    return "\n\n".join(lines)
