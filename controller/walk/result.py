"""What a walk produced (:class:`WalkResult`): the plan, the per-tick log, how and why it stopped."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controller.walk.adaptation import Adaptation
from controller.walk.config import WalkConfig
from reference import Plan
from reference.bos import BosParams
from robots import RobotModel

__all__ = ["STATUSES", "WalkResult"]

#: How a walk can end: ``completed`` (standing at the end of the plan), ``fell``, ``interrupted`` (SIGINT,
#: SIGTERM), ``diverged`` (the physics: NaN or huge state), ``controller_error`` (a component raised, or
#: the whole-body QP held its command too long).
STATUSES = ("completed", "fell", "interrupted", "diverged", "controller_error")


@dataclass(frozen=True)
class WalkResult:
    """What a walk produced: the plan, the per-tick log (trimmed to the ticks completed), how it stopped.

    Attributes:
        status: one of :data:`STATUSES`. reason: why it stopped (empty when completed).
        stop_time_s: simulation time of the stop [s] (NaN when completed).
        error_traceback: the traceback of the exception that stopped it, if any (for ``--debug``).
        wall_time_s: wall time of the loop [s]. time_split_s: its split by part [s]: ``planner`` (the plan
            sampled on the tick grid, and the MPC-period hooks: step adaptation's re-plans), ``mpc`` (the
            MPC's reference, its solve, the period's whole-body references), ``wbc``, ``physics``,
            ``logging``; the rest of ``wall_time_s`` is the state read, the fall check and the loop itself.
        adaptations: the step adaptations applied, in order (``plan`` is then the last re-planned one).
        commanded_plan: the plan before them (None without adaptations); its final stance is the goal.
    """

    plan: Plan
    log: dict[str, np.ndarray]
    status: str
    reason: str
    stop_time_s: float
    wall_time_s: float
    time_split_s: dict[str, float]
    robot: RobotModel
    config: WalkConfig
    bos: BosParams
    timestep_s: float
    error_traceback: str = ""
    adaptations: tuple[Adaptation, ...] = ()
    commanded_plan: Plan | None = None

    @property
    def goal_plan(self) -> Plan:
        """The plan whose end is the commanded goal: ``commanded_plan``, or ``plan`` without adaptations."""
        return self.commanded_plan if self.commanded_plan is not None else self.plan

    @property
    def fell(self) -> bool:
        """True if the robot fell."""
        return self.status == "fell"

    @property
    def fall_reason(self) -> str:
        """Why it fell (empty otherwise)."""
        return self.reason if self.fell else ""

    @property
    def fall_time_s(self) -> float:
        """When it fell [s] (NaN otherwise)."""
        return self.stop_time_s if self.fell else math.nan

    @property
    def n_ticks(self) -> int:
        """Ticks completed and logged."""
        return int(self.log["t_s"].shape[0])
