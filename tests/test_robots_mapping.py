"""Pinocchio <-> MuJoCo agreement: the state mapping, kinematics, CoM, mass and mass matrix.

For random seeded (q, v), both models must give the same frame placements and velocities (soles,
hands), CoM, total mass and joint-space mass matrix, to 1e-6 (they come from the same URDF; only the
floating-base velocity convention and the joint order differ).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from _robot_helpers import pin_and_mujoco_at
from hypothesis import given, settings
from hypothesis import strategies as st

from reference.errors import InvalidParameterError
from robots import MjBuildConfig, StateMapping, build_mujoco, load_robot, rotation_from_quat_xyzw

TOL = 1e-6
N_SAMPLES = 5


@pytest.fixture(scope="module", params=["talos", "talos_legs", "talos_full"])
def pair(request):
    robot = load_robot(request.param)
    mj = build_mujoco(robot)
    mapping = StateMapping(mj.qpos_adr, mj.dof_adr, robot.nq, robot.nv)
    return robot, mj, mapping


def _random_state(robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = np.empty(robot.nq)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lo, hi = robot.q_min[7:], robot.q_max[7:]
    q[7:] = rng.uniform(lo, hi)
    v = rng.normal(0.0, 1.0, robot.nv)
    return q, v


def _frames(robot) -> list[str]:
    names = [robot.left_sole_frame, robot.right_sole_frame]
    names += [f for f in (robot.config.left_hand_frame, robot.config.right_hand_frame) if f]
    return names




def test_roundtrip_and_free_joint_conventions(pair) -> None:
    robot, _, mapping = pair
    rng = np.random.default_rng(1)
    q, v = _random_state(robot, rng)
    qpos = mapping.qpos_from_q(q)
    np.testing.assert_allclose(qpos[3:7], [q[6], q[3], q[4], q[5]])  # w-first in MuJoCo
    qvel = mapping.qvel_from_v(q, v)
    np.testing.assert_allclose(qvel[:3], rotation_from_quat_xyzw(q[3:7]) @ v[:3])  # world linear
    np.testing.assert_allclose(qvel[3:6], v[3:6])  # body angular in both
    np.testing.assert_allclose(mapping.q_from_qpos(qpos), q, atol=1e-15)
    np.testing.assert_allclose(mapping.v_from_qvel(q, qvel), v, atol=1e-12)
    np.testing.assert_allclose(mapping.velocity_map(q) @ v, qvel, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda x: np.linalg.norm(x) > 1e-3))
def test_rotation_matches_pinocchio(quat: list[float]) -> None:
    quat_xyzw = np.array(quat) / np.linalg.norm(quat)
    expected = pin.Quaternion(quat_xyzw[3], *quat_xyzw[:3]).matrix()
    np.testing.assert_allclose(rotation_from_quat_xyzw(quat_xyzw), expected, atol=1e-12)


def test_frame_placements_and_velocities_agree(pair) -> None:
    robot, mj, mapping = pair
    rng = np.random.default_rng(2)
    for _ in range(N_SAMPLES):
        q, v = _random_state(robot, rng)
        data, mjd = pin_and_mujoco_at(robot, mj, mapping, q, v)
        for name in _frames(robot):
            fid = robot.model.getFrameId(name)
            bid = mj.model.body(name).id
            np.testing.assert_allclose(mjd.xpos[bid], data.oMf[fid].translation, atol=TOL, err_msg=name)
            np.testing.assert_allclose(
                mjd.xmat[bid].reshape(3, 3), data.oMf[fid].rotation, atol=TOL, err_msg=name
            )
            vel = pin.getFrameVelocity(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            res = np.zeros(6)  # MuJoCo: [angular, linear] at the body frame origin, world axes
            mujoco.mj_objectVelocity(mj.model, mjd, mujoco.mjtObj.mjOBJ_XBODY, bid, res, 0)
            np.testing.assert_allclose(res[3:], vel.linear, atol=TOL, err_msg=name)
            np.testing.assert_allclose(res[:3], vel.angular, atol=TOL, err_msg=name)


def test_mass_com_and_mass_matrix_agree(pair) -> None:
    robot, mj, mapping = pair
    rng = np.random.default_rng(3)
    mass_mj = float(mj.model.body_subtreemass[mj.base_body_id])
    assert mass_mj == pytest.approx(robot.mass_kg, rel=1e-9)
    for _ in range(N_SAMPLES):
        q, v = _random_state(robot, rng)
        data, mjd = pin_and_mujoco_at(robot, mj, mapping, q, v)
        com = pin.centerOfMass(robot.model, data, q)
        np.testing.assert_allclose(mjd.subtree_com[mj.base_body_id], com, atol=TOL)
        m_pin = pin.crba(robot.model, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        m_mj = np.zeros((robot.nv, robot.nv))
        mujoco.mj_fullM(mj.model, mjd, m_mj)
        t = mapping.velocity_map(q)
        np.testing.assert_allclose(t.T @ m_mj @ t, m_pin, atol=TOL)


def test_armature_appears_on_the_joint_diagonal_only() -> None:
    robot = load_robot("talos_legs")
    mj = build_mujoco(robot, MjBuildConfig(joint_armature=0.1))
    mapping = StateMapping(mj.qpos_adr, mj.dof_adr, robot.nq, robot.nv)
    q, v = _random_state(robot, np.random.default_rng(4))
    data, mjd = pin_and_mujoco_at(robot, mj, mapping, q, v)
    m_pin = pin.crba(robot.model, data, q)
    m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
    m_mj = np.zeros((robot.nv, robot.nv))
    mujoco.mj_fullM(mj.model, mjd, m_mj)
    t = mapping.velocity_map(q)
    expected = m_pin + np.diag(np.r_[np.zeros(6), np.full(robot.nu, 0.1)])
    np.testing.assert_allclose(t.T @ m_mj @ t, expected, atol=TOL)


def test_bad_state_vectors_are_rejected(pair) -> None:
    robot, _, mapping = pair
    q = robot.q_nominal.copy()
    with pytest.raises(InvalidParameterError, match="q"):
        mapping.qpos_from_q(q[:-1])
    q[8] = np.nan
    with pytest.raises(InvalidParameterError, match="NaN"):
        mapping.qpos_from_q(q)
    q = robot.q_nominal.copy()
    q[3:7] = 0.0
    with pytest.raises(InvalidParameterError, match="quaternion"):
        mapping.qpos_from_q(q)
    with pytest.raises(InvalidParameterError, match="v"):
        mapping.qvel_from_v(robot.q_nominal, np.zeros(robot.nv + 1))
