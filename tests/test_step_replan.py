"""Re-planning the rest of the walk (reference.replan): new footsteps, the original goal, a C2 CoM."""

from __future__ import annotations

import numpy as np
import pytest

from reference import GaitRequest, WalkerGeometry, plan, replan_steps
from reference.com_offset import ComOffset
from reference.errors import InvalidParameterError
from reference.polynomials import quintic_eval
from reference.replan import MIN_STANCE_CLEARANCE_M, remaining_step_displacements

#: Finite-difference step [s] (round-off 4 eps |c| / h^2 < 1e-5 m/s^2 for |c| < 3 m).
H_S = 1e-5
GEOMETRY = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                          sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)


@pytest.fixture(scope="module", params=["straight", "turning"])
def walk(request):
    turn = 0.3 if request.param == "turning" else 0.0
    return plan(GaitRequest(speed_mps=0.4, n_steps=10, step_width_m=0.17, turn_rate_rps=turn), GEOMETRY)


def _mid_swing(the_plan, i: int, fraction: float = 0.5) -> float:
    fs = the_plan.footsteps[i]
    return fs.t_liftoff_s + fraction * (fs.t_touchdown_s - fs.t_liftoff_s)


def _t_grid(the_plan) -> np.ndarray:
    return np.linspace(the_plan.t0_s, the_plan.t_end_s, 1201)


def test_no_change_is_the_same_plan(walk):
    i = 3
    same = replan_steps(walk, {i: walk.footsteps[i].position_w[:2]}, t_s=_mid_swing(walk, i))
    a, b = walk.sample(_t_grid(walk)), same.sample(_t_grid(walk))
    for name in ("com_w", "com_vel_w", "com_acc_w", "left_foot_pos_w", "right_foot_pos_w", "zmp_ref_w",
                 "cop_left_w", "cop_right_w"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), atol=1e-12, err_msg=name)


def test_adapted_step_moves_and_the_walk_ends_at_the_goal(walk):
    i, shift = 3, np.array([0.03, -0.13])  # |shift| > the sole's half diagonal
    new = replan_steps(walk, {i: walk.footsteps[i].position_w[:2] + shift}, t_s=_mid_swing(walk, i))
    old_xy = np.array([fs.position_w[:2] for fs in walk.footsteps])
    new_xy = np.array([fs.position_w[:2] for fs in new.footsteps])
    d = new_xy - old_xy
    np.testing.assert_allclose(d[:i], 0.0, atol=1e-15)
    np.testing.assert_allclose(d[i], shift, atol=1e-15)
    # linear fall to the closing stance (footsteps 8 and 9), which stays where it was
    later = np.arange(i + 1, 8)
    np.testing.assert_allclose(d[i + 1:8], shift * ((8 - later) / (8 - i))[:, None], atol=1e-15)
    np.testing.assert_allclose(d[8:], 0.0, atol=1e-15)
    assert [(f.t_liftoff_s, f.t_touchdown_s, f.side) for f in new.footsteps] == \
        [(f.t_liftoff_s, f.t_touchdown_s, f.side) for f in walk.footsteps]
    end_old, end_new = walk.sample(walk.t_end_s), new.sample(new.t_end_s)
    np.testing.assert_allclose(end_new.com_w, end_old.com_w, atol=1e-9)
    np.testing.assert_allclose(end_new.com_vel_w, 0.0, atol=1e-9)
    # the supports follow the new step: its single support's polygon is around the new footstep
    t_ss = new.footsteps[i + 1].t_liftoff_s + 0.05  # the adapted footstep is the stance foot
    s = new.sample(t_ss)
    np.testing.assert_allclose(s.zmp_ref_w[0], new_xy[i], atol=1e-12)
    a, b = new.support_halfplanes(t_ss)
    assert np.all(a[0] @ new_xy[i] <= b[0] + 1e-12)
    assert np.any(a[0] @ old_xy[i] > b[0])  # the old footstep is out of the new support


def test_com_reference_is_c2_at_the_replan_time_and_follows_the_feet(walk):
    i, shift = 4, np.array([-0.02, -0.05])
    t_s = _mid_swing(walk, i, 0.35)
    new = replan_steps(walk, {i: walk.footsteps[i].position_w[:2] + shift}, t_s=t_s)
    before = np.linspace(walk.t0_s, t_s, 300)
    np.testing.assert_allclose(new.sample_com(before)[0], walk.sample_com(before)[0], atol=1e-12)
    c = new.sample_com(np.array([t_s - H_S, t_s, t_s + H_S]))[0]
    _, vel, acc = walk.sample_com(t_s)
    np.testing.assert_allclose((c[2] - c[0]) / (2 * H_S), vel[0], atol=1e-6)
    np.testing.assert_allclose((c[2] - 2 * c[1] + c[0]) / H_S**2, acc[0], atol=2e-3)
    # at the middle of each later double support the CoM has moved by the mean shift of the two feet
    # in contact (footsteps j - 1 and j)
    d = np.array([f.position_w[:2] - g.position_w[:2] for f, g in zip(new.footsteps, walk.footsteps,
                                                                        strict=True)])
    for j in (i, i + 1, i + 2):
        mid = 0.5 * (walk.footsteps[j].t_touchdown_s + walk.footsteps[j + 1].t_liftoff_s)
        moved = new.sample_com(mid)[0][0, :2] - walk.sample_com(mid)[0][0, :2]
        np.testing.assert_allclose(moved, 0.5 * (d[j - 1] + d[j]), atol=1e-12)


