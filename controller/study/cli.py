"""``saddlewalk sweep run|plot`` and ``saddlewalk push``: registered on the main parser by
:func:`add_study_commands`; each subcommand sets ``run`` (returns the exit code).

Exit codes: 0 every case ran (falls are results, not failures), 1 some cases ended as error rows, 2 bad
arguments or spec (before any case runs).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from reference.errors import InvalidParameterError

__all__ = ["add_study_commands"]

EXIT_OK, EXIT_CASE_ERRORS = 0, 1


def _engine_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None,
                   help="address tcp://HOST:PORT of a running Dask scheduler (instead of local processes)")
    p.add_argument("--timeout", type=float, default=None, help="per-case limit [s] (default: spec, 900)")
    p.add_argument("--retries", type=int, default=None, help="re-runs of a failed case (default 1)")
    p.add_argument("--keep-logs", action="store_true", help="keep each walk's log, summary and plot")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_study_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` (``run``, ``plot``) and ``push`` to the main parser's subcommands."""
    fmt = argparse.ArgumentDefaultsHelpFormatter
    sweep = sub.add_parser("sweep", help="run or plot a sweep over WalkConfig fields")
    sweep_sub = sweep.add_subparsers(dest="sweep_command", required=True)
    run = sweep_sub.add_parser("run", help="run a sweep spec (TOML) and/or command-line axes")
    run.add_argument("spec", nargs="?", type=Path, default=None, help="TOML sweep spec")
    run.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                     help="fixed override, e.g. gait.n_steps=4 (repeatable)")
    run.add_argument("--axis", action="append", default=[], metavar="PATH=V1,V2|START:STOP:STEP",
                     help="swept field, e.g. mpc.problem.constraint_set=zmp,zmp+mos (repeatable)")
    run.add_argument("--bisect", default=None, metavar="PATH=LO:HI:TOL",
                     help="per cell, the largest survivable value of PATH")
    run.add_argument("--bisect-direction", default=None, metavar="X,Y,Z",
                     help="for a vector field (push.force_w): the probed value times this direction")
    run.add_argument("--out", type=Path, required=True, help="results folder (a rerun resumes it)")
    _engine_options(run)
    run.set_defaults(run=_sweep_run)
    plot = sweep_sub.add_parser("plot", help="draw the standard figures of a results folder",
                                formatter_class=fmt)
    plot.add_argument("results", type=Path, help="results folder of a sweep or push study")
    plot.add_argument("--x", default=None, help="heatmap x axis (a dotted config field)")
    plot.add_argument("--y", default=None, help="heatmap y axis (a dotted config field)")
    plot.add_argument("--out", type=Path, default=None, help="figure folder (default: the results folder)")
    plot.set_defaults(run=_sweep_plot)

    push = sub.add_parser("push", help="largest survivable push by direction and phase (bisection)",
                          formatter_class=fmt)
    push.add_argument("--directions", default="all",
                      help="comma-separated, relative to the stance foot: forward, backward, outward, "
                           "inward, the diagonals (forward-outward, backward-inward, ...); or all")
    push.add_argument("--phases", default="standard",
                      help="comma-separated ssNN (NN %% of single support) or ds; "
                           "standard = ss20,ss45,ss70,ds")
    push.add_argument("--duration", type=float, default=0.1, help="push duration [s]")
    push.add_argument("--step-index", type=int, default=2,
                      help="index of the pushed step, >= 1 (the walk has step-index + 1 + steps-after steps)")
    push.add_argument("--steps-after", type=int, default=4,
                      help="steps the walk must take after the pushed one to survive")
    push.add_argument("--robot", default="talos",
                      help="robot name (robots.ROBOT_CONFIGS); the walk is its default gait (robots.gait)")
    push.add_argument("--speed", type=float, default=None,
                      help="walking speed [m/s] (default: the robot's, 0.4 for Talos)")
    push.add_argument("--constraints", default=None,
                      help="MPC constraint sets, comma-separated (default: the robot's own)")
    push.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                      help="config override for every walk, e.g. step_adaptation=true (repeatable)")
    push.add_argument("--max-dv", type=float, default=1.5, help="bisection upper end, velocity change [m/s]")
    push.add_argument("--tol-dv", type=float, default=0.02, help="bisection tolerance [m/s]")
    push.add_argument("--out", type=Path, default=Path("out/push"), help="results folder (resumable)")
    push.add_argument("--json", action="store_true", help="print the results as one JSON line")
    _engine_options(push)
    push.set_defaults(run=_push)


def _overrides(items: list[str], option: str) -> dict[str, Any]:
    from controller.study.spec import parse_overrides

    return parse_overrides(items, option=option)


