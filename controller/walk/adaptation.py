"""Step adaptation in the walk: adapted footsteps -> a re-planned walk and a retargeted swing.

Between MPC periods the walk may be given new positions for footsteps that have not touched down (by a
step-adjusting MPC, or a test). :class:`StepAdapter` turns them into

- a new plan (:func:`reference.replan_steps`): the moved footsteps, the rest of the walk re-planned toward
  the original goal, contact phases, supports, the eq. (9) CoP pairs and the CoM reference following them
  (the MPC's reference and the WBC's contact schedule and ramps from the same tick on);
- for a footstep in swing, the rest of its swing (:func:`reference.retarget_swing`) from the foot's current
  reference state, C2 at the switch, at rest at touchdown, with the plan's clearance; the WBC tracks it
  until touchdown instead of the plan's swing (which would jump);
- after a large recovery step (``StepAdaptationConfig.max_recovery_steps``, off by default), a longer walk:
  steps appended (:func:`reference.replan.extend_walk`) so that the return to the goal changes no stance by
  more than ``max_return_per_step_m`` per step and the final stop is taken from a nominal stance at the
  commanded goal, its closing stance frozen in the MPC (:meth:`StepAdapter.frozen`).

:class:`StepAdaptationHook` does it at every MPC period of a :class:`controller.walk.Walk`, before the
solve (so with the previous period's MPC solution): the walk then samples the new plan from that tick on,
:func:`with_swings` putting each retargeted swing over its window. A re-plan that fails the plan's checks
(soles overlapping, legs too short; a CoM falling faster than g only with
``StepAdaptationConfig.refuse_falling_com``) is rejected: the current plan is kept, the rejection counted, and
the footsteps it would have moved are frozen where the plan has them until they land
(:meth:`StepAdapter.frozen`): the MPC's reference marks them ``FootstepReference.frozen``, so the MPC no
longer plans its ZMPs and BoS on positions the walk will not take (either both adapt, or neither).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from controller.walk.timing import StepTiming, StepTimingConfig
from reference import Plan, PlanSample, replan_steps
from reference.com_offset import warm_up as warm_up_com_offset
from reference.errors import InvalidParameterError, SaddlewalkError
from reference.planner import side_of_step
from reference.replan import (
    extend_walk,
    remaining_step_displacements,
    return_displacements,
    return_per_step_m,
)
from reference.swing_retarget import MIN_RETARGET_DURATION_S, RetargetedSwing, SwingState, retarget_swing
from reference.validation import check_positive

if TYPE_CHECKING:
    from controller.mpc import MpcReference, MpcSolution
    from controller.walk.loop import Walk
    from robots import RobotState

__all__ = ["Adaptation", "StepAdaptationConfig", "StepAdaptationHook", "StepAdapter", "StepTargets",
           "mpc_step_targets", "with_swings"]

_LOG = logging.getLogger(__name__)

#: A source of adapted footsteps: (time [s], current plan, the last MPC solution or None) -> {footstep
#: index: new (x, y) [m] in the plan frame, whose x, y are the world's}.
StepTargets = Callable[[float, Plan, "MpcSolution | None"], Mapping[int, np.ndarray]]

#: Displacements closer than this are the same (round-off of the same sums in another order) [m].
_SAME_M = 1e-9

_FOOT_FIELDS = ("pos_w", "vel_w", "acc_w", "yaw_rad", "yaw_rate_rps", "yaw_acc_rps2")


@dataclass(frozen=True)
class StepAdaptationConfig:
    """When an adapted footstep is applied (SI units).

    Attributes:
        min_change_m: a footstep is re-planned only when it moves by more than this from the current plan
            [m] (smaller changes are the MPC's numerical noise; each re-plan costs a plan build).
        min_time_to_touchdown_s: no footstep in swing is moved later than this before its touchdown [s]
            (the retargeted swing would need accelerations no leg gives; at least
            :data:`reference.swing_retarget.MIN_RETARGET_DURATION_S`).
        max_lead_s: footsteps are moved from this long before their lift-off on [s]; 0: only once in
            the air. The step-adjusting MPC keeps later footsteps as its own variables, relative to the
            plan's, so moving them in the plan earlier changes nothing but the cost of a re-plan
            (a plan build, the tick references and the MPC's tables: about 25 ms on the development
            machine) every MPC period.
        follow_deadband_m: the CoM reference and the nominal footsteps (the MPC's footstep targets, see
            :meth:`StepAdapter.nominal_xy_w`) follow a footstep moved from its nominal position only by
            the part of the move beyond this [m]. Within it, a step-adjusting MPC's proposals (a few cm
            from step to step, undisturbed) would drag its own CoM reference and targets, and so its next
            proposals, along (measured: footsteps up to 20 cm off on Talos at 0.4 m/s); beyond it (a
            push), the rest of the walk is re-planned from the new stance.
        closing_deadband_m: the closing stance (the last two footsteps, where the walk stops) is moved
            only when asked to move further than this from its nominal position [m], so that an
            undisturbed walk stops where it was commanded (the MPC's proposals there differ from the plan
            by 2-4 cm without a push); a real recovery step is taken in full.
        refuse_falling_com: refuse a re-plan whose eq. (3) CoM heights would need z_ddot <= -g. Off by
            default: a recovery step 30 cm outward after a 0.45 m/s push widens the stance so much that
            the eq. (3) pendula, blended over the 0.125 s double support, ask -11 to -12 m/s^2 at its
            touchdown; refusing kept the plan the push had made impossible (the walk fell), while the
            MPC's LIP takes such a fall as a CoM carried by 10 % of its weight
            (``controller.mpc.from_plan.MIN_SUPPORTED_WEIGHT_SHARE``) and the whole-body QP tracks the
            height as its unilateral contacts allow.
        timing: step timing (:mod:`controller.walk.timing`): the touchdown of the swing in progress moved
            after a push (on by default since session 11, earlier touchdowns only; README, push protocol).
        max_recovery_steps: at most this many footsteps are added to the walk after large recovery steps
            (0: none, the walk keeps its planned number of steps). When a footstep lands so far from the
            footstep the walk aimed for that returning to the goal in the steps left would move the later
            footsteps by more than ``max_return_per_step_m`` per step, steps are added (stepping toward
            the goal, :func:`reference.replan.extend_walk`) so that the final stop is taken from a
            nominal stance at the commanded goal, rather than from a stance widened or lengthened by the
            return (issue 12, failure (b) of the README's push section).
            Default 4 (0 before session 10): alone, at issue 12's targets (README, push section) it met
            the outward one with ``zmp`` (ss20 fell 7/7 -> completed 11/11, outward walks 25 cm -> 4 mm
            from the goal) but lost the outward ss45 walk with ``zmp+mos`` (completed 7/7 -> fell 11/11);
            with ``recovery_in_place`` (both the defaults since session 10) both sets survive more cells
            (``zmp`` 11 -> 12 / 16, ``zmp+mos`` 10 -> 12; README, push protocol, "Defaults"). An
            undisturbed walk adds no step, so it is the same walk either way.
        max_return_per_step_m: the largest move toward the goal per step, from one footstep to the next
            of the re-planned walk, before recovery steps are added [m] (> 0).
        recovery_in_place: the recovery steps' eq. (5) walk steps in place at the goal
            (:func:`reference.replan.extend_walk` ``in_place``): the lengthened walk's CoM reference comes
            to rest at the goal with its added steps, instead of following the longer request on and
            being pulled back by the CoM offset (README, push section, failure (b)). On by default.
        travel_clearance_m: a retargeted swing's extra height for the horizontal distance it still has
            to travel [m] (:func:`reference.retarget_swing` ``travel_clearance_m``: h (1 - exp(-|d|^2 /
            s^2)), s = ``travel_scale_m``); 0: none, the retargeted swing keeps only the plan's clearance
            profile, which is below 1.3 cm over the last 20 % of the swing. Default 0.02 (session 11):
            with it the late outward push (ss70) lands its pushed step instead of sweeping the floor, and
            undisturbed walks keep their numbers (README, push protocol).
        travel_scale_m: its distance scale s [m] (> 0).
    """

    min_change_m: float = 0.005
    min_time_to_touchdown_s: float = 0.08
    max_lead_s: float = 0.0
    follow_deadband_m: float = 0.05
    closing_deadband_m: float = 0.05
    refuse_falling_com: bool = False
    timing: StepTimingConfig = field(default_factory=StepTimingConfig)
    max_recovery_steps: int = 4
    max_return_per_step_m: float = 0.1
    recovery_in_place: bool = True
    travel_clearance_m: float = 0.02
    travel_scale_m: float = 0.1

    def __post_init__(self) -> None:
        if (isinstance(self.max_recovery_steps, bool) or not isinstance(self.max_recovery_steps, int)
                or self.max_recovery_steps < 0):
            raise InvalidParameterError("max_recovery_steps", self.max_recovery_steps, "an int >= 0")
        check_positive("max_return_per_step_m", self.max_return_per_step_m)
        check_positive("min_change_m", self.min_change_m, allow_zero=True)
        check_positive("min_time_to_touchdown_s", self.min_time_to_touchdown_s)
        check_positive("max_lead_s", self.max_lead_s, allow_zero=True)
        check_positive("travel_clearance_m", self.travel_clearance_m, allow_zero=True)
        check_positive("travel_scale_m", self.travel_scale_m)
        check_positive("follow_deadband_m", self.follow_deadband_m, allow_zero=True)
        check_positive("closing_deadband_m", self.closing_deadband_m, allow_zero=True)
        if not isinstance(self.timing, StepTimingConfig):
            raise InvalidParameterError("timing", self.timing, "a StepTimingConfig")
        if self.min_time_to_touchdown_s < MIN_RETARGET_DURATION_S:
            raise InvalidParameterError("min_time_to_touchdown_s", self.min_time_to_touchdown_s,
                                        f">= {MIN_RETARGET_DURATION_S} s")


@dataclass(frozen=True, eq=False)
class Adaptation:
    """One applied adaptation.

    Attributes:
        t_s: when it was applied [s]. plan: the re-planned walk. moved: indices (into ``plan.footsteps``)
        of the footsteps that were given; positions_xy_w: their new positions (K, 2) [m], plan frame.
        swing: the retargeted swing of a moved or retimed footstep in the air at t_s (plan frame), or
        None; swing_side: its side ("left"/"right"), or None. retimed: (index, new touchdown [s]) of the
        footsteps step timing moved in time (:mod:`controller.walk.timing`).
    """

    t_s: float
    plan: Plan
    moved: tuple[int, ...]
    positions_xy_w: np.ndarray
    swing: RetargetedSwing | None
    swing_side: str | None
    retimed: tuple[tuple[int, float], ...] = ()


class StepAdapter:
    """Holds the walk's current plan and the swings retargeted in it (see the module docstring)."""

    def __init__(self, the_plan: Plan, config: StepAdaptationConfig | None = None) -> None:
        self.commanded_plan = the_plan
        self.plan = the_plan
        self.config = config or StepAdaptationConfig()
        self.n_rejected = 0
        self.history: list[Adaptation] = []
        self._swings: dict[str, RetargetedSwing] = {}
        self._warned: set[int] = set()
        self._commanded_xy_w = np.array([fs.position_w[:2] for fs in the_plan.footsteps])
        self._nominal_xy_w = self._commanded_xy_w.copy()
        self._com_follows = np.zeros_like(self._commanded_xy_w)
        self._n_landed = 0
        self._frozen: set[int] = set()
        #: the footsteps of the walk to the commanded goal (the commanded plan's, then, for recovery steps,
        #: the closing stance's footprint of their side); _commanded_xy_w is the eq. (5) walk's
        self._goal_xy_w = self._commanded_xy_w.copy()
        self.n_recovery_steps = 0
        warm_up_com_offset()  # its re-plans' CoM offset kernel, not in the walk's first re-plan

    def frozen(self, t_s: float) -> set[int]:
        """Indices of the footsteps whose re-plan was refused and that have not landed by t_s [s]: the walk
        keeps them where the plan has them, so the MPC must too. After recovery steps
        (``max_recovery_steps``) the closing stance is among them: the lengthened walk exists to stop from
        a nominal stance at the goal (the MPC otherwise moved the last footstep of the 11-step walk after
        an outward 0.45 m/s push 53 cm out, and the robot stopped 25 cm beside the goal)."""
        steps = self.plan.footsteps
        self._frozen = {i for i in self._frozen if steps[i].t_touchdown_s > t_s}
        if self.n_recovery_steps:  # a lengthened walk stops at the goal: its closing stance is not moved
            self._frozen |= {i for i in (len(steps) - 2, len(steps) - 1) if steps[i].t_touchdown_s > t_s}
        return set(self._frozen)

    def nominal_xy_w(self, t_s: float) -> np.ndarray:
        """The footsteps the walk aims for at t_s [s], (n_steps, 2) [m], plan frame: the original plan's,
        re-planned at each touchdown of a moved footstep from where it landed toward the original goal
        (:func:`reference.replan.remaining_step_displacements`), by the part of its move beyond
        ``follow_deadband_m``. The step-adjusting MPC's footstep cost is anchored to these: to the executed
        plan, which holds the MPC's own last proposals, it would drift, and so it would if every landing
        re-planned the nominal (a biased MPC's few cm per step would add up to the closing stance)."""
        # the plan may get longer inside the loop (recovery steps)
        while (self._n_landed < len(self.plan.footsteps)
               and self.plan.footsteps[self._n_landed].t_touchdown_s <= t_s):
            i = self._n_landed
            steps = self.plan.footsteps
            beyond = self._beyond_band(steps[i].position_w[:2] - self._nominal_xy_w[i])
            if np.any(beyond != 0.0):
                self._nominal_xy_w += remaining_step_displacements(len(steps), {i: beyond})
                self._add_recovery_steps(i, float(t_s))
            self._n_landed += 1
        return self._nominal_xy_w.copy()

    def recovery_steps_needed(self, i: int) -> int:
        """How many footsteps to add after footstep ``i`` landed: the fewest with which its displacement
        from the walk to the goal, brought back by :func:`reference.replan.return_displacements`, changes
        the stance by at most ``max_return_per_step_m`` per step (0 when the plan's steps left do it),
        within what is left of ``max_recovery_steps`` (all of it when even that is not enough)."""
        cfg = self.config
        steps = self.plan.footsteps
        left = cfg.max_recovery_steps - self.n_recovery_steps
        if left <= 0 or i >= len(steps) - 2:
            return 0
        away = steps[i].position_w[:2] - self._goal_xy_w[i]  # where it landed (the dead band included)
        sides, n = tuple(fs.side for fs in steps), len(steps)
        for k in range(left + 1):  # footsteps n + 1 .. n + k on the planner's alternation
            longer = sides + tuple(side_of_step(self.plan.request, j) for j in range(n + 1, n + k + 1))
            if return_per_step_m(longer, i, away, steps[i].yaw_rad) <= cfg.max_return_per_step_m:
                return k
        return left

    def _add_recovery_steps(self, i: int, t_s: float) -> None:
        """Lengthen the walk after footstep ``i`` landed (:meth:`recovery_steps_needed`): the plan with the
        added footsteps (:func:`reference.replan.extend_walk`), the footsteps after ``i`` not yet lifted
        off re-planned on the walk to the goal, footstep ``i``'s displacement brought back by
        :func:`reference.replan.return_displacements` over the longer walk, and the CoM reference following
        them. A lengthening that fails the plan's checks (or comes after the eq. (5) reference began to
        stop) is not made (logged)."""
        k = self.recovery_steps_needed(i)
        if k == 0:
            return
        try:
            ext = extend_walk(self.plan, k, t_s=t_s, in_place=self.config.recovery_in_place)
            n = len(ext.plan.footsteps)
            goal = np.vstack([self._goal_xy_w, np.zeros((k, 2))])
            for j in range(n - k, n):
                goal[j] = goal[j - 2]  # the closing stance's footprint of footstep j's side
            nominal = np.vstack([self._nominal_xy_w, np.zeros((k, 2))])
            back = return_displacements(tuple(fs.side for fs in ext.plan.footsteps), i,
                                        ext.plan.footsteps[i].position_w[:2] - self._goal_xy_w[i],
                                        ext.plan.footsteps[i].yaw_rad,
                                        # the shorter walk's closing stance, or the next footstep
                                        # when footstep i is that stance (a second lengthening)
                                        along_close=max(len(self.commanded_plan.footsteps) - 2, i + 1))
            nominal[i + 1:] = goal[i + 1:] + back[i + 1:]
            first = next(j for j in range(i + 1, n) if ext.plan.footsteps[j].t_liftoff_s > t_s)
            run = {j: nominal[j] for j in range(first, n)}
            placed = np.array([run[j] if j in run else fs.position_w[:2]
                               for j, fs in enumerate(ext.plan.footsteps)])
            follows = nominal - ext.nominal_xy_w
            new = replan_steps(ext.plan, run, t_s=t_s, com_displacements_xy=follows,
                               require_feasible_com=self.config.refuse_falling_com,
                               height_displacements_xy=placed - ext.nominal_xy_w)
        except SaddlewalkError as err:
            _LOG.warning("recovery steps after footstep %d at t = %.3f s not added: %s", i, t_s, err)
            return
        _LOG.info("%d recovery steps added after footstep %d at t = %.3f s", k, i, t_s)
        self.plan = new
        self.n_recovery_steps += k
        self._goal_xy_w, self._nominal_xy_w, self._commanded_xy_w = goal, nominal, ext.nominal_xy_w.copy()
        self._com_follows = follows
        self.history.append(Adaptation(t_s=t_s, plan=new, moved=tuple(run), swing=None, swing_side=None,
                                       positions_xy_w=np.array(list(run.values()))))

    def _beyond_band(self, move_xy: np.ndarray) -> np.ndarray:
        """The part of a footstep's move (2,) [m] beyond ``follow_deadband_m`` (same direction)."""
        norm = float(np.linalg.norm(move_xy))
        band = self.config.follow_deadband_m
        return move_xy * (1.0 - band / norm) if norm > band else np.zeros(2)

    def foot_state(self, side: str, t_s: float) -> SwingState:
        """The reference state of one foot at t_s [s] (plan frame): a retargeted swing over its window,
        the plan elsewhere."""
        swing = self._swings.get(side)
        if swing is not None and swing.t_switch_s <= t_s <= swing.t_touchdown_s:
            pos, vel, acc, yaw, yaw_rate, yaw_acc = swing.sample(t_s)
        else:
            pos, vel, acc, yaw, yaw_rate, yaw_acc = self.plan.sample_foot(side, t_s)
        return SwingState(pos[0], vel[0], acc[0], float(yaw[0]), float(yaw_rate[0]), float(yaw_acc[0]))

    def swings(self, t_s: float) -> list[tuple[str, RetargetedSwing]]:
        """The retargeted swings (side, swing) whose touchdown is not before t_s [s]."""
        return [(side, sw) for side, sw in self._swings.items() if sw.t_touchdown_s >= t_s]

    def _com_displacements(self, t_s: float, run: Mapping[int, np.ndarray]) -> np.ndarray:
        """Footstep displacements from the commanded plan (n_steps, 2) [m] that the CoM reference follows:
        the nominal footsteps', plus the part beyond ``follow_deadband_m`` of the next footstep's move
        from its nominal position (``run``'s, or the plan's), spread to the later footsteps as a move is
        (:func:`reference.replan.remaining_step_displacements`): the same as the nominal footsteps will
        be once it lands there."""
        nominal = self.nominal_xy_w(t_s)
        follows = nominal - self._commanded_xy_w
        i = self._n_landed  # the next footstep to land
        if i >= len(nominal):
            return follows
        beyond = self._beyond_band(np.asarray(run.get(i, self.plan.footsteps[i].position_w[:2]), dtype=float)
                                   - nominal[i])
        if not (beyond != 0.0).any():
            return follows
        return follows + remaining_step_displacements(len(nominal), {i: beyond})

    def _admissible(self, t_s: float, targets_xy_w: Mapping[int, np.ndarray]) -> dict[int, np.ndarray]:
        """The targets that may be applied now: footsteps lifting off within ``max_lead_s``, not down, not
        frozen by a refused re-plan, not too close to touchdown (the closing stance at its nominal place
        unless asked beyond ``closing_deadband_m``), moved by more than ``min_change_m``; the longest
        consecutive run from the first of them."""
        cfg = self.config
        n = len(self.plan.footsteps)
        nominal = self.nominal_xy_w(t_s)
        frozen = self.frozen(t_s)
        keep: dict[int, np.ndarray] = {}
        for i in sorted(targets_xy_w):
            if not 0 <= i < n or i in frozen:
                continue
            fs = self.plan.footsteps[i]
            xy = np.asarray(targets_xy_w[i], dtype=float).reshape(2)
            if (fs.t_touchdown_s - t_s < cfg.min_time_to_touchdown_s or fs.t_liftoff_s > t_s + cfg.max_lead_s
                    or not np.isfinite(xy).all()):
                continue
            if i >= n - 2 and np.linalg.norm(xy - nominal[i]) <= cfg.closing_deadband_m:
                xy = nominal[i]  # the closing stance stays where commanded
            keep[i] = xy
        if not keep:
            return {}
        first = min(keep)
        run = {}
        for i in range(first, first + len(keep)):
            if i not in keep:
                break
            run[i] = keep[i]
        moved = any(np.linalg.norm(xy - self.plan.footsteps[i].position_w[:2]) > cfg.min_change_m
                    for i, xy in run.items())
        return run if moved else {}

    def update(self, t_s: float, targets_xy_w: Mapping[int, np.ndarray],
               touchdowns_s: Mapping[int, float] | None = None) -> Adaptation | None:
        """Apply new footstep positions (index into the plan's footsteps -> (x, y) [m], plan frame) and
        new touchdown times (index -> t [s], step timing; :func:`reference.replan_steps` ``touchdowns_s``)
        at t_s [s]; returns the :class:`Adaptation`, or None when nothing was applied (no admissible
        change, or a re-plan that failed the plan's checks: counted in ``n_rejected``).

        The CoM reference of the re-planned walk follows :meth:`nominal_xy_w` and the part of the next
        footstep's move beyond ``follow_deadband_m`` (a re-plan is made, even without a new footstep, when
        that changes); following every proposal would feed a step-adjusting MPC's proposals back into its
        own CoM reference."""
        run = self._admissible(float(t_s), targets_xy_w)
        com_follows = self._com_displacements(float(t_s), run)
        touchdowns = dict(touchdowns_s or {})
        # |difference| <= _SAME_M everywhere (np.allclose with rtol = 0 for these finite displacements,
        # without its generality: this runs every MPC period)
        if not run and not touchdowns and (np.abs(com_follows - self._com_follows) <= _SAME_M).all():
            return None
        try:
            new = replan_steps(self.plan, run, t_s=float(t_s), com_displacements_xy=com_follows,
                               require_feasible_com=self.config.refuse_falling_com,
                               touchdowns_s=touchdowns or None)
        except SaddlewalkError as err:
            self.n_rejected += 1
            self._frozen.update(run)
            first = min(run) if run else -1
            level = logging.DEBUG if first in self._warned else logging.WARNING  # once per footstep
            self._warned.add(first)
            _LOG.log(level, "step adaptation at t = %.3f s rejected (kept the plan): %s", t_s, err)
            return None
        swing, swing_side = None, None
        for i in sorted(set(run) | set(touchdowns)):
            fs = new.footsteps[i]
            if fs.t_liftoff_s <= t_s < fs.t_touchdown_s:
                swing_side = fs.side
                swing = retarget_swing(
                    self.foot_state(fs.side, float(t_s)), t_switch_s=float(t_s), t_liftoff_s=fs.t_liftoff_s,
                    t_touchdown_s=fs.t_touchdown_s, target_w=fs.position_w, target_yaw_rad=fs.yaw_rad,
                    swing_height_m=new.request.swing_height_m,
                    travel_clearance_m=self.config.travel_clearance_m,
                    travel_scale_m=self.config.travel_scale_m,
                )
                self._swings[fs.side] = swing
        self.plan = new
        self._com_follows = com_follows
        adaptation = Adaptation(t_s=float(t_s), plan=new, moved=tuple(run), swing=swing,
                                swing_side=swing_side, positions_xy_w=np.array(list(run.values())),
                                retimed=tuple(sorted(touchdowns.items())))
        self.history.append(adaptation)
        return adaptation


def with_swings(sample: PlanSample, swings: Sequence[tuple[str, RetargetedSwing]]) -> PlanSample:
    """``sample`` with each (side, retargeted swing) over its window: that foot's position, velocity,
    acceleration, yaw and rates replaced (new arrays; ``sample`` is unchanged)."""
    if not swings:
        return sample
    t = sample.t_s
    columns = {}
    for side, swing in swings:
        window = (t >= swing.t_switch_s) & (t <= swing.t_touchdown_s)
        if not window.any():
            continue
        values = swing.sample(t[window])
        for name, value in zip(_FOOT_FIELDS, values, strict=True):
            key = f"{side}_foot_{name}"
            column = columns.setdefault(key, getattr(sample, key).copy())
            column[window] = value
    return replace(sample, **columns) if columns else sample


def mpc_step_targets(_t_s: float, _plan: Plan, sol: MpcSolution | None) -> dict[int, np.ndarray]:
    """The step-adjusting MPC's footsteps (``sol.footsteps_xy_w`` by ``sol.footstep_indices``; world x, y
    = plan x, y); none before the first solve or after a solver fallback."""
    if sol is None or sol.fallback:
        return {}
    return dict(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))


