"""Benchmark the MuJoCo test bed: real-time factor of a 1 kHz Python PD + gravity-compensation loop.

Usage: ``python bench/sim.py [--robot talos] [--duration 2.0] [--json]``. Prints the median and p99
of one physics step (``Sim.step``) and of one full loop tick (``Sim.state`` + PD torque + step), the
raw real-time factor (simulated time / wall time of the loop; also for the median step alone) and
the CPU model. With ``--json`` the
last stdout line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from robots import Sim, SimConfig, build_standing_pd, detect_fall, load_robot


def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo ('unknown' elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def main(argv: list[str] | None = None) -> dict[str, float | str]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="talos")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    parser.add_argument("--timestep", type=float, default=1e-3, help="physics step [s]")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    robot = load_robot(args.robot)
    sim = Sim(robot, SimConfig(timestep_s=args.timestep))
    pd = build_standing_pd(robot, timestep_s=args.timestep)
    data = robot.new_data()
    n = round(args.duration / sim.timestep_s)
    step_ns = np.empty(n)
    tick_ns = np.empty(n)
    wall0 = time.perf_counter_ns()
    for k in range(n):
        t0 = time.perf_counter_ns()
        tau = pd.torque(robot, data, sim.state())
        t1 = time.perf_counter_ns()
        sim.step(tau)
        t2 = time.perf_counter_ns()
        step_ns[k] = t2 - t1
        tick_ns[k] = t2 - t0
    wall_s = (time.perf_counter_ns() - wall0) * 1e-9
    fell = detect_fall(sim.true_state(), robot)
    result: dict[str, float | str] = {
        "robot": robot.name,
        "sim_time_s": n * sim.timestep_s,
        "real_time_factor": n * sim.timestep_s / wall_s,
        "step_only_real_time_factor": sim.timestep_s / (float(np.median(step_ns)) * 1e-9),
        "step_median_us": float(np.median(step_ns) * 1e-3),
        "step_p99_us": float(np.percentile(step_ns, 99) * 1e-3),
        "tick_median_us": float(np.median(tick_ns) * 1e-3),
        "tick_p99_us": float(np.percentile(tick_ns, 99) * 1e-3),
        "fell": fell.fell,
        "cpu": cpu_model(),
    }
    print(f"robot {robot.name}, {n} steps of {sim.timestep_s * 1e3:.2f} ms, standing PD (fell: {fell.fell})")
    print(f"Sim.step     median {result['step_median_us']:8.1f} us   p99 {result['step_p99_us']:8.1f} us")
    print(f"loop tick    median {result['tick_median_us']:8.1f} us   p99 {result['tick_p99_us']:8.1f} us")
    print(
        f"real-time factor  {result['real_time_factor']:.1f}x for the whole loop, "
        f"{result['step_only_real_time_factor']:.1f}x for Sim.step alone   cpu: {result['cpu']}"
    )
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
