"""Step timing (controller.walk.timing): the capture-point choice of a touchdown, the re-planned contact
schedule and the retimed swing, without physics."""

from __future__ import annotations

import dataclasses
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

from controller.cli import _config_from_args as config_from_args
from controller.cli import build_parser
from controller.walk import StepTimingConfig, choose_touchdown
from controller.walk.adaptation import StepAdaptationConfig, StepAdapter
from controller.walk.timing import StepTiming, gait_offset_xcom
from reference import GaitRequest, StepLimits, WalkerGeometry, plan, replan_steps
from reference.errors import InvalidParameterError

GEOMETRY = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                          sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
LIMITS = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.14, max_width_m=0.7)
#: Both ways (the earlier default, before session 11): the capture-point criterion's unit tests use it.
CONFIG = StepTimingConfig(enabled=True, dcm_reference="plan", candidates_s=(-0.1, 0.0, 0.1),
                          min_time_to_touchdown_s=0.0, later_within_m=None)
OMEGA = math.sqrt(9.81 / 0.88)


@pytest.fixture()
def walk():
    return plan(GaitRequest(speed_mps=0.4, n_steps=8, step_width_m=0.17), GEOMETRY)


def _choose(t_before_td: float, xcom_error_xy, config: StepTimingConfig = CONFIG):
    """The choice for a left swing landing at T0 = 1 s at (0.2, 0.2) from a right stance at the origin,
    ``t_before_td`` before T0, the planned DCM at (0.1, 0.05) and the measured one off by the error."""
    xi_r = np.array([0.1, 0.05])
    return choose_touchdown(
        config, t_s=1.0 - t_before_td, omega_rps=OMEGA, xcom_measured_xy=xi_r + np.asarray(xcom_error_xy),
        xcom_plan_xy=xi_r, stance_xy=np.zeros(2), stance_yaw_rad=0.0, swing_left=True,
        footstep_xy=np.array([0.2, 0.2]), t_touchdown_s=1.0, t_earliest_s=1.0 - t_before_td + 0.1,
        t_latest_s=1.075, freeze_s=0.1, mpc_period_s=0.01, max_change_per_solve_m=0.05, limits=LIMITS)


def test_an_undisturbed_swing_keeps_its_touchdown():
    for before in (0.3, 0.12, 0.09, 0.05):
        choice = _choose(before, [0.0, 0.01])
        assert not choice.retimed and choice.t_touchdown_s == 1.0


def test_a_late_outward_push_lengthens_the_swing_to_keep_the_footstep_free():
    # 90 ms before the touchdown (inside the MPC's 0.1 s freeze), the DCM 6 cm outward of the plan's
    choice = _choose(0.09, [0.0, 0.06])
    k0 = int(np.argmin(np.abs(choice.candidates_s - 1.0)))
    # frozen at T0, the capture step misses by the LIP-propagated DCM error
    assert choice.cost_m[k0] == pytest.approx(0.06 * math.exp(OMEGA * 0.09), rel=1e-12)
    # clipped to the window: the latest candidate is next lift-off - min double support
    np.testing.assert_allclose(choice.candidates_s, [1.0, 1.075])
    assert choice.retimed and choice.t_touchdown_s == pytest.approx(1.075)
    assert choice.cost_m[1] == pytest.approx(0.0, abs=1e-12)  # free again: the whole capture step reachable


def test_a_push_beyond_the_reach_takes_the_earlier_touchdown():
    # a forward DCM error so large that the lengthened swing's capture step is far out of reach: landing
    # early, where the plan has the foot, misses the least
    tight = StepLimits(max_forward_m=0.25, max_backward_m=0.2, min_width_m=0.14, max_width_m=0.4)
    choice = choose_touchdown(
        CONFIG, t_s=0.8, omega_rps=OMEGA, xcom_measured_xy=np.array([0.4, 0.05]),
        xcom_plan_xy=np.array([0.1, 0.05]), stance_xy=np.zeros(2), stance_yaw_rad=0.0, swing_left=True,
        footstep_xy=np.array([0.2, 0.2]), t_touchdown_s=1.0, t_earliest_s=0.9, t_latest_s=1.075,
        freeze_s=0.1, mpc_period_s=0.01, max_change_per_solve_m=0.05, limits=tight)
    assert choice.retimed and choice.t_touchdown_s == pytest.approx(0.9)
    assert np.all(choice.cost_m[0] < choice.cost_m[1:] - CONFIG.min_gain_m)


