"""The walk's step adapter (controller.walk.adaptation) and its switch (WalkConfig, CLI), without physics."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from controller.cli import _config_from_args as config_from_args
from controller.cli import build_parser
from controller.mpc import MpcProblemConfig, StepAdaptation, mpc_reference_from_plan
from controller.mpc.footsteps import knot_layout
from controller.walk import WalkConfig
from controller.walk.adaptation import (
    StepAdaptationConfig,
    StepAdaptationHook,
    StepAdapter,
    mpc_step_targets,
    with_swings,
)
from reference import GaitRequest, StepLimits, WalkerGeometry, plan
from reference.errors import InvalidParameterError

GEOMETRY = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                          sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
LIMITS = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.14, max_width_m=0.7)


@pytest.fixture()
def walk():
    return plan(GaitRequest(speed_mps=0.4, n_steps=8, step_width_m=0.17), GEOMETRY)


def _mid(fs, fraction=0.5):
    return fs.t_liftoff_s + fraction * (fs.t_touchdown_s - fs.t_liftoff_s)


def test_switch_defaults_off_and_parses():
    assert WalkConfig().step_adaptation is False
    parser = build_parser()
    on, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation"]))
    off, _ = config_from_args(parser.parse_args(["walk", "--no-step-adaptation"]))
    default, _ = config_from_args(parser.parse_args(["walk"]))
    assert (on.step_adaptation, off.step_adaptation, default.step_adaptation) == (True, False, False)
    with pytest.raises(InvalidParameterError, match="step_adaptation"):
        WalkConfig(step_adaptation="yes")
    with pytest.raises(InvalidParameterError, match="min_time_to_touchdown_s"):
        StepAdaptationConfig(min_time_to_touchdown_s=0.001)


def test_an_adapted_swing_is_retargeted_and_spliced(walk):
    adapter = StepAdapter(walk, StepAdaptationConfig(max_lead_s=1.0))
    fs = walk.footsteps[2]
    t = _mid(fs, 0.3)
    target = fs.position_w[:2] + np.array([0.02, 0.05])
    a = adapter.update(t, {2: target})
    assert a is not None and a.moved == (2,) and a.swing_side == fs.side
    np.testing.assert_allclose(adapter.plan.footsteps[2].position_w[:2], target)
    # the swing starts from the old reference, lands on the target at the planned touchdown
    old_pos = walk.sample_foot(fs.side, t)[0][0]
    np.testing.assert_allclose(a.swing.sample(t)[0][0], old_pos, atol=1e-12)
    np.testing.assert_allclose(a.swing.sample(fs.t_touchdown_s)[0][0][:2], target, atol=1e-12)
    # on a tick grid: the retargeted swing over its window, the plan elsewhere
    grid = np.arange(walk.t0_s, walk.t_end_s, 0.001)
    S = adapter.plan.sample(grid)
    swung = with_swings(S, adapter.swings(t))
    pos = getattr(swung, f"{fs.side}_foot_pos_w")
    window = (grid >= t) & (grid <= fs.t_touchdown_s)
    np.testing.assert_allclose(pos[window], a.swing.sample(grid[window])[0], atol=1e-12)
    np.testing.assert_array_equal(pos[~window], getattr(S, f"{fs.side}_foot_pos_w")[~window])
    other = "right" if fs.side == "left" else "left"
    assert getattr(swung, f"{other}_foot_pos_w") is getattr(S, f"{other}_foot_pos_w")
    key = f"{fs.side}_foot_pos_w"
    np.testing.assert_array_equal(getattr(S, key), getattr(adapter.plan.sample(grid), key))  # S untouched
    # a later adaptation of the next footstep keeps the retargeted swing (no jump back to the plan's)
    t2 = t + 0.05
    nxt = walk.footsteps[3]
    assert adapter.update(t2, {3: nxt.position_w[:2] + np.array([0.03, 0.0])}) is not None
    again = with_swings(adapter.plan.sample(grid), adapter.swings(t2))
    later = (grid >= t2) & window
    np.testing.assert_allclose(getattr(again, f"{fs.side}_foot_pos_w")[later], pos[later], atol=1e-12)


def test_the_travel_clearance_switch_lifts_the_retargeted_swing(walk):
    """``travel_clearance_m`` (0.02 m by default, CLI ``--travel-clearance``) reaches the retargeted swing: a
    late 0.2 m sideways move at 75 % of the swing is lifted (at most by the 2 cm asked), the same
    horizontal path, and lands on the target; off, the swing is the plain retarget to the bit."""
    assert StepAdaptationConfig().travel_clearance_m == 0.02
    parser = build_parser()
    on, _ = config_from_args(parser.parse_args(["walk", "--step-adaptation", "--travel-clearance", "0.02"]))
    assert on.adaptation.travel_clearance_m == 0.02
    with pytest.raises(InvalidParameterError, match="--travel-clearance"):
        config_from_args(parser.parse_args(["walk", "--travel-clearance", "0.02"]))
    with pytest.raises(InvalidParameterError, match="travel_clearance_m"):
        StepAdaptationConfig(travel_clearance_m=-0.01)
    with pytest.raises(InvalidParameterError, match="travel_scale_m"):
        StepAdaptationConfig(travel_scale_m=0.0)
    fs = walk.footsteps[2]
    t = _mid(fs, 0.75)
    target = fs.position_w[:2] + np.array([0.0, 0.2])
    swings = {}
    for h in (0.0, 0.02):
        adapter = StepAdapter(walk, StepAdaptationConfig(travel_clearance_m=h))
        swings[h] = adapter.update(t, {2: target}).swing
    grid = np.linspace(t, fs.t_touchdown_s, 501)
    plain, lifted = swings[0.0].sample(grid)[0], swings[0.02].sample(grid)[0]
    np.testing.assert_array_equal(lifted[:, :2], plain[:, :2])
    lift = lifted[:, 2] - plain[:, 2]
    assert lift.min() >= 0.0 and 0.005 < lift.max() <= 0.02
    np.testing.assert_allclose(lifted[-1], [*target, fs.position_w[2]], atol=1e-12)


def test_what_is_not_applied(walk):
    cfg = StepAdaptationConfig(min_change_m=0.005, min_time_to_touchdown_s=0.08, max_lead_s=0.2)
    adapter = StepAdapter(walk, cfg)
    fs = walk.footsteps[2]
    # by default only a footstep in the air moves: the next one (lifting off later) does not
    assert StepAdapter(walk).update(_mid(fs), {3: walk.footsteps[3].position_w[:2] + np.array([0.05, 0.0])}) \
        is None
    assert adapter.update(_mid(fs), {4: walk.footsteps[4].position_w[:2] + np.array([0.05, 0.0])}) is None
    # below the change threshold, too close to touchdown, already down, unknown index: nothing
    assert adapter.update(_mid(fs), {2: fs.position_w[:2] + np.array([0.004, 0.0])}) is None
    assert adapter.update(fs.t_touchdown_s - 0.05, {2: fs.position_w[:2] + np.array([0.05, 0.0])}) is None
    assert adapter.update(fs.t_touchdown_s + 0.01, {2: fs.position_w[:2] + np.array([0.05, 0.0])}) is None
    assert adapter.update(_mid(fs), {99: np.zeros(2)}) is None
    assert adapter.plan is walk and adapter.history == []
    # too close to touchdown for the swing, but the next footstep may still move
    nxt = walk.footsteps[3]
    a = adapter.update(fs.t_touchdown_s - 0.05, {2: fs.position_w[:2] + np.array([0.05, 0.0]),
                                                 3: nxt.position_w[:2] + np.array([0.0, -0.04])})
    assert a is not None and a.moved == (3,) and a.swing is None
    np.testing.assert_allclose(adapter.plan.footsteps[2].position_w, fs.position_w)


def test_a_rejected_replan_keeps_the_plan_and_freezes_the_footstep_in_the_mpc(walk):
    """Issue 12: after a refused re-plan neither the walk nor the MPC moves that footstep until it lands
    (before, the MPC kept planning its ZMPs on the refused position)."""
    adapter = StepAdapter(walk)
    fs, stance = walk.footsteps[2], walk.footsteps[1]
    t = _mid(fs, 0.3)
    assert adapter.update(t, {2: stance.position_w[:2]}) is None  # onto the stance foot
    assert adapter.n_rejected == 1 and adapter.plan is walk
    assert adapter.frozen(t) == {2}
    # a feasible proposal for it later in the same swing is not applied either
    assert adapter.update(_mid(fs, 0.5), {2: fs.position_w[:2] + np.array([0.03, 0.0])}) is None
    # the MPC's reference has it frozen, so it is no variable of the MPC: the next two are
    problem = MpcProblemConfig(step_adaptation=StepAdaptation(limits=LIMITS))
    hook = StepAdaptationHook(adapter, mpc_step_targets)
    tick = round(_mid(fs, 0.5) / 0.001)
    ref = hook.anchor_footsteps(SimpleNamespace(dt_s=0.001), tick,
                                mpc_reference_from_plan(walk, tick * 0.001, problem))
    assert ref.footsteps.indices[:3] == (2, 3, 4)
    assert ref.footsteps.frozen.tolist()[:3] == [True, False, False]
    lay = knot_layout(ref.footsteps, ref.t_s, ref.zmp_w, problem.step_adaptation)
    assert [ref.footsteps.indices[j] for j in lay.free] == [3, 4]
    # once it has landed it is no longer frozen, and the next footstep moves
    nxt = walk.footsteps[3]
    assert adapter.frozen(fs.t_touchdown_s) == set()
    assert adapter.update(_mid(nxt), {3: nxt.position_w[:2] + np.array([0.03, 0.0])}) is not None


def test_the_com_reference_and_the_nominal_follow_moves_beyond_the_dead_band(walk):
    cfg = StepAdaptationConfig(follow_deadband_m=0.05)
    fs = walk.footsteps[2]
    t = _mid(fs, 0.3)
    mid_ds = 0.5 * (fs.t_touchdown_s + walk.footsteps[3].t_liftoff_s)  # feet 1 and 2 in contact

    def com_shift(adapter):
        return adapter.plan.sample_com(mid_ds)[0][0, :2] - walk.sample_com(mid_ds)[0][0, :2]

    commanded = np.array([f.position_w[:2] for f in walk.footsteps])
    small = StepAdapter(walk, cfg)
    assert small.update(t, {2: fs.position_w[:2] + np.array([0.0, 0.04])}) is not None
    np.testing.assert_allclose(com_shift(small), 0.0, atol=1e-12)  # within the band: the CoM stays
    large = StepAdapter(walk, cfg)
    assert large.update(t, {2: fs.position_w[:2] + np.array([0.0, 0.09])}) is not None
    np.testing.assert_allclose(com_shift(large), [0.0, 0.5 * 0.04], atol=1e-12)  # half the excess
    # the same proposal again: nothing to re-plan
    assert large.update(t + 0.01, {2: fs.position_w[:2] + np.array([0.0, 0.09])}) is None
    # landed: the nominal footsteps (the MPC's targets) take the excess, spread toward the closing stance
    # (footstep 3 by (6 - 3) / (6 - 2) of it); the CoM already followed it, so no re-plan
    t_down = fs.t_touchdown_s + 0.01
    assert large.update(t_down, {}) is None
    d = large.nominal_xy_w(t_down) - commanded
    np.testing.assert_allclose(d[2], [0.0, 0.04], atol=1e-12)
    np.testing.assert_allclose(d[3], [0.0, 0.03], atol=1e-12)
    np.testing.assert_allclose(d[6:], 0.0, atol=1e-12)
    # within the band the nominal stays the commanded plan (an MPC's small biases do not add up)
    assert small.update(t_down, {}) is None
    np.testing.assert_allclose(small.nominal_xy_w(t_down), commanded, atol=1e-15)


def test_the_closing_stance_stays_unless_moved_beyond_its_dead_band(walk):
    adapter = StepAdapter(walk, StepAdaptationConfig(closing_deadband_m=0.05))
    last = walk.footsteps[-1]
    t = _mid(last)
    assert adapter.update(t, {len(walk.footsteps) - 1: last.position_w[:2] + np.array([0.03, 0.0])}) is None
    a = adapter.update(t, {len(walk.footsteps) - 1: last.position_w[:2] + np.array([0.08, 0.0])})
    assert a is not None
    np.testing.assert_allclose(adapter.plan.footsteps[-1].position_w[:2],
                               last.position_w[:2] + np.array([0.08, 0.0]))
