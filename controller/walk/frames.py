"""The one place where the plan's frame meets the world's: :class:`PlanToWorld` and the measured start.

The planner works with its soles on the plane z = 0 (its sole points lie on the floor); the robot's world
frame has the floor wherever MuJoCo put it under the soles. The two frames differ by a vertical shift,
measured once from the robot's starting configuration; the horizontal axes and the origin's (x, y) agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots import RobotModel

__all__ = ["PlanStart", "PlanToWorld", "plan_start_from_q"]


@dataclass(frozen=True)
class PlanToWorld:
    """World = plan + (0, 0, ``ground_z_w_m``); the plan's sole points (on the floor) sit
    ``sole_frame_z_w_m - ground_z_w_m`` below the sole frames' origins.

    Attributes:
        ground_z_w_m: world height of the floor under the soles [m] (the plan's z = 0).
        sole_frame_z_w_m: world height of the sole frames' origins [m] (what the whole-body QP tracks).
    """

    ground_z_w_m: float
    sole_frame_z_w_m: float

    def point_to_world(self, p_plan: np.ndarray) -> np.ndarray:
        """Points (..., 3) [m] from the plan frame to the world (a new array)."""
        out = np.array(p_plan, dtype=float)
        out[..., 2] += self.ground_z_w_m
        return out

    def point_to_plan(self, p_w: np.ndarray) -> np.ndarray:
        """Points (..., 3) [m] from the world to the plan frame (a new array)."""
        out = np.array(p_w, dtype=float)
        out[..., 2] -= self.ground_z_w_m
        return out

    def sole_frame_to_world(self, sole_point_plan: np.ndarray) -> np.ndarray:
        """The plan's sole points (..., 3) [m, on its floor] as the world positions of the sole frames."""
        out = np.array(sole_point_plan, dtype=float)
        out[..., 2] += self.sole_frame_z_w_m
        return out


@dataclass(frozen=True)
class PlanStart:
    """What the planner is given as its start, read from a configuration (never from noisy sensors).

    Attributes:
        frame: the plan-to-world transform.
        left_foot_w, right_foot_w: the soles as (x [m], y [m], yaw [rad]).
        com_plan: the CoM (3,) in the plan frame [m].
    """

    frame: PlanToWorld
    left_foot_w: tuple[float, float, float]
    right_foot_w: tuple[float, float, float]
    com_plan: np.ndarray


def _sole_xy_yaw(oMf: pin.SE3) -> tuple[float, float, float]:
    yaw = float(np.arctan2(oMf.rotation[1, 0], oMf.rotation[0, 0]))
    return float(oMf.translation[0]), float(oMf.translation[1]), yaw


def plan_start_from_q(robot: RobotModel, q: np.ndarray) -> PlanStart:
    """The plan's frame and start stance from the configuration ``q`` (Pinocchio order) of ``robot``: the
    floor lies ``robot.sole_contact_z_m`` below the mean height of the two sole frames."""
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, q)
    left, right = data.oMf[robot.left_sole_frame_id], data.oMf[robot.right_sole_frame_id]
    sole_frame_z = 0.5 * (left.translation[2] + right.translation[2])
    frame = PlanToWorld(ground_z_w_m=float(sole_frame_z + robot.sole_contact_z_m),
                        sole_frame_z_w_m=float(sole_frame_z))
    com_plan = frame.point_to_plan(pin.centerOfMass(robot.model, data, q))
    return PlanStart(frame=frame, left_foot_w=_sole_xy_yaw(left), right_foot_w=_sole_xy_yaw(right),
                     com_plan=com_plan)
