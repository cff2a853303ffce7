"""Recovery steps after a large push (StepAdaptationConfig.max_recovery_steps, reference.replan.extend_walk):
the walk is lengthened so that its final stop is taken from a nominal stance at the commanded goal."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from controller.walk.adaptation import StepAdaptationConfig, StepAdapter
from reference import GaitRequest, StepLimits, WalkerGeometry, plan
from reference.errors import InvalidParameterError
from reference.replan import (
    MIN_STANCE_CLEARANCE_M,
    extend_walk,
    replan_steps,
    return_displacements,
    return_per_step_m,
)

GEOMETRY = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                          sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
#: Talos' reach (README: the pushed step at the 0.14 m minimum width, the next one at the 0.70 m maximum)
LIMITS = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.14, max_width_m=0.7)
PUSHED = 2  # the push protocol's pushed step (0-based), a 7-step walk


@pytest.fixture()
def walk():
    return plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), GEOMETRY, t0_s=1.0)


def _land(the_plan, move_xy, config):
    """An adapter whose pushed step is moved by ``move_xy`` [m] in mid swing and has then landed."""
    adapter = StepAdapter(the_plan, config)
    fs = the_plan.footsteps[PUSHED]
    adapter.update(0.5 * (fs.t_liftoff_s + fs.t_touchdown_s),
                   {PUSHED: fs.position_w[:2] + np.asarray(move_xy)})
    t_landed = fs.t_touchdown_s + 0.01
    adapter.nominal_xy_w(t_landed)  # the landing is noticed: recovery steps are added here
    return adapter, t_landed


def _outward(the_plan, metres):
    side = 1.0 if the_plan.footsteps[PUSHED].side == "left" else -1.0
    return np.array([0.0, side * metres])


def test_a_large_outward_recovery_step_lengthens_the_walk_to_an_admissible_stop_at_the_goal(walk):
    cfg = StepAdaptationConfig(max_recovery_steps=4)
    adapter, t_landed = _land(walk, _outward(walk, 0.40), cfg)
    new = adapter.plan
    # 0.35 m beyond the 5 cm dead band, back by <= 0.1 m per step: 4 returning steps of the right foot
    # need 4 more footsteps than the 7-step walk has
    assert adapter.n_recovery_steps == 4 and len(new.footsteps) == 11
    # the closing stance is the commanded one, footprint by footprint
    goal = {fs.side: fs.position_w[:2] for fs in walk.footsteps[-2:]}
    for fs in new.footsteps[-2:]:
        np.testing.assert_allclose(fs.position_w[:2], goal[fs.side], atol=1e-12)
    # the CoM reference ends at the commanded goal, and is continuous where the walk was lengthened
    np.testing.assert_allclose(new.sample(new.t_end_s).com_w[0], walk.sample(walk.t_end_s).com_w[0],
                               atol=1e-9)
    before = adapter.history[-2].plan.sample(np.array([t_landed]))
    after = new.sample(np.array([t_landed]))
    np.testing.assert_allclose(after.com_w, before.com_w, atol=1e-9)
    np.testing.assert_allclose(after.com_vel_w, before.com_vel_w, atol=1e-6)
    # every step after the pushed one is within the step limits, the soles >= 1 cm apart, and no stance
    # differs from the nominal 0.17 m x 0.25 m one by more than the 0.1 m return per step
    steps = new.footsteps
    for a, b in zip(steps[PUSHED:-1], steps[PUSHED + 1:], strict=True):
        d = b.position_w[:2] - a.position_w[:2]
        sign = 1.0 if b.side == "left" else -1.0
        ahead, toward = float(d[0]), sign * float(d[1])  # straight walk: yaw 0
        assert -LIMITS.max_backward_m <= ahead <= LIMITS.max_forward_m
        assert LIMITS.min_width_m <= toward <= LIMITS.max_width_m
        assert toward - GEOMETRY.sole_width_m >= MIN_STANCE_CLEARANCE_M - 1e-12
    nominal = [fs.position_w[:2] for fs in walk.footsteps]
    for j in range(PUSHED + 2, 7):
        stance = steps[j].position_w[:2] - steps[j - 1].position_w[:2]
        assert np.linalg.norm(stance - (nominal[j] - nominal[j - 1])) <= cfg.max_return_per_step_m + 1e-9
    # and the MPC may not move the closing stance of the lengthened walk
    assert adapter.frozen(t_landed) == {9, 10}


def test_a_return_the_steps_left_can_make_adds_no_step_and_the_same_plan(walk):
    # 12 cm out (7 cm beyond the dead band): back in 3 steps by < 0.1 m each
    on, t_landed = _land(walk, _outward(walk, 0.12), StepAdaptationConfig(max_recovery_steps=4))
    off, _ = _land(walk, _outward(walk, 0.12), StepAdaptationConfig())
    assert on.n_recovery_steps == 0 and len(on.plan.footsteps) == 7 and on.frozen(t_landed) == set()
    t = np.linspace(walk.t0_s, walk.t_end_s, 801)
    a, b = on.plan.sample(t), off.plan.sample(t)
    for name in ("com_w", "com_vel_w", "left_foot_pos_w", "right_foot_pos_w", "zmp_ref_w"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(on.nominal_xy_w(t_landed), off.nominal_xy_w(t_landed))


@pytest.mark.parametrize("metres", [0.40, 0.30])
def test_recovery_steps_in_place_bring_the_com_reference_to_rest_at_the_goal(walk, metres):
    """With ``recovery_in_place`` the lengthened walk's eq. (5) walk steps in place at the goal: its CoM
    reference never runs past the goal nor back (the longer request's, pulled back by the CoM offset,
    reaches 1.593 m against the 1.5 m goal and -0.35 m/s here), ends at rest at the goal, and is the same
    as without it up to the landing (continuous there)."""
    base, _ = _land(walk, _outward(walk, metres), StepAdaptationConfig(max_recovery_steps=4))
    adapter, t_landed = _land(walk, _outward(walk, metres),
                              StepAdaptationConfig(max_recovery_steps=4, recovery_in_place=True))
    new = adapter.plan
    assert adapter.n_recovery_steps == base.n_recovery_steps > 0
    goal = walk.sample(walk.t_end_s).com_w[0]
    t = np.linspace(t_landed, new.t_end_s, 801)
    s = new.sample(t)
    np.testing.assert_allclose(s.com_w[-1, :2], goal[:2], atol=0.01)
    np.testing.assert_allclose(s.com_vel_w[-1], 0.0, atol=1e-9)
    # along the walk (+x): no overshoot of the goal (1 mm) and no stepping back (1 mm/s)
    assert s.com_w[:, 0].max() <= goal[0] + 1e-3
    assert s.com_vel_w[:, 0].min() >= -1e-3
    # the footsteps across the walk as without it, the added ones at the goal along it, and the reference
    # up to the landing unchanged
    for a, b in zip(new.footsteps, base.plan.footsteps, strict=True):
        np.testing.assert_allclose(a.position_w[1], b.position_w[1], atol=1e-12)
    np.testing.assert_allclose([fs.position_w[0] for fs in new.footsteps[5:]],
                               walk.footsteps[-1].position_w[0], atol=1e-12)
    before = new.sample(np.array([t_landed - 0.2, t_landed]))
    old = base.plan.sample(np.array([t_landed - 0.2, t_landed]))
    np.testing.assert_allclose(before.com_w, old.com_w, atol=1e-9)
    np.testing.assert_allclose(before.com_vel_w, old.com_vel_w, atol=1e-6)


@pytest.mark.parametrize("extra", [{}, {"turn_rate_rps": 0.3}, {"ramp_down_steps": 2}])
def test_extend_walk_in_place_stops_where_the_shorter_walk_stops(extra):
    """``extend_walk(in_place=True)``: the added footsteps are the shorter walk's closing footprints (a
    turning walk's included) and the eq. (5) reference ends at rest at its goal, also when lengthened twice;
    the longer request's would go on 0.75 m."""
    short = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17, **extra), GEOMETRY, t0_s=1.0)
    t = short.footsteps[2].t_touchdown_s + 0.01
    goal = short.sample(short.t_end_s).com_w[0]
    closing = {fs.side: fs for fs in short.footsteps[-2:]}
    once = extend_walk(short, 3, t_s=t, in_place=True).plan
    for longer in (once, extend_walk(once, 1, t_s=t, in_place=True).plan):
        for fs in longer.footsteps[5:]:
            np.testing.assert_allclose(fs.position_w[:2], closing[fs.side].position_w[:2], atol=1e-12)
            assert fs.yaw_rad == pytest.approx(closing[fs.side].yaw_rad, abs=1e-12)
        end = longer.sample(longer.t_end_s)
        np.testing.assert_allclose(end.com_w[0], goal, atol=1e-9)
        np.testing.assert_allclose(end.com_vel_w[0], 0.0, atol=1e-9)
    moving = extend_walk(short, 3, t_s=t).plan
    assert np.linalg.norm(moving.sample(moving.t_end_s).com_w[0, :2] - goal[:2]) > 0.5


