"""Shared by the bench scripts; import it first (``import _bench``).

``python bench/<script>.py`` puts bench/ first on ``sys.path``, where ``bench/reference.py`` would shadow the
``reference`` package: importing this module imports the package first, with bench/ moved to the end of the
path (where the children of a process pool, which re-import the script, still find this module) and this
checkout's root first. It also
holds the helpers every script prints with: the CPU model and median / p99 of a sample of timings.
"""

from __future__ import annotations

import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
# this checkout's packages first: an editable install of another checkout (its finder is on sys.meta_path
# after the path finder) would otherwise give the script that checkout's code, while it reads this one's
# bench/ and tests/ (measured: bench/push.py run from a git worktree walked the main tree's defaults)
sys.path.insert(0, str(_HERE.parent))
import reference  # noqa: E402, F401  (the package, imported before bench/ is on the path again)

# bench/ back at the end: a process pool's child re-imports the script (spawn), which imports this module
sys.path.append(str(_HERE))
# the scenario helpers shared with the tests (an exact LIP gait, WBC standing scenes) live in tests/
sys.path.append(str(_HERE.parent / "tests"))

import numpy as np  # noqa: E402

__all__ = ["cpu_model", "median_p99_us"]


def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo ('unknown' elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def median_p99_us(samples_s: np.ndarray) -> tuple[float, float]:
    """Median and 99th percentile of timings given in seconds, in microseconds."""
    x = 1e6 * np.asarray(samples_s, float)
    return float(np.median(x)), float(np.percentile(x, 99))
