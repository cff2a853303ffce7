"""Shared by the robot tests: a configuration evaluated in both Pinocchio and MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin


def pin_and_mujoco_at(robot, mj, mapping, q: np.ndarray, v: np.ndarray):
    """Pinocchio data (kinematics + frames) and MuJoCo data (mj_forward) at the same Pinocchio (q, v)."""
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    mjd = mujoco.MjData(mj.model)
    mjd.qpos[:] = mapping.qpos_from_q(q)
    mjd.qvel[:] = mapping.qvel_from_v(q, v)
    mujoco.mj_forward(mj.model, mjd)
    return data, mjd