@pytest.mark.parametrize("out_m", [0.45, 0.55])
def test_extend_walk_after_a_wide_step_keeps_every_stance_apart(walk, out_m):
    """Footstep 3 moved 45 / 55 cm outward (a re-plan widened the later stances: footstep 4 lands 10-27 cm
    right of its place): the walk lengthened in place keeps the closing stance and the added footsteps
    moved across as the given closing footstep of their side is, so no two soles come closer than 1 cm
    sideways (before, the nominal closing stance crossed footstep 4 and the lengthening was refused)."""
    fs = walk.footsteps[3]
    side = 1.0 if fs.side == "left" else -1.0
    moved = replan_steps(walk, {3: fs.position_w[:2] + np.array([0.0, side * out_m])},
                         t_s=0.5 * (fs.t_liftoff_s + fs.t_touchdown_s), require_feasible_com=False)
    ext = extend_walk(moved, 4, t_s=fs.t_touchdown_s + 0.01, in_place=True).plan
    steps = ext.footsteps
    least = GEOMETRY.sole_width_m + MIN_STANCE_CLEARANCE_M
    for a, b in itertools.pairwise(steps[3:]):
        gap = (b.position_w[1] - a.position_w[1]) * (1.0 if b.side == "left" else -1.0)
        assert gap >= least - 1e-9
    closing = {f.side: f.position_w[:2] for f in moved.footsteps[-2:]}
    for f in steps[5:]:
        np.testing.assert_allclose(f.position_w[:2], closing[f.side], atol=1e-12)


