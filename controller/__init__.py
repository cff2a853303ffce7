"""CasADi MPC with eq. 9 margin-of-stability constraints, a Pinocchio + OSQP whole-body QP, and the walk.

Subpackages: :mod:`controller.mpc`, :mod:`controller.wbc`, :mod:`controller.walk`.
"""

from controller.mpc import (
    Mpc,
    MpcConfig,
    MpcProblemConfig,
    MpcReference,
    MpcSolution,
    MpcSolverConfig,
    mpc_reference_from_plan,
)
from controller.walk import PushConfig, WalkConfig, WalkResult, WalkSummary, run_walk, save_outputs, summarize
from controller.wbc import Wbc, WbcCommand, WbcConfig, WbcReference

__all__ = [
    "Mpc",
    "MpcConfig",
    "MpcProblemConfig",
    "MpcReference",
    "MpcSolution",
    "MpcSolverConfig",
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
