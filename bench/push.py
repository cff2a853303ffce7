"""Push recovery study (issue 12): the largest survivable 0.1 s push on Talos walking at 0.4 m/s.

Usage: ``python bench/push.py [--quick] [--workers N | --scheduler tcp://HOST:PORT] [--out DIR] [--json]
[--directions D,..] [--phases P,..] [--tol-dv DV] [--max-dv DV] [--sets zmp,zmp+mos] [--no-fixed]
[--no-adapted] [--targets] [--set PATH=VALUE ..]``.
Protocol (``controller.study.push``): 7-step walks pushed during the third step, at 20 / 45 / 70 % of its
single support and at mid double support, in eight directions relative to the stance foot; bisection in
velocity change dv = impulse / mass to 0.02 m/s; the worst phase counts. Each constraint set (``zmp``,
``zmp+mos``) runs with fixed footsteps and, when ``WalkConfig.step_adaptation`` exists, with step adaptation.
``--quick`` (4 directions, one phase, to 0.1 m/s) checks the machinery in a few minutes. The options after
``--json`` run a part of the study (say which in a report). ``--targets`` walks each cell once, at issue 12's
target velocity change of its direction (:data:`TARGETS_DV_MPS`), instead of bisecting: JSON
``push_targets_met`` (by constraint set and footsteps, direction: survived at every phase). A study, not a
timing: exempt from the one-minute rule; it prints its own run time. Results are resumable (``--out``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import _bench  # noqa: F401  (must come first: fixes sys.path)

from controller.cli import EXIT_BAD_ARGS
from controller.study.engines import open_engine
from controller.study.fields import apply_overrides, with_field
from controller.study.plots import plot_results
from controller.study.push import (
    DIRECTIONS,
    PHASES,
    PushProtocol,
    format_push_table,
    push_config,
    run_push_study,
    worst_by_direction,
)
from controller.study.runner import Cell, run_cells
from controller.study.spec import parse_overrides
from controller.walk import WalkConfig
from controller.walk.summary import cpu_model
from reference import GaitRequest
from reference.errors import InvalidParameterError

CONSTRAINT_SETS = ("zmp", "zmp+mos")
DEFAULT_SET = "zmp+mos"
ADAPTATION_FIELD = "step_adaptation"
#: ``--set`` paths under this are the adapted variants' (the step-adjusting MPC's ``StepAdaptation``)
STEP_ADAPTATION_PREFIX = "mpc.problem.step_adaptation."
NO_ADAPTATION_NOTE = (f"WalkConfig has no boolean field {ADAPTATION_FIELD!r}: push_dv_mps (adapted steps) "
                      "is null; push_dv_fixed_mps is the walk as it is. The MPC's StepAdaptation "
                      "(mpc.problem.step_adaptation) can be passed as a variant override to "
                      "controller.study.push.run_push_study")


#: Issue 12's targets: the survivable velocity change [m/s] by direction (worst phase counted).
TARGETS_DV_MPS = {"outward": 0.45, "inward": 0.30, "forward": 0.60, "backward": 0.60}


def _csv(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


def scan_grid(text: str) -> tuple[float, ...]:
    """``--scan LO:HI:STEP`` [m/s] as the dv values LO, LO + STEP, ... <= HI (rounded to 1e-9)."""
    try:
        lo, hi, step = (float(part) for part in text.split(":"))
    except ValueError:
        raise InvalidParameterError("--scan", text, "LO:HI:STEP in m/s, e.g. 0.26:0.36:0.01") from None
    if not (all(map(math.isfinite, (lo, hi, step))) and 0.0 < lo <= hi and step > 0.0):
        raise InvalidParameterError("--scan", text, "0 < LO <= HI and STEP > 0 [m/s]")
    n = math.floor((hi - lo) / step + 1e-9) + 1
    if n > 1000:
        raise InvalidParameterError("--scan", text, "at most 1000 dv values")
    return tuple(round(lo + i * step, 9) for i in range(n))


def _scan_arg(text: str) -> tuple[float, ...]:
    try:
        return scan_grid(text)
    except InvalidParameterError as err:  # argparse shows an ArgumentTypeError's own message
        raise argparse.ArgumentTypeError(str(err)) from None


def _grid_cells(base: WalkConfig, protocol: PushProtocol, variants: dict[str, dict[str, object]],
                dvs: dict[str, tuple[float, ...]]) -> list[Cell]:
    """One walk per variant x direction x phase x dv in ``dvs[direction]`` (no bisection)."""
    from robots import load_robot

    base = with_field(base, "gait.n_steps", protocol.n_steps)
    mass_kg = load_robot(base.robot).mass_kg
    cells = []
    for variant, overrides in variants.items():
        config = apply_overrides(base, overrides)
        for direction in protocol.directions:
            for phase in protocol.phases:
                for dv in dvs[direction]:
                    pushed = push_config(config, protocol, direction, phase, dv, mass_kg=mass_kg)
                    labels = {"variant": variant, "direction": direction, "phase": phase, "dv_mps": dv}
                    cells.append(Cell(labels, config=pushed))
    return cells


def _target_dvs(directions: tuple[str, ...]) -> dict[str, tuple[float, ...]]:
    for direction in directions:
        if direction not in TARGETS_DV_MPS:
            raise InvalidParameterError("--directions", direction,
                                        f"one of {tuple(TARGETS_DV_MPS)} with --targets")
    return {d: (TARGETS_DV_MPS[d],) for d in directions}


def scan_tally(report_cells: list[dict[str, object]]) -> dict[str, dict[str, object]]:
    """variant -> direction -> {"dv_mps": grid, "completed": {phase: [survived per dv]}, "n_completed",
    "n_walks"}: the ``--scan`` table (a survival count over a dv grid, steadier than one bisection where
    survival is not monotonic in dv)."""
    out: dict[str, dict[str, object]] = {}
    for c in sorted(report_cells, key=lambda c: float(c["cell.dv_mps"])):  # type: ignore[arg-type]
        entry = out.setdefault(str(c["cell.variant"]), {}).setdefault(
            str(c["cell.direction"]), {"dv_mps": [], "completed": {}, "n_completed": 0, "n_walks": 0})
        dv = float(c["cell.dv_mps"])  # type: ignore[arg-type]
        if dv not in entry["dv_mps"]:  # type: ignore[operator]
            entry["dv_mps"].append(dv)  # type: ignore[union-attr]
        by_phase = entry["completed"]
        by_phase.setdefault(str(c["cell.phase"]), []).append(bool(c.get("survived")))  # type: ignore[union-attr]
        entry["n_completed"] += bool(c.get("survived"))  # type: ignore[operator]
        entry["n_walks"] += 1  # type: ignore[operator]
    return out


def _targets_met(report_cells: list[dict[str, object]]) -> dict[str, dict[str, object]]:
    """variant -> direction -> {"dv_mps", "survived_phases", "failed_phases", "met"}."""
    out: dict[str, dict[str, object]] = {}
    for c in report_cells:
        fresh = {"dv_mps": c["cell.dv_mps"], "survived_phases": [], "failed_phases": []}
        entry = out.setdefault(str(c["cell.variant"]), {}).setdefault(str(c["cell.direction"]), fresh)
        key = "survived_phases" if c.get("survived") else "failed_phases"
        entry[key].append(c["cell.phase"])  # type: ignore[union-attr]
    for by_dir in out.values():
        for entry in by_dir.values():
            entry["met"] = not entry["failed_phases"]  # type: ignore[index]
    return out


Variants = dict[str, dict[str, object]]


def study_variants(overrides: dict[str, object], sets_asked: tuple[str, ...], *, no_fixed: bool,
                   no_adapted: bool) -> tuple[WalkConfig, Variants, bool, tuple[str, ...]]:
    """The study's base walk (0.4 m/s, ``--set`` ``overrides`` applied), its variants (name -> overrides:
    each constraint set with fixed and/or adapted footsteps), whether the walk adapts, and the sets. The
    ``mpc.problem.step_adaptation.NAME`` overrides (the step-adjusting MPC's ``StepAdaptation``) go to the
    adapted variants only, checked here (a bad value fails before any walk, named by its path)."""
    adapted_only = {k: v for k, v in overrides.items() if k.startswith(STEP_ADAPTATION_PREFIX)}
    base = apply_overrides(WalkConfig(gait=GaitRequest(speed_mps=0.4)),
                           {k: v for k, v in overrides.items() if k not in adapted_only})
    adaptation = _has_adaptation(base)
    if adapted_only:
        if not adaptation or no_adapted:
            raise InvalidParameterError("--set", next(iter(adapted_only)), "a field of a walk without step "
                                        "adaptation (the StepAdaptation fields set the adapted variants)")
        apply_overrides(base, {ADAPTATION_FIELD: True, **adapted_only})
    sets = tuple(cs for cs in CONSTRAINT_SETS if cs in sets_asked)
    if not sets or len(sets) != len(sets_asked):
        raise InvalidParameterError("--sets", sets_asked, f"some of {CONSTRAINT_SETS}")
    variants: Variants = {}
    for cs in sets:
        fixed = {"mpc.problem.constraint_set": cs, **({ADAPTATION_FIELD: False} if adaptation else {})}
        if not no_fixed:
            variants[f"{cs} fixed"] = fixed
        if adaptation and not no_adapted:
            variants[f"{cs} adapted"] = {"mpc.problem.constraint_set": cs, ADAPTATION_FIELD: True,
                                         **adapted_only}
    if not variants:
        raise InvalidParameterError("--no-fixed / --no-adapted", "both", "at least one kind of footsteps")
    return base, variants, adaptation, sets


def _has_adaptation(base: WalkConfig) -> bool:
    try:
        with_field(base, ADAPTATION_FIELD, True)
    except InvalidParameterError as err:
        if err.name == "field":
            return False
        raise
    return True


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 directions, phase ss45, to 0.1 m/s")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--scheduler", default=None)
    parser.add_argument("--out", type=Path, default=Path("out/bench_push"))
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--directions", type=_csv, default=None, help="a part of the study: these directions")
    parser.add_argument("--phases", type=_csv, default=None, help="these phases (ssNN, ds)")
    parser.add_argument("--tol-dv", type=float, default=None, help="bisection tolerance [m/s]")
    parser.add_argument("--max-dv", type=float, default=None, help="bisection upper end [m/s]")
    parser.add_argument("--sets", type=_csv, default=CONSTRAINT_SETS, help="constraint sets")
    parser.add_argument("--no-fixed", action="store_true", help="skip the fixed-footstep variants")
    parser.add_argument("--no-adapted", action="store_true", help="skip the step-adaptation variants")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                        help="config override of every walk, e.g. adaptation.timing.enabled=false "
                             "(repeatable); mpc.problem.step_adaptation.NAME=VALUE sets the adapted "
                             "variants' StepAdaptation, e.g. ...mos_liftoff_test=once_pushed")
    parser.add_argument("--targets", action="store_true",
                        help="one walk per cell at issue 12's target dv of its direction (no bisection)")
    parser.add_argument("--scan", type=_scan_arg, default=None, metavar="LO:HI:STEP",
                        help="one walk per cell and dv of this grid [m/s] (no bisection): completed walks "
                             "per direction, a steadier comparison than one bisection")
    args = parser.parse_args(argv)
    if args.targets and args.scan:
        parser.error("--targets and --scan: one or the other")
    t0 = time.perf_counter()
    if args.quick:
        protocol = PushProtocol(directions=("outward", "inward", "forward", "backward"), phases=("ss45",),
                                max_dv_mps=0.8, tol_dv_mps=0.1)
    else:
        protocol = PushProtocol(directions=tuple(DIRECTIONS), phases=PHASES, duration_s=0.1)
    part = {k: v for k, v in (("directions", args.directions), ("phases", args.phases),
                              ("tol_dv_mps", args.tol_dv), ("max_dv_mps", args.max_dv)) if v is not None}
    if part:
        protocol = PushProtocol(**{**protocol.__dict__, **part})
    base, variants, adaptation, sets = study_variants(parse_overrides(args.set, option="--set"), args.sets,
                                                      no_fixed=args.no_fixed, no_adapted=args.no_adapted)
    out_dir = args.out / ("quick" if args.quick else "targets" if args.targets else "scan" if args.scan
                          else "full")
    if args.targets or args.scan:
        return _run_grid(args, base, protocol, variants, out_dir, t0)
    with open_engine(workers=args.workers, scheduler=args.scheduler) as engine:
        print(f"push study on {cpu_model()}: {len(variants)} variants x {len(protocol.directions)} "
              f"directions x {len(protocol.phases)} phases, {engine.workers} workers ({engine.kind}) -> "
              f"{out_dir}", flush=True)
        results, report = run_push_study(base, protocol, out_dir, engine, variants=variants)
    print(format_push_table(results, protocol.phases))
    figures = plot_results(out_dir)
    ran = {r.variant for r in results}
    by_set = {cs: {key: worst_by_direction(results, f"{cs} {kind}") if f"{cs} {kind}" in ran else None
                   for key, kind in (("push_dv_mps", "adapted"), ("push_dv_fixed_mps", "fixed"))}
              for cs in sets}
    run_time_s = time.perf_counter() - t0
    default = by_set.get(DEFAULT_SET, {})
    out: dict[str, object] = {
        "push_dv_mps": default.get("push_dv_mps"),
        "push_dv_fixed_mps": default.get("push_dv_fixed_mps"),
        "push_dv_by_constraints": by_set,
        "note": "" if adaptation else NO_ADAPTATION_NOTE,
        "protocol": {"speed_mps": 0.4, "duration_s": protocol.duration_s, "phases": list(protocol.phases),
                     "directions": list(protocol.directions), "tol_dv_mps": protocol.tol_dv_mps,
                     "max_dv_mps": protocol.max_dv_mps, "quick": args.quick, "variants": list(variants)},
        "walks_run": report.n_run,
        "walks_reused": report.n_skipped,
        "errors": report.n_errors,
        "run_time_s": round(run_time_s, 1),
        "figures": [str(p) for p in figures],
        "cpu": cpu_model(),
    }
    print(f"run time {run_time_s:.0f} s ({report.n_run} walks run, {report.n_skipped} reused from {out_dir}"
          + (f"; {report.n_stale} rows of other code not reused)" if report.n_stale else ")"))
    if out["note"]:
        print(f"note: {out['note']}")
    if args.json:
        print(json.dumps(out))
    return out


def _run_grid(args: argparse.Namespace, base: WalkConfig, protocol: PushProtocol,
              variants: dict[str, dict[str, object]], out_dir: Path, t0: float) -> dict[str, object]:
    """``--targets`` (one walk per cell at its direction's target dv) or ``--scan`` (one per cell and dv of
    the grid): prints and returns what survived."""
    dvs = _target_dvs(protocol.directions) if args.targets else {d: args.scan for d in protocol.directions}
    cells = _grid_cells(base, protocol, variants, dvs)
    what = ("targets" if args.targets
            else f"scan of {len(args.scan)} dv from {args.scan[0]} to {args.scan[-1]} m/s")
    with open_engine(workers=args.workers, scheduler=args.scheduler) as engine:
        print(f"push {what} on {cpu_model()}: {len(cells)} walks ({len(variants)} variants x "
              f"{len(protocol.directions)} directions x {len(protocol.phases)} phases), {engine.workers} "
              f"workers ({engine.kind}) -> {out_dir}", flush=True)
        report = run_cells(cells, out_dir, engine)
    out: dict[str, object]
    if args.targets:
        met = _targets_met(report.cells)
        for variant, by_dir in met.items():
            for direction, entry in by_dir.items():
                print(f"{variant:16s} {direction:9s} dv {entry['dv_mps']:.2f} m/s: "
                      f"{'met' if entry['met'] else 'NOT met'} (fell at {entry['failed_phases'] or 'none'})")
        out = {"push_targets_met": met, "targets_dv_mps": TARGETS_DV_MPS}
    else:
        tally = scan_tally(report.cells)
        for variant, by_dir in tally.items():
            for direction, entry in by_dir.items():
                marks = "  ".join(f"{ph} {''.join('o' if ok else 'x' for ok in oks)}"
                                  for ph, oks in entry["completed"].items())  # type: ignore[union-attr]
                print(f"{variant:16s} {direction:9s} completed {entry['n_completed']:3d} / "
                      f"{entry['n_walks']:3d}   {marks}   (o completed, x fell; dv ascending)")
        out = {"push_scan": tally}
    run_time_s = time.perf_counter() - t0
    out |= {
        "protocol": {"speed_mps": 0.4, "duration_s": protocol.duration_s, "phases": list(protocol.phases),
                     "directions": list(protocol.directions), "variants": list(variants)},
        "walks_run": report.n_run, "walks_reused": report.n_skipped, "errors": report.n_errors,
        "run_time_s": round(run_time_s, 1), "cpu": cpu_model(),
    }
    print(f"run time {run_time_s:.0f} s ({report.n_run} walks run, {report.n_skipped} reused from {out_dir}"
          + (f"; {report.n_stale} rows of other code not reused)" if report.n_stale else ")"))
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    try:
        main()
    except InvalidParameterError as err:  # a bad flag or value: its message and the CLI's exit code for it
        print(f"push.py: {err}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_ARGS) from None
