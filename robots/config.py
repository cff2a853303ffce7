"""Which robot to load: :class:`RobotConfig` entries, one per biped, and the registry ``ROBOT_CONFIGS``.

A new biped described by URDF + SRDF needs only a new :class:`RobotConfig`; nothing else in
``robots`` knows about Talos.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ROBOT_CONFIGS", "RobotConfig"]


@dataclass(frozen=True)
class RobotConfig:
    """Files and names that describe one biped.

    Attributes:
        name: registry key, e.g. ``"talos"``.
        urdf_file: URDF for the Pinocchio model and visualisers, relative to ``package_dir`` (or absolute).
        box_urdf_file: the same robot with box collision soles, for MuJoCo and the sole rectangles.
        srdf_file: SRDF with the nominal posture (``group_state``).
        posture_name: name of the SRDF ``group_state`` used as ``q_nominal`` (e.g. ``"half_sitting"``).
        left_sole_frame: Pinocchio frame on the left sole (z up, origin near the sole plane).
        right_sole_frame: Pinocchio frame on the right sole.
        locked_joints: joints frozen at the nominal posture (``pin.buildReducedModel``; welded in MuJoCo).
        package_dir: directory the relative paths are resolved against; ``None`` means the
            example-robot-data ``robots`` directory found through the ``example_robot_data`` package.
        left_hand_frame: a frame on the left hand (tests, visualisers); optional.
        right_hand_frame: a frame on the right hand; optional.
        torso_frame: the frame whose orientation the whole-body QP's torso task controls; ``None`` = the
            floating base (a robot without a torso joint).
    """

    name: str
    urdf_file: str
    box_urdf_file: str
    srdf_file: str
    posture_name: str
    left_sole_frame: str
    right_sole_frame: str
    locked_joints: tuple[str, ...] = ()
    package_dir: str | None = None
    left_hand_frame: str | None = None
    right_hand_frame: str | None = None
    torso_frame: str | None = None


_TALOS_UPPER_BODY: tuple[str, ...] = (
    "torso_1_joint",
    "torso_2_joint",
    "head_1_joint",
    "head_2_joint",
    *(f"arm_left_{i}_joint" for i in range(1, 8)),
    *(f"arm_right_{i}_joint" for i in range(1, 8)),
    "gripper_left_joint",
    "gripper_right_joint",
)

_TALOS_COMMON = {
    "srdf_file": "talos_data/srdf/talos.srdf",
    "posture_name": "half_sitting",
    "left_sole_frame": "left_sole_link",
    "right_sole_frame": "right_sole_link",
    "left_hand_frame": "gripper_left_base_link",
    "right_hand_frame": "gripper_right_base_link",
    "torso_frame": "torso_2_link",
}

ROBOT_CONFIGS: dict[str, RobotConfig] = {
    "talos": RobotConfig(
        name="talos",
        urdf_file="talos_data/robots/talos_reduced.urdf",
        box_urdf_file="talos_data/robots/talos_reduced_box.urdf",
        **_TALOS_COMMON,
    ),
    "talos_full": RobotConfig(
        name="talos_full",
        urdf_file="talos_data/robots/talos_full_v2.urdf",
        box_urdf_file="talos_data/robots/talos_full_v2_box.urdf",
        **_TALOS_COMMON,
    ),
    "talos_legs": RobotConfig(
        name="talos_legs",
        urdf_file="talos_data/robots/talos_reduced.urdf",
        box_urdf_file="talos_data/robots/talos_reduced_box.urdf",
        locked_joints=_TALOS_UPPER_BODY,
        **_TALOS_COMMON,
    ),
}
"""Registry of known robots, keyed by :attr:`RobotConfig.name`."""
