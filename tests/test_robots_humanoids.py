"""iCub and the Unitree G1 from example-robot-data through the same stack: config-given soles, levelled
postures (iCub's SRDF, the G1's joint values), an upright torso frame, armature, MuJoCo agreeing with
Pinocchio, standing under the whole-body QP and a short walk each."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from _robot_helpers import pin_and_mujoco_at

from controller.walk import WalkConfig, run_walk, summarize
from controller.walk.config import with_robot_defaults
from controller.wbc import WbcConfig
from reference.errors import InvalidParameterError, RobotModelError
from robots import ROBOT_CONFIGS, Sim, StateMapping, build_mujoco, load_robot
from robots.gait import default_gait, default_step_adaptation, froude_number

HUMANOIDS = ("icub", "g1")


@pytest.fixture(scope="module")
def icub():
    return load_robot("icub")


@pytest.fixture(scope="module")
def g1():
    return load_robot("g1")


def test_g1_model_from_its_config(g1) -> None:
    assert g1.nu == 15 and g1.srdf_path is None  # 29 joints, arms and wrists (14) locked; no SRDF
    assert g1.mass_kg == pytest.approx(33.34, abs=0.01)  # the URDF's mass with the arms
    # the sole: the rectangle of the four contact spheres' centres, on the plane of their bottoms
    frame = g1.model.frames[g1.left_sole_frame_id]
    parent = g1.model.frames[g1.model.getFrameId("left_ankle_roll_link")]
    in_parent = parent.placement.inverse() * frame.placement
    np.testing.assert_allclose(in_parent.translation, [0.035, 0.0, -0.035], atol=1e-12)
    assert (2 * g1.sole_half_length_m, 2 * g1.sole_half_width_m) == pytest.approx((0.17, 0.05))
    # knees bent as configured, then levelled: still bent
    knee = g1.model.joints[g1.model.getJointId("left_knee_joint")].idx_q
    assert 0.3 < g1.q_nominal[knee] < 0.9


def test_armature_is_in_both_models(g1) -> None:
    mj = build_mujoco(g1)
    np.testing.assert_allclose(mj.model.dof_armature[mj.dof_adr], g1.model.armature[6:], atol=0)
    assert np.all(g1.model.armature[6:] == pytest.approx(0.01))


def test_icub_model_from_its_config(icub) -> None:
    assert icub.nu == 15  # 29 joints of icub_reduced, arms (14) locked
    assert 25.0 < icub.mass_kg < 35.0  # the URDF's 28.3 kg (the head and hands carry little)
    sole = ROBOT_CONFIGS["icub"].sole
    assert icub.sole_half_length_m == pytest.approx(sole.length_m / 2)
    assert icub.sole_half_width_m == pytest.approx(sole.width_m / 2)
    assert icub.sole_contact_z_m == pytest.approx(0.0, abs=1e-12)  # the generated frame is on the plane
    assert 0.40 < icub.com_height_m < 0.55


@pytest.mark.parametrize("name", HUMANOIDS)
def test_nominal_posture_is_level_with_the_com_over_the_feet(name) -> None:
    icub = load_robot(name)
    data = icub.new_data()
    pin.framesForwardKinematics(icub.model, data, icub.q_nominal)
    left, right = data.oMf[icub.left_sole_frame_id], data.oMf[icub.right_sole_frame_id]
    for sole in (left, right):
        np.testing.assert_allclose(sole.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-9)  # flat
        assert sole.translation[2] == pytest.approx(0.0, abs=1e-9)  # on the floor
    com = pin.centerOfMass(icub.model, data, icub.q_nominal)
    np.testing.assert_allclose(com[:2], 0.5 * (left.translation[:2] + right.translation[:2]), atol=1e-9)
    # the torso frame (iCub: the upright one added on the chest) has the soles' heading (x forward, z up)
    torso = data.oMf[icub.model.getFrameId(ROBOT_CONFIGS[name].torso_frame)]
    np.testing.assert_allclose(torso.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-6)
    assert torso.rotation[0, 0] > 0.99


def test_pelvis_task_acts_on_the_upright_frame_on_icubs_base(icub) -> None:
    # iCub's root_link has x backward at the nominal posture; the pelvis task's frame is the upright one
    # added on it, with the soles' heading (x forward, z up), and the G1 keeps its base frame
    from controller.wbc.tasks.defaults import base_frame, default_tasks

    data = icub.new_data()
    pin.framesForwardKinematics(icub.model, data, icub.q_nominal)
    root = data.oMf[icub.model.getFrameId(base_frame(icub.model))].rotation
    upright = data.oMf[icub.model.getFrameId(ROBOT_CONFIGS["icub"].pelvis_frame)].rotation
    assert root[0, 0] < -0.99  # the base frame points backward
    np.testing.assert_allclose(upright[:, 2], [0.0, 0.0, 1.0], atol=1e-6)
    assert upright[0, 0] > 0.99
    frames = {getattr(task, "frame", None) for task in default_tasks(icub)}
    assert ROBOT_CONFIGS["icub"].pelvis_frame in frames
    g1 = load_robot("g1")
    assert base_frame(g1.model) in {getattr(task, "frame", None) for task in default_tasks(g1)}


@pytest.mark.parametrize("name", HUMANOIDS)
def test_mujoco_agrees_with_pinocchio(name) -> None:
    icub = load_robot(name)
    mj = build_mujoco(icub)
    mapping = StateMapping(mj.qpos_adr, mj.dof_adr, icub.nq, icub.nv)
    rng = np.random.default_rng(3)
    q = icub.q_nominal.copy()
    q[7:] += rng.uniform(-0.2, 0.2, icub.nu)
    v = rng.normal(size=icub.nv)
    data, mjd = pin_and_mujoco_at(icub, mj, mapping, q, v)
    for fid, bid in ((icub.left_sole_frame_id, mj.left_sole_body_id),
                     (icub.right_sole_frame_id, mj.right_sole_body_id)):
        np.testing.assert_allclose(mjd.xpos[bid], data.oMf[fid].translation, atol=1e-9)
        np.testing.assert_allclose(mjd.xmat[bid].reshape(3, 3), data.oMf[fid].rotation, atol=1e-9)
    np.testing.assert_allclose(mjd.subtree_com[0], pin.centerOfMass(icub.model, data, q), atol=1e-9)
    assert float(mj.model.body_mass.sum()) == pytest.approx(icub.mass_kg, abs=1e-9)


def test_robot_overrides_keep_what_the_user_set() -> None:
    overrides = ROBOT_CONFIGS["icub"].wbc_overrides
    assert with_robot_defaults(WbcConfig(), overrides).cop_margin_m == pytest.approx(0.008)
    assert with_robot_defaults(WbcConfig(cop_margin_m=0.02), overrides).cop_margin_m == pytest.approx(0.02)
    with pytest.raises(InvalidParameterError, match="no_such_field"):
        with_robot_defaults(WbcConfig(), (("no_such_field", 1.0),))


def test_default_gait_follows_the_froude_rule(icub) -> None:
    gait = default_gait(icub)
    froude = gait.speed_mps**2 / (9.81 * icub.com_height_m)
    assert froude == pytest.approx(ROBOT_CONFIGS["icub"].gait.froude_number, rel=0.05)  # speed to 1 cm/s
    assert gait.step_width_m == pytest.approx(0.12)
    assert default_gait(icub, speed_mps=0.2).speed_mps == pytest.approx(0.2)
    talos = default_gait(load_robot("talos"))
    assert (talos.speed_mps, talos.step_length_m, talos.swing_height_m) == (0.4, 0.25, 0.05)
    # the start lean and the stop's ramp come from the config: Talos leans (1 cm), iCub starts from rest;
    # a config's own ramp_down_steps wins over ramp_steps for the stop only
    assert (talos.start_liftoff_mos_m, default_gait(icub).start_liftoff_mos_m) == (0.01, None)
    gait_cfg = dataclasses.replace(ROBOT_CONFIGS["icub"].gait, ramp_steps=2, ramp_down_steps=3)
    config = dataclasses.replace(icub.config, gait=gait_cfg)
    slow_stop = default_gait(dataclasses.replace(icub, config=config))
    assert (slow_stop.ramp_up_steps, slow_stop.ramp_down_steps) == (2, 3)
    with pytest.raises(InvalidParameterError, match="ramp_down_steps"):
        dataclasses.replace(gait_cfg, ramp_down_steps=0)


def test_icubs_knees_are_kept_bent_by_the_controller_only(icub) -> None:
    """The config's controller range (knees <= -0.05 rad) is the RobotModel's q_max, inside the URDF's
    0.40 rad, which the Pinocchio model and the MuJoCo test bed keep; bad ranges are refused by name."""
    model = icub.model
    for joint in ("l_knee", "r_knee"):
        iq = model.joints[model.getJointId(joint)].idx_q
        assert icub.q_max[iq] == pytest.approx(-0.05)
        assert model.upperPositionLimit[iq] == pytest.approx(0.4014, abs=1e-4)  # the URDF's, untouched
        assert icub.q_min[iq] == model.lowerPositionLimit[iq]
        assert icub.q_min[iq] < icub.q_nominal[iq] < icub.q_max[iq]
    others = [i for i in range(7, icub.nq) if icub.q_max[i] != model.upperPositionLimit[i]]
    assert len(others) == 2  # the two knees and nothing else
    cfg = ROBOT_CONFIGS["icub"]
    with pytest.raises(RobotModelError, match="no_knee"):
        load_robot(dataclasses.replace(cfg, controller_joint_limits_rad=(("no_knee", None, -0.05),)))
    with pytest.raises(RobotModelError, match=r"l_knee.*nominal"):  # the nominal -0.2 rad outside the range
        load_robot(dataclasses.replace(cfg, controller_joint_limits_rad=(("l_knee", None, -0.3),)))


def test_brisk_walks_adapt_footsteps_by_default(icub, g1) -> None:
    """iCub adapts its footsteps from Froude number 0.03 on (0.374 m/s at l = 0.478 m), unless told not
    to; the G1 (no threshold) walks on fixed footsteps at every speed."""
    from controller.cli import _config_from_args, build_parser

    assert froude_number(icub, 0.53) == pytest.approx(0.53**2 / (9.81 * icub.com_height_m))
    assert [default_step_adaptation(icub, v) for v in (0.31, 0.37, 0.38, 0.53)] == [False, False, True, True]
    assert not default_step_adaptation(g1, 0.63)
    parser = build_parser()
    adapted = [_config_from_args(parser.parse_args(["walk", "--robot", "icub", *extra]))[0].step_adaptation
               for extra in ((), ("--speed", "0.5"), ("--speed", "0.5", "--no-step-adaptation"),
                             ("--step-adaptation",))]
    assert adapted == [False, True, False, True]


def test_bad_sole_parent_is_named() -> None:
    import dataclasses

    cfg = ROBOT_CONFIGS["icub"]
    bad = dataclasses.replace(cfg, sole=dataclasses.replace(cfg.sole, left_parent_frame="no_foot"))
    with pytest.raises(RobotModelError, match="no_foot"):
        load_robot(bad)
    with pytest.raises(InvalidParameterError, match="sole"):
        dataclasses.replace(cfg, sole=None)  # no box URDF either


@pytest.mark.slow
@pytest.mark.parametrize("name", HUMANOIDS)
def test_stands_under_the_whole_body_qp(name) -> None:
    from wbc_scenarios import run_closed_loop, standing_pose, standing_reference

    from controller.wbc import Wbc

    icub = load_robot(name)
    sim = Sim(icub)
    sim.reset(icub.q_nominal.copy())
    wbc = Wbc(icub, with_robot_defaults(WbcConfig(), icub.config.wbc_overrides))
    pose = standing_pose(icub)
    ref = standing_reference(pose)
    result = run_closed_loop(icub, sim, wbc, lambda t: ref, 1.0)
    assert not result.fell and result.n_failures == 0
    assert result.com_error_m.max() < 3e-3  # 0.44 mm (iCub) and 1.3 mm (G1) measured
    assert np.all(np.abs(result.tau) <= icub.tau_max + 1e-9)


@pytest.mark.slow
# the G1's 4-step walk, the same checks: notebook 05 (tests/test_notebooks.py)
@pytest.mark.parametrize("name", ["icub"])
def test_walks_four_steps_in_mujoco(name) -> None:
    robot = load_robot(name)
    result = run_walk(WalkConfig(robot=name, gait=default_gait(robot, n_steps=4)))
    summary = summarize(result)
    assert not result.fell, result.fall_reason
    assert summary.steps_completed == 4
    assert summary.final_position_error_m <= 0.03
    assert summary.max_foot_slip_m <= 0.005


def test_unknown_posture_joint_is_named() -> None:
    import dataclasses

    cfg = dataclasses.replace(ROBOT_CONFIGS["g1"], posture_joints_rad=(("no_such_joint", 0.1),))
    with pytest.raises(RobotModelError, match="no_such_joint"):
        load_robot(cfg)


def test_levelling_reports_an_unreachable_stance(icub) -> None:
    from robots.posture import level_standing_posture

    q = icub.q_nominal.copy()
    data = icub.new_data()
    pin.framesForwardKinematics(icub.model, data, q)
    # a CoM target the legs cannot reach within 2 iterations: the residual is reported, not returned
    q[7:] = 0.5 * (icub.q_min[7:] + icub.q_max[7:])
    with pytest.raises(RobotModelError, match="residual"):
        level_standing_posture(icub.model, q, icub.left_sole_frame_id, icub.right_sole_frame_id,
                               max_iterations=2)


def test_degenerate_inertias_are_repaired_in_the_text_both_models_use(icub) -> None:
    import xml.etree.ElementTree as ET

    from robots.model import REPAIR_RADIUS_M, urdf_text_for_dynamics

    root = ET.fromstring(urdf_text_for_dynamics(icub.urdf_path))
    link = next(lk for lk in root.iter("link") if lk.get("name") == "l_ankle_2")  # mass 0.2675 kg, inertia 0
    inertia = link.find("inertial/inertia")
    moment = 0.4 * 0.2675 * REPAIR_RADIUS_M**2  # a solid sphere's
    values = [float(inertia.get(k)) for k in ("ixx", "iyy", "izz", "ixy")]
    assert values == pytest.approx([moment] * 3 + [0.0])
    untouched = next(lk for lk in root.iter("link") if lk.get("name") == "l_foot")
    assert float(untouched.find("inertial/inertia").get("ixx")) == pytest.approx(0.00285654)


def test_contact_time_constant_reaches_every_mujoco_geom(g1) -> None:
    mj = build_mujoco(g1)
    np.testing.assert_allclose(mj.model.geom_solref[:, 0], ROBOT_CONFIGS["g1"].contact_time_constant_s)
    assert mj.model.geom_contype[mj.left_sole_geom_id] == 0  # the added sole boxes are filtered like the rest


@pytest.mark.parametrize("name", ["g1", "icub"])
def test_a_push_lands_on_the_floating_base_of_any_robot(name) -> None:
    """``Sim.push`` without a body pushes the floating base, whatever its name (the G1's is ``pelvis``; the
    default was Talos' ``base_link``): during the push MuJoCo's applied force is on that body alone, after
    it on none."""
    robot = load_robot(name)
    sim = Sim(robot)
    sim.reset(robot.q_nominal)
    push = sim.push([10.0, -4.0, 0.0], start_s=0.0, duration_s=0.005)
    assert sim.model.body(push.body_id).name == {"g1": "pelvis", "icub": "base_link"}[name]
    sim.step(np.zeros(robot.nu))
    applied = sim.data.xfrc_applied
    np.testing.assert_allclose(applied[sim.mj.base_body_id, :3], [10.0, -4.0, 0.0], atol=1e-12)
    assert np.count_nonzero(np.delete(applied, sim.mj.base_body_id, axis=0)) == 0
    for _ in range(10):
        sim.step(np.zeros(robot.nu))
    assert np.count_nonzero(sim.data.xfrc_applied) == 0


def test_gait_defaults_ramp_and_swing_law_reach_the_request() -> None:
    """A robot's ``GaitDefaults.ramp_steps`` / ``swing_law`` become its default request's ramp steps and swing
    law (an explicit override wins); bad values are refused by name."""
    import dataclasses

    from robots.config import GaitDefaults

    g1 = load_robot("g1")
    other = "eq7" if g1.config.gait.swing_law == "minimum_jerk" else "minimum_jerk"  # not the G1's own
    cfg = dataclasses.replace(g1.config, gait=dataclasses.replace(g1.config.gait, ramp_steps=3,
                                                                   swing_law=other))
    robot = dataclasses.replace(g1, config=cfg)
    gait = default_gait(robot)
    assert (gait.ramp_up_steps, gait.ramp_down_steps, gait.swing_law) == (3, 3, other)
    assert default_gait(robot, ramp_up_steps=1).ramp_up_steps == 1
    with pytest.raises(InvalidParameterError, match="ramp_steps"):
        GaitDefaults(ramp_steps=0)
    with pytest.raises(InvalidParameterError, match="swing_law"):
        GaitDefaults(swing_law="spline")


def test_adapted_mpc_overrides_apply_only_when_the_mpc_moves_the_footsteps() -> None:
    """iCub's ``adapted_mpc_overrides`` replace its ``mpc_overrides`` in walks with step adaptation only: its
    fixed-footstep MPC has no eq. 9 rows (``zmp``), its footstep MPC keeps them (``zmp+mos``); a value the
    user set is kept in both; a robot without them (the G1) solves the same problem either way."""
    from controller.walk.config import for_robot

    icub = ROBOT_CONFIGS["icub"]
    fixed = for_robot(WalkConfig(robot="icub"), icub).mpc.problem
    adapted = for_robot(WalkConfig(robot="icub", step_adaptation=True), icub).mpc.problem
    assert (fixed.constraint_set, adapted.constraint_set) == ("zmp", "zmp+mos")
    assert dataclasses.replace(adapted, constraint_set="zmp") == fixed  # nothing else differs
    mine = WalkConfig(robot="icub", step_adaptation=True)
    mine = dataclasses.replace(mine, mpc=dataclasses.replace(
        mine.mpc, problem=dataclasses.replace(mine.mpc.problem, constraint_set="none")))
    assert for_robot(mine, icub).mpc.problem.constraint_set == "none"
    g1 = ROBOT_CONFIGS["g1"]
    assert (for_robot(WalkConfig(robot="g1"), g1).mpc.problem
            == for_robot(WalkConfig(robot="g1", step_adaptation=True), g1).mpc.problem)
