"""Put a walk together: :func:`build_walk` (robot, plan, sim, MPC, WBC), and :func:`run_walk` to run one.

The order fails fast: the plan (whose feasibility :func:`reference.plan` checks) is made from the robot's
starting configuration before the physics and the controllers (CasADi, the whole-body QP) are built.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from controller.mpc import Mpc
from controller.walk.config import WalkConfig, for_robot
from controller.walk.frames import plan_start_from_q
from controller.walk.loop import MpcPeriodHook, Walk, WalkParts
from controller.walk.measure import geometry_from_robot
from controller.walk.result import WalkResult
from controller.wbc import Wbc
from reference import plan
from reference.bos import BosParams
from reference.errors import InvalidParameterError
from robots import RobotModel, Sim, WalkViewer, load_robot
from robots.fall import FallDetector

__all__ = ["build_walk", "run_walk"]


def build_walk(config: WalkConfig, robot: RobotModel | None = None, *,
               hooks: Sequence[MpcPeriodHook] = ()) -> Walk:
    """A :class:`Walk` of ``config`` ready to run: ``robot`` (default: ``load_robot(config.robot)``), the
    plan from its starting configuration (the walk starts after ``config.settle_s`` of standing), the
    sim reset to it, the MPC, the whole-body QP and the fall detector."""
    if not isinstance(config, WalkConfig):
        raise InvalidParameterError("config", type(config).__name__, "a WalkConfig")
    if robot is None:
        robot = load_robot(config.robot)
    elif not isinstance(robot, RobotModel) or robot.name != config.robot:
        raise InvalidParameterError("robot", getattr(robot, "name", robot),
                                    f"the RobotModel of config.robot = {config.robot!r}")
    config = for_robot(config, robot.config)  # the robot's gains, weights and fall height
    q0 = robot.q_nominal.copy()
    start = plan_start_from_q(robot, q0)
    geometry = geometry_from_robot(robot)
    bos = config.bos if config.bos is not None else BosParams.from_d_h(geometry.d_h_m)
    the_plan = plan(config.gait, geometry, left_foot_w=start.left_foot_w, right_foot_w=start.right_foot_w,
                    com_w=start.com_plan, t0_s=config.settle_s)
    sim = Sim(robot, config.sim)
    sim.reset(q0)
    parts = WalkParts(config=config, robot=robot, sim=sim, start=start, geometry=geometry, plan=the_plan,
                      bos=bos, mpc=Mpc(config.mpc), wbc=Wbc(robot, config.wbc),
                      fall_detector=FallDetector(robot, config.min_base_height_m))
    push = config.push
    if push.active:
        t_push = push.start_s if push.start_s is not None else config.settle_s + 0.5 * the_plan.duration_s
        sim.push(np.asarray(push.force_w, float), np.zeros(3), t_push, push.duration_s)
    return Walk(parts, hooks)


def run_walk(config: WalkConfig, *, robot: RobotModel | None = None,
             progress: Callable[[str], None] | None = None, viewer: WalkViewer | None = None,
             hooks: Sequence[MpcPeriodHook] = ()) -> WalkResult:
    """Walk ``config.gait`` with ``config.robot`` in MuJoCo and return the log (nothing is written here):
    ``build_walk(config, robot, hooks=hooks).run(progress=progress, viewer=viewer)``."""
    return build_walk(config, robot, hooks=hooks).run(progress=progress, viewer=viewer)
