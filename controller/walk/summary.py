"""Summary figures of a walk, computed from the measured log only (see :mod:`controller.walk.log`)."""

from __future__ import annotations

import json
import math
import os
import platform
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from controller.walk.result import WalkResult

__all__ = ["WalkSummary", "cpu_model", "foot_slip_per_stance", "strict_json_value", "summarize"]

#: Measured positions right after touchdown move with the impact; slip is counted from this delay on [s].
SLIP_ANCHOR_DELAY_S = 0.03


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (or platform.processor())."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip() + f" ({os.cpu_count()} logical cores)"
    except OSError:
        pass
    return platform.processor() or "unknown"


@dataclass(frozen=True)
class WalkSummary:
    """The numbers printed at the end of a walk and written to ``summary.json`` (SI units); figures that a
    partial walk cannot give are NaN here and null in the JSON."""

    status: str
    stop_reason: str
    stop_time_s: float
    ticks_completed: int
    fell: bool
    fall_reason: str
    steps_completed: int
    steps_planned: int
    distance_m: float
    planned_distance_m: float
    final_position_error_m: float
    mean_speed_mps: float
    steady_speed_mps: float
    com_rms_error_m: float
    com_tracking_rms_m: float
    min_mos_m: float
    min_mos_single_support_m: float
    max_foot_slip_m: float
    max_torque_ratio: float
    mpc_median_us: float
    mpc_p99_us: float
    mpc_fallbacks: int
    mpc_violations: int
    wbc_median_us: float
    wbc_p99_us: float
    wbc_failures: int
    real_time_factor: float
    sim_time_s: float
    wall_time_s: float
    time_split_s: dict[str, float]
    cpu: str

    def to_json(self) -> str:
        """Strict JSON (RFC 8259): NaN and infinities become null."""
        return json.dumps(strict_json_value(asdict(self)), indent=2, allow_nan=False)

    def table(self) -> str:
        """A human-readable two-column table."""
        stopped = ""
        if self.status != "completed":
            stopped = f" at t = {self.stop_time_s:.3f} s: {self.stop_reason}"
        rows = [
            ("status", f"{self.status}{stopped}"),
            ("fell", f"{'YES: ' + self.fall_reason if self.fell else 'no'}"),
            ("steps completed", f"{self.steps_completed} / {self.steps_planned}"),
            ("distance walked", f"{self.distance_m:.3f} m (planned {self.planned_distance_m:.3f} m)"),
            ("final position error", f"{self.final_position_error_m * 100:.1f} cm"),
            ("mean speed", f"{self.mean_speed_mps:.3f} m/s start to stop, {self.steady_speed_mps:.3f} m/s "
                           "in steady walking"),
            ("CoM RMS error vs plan", f"{self.com_rms_error_m * 1000:.1f} mm"),
            ("CoM RMS error vs MPC ref", f"{self.com_tracking_rms_m * 1000:.1f} mm"),
            ("min MoS (measured XCoM)", f"{self.min_mos_m * 100:+.1f} cm "
                                        f"({self.min_mos_single_support_m * 100:+.1f} cm in single support)"),
            ("max foot slip per stance", f"{self.max_foot_slip_m * 1000:.1f} mm"),
            ("max |torque| / limit", f"{self.max_torque_ratio:.2f}"),
            ("MPC solve median / p99", f"{self.mpc_median_us:.0f} / {self.mpc_p99_us:.0f} us "
                                       f"({self.mpc_fallbacks} solver fallbacks, "
                                       f"{self.mpc_violations} with a soft constraint violated)"),
            ("WBC tick median / p99", f"{self.wbc_median_us:.0f} / {self.wbc_p99_us:.0f} us "
                                      f"({self.wbc_failures} held commands)"),
            ("real-time factor", f"{self.real_time_factor:.2f}x ({self.sim_time_s:.2f} s simulated in "
                                 f"{self.wall_time_s:.2f} s)"),
            ("time split", ", ".join(f"{k} {v:.2f} s" for k, v in self.time_split_s.items())),
            ("cpu", self.cpu),
        ]
        width = max(len(r[0]) for r in rows)
        return "\n".join(f"  {name:<{width}}  {value}" for name, value in rows)


