"""Per-sole contact wrenches from MuJoCo's contact list (``mj_contactForce``)."""

from __future__ import annotations

import mujoco
import numpy as np

from robots.mujoco_model import MjRobot
from robots.state import ContactWrench

__all__ = ["measure_contacts"]


def _wrench_on_sole(
    forces_w: list[np.ndarray], points_w: list[np.ndarray], normals: list[float], origin_w: np.ndarray
) -> ContactWrench:
    if not forces_w:
        return ContactWrench.zero()
    f = np.array(forces_w)
    p = np.array(points_w)
    fn = np.array(normals)
    force = f.sum(axis=0)
    torque = np.cross(p - origin_w, f).sum(axis=0)
    total_normal = float(fn.sum())
    if total_normal <= 0.0:
        return ContactWrench(force, torque, np.full(3, np.nan), False, 0.0)
    cop = (fn[:, None] * p).sum(axis=0) / total_normal
    return ContactWrench(force, torque, cop, True, total_normal)


def measure_contacts(mj: MjRobot, data: mujoco.MjData) -> tuple[ContactWrench, ContactWrench, int]:
    """Floor wrenches on the left and right soles and the number of other robot geoms on the floor.

    ``mj_contactForce`` returns the force in the contact frame (rows of ``contact.frame``: normal,
    tangent 1, tangent 2), exerted by geom1 on geom2; it is rotated to world axes and signed as the
    force of the floor on the robot. Torques are about each sole frame origin (world axes).
    """
    sides = {mj.left_sole_geom_id: 0, mj.right_sole_geom_id: 1}
    forces: tuple[list, list] = ([], [])
    points: tuple[list, list] = ([], [])
    normals: tuple[list, list] = ([], [])
    other: set[int] = set()
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        if mj.floor_geom_id == g1:
            robot_geom, sign = g2, 1.0
        elif mj.floor_geom_id == g2:
            robot_geom, sign = g1, -1.0
        else:
            continue
        if robot_geom not in sides:
            if con.efc_address >= 0 or con.dist <= 0.0:
                other.add(robot_geom)
            continue
        if con.efc_address < 0:
            continue
        mujoco.mj_contactForce(mj.model, data, i, f6)
        frame = con.frame.reshape(3, 3)
        side = sides[robot_geom]
        forces[side].append(sign * (frame.T @ f6[:3]))
        points[side].append(np.array(con.pos))
        normals[side].append(float(f6[0]))
    origins = (data.xpos[mj.left_sole_body_id], data.xpos[mj.right_sole_body_id])
    left = _wrench_on_sole(forces[0], points[0], normals[0], origins[0])
    right = _wrench_on_sole(forces[1], points[1], normals[1], origins[1])
    return left, right, len(other)
