"""Step adaptation against a push (MuJoCo): walking at 0.4 m/s, a 30 N s lateral push (0.1 s at mid single
support, toward the swing side) is survived when the MPC moves the footsteps and the walk follows them, and
topples the robot with fixed footsteps (the README's fixed-footstep bisection: 15-20 N s)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.walk import PushConfig, WalkConfig, geometry_from_robot, run_walk, summarize
from reference import GaitRequest, plan
from robots import load_robot

IMPULSE_NS = 30.0
PUSH_DURATION_S = 0.1
#: The third footstep (a left swing over the right stance foot); 6 steps leave three after the push.
PUSHED_STEP = 2
N_STEPS = 6


def _config(adaptation: bool) -> WalkConfig:
    gait = GaitRequest(speed_mps=0.4, n_steps=N_STEPS)
    timeline = plan(gait, geometry_from_robot(load_robot("talos")), t0_s=WalkConfig().settle_s)
    fs = timeline.footsteps[PUSHED_STEP]
    t_mid_single = 0.5 * (fs.t_liftoff_s + fs.t_touchdown_s)
    push = PushConfig(force_w=(0.0, IMPULSE_NS / PUSH_DURATION_S, 0.0),
                      start_s=t_mid_single - 0.5 * PUSH_DURATION_S, duration_s=PUSH_DURATION_S)
    # with step_adaptation the walk gives the MPC its footstep variables, with Talos' reach
    return WalkConfig(gait=gait, step_adaptation=adaptation, push=push, tail_s=1.0)


@pytest.mark.slow
def test_lateral_push_survived_with_adaptation_only():
    adapted = run_walk(_config(True))
    summary = summarize(adapted)
    assert not adapted.fell, adapted.fall_reason
    # every planned step taken, and the recovery steps added after the large outward step (at most 4:
    # StepAdaptationConfig.max_recovery_steps, the default)
    assert summary.steps_completed == summary.steps_planned
    assert N_STEPS <= summary.steps_planned <= N_STEPS + 4
    # the pushed step was moved outward (toward the push) by the MPC and the walk followed it
    pushed = adapted.plan.footsteps[PUSHED_STEP]
    planned = adapted.goal_plan.footsteps[PUSHED_STEP]
    assert pushed.side == "left" and pushed.position_w[1] - planned.position_w[1] > 0.03
    t = adapted.log["t_s"]
    k = int(np.searchsorted(t, pushed.t_touchdown_s + 0.05))
    assert np.linalg.norm(adapted.log["left_foot_w"][k, :2] - pushed.position_w[:2]) < 0.02
    # and it still stops near the commanded goal (the MPC also moves the closing stance by a few cm)
    assert summary.final_position_error_m < 0.05
    assert adapted.config.mpc.problem.step_adaptation is not None
    fixed = run_walk(_config(False))
    assert fixed.fell
    assert fixed.adaptations == ()
