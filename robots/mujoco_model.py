"""Build the MuJoCo test bed from the robot's box-sole URDF with ``mujoco.MjSpec``.

The MuJoCo model is compiled from the same URDF as the Pinocchio model (box-sole variant): a free
joint on the base, a floor plane, one torque motor per actuated joint (ctrl = torque [N m], in
Pinocchio ``v[6:]`` order, limited to the URDF effort), only robot-floor contacts, ``implicitfast``
integration and elliptic friction cones. For a robot whose config gives the soles
(:class:`robots.config.SoleRectangle`), the feet's own collision geoms are replaced by one box per sole,
in a body named after the sole frame; collision meshes in formats MuJoCo does not read (Collada) are
dropped, so such a robot's falls are seen by its base height only.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from reference.errors import RobotModelError
from reference.validation import check_positive
from robots.model import RobotModel, urdf_text_for_dynamics

__all__ = ["FLOOR_GEOM", "MjBuildConfig", "MjRobot", "build_mujoco"]

FLOOR_GEOM = "floor"
_WORLD_LINK = "world"
_ROOT_JOINT = "root_joint"
_TORSIONAL_FRICTION = 0.005
_ROLLING_FRICTION = 0.0001
#: Mesh formats MuJoCo reads; collision meshes in other formats (``.dae``) are dropped.
_MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")


@dataclass(frozen=True)
class MjBuildConfig:
    """Physical options of the MuJoCo model.

    Attributes:
        timestep_s: physics step [s].
        joint_damping: viscous damping of every actuated joint [N m s/rad] (0 so models agree).
        joint_armature: reflected rotor inertia added to every actuated joint [kg m^2], on top of the
            robot's own (``RobotConfig.joint_armature_kg_m2``, which Pinocchio has too); 0 so models agree.
        friction: sliding friction coefficient of the sole-floor contact [-].
    """

    timestep_s: float = 1e-3
    joint_damping: float = 0.0
    joint_armature: float = 0.0
    friction: float = 1.0

    def __post_init__(self) -> None:
        check_positive("timestep_s", self.timestep_s)
        check_positive("joint_damping", self.joint_damping, allow_zero=True)
        check_positive("joint_armature", self.joint_armature, allow_zero=True)
        check_positive("friction", self.friction)


@dataclass(frozen=True, eq=False)
class MjRobot:
    """A compiled MuJoCo model and the ids that the mapping and the contact reader need.

    Attributes:
        model: compiled ``mujoco.MjModel``.
        base_body_id: body id of the floating base (Talos' ``base_link``, the G1's ``pelvis``).
        floor_geom_id: geom id of the floor plane.
        left_sole_geom_id / right_sole_geom_id: geom ids of the sole boxes.
        left_sole_body_id / right_sole_body_id: body ids of the sole frames (Pinocchio sole frames).
        qpos_adr: (nu,) MuJoCo qpos address of each actuated joint, in Pinocchio order.
        dof_adr: (nu,) MuJoCo dof address of each actuated joint, in Pinocchio order.
    """

    model: mujoco.MjModel
    base_body_id: int
    floor_geom_id: int
    left_sole_geom_id: int
    right_sole_geom_id: int
    left_sole_body_id: int
    right_sole_body_id: int
    qpos_adr: np.ndarray
    dof_adr: np.ndarray


def _resolve_mesh(filename: str, roots: tuple[Path, ...]) -> str:
    if not filename.startswith("package://"):
        return filename
    rest = Path(filename[len("package://") :])
    for root in roots:
        for k in range(len(rest.parts)):
            candidate = root.joinpath(*rest.parts[k:])
            if candidate.is_file():
                return str(candidate)
    raise RobotModelError(f"mesh {filename!r} not found under {[str(r) for r in roots]}")


def _urdf_for_mujoco(robot: RobotModel) -> str:
    """The box URDF with absolute mesh paths, a MuJoCo compiler element and a floating base joint."""
    root = ET.fromstring(urdf_text_for_dynamics(robot.box_urdf_path))
    sole_links = set() if robot.config.sole is None else {robot.config.sole.left_parent_frame,
                                                           robot.config.sole.right_parent_frame}
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            unreadable = mesh is not None and not mesh.get("filename", "").lower().endswith(
                _MUJOCO_MESH_SUFFIXES)
            if unreadable or link.get("name") in sole_links:
                link.remove(collision)
    roots = (*(Path(d) for d in robot.mesh_dirs), robot.box_urdf_path.parent)
    for mesh in root.iter("mesh"):
        mesh.set("filename", _resolve_mesh(mesh.get("filename", ""), roots))
    children = {j.find("child").get("link") for j in root.iter("joint") if j.find("child") is not None}
    roots_links = [lk.get("name") for lk in root.findall("link") if lk.get("name") not in children]
    if len(roots_links) != 1:
        raise RobotModelError(f"box URDF must have one root link, found {roots_links}")
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", discardvisual="true", fusestatic="false", strippath="false")
    ET.SubElement(root, "link", name=_WORLD_LINK)
    joint = ET.SubElement(root, "joint", name=_ROOT_JOINT, type="floating")
    ET.SubElement(joint, "parent", link=_WORLD_LINK)
    ET.SubElement(joint, "child", link=str(roots_links[0]))
    return ET.tostring(root, encoding="unicode")


def _weld_joint(spec: mujoco.MjSpec, name: str, angle_rad: float) -> None:
    """Remove hinge ``name`` and fix its child body at ``angle_rad`` (the Pinocchio locked value)."""
    joint = spec.joint(name)
    if joint is None:
        raise RobotModelError(f"locked joint {name!r} not in the MuJoCo model")
    if joint.type != mujoco.mjtJoint.mjJNT_HINGE or np.linalg.norm(joint.pos) > 0:
        raise RobotModelError(f"can only lock hinges at the body origin, {name!r} is not one")
    body = joint.parent
    axis = np.asarray(joint.axis, dtype=float) / np.linalg.norm(joint.axis)
    dq = np.zeros(4)
    mujoco.mju_axisAngle2Quat(dq, axis, angle_rad)
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, np.asarray(body.quat, dtype=float), dq)
    body.quat = quat
    spec.delete(joint)


def _add_sole_bodies(spec: mujoco.MjSpec, robot: RobotModel) -> None:
    """A body per config sole, named after the sole frame and placed as in Pinocchio, holding its box."""
    sole = robot.config.sole
    model = robot.model
    for frame_id, box, link in ((robot.left_sole_frame_id, robot.left_sole_box, sole.left_parent_frame),
                                (robot.right_sole_frame_id, robot.right_sole_box, sole.right_parent_frame)):
        link_frame = model.frames[model.getFrameId(link)]
        parent = spec.body(link)
        if link_frame.type != pin.FrameType.BODY or parent is None:
            raise RobotModelError(f"sole parent frame {link!r} must be a URDF link (a MuJoCo body)")
        link_t_sole = link_frame.placement.inverse() * model.frames[frame_id].placement
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(link_t_sole.rotation).reshape(-1))
        body = parent.add_body(name=model.frames[frame_id].name, pos=link_t_sole.translation, quat=quat)
        # massless, as the Pinocchio frame is (MuJoCo would give a body without inertia its geoms' mass)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=box.half_size_m, pos=box.center_in_sole_m,
                      density=0.0)


def build_mujoco(robot: RobotModel, config: MjBuildConfig = MjBuildConfig()) -> MjRobot:
    """Compile the MuJoCo model of ``robot`` (box soles, floor, motors).

    Raises:
        RobotModelError: missing meshes, sole geoms or joints; the URDF not compiling in MuJoCo.
    """
    try:
        spec = mujoco.MjSpec.from_string(_urdf_for_mujoco(robot))
    except ValueError as exc:
        raise RobotModelError(f"MuJoCo cannot load {str(robot.box_urdf_path)!r}: {exc}") from exc

    full_names = [j.name for j in spec.joints]
    for name in robot.config.locked_joints:
        if name not in full_names:
            raise RobotModelError(f"locked joint {name!r} not in the MuJoCo model; joints: {full_names}")
    for name, angle_rad in robot.locked_positions_rad:
        _weld_joint(spec, name, angle_rad)

    # URDF <mimic> joints become MuJoCo equality constraints; Pinocchio treats them as independent
    # actuated joints, so they are dropped for the two models to agree (only Talos' grippers use them).
    for equality in list(spec.equalities):
        spec.delete(equality)

    spec.option.timestep = config.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC

    if robot.config.sole is not None:
        _add_sole_bodies(spec, robot)
    friction = [config.friction, _TORSIONAL_FRICTION, _ROLLING_FRICTION]
    for geom in spec.geoms:
        geom.contype = 0  # robot geoms never collide with each other ...
        geom.conaffinity = 1  # ... but the floor (contype 1) collides with all of them
        geom.friction = friction
    spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        contype=1,
        conaffinity=0,
        friction=friction,
    )
    if robot.config.contact_time_constant_s is not None:  # floor and robot alike: no mixing of the two
        for geom in spec.geoms:
            geom.solref = [robot.config.contact_time_constant_s, 1.0]

    sole_geoms = {}
    for side, frame, box in (
        ("left", robot.left_sole_frame, robot.left_sole_box),
        ("right", robot.right_sole_frame, robot.right_sole_box),
    ):
        body = spec.body(box.link)
        if body is None or spec.body(frame) is None:
            raise RobotModelError(f"{side} sole body {box.link!r} / frame {frame!r} not in the MuJoCo model")
        boxes = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX]
        if len(boxes) != 1:
            raise RobotModelError(f"expected one box geom on {box.link!r}, found {len(boxes)}")
        boxes[0].name = f"{side}_sole_box"
        sole_geoms[side] = boxes[0].name

    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
            joint.damping = [config.joint_damping, 0.0, 0.0]
            joint.armature = robot.config.joint_armature_kg_m2 + config.joint_armature
            joint.frictionloss = 0.0
    mj_joint_names = {j.name for j in spec.joints}
    for name, tau in zip(robot.actuated_joint_names, robot.tau_max, strict=True):
        if name not in mj_joint_names:
            raise RobotModelError(f"actuated joint {name!r} not in the MuJoCo model")
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrllimited=1,
            ctrlrange=[-float(tau), float(tau)],
        )
    try:
        model = spec.compile()
    except ValueError as exc:
        raise RobotModelError(f"MuJoCo model of {robot.name!r} does not compile: {exc}") from exc

    hinge_count = int(np.sum(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE))
    if hinge_count != robot.nu:
        raise RobotModelError(f"MuJoCo has {hinge_count} hinges, Pinocchio {robot.nu} actuated joints")
    qpos_adr = np.array([model.joint(n).qposadr[0] for n in robot.actuated_joint_names], dtype=int)
    dof_adr = np.array([model.joint(n).dofadr[0] for n in robot.actuated_joint_names], dtype=int)
    root = model.joint(_ROOT_JOINT)
    if root.qposadr[0] != 0 or root.dofadr[0] != 0:
        raise RobotModelError("the MuJoCo free joint must come first")
    return MjRobot(
        model=model,
        base_body_id=int(model.jnt_bodyid[root.id]),
        floor_geom_id=int(model.geom(FLOOR_GEOM).id),
        left_sole_geom_id=int(model.geom(sole_geoms["left"]).id),
        right_sole_geom_id=int(model.geom(sole_geoms["right"]).id),
        left_sole_body_id=int(model.body(robot.left_sole_frame).id),
        right_sole_body_id=int(model.body(robot.right_sole_frame).id),
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
    )
