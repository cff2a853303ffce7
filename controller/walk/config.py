"""What one walk needs: :class:`WalkConfig` (robot, gait, controllers, sim, push, periods), a push."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controller.mpc import MpcConfig
from controller.walk.adaptation import StepAdaptationConfig
from controller.wbc import WbcConfig
from reference import GaitRequest
from reference.bos import BosParams
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive
from robots import SimConfig
from robots.fall import DEFAULT_MIN_BASE_HEIGHT_M

__all__ = ["PERIOD_RATIO_TOL", "PushConfig", "WalkConfig"]

#: Tolerance on "a multiple of the physics step" for the controller periods [-].
PERIOD_RATIO_TOL = 1e-9


@dataclass(frozen=True)
class PushConfig:
    """A force ``force_w`` [N, world axes] on the base from ``start_s`` [s] for ``duration_s`` [s];
    ``start_s=None`` pushes at the middle of the planned walk."""

    force_w: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_s: float | None = 0.0
    duration_s: float = 0.1

    def __post_init__(self) -> None:
        check_finite("force_w", self.force_w)
        if np.shape(self.force_w) != (3,):
            raise InvalidParameterError("force_w", self.force_w, "a 3-vector [N]")
        if self.start_s is not None:
            check_positive("start_s", self.start_s, allow_zero=True)
        check_positive("duration_s", self.duration_s)

    @property
    def active(self) -> bool:
        return float(np.linalg.norm(self.force_w)) > 0.0


@dataclass(frozen=True)
class WalkConfig:
    """Everything one walk needs (SI units).

    Attributes:
        robot: robot name (``robots.ROBOT_CONFIGS``). gait, mpc, wbc, sim, push: the parts' configurations.
        bos: eq. 9 BoS shape; None = ``BosParams.from_d_h`` of the robot (d_h = half the sole length).
        mpc_period_s, wbc_period_s: controller periods [s], multiples of ``sim.timestep_s``.
        settle_s: standing time before the plan starts [s]. tail_s: standing time after it ends [s].
        min_base_height_m: fall threshold on the base height above the world origin [m].
        step_adaptation: apply adapted footsteps (the step-adjusting MPC's, or those of a ``step_targets``
            source given to :func:`controller.walk.run_walk`): the rest of the walk is re-planned and the
            swing in progress retargeted (:mod:`controller.walk.adaptation`). Off: fixed footsteps.
        adaptation: when an adapted footstep is applied.
    """

    robot: str = "talos"
    gait: GaitRequest = field(default_factory=GaitRequest)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    push: PushConfig = field(default_factory=PushConfig)
    bos: BosParams | None = None
    mpc_period_s: float = 0.01
    wbc_period_s: float = 0.001
    settle_s: float = 0.3
    tail_s: float = 1.0
    min_base_height_m: float = DEFAULT_MIN_BASE_HEIGHT_M
    step_adaptation: bool = False
    adaptation: StepAdaptationConfig = field(default_factory=StepAdaptationConfig)

    def __post_init__(self) -> None:
        check_positive("min_base_height_m", self.min_base_height_m)
        if not isinstance(self.step_adaptation, bool):
            raise InvalidParameterError("step_adaptation", self.step_adaptation, "a bool")
        if self.mpc.problem.step_adaptation is not None and not self.step_adaptation:
            raise InvalidParameterError("step_adaptation", self.step_adaptation,
                                        "True when the MPC moves footsteps (mpc.problem.step_adaptation is "
                                        "set): the walk must follow them")
        check_positive("settle_s", self.settle_s, allow_zero=True)
        check_positive("tail_s", self.tail_s, allow_zero=True)
        for name in ("mpc_period_s", "wbc_period_s"):
            period = getattr(self, name)
            check_positive(name, period)
            ratio = period / self.sim.timestep_s
            if abs(ratio - round(ratio)) > PERIOD_RATIO_TOL or round(ratio) < 1:
                raise InvalidParameterError(name, period, f"a multiple of the physics step "
                                                          f"{self.sim.timestep_s} s")