def _spec_from_args(args: argparse.Namespace):
    from controller.study.spec import SweepSpec, load_spec, parse_assignment, spec_from_mapping

    spec = load_spec(args.spec) if args.spec is not None else SweepSpec()
    data: dict[str, Any] = {"base": {**dict(spec.base), **_overrides(args.set, "--set")}}
    axes = {a.path: list(a.values) for a in spec.axes}
    axes.update(dict(parse_assignment(a, option="--axis") for a in args.axis))
    data["axes"] = axes
    data["cases"] = [{"name": n, **dict(c)} for n, c in zip(spec.case_names, spec.cases, strict=True)]
    data.update(name=spec.name, timeout_s=args.timeout or spec.timeout_s,
                retries=spec.retries if args.retries is None else args.retries)
    if args.bisect is not None:
        path, lo_hi_tol = args.bisect.partition("=")[::2]
        try:
            lo, hi, tol = (float(v) for v in lo_hi_tol.split(":"))
        except ValueError as err:
            raise InvalidParameterError("--bisect", args.bisect, "PATH=LO:HI:TOL") from err
        data["bisect"] = {"field": path, "lo": lo, "hi": hi, "tol": tol}
        if args.bisect_direction:
            data["bisect"]["direction"] = [float(v) for v in args.bisect_direction.split(",")]
    elif spec.bisect is not None:
        b = spec.bisect
        data["bisect"] = {"field": b.path, "lo": b.lo, "hi": b.hi, "tol": b.tol}
        if b.direction is not None:
            data["bisect"]["direction"] = list(b.direction)
    return spec_from_mapping(data)


def _sweep_run(args: argparse.Namespace) -> int:
    from controller.study.engines import open_engine
    from controller.study.report import format_report
    from controller.study.runner import RunOptions, run_cells
    from controller.study.spec import build_cells

    spec = _spec_from_args(args)
    cells = build_cells(spec)  # every configuration validated before anything runs
    options = RunOptions(timeout_s=spec.timeout_s, retries=spec.retries, keep_logs=args.keep_logs)
    with open_engine(workers=args.workers, scheduler=args.scheduler) as engine:
        print(f"sweep {spec.name!r}: {len(cells)} cells on {engine.kind} ({engine.workers} workers"
              f"{', ' + engine.address if engine.address else ''}) -> {args.out}")
        report = run_cells(cells, args.out, engine, options, progress=not args.quiet)
    print(format_report(report))
    return EXIT_CASE_ERRORS if report.n_errors else EXIT_OK


def _sweep_plot(args: argparse.Namespace) -> int:
    from controller.study.plots import plot_results

    for path in plot_results(args.results, args.out, x=args.x, y=args.y):
        print(path)
    return EXIT_OK


def push_base_config(robot: str, speed_mps: float | None, overrides: dict[str, Any]) -> Any:
    """The walk a push study pushes: ``robot``'s default gait (``robots.gait``) at ``speed_mps`` (None: the
    robot's speed), its MPC / whole-body defaults applied by the walk, then the ``--set`` overrides."""
    from controller.study.fields import apply_overrides
    from controller.walk import WalkConfig
    from robots import ROBOT_CONFIGS, load_robot
    from robots.gait import default_gait

    if robot not in ROBOT_CONFIGS:
        raise InvalidParameterError("--robot", robot, f"one of {sorted(ROBOT_CONFIGS)}")
    gait = default_gait(load_robot(robot), speed_mps=speed_mps)
    return apply_overrides(WalkConfig(robot=robot, gait=gait), overrides)


def _push(args: argparse.Namespace) -> int:
    from controller.study.engines import open_engine
    from controller.study.plots import plot_results
    from controller.study.push import (
        DIRECTIONS,
        PHASES,
        PushProtocol,
        format_push_table,
        run_push_study,
        worst_by_direction,
    )
    from controller.study.runner import RunOptions

    def names(text: str) -> tuple[str, ...]:
        return tuple(n.strip() for n in text.split(",") if n.strip())

    directions = tuple(DIRECTIONS) if args.directions == "all" else names(args.directions)
    phases = PHASES if args.phases == "standard" else names(args.phases)
    protocol = PushProtocol(directions=directions, phases=phases, duration_s=args.duration,
                            step_index=args.step_index, steps_after=args.steps_after,
                            max_dv_mps=args.max_dv, tol_dv_mps=args.tol_dv)
    base = push_base_config(args.robot, args.speed, _overrides(args.set, "--set"))
    constraints = args.constraints
    if constraints is None:  # the robot's own constraint set (its RobotConfig may replace the default)
        from controller.walk.config import for_robot
        from robots import ROBOT_CONFIGS

        constraints = for_robot(base, ROBOT_CONFIGS[args.robot]).mpc.problem.constraint_set
    variants = {cs: {"mpc.problem.constraint_set": cs} for cs in names(constraints)}
    options = RunOptions(timeout_s=args.timeout or 900.0, retries=1 if args.retries is None else args.retries,
                         keep_logs=args.keep_logs)
    with open_engine(workers=args.workers, scheduler=args.scheduler) as engine:
        results, report = run_push_study(base, protocol, args.out, engine, options, variants=variants,
                                         progress=not args.quiet)
    print(format_push_table(results, protocol.phases))
    figures = plot_results(args.out)
    print("figures: " + ", ".join(str(p) for p in figures))
    if args.json:
        print(json.dumps({"push_dv_mps_by_variant": {v: worst_by_direction(results, v) for v in variants},
                          "duration_s": protocol.duration_s, "results": str(args.out)}))
    return EXIT_CASE_ERRORS if report.n_errors else EXIT_OK
