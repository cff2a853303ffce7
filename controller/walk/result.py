"""What a walk produced (:class:`WalkResult`): the plan, the per-tick log, the fall status, the time split."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.walk.adaptation import Adaptation
from controller.walk.config import WalkConfig
from reference import Plan
from reference.bos import BosParams
from robots import RobotModel

__all__ = ["WalkResult"]


@dataclass(frozen=True)
class WalkResult:
    """What a walk produced: the plan (the last re-planned one with step adaptation), the trimmed per-tick
    log, the fall status, the time split, the applied step adaptations (in order) and, when there were
    some, ``commanded_plan``: the plan before them, whose final stance is the commanded goal."""

    plan: Plan
    log: dict[str, np.ndarray]
    fell: bool
    fall_reason: str
    fall_time_s: float
    wall_time_s: float
    time_split_s: dict[str, float]
    robot: RobotModel
    config: WalkConfig
    bos: BosParams
    timestep_s: float
    adaptations: tuple[Adaptation, ...] = ()
    commanded_plan: Plan | None = None

    @property
    def goal_plan(self) -> Plan:
        """The plan whose end is the commanded goal: ``commanded_plan``, or ``plan`` without adaptations."""
        return self.commanded_plan if self.commanded_plan is not None else self.plan
