"""A cheap stand-in for a walk, for the sweep's mechanics (scheduling, retries, resume): no physics.

Behaviour is chosen by the configuration, so that it travels to any worker process: the fake "falls" at
``gait.speed_mps >= FALL_SPEED_MPS`` or with a push of more than ``FATAL_PUSH_N`` (any direction);
``sim.noise_seed`` picks a failure: CRASH_ONCE_SEED kills its own process on its first attempt,
CRASH_ALWAYS_SEED on every attempt, HANG_SEED sleeps past any deadline. ``gait.swing_height_m`` * 10 is how
long it runs [s]. Every execution leaves a file in its marker folder (to count runs): ``RESULTS/markers``
when it is given an outputs folder (``RESULTS/logs/<case_id>``, with ``keep_logs``: that reaches processes
started before the test), else ``$SADDLEWALK_FAKE_DIR``.
"""

from __future__ import annotations

import math
import os
import signal
import time
import uuid
from pathlib import Path
from typing import Any

FALL_SPEED_MPS = 0.5
FATAL_PUSH_N = 123.4
CRASH_ONCE_SEED, CRASH_ALWAYS_SEED, HANG_SEED = 101, 102, 103
ENV_DIR = "SADDLEWALK_FAKE_DIR"


def marker_dir(outputs_dir: Path | None = None) -> Path:
    if outputs_dir is not None:
        folder = Path(outputs_dir).parents[1] / "markers"
        folder.mkdir(exist_ok=True)
        return folder
    return Path(os.environ[ENV_DIR])


def runs(case_id: str | None = None) -> list[Path]:
    """The executions recorded so far (of one case, or of all)."""
    return sorted(marker_dir().glob(f"run-{case_id or ''}*"))


def fake_case(config: Any, deadline_monotonic_s: float, outputs_dir: Path | None) -> dict[str, Any]:
    from controller.study.fields import config_hash

    folder = marker_dir(outputs_dir)
    case_id = config_hash(config)
    (folder / f"run-{case_id}-{uuid.uuid4().hex[:8]}").write_text(str(os.getpid()))
    (folder / f"started-{config.sim.noise_seed}-{os.getpid()}").touch()
    seed = config.sim.noise_seed
    if seed == CRASH_ONCE_SEED and not (folder / f"crashed-{case_id}").exists():
        (folder / f"crashed-{case_id}").touch()
        os.kill(os.getpid(), signal.SIGKILL)
    if seed == CRASH_ALWAYS_SEED:
        os.kill(os.getpid(), signal.SIGKILL)
    if seed == HANG_SEED:
        time.sleep(3600)
    time.sleep(10 * config.gait.swing_height_m)
    push_n = math.hypot(*config.push.force_w)
    fell = config.gait.speed_mps >= FALL_SPEED_MPS or push_n > FATAL_PUSH_N
    n = config.gait.n_steps
    if outputs_dir is not None:
        outputs_dir.mkdir(parents=True, exist_ok=True)
        (outputs_dir / "summary.json").write_text("{}")
    return {"fell": fell, "fall_reason": "fake" if fell else "", "steps_completed": 1 if fell else n,
            "steps_planned": n, "min_mos_m": 0.01 - config.mpc.problem.mos_margin_m, "wall_time_s": 0.0,
            "time_split_s": {"fake": 0.1}, "cpu": "fake"}
