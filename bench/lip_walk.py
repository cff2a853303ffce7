"""The walk's MPC on the exact linear inverted pendulum along a robot's own plan: no robot, no whole-body QP.

Usage: ``python bench/lip_walk.py [--robot g1] [--speed 0.63] [--steps 6] [--mpc FIELD=VALUE ...]
[--gait FIELD=VALUE ...] [--json]``. It plans the walk exactly as ``saddlewalk walk --robot R --speed S
--steps N`` does (``plan_walk``: the robot's gait defaults and its ``mpc_overrides``), then closes the
loop on the plant the MPC itself assumes: every MPC period (10 ms) the MPC is solved from the plant's CoM
state and the plant follows the exact LIP flow of the first knot's ZMP (``controller.mpc.model.lip_flow``,
omega^2 = (g + z_ddot) / z from the plan's height). ``--mpc`` replaces fields of the MPC's problem
(``MpcProblemConfig``, e.g. ``knot_alignment=contacts``, ``constraint_set=zmp``), ``--gait`` fields of the
gait request (e.g. ``double_support_share=0.4``), after the robot's defaults. It separates what the MPC
and the plan can do from what the robot adds (swing-leg momentum, torque limits, contacts): a walk that
diverges here falls on any robot. Prints the largest CoM error against the plan in x and y (after the
first step's lift-off), the error at the end (the plan's end plus 0.5 s of standing), and how many solves
reported a violated constraint; ``diverged`` when the CoM left the plan by more than 0.5 m (the loop then
stops). With ``--json`` the last stdout line is one JSON object of the same figures. Takes a few seconds
of CPU for a 6-step walk.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import fields, replace

import _bench  # noqa: F401  (must come first: fixes sys.path)
import numpy as np

from controller.mpc import Mpc, MpcProblemConfig, mpc_reference_from_plan
from controller.mpc.model import lip_flow
from controller.walk import WalkConfig
from controller.walk.build import plan_walk
from reference import GaitRequest
from reference.errors import InvalidParameterError
from robots import load_robot
from robots.gait import default_gait

#: CoM error against the plan [m] beyond which the walk counts as diverged (and the loop stops).
DIVERGED_M = 0.5
#: Standing time simulated after the plan's end [s].
TAIL_S = 0.5


def _value(text: str) -> bool | int | float | str:
    """A command-line value: a bool, an int, a float or else the string itself."""
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _assignments(items: list[str], kind: type, flag: str) -> dict[str, object]:
    """``FIELD=VALUE`` items as a dict, each field one of ``kind``'s (a clear error naming it otherwise)."""
    names = {f.name for f in fields(kind)}
    out: dict[str, object] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or name not in names:
            raise InvalidParameterError(flag, item, f"FIELD=VALUE with FIELD one of {sorted(names)}")
        out[name] = _value(text)
    return out


def lip_walk(
    robot_name: str,
    speed_mps: float | None,
    n_steps: int,
    mpc_fields: dict[str, object],
    gait_fields: dict[str, object],
) -> dict[str, object]:
    """Run the MPC on the exact LIP along the robot's plan (``mpc_fields`` / ``gait_fields`` replacing
    fields of its MPC problem / gait request); the figures :func:`main` prints."""
    robot = load_robot(robot_name)
    gait = replace(default_gait(robot, speed_mps=speed_mps, n_steps=n_steps), **gait_fields)
    planned = plan_walk(WalkConfig(robot=robot_name, gait=gait), robot)
    problem = replace(planned.config.mpc.problem, **mpc_fields)
    mpc = Mpc(replace(planned.config.mpc, problem=problem))
    the_plan, period = planned.plan, planned.config.mpc_period_s
    start = the_plan.sample(np.array([the_plan.t0_s]))
    pos, vel = start.com_w[0, :2].copy(), start.com_vel_w[0, :2].copy()
    t_liftoff = the_plan.footsteps[0].t_liftoff_s
    n_solves = round((the_plan.t_end_s + TAIL_S - the_plan.t0_s) / period)
    max_err, violated, diverged, k = np.zeros(2), {"zmp": 0, "mos": 0, "terminal": 0}, False, 0
    for k in range(n_solves):
        t = the_plan.t0_s + k * period
        sol = mpc.solve(pos, vel, mpc_reference_from_plan(the_plan, t, problem, bos_params=planned.bos))
        for name in violated:
            violated[name] += name in sol.violated
        err = pos - the_plan.sample(np.array([t])).com_w[0, :2]
        if t >= t_liftoff:
            max_err = np.maximum(max_err, np.abs(err))
        if np.linalg.norm(err) > DIVERGED_M:
            diverged = True
            break
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], period)
    end = the_plan.sample(np.array([the_plan.t_end_s + TAIL_S])).com_w[0, :2]
    return {
        "robot": robot_name,
        "speed_mps": gait.speed_mps,
        "step_length_m": gait.step_length_m,
        "double_support_share": gait.double_support_share,
        "knot_alignment": problem.knot_alignment,
        "constraint_set": problem.constraint_set,
        "diverged": diverged,
        "solves": k + 1,
        "max_com_error_x_m": float(max_err[0]),
        "max_com_error_y_m": float(max_err[1]),
        "final_error_m": None if diverged else float(np.linalg.norm(pos - end)),
        **{f"violated_{name}": count for name, count in violated.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="g1")
    parser.add_argument("--speed", type=float, default=0.63, help="[m/s] (default: the G1's Fr 0.06)")
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--mpc", nargs="*", default=[], metavar="FIELD=VALUE", help="MpcProblemConfig fields")
    parser.add_argument("--gait", nargs="*", default=[], metavar="FIELD=VALUE", help="GaitRequest fields")
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = parser.parse_args()
    try:
        row = lip_walk(
            args.robot,
            args.speed,
            args.steps,
            _assignments(args.mpc, MpcProblemConfig, "--mpc"),
            _assignments(args.gait, GaitRequest, "--gait"),
        )
    except InvalidParameterError as error:  # bad input: the message names the value, no traceback
        parser.error(str(error))
    final = "diverged" if row["diverged"] else f"final error {1e3 * row['final_error_m']:.1f} mm"
    print(
        f"{row['robot']} {row['speed_mps']} m/s ({row['step_length_m']} m steps, double support "
        f"{row['double_support_share']}), knots {row['knot_alignment']}, {row['constraint_set']}: {final}; "
        f"max CoM error vs plan x {1e2 * row['max_com_error_x_m']:.1f} cm, y "
        f"{1e2 * row['max_com_error_y_m']:.1f} cm; solves {row['solves']}, violated zmp "
        f"{row['violated_zmp']} / mos {row['violated_mos']}"
    )
    if args.json:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