class StepAdaptationHook:
    """Step adaptation in a :class:`controller.walk.Walk`. As its MPC-period hook
    (:class:`controller.walk.MpcPeriodHook`): asks ``source`` for footsteps (time [s], current plan, the
    last MPC solution or None) and, when the adapter applies them, has the walk follow the re-planned walk
    and the retargeted swings from this tick on. As its MPC-reference hook (:meth:`anchor_footsteps`):
    anchors the MPC's footstep cost to the walk's nominal footsteps. With ``timing``
    (:class:`controller.walk.timing.StepTiming`), the touchdown of the swing in progress may move too."""

    def __init__(self, adapter: StepAdapter, source: StepTargets, timing: StepTiming | None = None) -> None:
        self.adapter = adapter
        self.source = source
        self.timing = timing

    def __call__(self, walk: Walk, tick: int, state: RobotState) -> None:
        t_s = tick * walk.dt_s
        targets = self.source(t_s, self.adapter.plan, walk.solution)
        touchdowns = (self.timing.touchdowns(walk, t_s, self.adapter.plan, state, self.adapter.commanded_plan)
                      if self.timing else {})
        applied = bool(targets or touchdowns) and self.adapter.update(t_s, targets, touchdowns) is not None
        # recovery steps lengthen the plan when a landing is noticed, with or without an update
        if applied or (self.adapter.n_recovery_steps and self.adapter.plan is not walk.plan):
            walk.replace_plan(self.adapter.plan, self.adapter.swings(t_s))

    def anchor_footsteps(self, walk: Walk, tick: int, ref: MpcReference) -> MpcReference:
        """The walk's MPC-reference hook: the footstep cost targets of ``ref`` set to the adapter's
        :meth:`StepAdapter.nominal_xy_w`, and the footsteps the walk will not move
        (:meth:`StepAdapter.frozen`) frozen (a reference without footsteps is returned as it is)."""
        if ref.footsteps is None:
            return ref
        t_s = tick * walk.dt_s
        nominal = self.adapter.nominal_xy_w(t_s)
        indices = list(ref.footsteps.indices)
        target = nominal[indices] if indices else ref.footsteps.target_xy_w
        frozen = self.adapter.frozen(t_s)
        pinned = np.array([i in frozen for i in indices], dtype=np.bool_)
        return ref.with_footsteps(ref.footsteps.with_targets(target, pinned))
