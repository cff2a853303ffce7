"""The receding-horizon LIP MPC: ZMP in the support polygon, the XCoM in the eq. 9 BoS (soft, exact penalty).

Data flow: ``MpcReference`` (``reference``, or ``from_plan`` from a saddle-space plan, at the knots of
``knots``) -> ``Mpc.solve`` (``mpc``) -> ``MpcSolution`` (``solution``). Inside ``Mpc``:

- ``config``: :class:`MpcConfig` = :class:`MpcProblemConfig` (horizon, weights, constraints: what the QP
  asks) + :class:`MpcSolverConfig` (formulation, backend, active-set reuse, tolerances: how it is solved);
- ``model``: the LIP coefficients and the one LIP flow (the XCoM is ``reference.bos.xcom``);
- ``problem``: the parametric QP, built once with CasADi (:func:`build_problem`), condensed or sparse;
- ``backends``: one class per QP solver behind ``solve(QpNumbers, WarmStart) -> BackendResult`` (daqp,
  qpOASES, OSQP and HiGHS through casadi.conic, OSQP direct) and the KKT-certified active-set path in
  front of them (``ActiveSetFirst``, on ``active_set``'s dense or banded working-set solves);
- ``warm_start``: the previous solution moved to the new knots; ``diagnosis``: margins, violations, status;
- step adaptation (``MpcProblemConfig.step_adaptation``): ``footsteps`` (:class:`FootstepReference`,
  :class:`StepAdaptation`, the per-knot layout), ``step_kernels`` (the layout compiled), ``step_bos`` (the
  moving eq. 9 BoS polygon and its linearisation), ``step_problem`` (the footstep terms of the QP),
  ``step_numbers`` (their per-solve numbers and the report against the adapted polygons).
"""

from controller.mpc.backends import BackendResult, QpBackend, make_backend
from controller.mpc.config import (
    BACKENDS,
    CONSTRAINT_SETS,
    FORMULATIONS,
    MpcConfig,
    MpcProblemConfig,
    MpcSolverConfig,
)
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
    "BackendResult",
    "ComReference",
    "FootstepReference",
    "Mpc",
    "MpcConfig",
    "MpcProblem",
    "MpcProblemConfig",
    "MpcReference",
    "MpcSolution",
    "MpcSolverConfig",
    "QpBackend",
    "StepAdaptation",
    "build_problem",
    "knot_times",
    "make_backend",
    "mpc_reference_from_plan",
]
