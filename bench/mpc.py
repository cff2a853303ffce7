"""Benchmark of the LIP MPC solve (``controller.mpc.Mpc.solve``): median and p99, warm and cold.

Warm: a closed loop on the exact LIP following a 10-step LIP walk (``lip_gait.LipGait``),
replanned every 10 ms, each solve warm-started from the previous one. Cold: a fresh ``Mpc`` per sample
(built outside the timing), so the solver starts without any previous solution. The timed quantity is
``MpcSolution.solve_time_us``: the whole ``solve`` call (packing, CasADi evaluation, QP solve, status
check, rollout and margins), not only the QP solver.

Usage: ``python bench/mpc.py [--json] [--full] [--warm N] [--cold N] [--variants ...] [--knots ...]``.
By default (under a minute) the default configuration only: warm solves at every horizon, cold solves at
the default horizon. ``--full`` runs every variant (formulations, backends, reuse on/off) at every horizon,
warm and cold (the exhaustive comparison behind the ``auto`` switch; several minutes). With ``--json`` the
last stdout line is one JSON object (keys ``solve_warm_median_us``, ``solve_warm_p99_us``,
``solve_cold_median_us``, ``solve_cold_p99_us`` for the default horizon, ``solve_warm_median_us_by_knots``,
``cpu``, plus the same prefixed by the variant's name for the variants that ran).
Each horizon also prints which path the warm solves took (active set reused as it was, repaired by a few
changes, the QP solver, the failure fallback) with the fraction and median/p99 of each.

Always (a few seconds): step adaptation (``MpcProblemConfig.step_adaptation``, the next two footsteps as
variables) against fixed footsteps at 16 knots, in the same run with the solves interleaved (one each per
10 ms tick, so both see the same machine load): the undisturbed 10-step walk (keys
``steps_solve_warm_median_us``, ``steps_solve_warm_p99_us``, ``fixed_solve_warm_median_us``,
``fixed_solve_warm_p99_us``, ``steps_over_fixed_median``, ``steps_over_fixed_p99``), and the walk with a
0.4 m/s lateral kick mid stance (the same keys with ``kick_``: ``steps_kick_solve_warm_median_us``, ...;
the fixed MPC does not recover from it). The walker puts each footstep where the MPC last adapted it. Both
with the walk's BoS (Talos: the hull of the ellipse p = 2 and the soles less 1 cm, 6 rows per test), then
with the diamond alone (4 rows; the same keys with ``diamond_`` after the MPC's name:
``fixed_diamond_solve_warm_median_us``,
``steps_over_fixed_diamond_median``, ...).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging

import numpy as np

# bench/reference.py would shadow the ``reference`` package when run as ``python bench/mpc.py``
from _bench import cpu_model  # before the project: drops bench/ (bench/reference.py) from sys.path
from lip_gait import LipGait

from controller.mpc import Mpc, MpcConfig, MpcProblem, MpcProblemConfig, MpcSolverConfig, StepAdaptation
from controller.mpc.model import lip_flow
from reference import StepLimits

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
PERIOD_S = 0.01
KNOTS = (8, 16, 32, 64)
VARIANTS = {  # name -> MpcSolverConfig overrides; "default" is MpcSolverConfig()
    "default": {},
    "condensed": {"formulation": "condensed"},
    "sparse_banded": {"formulation": "sparse"},
    "no_repair": {"active_set_max_changes": 0},
    "daqp_no_reuse": {"reuse_active_set": False},
    "qpoases": {"backend": "casadi:qpoases"},
    "sparse_osqp": {"formulation": "sparse", "backend": "osqp"},
}



def solve_path(solver_status: str, fallback: bool) -> str:
    """Which path a solve took: the previous active set as it was ("reused"), after a few changes
    ("repaired"), the QP solver ("solver"), or the failure fallback ("fallback")."""
    if fallback:
        return "fallback"
    if "reused after" in solver_status:
        return "repaired"
    return "reused" if "reused" in solver_status else "solver"


def warm_times(cfg: MpcConfig, n: int) -> tuple[np.ndarray, dict[str, int], list[str], MpcProblem]:
    mpc = Mpc(cfg)
    s0 = GAIT.sample(0.0)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    refs = [GAIT.mpc_reference(j * PERIOD_S, cfg.problem) for j in range(n + 1)]
    mpc.solve(pos, vel, refs[0])  # first solve sets the solver up
    times, status, paths = [], {}, []
    for ref in refs[1:]:
        sol = mpc.solve(pos, vel, ref)
        times.append(sol.solve_time_us)
        status[sol.status] = status.get(sol.status, 0) + 1
        paths.append(solve_path(sol.solver_status, sol.fallback))
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
    return np.array(times), status, paths, mpc.problem


def path_table(times: np.ndarray, paths: list[str]) -> str:
    """'path: fraction (median / p99 us)' for every path taken."""
    out = []
    for path in ("reused", "repaired", "solver", "fallback"):
        sel = times[np.array([p == path for p in paths], dtype=bool)]
        if sel.size:
            share = sel.size / times.size
            out.append(f"{path} {share:.0%} ({np.median(sel):.0f}/{np.percentile(sel, 99):.0f})")
    return ", ".join(out)


def cold_times(cfg: MpcConfig, n: int) -> np.ndarray:
    times = []
    for t in np.linspace(0.0, GAIT.duration_s - 0.5, n):
        ref = GAIT.mpc_reference(float(t), cfg.problem)
        s = GAIT.sample(float(t))
        mpc = Mpc(cfg)
        times.append(mpc.solve(s["com_pos_w"][0], s["com_vel_w"][0], ref).solve_time_us)
    return np.array(times)


#: reach of the LIP walker (numbers as robots.step_limits gives them; the LIP has no legs)
STEP_LIMITS = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)


#: the BoS of the step-adaptation comparison: (label, p, MPC rows, sole inset [m] or None); the first is the
#: adapted walk's shape (Talos: the ellipse with the soles' hull, 6 rows; here in both MPCs, on the LIP gait's
#: own soles and BoS sizes), keys as before; the diamond's label goes after the MPC's name in its keys
BOS_SHAPES = (("", 2.0, 6, 0.01), ("diamond_", 1.0, 4, None))


def steps_vs_fixed(n: int, kick_mps: tuple[float, float] | None, bos_p: float = 2.0,
                   n_bos_rows: int = 6, sole_inset_m: float | None = 0.01) -> dict[str, np.ndarray]:
    """Warm solve times [us] of the fixed-footstep and the footstep-adapting MPC, interleaved per tick,
    each in its own closed loop on the exact LIP (optionally kicked at 2.2 s), with the eq. 9 BoS of
    exponent ``bos_p`` as ``n_bos_rows`` rows in both, holding the soles less ``sole_inset_m`` where set."""
    adapt = StepAdaptation(limits=STEP_LIMITS, w_footstep=100.0)
    gait = dataclasses.replace(GAIT, bos_p=bos_p, bos_sole_inset_m=sole_inset_m)
    cfgs = {"fixed": MpcConfig(problem=MpcProblemConfig(n_bos_rows=n_bos_rows)),
            "steps": MpcConfig(problem=MpcProblemConfig(step_adaptation=adapt, n_bos_rows=n_bos_rows))}
    mpcs = {name: Mpc(cfg) for name, cfg in cfgs.items()}
    t0 = 1.5 if kick_mps else 0.0
    s0 = gait.sample(t0)
    state = {name: (s0["com_pos_w"][0], s0["com_vel_w"][0]) for name in cfgs}
    moved: dict[str, dict] = {name: {} for name in cfgs}
    times: dict[str, list[float]] = {name: [] for name in cfgs}
    for j in range(n + 1):
        t = t0 + j * PERIOD_S
        for name, cfg in cfgs.items():
            pos, vel = state[name]
            if kick_mps and abs(t - 2.2) < 1e-9:
                vel = vel + np.asarray(kick_mps)
            sol = mpcs[name].solve(pos, vel, gait.mpc_reference(t, cfg.problem, moved[name]))
            moved[name].update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
            if j:  # the first solve sets the solver up
                times[name].append(sol.solve_time_us)
            state[name] = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)[:2]
    return {name: np.array(v) for name, v in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    parser.add_argument("--warm", type=int, default=200, help="warm solves per horizon")
    parser.add_argument("--cold", type=int, default=12, help="cold solves per horizon")
    parser.add_argument("--full", action="store_true",
                        help="every variant, cold solves at every horizon (several minutes)")
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=None,
                        help="QP variants to run (default: 'default'; all with --full)")
    parser.add_argument("--knots", nargs="+", type=int, default=list(KNOTS), help="horizons to run")
    args = parser.parse_args()
    variants = args.variants or (list(VARIANTS) if args.full else ["default"])
    logging.disable(logging.WARNING)  # fallbacks are counted in the status table instead

    cpu = cpu_model()
    print(f"CPU: {cpu}")
    result: dict[str, object] = {"cpu": cpu}
    default_k = MpcProblemConfig().horizon_knots
    for name in variants:
        overrides = VARIANTS[name]
        by_knots: dict[str, float] = {}
        default_text = ("(MpcSolverConfig defaults: condensed QP to 24 knots, sparse above; "
                        "active-set reuse, daqp)")
        print(f"\n== {name} {overrides or default_text}")
        print(f"{'knots':>5} {'vars':>5} {'rows':>5} {'warm med':>9} {'warm p99':>9} {'cold med':>9} "
              f"{'cold p99':>9}  statuses (warm)")
        for k in args.knots:
            cfg = MpcConfig(problem=MpcProblemConfig(horizon_knots=k),
                            solver=dataclasses.replace(MpcSolverConfig(), **overrides))
            warm, status, paths, problem = warm_times(cfg, args.warm)
            cold = cold_times(cfg, args.cold) if args.full or k == default_k else np.full(1, np.nan)
            print(f"{k:>5} {problem.n_var:>5} {problem.n_con:>5} {np.median(warm):>9.0f} "
                  f"{np.percentile(warm, 99):>9.0f} {np.median(cold):>9.0f} {np.percentile(cold, 99):>9.0f}  "
                  f"{status}")
            print(f"{'':>5} paths (warm, fraction and median/p99 us): {path_table(warm, paths)}")
            by_knots[str(k)] = float(np.median(warm))
            if k == default_k:
                prefix = "solve" if name == "default" else f"{name}_solve"
                result[f"{prefix}_warm_median_us"] = float(np.median(warm))
                result[f"{prefix}_warm_p99_us"] = float(np.percentile(warm, 99))
                result[f"{prefix}_cold_median_us"] = float(np.median(cold))
                result[f"{prefix}_cold_p99_us"] = float(np.percentile(cold, 99))
        prefix = "solve" if name == "default" else f"{name}_solve"
        result[f"{prefix}_warm_median_us_by_knots"] = by_knots
    for shape, bos_p, n_bos_rows, inset in BOS_SHAPES:
        soles = "" if inset is None else f", with the soles' hull (inset {inset:g} m)"
        print(f"\n== step adaptation (2 footstep variables) vs fixed footsteps, interleaved, 16 knots, eq. 9 "
              f"BoS p = {bos_p:g} in {n_bos_rows} rows{soles}")
        for kicked, kick in (("", None), ("kick_", (0.0, -0.4))):
            label = f"{shape}{kicked}"
            times = steps_vs_fixed(args.warm, kick, bos_p, n_bos_rows, inset)
            for name in ("fixed", "steps"):
                med, p99 = float(np.median(times[name])), float(np.percentile(times[name], 99))
                result[f"{name}_{label}solve_warm_median_us"] = med
                result[f"{name}_{label}solve_warm_p99_us"] = p99
                print(f"{label or 'walk_'}{name:>6}: median {med:7.0f} us, p99 {p99:7.0f} us")
            for stat in ("median", "p99"):
                key = f"{label}solve_warm_{stat}_us"
                ratio = result[f"steps_{key}"] / result[f"fixed_{key}"]
                result[f"steps_over_fixed_{label}{stat}"] = ratio
                print(f"  steps / fixed {stat}: {ratio:.2f}x (target median <= 1.5x, p99 <= 4x)")
    print("\n(us per MpcSolution.solve_time_us; the machine is shared, so expect noise)")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