def strict_json_value(value: object) -> object:
    """``value`` with every non-finite float (at any depth of dicts, lists, tuples) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json_value(v) for v in value]
    return value


def foot_slip_per_stance(t_s: np.ndarray, foot_w: np.ndarray, planned: np.ndarray,
                         measured: np.ndarray) -> np.ndarray:
    """Largest horizontal drift of a sole during each planned stance, from its position shortly after landing.

    Args:
        t_s: tick times (N,) [s].
        foot_w: measured sole positions (N, 3) [m].
        planned: planned contact flags (N,).
        measured: measured contact flags (N,).

    Returns:
        one slip value [m] per planned stance interval.
    """
    planned = planned.astype(bool)
    slips = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], planned.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        anchor_t = t_s[start] + SLIP_ANCHOR_DELAY_S
        idx = np.arange(start, stop)
        idx = idx[(t_s[idx] >= anchor_t) & measured[idx].astype(bool)]
        if idx.size < 2:
            continue
        xy = foot_w[idx, :2]
        slips.append(float(np.max(np.linalg.norm(xy - xy[0], axis=1))))
    return np.asarray(slips)


def _steady_speed(t: np.ndarray, com: np.ndarray, steps: tuple, t_last: float) -> float:
    """Horizontal CoM speed [m/s] from the second touchdown to the last lift-off (no start, no stop)."""
    if len(steps) < 4:
        return float("nan")
    t0, t1 = steps[1].t_touchdown_s, min(steps[-1].t_liftoff_s, t_last)
    if t1 <= t0 or t1 > t[-1]:
        return float("nan")
    i0, i1 = np.searchsorted(t, [t0, t1])
    i1 = min(i1, len(t) - 1)
    return float(np.linalg.norm(com[i1, :2] - com[i0, :2]) / (t[i1] - t[i0]))


def _pct(x: np.ndarray, q: float) -> float:
    x = x[np.isfinite(x)]
    return float(np.percentile(x, q)) if x.size else float("nan")


def _finite_min(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.min()) if x.size else float("nan")


def _finite_max(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.max()) if x.size else float("nan")


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def summarize(result: WalkResult) -> WalkSummary:
    """Compute the :class:`WalkSummary` of a :class:`controller.walk.WalkResult`, complete or partial (a log
    of any length, zero ticks included)."""
    log = result.log
    t = log["t_s"]
    n = len(t)
    the_plan = result.plan
    t0 = result.config.settle_s
    walking = t >= t0
    com = log["com_w"]
    start = np.flatnonzero(walking)[0] if walking.any() else 0
    plan_start = the_plan.sample(t0).com_w[0]
    plan_end = result.goal_plan.sample(result.goal_plan.t_end_s).com_w[0]  # the commanded goal
    distance = float(np.linalg.norm(com[-1, :2] - com[start, :2])) if walking.any() else 0.0
    planned_distance = float(np.linalg.norm(plan_end[:2] - plan_start[:2]))
    completed_walk = result.status == "completed"
    final_err = float(np.linalg.norm(com[-1, :2] - plan_end[:2])) if completed_walk and n else float("nan")
    steps = the_plan.footsteps
    t_last = np.inf if completed_walk else result.stop_time_s
    completed = sum(1 for fs in steps if fs.t_touchdown_s <= t_last)
    walk_time = min(t[-1], t0 + the_plan.duration_s) - t0 if walking.any() else 0.0
    err_plan = np.linalg.norm(com[walking] - log["com_plan_w"][walking], axis=1)
    err_ref = np.linalg.norm(com[walking] - log["com_ref_w"][walking], axis=1)
    planned, measured = log["contact_planned"], log["contact_measured"]
    slips = np.concatenate([
        foot_slip_per_stance(t, log["left_foot_w"], planned[:, 0], measured[:, 0]),
        foot_slip_per_stance(t, log["right_foot_w"], planned[:, 1], measured[:, 1]),
    ])
    tau_max = np.asarray(result.robot.tau_max, float)
    ratio = _finite_max(np.abs(log["tau"]) / tau_max)
    mpc_us = log["mpc_solve_us"]
    sim_time = float(n * result.timestep_s)
    return WalkSummary(
        status=result.status,
        stop_reason=result.reason,
        stop_time_s=result.stop_time_s,
        ticks_completed=n,
        fell=result.fell,
        fall_reason=result.fall_reason,
        steps_completed=int(completed),
        steps_planned=len(steps),
        distance_m=distance,
        planned_distance_m=planned_distance,
        final_position_error_m=final_err,
        mean_speed_mps=distance / walk_time if walk_time > 0 else float("nan"),
        steady_speed_mps=_steady_speed(t, com, steps, t_last) if n else float("nan"),
        com_rms_error_m=_rms(err_plan),
        com_tracking_rms_m=_rms(err_ref),
        min_mos_m=_finite_min(log["mos_m"][walking]),
        min_mos_single_support_m=_finite_min(log["mos_m"][walking & (planned.sum(axis=1) == 1)]),
        max_foot_slip_m=float(slips.max()) if slips.size else 0.0,
        max_torque_ratio=ratio,
        mpc_median_us=_pct(mpc_us, 50),
        mpc_p99_us=_pct(mpc_us, 99),
        mpc_fallbacks=int(np.sum(log["mpc_fallback"] == 1)),
        mpc_violations=int(np.sum((log["mpc_ok"] == 0) & (log["mpc_fallback"] == 0))),
        wbc_median_us=_pct(log["wbc_solve_us"], 50),
        wbc_p99_us=_pct(log["wbc_solve_us"], 99),
        wbc_failures=int(np.sum(log["wbc_ok"] == 0)),
        real_time_factor=sim_time / result.wall_time_s if result.wall_time_s > 0 else float("nan"),
        sim_time_s=sim_time,
        wall_time_s=result.wall_time_s,
        time_split_s={k: round(v, 3) for k, v in result.time_split_s.items()},
        cpu=cpu_model(),
    )