def test_a_walk_lengthened_once_is_lengthened_again_after_its_former_closing_stance(walk):
    """After 2 steps were added, the commanded walk's closing footstep (5) moved 40 cm out and landed: the
    walk is lengthened again (before, the return along the walk was asked to end at footstep 5 itself and
    the lengthening was refused: ``along_close``), and it still ends at the commanded goal."""
    cfg = StepAdaptationConfig(max_recovery_steps=8)
    adapter, _ = _land(walk, _outward(walk, 0.25), cfg)
    n_first = adapter.n_recovery_steps
    assert n_first >= 1
    fs = adapter.plan.footsteps[5]
    side = 1.0 if fs.side == "left" else -1.0
    adapter.update(0.5 * (fs.t_liftoff_s + fs.t_touchdown_s),
                   {5: fs.position_w[:2] + np.array([0.0, side * 0.4])})
    adapter.nominal_xy_w(fs.t_touchdown_s + 0.01)
    assert adapter.n_recovery_steps > n_first
    goal = {f.side: f.position_w[:2] for f in walk.footsteps[-2:]}
    for f in adapter.plan.footsteps[-2:]:
        np.testing.assert_allclose(f.position_w[:2], goal[f.side], atol=1e-12)


def test_the_number_of_added_steps_is_bounded(walk):
    adapter, _ = _land(walk, _outward(walk, 0.40), StepAdaptationConfig(max_recovery_steps=1))
    assert adapter.n_recovery_steps == 1 and len(adapter.plan.footsteps) == 8
    goal = {fs.side: fs.position_w[:2] for fs in walk.footsteps[-2:]}
    for fs in adapter.plan.footsteps[-2:]:
        np.testing.assert_allclose(fs.position_w[:2], goal[fs.side], atol=1e-12)
    off, _ = _land(walk, _outward(walk, 0.40), StepAdaptationConfig(max_recovery_steps=0))
    assert off.n_recovery_steps == 0 and len(off.plan.footsteps) == 7


