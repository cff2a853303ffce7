"""The Pinocchio robot model: :class:`RobotModel` and :func:`load_robot`.

Conventions: free-flyer ``q = [p_w (3) [m], quat_xyzw (4), joints]``, ``v = [v_b (3) [m/s], ω_b (3)
[rad/s], joint rates]`` with the base twist in the base (local) frame, as in Pinocchio.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from reference.errors import RobotModelError
from robots.config import ROBOT_CONFIGS, RobotConfig, SoleRectangle
from robots.posture import level_standing_posture, yaw_only

__all__ = ["RobotModel", "SoleBox", "load_robot", "resolve_package_dir"]

_ROOT_JOINT = "root_joint"
_ROT_TOL = 1e-9
#: A link with mass whose smallest principal moment is at or below this is repaired [kg m^2].
MIN_PRINCIPAL_INERTIA_KG_M2 = 1e-12
#: Radius of the solid sphere whose inertia a degenerate link gets [m].
REPAIR_RADIUS_M = 0.01


@dataclass(frozen=True)
class SoleBox:
    """A sole's box collision geometry from the ``*_box.urdf``.

    Attributes:
        link: URDF link that carries the box.
        half_size_m: box half extents along the box axes [m].
        center_in_sole_m: box centre in the sole frame (3,) [m].
        rotation_in_sole: box axes in the sole frame (3, 3).
    """

    link: str
    half_size_m: np.ndarray
    center_in_sole_m: np.ndarray
    rotation_in_sole: np.ndarray


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A biped's Pinocchio model with the quantities the planner, MPC and whole-body QP need.

    Attributes:
        name: registry name (``"talos"``, ...).
        config: the :class:`RobotConfig` it was built from.
        model: Pinocchio model with a free flyer (``q`` quaternion x-first).
        urdf_path: absolute path of the URDF the model was built from (meshes for visualisers).
        box_urdf_path: absolute path of the box-sole URDF (the MuJoCo test bed uses it); the URDF itself
            when the config gives the soles (:class:`robots.config.SoleRectangle`).
        srdf_path: absolute path of the SRDF; ``None`` for a posture given as joint values.
        mesh_dirs: directories that resolve ``package://`` mesh paths (for visualisers).
        left_sole_frame / right_sole_frame: sole frame names; ``*_frame_id`` their Pinocchio ids.
        sole_half_length_m: sole box half extent along the sole x axis [m].
        sole_half_width_m: sole box half extent along the sole y axis [m].
        sole_half_height_m: sole box half extent along the sole z axis [m].
        sole_center_offset_m: (3,) box centre in the sole frame [m]; the contact plane (box bottom)
            is at ``z = sole_center_offset_m[2] - sole_half_height_m`` in the sole frame.
        q_nominal: (nq,) nominal posture (SRDF and/or the config's joint values, levelled if the config
            asks); base height chosen so the sole boxes' bottoms touch z = 0.
        q_min / q_max: (nq,) joint position limits of the controller (free-flyer entries ±inf): the URDF's,
            narrowed by ``RobotConfig.controller_joint_limits_rad`` (the MuJoCo test bed keeps the URDF's).
        v_max: (nv,) velocity limits [rad/s] (free-flyer entries inf).
        tau_max: (nv - 6,) torque limits of the actuated joints [N m].
        mass_kg: total mass [kg].
        com_height_m: CoM height above the sole contact plane at ``q_nominal`` [m] (pendulum length).
        foot_separation_m: lateral distance between the sole frame origins at ``q_nominal`` [m].
        actuated_joint_names: joint names in Pinocchio order (= ``v[6:]`` order).
        locked_positions_rad: ``(joint, angle [rad])`` of every locked joint, at the SRDF posture.
    """

    name: str
    config: RobotConfig
    model: pin.Model
    urdf_path: Path
    box_urdf_path: Path
    srdf_path: Path | None
    mesh_dirs: tuple[str, ...]
    left_sole_frame: str
    right_sole_frame: str
    left_sole_frame_id: int
    right_sole_frame_id: int
    sole_half_length_m: float
    sole_half_width_m: float
    sole_half_height_m: float
    sole_center_offset_m: np.ndarray
    left_sole_box: SoleBox
    right_sole_box: SoleBox
    q_nominal: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    tau_max: np.ndarray
    mass_kg: float
    com_height_m: float
    foot_separation_m: float
    actuated_joint_names: tuple[str, ...]
    locked_positions_rad: tuple[tuple[str, float], ...] = ()

    def new_data(self) -> pin.Data:
        """A fresh ``pin.Data`` for :attr:`model` (one per thread / consumer)."""
        return self.model.createData()

    @property
    def nq(self) -> int:
        """Configuration size."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Velocity size (6 + number of actuated joints)."""
        return int(self.model.nv)

    @property
    def nu(self) -> int:
        """Number of actuated joints (``nv - 6``)."""
        return int(self.model.nv) - 6

    @property
    def sole_contact_z_m(self) -> float:
        """Height of the contact plane (sole-box bottom) in the sole frame [m] (-0.003 for Talos)."""
        return float(self.sole_center_offset_m[2] - self.sole_half_height_m)

    def sole_frame_id(self, side: str) -> int:
        """Frame id of the ``"left"`` or ``"right"`` sole."""
        if side == "left":
            return self.left_sole_frame_id
        if side == "right":
            return self.right_sole_frame_id
        raise RobotModelError(f"unknown side {side!r}; expected 'left' or 'right'")


