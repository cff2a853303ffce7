"""Push recovery study (issue 12): the largest survivable 0.1 s push on Talos walking at 0.4 m/s.

Usage: ``python bench/push.py [--quick] [--workers N | --scheduler tcp://HOST:PORT] [--out DIR] [--json]``.
Protocol (``controller.study.push``): 7-step walks pushed during the third step, at 20 / 45 / 70 % of its
single support and at mid double support, in eight directions relative to the stance foot; bisection in
velocity change dv = impulse / mass to 0.02 m/s; the worst phase counts. Each constraint set (``zmp``,
``zmp+mos``) runs with fixed footsteps and, when ``WalkConfig.step_adaptation`` exists, with step adaptation.
``--quick`` (4 directions, one phase, to 0.1 m/s) checks the machinery in a few minutes. A study, not a
timing: exempt from the one-minute rule; it prints its own run time. Results are resumable (``--out``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import _bench  # noqa: F401  (must come first: fixes sys.path)

from controller.study.engines import open_engine
from controller.study.fields import with_field
from controller.study.plots import plot_results
from controller.study.push import (
    DIRECTIONS,
    PHASES,
    PushProtocol,
    format_push_table,
    run_push_study,
    worst_by_direction,
)
from controller.walk import WalkConfig
from controller.walk.summary import cpu_model
from reference import GaitRequest
from reference.errors import InvalidParameterError

CONSTRAINT_SETS = ("zmp", "zmp+mos")
DEFAULT_SET = "zmp+mos"
ADAPTATION_FIELD = "step_adaptation"
NO_ADAPTATION_NOTE = (f"WalkConfig has no boolean field {ADAPTATION_FIELD!r}: push_dv_mps (adapted steps) "
                      "is null; push_dv_fixed_mps is the walk as it is. The MPC's StepAdaptation "
                      "(mpc.problem.step_adaptation) can be passed as a variant override to "
                      "controller.study.push.run_push_study")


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
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    if args.quick:
        protocol = PushProtocol(directions=("outward", "inward", "forward", "backward"), phases=("ss45",),
                                max_dv_mps=0.8, tol_dv_mps=0.1)
    else:
        protocol = PushProtocol(directions=tuple(DIRECTIONS), phases=PHASES, duration_s=0.1)
    base = WalkConfig(gait=GaitRequest(speed_mps=0.4))
    adaptation = _has_adaptation(base)
    variants: dict[str, dict[str, object]] = {}
    for cs in CONSTRAINT_SETS:
        fixed = {"mpc.problem.constraint_set": cs, **({ADAPTATION_FIELD: False} if adaptation else {})}
        variants[f"{cs} fixed"] = fixed
        if adaptation:
            variants[f"{cs} adapted"] = {"mpc.problem.constraint_set": cs, ADAPTATION_FIELD: True}
    out_dir = args.out / ("quick" if args.quick else "full")
    with open_engine(workers=args.workers, scheduler=args.scheduler) as engine:
        print(f"push study on {cpu_model()}: {len(variants)} variants x {len(protocol.directions)} "
              f"directions x {len(protocol.phases)} phases, {engine.workers} workers ({engine.kind}) -> "
              f"{out_dir}", flush=True)
        results, report = run_push_study(base, protocol, out_dir, engine, variants=variants)
    print(format_push_table(results, protocol.phases))
    figures = plot_results(out_dir)
    by_set = {cs: {"push_dv_mps": worst_by_direction(results, f"{cs} adapted") if adaptation else None,
                   "push_dv_fixed_mps": worst_by_direction(results, f"{cs} fixed")} for cs in CONSTRAINT_SETS}
    run_time_s = time.perf_counter() - t0
    out: dict[str, object] = {
        "push_dv_mps": by_set[DEFAULT_SET]["push_dv_mps"],
        "push_dv_fixed_mps": by_set[DEFAULT_SET]["push_dv_fixed_mps"],
        "push_dv_by_constraints": by_set,
        "note": "" if adaptation else NO_ADAPTATION_NOTE,
        "protocol": {"speed_mps": 0.4, "duration_s": protocol.duration_s, "phases": list(protocol.phases),
                     "directions": list(protocol.directions), "tol_dv_mps": protocol.tol_dv_mps,
                     "max_dv_mps": protocol.max_dv_mps, "quick": args.quick},
        "walks_run": report.n_run,
        "walks_reused": report.n_skipped,
        "errors": report.n_errors,
        "run_time_s": round(run_time_s, 1),
        "figures": [str(p) for p in figures],
        "cpu": cpu_model(),
    }
    print(f"run time {run_time_s:.0f} s ({report.n_run} walks run, {report.n_skipped} reused from {out_dir})")
    if out["note"]:
        print(f"note: {out['note']}")
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