def test_the_gait_offset_reference_keeps_the_commanded_dcm_offset_from_a_moved_footstep(walk):
    # the DCM that the LIP about the stance sole carries to the footstep's touchdown is the commanded
    # plan's there (undisturbed), and moves with the footstep by exactly its move (re-planned), whatever
    # the re-plan did to the CoM reference
    i, move = 3, np.array([0.12, -0.2])
    fs, stance = walk.footsteps[i], walk.footsteps[i - 1].position_w[:2]
    t = fs.t_touchdown_s - 0.1
    grow = math.exp(OMEGA * (fs.t_touchdown_s - t))
    xi_c = walk.sample(np.array([fs.t_touchdown_s])).xcom_w[0]
    xi = gait_offset_xcom(walk, i, fs, stance, OMEGA, t, n_steps=8)
    np.testing.assert_allclose(stance + (xi - stance) * grow, xi_c, rtol=0, atol=1e-12)
    moved = replan_steps(walk, {i: fs.position_w[:2] + move}, t_s=fs.t_liftoff_s + 0.1,
                         require_feasible_com=False)
    xi = gait_offset_xcom(walk, i, moved.footsteps[i], stance, OMEGA, t, n_steps=8)
    np.testing.assert_allclose(stance + (xi - stance) * grow, xi_c + move, rtol=0, atol=1e-12)
    # a footstep appended by recovery steps (index >= 8) takes the last walking footstep of its side
    # before the commanded closing stance (footsteps 6, 7): 4 (left) for the even ones, 5 (right) for the odd
    for extra, ref in ((8, 4), (9, 5), (6, 4)):
        r = walk.footsteps[ref]
        b = walk.sample(np.array([r.t_touchdown_s])).xcom_w[0] - r.position_w[:2]
        xi = gait_offset_xcom(walk, extra, fs, stance, OMEGA, t, n_steps=10)
        np.testing.assert_allclose(stance + (xi - stance) * grow, fs.position_w[:2] + b, rtol=0, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="dcm_reference"):
        StepTimingConfig(dcm_reference="measured")


def test_no_retime_is_decided_within_min_time_to_touchdown(walk):
    # the walk's StepTiming on a plan whose measured DCM is 10 cm outward (left, the swing side) of the
    # plan's, 90 ms before the left footstep's touchdown: retimed to the latest candidate without the bound
    # or with a shorter one, not at all when that is within min_time_to_touchdown_s of the touchdown
    i = 2
    fs = walk.footsteps[i]

    def stub(t_s: float) -> SimpleNamespace:
        s = walk.sample(np.array([t_s]))
        omega = float(s.omega0_rps[0])
        vel = s.com_vel_w[0] + np.array([0.0, 0.1 * omega, 0.0])
        return SimpleNamespace(parts=SimpleNamespace(config=SimpleNamespace(mpc_period_s=0.01), plan=walk),
                               measured_com=lambda _state: (s.com_w[0], vel))

    for before, bound, retimed in ((0.09, 0.0, True), (0.09, 0.08, True), (0.09, 0.1, False)):
        timing = StepTiming(dataclasses.replace(CONFIG, min_time_to_touchdown_s=bound), LIMITS,
                            freeze_s=0.1, max_change_per_solve_m=0.05)
        t = fs.t_touchdown_s - before
        out = timing.touchdowns(stub(t), t, walk, None)
        assert (i in out) is retimed, (before, bound)
        if retimed:
            assert out[i] == pytest.approx(walk.footsteps[i + 1].t_liftoff_s - CONFIG.min_double_support_s)
    with pytest.raises(InvalidParameterError, match="min_time_to_touchdown_s"):
        StepTimingConfig(min_time_to_touchdown_s=-0.1)


