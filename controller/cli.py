"""Command-line entry point: ``saddlewalk walk`` (also ``python -m controller walk``).

Exit codes (one meaning each; scripts may rely on them):
  0    the walk completed, standing
  1    the robot fell
  2    bad input: an argument or a gait that cannot be walked (nothing ran; the message names the flag)
  3    controller failure: a component raised, or the whole-body QP held its command too long
  4    physics divergence (NaN, inf or huge state in MuJoCo)
  5    output error: --out cannot hold the files (checked before the simulation)
  130  interrupted (Ctrl-C, SIGTERM)
Every run that started writes what it has (log.npz, summary.json with its status and reason, the plots
when they can be drawn). No traceback for these failures; --debug shows it.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import re
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from controller.study.cli import add_study_commands
from reference.errors import InvalidParameterError, SaddlewalkError, SolverError

__all__ = ["EXIT_CODES", "build_parser", "main", "push_force_from_args"]

EXIT_OK, EXIT_FELL, EXIT_BAD_ARGS, EXIT_CONTROLLER_FAILURE = 0, 1, 2, 3
EXIT_DIVERGED, EXIT_OUTPUT_ERROR, EXIT_INTERRUPTED = 4, 5, 130

#: Exit code of each walk status.
EXIT_CODES = {"completed": EXIT_OK, "fell": EXIT_FELL, "controller_error": EXIT_CONTROLLER_FAILURE,
              "diverged": EXIT_DIVERGED, "interrupted": EXIT_INTERRUPTED}

#: The flag that sets each configuration field (errors name the flag the user typed).
FIELD_FLAGS = {
    "robot": "--robot", "speed_mps": "--speed", "ramp_up_steps": "--ramp-steps",
    "ramp_down_steps": "--ramp-steps", "swing_law": "--swing-law", "step_length_m": "--step-length",
    "step_width_m": "--step-width", "n_steps": "--steps", "double_support_share": "--double-support",
    "turn_rate_rps": "--turn-rate",
    "lateral_speed_mps": "--lateral-speed", "mos_margin_m": "--mos-margin", "constraint_set": "--constraints",
    "force_w": "--push-force", "start_s": "--push-time", "duration_s": "--push-duration",
    "noise_seed": "--seed", "q_noise_std": "--noise", "v_noise_std": "--noise", "mass_scale": "--mass-scale",
    "friction": "--friction", "wbc_period_s": "--wbc-period", "max_held_wbc_ticks": "--max-held-wbc-ticks",
    "start_liftoff_mos_m": "--start-mos",
}

# an option value that starts with '-' and is a number or a vector ('-1,0,0', '-.5', '-inf')
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _margin_or_off(text: str) -> float | str:
    """``--start-mos``: a margin [m] or ``off``."""
    if text.strip().lower() == "off":
        return "off"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a margin in m or 'off', not {text!r}") from None


def _epilog() -> str:
    return __doc__.split("\n\n", 1)[1]


def _add_walk_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    w = sub.add_parser("walk", help="walk a humanoid in MuJoCo (default: Talos, 0.4 m/s, 10 steps)",
                       epilog=_epilog(), formatter_class=_HelpFormatter)
    w.add_argument("--robot", default="talos", help="robot name (see robots.ROBOT_CONFIGS)")
    w.add_argument("--speed", type=float, default=None,
                   help="forward speed [m/s] (default: the robot's, 0.4 for Talos; robots.gait)")
    w.add_argument("--step-length", type=float, default=None,
                   help="step length [m] (default: the robot's at that speed; robots.gait)")
    w.add_argument("--step-width", type=float, default=None,
                   help="step width between the soles [m] (default: the robot's nominal foot separation)")
    w.add_argument("--steps", type=int, default=10, help="number of steps")
    w.add_argument("--double-support", type=float, default=None, help="double-support share of a step [0-1)")
    w.add_argument("--ramp-steps", type=int, default=None,
                   help="steps over which the walk speeds up from rest and slows down to the stop, the step "
                        "length growing to --step-length (default: the robot's; 1 for Talos)")
    w.add_argument("--swing-law", default=None,
                   help="swing-foot progress: eq7 or minimum_jerk (default: the robot's; eq7 for Talos)")
    w.add_argument("--start-mos", type=_margin_or_off, default=None,
                   help="eq. 9 MoS [m] of the plan's XCoM at the first lift-off, given by leaning the CoM "
                        "forward before it, or 'off' for the start from rest (default: the robot's; 0.01 "
                        "for Talos)")
    w.add_argument("--turn-rate", type=float, default=0.0, help="turn rate [rad/s]")
    w.add_argument("--lateral-speed", type=float, default=0.0, help="side-stepping speed [m/s], left > 0")
    w.add_argument("--mos-margin", type=float, default=None, help="MoS margin of the MPC BoS constraint [m]")
    w.add_argument("--constraints", default=None,
                   help="MPC constraint set: none, zmp, zmp+mos, zmp+mos+terminal (default zmp+mos)")
    w.add_argument("--push-force", default=None,
                   help="push on the base [N]: a vector 'fx,fy,fz' in world axes, or a magnitude with "
                        "--push-direction")
    w.add_argument("--push-direction", default="0,1,0",
                   help="push direction 'x,y,z' for a magnitude (a negative one as --push-direction=-1,0,0 "
                        "or --push-direction -1,0,0)")
    w.add_argument("--push-time", type=float, default=None, help="push start [s] (default: mid-walk)")
    w.add_argument("--push-duration", type=float, default=0.1, help="push duration [s]")
    w.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    w.add_argument("--noise", type=float, default=0.0,
                   help="sensor noise std on the measured q and v (rad, m, per s); the planner starts from "
                        "the true stance")
    w.add_argument("--mass-scale", type=float, default=1.0,
                   help="model mismatch: simulated masses times this (the controller keeps the URDF's)")
    w.add_argument("--friction", type=float, default=1.0, help="sole-floor friction coefficient in MuJoCo")
    w.add_argument("--wbc-period", type=float, default=0.001,
                   help="whole-body QP period [s], a multiple of the 1 ms physics step and <= the 10 ms MPC "
                        "period; torques held between")
    w.add_argument("--max-held-wbc-ticks", type=int, default=100,
                   help="stop with a controller failure (exit 3) after this many whole-body QP solves in a "
                        "row that held the last command")
    w.add_argument("--out", type=Path, default=Path("out/walk"), help="output folder")
    w.add_argument("--viz", action="store_true", help="live meshcat viewer")
    w.add_argument("--no-replay", action="store_true", help="skip writing replay.html")
    w.add_argument("--quiet", action="store_true", help="no per-step progress lines")
    w.add_argument("--step-adaptation", action=argparse.BooleanOptionalAction, default=None,
                   help="move footsteps as the MPC adapts them: re-planned walk, retargeted swing (default: "
                        "the robot's at that speed, robots.gait.default_step_adaptation; fixed for Talos and "
                        "the G1, adapted for iCub from Froude number 0.03)")
    w.add_argument("--step-timing", action=argparse.BooleanOptionalAction, default=None,
                   help="with --step-adaptation: also move the touchdown of the swing in progress after a "
                        "push (controller.walk.timing; default: StepTimingConfig's, on, earlier touchdowns "
                        "only; --no-step-timing: off)")
    w.add_argument("--recovery-steps", type=int, default=None, metavar="N",
                   help="with --step-adaptation: add at most N steps to the walk after a large recovery "
                        "step, "
                        "so that it stops from a nominal stance at the goal (StepAdaptationConfig."
                        "max_recovery_steps; default: that field's)")
    w.add_argument("--recovery-in-place", action=argparse.BooleanOptionalAction, default=None,
                   help="with --step-adaptation: the added recovery steps step in place at the goal, the CoM "
                        "reference at rest there (StepAdaptationConfig.recovery_in_place; default: on)")
    w.add_argument("--travel-clearance", type=float, default=None, metavar="M",
                   help="with --step-adaptation: lift a retargeted swing by up to M metres while it still "
                        "has far to travel sideways (StepAdaptationConfig.travel_clearance_m; default: 0.02; "
                        "0: off)")
    w.add_argument("--bos-p", type=float, default=None, metavar="P",
                   help="exponent of the eq. 9 BoS, a = e = d_h / 2 of the robot's sole: 1 the diamond, "
                        "2 the ellipse (default: the robot's RobotConfig.bos_p: 2 for Talos, 1 for the G1 "
                        "and iCub); with step adaptation the BoS also holds the robot's soles where its "
                        "RobotConfig.bos_sole_inset_m is set (Talos)")
    w.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="any WalkConfig field by its dotted path, as in 'saddlewalk sweep', applied after "
                        "the other flags, e.g. mpc.problem.step_adaptation.mos_moves_footsteps=once_pushed "
                        "(repeatable; the robot is --robot's)")
    w.add_argument("--check", action="store_true",
                   help="check the arguments, the plan and --out, then exit (0, 2 or 5) without simulating")
    w.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    w.set_defaults(run=_walk)
    return w


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in the option help, the exit-code table kept as written."""


