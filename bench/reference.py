"""Speed of the reference planner: one MoS call, batched MoS, one step's CoM + swing trajectory at 1 kHz.

Usage: python bench/reference.py [--json] [--repeats N]
Prints median and p99 per measurement and the CPU model; with --json the last stdout line is one JSON
object (keys <what>_median_us, <what>_p99_us, cpu). Targets: batched MoS <= 1 us per point, one step
trajectory <= 100 us, a 17-knot MPC sample + support/BoS half-planes <= 60 us (also through
Plan.sample_with_halfplanes, one call). Also printed (JSON key first_plan_ms): the first plan() of the
process, which loads the compiled kernels of reference._kernels from numba's disk cache (or compiles them,
~2 s, after a change of that file).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import _bench  # drops bench/ from sys.path: this file is named like the package it measures
import numpy as np

from controller.mpc.config import MpcProblemConfig
from controller.mpc.knots import knot_times
from reference import GaitRequest, WalkerGeometry, mos, plan


def timings_us(fn: Callable[[], object], repeats: int) -> np.ndarray:
    """Wall time of each of ``repeats`` calls [us], after a few warm-up calls."""
    for _ in range(3):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = (time.perf_counter() - t0) * 1e6
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--repeats", type=int, default=300)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    cop_l, cop_r = np.array([0.25, 0.085]), np.array([0.0, -0.085])
    point = np.array([0.1, 0.0])
    points = rng.uniform(-0.3, 0.5, (100_000, 2))
    t_first = time.perf_counter()
    p = plan(GaitRequest(), WalkerGeometry())  # the first call loads (or compiles) the kernels
    first_plan_ms = (time.perf_counter() - t_first) * 1e3
    step = p.footsteps[4]
    t_step = np.arange(step.t_liftoff_s, step.t_liftoff_s + p.step_period_s, 1e-3)  # one period at 1 kHz
    cfg = MpcProblemConfig()
    # the MPC's 17 knot times from measurement times spread over the whole walk (start, steady, stop)
    knots = [knot_times(t, cfg) for t in np.linspace(p.t0_s, p.t_end_s - 0.5, 37)]

    def one_step(pl) -> Callable[[], None]:
        def run() -> None:
            pl.sample_com(t_step)
            pl.sample_foot(step.side, t_step)
        return run

    def mpc_knots(pl) -> Callable[[], None]:
        state = {"i": 0}

        def run() -> None:  # what controller.mpc.from_plan.mpc_reference_from_plan asks for every 10 ms
            t = knots[state["i"] % len(knots)]
            state["i"] += 1
            pl.sample(t)
            pl.support_halfplanes(t, n_rows=cfg.n_support_rows)
            pl.bos_halfplanes(t, None, n_rows=cfg.n_bos_rows)
        return run

    def mpc_knots_fused(pl) -> Callable[[], None]:
        state = {"i": 0}

        def run() -> None:  # the same through Plan.sample_with_halfplanes (one time validation)
            t = knots[state["i"] % len(knots)]
            state["i"] += 1
            pl.sample_with_halfplanes(t, n_support_rows=cfg.n_support_rows, n_bos_rows=cfg.n_bos_rows)
        return run

    results = {}
    results["mos_single"] = timings_us(lambda: mos(point, cop_l, cop_r), args.repeats)
    results["mos_batched_100k"] = timings_us(lambda: mos(points, cop_l, cop_r), max(20, args.repeats // 10))
    results["step_trajectory"] = timings_us(one_step(p), args.repeats)
    results["plan_sample_17"] = timings_us(mpc_knots(p), args.repeats)
    results["plan_sample_17_fused"] = timings_us(mpc_knots_fused(p), args.repeats)
    results["plan_sample_scalar"] = timings_us(lambda: p.sample(2.0), args.repeats)
    results["plan_build"] = timings_us(
        lambda: plan(GaitRequest(), WalkerGeometry()), max(10, args.repeats // 30)
    )
    cpu = _bench.cpu_model()
    print(f"cpu: {cpu}")
    summary: dict[str, float | str] = {}
    for name, us in results.items():
        med, p99 = float(np.median(us)), float(np.percentile(us, 99))
        summary[f"{name}_median_us"] = med
        summary[f"{name}_p99_us"] = p99
        print(f"{name:>24}: median {med:10.1f} us   p99 {p99:10.1f} us   ({len(us)} runs)")
    per_point = summary["mos_batched_100k_median_us"] / len(points)
    summary["mos_batched_per_point_us"] = per_point
    summary["mos_batched_per_point_p99_us"] = summary["mos_batched_100k_p99_us"] / len(points)
    print(f"{'mos per point':>24}: {per_point:.4f} us (target <= 1 us)")
    print(f"{'step trajectory':>24}: {len(t_step)} samples of CoM + swing foot (target <= 100 us)")
    print(f"{'plan sample 17':>24}: sample + support + BoS at 17 MPC knots (target <= 60 us), fused: 1 call")
    print(f"{'first plan':>24}: {first_plan_ms:.0f} ms (kernels loaded from the numba cache or compiled)")
    summary["first_plan_ms"] = first_plan_ms
    summary["cpu"] = cpu
    if args.json:
        print(json.dumps(summary))


if __name__ == "__main__":
    main()