def resolve_package_dir(config: RobotConfig) -> Path:
    """Directory that the config's relative paths are resolved against (example-robot-data by default)."""
    if config.package_dir is not None:
        return Path(config.package_dir).resolve()
    try:
        import example_robot_data
    except ImportError as exc:  # pragma: no cover - dependency of the project
        raise RobotModelError("example_robot_data is not installed; it provides the Talos files") from exc
    probe = config.urdf_file if not Path(config.urdf_file).is_absolute() else "talos_data"
    try:
        # getModelPath returns the 'robots' directory that contains ``probe``.
        return Path(example_robot_data.getModelPath(probe)).resolve()
    except OSError as exc:
        raise RobotModelError(f"example-robot-data has no {probe!r}: {exc}") from exc


def _resolve(base: Path, file: str, what: str) -> Path:
    path = Path(file) if Path(file).is_absolute() else base / file
    if not path.is_file():
        raise RobotModelError(f"{what} {str(path)!r} does not exist")
    return path.resolve()


def load_robot(name: str | RobotConfig = "talos") -> RobotModel:
    """Load a biped by registry name (see ``ROBOT_CONFIGS``) or from an explicit :class:`RobotConfig`.

    Raises:
        RobotModelError: unknown name, missing file, a URDF that does not load, missing frames, joints or
            posture; the message lists what exists.
    """
    if isinstance(name, RobotConfig):
        config = name
    else:
        if name not in ROBOT_CONFIGS:
            raise RobotModelError(f"unknown robot {name!r}; known robots: {sorted(ROBOT_CONFIGS)}")
        config = ROBOT_CONFIGS[name]
    base = resolve_package_dir(config)
    urdf_path = _resolve(base, config.urdf_file, "URDF")
    box_urdf_path = urdf_path if config.box_urdf_file is None else _resolve(base, config.box_urdf_file,
                                                                             "box URDF")
    srdf_path = None if config.srdf_file is None else _resolve(base, config.srdf_file, "SRDF")

    try:
        full = pin.buildModelFromXML(urdf_text_for_dynamics(urdf_path), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise RobotModelError(f"URDF {str(urdf_path)!r} does not load: {exc}") from exc
    q_full = _posture(full, config, srdf_path)
    if config.sole is not None:
        _add_sole_frames(full, config, config.sole)

    model = _lock_joints(full, q_full, config.locked_joints)
    model.armature[6:] = config.joint_armature_kg_m2
    q_nominal = _map_configuration(full, q_full, model)

    frame_names = [f.name for f in model.frames]
    for frame in (config.left_sole_frame, config.right_sole_frame):
        if not model.existFrame(frame):
            raise RobotModelError(
                f"frame {frame!r} not in robot {config.name!r}; frames with 'sole' or 'foot': "
                f"{[f for f in frame_names if 'sole' in f or 'foot' in f] or frame_names}"
            )
    left_id = int(model.getFrameId(config.left_sole_frame))
    q_min, q_max = _controller_joint_limits(model, config, q_nominal)
    right_id = int(model.getFrameId(config.right_sole_frame))
    if config.level_soles:
        q_nominal = level_standing_posture(model, q_nominal, left_id, right_id)
    _add_upright_frames(model, q_nominal, config, left_id)

    if config.sole is None:
        left_box = _sole_box(model, box_urdf_path, left_id)
        right_box = _sole_box(model, box_urdf_path, right_id)
    else:
        left_box, right_box = (_config_sole_box(model, fid, config.sole) for fid in (left_id, right_id))
    if not np.allclose(left_box.half_size_m, right_box.half_size_m, atol=1e-9):
        raise RobotModelError(
            f"left and right sole boxes differ: {left_box.half_size_m} vs {right_box.half_size_m}"
        )

    # Base height such that the lowest sole-box bottom is at z = 0.
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_nominal)
    bottom_z = min(
        float(
            (
                data.oMf[fid].act(box.center_in_sole_m)
                - np.abs(data.oMf[fid].rotation) @ box.half_size_m  # half sizes are in sole axes
            )[2]
        )
        for fid, box in ((left_id, left_box), (right_id, right_box))
    )
    q_nominal[2] -= bottom_z
    pin.framesForwardKinematics(model, data, q_nominal)
    com = pin.centerOfMass(model, data, q_nominal)
    contact_z = 0.0  # the sole-box bottoms, by the choice of the base height above
    sole_l = data.oMf[left_id].translation
    sole_r = data.oMf[right_id].translation

    mesh_dirs = tuple(
        dict.fromkeys([str(base), str(base.parent), str(base.parent.parent), str(urdf_path.parent)])
    )
    return RobotModel(
        name=config.name,
        config=config,
        model=model,
        urdf_path=urdf_path,
        box_urdf_path=box_urdf_path,
        srdf_path=srdf_path,
        mesh_dirs=mesh_dirs,
        left_sole_frame=config.left_sole_frame,
        right_sole_frame=config.right_sole_frame,
        left_sole_frame_id=left_id,
        right_sole_frame_id=right_id,
        sole_half_length_m=float(left_box.half_size_m[0]),
        sole_half_width_m=float(left_box.half_size_m[1]),
        sole_half_height_m=float(left_box.half_size_m[2]),
        sole_center_offset_m=left_box.center_in_sole_m.copy(),
        left_sole_box=left_box,
        right_sole_box=right_box,
        q_nominal=q_nominal,
        q_min=q_min,
        q_max=q_max,
        v_max=np.array(model.velocityLimit, dtype=float),
        tau_max=np.array(model.effortLimit[6:], dtype=float),
        mass_kg=float(pin.computeTotalMass(model)),
        com_height_m=float(com[2] - contact_z),
        foot_separation_m=float(abs(sole_l[1] - sole_r[1])),
        actuated_joint_names=tuple(model.names[j] for j in range(2, model.njoints)),
        locked_positions_rad=tuple(
            (j, float(q_full[full.joints[full.getJointId(j)].idx_q])) for j in config.locked_joints
        ),
    )