def test_replanning_twice_composes(walk):
    i = 5
    t1, t2 = _mid_swing(walk, i, 0.3), _mid_swing(walk, i, 0.6)
    xy = [fs.position_w[:2] for fs in walk.footsteps]
    first = replan_steps(walk, {i: xy[i] + np.array([0.0, 0.04])}, t_s=t1)
    second = replan_steps(first, {i: xy[i] + np.array([0.02, 0.07]),
                                  i + 1: xy[i + 1] + np.array([0.02, 0.05])}, t_s=t2)
    np.testing.assert_allclose(second.footsteps[i].position_w[:2], xy[i] + np.array([0.02, 0.07]), atol=1e-15)
    np.testing.assert_allclose(second.sample(second.t_end_s).com_w, walk.sample(walk.t_end_s).com_w,
                               atol=1e-9)
    c = second.sample_com(np.array([t2 - H_S, t2, t2 + H_S]))[0]
    _, vel, acc = first.sample_com(t2)
    np.testing.assert_allclose((c[2] - c[0]) / (2 * H_S), vel[0], atol=1e-6)
    np.testing.assert_allclose((c[2] - 2 * c[1] + c[0]) / H_S**2, acc[0], atol=2e-3)
    before = np.linspace(walk.t0_s, t2, 200)
    np.testing.assert_allclose(second.sample_com(before)[0], first.sample_com(before)[0], atol=1e-12)


def test_closing_stance_adapted_closes_beside_it(walk):
    n = walk.request.n_steps
    d = remaining_step_displacements(n, {n - 2: np.array([0.0, 0.03])})
    np.testing.assert_allclose(d[n - 1], [0.0, 0.03])
    np.testing.assert_allclose(d[: n - 2], 0.0)


def test_bad_requests_raise(walk):
    i = 3
    with pytest.raises(InvalidParameterError, match="not yet down"):
        replan_steps(walk, {i: walk.footsteps[i].position_w[:2]}, t_s=walk.footsteps[i].t_touchdown_s + 0.01)
    with pytest.raises(InvalidParameterError, match="consecutive"):
        replan_steps(walk, {i: walk.footsteps[i].position_w[:2], i + 2: walk.footsteps[i + 2].position_w[:2]},
                     t_s=_mid_swing(walk, i))
    with pytest.raises(InvalidParameterError, match=r"positions_xy_w\[3\]"):
        replan_steps(walk, {i: [0.1, np.nan]}, t_s=_mid_swing(walk, i))
    # a left footstep placed on the right foot's next position: the soles would overlap / cross
    other = walk.footsteps[i + 1].position_w[:2] if walk.footsteps[i].side == "left" else None
    target = other if other is not None else walk.footsteps[i - 1].position_w[:2]
    with pytest.raises(InvalidParameterError, match="step_width_m"):
        replan_steps(walk, {i: target}, t_s=_mid_swing(walk, i))


