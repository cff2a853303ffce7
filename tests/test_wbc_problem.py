"""The whole-body QP's matrices: fixed pattern, optimum residuals, cone membership, bad input, fallbacks."""

from __future__ import annotations

import dataclasses

import numpy as np
import osqp
import pinocchio as pin
import pytest
from wbc_scenarios import standing_pose, standing_reference

from controller.wbc import Wbc, WbcCommand, WbcConfig, WbcReference
from controller.wbc.cone import cone_violation
from controller.wbc.wbc import RELAXED_STATUS
from reference.errors import InvalidParameterError, RobotModelError, SolverError
from robots import ContactWrench, RobotState, load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("talos")


@pytest.fixture(scope="module")
def pose(robot):
    return standing_pose(robot)


def _contact(on: bool) -> ContactWrench:
    w = ContactWrench.zero()
    return dataclasses.replace(w, in_contact=on, normal_force_n=400.0 if on else 0.0)


def _state(robot, *, seed=None, t_s=0.0, left=True, right=True, v_scale=0.2) -> RobotState:
    q = robot.q_nominal.copy()
    v = np.zeros(robot.nv)
    if seed is not None:
        rng = np.random.default_rng(seed)
        q = pin.integrate(robot.model, q, rng.normal(scale=0.05, size=robot.nv))
        v = rng.normal(scale=v_scale, size=robot.nv)
    return RobotState(t_s, q, v, _contact(left), _contact(right), 0)


def _tight_solve(mats):
    solver = osqp.OSQP()
    solver.setup(
        mats.P, mats.q, mats.A, mats.l, mats.u,
        eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True, verbose=False,
    )  # fmt: skip
    res = solver.solve(raise_error=False)
    assert res.info.status_val == osqp.SolverStatus.OSQP_SOLVED, res.info.status
    return res.x


def _dense_pattern(mat) -> np.ndarray:
    pattern = np.zeros(mat.shape, dtype=bool)
    coo = mat.tocoo()
    pattern[coo.row, coo.col] = True
    return pattern


@pytest.mark.parametrize("seed", [0, 1])
def test_optimum_satisfies_dynamics_and_every_cone(robot, pose, seed):
    wbc = Wbc(robot)
    ref = standing_reference(pose, com_offset=(np.array([0.01, -0.02, 0.0]), np.zeros(3), np.zeros(3)))
    state = _state(robot, seed=seed)
    mats = wbc.build_problem(state, ref)
    x = _tight_solve(mats)
    lay = mats.layout
    ax = mats.A @ x
    assert np.max(np.abs(ax[lay.dynamics] - mats.l[lay.dynamics])) < 1e-6
    assert np.max(np.abs(ax[lay.contact_left] - mats.l[lay.contact_left])) < 1e-6
    for w_slice in (lay.wrench_left, lay.wrench_right):
        assert cone_violation(wbc.cone_face_matrix, x[w_slice]) < 1e-6
        assert x[w_slice][2] >= wbc.config.min_normal_force_n - 1e-6
    # the full rigid-body dynamics with the eliminated torques (Pinocchio's RNEA as the judge)
    terms_q, terms_v = state.q, state.v
    v_dot = x[lay.v_dot]
    jl = pin.computeFrameJacobian(robot.model, robot.new_data(), terms_q, robot.left_sole_frame_id, pin.LOCAL)
    jr = pin.computeFrameJacobian(
        robot.model, robot.new_data(), terms_q, robot.right_sole_frame_id, pin.LOCAL
    )
    contact = jl.T @ x[lay.wrench_left] + jr.T @ x[lay.wrench_right]
    rnea = pin.rnea(robot.model, robot.new_data(), terms_q, terms_v, v_dot)
    assert np.max(np.abs(rnea[:6] - contact[:6])) < 1e-6
    tau = rnea[6:] - contact[6:]
    assert np.all(np.abs(tau) <= robot.tau_max + 1e-6)


