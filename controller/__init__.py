"""CasADi MPC with eq. 9 margin-of-stability constraints, a Pinocchio + OSQP whole-body QP, and the walk."""

from controller.mpc import Mpc, MpcConfig, MpcReference, MpcSolution, mpc_reference_from_plan
from controller.walk import PushConfig, WalkConfig, WalkResult, run_walk, save_outputs
from controller.walk_summary import WalkSummary, summarize
from controller.wbc import Wbc, WbcCommand, WbcConfig, WbcReference

__all__ = [
    "Mpc",
    "MpcConfig",
    "MpcReference",
    "MpcSolution",
    "PushConfig",
    "WalkConfig",
    "WalkResult",
    "WalkSummary",
    "Wbc",
    "WbcCommand",
    "WbcConfig",
    "WbcReference",
    "mpc_reference_from_plan",
    "run_walk",
    "save_outputs",
    "summarize",
]
