"""Robot models (Pinocchio, example-robot-data) and the MuJoCo physics test bed."""

from robots.config import ROBOT_CONFIGS, GaitDefaults, RobotConfig, SoleRectangle
from robots.contacts import measure_contacts
from robots.fall import FallDetector, FallStatus, detect_fall
from robots.gait import default_gait
from robots.mapping import StateMapping, quat_wxyz_to_xyzw, quat_xyzw_to_wxyz, rotation_from_quat_xyzw
from robots.meshcat_frames import Footprint, ReplayFrames, VizFrame
from robots.model import RobotModel, SoleBox, load_robot
from robots.mujoco_model import MjBuildConfig, MjRobot, build_mujoco
from robots.sim import Push, Sim, SimConfig
from robots.standing import StandingPd, build_standing_pd
from robots.state import ContactWrench, RobotState
from robots.step_limits import step_limits

__all__ = [
    "ROBOT_CONFIGS",
    "ContactWrench",
    "FallDetector",
    "FallStatus",
    "Footprint",
    "GaitDefaults",
    "MjBuildConfig",
    "MjRobot",
    "Push",
    "ReplayFrames",
    "RobotConfig",
    "RobotModel",
    "RobotState",
    "Sim",
    "SimConfig",
    "SoleBox",
    "SoleRectangle",
    "StandingPd",
    "StateMapping",
    "ViewerStyle",
    "VizFrame",
    "WalkViewer",
    "build_mujoco",
    "build_standing_pd",
    "default_gait",
    "detect_fall",
    "load_robot",
    "measure_contacts",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "rotation_from_quat_xyzw",
    "step_limits",
    "write_replay",
]

#: Names of :mod:`robots.viz`, imported on first use: meshcat (and IPython, zmq, tornado behind it) costs
#: about 0.25 s of CPU at start-up, which a process that never draws (a pool worker, a CLI run with
#: ``--no-replay``) need not pay.
_VIZ_NAMES = ("ViewerStyle", "WalkViewer", "write_replay")


def __getattr__(name: str) -> object:
    if name in _VIZ_NAMES:
        from robots import viz

        return getattr(viz, name)
    raise AttributeError(f"module 'robots' has no attribute {name!r}")