def test_replanned_contact_schedule_after_a_retime(walk):
    i, shift = 2, 0.075
    fs = walk.footsteps[i]
    t = fs.t_liftoff_s + 0.4
    # (the eq. (3) pendula blended over the 50 ms double support ask z_ddot < -g: accepted, as the walk's
    # re-plans are, StepAdaptationConfig.refuse_falling_com)
    new = replan_steps(walk, {}, t_s=t, touchdowns_s={i: fs.t_touchdown_s + shift},
                       require_feasible_com=False)
    assert new.footsteps[i].t_touchdown_s == pytest.approx(fs.t_touchdown_s + shift, abs=1e-12)
    # every other contact event stays
    for j, (a, b) in enumerate(zip(walk.footsteps, new.footsteps, strict=True)):
        assert b.t_liftoff_s == a.t_liftoff_s
        if j != i:
            assert b.t_touchdown_s == a.t_touchdown_s
    # phases contiguous, covering the plan; the pushed single support longer, the double support after it
    # shorter by the shift, both positive
    phases = new.phases
    assert phases[0].t_start_s == walk.phases[0].t_start_s and phases[-1].t_end_s == walk.phases[-1].t_end_s
    for a, b in itertools.pairwise(phases):
        assert b.t_start_s == pytest.approx(a.t_end_s, abs=1e-12)
    old_ds = walk.footsteps[i + 1].t_liftoff_s - fs.t_touchdown_s
    new_ds = new.footsteps[i + 1].t_liftoff_s - new.footsteps[i].t_touchdown_s
    assert new_ds == pytest.approx(old_ds - shift, abs=1e-12)
    assert new_ds >= CONFIG.min_double_support_s - 1e-12
    durations = np.array([p.t_end_s - p.t_start_s for p in phases])
    assert durations.min() == pytest.approx(new_ds, abs=1e-12)  # no phase shorter than the bound
    k = next(k for k, p in enumerate(phases) if abs(p.t_end_s - new.footsteps[i].t_touchdown_s) < 1e-12)
    assert phases[k].support == ("right" if fs.side == "left" else "left")  # the stance foot's
    assert durations[k] == pytest.approx(fs.t_touchdown_s - fs.t_liftoff_s + shift, abs=1e-12)
    assert phases[k + 1].support == "double" and durations[k + 1] == pytest.approx(new_ds, abs=1e-12)
    with pytest.raises(InvalidParameterError, match=r"touchdowns_s\[2\]"):
        replan_steps(walk, {}, t_s=t, touchdowns_s={i: walk.footsteps[i + 1].t_liftoff_s + 0.01},
                     require_feasible_com=False)
    with pytest.raises(InvalidParameterError, match=r"touchdowns_s\[2\]"):
        replan_steps(walk, {}, t_s=t, touchdowns_s={i: t - 0.01}, require_feasible_com=False)


def test_the_retimed_swing_is_c2_and_lands_at_rest_at_the_new_touchdown(walk):
    adapter = StepAdapter(walk, StepAdaptationConfig())
    i, shift = 2, 0.075
    fs = walk.footsteps[i]
    t = fs.t_touchdown_s - 0.09
    target = fs.position_w[:2] + np.array([0.0, 0.06])
    before = adapter.foot_state(fs.side, t)
    a = adapter.update(t, {}, {i: fs.t_touchdown_s + shift})  # timing alone (the footstep is frozen)
    assert a is not None and a.retimed == ((i, fs.t_touchdown_s + shift),) and a.swing_side == fs.side
    td = a.plan.footsteps[i].t_touchdown_s
    assert a.swing.t_touchdown_s == td
    # C2 at the switch: the new swing starts from the old reference's position, velocity, acceleration
    p, v, acc = (x[0] for x in a.swing.sample(t)[:3])
    np.testing.assert_allclose(p, before.pos_w, atol=1e-12)
    np.testing.assert_allclose(v, before.vel_w, atol=1e-9)
    np.testing.assert_allclose(acc, before.acc_w, atol=1e-7)
    # finite differences of the sampled position agree with its velocity and acceleration over the swing
    h = 1e-4
    grid = np.arange(t + h, td - h, 0.005)
    pos = lambda s: a.swing.sample(s)[0]  # noqa: E731
    _, vel, accel = a.swing.sample(grid)[:3]
    np.testing.assert_allclose((pos(grid + h) - pos(grid - h)) / (2 * h), vel, atol=1e-5)
    np.testing.assert_allclose((pos(grid + h) - 2 * pos(grid) + pos(grid - h)) / h**2, accel, atol=1e-3)
    # lands on the footstep at the new touchdown, at rest (one-sided difference over the last ms: O(h^2))
    p_td = pos(td)[0]
    np.testing.assert_allclose(p_td[:2], fs.position_w[:2], atol=1e-12)
    assert p_td[2] == pytest.approx(fs.position_w[2], abs=1e-12)
    hh = 1e-3
    assert np.linalg.norm((pos(td) - pos(td - hh))[0] / hh) < 1e-3
    np.testing.assert_allclose(a.swing.sample(td)[1][0], 0.0, atol=1e-12)
    # a later move of the same footstep keeps the new timing
    b = adapter.update(t + 0.01, {i: target})
    assert b is not None and b.plan.footsteps[i].t_touchdown_s == td


