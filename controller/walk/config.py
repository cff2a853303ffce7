"""What one walk needs: :class:`WalkConfig` (robot, gait, controllers, sim, push, periods), a push."""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields, replace
from typing import TypeVar

import numpy as np

from controller.mpc import MpcConfig
from controller.wbc import WbcConfig
from reference import GaitRequest
from reference.bos import BosParams
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive
from robots import RobotConfig, SimConfig

__all__ = ["PERIOD_RATIO_TOL", "PushConfig", "WalkConfig", "for_robot", "with_robot_defaults"]

_Config = TypeVar("_Config")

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
        min_base_height_m: fall threshold on the base height above the world origin [m]; None = the
            robot's (``RobotConfig.min_base_height_m``).

    The robot's ``wbc_overrides`` / ``mpc_overrides`` replace those fields of ``wbc`` / ``mpc`` that are
    still at their class defaults (:func:`with_robot_defaults`, applied by the walk).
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
    min_base_height_m: float | None = None

    def __post_init__(self) -> None:
        if self.min_base_height_m is not None:
            check_positive("min_base_height_m", self.min_base_height_m)
        check_positive("settle_s", self.settle_s, allow_zero=True)
        check_positive("tail_s", self.tail_s, allow_zero=True)
        for name in ("mpc_period_s", "wbc_period_s"):
            period = getattr(self, name)
            check_positive(name, period)
            ratio = period / self.sim.timestep_s
            if abs(ratio - round(ratio)) > PERIOD_RATIO_TOL or round(ratio) < 1:
                raise InvalidParameterError(name, period, f"a multiple of the physics step "
                                                          f"{self.sim.timestep_s} s")


def with_robot_defaults(config: _Config, overrides: tuple[tuple[str, float], ...]) -> _Config:
    """``config`` with each ``(field, value)`` of a robot's overrides applied where the field still holds
    its class default (a value the user set is kept).

    Raises:
        InvalidParameterError: an override names a field ``config`` does not have.
    """
    defaults = {f.name: f.default for f in fields(config) if f.default is not MISSING}
    changes = {}
    for name, value in overrides:
        if name not in {f.name for f in fields(config)}:
            raise InvalidParameterError("override", name, f"a field of {type(config).__name__}")
        if name in defaults and getattr(config, name) == defaults[name]:
            changes[name] = value
    return replace(config, **changes) if changes else config


def for_robot(config: WalkConfig, robot_config: RobotConfig) -> WalkConfig:
    """``config`` with the robot's defaults filled in: its ``wbc_overrides`` on ``config.wbc``, its
    ``mpc_overrides`` on ``config.mpc.problem`` or ``config.mpc.solver`` (whichever has the field), each
    where the user left the class default (:func:`with_robot_defaults`), and its fall height when
    ``config.min_base_height_m`` is None."""
    problem_fields = {f.name for f in fields(config.mpc.problem)}
    problem_overrides = tuple(o for o in robot_config.mpc_overrides if o[0] in problem_fields)
    solver_overrides = tuple(o for o in robot_config.mpc_overrides if o[0] not in problem_fields)
    mpc = replace(config.mpc, problem=with_robot_defaults(config.mpc.problem, problem_overrides),
                  solver=with_robot_defaults(config.mpc.solver, solver_overrides))
    min_base_height_m = (config.min_base_height_m if config.min_base_height_m is not None
                         else robot_config.min_base_height_m)
    return replace(config, mpc=mpc, wbc=with_robot_defaults(config.wbc, robot_config.wbc_overrides),
                   min_base_height_m=min_base_height_m)
