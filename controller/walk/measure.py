"""Quantities derived from the measured state: the walker geometry of a robot, the measured ZMP, and the
log's derived fields (CoM, soles, ZMP, XCoM, MoS) from its measured q, v and wrenches."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.walk.log import WalkLog
from reference import WalkerGeometry
from reference.bos import BosParams, mos, xcom
from robots import RobotModel

__all__ = ["fill_measured_fields", "geometry_from_robot", "measured_zmp"]


def geometry_from_robot(robot: RobotModel) -> WalkerGeometry:
    """Pendulum lengths = nominal CoM height above the soles; d_h = half the sole length (eq. 8 note)."""
    sole_length = 2.0 * robot.sole_half_length_m
    return WalkerGeometry(
        leg_length_left_m=robot.com_height_m,
        leg_length_right_m=robot.com_height_m,
        sole_length_m=sole_length,
        sole_width_m=2.0 * robot.sole_half_width_m,
        d_h_m=0.5 * sole_length,
        mass_kg=robot.mass_kg,
        com_height_m=robot.com_height_m,
    )


def measured_zmp(wrench_left_w: np.ndarray, wrench_right_w: np.ndarray, sole_left_w: np.ndarray,
                 sole_right_w: np.ndarray, height_m: float, min_normal_force_n: float = 1.0) -> np.ndarray:
    """ZMP (N, 2) on the plane z = ``height_m`` from two sole wrenches, vectorised over N ticks.

    Each wrench (N, 6) is [force [N], torque about the sole frame origin [N m]] in world axes; the sole
    origins are (N, 3). With total force F and moment M about the world origin, the moment about a point
    (0, 0, h) is M' = M - (0, 0, h) x F and the ZMP is (-M'_y / F_z, M'_x / F_z). NaN where F_z is below
    ``min_normal_force_n`` (flight or fall).
    """
    wl, wr = np.atleast_2d(wrench_left_w), np.atleast_2d(wrench_right_w)
    pl, pr = np.atleast_2d(sole_left_w), np.atleast_2d(sole_right_w)
    force = wl[:, :3] + wr[:, :3]
    moment = wl[:, 3:] + np.cross(pl, wl[:, :3]) + wr[:, 3:] + np.cross(pr, wr[:, :3])
    mx = moment[:, 0] + height_m * force[:, 1]
    my = moment[:, 1] - height_m * force[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        zmp = np.c_[-my / force[:, 2], mx / force[:, 2]]
    zmp[force[:, 2] < min_normal_force_n] = np.nan
    return zmp


def fill_measured_fields(log: WalkLog, robot: RobotModel, ground_z_w_m: float, bos: BosParams) -> None:
    """Fill the log's fields derived from the measured q, v and wrenches for the ticks run: CoM and its
    velocity, sole positions, the ZMP on the floor at ``ground_z_w_m`` [m], the XCoM (with the plan's
    omega0) and its MoS against the planned CoP pair's eq. 9 BoS ``bos``."""
    n = log.n
    if n == 0:  # a walk stopped before its first tick completed: nothing to derive
        return
    L = log.arrays
    model, data = robot.model, robot.new_data()
    for k in range(n):
        pin.centerOfMass(model, data, L["q"][k], L["v"][k])  # the measured CoM the MPC saw
        L["com_w"][k] = data.com[0]
        L["com_vel_w"][k] = data.vcom[0]
        pin.framesForwardKinematics(model, data, L["q"][k])
        L["left_foot_w"][k] = data.oMf[robot.left_sole_frame_id].translation
        L["right_foot_w"][k] = data.oMf[robot.right_sole_frame_id].translation
    L["zmp_w"][:n] = measured_zmp(L["wrench_left_w"][:n], L["wrench_right_w"][:n], L["left_foot_w"][:n],
                                  L["right_foot_w"][:n], ground_z_w_m)
    L["xcom_w"][:n] = xcom(L["com_w"][:n], L["com_vel_w"][:n], L["omega0_plan_rps"][:n])
    L["mos_m"][:n] = mos(L["xcom_w"][:n], L["cop_left_plan_w"][:n], L["cop_right_plan_w"][:n], bos,
                         L["cop_yaw_plan_rad"][:n, 0], L["cop_yaw_plan_rad"][:n, 1])
