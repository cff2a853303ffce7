"""Benchmark the closed loop: real-time factor of the default Talos walk, with the time split.

Usage: ``python bench/walk.py [--steps 10] [--speed 0.4] [--wbc-periods 0.001,0.002] [--memory-steps N]
[--full] [--json]``. Runs the walk in MuJoCo (simulation included) once per whole-body QP period, in the
same process one after the other, and prints for each the real-time factor, the per-tick cost of each part
(planner, MPC, WBC, physics, log, and the rest of the loop: state read, fall check, bookkeeping), the MPC
and WBC solve medians and p99, and the CPU. With ``--memory-steps N`` (``--full``: 200), then a long walk
of N steps (a few minutes for 200) in a process of its own, for its peak resident memory and final error
(``peak_rss_mb_<N>_steps``, ``final_error_m_<N>_steps``). With ``--json`` the last stdout line is one JSON
object (keys for the first period; the others under ``by_wbc_period``).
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
from reference import GaitRequest


def measure(steps: int, speed: float, wbc_period_s: float,
            step_adaptation: bool = False) -> dict[str, object]:
    """One walk; its real-time factor, time split per tick and solve-time statistics."""
    result = run_walk(WalkConfig(gait=GaitRequest(speed_mps=speed, n_steps=steps), wbc_period_s=wbc_period_s,
                                 step_adaptation=step_adaptation))
    s = summarize(result)
    n_ticks = len(result.log["t_s"])
    per_tick_us = {k: 1e6 * v / n_ticks for k, v in result.time_split_s.items()}
    # the rest of the loop's wall time: reading the state (Sim.state), fall check, loop bookkeeping
    per_tick_us["state+loop"] = 1e6 * result.wall_time_s / n_ticks - sum(per_tick_us.values())
    print(f"WBC every {1e3 * wbc_period_s:.0f} ms: real-time factor {s.real_time_factor:.2f}x "
          f"({s.sim_time_s:.2f} s simulated in {s.wall_time_s:.2f} s), fell: {s.fell}, "
          f"final error {100 * s.final_position_error_m:.1f} cm, slip {1000 * s.max_foot_slip_m:.1f} mm"
          + (f", {len(result.adaptations)} step adaptations" if step_adaptation else ""))
    print(f"  MPC solve median {s.mpc_median_us:.0f} us, p99 {s.mpc_p99_us:.0f} us (every 10 ms)")
    print(f"  WBC tick  median {s.wbc_median_us:.0f} us, p99 {s.wbc_p99_us:.0f} us")
    print("  mean cost per 1 ms tick: " + ", ".join(f"{k} {v:.0f} us" for k, v in per_tick_us.items()),
          flush=True)
    return {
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


def long_walk_child(steps: int, speed: float) -> None:
    """In a process of its own: one walk of ``steps`` steps; print its peak RSS and final error as JSON."""
    s = summarize(run_walk(WalkConfig(gait=GaitRequest(speed_mps=speed, n_steps=steps))))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB
    print(json.dumps({"peak_rss_mb": peak_mb, "final_error_m": s.final_position_error_m, "status": s.status,
                      "ticks": s.ticks_completed, "real_time_factor": s.real_time_factor}))


def measure_memory(steps: int, speed: float) -> dict[str, object]:
    """Peak resident memory [MB] and final error [m] of a ``steps``-step walk, in a fresh process."""
    proc = subprocess.run([sys.executable, __file__, "--long-walk-child", str(steps), "--speed", str(speed)],
                          capture_output=True, text=True, check=True)
    child = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"{steps}-step walk: peak RSS {child['peak_rss_mb']:.0f} MB over {child['ticks']} ticks, "
          f"{child['status']}, final error {100 * (child['final_error_m'] or float('nan')):.1f} cm, "
          f"real-time factor {child['real_time_factor']:.2f}x", flush=True)
    return {f"peak_rss_mb_{steps}_steps": child["peak_rss_mb"], f"final_error_m_{steps}_steps":
            child["final_error_m"], f"status_{steps}_steps": child["status"]}


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--speed", type=float, default=0.4)
    parser.add_argument("--wbc-periods", default="0.001,0.002", help="comma-separated WBC periods [s]")
    parser.add_argument("--memory-steps", type=int, default=0,
                        help="steps of a long walk whose peak memory is measured (0: none; 200: minutes)")
    parser.add_argument("--full", action="store_true", help="also the 200-step memory walk")
    parser.add_argument("--long-walk-child", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--step-adaptation", action="store_true",
                        help="the MPC moves the footsteps (WalkConfig.step_adaptation)")
    args = parser.parse_args(argv)
    if args.long_walk_child:
        long_walk_child(args.long_walk_child, args.speed)
        return {}
    periods = [float(p) for p in args.wbc_periods.split(",")]
    print(f"default walk: {args.steps} steps at {args.speed} m/s on {cpu_model()}"
          f"{', step adaptation' if args.step_adaptation else ''}")
    runs = {p: measure(args.steps, args.speed, p, args.step_adaptation) for p in periods}
    out: dict[str, object] = {**runs[periods[0]], "by_wbc_period": {str(p): r for p, r in runs.items()},
                              "cpu": cpu_model()}
    memory_steps = args.memory_steps or (200 if args.full else 0)
    if memory_steps:
        out.update(measure_memory(memory_steps, args.speed))
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
