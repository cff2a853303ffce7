"""Whole-body QP tick time in the MuJoCo test bed: Talos standing and swaying, split into Pinocchio terms,
assembly (task rows in numpy, the QP's buffers in compiled kernels) and the QP solve (the previous working
set, KKT-certified, or OSQP update + solve as the fallback); plus the accuracy of the returned solutions
against a tightly solved (OSQP 1e-9) reference of the very same QPs.

    .venv/bin/python bench/wbc.py [--seconds 3] [--json] [--eps 1e-4] [--max-iter 400]

Timing is wall-clock per tick (``time.perf_counter_ns``) on a machine that may be shared: the median is the
number to compare, the p99 shows the jitter. ``--json`` makes the last stdout line one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np
import osqp
from _bench import cpu_model  # before the project: drops bench/ (bench/reference.py) from sys.path
from wbc_scenarios import ComSinusoid, standing_pose, standing_reference

from controller.wbc import Wbc, WbcConfig
from controller.wbc.cone import cone_violation
from robots import Sim, SimConfig, load_robot


def _tight_solution(wbc: Wbc) -> np.ndarray | None:
    """The current tick's QP solved to 1e-9 (same scaled problem), unscaled; None if OSQP fails."""
    mats = wbc.builder.scaled_matrices()
    solver = osqp.OSQP()
    solver.setup(
        mats.P, mats.q, mats.A, mats.l, mats.u,
        scaling=0, eps_abs=1e-9, eps_rel=1e-9, max_iter=200000, polishing=True, verbose=False,
    )  # fmt: skip
    res = solver.solve(raise_error=False)
    if res.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
        return None
    return wbc.builder.unscale_x(res.x)


def run(
    scenario: str, seconds: float, config: WbcConfig, *, accuracy_every: int = 0
) -> dict[str, np.ndarray]:
    """Closed loop of ``scenario`` ("stand" or "sway") for ``seconds``; per-tick times [us] and accuracy."""
    robot = load_robot("talos")
    pose = standing_pose(robot)
    sway = ComSinusoid(0.05, 0.5, axis=1, ramp_s=0.5)
    sim = Sim(robot, SimConfig(timestep_s=1e-3))
    state = sim.reset(robot.q_nominal)
    wbc = Wbc(robot, config)
    n = round(seconds / sim.timestep_s)
    times = np.zeros((n, 3))
    residual = np.zeros(n)
    iters = np.zeros(n)
    reused = np.zeros(n, dtype=bool)
    wrench_err, vdot_err, cone_err = [], [], []
    inputs = []
    for k in range(n):
        offset = sway.sample(state.t_s) if scenario == "sway" else None
        ref = standing_reference(pose, com_offset=offset)
        inputs.append((state, ref))
        cmd = wbc.step(state, ref)
        times[k] = (cmd.pinocchio_time_us, cmd.assembly_time_us, cmd.solve_time_us)
        residual[k] = cmd.dynamics_residual
        iters[k] = cmd.iterations
        reused[k] = cmd.working_set_reused
        if accuracy_every and k % accuracy_every == accuracy_every - 1 and cmd.ok:
            x_ref = _tight_solution(wbc)
            if x_ref is not None:
                x = wbc.builder.unscale_x(wbc._last_x)
                nv = robot.nv
                wrench_err.append(np.max(np.abs(x[nv:] - x_ref[nv:])))
                vdot_err.append(np.max(np.abs(x[:nv] - x_ref[:nv])))
                cone_err.append(max(cone_violation(wbc.cone_face_matrix, x[nv : nv + 6]),
                                    cone_violation(wbc.cone_face_matrix, x[nv + 6 :])))  # fmt: skip
        sim.step(cmd.tau)
        state = sim.state()
    # The same ticks again, back to back, without MuJoCo stepping in between (its cache traffic roughly
    # doubles the cost of every small numpy call): the controller's own cost.
    replay = Wbc(robot, config)
    replay_times = np.zeros((n, 3))
    for k, (state_k, ref_k) in enumerate(inputs):
        cmd = replay.step(state_k, ref_k)
        replay_times[k] = (cmd.pinocchio_time_us, cmd.assembly_time_us, cmd.solve_time_us)
    return {
        "replay_times": replay_times,
        "times": times,
        "residual": residual,
        "iterations": iters,
        "reused": reused,
        "wrench_err": np.array(wrench_err),
        "vdot_err": np.array(vdot_err),
        "cone_err": np.array(cone_err),
        "failures": np.array([wbc.n_failures]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated time per scenario [s]")
    parser.add_argument("--eps", type=float, default=None, help="OSQP eps_abs = eps_rel (default: WbcConfig)")
    parser.add_argument("--max-iter", type=int, default=None, help="OSQP max_iter (default: WbcConfig)")
    parser.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    args = parser.parse_args(argv)
    config = WbcConfig()
    if args.eps is not None:
        config = dataclasses.replace(config, osqp_eps_abs=args.eps, osqp_eps_rel=args.eps)
    if args.max_iter is not None:
        config = dataclasses.replace(config, osqp_max_iter=args.max_iter)
    cpu = cpu_model()
    print(f"cpu: {cpu}")
    print(f"OSQP eps_abs={config.osqp_eps_abs:g} eps_rel={config.osqp_eps_rel:g}", end=" ")
    print(f"max_iter={config.osqp_max_iter}")
    out: dict[str, object] = {"cpu": cpu}
    for scenario in ("stand", "sway"):
        r = run(scenario, args.seconds, config)
        its, reused = r["iterations"], r["reused"]
        fallback = its[~reused] if (~reused).any() else np.zeros(1)
        print(f"{scenario}: {len(its)} ticks, {int(r['failures'][0])} failed solves, working set reused on "
              f"{100 * reused.mean():.1f}% (OSQP on {int((~reused).sum())} ticks, iterations median "
              f"{np.median(fallback):.0f} max {fallback.max():.0f})")  # fmt: skip
        out[f"working_set_reused_{scenario}_fraction"] = float(reused.mean())
        for label, key, suffix in (
            ("in the loop, MuJoCo stepping between ticks", "times", ""),
            ("controller only: the same ticks replayed back to back", "replay_times", "_replay"),
        ):
            t = r[key]
            total = t.sum(axis=1)
            print(f"  {label}")
            for name, col in (
                ("pinocchio", t[:, 0]),
                ("assembly", t[:, 1]),
                ("qp", t[:, 2]),
                ("tick", total),
            ):
                med, p99 = float(np.median(col)), float(np.percentile(col, 99))
                print(f"    {name:10s} median {med:7.1f} us   p99 {p99:7.1f} us")
                out[f"{name}_{scenario}{suffix}_median_us"] = round(med, 1)
                out[f"{name}_{scenario}{suffix}_p99_us"] = round(p99, 1)
        out[f"dynamics_residual_{scenario}_max"] = float(r["residual"].max())
    acc = run("sway", min(args.seconds, 2.0), config, accuracy_every=20)
    print(f"accuracy vs a 1e-9 solve of the same QPs (sway, {len(acc['wrench_err'])} samples): "
          f"wrench max {acc['wrench_err'].max():.3g} N, v_dot max {acc['vdot_err'].max():.3g} (m|rad)/s^2, "
          f"raw cone violation max {acc['cone_err'].max():.3g} (removed in the command), "
          f"dynamics residual max {acc['residual'].max():.2e}")  # fmt: skip
    out["wrench_error_max_n"] = float(acc["wrench_err"].max())
    out["vdot_error_max"] = float(acc["vdot_err"].max())
    out["cone_violation_raw_max"] = float(acc["cone_err"].max())
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