def test_com_offset_pieces():
    first = ComOffset.through(None, 1.0, np.array([1.5, 2.0]), np.array([[0.1, -0.2], [0.0, 0.0]]))
    jet = first.jet(np.array([0.5, 1.0, 1.5, 2.0, 3.0]))
    np.testing.assert_allclose(jet[0, :, 0], 0.0)  # before: zero
    np.testing.assert_allclose(jet[0, :, 2], [0.1, -0.2], atol=1e-12)
    np.testing.assert_allclose(jet[1:, :, 2], 0.0, atol=1e-9)  # at rest at each knot
    np.testing.assert_allclose(jet[0, :, 4], 0.0, atol=1e-12)  # held after the last knot
    # starting again mid-piece keeps the state there; starting after the end holds the end value
    again = ComOffset.through(first, 1.2, np.array([2.5]), np.array([[0.3, 0.3]]))
    for a, b in zip(again.state_at(1.2), first.state_at(1.2), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    np.testing.assert_allclose(again.jet(np.array([1.1]))[:, :, 0], first.jet(np.array([1.1]))[:, :, 0])
    later = ComOffset.through(again, 3.0, np.array([3.5]), np.array([[0.0, 0.0]]))
    np.testing.assert_allclose(later.state_at(2.8)[0], [0.3, 0.3], atol=1e-12)
    with pytest.raises(InvalidParameterError, match="knots_s"):
        ComOffset.through(None, 1.0, np.array([0.5]), np.array([[0.0, 0.0]]))



def test_com_offset_jet_is_its_quintics_bit_for_bit():
    """The compiled jet is each piece's quintic (reference.polynomials.quintic_eval) at the time since its
    start, bit for bit (the walk's CoM reference after a re-plan), zero before the first knot and the end
    value at rest after the last."""
    rng = np.random.default_rng(5)
    knots = np.array([0.4, 0.55, 0.9, 1.3])
    offset = ComOffset(knots_s=knots, coeffs=rng.normal(size=(3, 2, 6)))
    t = np.r_[rng.uniform(0.0, 1.6, 60), knots]
    jet = offset.jet(t)
    piece = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, 2)
    h = np.minimum(t - knots[piece], np.diff(knots)[piece])
    for axis in (0, 1):
        expected = np.array(quintic_eval(offset.coeffs[piece, axis].T, h))
        inside = (t >= knots[0]) & (t < knots[-1])
        np.testing.assert_array_equal(jet[:, axis, inside], expected[:, inside])
        np.testing.assert_array_equal(jet[:, axis, t < knots[0]], 0.0)
        after = t >= knots[-1]
        np.testing.assert_array_equal(jet[0, axis, after], expected[0, after])
        np.testing.assert_array_equal(jet[1:, axis, after], 0.0)
    with pytest.raises(InvalidParameterError, match="t_rel_s"):
        offset.jet(np.zeros((2, 2)))

def test_the_com_reference_can_follow_other_displacements(walk):
    """com_displacements_xy: the CoM follows given footstep displacements, the footsteps stay put."""
    n = walk.request.n_steps
    follow = np.zeros((n, 2))
    follow[3:6] = [0.0, 0.04]
    t_s = _mid_swing(walk, 2)
    new = replan_steps(walk, {}, t_s=t_s, com_displacements_xy=follow)
    np.testing.assert_array_equal([f.position_w for f in new.footsteps],
                                  [f.position_w for f in walk.footsteps])
    for j, expected in ((3, 0.5 * (follow[2] + follow[3])), (4, follow[4]),
                        (6, 0.5 * (follow[5] + follow[6]))):
        mid = 0.5 * (walk.footsteps[j].t_touchdown_s + walk.footsteps[j + 1].t_liftoff_s)
        moved = new.sample_com(mid)[0][0, :2] - walk.sample_com(mid)[0][0, :2]
        np.testing.assert_allclose(moved, expected, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="com_displacements_xy"):
        replan_steps(walk, {}, t_s=t_s, com_displacements_xy=np.zeros((n - 1, 2)))


def test_a_step_moved_under_a_still_com_reference_keeps_a_feasible_height():
    """Issue 12: at 0.6 m/s (0.30 m steps, 0.1 s double supports) a footstep moved by (6, -3) cm, what the
    step-adjusting MPC proposes undisturbed, under a CoM reference that does not follow it (the walk's dead
    band): the eq. (3) heights are those of the CoM moved with the feet, the same as when the reference
    follows them, so the re-plan is not refused (before: the pendula of a CoM 6 cm off its place between
    the feet, blended over 0.1 s, asked z_ddot = -15.2 m/s^2 < -g), and z is C2 at the re-plan time."""
    fast = plan(GaitRequest(speed_mps=0.6, step_length_m=0.30, n_steps=12, step_width_m=0.17), GEOMETRY)
    i = 4
    t_s = _mid_swing(fast, i)
    target = {i: fast.footsteps[i].position_w[:2] + np.array([0.06, -0.03])}
    still = replan_steps(fast, target, t_s=t_s, com_displacements_xy=np.zeros((12, 2)))
    following = replan_steps(fast, target, t_s=t_s)
    t = np.linspace(fast.t0_s, fast.t_end_s, 4001)
    a, b, c = fast.sample(t), still.sample(t), following.sample(t)
    np.testing.assert_allclose(b.com_w[:, :2], a.com_w[:, :2], atol=1e-12)  # the reference stays
    for name in ("com_w", "com_vel_w", "com_acc_w"):  # the heights are the feet's
        np.testing.assert_allclose(getattr(b, name)[:, 2], getattr(c, name)[:, 2], atol=1e-9, err_msg=name)
    assert b.com_acc_w[:, 2].min() > -0.5 * GEOMETRY.gravity_mps2  # -3.9 m/s^2 (nominal -3.5)
    before, after = fast.sample(t_s), still.sample(t_s)
    for name in ("com_w", "com_vel_w", "com_acc_w"):
        np.testing.assert_allclose(getattr(after, name), getattr(before, name), atol=1e-12, err_msg=name)
    # the reference following only part of it: the same heights
    part = np.zeros((12, 2))
    part[i:] = 0.5 * (target[i] - fast.footsteps[i].position_w[:2])
    half = replan_steps(fast, target, t_s=t_s, com_displacements_xy=part).sample(t)
    np.testing.assert_allclose(half.com_w[:, 2], c.com_w[:, 2], atol=1e-9)
    # a re-plan that moves no footstep keeps the heights
    again = replan_steps(still, {}, t_s=t_s + 0.05, com_displacements_xy=part).sample(t)
    np.testing.assert_allclose(again.com_w[:, 2], b.com_w[:, 2], atol=1e-12)