def test_step_command_is_dynamically_consistent_and_in_the_cones(robot, pose):
    wbc = Wbc(robot)
    state = _state(robot, seed=3)
    cmd = wbc.step(state, standing_reference(pose))
    assert isinstance(cmd, WbcCommand) and cmd.ok and cmd.status == "solved"
    assert cmd.tau.shape == (robot.nu,) and cmd.v_dot.shape == (robot.nv,)
    rnea = pin.rnea(robot.model, robot.new_data(), state.q, state.v, cmd.v_dot)
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, state.q)
    contact = np.zeros(robot.nv)
    for fid, wrench_w in (
        (robot.left_sole_frame_id, cmd.wrench_left),
        (robot.right_sole_frame_id, cmd.wrench_right),
    ):
        rot = data.oMf[fid].rotation
        w_local = np.concatenate((rot.T @ wrench_w[:3], rot.T @ wrench_w[3:]))
        assert cone_violation(wbc.cone_face_matrix, w_local) < 1e-9 * np.linalg.norm(w_local)
        contact += (
            pin.computeFrameJacobian(robot.model, robot.new_data(), state.q, fid, pin.LOCAL).T @ w_local
        )
    residual = rnea - contact
    residual[6:] -= cmd.tau
    assert np.max(np.abs(residual)) < 1e-6
    assert cmd.dynamics_residual < 1e-6
    # Newton: the contact forces (world) accelerate the CoM against gravity, m (c_ddot + g) = sum f
    pin.centerOfMass(robot.model, data, state.q, state.v, cmd.v_dot)
    gravity = -robot.model.gravity.linear
    newton = robot.mass_kg * (data.acom[0] + gravity)
    np.testing.assert_allclose(
        cmd.wrench_left[:3] + cmd.wrench_right[:3], newton, atol=1e-6 * np.abs(newton).max()
    )


def test_sparsity_pattern_is_fixed_across_states_and_contacts(robot, pose):
    wbc = Wbc(robot)
    first = wbc.build_problem(_state(robot, seed=0), standing_reference(pose))
    p_pat, a_pat = _dense_pattern(first.P), _dense_pattern(first.A)
    cases = [
        (dict(seed=1, t_s=0.001), dict(left_contact=False)),
        (dict(seed=2, t_s=0.2, left=False), dict(left_contact=False, left_foot_lift_m=0.05)),
        (dict(seed=4, t_s=0.4), dict(right_contact=False)),
        (dict(seed=5, t_s=0.6, right=False), dict(right_contact=False, right_foot_lift_m=0.05)),
    ]
    for state_kw, ref_kw in cases:
        mats = wbc.build_problem(_state(robot, **state_kw), standing_reference(pose, **ref_kw))
        np.testing.assert_array_equal(mats.P.indices, first.P.indices)
        np.testing.assert_array_equal(mats.P.indptr, first.P.indptr)
        np.testing.assert_array_equal(mats.A.indices, first.A.indices)
        np.testing.assert_array_equal(mats.A.indptr, first.A.indptr)
        # nothing non-zero lives outside the fixed pattern
        assert not np.any((wbc.builder.A != 0) & ~a_pat)
        assert not np.any((np.triu(wbc.builder.P) != 0) & ~p_pat)


def test_swing_foot_wrench_is_bounded_to_zero_and_its_equality_relaxed(robot, pose):
    wbc = Wbc(robot, WbcConfig(contact_ramp_s=0.01))
    wbc.build_problem(_state(robot), standing_reference(pose))
    for k in range(1, 15):  # 14 ms > ramp: the left foot has become a swing foot
        mats = wbc.build_problem(_state(robot, t_s=k * 1e-3), standing_reference(pose, left_contact=False))
    lay = mats.layout
    assert mats.l[lay.normal_left][0] == 0.0 and mats.u[lay.normal_left][0] == 0.0
    assert np.all(np.isinf(mats.l[lay.contact_left])) and np.all(np.isinf(mats.u[lay.contact_left]))
    assert np.all(mats.l[lay.contact_right] == mats.u[lay.contact_right])
    x = _tight_solve(mats)
    assert np.max(np.abs(x[lay.wrench_left])) < 1e-6
    assert x[lay.wrench_right][2] == pytest.approx(robot.mass_kg * 9.81, rel=0.15)


def test_ramp_bounds_normal_force_during_unloading(robot, pose):
    cfg = WbcConfig(contact_ramp_s=0.02)
    wbc = Wbc(robot, cfg)
    wbc.build_problem(_state(robot), standing_reference(pose))
    mats = wbc.build_problem(_state(robot, t_s=0.005), standing_reference(pose, left_contact=False))
    upper = mats.u[mats.layout.normal_left][0]
    assert upper == pytest.approx((1 - 0.005 / 0.02) * cfg.max_normal_force_n)
    x = _tight_solve(mats)
    assert x[mats.layout.wrench_left][2] <= upper + 1e-6


def test_failed_solve_holds_last_good_command_and_counts(robot, pose):
    wbc = Wbc(robot)
    good = wbc.step(_state(robot), standing_reference(pose))
    assert good.ok
    # velocities so large that Coriolis torques exceed every torque limit: infeasible
    wild = _state(robot, seed=7, t_s=0.001, v_scale=200.0)
    cmd = wbc.step(wild, standing_reference(pose))
    assert not cmd.ok and cmd.n_failures == 1 and "held" in cmd.status
    np.testing.assert_array_equal(cmd.tau, good.tau)
    again = wbc.step(_state(robot, t_s=0.002), standing_reference(pose))
    assert again.ok and again.n_failures == 1


