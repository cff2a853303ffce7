"""Sweep machinery speed: 16 short walks on 2 local worker processes against the same walks one after another.

Usage: ``python bench/sweep.py [--cases 16] [--workers 2 | --scheduler tcp://HOST:PORT] [--json]``. The serial
run calls the case function in this process, one case after another; the parallel run is
``controller.study.run_cells`` on a fresh local pool (its start-up included), or on a Dask cluster.
``overhead_s_per_case`` is the parallel run's wall time beyond the walks themselves, per case: (parallel_s *
workers - sum of the cases' own times) / cases. Timings depend on the machine's load: compare within one run.
``--sleep S`` replaces each walk by S seconds of sleep (no CPU), which measures the machinery alone (fork,
pickling, Parquet rows) on a machine whose cores are busy with other work.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from pathlib import Path

import _bench  # noqa: F401  (must come first: fixes sys.path)

from controller.study.cases import run_walk_case
from controller.study.engines import open_engine
from controller.study.runner import RunOptions, run_cells
from controller.study.spec import build_cells, spec_from_mapping
from controller.walk.summary import cpu_model

#: 16 short walks (2 steps, 0.2 s of standing after): constraint set x MoS margin x speed x noise seed.
SPEC = {
    "base": {"gait.n_steps": 2, "tail_s": 0.2, "sim.q_noise_std": 1e-4, "sim.v_noise_std": 1e-4},
    "axes": {"mpc.problem.constraint_set": ["zmp", "zmp+mos"], "mpc.problem.mos_margin_m": [0.0, 0.01],
             "gait.speed_mps": [0.3, 0.4], "sim.noise_seed": [0, 1]},
}


SLEEP_ENV = "SADDLEWALK_BENCH_SLEEP_S"


def sleep_case(config: object, deadline_monotonic_s: float, outputs_dir: Path | None) -> dict[str, object]:
    """A stand-in case: sleeps $SADDLEWALK_BENCH_SLEEP_S seconds (set from --sleep, inherited by the pool)."""
    time.sleep(float(os.environ[SLEEP_ENV]))
    return {"fell": False, "steps_completed": 2, "steps_planned": 2}


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=16, help="how many of the spec's cases (at most 16)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scheduler", default=None, help="run the parallel part on this Dask scheduler")
    parser.add_argument("--sleep", type=float, default=None, help="sleep S s per case instead of walking")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    os.environ[SLEEP_ENV] = str(args.sleep or 0.0)
    case_fn = run_walk_case if args.sleep is None else sleep_case
    cells = build_cells(spec_from_mapping(SPEC))[: args.cases]
    print(f"sweep bench on {cpu_model()}: {len(cells)} walks, serial then in parallel", flush=True)
    t0 = time.perf_counter()
    serial = [case_fn(c.config, math.inf, None) for c in cells]
    serial_s = time.perf_counter() - t0
    rows: list[dict] = []
    engine_cm = open_engine(workers=None if args.scheduler else args.workers, scheduler=args.scheduler)
    with tempfile.TemporaryDirectory() as tmp, engine_cm as engine:
        workers = engine.workers
        t1 = time.perf_counter()
        report = run_cells(cells, Path(tmp) / "results", engine, RunOptions(case_fn=case_fn), progress=False,
                           on_row=rows.append)
        parallel_s = time.perf_counter() - t1
    if report.n_errors:
        raise SystemExit(f"{report.n_errors} cases failed: {[r['error'] for r in rows if r['error']]}")
    parallel_fell = {r["case_id"]: r["fell"] for r in rows}
    same = sum(s["fell"] == parallel_fell[c.cell_id] for s, c in zip(serial, cells, strict=True))
    case_s = sum(r["case_wall_s"] for r in rows)
    out = {
        "cases": len(cells),
        "case": "walk" if args.sleep is None else f"sleep {args.sleep} s",
        "workers": workers,
        "engine": engine.kind,
        "serial_s": round(serial_s, 2),
        "parallel_s": round(parallel_s, 2),
        "speedup": round(serial_s / parallel_s, 2),
        "overhead_s_per_case": round((parallel_s * workers - case_s) / len(cells), 3),
        "same_outcomes": same == len(cells),
        "cpu": cpu_model(),
    }
    print(f"  serial {serial_s:.1f} s, {workers} workers ({engine.kind}) {parallel_s:.1f} s: speedup "
          f"{out['speedup']}x, overhead {out['overhead_s_per_case']} s per case (the cases' own time "
          f"{case_s:.1f} s)")
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