def test_a_wide_recovery_step_keeps_the_later_soles_apart(walk):
    """A recovery step 35 cm outward (the swing foot's side): the linear fade alone would move the next
    footstep of that side further out than the one between them, so that stance would overlap (the
    planner refused the re-plan); the later soles keep at least the step limits' 1 cm lateral gap, and the
    moved footstep and the fade of that side stay as they were."""
    i = 4
    fs = walk.footsteps[i]
    left = np.array([-np.sin(fs.yaw_rad), np.cos(fs.yaw_rad)]) * (1.0 if fs.side == "left" else -1.0)
    target = fs.position_w[:2] + 0.35 * left
    new = replan_steps(walk, {i: target}, t_s=_mid_swing(walk, i))
    steps = new.footsteps
    np.testing.assert_allclose(steps[i].position_w[:2], target, atol=1e-15)
    least = GEOMETRY.sole_width_m + MIN_STANCE_CLEARANCE_M
    for a, b in zip(steps[i:-1], steps[i + 1:], strict=True):
        yaw = 0.5 * (a.yaw_rad + b.yaw_rad)
        axis = np.array([-np.sin(yaw), np.cos(yaw)]) * (1.0 if b.side == "left" else -1.0)
        assert (b.position_w[:2] - a.position_w[:2]) @ axis >= least - 1e-12
    d = np.array([f.position_w[:2] for f in steps]) - np.array([f.position_w[:2] for f in walk.footsteps])
    # the next footstep (the other side: the fade widens that stance) keeps the linear fade, the one after
    # it is moved out at least as far as the fade says
    np.testing.assert_allclose(d[i + 1], 0.35 * left * (8 - i - 1) / (8 - i), atol=1e-12)
    assert d[i + 2] @ left >= 0.35 * (8 - i - 2) / (8 - i) - 1e-12


def test_a_wide_recovery_step_whose_heights_fall_faster_than_g_is_applied_and_clipped_in_the_lip():
    """A recovery step moved 30 cm outward late in its swing (70 %): the eq. (3) heights of the widened
    stance, reached by the height offset over what is left of the swing, ask z_ddot < -g: the planner's
    check refuses that (the walk then kept a plan the push had made impossible, and fell); with
    require_feasible_com=False the re-plan is made, and the MPC's LIP
    takes the fall as a CoM carried by 10 % of its weight (the feet's horizontal force falls with their
    normal force), equal to the plan's z_ddot wherever that is above the floor."""
    from controller.mpc import MpcProblemConfig
    from controller.mpc.from_plan import MIN_SUPPORTED_WEIGHT_SHARE, mpc_reference_from_plan
    from reference.errors import SaddlewalkError

    walk = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), GEOMETRY)
    i = 2
    fs = walk.footsteps[i]
    target = {i: fs.position_w[:2] + np.array([0.0, 0.30 if fs.side == "left" else -0.30])}
    t_s = _mid_swing(walk, i, 0.7)
    with pytest.raises(SaddlewalkError, match="than g"):
        replan_steps(walk, target, t_s=t_s)
    new = replan_steps(walk, target, t_s=t_s, require_feasible_com=False)
    g = GEOMETRY.gravity_mps2
    t = np.linspace(t_s, new.t_end_s, 2001)
    z_ddot = new.sample(t).com_acc_w[:, 2]
    assert z_ddot.min() < -g  # what the check refused
    config = MpcProblemConfig()
    floor = -(1.0 - MIN_SUPPORTED_WEIGHT_SHARE) * g
    for t_k in np.arange(t_s, fs.t_touchdown_s + 0.3, 0.01):
        ref = mpc_reference_from_plan(new, float(t_k), config)
        plan_z_ddot = new.sample(ref.t_s).com_acc_w[:, 2]
        np.testing.assert_allclose(ref.com_z_ddot_mps2, np.maximum(plan_z_ddot, floor), atol=1e-12)
        assert np.all(np.isfinite(ref.omega_rps(g)))
