"""The walking acceptance runs: straight at 0.2/0.4/0.6 m/s, turning, side-stepping, and push recovery.

Usage: ``python bench/walk_matrix.py [--full] [--only straight,turn,side,push] [--steps N] [--step-adaptation]
[--json]``.
By default (under a minute) one walk: straight at 0.4 m/s, 10 steps. ``--full`` runs the whole matrix (20-step
straight walks at 0.2 / 0.4 / 0.6 m/s, turning, side-stepping and the push bisections; about half an hour);
``--only`` picks groups of it. Each run is a full closed-loop walk in MuJoCo; prints one line per run (fall,
final position error, slip, min MoS, real-time factor) and, for pushes at mid single support while walking at
0.4 m/s, the largest lateral and forward impulse (0.1 s long) survived with the ZMP-only and the ZMP + MoS
constraint sets (bisection).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import _bench  # noqa: F401  (must come first: fixes sys.path)
import numpy as np

from controller.mpc import MpcConfig, MpcProblemConfig
from controller.walk import PushConfig, WalkConfig, geometry_from_robot, run_walk
from controller.walk.summary import cpu_model, summarize
from reference import GaitRequest, plan
from robots import load_robot

PUSH_DURATION_S = 0.1


def _run(cfg: WalkConfig) -> dict[str, object]:
    s = summarize(run_walk(cfg))
    return {"fell": s.fell, "reason": s.fall_reason, "steps": s.steps_completed,
            "final_error_m": s.final_position_error_m, "slip_m": s.max_foot_slip_m,
            "min_mos_m": s.min_mos_m, "rtf": s.real_time_factor, "distance_m": s.distance_m}


def _line(name: str, r: dict[str, object]) -> str:
    return (f"  {name:<28} fell={r['fell']!s:<5} steps={r['steps']:>2} "
            f"final_err={100 * r['final_error_m']:5.1f} cm slip={1000 * r['slip_m']:5.1f} mm "
            f"minMoS={100 * r['min_mos_m']:+5.1f} cm rtf={r['rtf']:.2f}x")


def mid_single_support_time(cfg: WalkConfig, step_index: int) -> float:
    """Time [s] at the middle of the single support of footstep ``step_index`` (walk clock)."""
    robot = load_robot(cfg.robot)
    p = plan(cfg.gait, geometry_from_robot(robot), t0_s=cfg.settle_s)
    fs = p.footsteps[step_index]
    return 0.5 * (fs.t_liftoff_s + fs.t_touchdown_s)


def largest_survived_impulse(base: WalkConfig, direction: np.ndarray, *, lo_n: float = 0.0,
                             hi_n: float = 800.0, iterations: int = 5) -> float:
    """Bisection on the push force [N] (0.1 s at mid single support); returns the survived impulse [N s]."""
    t_push = mid_single_support_time(base, 3)
    for _ in range(iterations):
        mid = 0.5 * (lo_n + hi_n)
        force = tuple(float(f) for f in mid * direction)
        r = _run(replace(base, push=PushConfig(force_w=force, start_s=t_push, duration_s=PUSH_DURATION_S)))
        print(f"    {mid:6.1f} N for {PUSH_DURATION_S} s at t = {t_push:.3f} s: "
              f"{'fell' if r['fell'] else 'survived'}", flush=True)
        lo_n, hi_n = (mid, hi_n) if not r["fell"] else (lo_n, mid)
    return lo_n * PUSH_DURATION_S


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole matrix (about half an hour)")
    parser.add_argument("--only", default=None, help="groups of the matrix: straight,turn,side,push")
    parser.add_argument("--steps", type=int, default=None,
                        help="steps of the straight walks (default: 20 in the matrix, 10 in the quick run)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--step-adaptation", action="store_true",
                        help="the MPC moves the footsteps (WalkConfig.step_adaptation)")
    args = parser.parse_args(argv)
    adapt = args.step_adaptation
    quick = not args.full and args.only is None
    which = {"straight"} if quick else set((args.only or "straight,turn,side,push").split(","))
    speeds = (0.4,) if quick else (0.2, 0.4, 0.6)
    steps = args.steps if args.steps is not None else (10 if quick else 20)
    out: dict[str, object] = {"cpu": cpu_model(), "step_adaptation": adapt}
    print(f"walk matrix on {out['cpu']}{', step adaptation' if adapt else ''}")
    if "straight" in which:
        for v in speeds:
            r = _run(WalkConfig(gait=GaitRequest(speed_mps=v, n_steps=steps), step_adaptation=adapt))
            out[f"straight_{v}"] = r
            print(_line(f"straight {v} m/s, {steps} steps", r), flush=True)
    if "turn" in which:
        r = _run(WalkConfig(gait=GaitRequest(n_steps=10, turn_rate_rps=0.3), step_adaptation=adapt))
        out["turn_0.3"] = r
        print(_line("turn 0.3 rad/s, 10 steps", r), flush=True)
    if "side" in which:
        r = _run(WalkConfig(gait=GaitRequest(n_steps=10, lateral_speed_mps=0.1), step_adaptation=adapt))
        out["side_0.1"] = r
        print(_line("sideways 0.1 m/s, 10 steps", r), flush=True)
    if "push" in which:
        for cset in ("zmp", "zmp+mos"):
            mpc = MpcConfig(problem=MpcProblemConfig(constraint_set=cset))
            base = WalkConfig(gait=GaitRequest(n_steps=8), mpc=mpc, step_adaptation=adapt)
            directions = (("lateral", np.array([0.0, 1.0, 0.0])), ("forward", np.array([1.0, 0.0, 0.0])))
            for name, direction in directions:
                impulse = largest_survived_impulse(base, direction)
                out[f"push_{name}_{cset}_Ns"] = impulse
                print(f"  push {name:<8} {cset:<8} largest survived impulse {impulse:5.1f} N s "
                      f"({impulse / PUSH_DURATION_S:.0f} N for {PUSH_DURATION_S} s)", flush=True)
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