def test_switch_defaults_on_and_parses():
    default = StepAdaptationConfig().timing
    assert default.enabled is True and default.candidates_s == (-0.1, 0.0, 0.1)
    assert default.later_within_m == 0.05 and default.earlier_only().candidates_s == (-0.1, 0.0)
    assert default.dcm_reference == "gait_offset" and default.min_time_to_touchdown_s == 0.1
    parser = build_parser()
    on, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation", "--step-timing"]))
    off, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation", "--no-step-timing"]))
    cli_default, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation"]))
    assert on.adaptation.timing.enabled and not off.adaptation.timing.enabled
    assert cli_default.adaptation.timing == StepTimingConfig()
    with pytest.raises(InvalidParameterError, match="--step-timing"):
        config_from_args(parser.parse_args(["walk", "--step-timing"]))
    with pytest.raises(InvalidParameterError, match="candidates_s"):
        StepTimingConfig(candidates_s=())
    with pytest.raises(InvalidParameterError, match="min_double_support_s"):
        StepTimingConfig(min_double_support_s=-0.01)


def _lip_captured(xi0, t0, t_td, stance, foot, omega, half_sole, dt=1e-3, after_s=1.0):
    """Euler-integrated LIP DCM (d xi / dt = omega (xi - cop)): the CoP at the stance sole centre until the
    touchdown t_td, then on the new foot as near the DCM as its sole allows (the best a capture step can
    do). True when the DCM ends within the sole (captured), False when it leaves it (diverges)."""
    xi = np.array(xi0, dtype=float)
    for _ in range(round((t_td - t0) / dt)):
        xi += dt * omega * (xi - stance)
    for _ in range(round(after_s / dt)):
        xi += dt * omega * (xi - np.clip(xi, foot - half_sole, foot + half_sole))
    return bool(np.all(np.abs(xi - foot) <= half_sole + 1e-9))


def test_in_the_lip_the_later_touchdown_captures_a_push_the_frozen_step_does_not():
    # left swing from a right stance at the origin, planned footstep (0.2, 0.2) at T0 = 1 s, the planned
    # DCM 3 cm inside it at T0; 90 ms before T0 (the footstep frozen) the DCM is 8 cm outward of the plan's
    stance, foot = np.zeros(2), np.array([0.2, 0.2])
    half_sole = np.array([0.105, 0.065])
    t, t0 = 0.91, 1.0
    xi_r = stance + (np.array([0.2, 0.17]) - stance) * math.exp(-OMEGA * (t0 - t))
    xi_m = xi_r + np.array([0.0, 0.08])
    choice = choose_touchdown(
        CONFIG, t_s=t, omega_rps=OMEGA, xcom_measured_xy=xi_m, xcom_plan_xy=xi_r, stance_xy=stance,
        stance_yaw_rad=0.0, swing_left=True, footstep_xy=foot, t_touchdown_s=t0, t_earliest_s=t + 0.1,
        t_latest_s=1.075, freeze_s=0.1, mpc_period_s=0.01, max_change_per_solve_m=0.05, limits=LIMITS)
    assert choice.retimed and choice.t_touchdown_s == pytest.approx(1.075)
    # the planned touchdown, the foot where the plan has it: the DCM lands outside the sole and diverges
    assert not _lip_captured(xi_m, t, t0, stance, foot, OMEGA, half_sole)
    # the later one, the foot where the criterion's capture step is (keeping the plan's DCM offset)
    t_new = choice.t_touchdown_s
    planned = stance + (xi_r - stance) * math.exp(OMEGA * (t0 - t))
    wanted = foot + stance + (xi_m - stance) * math.exp(OMEGA * (t_new - t)) - planned
    assert _lip_captured(xi_m, t, t_new, stance, wanted, OMEGA, half_sole)


