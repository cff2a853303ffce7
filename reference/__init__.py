"""Saddle-space reference planner (pure numpy): Tiseo, Veluvolu, Ang (2019)."""

from reference.bos import (
    DIAMOND_EDGES,
    BosParams,
    bos_edges,
    bos_halfplanes_from_cops,
    bos_polygon_vertices,
    mos,
    xcom,
)
from reference.com_trajectory import ComTrajectory, WalkingPath
from reference.constants import GRAVITY_MPS2
from reference.errors import (
    GeometryError,
    InvalidParameterError,
    RobotModelError,
    SaddlewalkError,
    SolverError,
)
from reference.gait_laws import (
    AMPLITUDE_LAWS,
    amplitude_m,
    cadence_sps,
    heel_strike_extension_m,
    lip_omega0_rps,
    oscillation_frequency_rps,
)
from reference.gait_plan import ComZmpSample, Plan
from reference.human_gait import compare_with_orendurff, comparison_table
from reference.pendulum_potential import pendulum_height, potential, potential_gradient
from reference.plan_types import ContactPhase, Footstep, PlanSample
from reference.planner import plan
from reference.replan import replan_steps
from reference.request import GaitRequest, WalkerGeometry
from reference.saddle import SaddleFrame, saddle_frame, saddle_point_appendix_a, ss_to_ts, ts_to_ss
from reference.step_limits import StepLimits
from reference.support import convex_hull, halfplanes_to_polygon, hull_halfplanes, sole_corners
from reference.swing import clearance_profile, swing_ap_position, swing_ap_position_jet
from reference.swing_retarget import RetargetedSwing, SwingState, retarget_swing

__all__ = [
    "AMPLITUDE_LAWS",
    "DIAMOND_EDGES",
    "GRAVITY_MPS2",
    "BosParams",
    "ComTrajectory",
    "ComZmpSample",
    "ContactPhase",
    "Footstep",
    "GaitRequest",
    "GeometryError",
    "InvalidParameterError",
    "Plan",
    "PlanSample",
    "RetargetedSwing",
    "RobotModelError",
    "SaddleFrame",
    "SaddlewalkError",
    "SolverError",
    "StepLimits",
    "SwingState",
    "WalkerGeometry",
    "WalkingPath",
    "amplitude_m",
    "bos_edges",
    "bos_halfplanes_from_cops",
    "bos_polygon_vertices",
    "cadence_sps",
    "clearance_profile",
    "compare_with_orendurff",
    "comparison_table",
    "convex_hull",
    "halfplanes_to_polygon",
    "heel_strike_extension_m",
    "hull_halfplanes",
    "lip_omega0_rps",
    "mos",
    "oscillation_frequency_rps",
    "pendulum_height",
    "plan",
    "potential",
    "potential_gradient",
    "replan_steps",
    "retarget_swing",
    "saddle_frame",
    "saddle_point_appendix_a",
    "sole_corners",
    "ss_to_ts",
    "swing_ap_position",
    "swing_ap_position_jet",
    "ts_to_ss",
    "xcom",
]