def test_return_displacements_never_narrow_a_stance_and_end_at_zero():
    sides = tuple("left" if j % 2 == 0 else "right" for j in range(11))
    d = np.array([0.05, 0.35])  # displaced left and forward at footstep 2 (a left step)
    back = return_displacements(sides, 2, d, 0.0)
    np.testing.assert_array_equal(back[:3], 0.0)
    np.testing.assert_array_equal(back[-2:], 0.0)
    full = back.copy()
    full[2] = d
    for j in range(3, 11):
        change = full[j - 1, 1] - full[j, 1]  # how much narrower the stance (j-1, j) is than nominal ...
        narrower = change if sides[j] == "left" else -change  # ... counted toward the left foot's side
        assert narrower <= 1e-12
    # the right foot's 4 steps up to the closing stance return 0.35 / 4 each across (the criterion), the 7
    # footsteps to the closing stance 0.05 / 7 each along; along, to an earlier footstep if asked
    assert return_per_step_m(sides, 2, d, 0.0) == pytest.approx(0.35 / 4, abs=1e-12)
    np.testing.assert_allclose(np.diff(full[2:10, 0]), -0.05 / 7, atol=1e-12)
    early = return_displacements(sides, 2, d, 0.0, along_close=6)
    np.testing.assert_allclose(early[:, 1], back[:, 1], atol=0.0)
    np.testing.assert_allclose(early[3:, 0], 0.05 * np.clip((6 - np.arange(3, 11)) / 4, 0, 1), atol=1e-12)
    with pytest.raises(InvalidParameterError, match="i="):
        return_displacements(sides, 9, d, 0.0)
    with pytest.raises(InvalidParameterError, match="along_close"):
        return_displacements(sides, 2, d, 0.0, along_close=2)


def test_bad_inputs_raise(walk):
    for bad in (-1, True, 1.5):
        with pytest.raises(InvalidParameterError, match="max_recovery_steps"):
            StepAdaptationConfig(max_recovery_steps=bad)
    with pytest.raises(InvalidParameterError, match="max_return_per_step_m"):
        StepAdaptationConfig(max_return_per_step_m=0.0)
    with pytest.raises(InvalidParameterError, match="n_extra"):
        extend_walk(walk, 0, t_s=2.0)
    # in the last step the eq. (5) reference is already stopping: too late to lengthen the walk
    with pytest.raises(InvalidParameterError, match="t_s"):
        extend_walk(walk, 2, t_s=walk.footsteps[-1].t_liftoff_s)


@pytest.mark.slow
def test_recovery_steps_decide_a_talos_walk_pushed_outward_at_the_issue_12_target():
    """The push protocol's outward 0.45 m/s push at 20 % of the third step's single support (``zmp``, step
    adaptation): the 7-step walk takes all its steps and falls in the closing stance; with recovery steps
    it takes 4 more and stops standing at the goal (3.6 mm measured; 2 cm is a fraction of the 17 cm
    stance, far below the 25 cm of a closing stance left free to the MPC)."""
    from controller.study.fields import apply_overrides, with_field
    from controller.study.push import PushProtocol, push_config
    from controller.walk import WalkConfig, run_walk
    from controller.walk.summary import summarize
    from robots import load_robot

    protocol = PushProtocol()
    base = apply_overrides(with_field(WalkConfig(gait=GaitRequest(speed_mps=0.4)), "gait.n_steps",
                                      protocol.n_steps),
                           {"mpc.problem.constraint_set": "zmp", "step_adaptation": True})
    mass = load_robot(base.robot).mass_kg
    outcomes = {}
    for steps in (0, 4):
        cfg = push_config(apply_overrides(base, {"adaptation.max_recovery_steps": steps}), protocol,
                          "outward", "ss20", 0.45, mass_kg=mass)
        outcomes[steps] = summarize(run_walk(cfg))
    assert outcomes[0].status == "fell" and outcomes[0].steps_completed == 7
    assert outcomes[4].status == "completed"
    assert outcomes[4].steps_completed == outcomes[4].steps_planned == 11
    assert outcomes[4].final_position_error_m < 0.02


def test_the_cli_switch():
    from controller.cli import _config_from_args as config_from_args
    from controller.cli import build_parser

    parser = build_parser()
    on, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation", "--recovery-steps", "3"]))
    default, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation"]))
    assert on.adaptation.max_recovery_steps == 3 and on.adaptation.recovery_in_place  # the default: in place
    off, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation", "--recovery-steps", "0",
                                                 "--no-recovery-in-place"]))
    assert off.adaptation.max_recovery_steps == 0 and not off.adaptation.recovery_in_place
    with pytest.raises(InvalidParameterError, match="--recovery-in-place"):
        config_from_args(parser.parse_args(["walk", "--recovery-in-place"]))
    assert default.adaptation == StepAdaptationConfig()  # the defaults: 4 recovery steps, in place
    assert default.adaptation.max_recovery_steps == 4 and default.adaptation.recovery_in_place
    with pytest.raises(InvalidParameterError, match="--recovery-steps"):
        config_from_args(parser.parse_args(["walk", "--recovery-steps", "3"]))
