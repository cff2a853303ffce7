"""Per-sole contact wrenches from MuJoCo's contact list (``mj_contactForce``)."""

from __future__ import annotations

import mujoco
import numpy as np

from reference.errors import RobotModelError
from robots.mujoco_model import MjRobot
from robots.state import ContactWrench

__all__ = ["measure_contacts"]


def measure_contacts(mj: MjRobot, data: mujoco.MjData) -> tuple[ContactWrench, ContactWrench, int]:
    """Floor wrenches on the left and right soles and the number of other robot geoms on the floor.

    Contact forces are those of ``mj_contactForce``: for elliptic cones the constraint force
    ``efc_force[efc_address : efc_address + dim]`` in the contact frame (rows of ``contact.frame``:
    normal, tangent 1, tangent 2), exerted by geom1 on geom2. They are rotated to world axes and
    signed as the force of the floor on the robot; torsional/rolling components (condim > 3) are
    added as pure torques. Torques are about each sole frame origin (world axes). Vectorised over the
    contact list (a Python loop over ``mj_contactForce`` costs ~10 us per contact).
    """
    if mj.model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
        raise RobotModelError("measure_contacts reads efc_force directly and needs elliptic cones")
    ncon = int(data.ncon)
    if ncon == 0:
        return ContactWrench.zero(), ContactWrench.zero(), 0
    contact = data.contact
    g1 = contact.geom1[:ncon]
    g2 = contact.geom2[:ncon]
    floor = mj.floor_geom_id
    floor_first = g1 == floor
    with_floor = floor_first | (g2 == floor)
    robot_geom = np.where(floor_first, g2, g1)
    adr_all = contact.efc_address[:ncon]
    active = adr_all >= 0
    left = robot_geom == mj.left_sole_geom_id
    right = robot_geom == mj.right_sole_geom_id
    touching = with_floor & ~(left | right) & (active | (contact.dist[:ncon] <= 0.0))
    other = len(set(robot_geom[touching].tolist())) if touching.any() else 0

    sole = with_floor & active & (left | right)
    idx = np.flatnonzero(sole)
    if idx.size == 0:
        return ContactWrench.zero(), ContactWrench.zero(), other
    adr = adr_all[idx]
    dim = contact.dim[idx]
    f_c = data.efc_force[adr[:, None] + _XYZ]
    if np.any(dim == 1):
        f_c[dim == 1, 1:] = 0.0  # frictionless contacts have a single (normal) row
    frames = contact.frame[idx].reshape(-1, 3, 3)
    sign = np.where(floor_first[idx], 1.0, -1.0)
    forces_w = sign[:, None] * np.einsum("kij,ki->kj", frames, f_c)
    torsion_w = np.zeros_like(forces_w)
    for k in np.flatnonzero(dim >= 4):  # torsional (and rolling) friction: pure torques
        extra = data.efc_force[adr[k] + 3 : adr[k] + min(int(dim[k]), 6)]
        torsion_w[k] = sign[k] * frames[k][: extra.size].T @ extra
    points_w = contact.pos[idx]
    normal = f_c[:, 0]
    is_left = left[idx]
    return (
        _sum_wrench(
            forces_w[is_left],
            torsion_w[is_left],
            points_w[is_left],
            normal[is_left],
            data.xpos[mj.left_sole_body_id],
        ),
        _sum_wrench(
            forces_w[~is_left],
            torsion_w[~is_left],
            points_w[~is_left],
            normal[~is_left],
            data.xpos[mj.right_sole_body_id],
        ),
        other,
    )


_XYZ = np.arange(3)[None, :]


def _sum_wrench(
    forces_w: np.ndarray,
    torsion_w: np.ndarray,
    points_w: np.ndarray,
    normal: np.ndarray,
    origin_w: np.ndarray,
) -> ContactWrench:
    """Net wrench of point forces about ``origin_w``; CoP = normal-force weighted mean of the points."""
    if forces_w.shape[0] == 0:
        return ContactWrench.zero()
    force = forces_w.sum(axis=0)
    m = (points_w - origin_w).T @ forces_w  # Σ r fᵀ; the moment Σ r × f is its skew part
    torque = np.array([m[1, 2] - m[2, 1], m[2, 0] - m[0, 2], m[0, 1] - m[1, 0]]) + torsion_w.sum(axis=0)
    total_normal = float(normal.sum())
    if total_normal <= 0.0:
        return ContactWrench(force, torque, np.full(3, np.nan), False, 0.0)
    cop = normal @ points_w / total_normal
    return ContactWrench(force, torque, cop, True, total_normal)
