"""The walking acceptance runs and the push-recovery bisection, run through the sweep machinery.

Usage: ``python bench/walk_matrix.py [--full] [--only straight,turn,side,mismatch,push] [--steps N]
[--variants fixed,adapt | --step-adaptation] [--workers N | --scheduler tcp://HOST:PORT] [--out DIR]
[--json]``. By default (under a minute) one walk: straight at 0.4 m/s, 10 steps. ``--full`` runs the whole
matrix (about half an hour on one core per variant), ``--only`` picks groups of it. The runs are the cases
of ``bench/walk_matrix.toml`` (``--steps`` sets the length of the straight, turning and sideways walks,
default 20 in the matrix); one line each (fall, steps, final position error, slip, min MoS, real-time
factor), for each variant: ``fixed`` footsteps (default) and/or ``adapt``, step adaptation on
(``WalkConfig.step_adaptation``; ``--step-adaptation`` is ``--variants adapt``). The push part (with the
first variant) bisects the largest 0.1 s push at mid single support of the fourth step while walking at 0.4
m/s, inward (to the left, the old "lateral") and forward, with the ``zmp`` and the ``zmp + mos`` constraint
sets, to 2.5 N s (``controller.study.push``). Rows go to ``--out`` (default: a temporary folder; a given
folder is resumed; one subfolder per variant when there are several).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from dataclasses import replace
from pathlib import Path

import _bench  # noqa: F401  (must come first: fixes sys.path)

from controller.study.engines import open_engine
from controller.study.push import PushProtocol, run_push_study
from controller.study.results import load_cases
from controller.study.runner import RunOptions, run_cells
from controller.study.spec import build_cells, load_spec
from controller.walk import WalkConfig
from controller.walk.summary import cpu_model
from robots import load_robot

SPEC = Path(__file__).resolve().parent / "walk_matrix.toml"
GROUPS = ("straight", "turn", "side", "mismatch", "push")
QUICK_CASE, QUICK_STEPS = "straight_0.4", 10
PUSH_DURATION_S = 0.1
PUSH_MAX_N, PUSH_TOL_NS = 800.0, 2.5


def _line(name: str, r: dict) -> str:
    return (f"  {name:<20} fell={r['fell']!s:<5} steps={r['steps_completed']:>2}/{r['steps_planned']:<2} "
            f"final_err={100 * (r['final_position_error_m'] or float('nan')):5.1f} cm "
            f"slip={1000 * r['max_foot_slip_m']:5.1f} mm minMoS={100 * r['min_mos_m']:+5.1f} cm "
            f"(SS {100 * r['min_mos_single_support_m']:+5.1f} cm) "
            f"rtf={r['real_time_factor']:.2f}x")


VARIANTS = {"fixed": False, "adapt": True}  # name -> WalkConfig.step_adaptation


def _walks(args: argparse.Namespace, which: set[str], out_dir: Path, engine,
           step_adaptation: bool) -> dict[str, object]:
    spec = load_spec(SPEC)
    chosen = [i for i, name in enumerate(spec.case_names)
              if name.split("_")[0] in which and (not args.quick or name == QUICK_CASE)]
    if not chosen:
        return {}
    base = (*spec.base, ("gait.n_steps", args.steps), ("step_adaptation", step_adaptation))
    spec = replace(spec, base=base,  # a case's own n_steps wins
                   cases=tuple(spec.cases[i] for i in chosen),
                   case_names=tuple(spec.case_names[i] for i in chosen))
    cells = build_cells(spec)
    report = run_cells(cells, out_dir / "walks", engine, RunOptions(timeout_s=spec.timeout_s))
    rows = {r["case_id"]: r for r in load_cases(out_dir / "walks").to_pylist()}
    out: dict[str, object] = {}
    for cell in cells:
        row, name = rows[cell.cell_id], cell.labels["case"]
        if row["status"] != "done":
            print(f"  {name:<20} ERROR {row['error']}")
            out[name] = {"error": row["error"]}
            continue
        print(_line(name, row), flush=True)
        out[name] = {k: row[k] for k in ("fell", "fall_reason", "steps_completed", "final_position_error_m",
                                         "max_foot_slip_m", "min_mos_m", "min_mos_single_support_m",
                                         "real_time_factor", "distance_m")}
    out["walks_errors"] = report.n_errors
    return out


def _pushes(out_dir: Path, engine, step_adaptation: bool) -> dict[str, object]:
    mass_kg = load_robot("talos").mass_kg
    protocol = PushProtocol(directions=("inward", "forward"), phases=("ss50",), step_index=3, steps_after=4,
                            duration_s=PUSH_DURATION_S, max_dv_mps=PUSH_MAX_N * PUSH_DURATION_S / mass_kg,
                            tol_dv_mps=PUSH_TOL_NS / mass_kg)
    variants = {cs: {"mpc.problem.constraint_set": cs} for cs in ("zmp", "zmp+mos")}
    base = WalkConfig(step_adaptation=step_adaptation)
    results, _ = run_push_study(base, protocol, out_dir / "push", engine, variants=variants)
    out: dict[str, object] = {}
    for r in results:
        name = {"inward": "lateral", "forward": "forward"}[r.direction]
        out[f"push_{name}_{r.variant}_Ns"] = r.impulse_ns
        shown = "error" if r.impulse_ns is None else f"{r.impulse_ns:5.1f} N s"
        print(f"  push {name:<8} {r.variant:<8} largest survived impulse {shown} ({r.direction}, "
              f"dv {r.dv_mps if r.dv_mps is None else round(r.dv_mps, 3)} m/s)", flush=True)
    return out


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole matrix (about half an hour)")
    parser.add_argument("--only", default=None, help="groups of the matrix: " + ",".join(GROUPS))
    parser.add_argument("--steps", type=int, default=None,
                        help="steps of the straight walks (default: 20 in the matrix, 10 in the quick run)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--scheduler", default=None)
    parser.add_argument("--out", type=Path, default=None, help="results folder (resumed if it exists)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--step-adaptation", action="store_true",
                        help="the MPC moves the footsteps (WalkConfig.step_adaptation): --variants adapt")
    parser.add_argument("--variants", default=None,
                        help="fixed and/or adapt, comma-separated (default fixed; the push part: the first)")
    args = parser.parse_args(argv)
    names = (args.variants or ("adapt" if args.step_adaptation else "fixed")).split(",")
    if not names or any(name not in VARIANTS for name in names):
        parser.error(f"--variants {args.variants!r}: expected a comma-separated subset of "
                     f"{','.join(VARIANTS)}")
    args.quick = not args.full and args.only is None
    which = {"straight"} if args.quick else set((args.only or ",".join(GROUPS)).split(","))
    if args.steps is None:
        args.steps = QUICK_STEPS if args.quick else 20
    out: dict[str, object] = {"cpu": cpu_model(), "step_adaptation": VARIANTS[names[0]], "variants": names}
    print(f"walk matrix on {out['cpu']}")
    engine = open_engine(workers=args.workers, scheduler=args.scheduler)
    with tempfile.TemporaryDirectory() as tmp, engine as eng:
        out_dir = args.out if args.out is not None else Path(tmp)
        for name in names:
            print(f" {name}: step adaptation {'on' if VARIANTS[name] else 'off'}")
            walks = _walks(args, which, out_dir / name if len(names) > 1 else out_dir, eng, VARIANTS[name])
            out.update(walks if len(names) == 1 else {f"{name}/{k}": v for k, v in walks.items()})
        if "push" in which:
            out.update(_pushes(out_dir, eng, VARIANTS[names[0]]))
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
