"""The walk loop is composed of the parts it is given: build order (feasibility before anything heavy), the
one plan-to-world transform, MPC-period hooks and plan replacement between MPC periods."""

from __future__ import annotations

import numpy as np
import pytest

import controller.walk.build as build_module
from controller.walk import PlanToWorld, WalkConfig, build_walk, run_walk
from controller.walk.frames import plan_start_from_q
from reference import GaitRequest, InvalidParameterError, plan
from reference.errors import InfeasibleGaitError
from robots import load_robot


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def test_plan_to_world_moves_points_vertically_only():
    frame = PlanToWorld(ground_z_w_m=-0.002, sole_frame_z_w_m=0.001)
    p = np.array([[0.3, -0.1, 0.87], [1.0, 2.0, 0.0]])
    np.testing.assert_array_equal(frame.point_to_world(p)[:, :2], p[:, :2])
    np.testing.assert_allclose(frame.point_to_world(p)[:, 2], p[:, 2] - 0.002, atol=1e-15)
    np.testing.assert_allclose(frame.point_to_plan(frame.point_to_world(p)), p, atol=1e-15)
    np.testing.assert_allclose(frame.sole_frame_to_world(p)[:, 2], p[:, 2] + 0.001, atol=1e-15)
    assert p[0, 2] == 0.87  # inputs untouched


def test_plan_start_is_the_measured_stance_with_soles_on_the_plan_floor(talos):
    start = plan_start_from_q(talos, talos.q_nominal)
    # Talos' sole boxes rest on z = 0 at the nominal posture: the plan's floor is the world's to 0.2 mm
    assert abs(start.frame.ground_z_w_m) < 2e-4
    assert start.frame.sole_frame_z_w_m - start.frame.ground_z_w_m == pytest.approx(-talos.sole_contact_z_m)
    assert start.left_foot_w[1] - start.right_foot_w[1] == pytest.approx(talos.foot_separation_m, abs=1e-9)
    # the CoM in the plan frame stands the robot's CoM height above the plan floor (1 mm: the posture)
    assert start.com_plan[2] == pytest.approx(talos.com_height_m, abs=1e-3)


def test_infeasible_gait_is_refused_before_the_controllers_are_built(talos, monkeypatch):
    def never(*_args, **_kw):
        raise AssertionError("built before the plan was checked")

    monkeypatch.setattr(build_module, "Mpc", never)
    monkeypatch.setattr(build_module, "Wbc", never)
    monkeypatch.setattr(build_module, "Sim", never)
    with pytest.raises(InfeasibleGaitError, match="speed_mps") as err:
        build_walk(WalkConfig(gait=GaitRequest(speed_mps=5.0, n_steps=2)), talos)
    assert err.value.name == "speed_mps" and "lower the speed" in str(err.value)
    with pytest.raises(InfeasibleGaitError, match="step_length_m") as err:
        build_walk(WalkConfig(gait=GaitRequest(step_length_m=1.5, n_steps=2)), talos)
    assert "singular" in str(err.value)
    with pytest.raises(InvalidParameterError, match="robot"):
        build_walk(WalkConfig(robot="talos_legs"), talos)  # a robot that is not the config's


def test_plan_refuses_a_com_that_would_fall_faster_than_gravity():
    """A 0.3 m leg under a 0.17 m stance: eq. 3 asks the CoM to fall at about 22 g (issue 14)."""
    from reference import WalkerGeometry

    with pytest.raises(InfeasibleGaitError, match="falls slower than g") as err:
        plan(GaitRequest(), WalkerGeometry(leg_length_left_m=0.3))
    assert err.value.name == "speed_mps" and "-221 m/s^2" in str(err.value)
    ok = plan(GaitRequest(), WalkerGeometry(leg_length_left_m=0.3), require_feasible_com=False)
    assert ok.sample(ok.t0_s + np.linspace(0.0, ok.duration_s, 2001)).com_acc_w[:, 2].min() < -9.81
    with pytest.raises(InfeasibleGaitError, match="sway across") as err:
        plan(GaitRequest(step_width_m=1.0), WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88))
    assert err.value.name == "step_width_m"  # the sway across a wide stance, not the forward speed


def test_replace_plan_before_running_extends_the_walk_and_its_log(talos):
    walk = build_walk(WalkConfig(gait=GaitRequest(n_steps=2)), talos)
    n_two = walk.n_ticks
    assert walk.log.capacity == n_two
    cfg, start = walk.parts.config, walk.parts.start
    longer = plan(GaitRequest(n_steps=4), walk.parts.geometry, left_foot_w=start.left_foot_w,
                  right_foot_w=start.right_foot_w, com_w=start.com_plan, t0_s=cfg.settle_s)
    walk.replace_plan(longer)
    assert walk.plan is longer
    assert walk.n_ticks == int(np.ceil((longer.t_end_s + cfg.tail_s) / walk.dt_s))
    assert walk.n_ticks > n_two and walk.log.capacity == walk.n_ticks
    # the log's plan rows are the new plan's, in the world frame (sole frames above its floor), written as
    # the walk reaches them (the track samples blocks of ticks)
    k = walk.n_ticks - 1
    assert np.isnan(walk.log.arrays["com_plan_w"][k]).all()
    walk.track.sample_to(walk.n_ticks)
    s = longer.sample(k * walk.dt_s)
    frame = walk.parts.frame
    np.testing.assert_allclose(walk.log.arrays["com_plan_w"][k], frame.point_to_world(s.com_w[0]), atol=1e-12)
    np.testing.assert_allclose(walk.log.arrays["left_foot_plan_w"][k],
                               frame.sole_frame_to_world(s.left_foot_pos_w[0]), atol=1e-12)
    walk.tick = 3  # inside an MPC period: the WBC references of its ticks are already made
    with pytest.raises(InvalidParameterError, match="tick"):
        walk.replace_plan(longer)
    with pytest.raises(InvalidParameterError, match="new_plan"):
        walk.replace_plan("a plan")


@pytest.mark.slow
def test_a_hook_runs_every_mpc_period_and_an_equal_replan_changes_nothing(talos):
    """A hook that swaps in a freshly made plan from the same inputs at t = 1 s leaves the walk bit for bit
    the same: the loop reads the plan only through the replaceable track."""
    cfg = WalkConfig(gait=GaitRequest(n_steps=2), tail_s=0.2)
    plain = run_walk(cfg, robot=talos)
    calls: list[int] = []

    def replan_once(walk, tick, state):
        calls.append(tick)
        if tick * walk.dt_s >= 1.0 and walk.plan is walk.parts.plan:
            start = walk.parts.start
            walk.replace_plan(plan(cfg.gait, walk.parts.geometry, left_foot_w=start.left_foot_w,
                                   right_foot_w=start.right_foot_w, com_w=start.com_plan, t0_s=cfg.settle_s))

    hooked = run_walk(cfg, robot=talos, hooks=[replan_once])
    mpc_every = round(cfg.mpc_period_s / cfg.sim.timestep_s)
    assert calls == list(range(0, len(plain.log["t_s"]), mpc_every))
    assert hooked.plan is not plain.plan
    for name, arr in plain.log.items():
        if not name.endswith("_us"):  # solve times are wall-clock
            np.testing.assert_array_equal(hooked.log[name], arr, err_msg=name)