def test_infeasible_joint_dampers_are_relaxed_before_holding(robot, pose):
    """Leg joints beyond their speed limits (as after a touchdown impact in a push recovery): the
    velocity dampers ask for decelerations that the stance contacts and the torque limits cannot give, so
    the tick is infeasible; solved again without the dampers it gives a fresh command (torques inside
    their limits, the floating-base dynamics held) instead of the stale one, which is what
    relax_joint_limits_on_failure=False still does."""
    rng = np.random.default_rng(1)
    v = np.zeros(robot.nv)
    v_max = robot.model.velocityLimit[6:18]
    v[6:18] = rng.choice([-1.0, 1.0], 12) * rng.uniform(1.2, 2.5, 12) * v_max
    fast = RobotState(0.001, robot.q_nominal.copy(), v, _contact(True), _contact(True), 0)
    commands = {}
    for relax in (True, False):
        wbc = Wbc(robot, WbcConfig(relax_joint_limits_on_failure=relax))
        good = wbc.step(_state(robot), standing_reference(pose))
        commands[relax] = (good, wbc.step(fast, standing_reference(pose)), wbc)
    good, cmd, wbc = commands[True]
    assert cmd.ok and cmd.status == RELAXED_STATUS and wbc.n_relaxed == 1 and wbc.n_failures == 0
    assert not np.array_equal(cmd.tau, good.tau)
    assert np.all(np.abs(cmd.tau) <= robot.tau_max + 1e-6)
    assert cmd.dynamics_residual < 1e-6
    assert np.max(np.abs(cmd.v_dot[6:])) <= wbc.config.max_joint_acceleration + 1e-6
    good, held, wbc = commands[False]
    assert not held.ok and "primal infeasible" in held.status and wbc.n_relaxed == 0
    np.testing.assert_array_equal(held.tau, good.tau)


def test_first_tick_failure_raises_solver_error(robot, pose):
    wbc = Wbc(robot)
    with pytest.raises(SolverError):
        wbc.step(_state(robot, seed=7, v_scale=200.0), standing_reference(pose))


def test_bad_state_and_reference_are_rejected_by_name(robot, pose):
    wbc = Wbc(robot)
    good = _state(robot)
    q_nan = good.q.copy()
    q_nan[9] = np.nan
    with pytest.raises(InvalidParameterError, match=r"state\.q"):
        wbc.step(dataclasses.replace(good, q=q_nan), standing_reference(pose))
    with pytest.raises(InvalidParameterError, match=r"state\.v"):
        wbc.step(dataclasses.replace(good, v=np.zeros(5)), standing_reference(pose))
    q_bad_quat = good.q.copy()
    q_bad_quat[3:7] = 0.0
    with pytest.raises(InvalidParameterError, match="quaternion"):
        wbc.step(dataclasses.replace(good, q=q_bad_quat), standing_reference(pose))
    with pytest.raises(InvalidParameterError, match="com_pos_w"):
        WbcReference(com_pos_w=[0, 0, np.nan], left_foot_pos_w=np.zeros(3), right_foot_pos_w=np.zeros(3))
    with pytest.raises(InvalidParameterError, match="left_foot_pos_w"):
        WbcReference(com_pos_w=np.zeros(3), left_foot_pos_w=np.zeros(2), right_foot_pos_w=np.zeros(3))
    with pytest.raises(InvalidParameterError, match="left_liftoff_in_s"):
        WbcReference(
            com_pos_w=np.zeros(3),
            left_foot_pos_w=np.zeros(3),
            right_foot_pos_w=np.zeros(3),
            left_liftoff_in_s=-1.0,
        )
    with pytest.raises(InvalidParameterError, match="ref"):
        wbc.step(good, {"com_pos_w": np.zeros(3)})


def test_unknown_torso_frame_and_bad_config_are_rejected(robot):
    with pytest.raises(RobotModelError, match="no_such_link"):
        Wbc(robot, torso_frame="no_such_link")
    with pytest.raises(InvalidParameterError) as err:
        Wbc(robot, {"com_kp": 1.0})
    assert err.value.name == "config"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("com_kp", -1.0),
        ("contact_ramp_s", 0.0),
        ("friction_coefficient", float("nan")),
        ("min_normal_force_n", 5e3),
    ],
)
def test_bad_config_is_rejected_by_name(field, value):
    with pytest.raises(InvalidParameterError) as err:
        WbcConfig(**{field: value})
    assert err.value.name == field


def test_torso_yaw_defaults_to_mean_feet_yaw():
    ref = WbcReference(
        com_pos_w=np.zeros(3), left_foot_pos_w=np.zeros(3), right_foot_pos_w=np.zeros(3),
        left_foot_yaw_rad=np.pi - 0.1, right_foot_yaw_rad=-np.pi + 0.3,
    )  # fmt: skip
    assert ref.torso_yaw == pytest.approx(np.pi + 0.1 - 2 * np.pi)
