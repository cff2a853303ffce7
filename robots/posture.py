"""A standing posture with both soles flat: :func:`level_standing_posture` (damped Gauss-Newton IK).

Some published postures do not stand flat (the iCub SRDF's ``half_sitting`` pitches both soles by
3.6 degrees) or put the CoM over the heels. This moves the configuration, joints and base, the least
(in the Euclidean norm of the tangent step) to a stance that the walk can start from: each sole frame's
z axis vertical (its yaw kept), both soles at the same height and where they were in x and y, the base
upright (its yaw kept) and the CoM above the midpoint of the two sole frames.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from reference.errors import RobotModelError

__all__ = ["level_standing_posture", "yaw_only"]

_ROOT_JOINT_ID = 1


def yaw_only(rotation: np.ndarray) -> np.ndarray:
    """The rotation about world z with the same heading (x axis projected on the floor) as ``rotation``."""
    yaw = float(np.arctan2(rotation[1, 0], rotation[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def level_standing_posture(model: pin.Model, q: np.ndarray, left_sole_id: int, right_sole_id: int, *,
                           tolerance: float = 1e-10, max_iterations: int = 200,
                           damping: float = 1e-6) -> np.ndarray:
    """``q`` moved to a level double-support stance (module docstring); returns a new configuration.

    Args:
        model: Pinocchio model with a free flyer. q: (nq,) start configuration.
        left_sole_id / right_sole_id: sole frame ids.
        tolerance: stop when every residual (rad, m) is below this.
        max_iterations: Gauss-Newton iterations allowed.
        damping: Levenberg-Marquardt damping of the step [-].

    Raises:
        RobotModelError: the stance is not reached (legs too short, joints at their limits).
    """
    data = model.createData()
    q = np.array(q, dtype=float)
    pin.framesForwardKinematics(model, data, q)
    base_target = yaw_only(data.oMi[_ROOT_JOINT_ID].rotation)
    feet = {fid: data.oMf[fid].copy() for fid in (left_sole_id, right_sole_id)}
    z_mean = 0.5 * sum(f.translation[2] for f in feet.values())
    targets = {fid: (yaw_only(f.rotation), np.array([f.translation[0], f.translation[1], z_mean]))
               for fid, f in feet.items()}
    com_xy_target = 0.5 * sum(f.translation[:2] for f in feet.values())
    residual = np.inf
    for _ in range(max_iterations):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows, errors = [], []
        for fid, (rot_ref, pos_ref) in targets.items():
            jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            placement = data.oMf[fid]
            rows.append(jac)
            errors.append(np.r_[pos_ref - placement.translation,
                                pin.log3(rot_ref @ placement.rotation.T)])
        jac_base = pin.getJointJacobian(model, data, _ROOT_JOINT_ID, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        rows.append(jac_base[3:])
        errors.append(pin.log3(base_target @ data.oMi[_ROOT_JOINT_ID].rotation.T))
        com = pin.centerOfMass(model, data, q)
        rows.append(pin.jacobianCenterOfMass(model, data, q)[:2])
        errors.append(com_xy_target - com[:2])
        jac_all = np.vstack(rows)
        err_all = np.concatenate(errors)
        residual = float(np.max(np.abs(err_all)))
        if residual < tolerance:
            return q
        # Least-norm damped step: dq = J^T (J J^T + damping I)^-1 e.
        step = jac_all.T @ np.linalg.solve(jac_all @ jac_all.T + damping * np.eye(jac_all.shape[0]), err_all)
        q = pin.integrate(model, q, step)
        q[7:] = np.clip(q[7:], model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    raise RobotModelError(
        f"could not level the standing posture: residual {residual:.3g} after {max_iterations} iterations"
    )
