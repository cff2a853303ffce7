"""Acceleration-level tasks of the whole-body QP, each a least-squares residual ``|J v_dot - b|^2``.

Every task turns a reference into a desired acceleration with a PD law and subtracts the drift ``Jdot v``:
``b = a_des - Jdot v``. The QP sums ``w (J^T J, -J^T b)`` over tasks; see :mod:`controller.wbc_problem`.
All vectors are in the world frame unless named otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.wbc_terms import FrameTerms, WbcTerms

__all__ = [
    "TaskRows",
    "angular_momentum_task",
    "com_task",
    "contact_acceleration",
    "foot_task",
    "orientation_task",
    "posture_target",
    "yaw_rotation",
]


@dataclass(frozen=True)
class TaskRows:
    """One task's residual ``J v_dot - b``: ``jacobian`` (k, nv) and ``target`` b (k,)."""

    jacobian: np.ndarray
    target: np.ndarray


def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """Rotation about world z by ``yaw_rad`` [rad] (roll = pitch = 0)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))


def com_task(
    terms: WbcTerms, pos_w: np.ndarray, vel_w: np.ndarray, acc_w: np.ndarray, kp: float, kd: float
) -> TaskRows:
    """CoM: ``Jcom v_dot = acc_ref + kp (c_ref - c) + kd (cdot_ref - cdot) - Jcom_dot v`` [m/s^2]."""
    a_des = acc_w + kp * (pos_w - terms.com_w) + kd * (vel_w - terms.com_vel_w)
    return TaskRows(terms.com_jacobian_w, a_des - terms.com_drift_w)


def _rotation_error_w(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking ``rotation`` to ``rotation_ref``: ``log3(R_ref R^T)`` [rad]."""
    return pin.log3(rotation_ref @ rotation.T)


def orientation_task(frame: FrameTerms, rotation_ref_w: np.ndarray, kp: float, kd: float) -> TaskRows:
    """Orientation toward ``R_ref`` (world): ``J_ang v_dot = kp log3(R_ref R^T) - kd omega - Jdot_ang v``."""
    err = _rotation_error_w(rotation_ref_w, frame.placement_w.rotation)
    a_des = kp * err - kd * frame.velocity_lwa[3:]
    return TaskRows(frame.jacobian_lwa[3:], a_des - frame.drift_classical_lwa[3:])


def foot_task(
    frame: FrameTerms,
    pos_w: np.ndarray,
    vel_w: np.ndarray,
    acc_w: np.ndarray,
    yaw_rad: float,
    yaw_rate_rps: float,
    kp: float,
    kd: float,
    *,
    descend_mps: float | None = None,
) -> TaskRows:
    """Swing-foot SE3 task on the sole frame, world-aligned axes (classical acceleration).

    Linear: ``a = acc_ref + kp (p_ref - p) + kd (v_ref - v)``; angular: toward ``Rz(yaw)`` with yaw rate
    feed-forward. With ``descend_mps`` (late touchdown) the vertical row only tracks a downward speed [m/s].
    """
    lin = acc_w + kp * (pos_w - frame.placement_w.translation) + kd * (vel_w - frame.velocity_lwa[:3])
    if descend_mps is not None:
        lin = lin.copy()
        lin[2] = kd * (-descend_mps - frame.velocity_lwa[2])
    omega_ref = np.array([0.0, 0.0, yaw_rate_rps])
    ang = kp * _rotation_error_w(yaw_rotation(yaw_rad), frame.placement_w.rotation) + kd * (
        omega_ref - frame.velocity_lwa[3:]
    )
    a_des = np.concatenate((lin, ang))
    return TaskRows(frame.jacobian_lwa, a_des - frame.drift_classical_lwa)


def contact_acceleration(frame: FrameTerms, anchor_w: pin.SE3, kp: float, kd: float) -> TaskRows:
    """Stance foot (equality): ``J_local v_dot = -kp log6(anchor^-1 oMf) - kd v_local - Jdot_local v``.

    Spatial acceleration in the sole frame; the small Baumgarte term only removes drift from the anchor
    pose stored at touchdown.
    """
    err = pin.log6(anchor_w.actInv(frame.placement_w)).vector
    a_des = -kp * err - kd * frame.velocity_local
    return TaskRows(frame.jacobian_local, a_des - frame.drift_local)


def angular_momentum_task(terms: WbcTerms, kd: float) -> TaskRows:
    """Centroidal angular momentum damping: ``Ag_ang v_dot = -kd L - dAg_ang v`` [N m]."""
    return TaskRows(
        terms.angular_momentum_jacobian, -kd * terms.angular_momentum_w - terms.angular_momentum_drift
    )


def posture_target(
    q_joints: np.ndarray, v_joints: np.ndarray, q_nominal_joints: np.ndarray, kp: float, kd: float
) -> np.ndarray:
    """Posture (identity Jacobian on the actuated joints): ``v_dot_j = kp (q_nom - q) - kd v`` [rad/s^2]."""
    return kp * (q_nominal_joints - q_joints) - kd * v_joints