def _controller_joint_limits(model: pin.Model, config: RobotConfig,
                             q_nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q_min, q_max) [rad]: the model's position limits narrowed by ``config.controller_joint_limits_rad``
    (each (joint, lower or None, upper or None) within the URDF's range and around ``q_nominal``)."""
    q_min = np.array(model.lowerPositionLimit, dtype=float)
    q_max = np.array(model.upperPositionLimit, dtype=float)
    for joint, lower, upper in config.controller_joint_limits_rad:
        if not model.existJointName(joint):
            actuated = [model.names[j] for j in range(2, model.njoints)]
            raise RobotModelError(f"controller_joint_limits_rad: joint {joint!r} not in robot "
                                  f"{config.name!r} (actuated: {actuated})")
        iq = model.joints[model.getJointId(joint)].idx_q
        lo = q_min[iq] if lower is None else float(lower)
        hi = q_max[iq] if upper is None else float(upper)
        if not q_min[iq] <= lo < hi <= q_max[iq] or not lo <= q_nominal[iq] <= hi:
            raise RobotModelError(
                f"controller_joint_limits_rad: {joint!r} range ({lower}, {upper}) rad must lie inside the "
                f"URDF's [{q_min[iq]:.3f}, {q_max[iq]:.3f}] and hold the nominal {q_nominal[iq]:.3f}")
        q_min[iq], q_max[iq] = lo, hi
    return q_min, q_max


def urdf_text_for_dynamics(urdf_path: Path) -> str:
    """The URDF's text with every link that has mass but a degenerate inertia (a principal moment at or
    below :data:`MIN_PRINCIPAL_INERTIA_KG_M2`, as iCub's ankle links have: mass 0.27 kg, inertia 0) given
    that of a solid sphere of radius :data:`REPAIR_RADIUS_M`. MuJoCo refuses such bodies; Pinocchio and
    MuJoCo are built from this same text, so the two models still agree."""
    try:
        root = ET.parse(urdf_path).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(f"URDF {str(urdf_path)!r} does not parse: {exc}") from exc
    for inertial in root.iter("inertial"):
        mass_elem, inertia = inertial.find("mass"), inertial.find("inertia")
        if mass_elem is None or inertia is None:
            continue
        mass = float(mass_elem.get("value", "0"))
        get = {k: float(inertia.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        matrix = np.array([[get["ixx"], get["ixy"], get["ixz"]], [get["ixy"], get["iyy"], get["iyz"]],
                           [get["ixz"], get["iyz"], get["izz"]]])
        moments = np.linalg.eigvalsh(matrix)
        degenerate = moments[0] <= MIN_PRINCIPAL_INERTIA_KG_M2 or moments[0] + moments[1] < moments[2]
        if mass > 0.0 and degenerate:
            moment = 0.4 * mass * REPAIR_RADIUS_M**2
            for k in ("ixx", "iyy", "izz"):
                inertia.set(k, repr(moment))
            for k in ("ixy", "ixz", "iyz"):
                inertia.set(k, "0")
    return ET.tostring(root, encoding="unicode")


def _posture(full: pin.Model, config: RobotConfig, srdf_path: Path | None) -> np.ndarray:
    """The nominal configuration of the full model: the SRDF posture (or zero, base upright at the
    origin) with the config's ``posture_joints_rad`` applied."""
    if srdf_path is None:
        q = pin.neutral(full)
    else:
        try:
            pin.loadReferenceConfigurations(full, str(srdf_path), False)
        except (RuntimeError, ValueError) as exc:
            raise RobotModelError(f"SRDF {str(srdf_path)!r} does not load: {exc}") from exc
        postures = [str(entry.key()) for entry in full.referenceConfigurations]
        if config.posture_name not in postures:
            raise RobotModelError(
                f"posture {config.posture_name!r} not in SRDF {str(srdf_path)!r}; postures: {postures}"
            )
        q = np.array(full.referenceConfigurations[config.posture_name], dtype=float)
    names = list(full.names)
    for joint, angle_rad in config.posture_joints_rad:
        if joint not in names or joint == _ROOT_JOINT:
            raise RobotModelError(
                f"posture joint {joint!r} not in robot {config.name!r}; joints: {names[2:]}"
            )
        joint_model = full.joints[full.getJointId(joint)]
        if joint_model.nq != 1:
            raise RobotModelError(f"posture joint {joint!r} is not a 1-dof joint")
        q[joint_model.idx_q] = angle_rad
    return q


def _add_sole_frames(full: pin.Model, config: RobotConfig, sole: SoleRectangle) -> None:
    """Add the config's sole frames: at each rectangle's centre on its contact plane, parent axes."""
    for frame, parent, mirror in ((config.left_sole_frame, sole.left_parent_frame, 1.0),
                                  (config.right_sole_frame, sole.right_parent_frame, -1.0)):
        if full.existFrame(frame):
            raise RobotModelError(f"sole frame {frame!r} to be added already exists in robot {config.name!r}")
        if not full.existFrame(parent):
            names = [f.name for f in full.frames]
            raise RobotModelError(
                f"sole parent frame {parent!r} not in robot {config.name!r}; frames with 'sole', 'foot' or "
                f"'ankle': {[n for n in names if any(k in n for k in ('sole', 'foot', 'ankle'))] or names}"
            )
        parent_id = int(full.getFrameId(parent))
        parent_frame = full.frames[parent_id]
        x, y, z = sole.center_in_parent_m
        offset = pin.SE3(np.eye(3), np.array([x, mirror * y, z]))
        full.addFrame(pin.Frame(frame, parent_frame.parentJoint, parent_id, parent_frame.placement * offset,
                                pin.FrameType.OP_FRAME))


def _add_upright_frames(model: pin.Model, q: np.ndarray, config: RobotConfig, sole_id: int) -> None:
    """Add each ``config.upright_frames`` frame on its parent, oriented at ``q`` like the sole's heading."""
    if not config.upright_frames:
        return
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    heading_w = yaw_only(data.oMf[sole_id].rotation)
    for frame, parent in config.upright_frames:
        if model.existFrame(frame) or not model.existFrame(parent):
            raise RobotModelError(f"upright frame {frame!r} must be new and its parent {parent!r} a frame of "
                                  f"robot {config.name!r}")
        parent_id = int(model.getFrameId(parent))
        parent_frame = model.frames[parent_id]
        rotation_in_parent = data.oMf[parent_id].rotation.T @ heading_w
        model.addFrame(pin.Frame(frame, parent_frame.parentJoint, parent_id,
                                 parent_frame.placement * pin.SE3(rotation_in_parent, np.zeros(3)),
                                 pin.FrameType.OP_FRAME))


def _config_sole_box(model: pin.Model, sole_id: int, sole: SoleRectangle) -> SoleBox:
    """The MuJoCo box of a config sole: the rectangle's footprint, its bottom on the sole frame's plane."""
    half_height = 0.5 * sole.thickness_m
    return SoleBox(
        link=model.frames[sole_id].name,  # the MuJoCo builder adds a body of the sole frame's name
        half_size_m=np.array([0.5 * sole.length_m, 0.5 * sole.width_m, half_height]),
        center_in_sole_m=np.array([0.0, 0.0, half_height]),
        rotation_in_sole=np.eye(3),
    )


def _lock_joints(full: pin.Model, q_full: np.ndarray, locked: tuple[str, ...]) -> pin.Model:
    if not locked:
        return full
    names = list(full.names)
    missing = [j for j in locked if j not in names or j == _ROOT_JOINT]
    if missing:
        raise RobotModelError(f"cannot lock joints {missing}: not in the model; joints: {names[2:]}")
    ids = [int(full.getJointId(j)) for j in locked]
    return pin.buildReducedModel(full, ids, q_full)


def _map_configuration(src: pin.Model, q_src: np.ndarray, dst: pin.Model) -> np.ndarray:
    """Copy a configuration between models that share joint names (free flyer + 1-dof joints)."""
    q = pin.neutral(dst)
    q[:7] = q_src[:7]
    for j in range(2, dst.njoints):
        name = dst.names[j]
        jid = src.getJointId(name)
        nq = dst.joints[j].nq
        q[dst.joints[j].idx_q : dst.joints[j].idx_q + nq] = q_src[
            src.joints[jid].idx_q : src.joints[jid].idx_q + nq
        ]
    return q


def _origin(elem: ET.Element | None) -> pin.SE3:
    if elem is None:
        return pin.SE3.Identity()
    xyz = np.array([float(x) for x in elem.get("xyz", "0 0 0").split()])
    rpy = np.array([float(x) for x in elem.get("rpy", "0 0 0").split()])
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _sole_box(model: pin.Model, box_urdf: Path, sole_id: int) -> SoleBox:
    """Find the box collision of the sole frame's link or the nearest ancestor link that has one."""
    try:
        root = ET.parse(box_urdf).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(f"box URDF {str(box_urdf)!r} does not parse: {exc}") from exc
    boxes: dict[str, tuple[np.ndarray, pin.SE3]] = {}
    for link in root.iter("link"):
        for col in link.findall("collision"):
            box = col.find("geometry/box")
            if box is not None:
                size = np.array([float(s) for s in box.get("size", "").split()])
                boxes[link.get("name", "")] = (size / 2.0, _origin(col.find("origin")))
    sole = model.frames[sole_id]
    fid = sole_id
    while True:
        frame = model.frames[fid]
        if frame.type == pin.FrameType.BODY and frame.name in boxes and frame.parentJoint == sole.parentJoint:
            half, link_t_box = boxes[frame.name]
            sole_t_box = sole.placement.inverse() * frame.placement * link_t_box
            rot = sole_t_box.rotation
            if not np.allclose(np.abs(rot), np.round(np.abs(rot)), atol=_ROT_TOL):
                raise RobotModelError(f"sole box on {frame.name!r} is not axis-aligned with {sole.name!r}")
            half_in_sole = np.abs(rot) @ half
            return SoleBox(
                link=frame.name,
                half_size_m=half_in_sole,
                center_in_sole_m=np.array(sole_t_box.translation),
                rotation_in_sole=np.array(rot),
            )
        if fid == frame.parentFrame or frame.parentJoint != sole.parentJoint:
            break
        fid = frame.parentFrame
    raise RobotModelError(
        f"no box collision found for sole frame {sole.name!r} in {str(box_urdf)!r}; "
        f"links with boxes: {sorted(boxes)}"
    )
