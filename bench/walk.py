"""Benchmark the closed loop: real-time factor of each robot's default walk, with the time split.

Usage: ``python bench/walk.py [--robots talos,g1,icub] [--steps 10] [--speed S] [--wbc-periods 0.001,0.002]
[--memory-steps N] [--full] [--json] [--step-adaptation]``. By default each robot once at the 1 ms WBC
(about a minute); ``--full`` adds the 2 ms WBC period and the 200-step memory walk.
``--speed`` defaults to each robot's own
(``robots.gait``: 0.4 m/s for Talos). Runs the walk in MuJoCo (simulation included) once per robot and
whole-body QP period, one after the other, and prints for each the real-time factor, the per-tick cost of each
part (planner: the plan sampled on the tick grid and, with ``--step-adaptation``, the re-plans of the
MPC-period hooks; MPC: its reference, solve and the period's whole-body references; WBC, physics, log, and the
rest of the loop: state read, fall check, bookkeeping), the MPC and WBC solve medians and p99, and the CPU.
With ``--memory-steps N`` (``--full``: 200), then a long walk of the first robot, N steps (a few minutes for
200), in a process of its own, for its peak resident memory and final error (``peak_rss_mb_<N>_steps``,
``final_error_m_<N>_steps``). With ``--json`` the last stdout line is one JSON object (keys for the first
robot's first period; the others under ``by_wbc_period`` and ``by_robot``).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys

import _bench  # noqa: F401  (must come first: fixes sys.path)

from controller.walk import WalkConfig, run_walk
from controller.walk.summary import cpu_model, summarize
from robots import load_robot
from robots.gait import default_gait


def measure(robot: str, steps: int, speed: float | None, wbc_period_s: float,
            step_adaptation: bool = False) -> dict[str, object]:
    """One walk; its real-time factor, time split per tick and solve-time statistics."""
    gait = default_gait(load_robot(robot), speed_mps=speed, n_steps=steps)
    result = run_walk(WalkConfig(robot=robot, gait=gait, wbc_period_s=wbc_period_s,
                                 step_adaptation=step_adaptation))
    s = summarize(result)
    n_ticks = len(result.log["t_s"])
    per_tick_us = {k: 1e6 * v / n_ticks for k, v in result.time_split_s.items()}
    # the rest of the loop's wall time: reading the state (Sim.state), fall check, loop bookkeeping
    per_tick_us["state+loop"] = 1e6 * result.wall_time_s / n_ticks - sum(per_tick_us.values())
    print(f"{robot}, {gait.speed_mps} m/s, WBC every {1e3 * wbc_period_s:.0f} ms: "
          f"real-time factor {s.real_time_factor:.2f}x "
          f"({s.sim_time_s:.2f} s simulated in {s.wall_time_s:.2f} s), fell: {s.fell}, "
          f"final error {100 * s.final_position_error_m:.1f} cm, slip {1000 * s.max_foot_slip_m:.1f} mm"
          + (f", {len(result.adaptations)} step adaptations" if step_adaptation else ""))
    print(f"  MPC solve median {s.mpc_median_us:.0f} us, p99 {s.mpc_p99_us:.0f} us (every 10 ms)")
    print(f"  WBC tick  median {s.wbc_median_us:.0f} us, p99 {s.wbc_p99_us:.0f} us")
    print("  mean cost per 1 ms tick: " + ", ".join(f"{k} {v:.0f} us" for k, v in per_tick_us.items()),
          flush=True)
    return {
        "robot": robot,
        "speed_mps": gait.speed_mps,
        "real_time_factor": s.real_time_factor,
        "fell": s.fell,
        "step_adaptations": len(result.adaptations),
        "ticks": n_ticks,
        "tick_median_us": 1e6 * result.wall_time_s / n_ticks,
        "mpc_median_us": s.mpc_median_us,
        "mpc_p99_us": s.mpc_p99_us,
        "wbc_median_us": s.wbc_median_us,
        "wbc_p99_us": s.wbc_p99_us,
        **{f"split_{k}_per_tick_us": v for k, v in per_tick_us.items()},
    }


def long_walk_child(robot: str, steps: int, speed: float | None) -> None:
    """In a process of its own: one walk of ``steps`` steps; print its peak RSS and final error as JSON."""
    gait = default_gait(load_robot(robot), speed_mps=speed, n_steps=steps)
    s = summarize(run_walk(WalkConfig(robot=robot, gait=gait)))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB
    print(json.dumps({"peak_rss_mb": peak_mb, "final_error_m": s.final_position_error_m, "status": s.status,
                      "ticks": s.ticks_completed, "real_time_factor": s.real_time_factor}))


def measure_memory(robot: str, steps: int, speed: float | None) -> dict[str, object]:
    """Peak resident memory [MB] and final error [m] of a ``steps``-step walk, in a fresh process."""
    cmd = [sys.executable, __file__, "--long-walk-child", str(steps), "--robots", robot]
    if speed is not None:
        cmd += ["--speed", str(speed)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    child = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"{robot}, {steps}-step walk: peak RSS {child['peak_rss_mb']:.0f} MB over {child['ticks']} ticks, "
          f"{child['status']}, final error {100 * (child['final_error_m'] or float('nan')):.1f} cm, "
          f"real-time factor {child['real_time_factor']:.2f}x", flush=True)
    return {f"peak_rss_mb_{steps}_steps": child["peak_rss_mb"], f"final_error_m_{steps}_steps":
            child["final_error_m"], f"status_{steps}_steps": child["status"]}


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="talos,g1,icub", help="comma-separated robot names")
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--speed", type=float, default=None, help="[m/s]; default: each robot's")
    parser.add_argument("--wbc-periods", default=None,
                        help="comma-separated WBC periods [s] (default 0.001; --full: 0.001,0.002)")
    parser.add_argument("--memory-steps", type=int, default=0,
                        help="steps of a long walk whose peak memory is measured (0: none; 200: minutes)")
    parser.add_argument("--full", action="store_true", help="also the 200-step memory walk")
    parser.add_argument("--long-walk-child", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--step-adaptation", action="store_true",
                        help="the MPC moves the footsteps (WalkConfig.step_adaptation)")
    args = parser.parse_args(argv)
    periods = [float(p) for p in (args.wbc_periods or ("0.001,0.002" if args.full else "0.001")).split(",")]
    robots = [r for r in args.robots.split(",") if r]
    if args.long_walk_child:
        long_walk_child(robots[0], args.long_walk_child, args.speed)
        return {}
    print(f"default walks: {args.steps} steps on {cpu_model()}"
          f"{', step adaptation' if args.step_adaptation else ''}")
    by_robot = {r: {p: measure(r, args.steps, args.speed, p, args.step_adaptation) for p in periods}
                for r in robots}
    first = by_robot[robots[0]]
    out: dict[str, object] = {**first[periods[0]], "by_wbc_period": {str(p): r for p, r in first.items()},
                              "by_robot": {r: {str(p): v for p, v in runs.items()}
                                           for r, runs in by_robot.items()},
                              "cpu": cpu_model()}
    memory_steps = args.memory_steps or (200 if args.full else 0)
    if memory_steps:
        out.update(measure_memory(robots[0], memory_steps, args.speed))
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
