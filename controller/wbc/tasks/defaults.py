"""Today's task list of the whole-body QP, built from a :class:`WbcConfig` and the robot's own names."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from controller.wbc.tasks.angular_momentum import AngularMomentumTask
from controller.wbc.tasks.base import WbcTask
from controller.wbc.tasks.com import ComTask
from controller.wbc.tasks.contact import ContactTask
from controller.wbc.tasks.orientation import OrientationTask
from controller.wbc.tasks.posture import PostureTask
from controller.wbc.tasks.swing_foot import SwingFootTask
from controller.wbc.types import WbcConfig
from reference.errors import RobotModelError

__all__ = ["base_frame", "default_tasks"]


def base_frame(model: pin.Model) -> str:
    """Name of the frame of the model's root (free-flyer) joint: the pelvis / floating base."""
    name = model.names[1] if model.njoints > 1 else ""
    if not name or not model.existFrame(name):
        raise RobotModelError("the model has no root joint frame (expected a free-flyer joint 1)")
    return str(name)


def default_tasks(
    robot: Any, config: WbcConfig | None = None, *, torso_frame: str | None = None
) -> tuple[WbcTask, ...]:
    """CoM, torso and pelvis orientation (the pelvis task on ``robot.config.pelvis_frame``, else the base
    frame), angular-momentum damping, both swing feet, posture toward the
    robot's nominal posture (closed form), and both soles' stance rows, with the weights and gains of
    ``config`` (default :class:`WbcConfig`).

    Args:
        robot: a ``robots.RobotModel``.
        config: the weights and gains.
        torso_frame: frame of the torso task; ``None`` means ``robot.config.torso_frame`` and, when that is
            None too, the base frame (:func:`base_frame`).
    """
    cfg = config if config is not None else WbcConfig()
    base = getattr(getattr(robot, "config", None), "pelvis_frame", None) or base_frame(robot.model)
    if torso_frame is None:
        torso_frame = getattr(getattr(robot, "config", None), "torso_frame", None)
    torso = torso_frame if torso_frame is not None else base
    orientation = {"kp": cfg.orientation_kp, "kd": cfg.orientation_kd}
    foot = {"weight": cfg.foot_weight, "kp": cfg.foot_kp, "kd": cfg.foot_kd,
            "late_touchdown_descent_mps": cfg.late_touchdown_descent_mps}  # fmt: skip
    return (
        ComTask(weight=cfg.com_weight, kp=cfg.com_kp, kd=cfg.com_kd),
        OrientationTask(frame=torso, weight=cfg.torso_weight, **orientation),
        OrientationTask(frame=base, weight=cfg.base_weight, **orientation),
        AngularMomentumTask(weight=cfg.angular_momentum_weight, kd=cfg.angular_momentum_kd),
        SwingFootTask(side="left", **foot),
        SwingFootTask(side="right", **foot),
        PostureTask(
            q_nominal=np.asarray(robot.q_nominal, dtype=float)[7:],
            weight=cfg.posture_weight,
            kp=cfg.posture_kp,
            kd=cfg.posture_kd,
        ),
        ContactTask(side="left", kp=cfg.contact_kp, kd=cfg.contact_kd),
        ContactTask(side="right", kp=cfg.contact_kp, kd=cfg.contact_kd),
    )
