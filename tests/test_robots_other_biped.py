"""A biped other than Talos needs only a RobotConfig: a toy 2 x 3-joint URDF + SRDF written here."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from _robot_helpers import pin_and_mujoco_at

from reference.errors import RobotModelError
from robots import RobotConfig, Sim, StateMapping, build_mujoco, load_robot

LINK_MASS_KG = 2.0
FOOT_SIZE_M = (0.2, 0.1, 0.02)


def _inertial(mass: float, half: float) -> str:
    i = mass * half**2 / 3.0
    return (
        f'<inertial><origin xyz="0 0 {-half}"/><mass value="{mass}"/>'
        f'<inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i / 10}"/></inertial>'
    )


def _leg(side: str, y: float) -> str:
    sx, sy, sz = FOOT_SIZE_M
    joints = ""
    parent = "pelvis"
    for k, (child, z) in enumerate(((f"{side}_thigh", 0.0), (f"{side}_shin", -0.4), (f"{side}_foot", -0.4))):
        origin = f'<origin xyz="0 {y if k == 0 else 0} {z}"/>'
        joints += (
            f'<joint name="{side}_j{k}" type="revolute">{origin}<parent link="{parent}"/>'
            f'<child link="{child}"/><axis xyz="0 1 0"/>'
            f'<limit lower="-2" upper="2" effort="300" velocity="10"/></joint>'
        )
        parent = child
    links = "".join(
        f'<link name="{side}_{n}">{_inertial(LINK_MASS_KG, 0.2)}</link>' for n in ("thigh", "shin")
    )
    links += (
        f'<link name="{side}_foot">{_inertial(1.0, 0.02)}<collision><origin xyz="0.03 0 -0.05"/>'
        f'<geometry><box size="{sx} {sy} {sz}"/></geometry></collision></link>'
        f'<link name="{side}_sole"/>'
        f'<joint name="{side}_sole_fix" type="fixed"><origin xyz="0 0 -0.06"/>'
        f'<parent link="{side}_foot"/><child link="{side}_sole"/></joint>'
    )
    return joints + links


@pytest.fixture(scope="module")
def toy_config(tmp_path_factory) -> RobotConfig:
    root = tmp_path_factory.mktemp("toy")
    urdf = (
        '<robot name="toy"><link name="pelvis">'
        '<inertial><mass value="10"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>'
        '</inertial><collision><geometry><box size="0.2 0.3 0.1"/></geometry></collision></link>'
        f"{_leg('left', 0.1)}{_leg('right', -0.1)}</robot>"
    )
    (root / "toy.urdf").write_text(urdf)
    values = {"j0": -0.3, "j1": 0.6, "j2": -0.3}
    srdf = '<robot name="toy"><group_state name="crouch" group="all">'
    srdf += "".join(
        f'<joint name="{s}_{j}" value="{v}"/>' for s in ("left", "right") for j, v in values.items()
    )
    srdf += "</group_state></robot>"
    (root / "toy.srdf").write_text(srdf)
    return RobotConfig(
        name="toy",
        urdf_file="toy.urdf",
        box_urdf_file="toy.urdf",
        srdf_file="toy.srdf",
        posture_name="crouch",
        left_sole_frame="left_sole",
        right_sole_frame="right_sole",
        package_dir=str(root),
    )


def test_toy_biped_loads_from_config_only(toy_config) -> None:
    robot = load_robot(toy_config)
    assert robot.nv == 6 + 6 and robot.nu == 6
    assert robot.mass_kg == pytest.approx(10.0 + 2 * (2 * LINK_MASS_KG + 1.0))
    assert robot.sole_half_length_m == pytest.approx(FOOT_SIZE_M[0] / 2)
    assert robot.sole_half_width_m == pytest.approx(FOOT_SIZE_M[1] / 2)
    np.testing.assert_allclose(robot.sole_center_offset_m, [0.03, 0.0, 0.01], atol=1e-12)
    assert robot.foot_separation_m == pytest.approx(0.2)
    np.testing.assert_allclose(robot.tau_max, 300.0)
    # crouch: hip -0.3, knee 0.6, ankle -0.3 keeps the foot level; boxes rest on z = 0
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.q_nominal)
    sole_z = data.oMf[robot.left_sole_frame_id].translation[2]
    assert sole_z + robot.sole_contact_z_m == pytest.approx(0.0, abs=1e-12)


def test_toy_biped_mujoco_agrees_with_pinocchio(toy_config) -> None:
    robot = load_robot(toy_config)
    mj = build_mujoco(robot)
    mapping = StateMapping(mj.qpos_adr, mj.dof_adr, robot.nq, robot.nv)
    rng = np.random.default_rng(5)
    q = robot.q_nominal.copy()
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(-1.0, 1.0, robot.nu)
    v = rng.normal(size=robot.nv)
    data, mjd = pin_and_mujoco_at(robot, mj, mapping, q, v)
    for frame in (robot.left_sole_frame, robot.right_sole_frame):
        bid = mj.model.body(frame).id
        np.testing.assert_allclose(
            mjd.xpos[bid], data.oMf[robot.model.getFrameId(frame)].translation, atol=1e-9
        )
    m_pin = pin.crba(robot.model, data, q)
    m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
    m_mj = np.zeros((robot.nv, robot.nv))
    mujoco.mj_fullM(mj.model, mjd, m_mj)
    t = mapping.velocity_map(q)
    np.testing.assert_allclose(t.T @ m_mj @ t, m_pin, atol=1e-9)
    sim = Sim(robot)
    for _ in range(10):  # boxes start exactly on the floor: touching once gravity presses them in
        sim.step(np.zeros(robot.nu))
    state = sim.state()
    assert state.left_wrench.in_contact and state.right_wrench.in_contact
    assert state.other_contacts == 0


def test_sole_frame_without_a_box_is_reported(toy_config, tmp_path) -> None:
    import dataclasses
    from pathlib import Path

    text = (Path(toy_config.package_dir) / "toy.urdf").read_text()
    sx, sy, sz = FOOT_SIZE_M
    (tmp_path / "nobox.urdf").write_text(
        text.replace(f'<box size="{sx} {sy} {sz}"/>', '<sphere radius="0.05"/>')
    )
    (tmp_path / "toy.srdf").write_text((Path(toy_config.package_dir) / "toy.srdf").read_text())
    cfg = dataclasses.replace(
        toy_config, urdf_file="nobox.urdf", box_urdf_file="nobox.urdf", package_dir=str(tmp_path)
    )
    with pytest.raises(RobotModelError, match="no box collision") as info:
        load_robot(cfg)
    assert "left_sole" in str(info.value)
