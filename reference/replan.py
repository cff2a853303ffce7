"""Re-planning the rest of a walk after adapted footsteps: :func:`replan_steps`.

When footsteps ``k..m`` move by delta_k..delta_m (a step-adjusting controller's decision), the rest of the
walk is planned again from the new stance toward the original goal, with the plan's timeline unchanged
(except the touchdowns given in ``touchdowns_s``, step timing: each moves inside its step, the double
support after it absorbing the change):

- the later footsteps i > m move by delta_m w_i, w_i = (n_close - i) / (n_close - m) falling linearly
  to 0 at the closing stance (the last two footsteps, indices n-2 and n-1, 0-based), so the walk still
  ends standing where it was commanded; if the closing stance itself moved, the last footstep closes the
  stance beside it (the only case that changes the goal, with the next one);
- a later footstep that the fade would bring sideways closer than 1 cm to the sole before it (a large
  lateral recovery step: the fade narrows every other stance) is moved out to that gap
  (:data:`MIN_STANCE_CLEARANCE_M`; this can move the closing stance sideways);
- the horizontal CoM reference moves with the feet: eq. (5) plus an offset (:class:`reference.com_offset.
  ComOffset`) that reaches, at the middle of each later double support, the mean displacement of the two
  feet in contact, C2 from its state at the re-plan time ``t_s`` (so the MPC's reference does not jump);
- the contact phases, ZMP reference, support polygons, eq. (9) CoP pairs and eq. (3) heights are those of
  the new footsteps (:func:`reference.planner.assemble_plan`, with :func:`reference.plan`'s checks);
- the eq. (3) heights are those of the CoM moved with the feet (the same knots, reaching the feet's mean
  displacement; :attr:`reference.Plan.height_offset`), even where the CoM reference follows only part of
  the move (``com_displacements_xy``): the height is a property of the steps, not of where the reference
  lags inside them. Evaluated at a CoM left behind, the pendulum of a footstep moved 6 cm forward is 1-2
  cm lower than the trailing one at touchdown, and the 0.1 s double-support blend of the two pendula at
  0.6 m/s turns that into z_ddot = -15 m/s^2 < -g (every re-plan of an undisturbed 0.6 m/s Talos walk
  was refused so); of the CoM moved with the feet it is -3.9 m/s^2 (the plan's own: -3.5). C2 at ``t_s``
  (the height offset starts from the previous one's state; in single support only the stance pendulum,
  which does not move, counts).

The swing in progress at ``t_s`` is the plan's swing toward the new touchdown from lift-off, which jumps at
``t_s``: the walk tracks :func:`reference.swing_retarget.retarget_swing` for it instead. The eq. (7) swing
progress of later steps is evaluated, as in :func:`reference.plan`, with the eq. (5) CoM without offset
(normalised, it still goes from lift-off to the new touchdown).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from reference.com_offset import ComOffset
from reference.com_trajectory import ComTrajectory
from reference.errors import InvalidParameterError
from reference.gait_plan import Plan
from reference.planner import assemble_plan, footstep_pose_on_path, plan, side_of_step
from reference.validation import check_finite

__all__ = ["MIN_OFFSET_PIECE_SHARE", "MIN_STANCE_CLEARANCE_M", "ExtendedWalk", "extend_walk",
           "remaining_step_displacements", "replan_steps", "return_displacements", "return_per_step_m"]

#: Shortest CoM-offset piece, as a share of the step period [-]: a mid-double-support knot closer than
#: this to the re-plan time is skipped (the offset reaches its value at the next knot). A 5 cm change over
#: half a 0.625 s period peaks at 5.8 * 0.05 / 0.31^2 = 3 m/s^2; over 50 ms it would be 115 m/s^2.
MIN_OFFSET_PIECE_SHARE = 0.5

#: Least lateral clearance between the soles of a re-planned stance after the moved footsteps [m] (the 1 cm
#: of the step limits' no-overlap rows, ``reference.StepLimits.sole_clearance_m``).
MIN_STANCE_CLEARANCE_M = 0.01


def remaining_step_displacements(n_steps: int, changes_xy: Mapping[int, np.ndarray]) -> np.ndarray:
    """Displacement (n_steps, 2) [m] of every footstep: the changed ones as given, the later ones by the
    last change times the linear weight w_i of the module docstring, the earlier ones 0.

    Raises:
        InvalidParameterError: indices out of range or not consecutive.
    """
    idx = sorted(int(i) for i in changes_xy)
    if not idx or idx[0] < 0 or idx[-1] >= n_steps or idx != list(range(idx[0], idx[-1] + 1)):
        raise InvalidParameterError("changes_xy", sorted(changes_xy),
                                    f"consecutive footstep indices in [0, {n_steps - 1}]")
    delta = np.zeros((n_steps, 2))
    for i in idx:
        delta[i] = changes_xy[i]
    last = idx[-1]
    close = n_steps - 2  # the closing stance: footsteps n-2 and n-1
    if last < close:
        i = np.arange(last + 1, close)
        delta[last + 1:close] = delta[last] * ((close - i) / (close - last))[:, None]
    elif last == close:
        delta[n_steps - 1] = delta[last]
    return delta


def replan_steps(the_plan: Plan, positions_xy_w: Mapping[int, np.ndarray], *, t_s: float,
                 com_displacements_xy: np.ndarray | None = None, require_feasible_com: bool = True,
                 touchdowns_s: Mapping[int, float] | None = None,
                 height_displacements_xy: np.ndarray | None = None) -> Plan:
    """The plan with footsteps ``positions_xy_w`` (index into ``the_plan.footsteps`` -> new (x, y) [m] in
    TS) and the rest of the walk re-planned from them toward the original goal (module docstring).

    Args:
        the_plan: the current plan (possibly re-planned before).
        positions_xy_w: new positions of consecutive footsteps, none of which has touched down at t_s
            (may be empty: only the CoM reference is re-planned).
        t_s: re-plan time [s]; the CoM reference is unchanged before it and C2 at it.
        com_displacements_xy: (n_steps, 2) [m] the footstep displacements from eq. (5)'s walk (the first
            plan's footsteps) that the CoM reference follows, when they are not the new footsteps' (a
            step-adjusting controller's proposals moving every period would otherwise drag the CoM
            reference along, and the controller's next proposals with it). None: the new footsteps'.
        require_feasible_com: refuse eq. (3) heights that would need z_ddot <= -g (as :func:`reference.plan`);
            False accepts them (a wide recovery step after a push: refusing keeps a plan the push made
            impossible; the MPC's LIP clips such a fall, ``controller.mpc.from_plan``).
        touchdowns_s: new touchdown times [s] (absolute) of footsteps not yet down (step timing,
            :mod:`controller.walk.timing`): each in (max(t_s, its lift-off), the next footstep's lift-off),
            the double support after it absorbing the change, so every other contact event, the eq. (5)
            CoM reference and the plan's end stay where they were. None: the plan's timeline.
        height_displacements_xy: (n_steps, 2) [m] the displacements of the new footsteps from eq. (5)'s walk
            that the eq. (3) heights' CoM follows, when the previous height offset does not describe the
            plan's footsteps (a walk lengthened by :func:`extend_walk`, whose eq. (5) walk is a new one).
            None: the previous height offset plus the footsteps' move.

    Raises:
        InvalidParameterError: a bad index or position, a footstep that has already touched down, a new
            touchdown outside its window.
        GeometryError, InvalidParameterError: the new footsteps fail :func:`reference.plan`'s checks (legs
            too short, soles overlapping, a CoM height that would need z_ddot <= -g).
    """
    if not isinstance(the_plan, Plan):
        raise InvalidParameterError("the_plan", the_plan, "a reference.Plan")
    check_finite("t_s", t_s)
    r = the_plan.request
    n = r.n_steps
    changes = {}
    for i, xy in positions_xy_w.items():
        arr = np.asarray(xy, dtype=float).reshape(-1)
        if arr.shape != (2,):
            raise InvalidParameterError(f"positions_xy_w[{i}]", xy, "(x [m], y [m])")
        check_finite(f"positions_xy_w[{i}]", arr)
        if not 0 <= int(i) < n:
            raise InvalidParameterError("positions_xy_w", sorted(positions_xy_w), f"indices in [0, {n - 1}]")
        fs = the_plan.footsteps[int(i)]
        if fs.t_touchdown_s <= t_s:
            raise InvalidParameterError(f"positions_xy_w[{i}]", xy,
                                        f"a footstep not yet down at t_s = {t_s} s (touchdown "
                                        f"{fs.t_touchdown_s} s)")
        changes[int(i)] = arr - fs.position_w[:2]
    delta = remaining_step_displacements(n, changes) if changes else np.zeros((n, 2))
    if changes:
        _keep_stance_widths(the_plan, delta, max(changes))

    t0 = the_plan.t0_s
    by_side = {fs.side: fs for fs in the_plan.initial_stance}
    poses = {j: np.array([*by_side[side_of_step(r, j)].position_w[:2], by_side[side_of_step(r, j)].yaw_rad])
             for j in (-1, 0)}
    lo, td = {}, {}
    for j, fs in enumerate(the_plan.footsteps, start=1):
        poses[j] = np.array([*(fs.position_w[:2] + delta[j - 1]), fs.yaw_rad])
        lo[j], td[j] = fs.t_liftoff_s - t0, fs.t_touchdown_s - t0
    end = the_plan.duration_s
    for i, t_new in (touchdowns_s or {}).items():
        _retime(the_plan, int(i), float(t_new), float(t_s), td)

    # CoM offset knots: the middle of each double support after a touchdown (the end for the last one),
    # at the mean displacement of the two feet then in contact (the previous offset plus the mean change,
    # or the mean of com_displacements_xy).
    t_rel = float(t_s) - t0
    mids = np.array([0.5 * (td[j] + lo[j + 1]) for j in range(1, n)] + [end])
    previous = the_plan.com_offset
    if com_displacements_xy is None:
        base = _values_at(previous, mids)
        follow = delta
    else:
        base = np.zeros((n, 2))
        follow = np.asarray(com_displacements_xy, dtype=float)
        if follow.shape != (n, 2) or not np.isfinite(follow).all():
            raise InvalidParameterError("com_displacements_xy", follow.shape, f"finite ({n}, 2) [m]")
    min_piece = MIN_OFFSET_PIECE_SHARE * the_plan.step_period_s
    keep = mids >= t_rel + min_piece
    if not keep.any():  # re-planned in the final stop: the offset comes to rest at the end, or a bit later
        keep[-1] = True
        mids[-1] = max(mids[-1], t_rel + min_piece)
    offset = ComOffset.through(previous, t_rel, mids[keep], (base + _mean_in_contact(follow))[keep])
    # The eq. (3) heights: of the CoM moved with the feet (by their full displacement), whatever part of it
    # the CoM reference follows (module docstring).
    previous_height = the_plan.height_offset if the_plan.height_offset is not None else previous
    if height_displacements_xy is not None:
        moved = np.asarray(height_displacements_xy, dtype=float)
        if moved.shape != (n, 2) or not np.isfinite(moved).all():
            raise InvalidParameterError("height_displacements_xy", moved.shape, f"finite ({n}, 2) [m]")
        height = ComOffset.through(previous_height, t_rel, mids[keep], _mean_in_contact(moved)[keep])
    elif com_displacements_xy is None and previous_height is previous:
        height = offset  # the CoM reference follows the feet: the same offset
    elif not np.any(delta != 0.0):
        height = previous_height  # no footstep moved: the heights stay
    else:
        height = ComOffset.through(previous_height, t_rel, mids[keep],
                                   (_values_at(previous_height, mids) + _mean_in_contact(delta))[keep])
    return assemble_plan(r, the_plan.geometry, poses, lo, td, end, the_plan.com_trajectory,
                         amplitude_m=the_plan.amplitude_m, com_z_offset_m=the_plan.com_z_offset_m, t0_s=t0,
                         com_offset=offset, height_offset=height, memo=the_plan.memo,
                         require_feasible_com=require_feasible_com)


def _retime(the_plan: Plan, i: int, t_new_s: float, t_s: float, td: dict[int, float]) -> None:
    """Set, in place, the touchdown of footstep ``i`` (0-based; ``td`` is keyed 1-based and relative to
    the plan's t0) to ``t_new_s`` [s], absolute, after checking it lies after the re-plan time and its
    lift-off and before the next footstep's lift-off (a double support of positive length remains)."""
    n = len(the_plan.footsteps)
    check_finite(f"touchdowns_s[{i}]", t_new_s)
    if not 0 <= i < n:
        raise InvalidParameterError("touchdowns_s", i, f"a footstep index in [0, {n - 1}]")
    fs = the_plan.footsteps[i]
    if fs.t_touchdown_s <= t_s:
        raise InvalidParameterError(f"touchdowns_s[{i}]", t_new_s,
                                    f"a footstep not yet down at t_s = {t_s} s (touchdown "
                                    f"{fs.t_touchdown_s} s)")
    t0 = the_plan.t0_s
    upper = the_plan.footsteps[i + 1].t_liftoff_s if i + 1 < n else t0 + the_plan.duration_s
    lower = max(t_s, fs.t_liftoff_s)
    if not lower < t_new_s < upper:
        raise InvalidParameterError(f"touchdowns_s[{i}]", t_new_s,
                                    f"a time in ({lower}, {upper}) s: after the re-plan time and the "
                                    "lift-off, before the next lift-off")
    td[i + 1] = t_new_s - t0


def _values_at(offset: ComOffset | None, t_rel_s: np.ndarray) -> np.ndarray:
    """The offset's values (N, 2) [m] at relative times (N,) [s] (0 for None)."""
    if offset is None:
        return np.zeros((len(t_rel_s), 2))
    return np.array([offset.state_at(t)[0] for t in t_rel_s])


def _mean_in_contact(displacements_xy: np.ndarray) -> np.ndarray:
    """(n_steps, 2) [m]: the mean displacement of the two feet in contact at the middle of the double
    support after each touchdown (footsteps i - 1 and i, 0-based; the initial stance does not move)."""
    return 0.5 * (np.vstack([np.zeros(2), displacements_xy[:-1]]) + displacements_xy)


def _keep_stance_widths(the_plan: Plan, delta: np.ndarray, last: int) -> None:
    """Widen, in place, the displacements ``delta`` (n_steps, 2) [m] of the footsteps after ``last`` so that
    no stance after it is narrower than :data:`MIN_STANCE_CLEARANCE_M` between the soles (or than planned,
    if that is narrower). The linear fade of :func:`remaining_step_displacements` moves each later footstep
    less than the one before, which narrows every other stance by the difference: a recovery step 35 cm to
    the left faded over three steps put the next left sole over the right one, the re-plan was refused and
    the walk kept a plan it could not follow. Footstep j is pushed sideways, along the left axis of the
    stance of footsteps j - 1 and j (their mean yaw), to that gap."""
    steps = the_plan.footsteps
    least = the_plan.geometry.sole_width_m + MIN_STANCE_CLEARANCE_M
    for j in range(last + 1, len(steps)):
        a, b = steps[j - 1], steps[j]
        if a.side == b.side:
            continue
        yaw = 0.5 * (a.yaw_rad + b.yaw_rad)  # the stance's heading (a turning walk's steps are along it)
        left_a = np.array([-np.sin(yaw), np.cos(yaw)])
        sign = 1.0 if b.side == "left" else -1.0  # b's side of a
        gap_old = sign * float((b.position_w[:2] - a.position_w[:2]) @ left_a)
        gap_new = gap_old + sign * float((delta[j] - delta[j - 1]) @ left_a)
        gap_min = min(gap_old, least)
        if gap_new < gap_min:
            delta[j] += sign * (gap_min - gap_new) * left_a


@dataclass(frozen=True, eq=False)
class ExtendedWalk:
    """A walk lengthened by recovery steps (:func:`extend_walk`).

    Attributes:
        plan: the plan with the added footsteps: from the first footstep of the closing stance on, the
            footsteps of the longer request's walk (a re-plan then moves them toward the goal,
            :func:`replan_steps`); the footsteps before, the timeline and the CoM offsets are the given
            plan's.
        nominal_xy_w: (n_steps + n_extra, 2) [m] the footsteps of the eq. (5) walk of the longer request
            (plan frame): what the CoM reference's offset is measured from.
    """

    plan: Plan
    nominal_xy_w: np.ndarray


def extend_walk(the_plan: Plan, n_extra: int, *, t_s: float, in_place: bool = False) -> ExtendedWalk:
    """``the_plan`` with ``n_extra`` footsteps appended after its closing stance (recovery steps after a
    large push, :class:`controller.walk.adaptation.StepAdaptationConfig` ``max_recovery_steps``).

    The request becomes ``n_steps + n_extra`` steps: the eq. (5) CoM reference is that request's from the
    same start (the same up to the last ``ramp_down_steps`` + 1 steps of the shorter one, so the CoM
    reference keeps its state at ``t_s``), the timeline goes on by one step period per added step, the
    closing stance and the added footsteps are the longer walk's (which goes on past the goal: the
    caller re-plans them), moved across the walk as the given plan's closing footstep of their side is
    (so that a footstep moved sideways before them does not cross them). The CoM and height offsets are
    the given plan's: a re-plan (:func:`replan_steps` with displacements from the returned
    ``nominal_xy_w``, the eq. (5) walk) moves them.

    With ``in_place`` the added steps are steps in place at the goal instead: the eq. (5) reference is the
    given plan's along the walk (its progress knots padded with ``n_extra`` knots at rest, so it comes to
    rest at the given plan's goal when that walk would have), with the longer request's sway across it
    (it goes on swaying over the added steps), and the eq. (5) walk's closing stance and added footsteps
    are footprints at the goal (the path point where the progress stops). The CoM offset then has only
    the return to cancel, not the longer walk's progress, which it cannot (at rest at every knot, it let
    the reference surge +0.4 / -0.3 m/s and run 20 cm past the goal: README, push section, failure (b)).

    Raises:
        InvalidParameterError: ``n_extra`` < 1, or ``t_s`` after the two eq. (5) references part (the walk
            is already stopping: too late to lengthen it).
    """
    if not isinstance(the_plan, Plan):
        raise InvalidParameterError("the_plan", the_plan, "a reference.Plan")
    if isinstance(n_extra, bool) or not isinstance(n_extra, int) or n_extra < 1:
        raise InvalidParameterError("n_extra", n_extra, "an int >= 1")
    check_finite("t_s", t_s)
    r = the_plan.request
    n, t0 = r.n_steps, the_plan.t0_s
    longer = replace(r, n_steps=n + n_extra)
    by_side = {fs.side: fs for fs in the_plan.initial_stance}
    start = the_plan.sample(t0).com_w[0]  # the CoM the walk started from (the offsets are blended out)
    nominal = plan(longer, the_plan.geometry,
                   left_foot_w=np.array([*by_side["left"].position_w[:2], by_side["left"].yaw_rad]),
                   right_foot_w=np.array([*by_side["right"].position_w[:2], by_side["right"].yaw_rad]),
                   com_w=start, t0_s=t0, require_feasible_com=False)
    traj = nominal.com_trajectory
    nominal_xy = np.array([fs.position_w[:2] for fs in nominal.footsteps])
    nominal_yaw = np.array([fs.yaw_rad for fs in nominal.footsteps])
    if in_place:
        traj, nominal_xy, nominal_yaw = _stopped_reference(the_plan, nominal, n_extra)
    t_rel = float(t_s) - t0
    a, b = the_plan.com_trajectory.jet(np.array([t_rel])), traj.jet(np.array([t_rel]))
    if not np.allclose(a, b, rtol=0.0, atol=1e-9):
        raise InvalidParameterError("t_s", t_s, f"a time before the eq. (5) CoM reference of the {n}-step "
                                                "walk starts to stop (too late to lengthen the walk)")
    poses = {j: np.array([*by_side[side_of_step(r, j)].position_w[:2], by_side[side_of_step(r, j)].yaw_rad])
             for j in (-1, 0)}
    lo, td = {}, {}
    for j, fs in enumerate(the_plan.footsteps, start=1):
        poses[j] = np.array([*fs.position_w[:2], fs.yaw_rad])
        lo[j], td[j] = fs.t_liftoff_s - t0, fs.t_touchdown_s - t0
    # the closing stance and the added steps: the longer walk's, moved across the walk as the given plan's
    # closing footstep of their side is (a re-plan's stance widening, or a recovery step's return): the
    # plan checked here is what the caller re-plans from, and with the nominal closing stance beside a
    # footstep moved 10-40 cm sideways the soles crossed (refused, the walk not lengthened; README, push
    # protocol)
    across = {}
    for j in (n - 2, n - 1):
        fs, yaw = the_plan.footsteps[j], nominal_yaw[j]
        left = np.array([-np.sin(yaw), np.cos(yaw)])
        across[fs.side] = float((fs.position_w[:2] - nominal_xy[j]) @ left) * left
    for j in range(n - 1, n + n_extra + 1):
        fs = nominal.footsteps[j - 1]
        poses[j] = np.array([*(nominal_xy[j - 1] + across[fs.side]), nominal_yaw[j - 1]])
        if j > n:
            lo[j], td[j] = fs.t_liftoff_s - t0, fs.t_touchdown_s - t0
    extended = assemble_plan(longer, the_plan.geometry, poses, lo, td, nominal.duration_s,
                             traj, amplitude_m=the_plan.amplitude_m,
                             com_z_offset_m=the_plan.com_z_offset_m, t0_s=t0, com_offset=the_plan.com_offset,
                             height_offset=the_plan.height_offset, require_feasible_com=False)
    return ExtendedWalk(plan=extended, nominal_xy_w=nominal_xy)


def _stopped_reference(the_plan: Plan, nominal: Plan, n_extra: int
                       ) -> tuple[ComTrajectory, np.ndarray, np.ndarray]:
    """:func:`extend_walk`'s ``in_place`` eq. (5) walk: the longer walk's reference (``nominal``) with
    ``the_plan``'s progress knots padded by ``n_extra`` knots at rest, and its footsteps (n + n_extra, 2)
    [m] and yaws [rad]: the longer walk's where the progress is the same, footprints at the stop's path
    point from the given walk's closing stance on (footstep j on the path at the arc where footstep j is
    placed, half the step width to its side, as :func:`reference.plan` places them)."""
    short, traj = the_plan.com_trajectory, nominal.com_trajectory
    speeds = np.r_[short.knot_speeds_mps, np.zeros(n_extra)]
    progress = np.r_[short.knot_progress_m, np.full(n_extra, short.knot_progress_m[-1])]
    stopped = replace(traj, knot_speeds_mps=speeds, knot_progress_m=progress)
    r = nominal.request
    period = the_plan.step_period_s
    arcs = np.cumsum(period * speeds[:-1])  # footstep j (1-based) at arcs[min(j, N - 1)], as the planner
    n_all = len(nominal.footsteps)
    poses = np.array([footstep_pose_on_path(stopped.path, float(arcs[min(j, n_all - 1)]), side_of_step(r, j),
                                            0.5 * r.step_width_m) for j in range(1, n_all + 1)])
    return stopped, poses[:, :2], poses[:, 2]


def return_displacements(sides: tuple[str, ...], i: int, displacement_xy: np.ndarray,
                         yaw_rad: float, *, along_close: int | None = None) -> np.ndarray:
    """Displacements (n, 2) [m] of footsteps i + 1 .. n - 1 (0-based; sides: of the n footsteps) that bring
    a walk displaced by ``displacement_xy`` at footstep ``i`` back to its goal, 0 at the closing stance
    (footsteps n - 2, n - 1), without ever narrowing a stance (recovery steps, :func:`extend_walk`).

    Along the walk (yaw ``yaw_rad``) the displacement falls linearly, as in
    :func:`remaining_step_displacements`, to 0 at footstep ``along_close`` (default: the closing stance;
    a lengthened walk passes the index of its shorter walk's: a walk pushed ahead is then at its goal by
    then and steps in place, instead of stepping back to it: a first version did, and all three
    forward pushes at issue 12's target fell in the lengthened walk).
    Across it, it falls only at the steps of the foot on the side the
    walk returns to (the right foot when the walk is displaced to the left) up to the first footstep of
    the closing stance, linearly over them, and each step of the other foot keeps the previous step's
    value: every stance is the nominal width or
    wider by one return (a linear fade narrows every other stance by the change per step, which put a sole
    over the other after a 35 cm recovery step). Footsteps up to ``i`` are 0.

    Raises:
        InvalidParameterError: ``i`` not before the closing stance.
    """
    n = len(sides)
    if not 0 <= i < n - 2:
        raise InvalidParameterError("i", i, f"a footstep index in [0, {n - 3}] (before the closing stance)")
    d = np.asarray(displacement_xy, dtype=float).reshape(2)
    fwd = np.array([np.cos(yaw_rad), np.sin(yaw_rad)])
    left = np.array([-fwd[1], fwd[0]])
    along, across = float(d @ fwd), float(d @ left)
    close = n - 2
    ahead = close if along_close is None else int(along_close)
    if not i < ahead <= close:
        raise InvalidParameterError("along_close", along_close, f"a footstep index in [{i + 1}, {close}]")
    j = np.arange(n)
    w_along = np.where(j > i, np.clip((ahead - j) / (ahead - i), 0.0, 1.0), 0.0)
    returning = "right" if across > 0.0 else "left"
    # the returning foot's steps up to the first of the closing stance, so that both closing footsteps are 0
    leads = [k for k in range(i + 1, close + 1) if sides[k] == returning] or [n - 1]
    w_across = np.zeros(n)
    w = 1.0
    for k in range(i + 1, n):
        if k in leads:
            w = 1.0 - (leads.index(k) + 1) / len(leads)
        elif k > leads[-1]:
            w = 0.0
        w_across[k] = w
    return np.outer(w_along * along, fwd) + np.outer(w_across * across, left)


def return_per_step_m(sides: tuple[str, ...], i: int, displacement_xy: np.ndarray, yaw_rad: float) -> float:
    """The largest change [m] across the walk of :func:`return_displacements` from one footstep to the
    next, footstep ``i`` (displaced by ``displacement_xy``) included: how much wider than nominal a stance
    gets on the way back (along the walk the return does not depend on the walk's length)."""
    left = np.array([-np.sin(yaw_rad), np.cos(yaw_rad)])
    across = float(np.asarray(displacement_xy, dtype=float).reshape(2) @ left) * left
    d = return_displacements(sides, i, across, yaw_rad)
    d[i] = across
    return float(np.linalg.norm(np.diff(d[i:], axis=0), axis=1).max())