def test_in_the_lip_the_earlier_touchdown_captures_a_forward_push_at_the_reach_limit():
    # left swing from a right stance at the origin, planned footstep (0.5, 0.2) at T0 = 1 s, at the 0.5 m
    # forward reach (it cannot go further), the planned DCM 3 cm behind it at T0 (Talos at 0.4 m/s: 3.1
    # cm); 0.2 s before T0 the DCM is 10 cm ahead of the plan's (a forward push)
    stance, foot = np.zeros(2), np.array([0.5, 0.2])
    half_sole = np.array([0.105, 0.065])
    t, t0 = 0.8, 1.0
    xi_r = stance + (foot + np.array([-0.03, 0.0]) - stance) * math.exp(-OMEGA * (t0 - t))
    xi_m = xi_r + np.array([0.10, 0.0])
    default = StepTimingConfig()
    choice = choose_touchdown(
        default, t_s=t, omega_rps=OMEGA, xcom_measured_xy=xi_m, xcom_plan_xy=xi_r, stance_xy=stance,
        stance_yaw_rad=0.0, swing_left=True, footstep_xy=foot, t_touchdown_s=t0,
        t_earliest_s=t + default.min_remaining_s, t_latest_s=1.075, freeze_s=0.1, mpc_period_s=0.01,
        max_change_per_solve_m=0.05, limits=LIMITS)
    # the later one would not reach the capture step either: the default takes the earliest, 0.1 s before
    np.testing.assert_allclose(choice.candidates_s, [0.9, 1.0, 1.075])
    assert choice.retimed and choice.t_touchdown_s == pytest.approx(0.9)
    # at the planned touchdown the DCM is 6.0 cm beyond the sole's toe and diverges; 0.1 s earlier it is
    # 2.4 cm behind the sole centre (5.7 cm inside it, the half-width 6.5) and the LIP is captured on the
    # same footstep
    assert not _lip_captured(xi_m, t, t0, stance, foot, OMEGA, half_sole)
    assert _lip_captured(xi_m, t, choice.t_touchdown_s, stance, foot, OMEGA, half_sole)
    # earlier only (another step-target source than the MPC): the late outward push is not retimed
    assert not _choose(0.09, [0.0, 0.06], default.earlier_only()).retimed
    assert _choose(0.09, [0.0, 0.06]).retimed


def test_a_later_touchdown_only_for_a_footstep_the_mpc_has_not_moved(walk):
    # the scene of test_no_retime_is_decided_within_min_time_to_touchdown (the DCM 10 cm outward, 90 ms
    # before the left footstep's touchdown: lengthened to the latest candidate); with later_within_m =
    # 0.05 m it is lengthened as before while the footstep is where the commanded plan has it, and not
    # once the walk has it 8 cm ahead (the MPC answered the push with the footstep, elsewhere than the
    # capture step)
    i = 2
    fs = walk.footsteps[i]
    t = fs.t_touchdown_s - 0.09
    s = walk.sample(np.array([t]))
    vel = s.com_vel_w[0] + np.array([0.0, 0.1 * float(s.omega0_rps[0]), 0.0])
    stub = SimpleNamespace(parts=SimpleNamespace(config=SimpleNamespace(mpc_period_s=0.01), plan=walk),
                           measured_com=lambda _state: (s.com_w[0], vel))
    moved = replan_steps(walk, {i: fs.position_w[:2] + np.array([0.08, 0.0])}, t_s=fs.t_liftoff_s + 0.1)
    config = dataclasses.replace(CONFIG, later_within_m=0.05)
    latest = walk.footsteps[i + 1].t_liftoff_s - CONFIG.min_double_support_s
    for the_plan, lengthened in ((walk, True), (moved, False)):
        out = StepTiming(config, LIMITS, freeze_s=0.1, max_change_per_solve_m=0.05).touchdowns(
            stub, t, the_plan, None, commanded=walk)
        assert (out.get(i) == pytest.approx(latest)) is lengthened
        assert out.get(i, fs.t_touchdown_s) <= (latest if lengthened else fs.t_touchdown_s)
    # without the bound the moved footstep is lengthened too
    out = StepTiming(CONFIG, LIMITS, freeze_s=0.1, max_change_per_solve_m=0.05).touchdowns(
        stub, t, moved, None, commanded=walk)
    assert out[i] == pytest.approx(latest)
    with pytest.raises(InvalidParameterError, match="later_within_m"):
        StepTimingConfig(later_within_m=-0.01)
