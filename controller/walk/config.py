"""What one walk needs: :class:`WalkConfig` (robot, gait, controllers, sim, push, periods), a push.

Every field is checked on construction, so a bad configuration fails before anything is built: types,
the robot's name, the periods, a push inside the walk, the MPC margin against the BoS, and the log's
memory against a stated budget.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, replace
from typing import TypeVar

import numpy as np

from controller.mpc import MpcConfig
from controller.mpc.step_bos import edges_for_rows
from controller.walk.adaptation import StepAdaptationConfig
from controller.walk.log import log_bytes_per_tick
from controller.wbc import WbcConfig
from reference import GaitRequest, WalkerGeometry
from reference.bos import HULL_ROWS, BosParams
from reference.errors import InvalidParameterError
from reference.planner import planned_duration_s
from reference.validation import check_finite, check_positive
from robots import ROBOT_CONFIGS, RobotConfig, SimConfig

__all__ = ["BOS_ROWS_ABOVE_DIAMOND", "MAX_DOF_FOR_BUDGET", "MAX_STEP_PERIOD_S", "PERIOD_RATIO_TOL",
           "PushConfig", "WalkConfig", "bos_holds_soles", "bos_of", "check_bos_rows", "check_log_budget",
           "check_margin_inside_bos", "for_robot", "robot_bos", "with_robot_defaults"]

#: The MPC's eq. 9 rows for a BoS with p > 1 where ``MpcProblemConfig.n_bos_rows`` is left at its default
#: (4, the diamond's): the inscribed octagon (``reference.bos.bos_edges``; for Talos' ellipse 0.2 cm inside
#: it over a CoP of the side-by-side stance and at most 0.8-0.9 cm between its vertices, README eq. 9).
BOS_ROWS_ABOVE_DIAMOND = 8

_Config = TypeVar("_Config")

#: Tolerance on "a multiple of the physics step" for the controller periods [-].
PERIOD_RATIO_TOL = 1e-9

#: Longest step period [s] of a walk (a slower "walk" is a standstill whose log would still grow).
MAX_STEP_PERIOD_S = 10.0

#: Configuration / velocity / torque size assumed by :class:`WalkConfig`'s memory check before the robot
#: is loaded (Talos: 39 / 38 / 32); :func:`controller.walk.build_walk` checks again with the robot's own.
MAX_DOF_FOR_BUDGET = 64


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


def check_margin_inside_bos(margin_m: float, bos: BosParams, step_width_m: float) -> None:
    """The MPC's margin must leave some of the eq. 9 BoS: less than the distance from the diamond's centre
    to its border for two CoPs a step width apart (half-width a, half-length b = d_SW / 2 + e: a b /
    sqrt(a^2 + b^2); an inscribed bound for p > 1)."""
    a, b = bos.a_m, 0.5 * step_width_m + bos.e_m
    inradius = a * b / math.hypot(a, b)
    if margin_m >= inradius:
        raise InvalidParameterError("mos_margin_m", margin_m,
                                    f"a margin < {inradius:.4g} m, the eq. 9 BoS's inner radius "
                                    f"(a = {a:.4g} m, b = {b:.4g} m): a larger one leaves no BoS")


def check_bos_rows(n_bos_rows: int, bos: BosParams, step_adaptation: bool) -> None:
    """Fail fast where the footstep MPC would refuse its eq. 9 rows at the first solve: they are the edges of
    the polygon ``reference.bos.bos_edges`` inscribes (``controller.mpc.step_bos.edges_for_rows``: exactly
    the diamond's 4 for p = 1; ``MpcProblemConfig`` refuses an odd count). The fixed-footstep MPC takes any
    number >= 4 (padded rows). A BoS that holds the soles has ``reference.bos.HULL_ROWS`` = 6: exactly in
    the footstep MPC, at least in the fixed one."""
    if bos.has_soles and n_bos_rows < HULL_ROWS:
        raise InvalidParameterError("n_bos_rows", n_bos_rows, f">= {HULL_ROWS}: the rows of a BoS that holds "
                                    f"the soles ({bos.sole_length_m:g} x {bos.sole_width_m:g} m)")
    if step_adaptation:
        edges_for_rows(bos.p, n_bos_rows, bos.has_soles)


def robot_bos(robot_config: RobotConfig, geometry: WalkerGeometry, p: float | None = None,
              holds_soles: bool = True) -> BosParams:
    """The robot's BoS: ``BosParams.from_d_h`` of its d_h with the exponent ``p`` (None: its
    ``RobotConfig.bos_p``), with ``holds_soles`` holding its soles less ``RobotConfig.bos_sole_inset_m`` on
    every side where that is set (the hull, ``reference.bos``)."""
    bos = BosParams.from_d_h(geometry.d_h_m, p=robot_config.bos_p if p is None else p)
    inset = robot_config.bos_sole_inset_m
    if inset is None or not holds_soles:
        return bos
    if 2.0 * inset >= min(geometry.sole_length_m, geometry.sole_width_m):
        raise InvalidParameterError("bos_sole_inset_m", inset, f"an inset below half the sole's width "
                                    f"({geometry.sole_length_m:g} x {geometry.sole_width_m:g} m)")
    return replace(bos, sole_length_m=geometry.sole_length_m - 2.0 * inset,
                   sole_width_m=geometry.sole_width_m - 2.0 * inset)


def bos_holds_soles(config: WalkConfig, robot_config: RobotConfig) -> bool:
    """Whether the walk's BoS holds the soles: ``config.bos``'s, else the robot's where its
    ``RobotConfig.bos_sole_inset_m`` is set and the walk has ``step_adaptation`` (:func:`bos_of`)."""
    if config.bos is not None:
        return config.bos.has_soles
    return robot_config.bos_sole_inset_m is not None and config.step_adaptation


def bos_of(config: WalkConfig, robot_config: RobotConfig, geometry: WalkerGeometry) -> BosParams:
    """The walk's eq. 9 BoS: ``config.bos``, or the robot's (:func:`robot_bos`), holding the soles only with
    ``config.step_adaptation``: where the MPC moves the feet (README "the soles' hull": with fixed footsteps
    the hull lets the 0.6 m/s walk stop after 15 of 20 steps, as ``zmp`` alone falls; eq. 9's ellipse
    completes it)."""
    if config.bos is not None:
        return config.bos
    return robot_bos(robot_config, geometry, holds_soles=bos_holds_soles(config, robot_config))


def check_log_budget(n_steps: int, n_ticks: int, nq: int, nv: int, nu: int, budget_mib: float) -> None:
    """The log of a walk of ``n_steps`` over ``n_ticks`` ticks (and its plan on the tick grid) must fit in
    ``budget_mib`` [MiB]."""
    need_mib = n_ticks * log_bytes_per_tick(nq, nv, nu) / 2**20
    if need_mib > budget_mib:
        raise InvalidParameterError(
            "n_steps", n_steps,
            f"a walk whose log fits in max_log_mib = {budget_mib:g} MiB ({n_ticks} ticks need about "
            f"{need_mib:.0f} MiB): take fewer steps or raise max_log_mib")


@dataclass(frozen=True)
class WalkConfig:
    """Everything one walk needs (SI units), checked on construction (errors name the field).

    Attributes:
        robot: robot name (``robots.ROBOT_CONFIGS``). gait, mpc, wbc, sim, push: the parts' configurations.
        bos: eq. 9 BoS shape; None = ``BosParams.from_d_h`` of the robot (d_h = half the sole length)
            with its exponent ``RobotConfig.bos_p`` (Talos: 2, the ellipse), holding its soles with
            ``step_adaptation`` where ``RobotConfig.bos_sole_inset_m`` is set (Talos; :func:`bos_of`).
        mpc_period_s, wbc_period_s: controller periods [s], multiples of ``sim.timestep_s``, WBC <= MPC.
        settle_s: standing time before the plan starts [s]. tail_s: standing time after it ends [s].
        min_base_height_m: fall threshold on the base height above the world origin [m]; None = the
            robot's (``RobotConfig.min_base_height_m``).
        step_adaptation: apply adapted footsteps (the step-adjusting MPC's, or those of a ``step_targets``
            source given to :func:`controller.walk.run_walk`): the rest of the walk is re-planned and the
            swing in progress retargeted (:mod:`controller.walk.adaptation`). Off: fixed footsteps.
        adaptation: when an adapted footstep is applied.
        max_held_wbc_ticks: the walk stops (``controller_error``) after this many whole-body QP solves in
            a row that failed and held the last command.
        max_log_mib: memory budget of the per-tick log [MiB]; a longer walk is refused up front.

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
    step_adaptation: bool = False
    adaptation: StepAdaptationConfig = field(default_factory=StepAdaptationConfig)
    max_held_wbc_ticks: int = 100
    max_log_mib: float = 2048.0

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or self.robot not in ROBOT_CONFIGS:
            raise InvalidParameterError("robot", self.robot, f"one of {sorted(ROBOT_CONFIGS)}")
        for name, kind in (("gait", GaitRequest), ("mpc", MpcConfig), ("wbc", WbcConfig), ("sim", SimConfig),
                           ("push", PushConfig)):
            if not isinstance(getattr(self, name), kind):
                raise InvalidParameterError(name, getattr(self, name), f"a {kind.__name__}")
        if self.bos is not None and not isinstance(self.bos, BosParams):
            raise InvalidParameterError("bos", self.bos, "a BosParams or None")
        if self.min_base_height_m is not None:
            check_positive("min_base_height_m", self.min_base_height_m)
        if not isinstance(self.step_adaptation, bool):
            raise InvalidParameterError("step_adaptation", self.step_adaptation, "a bool")
        if self.mpc.problem.step_adaptation is not None and not self.step_adaptation:
            raise InvalidParameterError("step_adaptation", self.step_adaptation,
                                        "True when the MPC moves footsteps (mpc.problem.step_adaptation is "
                                        "set): the walk must follow them")
        check_positive("settle_s", self.settle_s, allow_zero=True)
        check_positive("tail_s", self.tail_s, allow_zero=True)
        check_positive("max_log_mib", self.max_log_mib)
        held = self.max_held_wbc_ticks
        if isinstance(held, bool) or not isinstance(held, (int, np.integer)) or held < 1:
            raise InvalidParameterError("max_held_wbc_ticks", held, "an integer >= 1")
        for name in ("mpc_period_s", "wbc_period_s"):
            period = getattr(self, name)
            check_positive(name, period)
            ratio = period / self.sim.timestep_s
            if abs(ratio - round(ratio)) > PERIOD_RATIO_TOL or round(ratio) < 1:
                raise InvalidParameterError(name, period, f"a multiple of the physics step "
                                                          f"{self.sim.timestep_s} s")
        if self.wbc_period_s > self.mpc_period_s:
            raise InvalidParameterError("wbc_period_s", self.wbc_period_s,
                                        f"a period <= mpc_period_s = {self.mpc_period_s} s")
        if self.gait.step_period_s > MAX_STEP_PERIOD_S:
            raise InvalidParameterError(
                "speed_mps", self.gait.speed_mps,
                f"a speed giving a step period step_length_m / speed_mps <= {MAX_STEP_PERIOD_S:g} s "
                f"(step_length_m = {self.gait.step_length_m:.4g} m)")
        end_s = self.walk_duration_s
        if not math.isfinite(end_s):
            raise InvalidParameterError("settle_s", self.settle_s,
                                        f"durations with a finite sum (settle, plan, tail_s = {self.tail_s})")
        if self.push.active and self.push.start_s is not None and self.push.start_s >= end_s:
            raise InvalidParameterError("start_s", self.push.start_s,
                                        f"a push start inside the walk, < {end_s:.3f} s (settle, plan, tail)")
        if self.bos is not None:
            check_margin_inside_bos(self.mpc.problem.mos_margin_m, self.bos, self.gait.step_width_m)
        n_ticks = math.ceil(end_s / self.sim.timestep_s)
        dof = MAX_DOF_FOR_BUDGET
        check_log_budget(self.gait.n_steps, n_ticks, dof, dof, dof, self.max_log_mib)

    @property
    def walk_duration_s(self) -> float:
        """Simulated time of the walk as planned [s]: settle, the plan, the tail."""
        return self.settle_s + planned_duration_s(self.gait) + self.tail_s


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
    ``mpc_overrides`` (with ``config.step_adaptation``, updated by its ``adapted_mpc_overrides``) on
    ``config.mpc.problem`` or ``config.mpc.solver`` (whichever has the field), each where the user left the
    class default (:func:`with_robot_defaults`), ``n_bos_rows`` (where it is at its default) =
    ``reference.bos.HULL_ROWS`` where the walk's BoS holds the soles (``config.bos``, else
    ``RobotConfig.bos_sole_inset_m`` with step adaptation: :func:`bos_of`), else
    :data:`BOS_ROWS_ABOVE_DIAMOND` where it has p > 1 (``config.bos``, else ``RobotConfig.bos_p``), and its
    fall height when ``config.min_base_height_m`` is None."""
    mpc_overrides = dict(robot_config.mpc_overrides)
    if config.step_adaptation:
        mpc_overrides.update(robot_config.adapted_mpc_overrides)
    problem_fields = {f.name for f in fields(config.mpc.problem)}
    problem_overrides = tuple(o for o in mpc_overrides.items() if o[0] in problem_fields)
    solver_overrides = tuple(o for o in mpc_overrides.items() if o[0] not in problem_fields)
    p = config.bos.p if config.bos is not None else robot_config.bos_p
    # the hull's rows, or the inscribed polygon's, unless the user or the robot set a number
    if bos_holds_soles(config, robot_config):
        problem_overrides = (("n_bos_rows", HULL_ROWS), *problem_overrides)
    elif p != 1.0:
        problem_overrides = (("n_bos_rows", BOS_ROWS_ABOVE_DIAMOND), *problem_overrides)
    mpc = replace(config.mpc, problem=with_robot_defaults(config.mpc.problem, problem_overrides),
                  solver=with_robot_defaults(config.mpc.solver, solver_overrides))
    min_base_height_m = (config.min_base_height_m if config.min_base_height_m is not None
                         else robot_config.min_base_height_m)
    return replace(config, mpc=mpc, wbc=with_robot_defaults(config.wbc, robot_config.wbc_overrides),
                   min_base_height_m=min_base_height_m)
