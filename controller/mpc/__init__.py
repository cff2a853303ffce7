"""The receding-horizon LIP MPC: ZMP in the support polygon, the XCoM in the eq. 9 BoS (soft, exact penalty).

Modules: ``config`` (:class:`MpcConfig`), ``model`` (the LIP flow and the XCoM, written once), ``knots``
(the horizon grid), ``footsteps`` and ``step_bos`` (the footstep variables: reference, layout,
the moving eq. 9 BoS), ``reference`` and ``from_plan`` (:class:`MpcReference` from a saddle-space plan),
``problem`` (the parametric QP, built once), ``active_set`` (the KKT-certified warm path), ``solution``
(:class:`MpcSolution`) and ``mpc`` (:class:`Mpc`: pack, solve, check the status, report).
"""

from controller.mpc.config import BACKENDS, CONSTRAINT_SETS, FORMULATIONS, MpcConfig
from controller.mpc.footsteps import FootstepReference, StepAdaptation
from controller.mpc.from_plan import mpc_reference_from_plan
from controller.mpc.knots import knot_times
from controller.mpc.mpc import Mpc
from controller.mpc.problem import MpcProblem, build_problem
from controller.mpc.reference import MpcReference
from controller.mpc.solution import ComReference, MpcSolution

__all__ = [
    "BACKENDS",
    "CONSTRAINT_SETS",
    "FORMULATIONS",
    "ComReference",
    "FootstepReference",
    "Mpc",
    "MpcConfig",
    "MpcProblem",
    "MpcReference",
    "MpcSolution",
    "StepAdaptation",
    "build_problem",
    "knot_times",
    "mpc_reference_from_plan",
]
