"""Step timing: the touchdown of the swing in progress moved earlier or later after a push.

A push late in a single support (70 % of it: 150 ms before the touchdown) leaves the step-adjusting MPC
50 ms before the footstep in swing is frozen (``controller.mpc.StepAdaptation.min_time_to_touchdown_s``,
0.1 s): the foot lands where the plan had it and only the next step, a step period later, can catch the
push. :func:`choose_touchdown` evaluates a few candidate touchdown times of the current swing with the
LIP capture-point criterion below, and :class:`StepTiming` (called by the walk's step adaptation,
:class:`controller.walk.adaptation.StepAdaptationHook`) re-plans the contact schedule with the chosen one
(:func:`reference.replan_steps` ``touchdowns_s``: the double support after the step absorbs the change,
so every later contact event, the eq. (5) CoM reference and the plan's end stay; the swing is retargeted
to the new touchdown, C2, :func:`reference.retarget_swing`; the MPC's knots sit on the new contact events
and the whole-body QP's contact ramps follow the new phases, both read from the plan).

Criterion (LIP about the stance sole centre p, omega = sqrt(g / z) of the plan at t). The DCM
xi = c + c_dot / omega diverges from p: xi(T) = p + (xi(t) - p) e^{omega (T - t)}. The plan puts the
footstep f at a DCM offset xi_ref(T0) - f at its touchdown T0; keeping that offset for a touchdown at T
asks the footstep

    f*(T) = f + [p + (xi_m - p) e^{omega (T - t)}] - [p + (xi_r - p) e^{omega (T0 - t)}],

xi_m the measured DCM, xi_r the plan's, at t. Where the foot can land by T: nowhere but f when T is within
``freeze_s`` (+ ``min_free_s``) of t (the MPC no longer moves the footstep); otherwise f*(T) clipped to the
MPC's trust region over the solves left before the freeze (``max_change_per_solve_m`` per MPC period, each
coordinate), to what the swing leg can add to its path in the time left (``max_extra_foot_speed_mps`` (T -
t), each coordinate) and to the step's reach (``reference.StepLimits`` in the stance sole frame). The cost
of a candidate is the distance [m] from f*(T) to that landing point: the part of the capture step the foot
cannot take. The candidate touchdowns are T0 + ``candidates_s`` clipped to the swing's window [t +
``min_remaining_s``, next lift-off - ``min_double_support_s``]; the nearest to T0 among those within 1 cm of
the least cost is taken, when it saves at least ``min_gain_m`` over T0 (an undisturbed walk, whose DCM
follows the plan's to a few cm, is never retimed). Each footstep is retimed at most once, and only once the
MPC is about to stop moving it (its touchdown within ``freeze_s + min_free_s`` and one MPC period): before
that the MPC's footstep variables answer a push, and early in a swing the LIP criterion, blind to the stance
foot's CoP range and to the MPC's later steps, compares capture steps of 70-80 cm that none of the
candidates reaches (measured: a retime of the step after an outward 0.45 m/s push, 0.5 s before its
touchdown, that made the walk fall a step earlier).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reference import Footstep, Plan, StepLimits
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

if TYPE_CHECKING:
    from controller.walk.loop import Walk
    from robots import RobotState

__all__ = ["DCM_REFERENCES", "StepTiming", "StepTimingConfig", "TimingChoice", "choose_touchdown"]

_LOG = logging.getLogger(__name__)

#: The DCM references of :class:`StepTimingConfig` ``dcm_reference``.
DCM_REFERENCES = ("gait_offset", "plan")

#: Candidates whose costs differ by less than this are equally good [m]; the one nearest the plan's
#: touchdown is taken.
_TIE_M = 0.01


@dataclass(frozen=True)
class StepTimingConfig:
    """Step timing in the walk (``StepAdaptationConfig.timing``; SI units; module docstring).

    Attributes:
        enabled: retime the swing in progress after a push (needs ``WalkConfig.step_adaptation``). On by
            default since session 11 (with the defaults below); off, the walk is bit-identical to
            one without step timing. An undisturbed walk is never retimed (the same walk either way).
        dcm_reference: the DCM offset the capture step keeps at touchdown. "plan": the current plan's DCM
            at T0 less its footstep. After a re-plan that DCM is not a walk's, its CoM offset being a C2
            blend toward the moved feet (measured: 0.48 m behind the stance foot after the MPC stepped
            0.76 m back from a backward 0.6 m/s push, which asked the foot 0.27 m forward of the MPC's
            and lengthened the step). "gait_offset" (default): the commanded gait's, b = xi_ref(T0) -
            f_ref of the same footstep in the plan before any adaptation (in the footstep's yaw frame),
            so f*(T) = xi_m(T) - b (the DCM-offset form of the capture step, Khadiv et al. 2016, with
            tau = e^{omega T}; :func:`gait_offset_xcom`).
        candidates_s: touchdown shifts tried [s], relative to the plan's touchdown (0 is always tried).
            Default (-0.1, 0, 0.1), the later one only as ``later_within_m`` allows. A forward push leaves
            the DCM ahead of a pushed footstep already at the reach limit; landing it earlier (by what
            ``min_remaining_s`` leaves, 25 ms at 20 % of single support) lengthens the double support after
            it, where the CoP may stay at the front sole's toe with no swing: on Talos after a forward 0.6
            m/s push at 20 % of single support the CoM left that double support at 0.59 m/s (DCM 1.045 m)
            instead of 0.73 m/s (1.102 m), and the next footstep at the reach limit landed 10 cm ahead of
            the DCM instead of 8 cm behind it. At issue 12's 32 target cells (README, push protocol,
            session 11): timing off ``zmp`` 12 / 16, ``zmp+mos`` 11; earlier only 14 / 12; the default 15 /
            13, no cell lost.
        min_double_support_s: the double support left after a later touchdown [s].
        min_remaining_s: the swing left before an earlier touchdown [s].
        min_free_s: a candidate lets the MPC move the footstep only if it leaves at least this long before
            the MPC's freeze [s] (a solve or two to see the push and move the foot).
        min_gain_m: retime only when the capture-point cost falls by at least this [m] (above the few cm by
            which an undisturbed walk's DCM differs from the plan's).
        max_extra_foot_speed_mps: a footstep moves from the plan's by at most this times the time left to
            its touchdown [m/s]: what the swing leg can add to its planned path. Measured on Talos: a move of
            37 cm in the 275 ms before the touchdown was followed (README, push protocol), one of 27 cm in
            190 ms after a retime was not (the foot landed 200 ms late and the walk fell).
        min_time_to_touchdown_s: no retime is decided later than this before the planned touchdown [s]
            (0: up to the touchdown; default 0.1). Measured with ``dcm_reference="gait_offset"`` after an
            outward 0.45 m/s push at 20 % of single support: the pushed step, moved 53 cm out, was retimed
            +75 ms 15 ms before its touchdown (the LIP criterion waiting for the DCM to come to a foot
            already too far out), and the walk fell after 5 steps instead of 7 (README, push protocol (a)).
        later_within_m: the later candidates (> 0) are tried only for a footstep still within this distance
            [m] of its place in the commanded plan (the walk's own ``follow_deadband_m``, 0.05 m, is where a
            move counts as a push; default); None: always. A later touchdown frees a footstep the MPC has not
            yet answered a late push with (forward 0.6 m/s at 70 % of single support: lengthened 75 ms, the
            MPC then moved it 26 cm forward); once the MPC has moved it, a later touchdown only argues with
            that placement (``zmp+mos``, forward 0.6 m/s at 20 %: the next footstep, moved, lengthened 75 ms
            and the walk fell after 4.67 s; not lengthened, it completes; README, push protocol, session 11).
    """

    enabled: bool = True
    dcm_reference: str = "gait_offset"
    candidates_s: tuple[float, ...] = (-0.1, 0.0, 0.1)
    min_double_support_s: float = 0.05
    min_remaining_s: float = 0.1
    min_free_s: float = 0.02
    min_gain_m: float = 0.05
    max_extra_foot_speed_mps: float = 1.0
    min_time_to_touchdown_s: float = 0.1
    later_within_m: float | None = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise InvalidParameterError("enabled", self.enabled, "a bool")
        if self.dcm_reference not in DCM_REFERENCES:
            raise InvalidParameterError("dcm_reference", self.dcm_reference, f"one of {DCM_REFERENCES}")
        cands = tuple(float(c) for c in self.candidates_s)
        if not cands or not all(math.isfinite(c) for c in cands):
            raise InvalidParameterError("candidates_s", self.candidates_s,
                                        "a non-empty tuple of finite shifts [s]")
        object.__setattr__(self, "candidates_s", cands)
        check_positive("min_double_support_s", self.min_double_support_s)
        check_positive("min_remaining_s", self.min_remaining_s)
        check_positive("min_free_s", self.min_free_s, allow_zero=True)
        check_positive("min_gain_m", self.min_gain_m, allow_zero=True)
        check_positive("max_extra_foot_speed_mps", self.max_extra_foot_speed_mps)
        check_positive("min_time_to_touchdown_s", self.min_time_to_touchdown_s, allow_zero=True)
        if self.later_within_m is not None:
            check_positive("later_within_m", self.later_within_m, allow_zero=True)

    def earlier_only(self) -> StepTimingConfig:
        """This config without its later candidates (> 0 s)."""
        earlier = tuple(c for c in self.candidates_s if c <= 0.0) or (0.0,)
        return dataclasses.replace(self, candidates_s=earlier)


@dataclass(frozen=True)
class TimingChoice:
    """One evaluation of :func:`choose_touchdown`.

    Attributes:
        t_touchdown_s: the chosen touchdown [s] (the plan's when not retimed).
        candidates_s: (m,) the candidate touchdowns [s]; cost_m: (m,) their costs [m] (module docstring).
        retimed: the chosen touchdown differs from the plan's.
    """

    t_touchdown_s: float
    candidates_s: np.ndarray
    cost_m: np.ndarray
    retimed: bool


def choose_touchdown(config: StepTimingConfig, *, t_s: float, omega_rps: float, xcom_measured_xy: np.ndarray,
                     xcom_plan_xy: np.ndarray, stance_xy: np.ndarray, stance_yaw_rad: float, swing_left: bool,
                     footstep_xy: np.ndarray, t_touchdown_s: float, t_earliest_s: float, t_latest_s: float,
                     freeze_s: float, mpc_period_s: float, max_change_per_solve_m: float,
                     limits: StepLimits) -> TimingChoice:
    """The touchdown of the swing in progress by the capture-point criterion of the module docstring.

    Args:
        t_s: now [s]; omega_rps: LIP frequency [rad/s]; xcom_measured_xy, xcom_plan_xy: (2,) measured and
            planned DCM [m]; stance_xy, stance_yaw_rad: the stance sole centre [m] and yaw [rad];
            swing_left: the swing foot is the left one; footstep_xy: (2,) the plan's footstep [m];
            t_touchdown_s: its planned touchdown T0 [s]; t_earliest_s, t_latest_s: the window a candidate
            is clipped to [s]; freeze_s: the MPC stops moving a footstep this long before its touchdown
            [s]; mpc_period_s [s] and max_change_per_solve_m [m]: the MPC's period and trust region;
            limits: the reach of one step.
    """
    for name, value in (("t_s", t_s), ("omega_rps", omega_rps), ("t_touchdown_s", t_touchdown_s),
                        ("t_earliest_s", t_earliest_s), ("t_latest_s", t_latest_s)):
        check_finite(name, value)
    check_positive("omega_rps", omega_rps)
    check_positive("mpc_period_s", mpc_period_s)
    p = np.asarray(stance_xy, dtype=float)
    f = np.asarray(footstep_xy, dtype=float)
    xi_m, xi_r = np.asarray(xcom_measured_xy, dtype=float), np.asarray(xcom_plan_xy, dtype=float)
    lo, hi = min(t_earliest_s, t_touchdown_s), max(t_latest_s, t_touchdown_s)
    cands = np.unique(np.clip(t_touchdown_s + np.array((0.0, *config.candidates_s)), lo, hi))
    planned = p + (xi_r - p) * math.exp(omega_rps * (t_touchdown_s - t_s))
    c, s = math.cos(stance_yaw_rad), math.sin(stance_yaw_rad)
    rot = np.array([[c, -s], [s, c]])  # stance sole frame -> plan frame
    side = 1.0 if swing_left else -1.0
    cost = np.empty(len(cands))
    for k, t_td in enumerate(cands):
        wanted = f + p + (xi_m - p) * math.exp(omega_rps * (t_td - t_s)) - planned
        solves = math.floor((t_td - t_s - freeze_s - config.min_free_s) / mpc_period_s + 1e-9)
        if solves < 0:
            land = f
        else:
            reach = min(max_change_per_solve_m * (solves + 1), config.max_extra_foot_speed_mps * (t_td - t_s))
            land = np.clip(wanted, f - reach, f + reach)
            d = rot.T @ (land - p)
            d[0] = np.clip(d[0], -limits.max_backward_m, limits.max_forward_m)
            d[1] = side * np.clip(side * d[1], limits.min_width_m, limits.max_width_m)
            land = p + rot @ d
        cost[k] = float(np.linalg.norm(wanted - land))
    i0 = int(np.argmin(np.abs(cands - t_touchdown_s)))
    near = np.flatnonzero(cost <= cost.min() + _TIE_M)
    best = int(near[np.argmin(np.abs(cands[near] - t_touchdown_s))])
    if cost[i0] - cost[best] < config.min_gain_m:
        best = i0
    return TimingChoice(t_touchdown_s=float(cands[best]), candidates_s=cands, cost_m=cost,
                        retimed=best != i0)


class StepTiming:
    """Step timing in a walk: at each MPC period, :meth:`touchdowns` proposes a new touchdown for the
    footstep in swing (:func:`choose_touchdown`), at most once per footstep (a proposal whose re-plan the
    walk refuses is not retried; ``retimed`` holds every proposal made).

    Args:
        config: the tuning. limits: the reach of one step; freeze_s: the MPC's (and the walk's) freeze
            before a touchdown [s]; max_change_per_solve_m: the MPC's trust region [m].
    """

    def __init__(self, config: StepTimingConfig, limits: StepLimits, *, freeze_s: float,
                 max_change_per_solve_m: float) -> None:
        if not isinstance(config, StepTimingConfig):
            raise InvalidParameterError("config", config, "a StepTimingConfig")
        check_positive("freeze_s", freeze_s)
        check_positive("max_change_per_solve_m", max_change_per_solve_m)
        self.config = config
        self.limits = limits
        self.freeze_s = float(freeze_s)
        self.max_change_per_solve_m = float(max_change_per_solve_m)
        self.retimed: dict[int, TimingChoice] = {}

    def touchdowns(self, walk: Walk, t_s: float, the_plan: Plan, state: RobotState,
                   commanded: Plan | None = None) -> Mapping[int, float]:
        """{footstep index: new touchdown [s]} for the footstep in swing at t_s [s], or {}; ``commanded``:
        the plan before any adaptation, whose DCM offsets ``dcm_reference="gait_offset"`` keeps (default:
        the walk's first plan)."""
        steps = the_plan.footsteps
        swing = [i for i, fs in enumerate(steps) if fs.t_liftoff_s <= t_s < fs.t_touchdown_s]
        if not swing or swing[0] in self.retimed or swing[0] + 1 >= len(steps):
            return {}
        i = swing[0]
        fs = steps[i]
        cfg = self.config
        period = walk.parts.config.mpc_period_s
        if fs.t_touchdown_s - t_s > self.freeze_s + cfg.min_free_s + period:
            return {}  # the MPC still moves this footstep: its position, not its timing, answers a push
        if fs.t_touchdown_s - t_s < cfg.min_time_to_touchdown_s:
            return {}  # the foot is landing: too late to hold it in the air (or bring it down) for the LIP
        stance = steps[i - 1] if i > 0 else next(s for s in the_plan.initial_stance if s.side != fs.side)
        sample = the_plan.sample(np.array([t_s]))
        omega = float(sample.omega0_rps[0])
        com, com_vel = walk.measured_com(state)
        xcom_plan = sample.xcom_w[0]
        gait = commanded if commanded is not None else walk.parts.plan  # the plan before any adaptation
        ref_steps = gait.footsteps
        if cfg.later_within_m is not None and (
                i >= len(ref_steps)
                or np.linalg.norm(fs.position_w[:2] - ref_steps[i].position_w[:2]) > cfg.later_within_m):
            # the MPC has answered the push with this footstep: a later touchdown would only argue with it
            cfg = cfg.earlier_only()
        if cfg.dcm_reference == "gait_offset":
            xcom_plan = gait_offset_xcom(gait, i, fs,
                                         stance.position_w[:2], omega, t_s, n_steps=len(steps))
        choice = choose_touchdown(
            cfg, t_s=t_s, omega_rps=omega, xcom_measured_xy=com[:2] + com_vel[:2] / omega,
            xcom_plan_xy=xcom_plan, stance_xy=stance.position_w[:2], stance_yaw_rad=stance.yaw_rad,
            swing_left=fs.side == "left", footstep_xy=fs.position_w[:2], t_touchdown_s=fs.t_touchdown_s,
            t_earliest_s=max(t_s + cfg.min_remaining_s, fs.t_liftoff_s + cfg.min_remaining_s),
            t_latest_s=steps[i + 1].t_liftoff_s - cfg.min_double_support_s, freeze_s=self.freeze_s,
            mpc_period_s=period, max_change_per_solve_m=self.max_change_per_solve_m,
            limits=self.limits)
        if not choice.retimed:
            return {}
        self.retimed[i] = choice
        _LOG.info("step timing at t = %.3f s: footstep %d touchdown %.3f -> %.3f s (costs %s m at %s s)",
                  t_s, i,
                  fs.t_touchdown_s, choice.t_touchdown_s, np.round(choice.cost_m, 3),
                  np.round(choice.candidates_s, 3))
        return {i: choice.t_touchdown_s}


def gait_offset_xcom(commanded: Plan, i: int, footstep: Footstep, stance_xy: np.ndarray, omega_rps: float,
                     t_s: float, *, n_steps: int) -> np.ndarray:
    """The DCM at t_s [s] (2,) [m] that reaches, by the LIP about the stance sole centre (module
    docstring), ``footstep`` plus the commanded gait's DCM offset at its touchdown T0: xi_r = p + (f + b -
    p) e^{-omega (T0 - t)}, b = R(yaw) R(yaw_c)^T (xi_c(T0_c) - f_c) of footstep ``i`` of ``commanded`` (the
    plan before adaptation; in a walk of ``n_steps`` lengthened by recovery steps, a footstep from the
    commanded closing stance on takes the last walking footstep of its side there). With it
    :func:`choose_touchdown`'s capture step is f*(T) = xi_m(T) - b, independent of where a re-plan's CoM
    reference is."""
    steps = commanded.footsteps
    n = len(steps)
    j = i
    if n_steps > n and j >= n - 2:  # recovery steps: the same side's last footstep before the closing stance
        j = n - 3 - ((n - 3 - i) % 2)
    ref = steps[max(j, 0)]
    b_w = commanded.sample(np.array([ref.t_touchdown_s])).xcom_w[0] - ref.position_w[:2]
    turn = footstep.yaw_rad - ref.yaw_rad
    c, s = math.cos(turn), math.sin(turn)
    b = np.array([c * b_w[0] - s * b_w[1], s * b_w[0] + c * b_w[1]])
    p = np.asarray(stance_xy, dtype=float)
    return p + (footstep.position_w[:2] + b - p) * math.exp(-omega_rps * (footstep.t_touchdown_s - t_s))
