"""Command-line entry point: ``saddlewalk walk`` (also ``python -m controller walk``).

Exit codes: 0 the walk finished standing, 1 the robot fell, 2 bad arguments, 3 a solver failed with no
fallback (e.g. the whole-body QP on its very first tick).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from controller.study.cli import add_study_commands
from reference.errors import InvalidParameterError, SaddlewalkError, SolverError

__all__ = ["build_parser", "main", "push_force_from_args"]

EXIT_OK, EXIT_FELL, EXIT_BAD_ARGS, EXIT_CONTROLLER_FAILURE = 0, 1, 2, 3


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="saddlewalk", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    w = sub.add_parser("walk", help="walk a humanoid in MuJoCo (default: Talos, 0.4 m/s, 10 steps)",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    w.add_argument("--robot", default="talos", help="robot name (see robots.ROBOT_CONFIGS)")
    w.add_argument("--speed", type=float, default=None,
                   help="forward speed [m/s] (default: the robot's, 0.4 for Talos; robots.gait)")
    w.add_argument("--step-length", type=float, default=None,
                   help="step length [m] (default: the robot's at that speed; robots.gait)")
    w.add_argument("--step-width", type=float, default=None,
                   help="step width between the soles [m] (default: the robot's nominal foot separation)")
    w.add_argument("--steps", type=int, default=10, help="number of steps")
    w.add_argument("--double-support", type=float, default=None, help="double-support share of a step [0-1)")
    w.add_argument("--turn-rate", type=float, default=0.0, help="turn rate [rad/s]")
    w.add_argument("--lateral-speed", type=float, default=0.0, help="side-stepping speed [m/s], left > 0")
    w.add_argument("--mos-margin", type=float, default=None, help="MoS margin of the MPC BoS constraint [m]")
    w.add_argument("--constraints", default=None,
                   help="MPC constraint set: none, zmp, zmp+mos, zmp+mos+terminal (default zmp+mos)")
    w.add_argument("--push-force", default=None,
                   help="push on the base [N]: a vector 'fx,fy,fz' in world axes, or a magnitude with "
                        "--push-direction")
    w.add_argument("--push-direction", default="0,1,0", help="push direction 'x,y,z' for a magnitude")
    w.add_argument("--push-time", type=float, default=None, help="push start [s] (default: mid-walk)")
    w.add_argument("--push-duration", type=float, default=0.1, help="push duration [s]")
    w.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    w.add_argument("--noise", type=float, default=0.0, help="sensor noise std on q and v (rad, m, per s)")
    w.add_argument("--mass-scale", type=float, default=1.0,
                   help="model mismatch: simulated masses times this (the controller keeps the URDF's)")
    w.add_argument("--friction", type=float, default=1.0, help="sole-floor friction coefficient in MuJoCo")
    w.add_argument("--wbc-period", type=float, default=0.001,
                   help="whole-body QP period [s], a multiple of the 1 ms physics step; torques held between")
    w.add_argument("--out", type=Path, default=Path("out/walk"), help="output folder")
    w.add_argument("--viz", action="store_true", help="live meshcat viewer")
    w.add_argument("--no-replay", action="store_true", help="skip writing replay.html")
    w.add_argument("--quiet", action="store_true", help="no per-step progress lines")
    add_study_commands(sub)  # sweep, push
    return parser


def push_force_from_args(force: str | None, direction: str) -> tuple[float, float, float]:
    """Parse ``--push-force``: 'fx,fy,fz' [N] or a magnitude [N] along ``direction``."""
    if force is None:
        return (0.0, 0.0, 0.0)
    parts = [p for p in force.split(",") if p.strip()]
    try:
        values = [float(p) for p in parts]
    except ValueError as err:
        raise InvalidParameterError("--push-force", force, "a number or 'fx,fy,fz' in N") from err
    if len(values) == 3:
        vec = np.array(values)
    elif len(values) == 1:
        try:
            d = np.array([float(p) for p in direction.split(",")])
        except ValueError as err:
            raise InvalidParameterError("--push-direction", direction, "'x,y,z'") from err
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise InvalidParameterError("--push-direction", direction, "a non-zero finite 'x,y,z'")
        vec = values[0] * d / np.linalg.norm(d)
    else:
        raise InvalidParameterError("--push-force", force, "a number or 'fx,fy,fz' in N")
    if not np.all(np.isfinite(vec)):
        raise InvalidParameterError("--push-force", force, "finite values")
    return (float(vec[0]), float(vec[1]), float(vec[2]))


def _config_from_args(args: argparse.Namespace):
    from controller.walk import PushConfig, WalkConfig
    from robots import SimConfig, load_robot
    from robots.gait import default_gait

    robot = load_robot(args.robot)
    gait = default_gait(robot, speed_mps=args.speed, n_steps=args.steps, turn_rate_rps=args.turn_rate,
                        lateral_speed_mps=args.lateral_speed, step_width_m=args.step_width,
                        step_length_m=args.step_length, double_support_share=args.double_support)
    cfg = WalkConfig(robot=args.robot, gait=gait, wbc_period_s=args.wbc_period)
    mpc_kw: dict[str, object] = {}
    if args.mos_margin is not None:
        mpc_kw["mos_margin_m"] = args.mos_margin
    if args.constraints is not None:
        mpc_kw["constraint_set"] = args.constraints
    if mpc_kw:
        cfg = replace(cfg, mpc=replace(cfg.mpc, problem=replace(cfg.mpc.problem, **mpc_kw)))
    cfg = replace(cfg, sim=SimConfig(q_noise_std=args.noise, v_noise_std=args.noise, noise_seed=args.seed,
                                     mass_scale=args.mass_scale, friction=args.friction))
    force = push_force_from_args(args.push_force, args.push_direction)
    if any(force):  # --push-time None: run_walk pushes at the middle of the planned walk
        push = PushConfig(force_w=force, start_s=args.push_time, duration_s=args.push_duration)
        cfg = replace(cfg, push=push)
    return cfg, robot


def _walk(args: argparse.Namespace) -> int:
    from controller.walk import run_walk, save_outputs
    from controller.walk.summary import summarize

    cfg, robot = _config_from_args(args)
    g = cfg.gait
    print(f"saddlewalk: {cfg.robot}, {g.n_steps} steps at {g.speed_mps} m/s (step {g.step_length_m} m, "
          f"width {g.step_width_m:.3f} m), MPC {cfg.mpc.problem.constraint_set}, "
          f"margin {cfg.mpc.problem.mos_margin_m} m")
    progress = None if args.quiet else print
    if args.viz:
        from robots import WalkViewer

        with WalkViewer.live(cfg.robot) as viewer:
            print(f"meshcat viewer: {viewer.url}")
            result = run_walk(cfg, robot=robot, progress=progress, viewer=viewer)
    else:
        result = run_walk(cfg, robot=robot, progress=progress)
    summary = summarize(result)
    paths = save_outputs(result, args.out, summary=summary, replay=not args.no_replay)
    print("\nsummary")
    print(summary.table())
    print("outputs: " + ", ".join(str(p) for p in paths.values()))
    return EXIT_FELL if result.fell else EXIT_OK


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # argparse exits with 2 on bad syntax
    try:
        if args.command == "walk":
            return _walk(args)
        if hasattr(args, "handler"):
            return args.handler(args)
    except InvalidParameterError as err:
        print(f"saddlewalk: error: {err}", file=sys.stderr)
        return EXIT_BAD_ARGS
    except SolverError as err:
        print(f"saddlewalk: controller failure: {err}", file=sys.stderr)
        return EXIT_CONTROLLER_FAILURE
    except SaddlewalkError as err:
        print(f"saddlewalk: error: {type(err).__name__}: {err}", file=sys.stderr)
        return EXIT_BAD_ARGS
    return EXIT_BAD_ARGS


if __name__ == "__main__":
    raise SystemExit(main())
