"""A robot's default gait: :func:`default_gait`, the config's :class:`robots.config.GaitDefaults` applied
to its measured leg (CoM height l) by dynamic similarity (equal Froude number v^2 / (g l))."""

from __future__ import annotations

import math
from typing import Any

from reference import GaitRequest
from robots.model import RobotModel

__all__ = ["GRAVITY_MPS2", "default_gait", "default_speed_mps", "default_step_adaptation",
           "default_step_length_m", "froude_number"]

GRAVITY_MPS2 = 9.81
#: Defaults are rounded to this [m, m/s]: a millimetre (Talos' 0.2501 m step is its 0.25 m).
_ROUND_DIGITS = 3


def default_speed_mps(robot: RobotModel) -> float:
    """The config's speed, or sqrt(Fr g l) for its Froude number Fr and CoM height l [m/s]."""
    gait = robot.config.gait
    if gait.speed_mps is not None:
        return gait.speed_mps
    return round(math.sqrt(gait.froude_number * GRAVITY_MPS2 * robot.com_height_m), 2)


def froude_number(robot: RobotModel, speed_mps: float) -> float:
    """v^2 / (g l) of ``speed_mps`` [m/s] for the robot's CoM height l [-]."""
    return speed_mps**2 / (GRAVITY_MPS2 * robot.com_height_m)


def default_step_adaptation(robot: RobotModel, speed_mps: float) -> bool:
    """Whether a walk at ``speed_mps`` [m/s] adapts its footsteps by default: at or above the config's
    ``GaitDefaults.step_adaptation_from_froude`` (never when that is None)."""
    threshold = robot.config.gait.step_adaptation_from_froude
    return threshold is not None and froude_number(robot, speed_mps) >= threshold


def default_step_length_m(robot: RobotModel, speed_mps: float) -> float:
    """Step length [m] at ``speed_mps`` [m/s]: v / f with the cadence f = c sqrt(g / l), clipped to
    (min, max) * l (Talos: 1.6 steps/s, 0.10-0.30 m)."""
    gait = robot.config.gait
    l_m = robot.com_height_m
    cadence_sps = gait.cadence_per_root_g_over_l * math.sqrt(GRAVITY_MPS2 / l_m)
    lo, hi = gait.step_length_range_per_l
    return round(min(max(speed_mps / cadence_sps, lo * l_m), hi * l_m), _ROUND_DIGITS)


def default_gait(robot: RobotModel, **overrides: Any) -> GaitRequest:
    """The robot's default :class:`GaitRequest`; ``overrides`` (GaitRequest fields) win, a ``None`` one
    meaning the default. ``step_length_m`` follows the given speed when not given."""
    given = {k: v for k, v in overrides.items() if v is not None}
    gait = robot.config.gait
    speed = given.pop("speed_mps", default_speed_mps(robot))
    kw: dict[str, Any] = {
        "speed_mps": speed,
        "step_length_m": default_step_length_m(robot, speed),
        "step_width_m": gait.step_width_m if gait.step_width_m is not None else robot.foot_separation_m,
        "swing_height_m": round(gait.swing_height_per_l * robot.com_height_m, _ROUND_DIGITS),
        "ramp_up_steps": gait.ramp_steps,
        "ramp_down_steps": gait.ramp_steps if gait.ramp_down_steps is None else gait.ramp_down_steps,
        "swing_law": gait.swing_law,
        "start_liftoff_mos_m": gait.start_liftoff_mos_m,
    }
    kw.update(given)
    return GaitRequest(**kw)
