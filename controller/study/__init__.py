"""Studies composed of whole walks: sweeps over any :class:`controller.walk.WalkConfig` field, on local
processes or a Dask cluster, with Parquet results; the push-recovery protocol.

Modules: ``fields`` (dotted config paths), ``spec`` (TOML / CLI sweep specs), ``cases`` and ``isolate``
(one case, in its own process), ``engines`` (process pool or Dask), ``runner`` (the driver: retries,
bisection, resume), ``results`` (Parquet), ``report`` and ``plots``, ``push`` (the push protocol), ``cli``.
Only the public walking API is used: ``WalkConfig``, ``run_walk``, ``summarize``, ``save_outputs``.

The names below are imported on first use (``controller.cli`` imports ``controller.study.cli`` for every
command, and a walk should not pay for pyarrow and Dask).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "apply_overrides": "fields", "config_hash": "fields", "with_field": "fields",
    "SweepSpec": "spec", "build_cells": "spec", "load_spec": "spec",
    "Bisection": "runner", "Cell": "runner", "RunOptions": "runner", "SweepReport": "runner",
    "run_cells": "runner",
    "open_engine": "engines",
    "load_cases": "results", "load_cells": "results",
    "plot_results": "plots",
    "PushProtocol": "push", "push_cells": "push", "run_push_study": "push", "worst_by_direction": "push",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
