"""RobotModel: Talos from example-robot-data, limits, sole boxes, nominal posture, error paths."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from reference.errors import RobotModelError
from robots import ROBOT_CONFIGS, RobotConfig, load_robot

GRAVITY = 9.81


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def test_talos_dimensions(talos) -> None:
    assert talos.model.nq == 39 and talos.model.nv == 38
    assert len(talos.actuated_joint_names) == 32 == talos.tau_max.shape[0]
    assert talos.q_nominal.shape == (39,) and talos.v_max.shape == (38,)
    # quaternion x-first, unit norm
    assert np.linalg.norm(talos.q_nominal[3:7]) == pytest.approx(1.0, abs=1e-12)
    assert talos.urdf_path.is_file() and talos.box_urdf_path.is_file()


def test_actuated_names_follow_pinocchio_v_order(talos) -> None:
    for k, name in enumerate(talos.actuated_joint_names):
        joint = talos.model.joints[talos.model.getJointId(name)]
        assert joint.idx_v == 6 + k


def test_sole_box_from_box_urdf(talos) -> None:
    # talos_reduced_box.urdf: box 0.21 x 0.13 x 0.02 at z = -0.1 in leg_*_6_link, sole at z = -0.107
    assert talos.sole_half_length_m == pytest.approx(0.105)
    assert talos.sole_half_width_m == pytest.approx(0.065)
    np.testing.assert_allclose(talos.sole_center_offset_m, [0.0, 0.0, 0.007], atol=1e-12)
    assert talos.sole_contact_z_m == pytest.approx(-0.003, abs=1e-12)


def test_nominal_posture_puts_sole_boxes_on_the_floor(talos) -> None:
    data = talos.new_data()
    pin.framesForwardKinematics(talos.model, data, talos.q_nominal)
    bottom = talos.sole_contact_z_m
    for fid in (talos.left_sole_frame_id, talos.right_sole_frame_id):
        placement = data.oMf[fid]
        corners = [
            placement.act(np.array([sx * talos.sole_half_length_m, sy * talos.sole_half_width_m, bottom]))
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        zs = np.array([c[2] for c in corners])
        # the SRDF ankle angles tilt the soles by < 2 mrad: corners within 0.5 mm of the floor, none below
        assert zs.min() == pytest.approx(0.0, abs=1e-12)
        assert zs.max() < 5e-4
    assert talos.foot_separation_m == pytest.approx(0.17, abs=1e-3)


def test_mass_and_com_height(talos) -> None:
    # sum of the URDF link masses
    assert talos.mass_kg == pytest.approx(sum(i.mass for i in talos.model.inertias), rel=1e-12)
    assert 85.0 < talos.mass_kg < 100.0
    data = talos.new_data()
    com = pin.centerOfMass(talos.model, data, talos.q_nominal)
    assert talos.com_height_m == pytest.approx(com[2], abs=1e-12)
    assert 0.8 < talos.com_height_m < 0.95


def test_limits_are_consistent(talos) -> None:
    assert np.all(talos.q_min[7:] < talos.q_max[7:])
    assert np.all(talos.tau_max > 0) and np.all(talos.v_max[6:] > 0)
    inside = (talos.q_nominal[7:] >= talos.q_min[7:]) & (talos.q_nominal[7:] <= talos.q_max[7:])
    assert np.all(inside)


def test_legs_variant_locks_upper_body(talos) -> None:
    legs = load_robot("talos_legs")
    assert legs.model.nv == 6 + 12
    assert all(n.startswith("leg_") for n in legs.actuated_joint_names)
    # locking joints keeps the mass and the nominal CoM (upper body frozen at half-sitting)
    assert legs.mass_kg == pytest.approx(talos.mass_kg, rel=1e-12)
    assert legs.com_height_m == pytest.approx(talos.com_height_m, abs=1e-9)


def test_unknown_robot_names_known_ones() -> None:
    with pytest.raises(RobotModelError, match="known robots") as info:
        load_robot("atlas")
    for name in ROBOT_CONFIGS:
        assert name in str(info.value)


def test_missing_frame_names_existing_sole_frames() -> None:
    cfg = dataclasses.replace(ROBOT_CONFIGS["talos"], name="bad", left_sole_frame="left_foot_nope")
    with pytest.raises(RobotModelError, match="left_foot_nope") as info:
        load_robot(cfg)
    assert "left_sole_link" in str(info.value)


def test_missing_posture_and_files() -> None:
    cfg = dataclasses.replace(ROBOT_CONFIGS["talos"], posture_name="crouch")
    with pytest.raises(RobotModelError, match="half_sitting"):
        load_robot(cfg)
    cfg = dataclasses.replace(ROBOT_CONFIGS["talos"], urdf_file="talos_data/robots/nope.urdf")
    with pytest.raises(RobotModelError, match=r"nope\.urdf"):
        load_robot(cfg)
    cfg = dataclasses.replace(ROBOT_CONFIGS["talos_legs"], locked_joints=("elbow_joint",))
    with pytest.raises(RobotModelError, match="elbow_joint"):
        load_robot(cfg)


def test_urdf_that_does_not_load(tmp_path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot")
    cfg = RobotConfig(
        name="broken",
        urdf_file=str(bad),
        box_urdf_file=str(bad),
        srdf_file=str(ROBOT_CONFIGS["talos"].srdf_file),
        posture_name="half_sitting",
        left_sole_frame="l",
        right_sole_frame="r",
        package_dir=str(load_robot("talos").urdf_path.parents[2]),
    )
    with pytest.raises(RobotModelError, match=r"bad\.urdf"):
        load_robot(cfg)


def test_public_api_is_exported() -> None:
    import robots

    assert sorted(robots.__all__) == sorted(set(robots.__all__))
    for name in robots.__all__:
        assert getattr(robots, name) is not None
    for name in (
        "load_robot",
        "RobotModel",
        "RobotConfig",
        "ROBOT_CONFIGS",
        "Sim",
        "SimConfig",
        "RobotState",
    ):
        assert name in robots.__all__
    assert "ContactWrench" in robots.__all__ and "detect_fall" in robots.__all__


def test_mesh_dirs_resolve_visual_meshes(talos) -> None:
    geoms = pin.buildGeomFromUrdf(
        talos.model, str(talos.urdf_path), pin.GeometryType.VISUAL, package_dirs=list(talos.mesh_dirs)
    )
    assert geoms.ngeoms > 30