def build_parser() -> argparse.ArgumentParser:
    """The ``saddlewalk`` parser: one subparser per command (each registered by one call here)."""
    parser = argparse.ArgumentParser(prog="saddlewalk", description=__doc__.splitlines()[0],
                                     epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_walk_parser(sub)
    add_study_commands(sub)  # sweep, push
    return parser


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Option strings (of every subcommand) that take exactly one value."""
    out: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _value_options(sub)
        elif action.option_strings and action.nargs is None:
            out.update(action.option_strings)
    return out


def join_negative_values(argv: Sequence[str], value_options: set[str]) -> list[str]:
    """``--push-direction -1,0,0`` as ``--push-direction=-1,0,0``: argparse takes a value that starts with
    '-' and is not a plain number for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg in value_options and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
        else:
            out.append(arg)
            i += 1
    return out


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
        with np.errstate(over="ignore", invalid="ignore"):  # huge values: refused as non-finite below
            vec = values[0] * d / np.linalg.norm(d)
    else:
        raise InvalidParameterError("--push-force", force, "a number or 'fx,fy,fz' in N")
    if not np.all(np.isfinite(vec)):
        raise InvalidParameterError("--push-force", force, "finite values")
    return (float(vec[0]), float(vec[1]), float(vec[2]))


@functools.lru_cache(maxsize=4)
def _robot(name: str):
    """The robot model, loaded once per process (a fuzzed or repeated CLI call reuses it)."""
    from robots import ROBOT_CONFIGS, load_robot

    if name not in ROBOT_CONFIGS:
        raise InvalidParameterError("robot", name, f"one of {sorted(ROBOT_CONFIGS)}")
    return load_robot(name)


def _config_from_args(args: argparse.Namespace):
    from controller.mpc import MpcConfig
    from controller.walk import PushConfig, StepAdaptationConfig, StepTimingConfig, WalkConfig
    from robots import SimConfig
    from robots.gait import default_gait, default_step_adaptation

    robot = _robot(args.robot)
    gait = default_gait(robot, speed_mps=args.speed, n_steps=args.steps, turn_rate_rps=args.turn_rate,
                        lateral_speed_mps=args.lateral_speed, step_width_m=args.step_width,
                        step_length_m=args.step_length, double_support_share=args.double_support,
                        ramp_up_steps=args.ramp_steps, ramp_down_steps=args.ramp_steps,
                        swing_law=args.swing_law)
    if args.start_mos is not None:  # a margin, or "off": the start from rest (None in the request)
        gait = replace(gait, start_liftoff_mos_m=None if args.start_mos == "off" else args.start_mos)
    mpc_kw: dict[str, object] = {}
    if args.mos_margin is not None:
        mpc_kw["mos_margin_m"] = args.mos_margin
    if args.constraints is not None:
        mpc_kw["constraint_set"] = args.constraints
    sim = SimConfig(q_noise_std=args.noise, v_noise_std=args.noise, noise_seed=args.seed,
                    mass_scale=args.mass_scale, friction=args.friction)
    force = push_force_from_args(args.push_force, args.push_direction)
    push = PushConfig()
    if any(force):  # --push-time None: the walk pushes at the middle of the planned walk
        push = PushConfig(force_w=force, start_s=args.push_time, duration_s=args.push_duration)
    mpc = MpcConfig()
    mpc = replace(mpc, problem=replace(mpc.problem, **mpc_kw))
    adapt = (args.step_adaptation if args.step_adaptation is not None
             else default_step_adaptation(robot, gait.speed_mps))
    if args.step_timing is not None and not adapt:
        raise InvalidParameterError("--step-timing", args.step_timing, "used with --step-adaptation")
    if args.recovery_steps is not None and not adapt:
        raise InvalidParameterError("--recovery-steps", args.recovery_steps, "used with --step-adaptation")
    if args.recovery_in_place is not None and not adapt:
        raise InvalidParameterError("--recovery-in-place", args.recovery_in_place,
                                    "used with --step-adaptation")
    if args.travel_clearance is not None and not adapt:
        raise InvalidParameterError("--travel-clearance", args.travel_clearance,
                                    "used with --step-adaptation")
    given = {"max_recovery_steps": args.recovery_steps, "recovery_in_place": args.recovery_in_place,
             "travel_clearance_m": args.travel_clearance}
    recovery = {k: v for k, v in given.items() if v is not None}  # the rest: StepAdaptationConfig's defaults
    timing = StepTimingConfig() if args.step_timing is None else StepTimingConfig(enabled=args.step_timing)
    adaptation = StepAdaptationConfig(timing=timing, **recovery)
    cfg = WalkConfig(robot=args.robot, gait=gait, mpc=mpc, sim=sim, push=push,
                     wbc_period_s=args.wbc_period, max_held_wbc_ticks=args.max_held_wbc_ticks,
                     step_adaptation=adapt, adaptation=adaptation)
    if args.bos_p is not None:  # with the step adaptation the --set items give; they still come last
        cfg = replace(cfg, bos=_bos_from_args(args.bos_p, robot, _with_set(cfg, args.set).step_adaptation))
    return _with_set(cfg, args.set), robot


def _bos_from_args(bos_p: float, robot, step_adaptation: bool):
    """``--bos-p``: the robot's BoS (a = e = d_h / 2; with step adaptation its soles too, where its
    ``RobotConfig.bos_sole_inset_m`` says so) with that exponent."""
    from controller.walk import geometry_from_robot
    from controller.walk.config import robot_bos

    geometry = geometry_from_robot(robot)
    try:
        return robot_bos(robot.config, geometry, p=bos_p, holds_soles=step_adaptation)
    except InvalidParameterError as err:
        raise InvalidParameterError("--bos-p", bos_p, err.expected) from err


def _with_set(cfg, items: list[str]):
    """``cfg`` with the ``--set PATH=VALUE`` overrides (``controller.study.fields.apply_overrides``); an
    error names ``--set`` and the path."""
    from controller.study.fields import apply_overrides
    from controller.study.spec import parse_overrides

    overrides = parse_overrides(items, option="--set")
    if "robot" in overrides:
        raise InvalidParameterError("--set", f"robot={overrides['robot']}", "--robot to choose it")
    try:
        return apply_overrides(cfg, overrides)
    except InvalidParameterError as err:
        raise InvalidParameterError(f"--set {err.name}", err.value, err.expected) from err


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt('SIGTERM') in the main thread, as Ctrl-C does, while inside."""
    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt("SIGTERM")

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _stderr(line: str) -> None:
    print(f"saddlewalk: {line}", file=sys.stderr, flush=True)


def _walk(args: argparse.Namespace) -> int:
    from controller.walk import build_walk, prepare_output_dir, save_outputs
    from controller.walk.build import plan_walk
    from controller.walk.config import for_robot
    from controller.walk.summary import summarize

    cfg, robot = _config_from_args(args)
    g = cfg.gait
    problem = for_robot(cfg, robot.config).mpc.problem  # what the walk solves, with the robot's overrides
    print(f"saddlewalk: {cfg.robot}, {g.n_steps} steps at {g.speed_mps} m/s (step {g.step_length_m} m, "
          f"width {g.step_width_m:.3f} m), MPC {problem.constraint_set}, "
          f"margin {problem.mos_margin_m} m", flush=True)
    if args.check:
        planned = plan_walk(cfg, robot)
        _probe_out(args.out)
        print(f"check: ok ({len(planned.plan.footsteps)} footsteps over {planned.plan.duration_s:.2f} s; "
              f"--out {args.out} writable)")
        return EXIT_OK
    out = prepare_output_dir(args.out)
    progress = None if args.quiet else _flushed_print
    with _sigterm_interrupts():
        walk = build_walk(cfg, robot)
        if args.viz:
            from robots import WalkViewer

            with WalkViewer.live(robot) as viewer:
                print(f"meshcat viewer: {viewer.url}", flush=True)
                result = walk.run(progress=progress, viewer=viewer, notify=_stderr)
        else:
            result = walk.run(progress=progress, notify=_stderr)
        if result.status != "completed":
            _stderr(f"walk {result.status} at t = {result.stop_time_s:.3f} s: {result.reason}")
            if args.debug and result.error_traceback:
                print(result.error_traceback, file=sys.stderr)
            print("saving what was recorded ...", flush=True)
        summary = summarize(result)
        paths = save_outputs(result, out, summary=summary, replay=not args.no_replay)
    print("\nsummary")
    print(summary.table())
    print("outputs: " + ", ".join(str(p) for p in paths.values()), flush=True)
    return EXIT_CODES[result.status]


def _probe_out(out: Path) -> None:
    """--check: the output folder would be accepted (created if missing, written to, left as it was)."""
    from controller.walk.outputs import OUTPUT_FILES, OutputError

    out = Path(out)
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"output folder {str(out)!r}: {str(existing)!r} is a file, not a folder")
    for name in OUTPUT_FILES.values():
        if (out / name).is_dir():
            raise OutputError(f"{str(out / name)!r} is a folder: the walk writes a file of that name there")


def _flushed_print(line: str) -> None:
    print(line, flush=True)


#: a field name standing alone: not inside a dotted path (mpc.problem.constraint_set) or a flag (--robot)
_FIELD_WORD = re.compile(r"(?<![\w.-])(" + "|".join(sorted(FIELD_FLAGS, key=len, reverse=True))
                         + r")(?!\w|\.\w)")


def _flag_message(err: InvalidParameterError) -> str:
    """The error in the user's words: the flag they typed (and the field, for the API); the fields named
    in the explanation become their flags too."""
    flag = FIELD_FLAGS.get(err.name, err.name)
    field = "" if flag == err.name else f" ({err.name})"
    expected = _FIELD_WORD.sub(lambda m: FIELD_FLAGS[m.group(1)], str(err.expected))
    return f"invalid {flag} {err.value!r}{field}: expected {expected}"


def _fail(code: int, message: str, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    print(f"saddlewalk: error: {message}", file=sys.stderr, flush=True)
    return code


def main(argv: list[str] | None = None) -> int:
    """Run a ``saddlewalk`` command; returns its exit code (see the module docstring)."""
    from controller.walk.outputs import OutputError

    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(join_negative_values(argv, _value_options(parser)))  # exit 2 on bad syntax
    debug = bool(getattr(args, "debug", False))
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except KeyboardInterrupt as err:
        return _fail(EXIT_INTERRUPTED, f"interrupted ({err or 'SIGINT'}) outside the walk loop; any file "
                                       "already written is complete (written under a temporary name)", debug)
    except OutputError as err:
        return _fail(EXIT_OUTPUT_ERROR, f"{err} (--out)", debug)
    except InvalidParameterError as err:
        return _fail(EXIT_BAD_ARGS, _flag_message(err), debug)
    except SolverError as err:
        return _fail(EXIT_CONTROLLER_FAILURE, f"controller failure: {err}", debug)
    except SaddlewalkError as err:
        return _fail(EXIT_BAD_ARGS, f"{type(err).__name__}: {err}", debug)
    except MemoryError:
        return _fail(EXIT_CONTROLLER_FAILURE, "out of memory (take fewer steps)", debug)
    except OSError as err:
        return _fail(EXIT_OUTPUT_ERROR, f"{type(err).__name__}: {err}", debug)


if __name__ == "__main__":
    raise SystemExit(main())
