"""Put a walk together: :func:`plan_walk` (robot, checks, plan), :func:`build_walk` (and sim, MPC, WBC), and
:func:`run_walk` to run one.

The order fails fast: the plan (whose feasibility :func:`reference.plan` checks) is made from the robot's
starting configuration before the physics and the controllers (CasADi, the whole-body QP) are built.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from controller.mpc import Mpc, StepAdaptation
from controller.walk.adaptation import StepAdaptationHook, StepAdapter, StepTargets, mpc_step_targets
from controller.walk.config import (
    WalkConfig,
    bos_of,
    check_bos_rows,
    check_log_budget,
    check_margin_inside_bos,
    for_robot,
)
from controller.walk.frames import PlanStart, plan_start_from_q
from controller.walk.loop import MpcPeriodHook, Walk, WalkParts
from controller.walk.measure import geometry_from_robot
from controller.walk.result import WalkResult
from controller.walk.swing_zmp import SwingZmpShift
from controller.walk.timing import StepTiming
from controller.wbc import Wbc
from reference import Plan, StepLimits, WalkerGeometry, plan
from reference.bos import BosParams
from reference.errors import InvalidParameterError
from robots import RobotModel, Sim, load_robot, step_limits
from robots.fall import FallDetector

if TYPE_CHECKING:  # meshcat is imported only where a viewer is drawn (robots.__getattr__)
    from robots import WalkViewer

__all__ = ["PlannedWalk", "build_walk", "plan_walk", "run_walk"]


@dataclass(frozen=True)
class PlannedWalk:
    """Everything a walk needs that is checked before anything heavy is built.

    Attributes:
        config: the walk, with the robot's defaults filled in (:func:`for_robot`). robot: the controller's
            model. start: the plan frame and starting stance (from ``robot.q_nominal``). geometry: the
            walker as the planner sees it. bos: eq. 9 BoS shape.
        plan: the first plan (feasible: :func:`reference.plan` checked it).
    """

    config: WalkConfig
    robot: RobotModel
    start: PlanStart
    geometry: WalkerGeometry
    bos: BosParams
    plan: Plan


def plan_walk(config: WalkConfig, robot: RobotModel | None = None) -> PlannedWalk:
    """Load ``robot`` (default: ``load_robot(config.robot)``) and plan the walk from its starting
    configuration (the walk starts after ``config.settle_s`` of standing), checking what needs the robot:
    the MPC margin against its BoS, the plan's feasibility, the log's memory budget. Cheap: no physics, no
    controllers (``saddlewalk walk --check`` stops here). With ``config.step_adaptation`` and an MPC config
    without footstep variables, the planned config gives the MPC them, with the robot's reach
    (:func:`robots.step_limits`; also where its ``StepAdaptation`` was given without ``limits``)."""
    if not isinstance(config, WalkConfig):
        raise InvalidParameterError("config", type(config).__name__, "a WalkConfig")
    if robot is None:
        robot = load_robot(config.robot)
    elif not isinstance(robot, RobotModel) or robot.name != config.robot:
        raise InvalidParameterError("robot", getattr(robot, "name", robot),
                                    f"the RobotModel of config.robot = {config.robot!r}")
    config = for_robot(config, robot.config)  # the robot's gains, weights and fall height
    adaptation = config.mpc.problem.step_adaptation
    if config.step_adaptation and (adaptation is None or adaptation.limits is None):  # the MPC moves them
        adaptation = StepAdaptation() if adaptation is None else adaptation
        problem = replace(config.mpc.problem, step_adaptation=replace(adaptation, limits=_step_limits(robot)))
        config = replace(config, mpc=replace(config.mpc, problem=problem))
    start = plan_start_from_q(robot, robot.q_nominal)
    geometry = geometry_from_robot(robot)
    bos = bos_of(config, robot.config, geometry)
    check_margin_inside_bos(config.mpc.problem.mos_margin_m, bos, config.gait.step_width_m)
    check_bos_rows(config.mpc.problem.n_bos_rows, bos, config.mpc.problem.step_adaptation is not None)
    the_plan = plan(config.gait, geometry, left_foot_w=start.left_foot_w, right_foot_w=start.right_foot_w,
                    com_w=start.com_plan, t0_s=config.settle_s)
    n_ticks = math.ceil((the_plan.t_end_s + config.tail_s) / config.sim.timestep_s)
    check_log_budget(config.gait.n_steps, n_ticks, robot.nq, robot.nv, robot.nu, config.max_log_mib)
    return PlannedWalk(config=config, robot=robot, start=start, geometry=geometry, bos=bos, plan=the_plan)


def build_walk(config: WalkConfig, robot: RobotModel | None = None, *,
               hooks: Sequence[MpcPeriodHook] = (), step_targets: StepTargets | None = None) -> Walk:
    """A :class:`Walk` of ``config`` ready to run: :func:`plan_walk` first (it fails fast), then the sim
    reset to the robot's starting configuration, the MPC, the whole-body QP and the fall detector. With
    ``config.step_adaptation``, a :class:`~controller.walk.adaptation.StepAdaptationHook` follows the
    ``hooks``, moving footsteps as ``step_targets`` says (default: the MPC's adapted footsteps,
    :func:`~controller.walk.adaptation.mpc_step_targets`)."""
    planned = plan_walk(config, robot)
    config, robot = planned.config, planned.robot  # the config with the robot's defaults filled in
    sim = Sim(robot, config.sim)
    sim.reset(robot.q_nominal.copy())
    parts = WalkParts(config=config, robot=robot, sim=sim, start=planned.start, geometry=planned.geometry,
                      plan=planned.plan, bos=planned.bos, mpc=Mpc(config.mpc), wbc=Wbc(robot, config.wbc),
                      fall_detector=FallDetector(robot, config.min_base_height_m))
    push = config.push
    if push.active:
        t_push = push.start_s if push.start_s is not None else config.settle_s + 0.5 * planned.plan.duration_s
        sim.push(np.asarray(push.force_w, float), np.zeros(3), t_push, push.duration_s)
    gain = robot.config.swing_zmp_gain_s2  # the swing leg's momentum in the MPC's LIP (0: off)
    reference_hooks: tuple = (SwingZmpShift(gain),) if gain != 0.0 else ()
    if config.step_adaptation:
        source = step_targets if step_targets is not None else mpc_step_targets
        adaptation = StepAdaptationHook(StepAdapter(planned.plan, config.adaptation), source,
                                        _step_timing(config, mpc_places=step_targets is None))
        hooks, reference_hooks = (*hooks, adaptation), (*reference_hooks, adaptation.anchor_footsteps)
    return Walk(parts, hooks, reference_hooks)


def _step_timing(config: WalkConfig, *, mpc_places: bool = True) -> StepTiming | None:
    """The walk's :class:`~controller.walk.timing.StepTiming` (``config.adaptation.timing.enabled``), with the
    MPC's reach, trust region and the later of the MPC's and the walk's freezes; None when off. A later
    touchdown frees a footstep for the MPC to place: with another step-target source (``mpc_places``
    False) only the earlier candidates are kept (measured: the forced move of ``tests/test_step_walk.py``
    with the next two swings lengthened 75 ms fell; README, push protocol, session 11)."""
    timing = config.adaptation.timing if mpc_places else config.adaptation.timing.earlier_only()
    steps = config.mpc.problem.step_adaptation
    if not timing.enabled or steps is None:
        return None
    freeze = max(steps.min_time_to_touchdown_s, config.adaptation.min_time_to_touchdown_s)
    return StepTiming(timing, steps.limits, freeze_s=freeze,
                      max_change_per_solve_m=steps.max_change_per_solve_m)


_STEP_LIMITS: dict[str, StepLimits] = {}


def _step_limits(robot: RobotModel) -> StepLimits:
    """:func:`robots.step_limits` of ``robot`` with its config's ``step_limits_options``, computed once per
    robot name (a few seconds of leg IK)."""
    if robot.name not in _STEP_LIMITS:
        _STEP_LIMITS[robot.name] = step_limits(robot, **dict(robot.config.step_limits_options))
    return _STEP_LIMITS[robot.name]


def run_walk(config: WalkConfig, *, robot: RobotModel | None = None,
             progress: Callable[[str], None] | None = None, viewer: WalkViewer | None = None,
             notify: Callable[[str], None] | None = None, hooks: Sequence[MpcPeriodHook] = (),
             step_targets: StepTargets | None = None) -> WalkResult:
    """Walk ``config.gait`` with ``config.robot`` in MuJoCo and return the log (nothing is written here):
    ``build_walk(config, robot, hooks=hooks, step_targets=step_targets).run(progress=progress,
    viewer=viewer, notify=notify)``, with the applied step adaptations in ``WalkResult.adaptations`` (and
    the plan before them in ``WalkResult.commanded_plan``)."""
    walk = build_walk(config, robot, hooks=hooks, step_targets=step_targets)
    result = walk.run(progress=progress, viewer=viewer, notify=notify)
    adapters = [hook.adapter for hook in walk.hooks if isinstance(hook, StepAdaptationHook)]
    adaptations = tuple(a for adapter in adapters for a in adapter.history)
    if not adaptations:
        return result
    return replace(result, adaptations=adaptations, commanded_plan=adapters[0].commanded_plan)
