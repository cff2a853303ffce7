"""OSQP called directly on the CasADi-generated sparse matrices: set up once, then updated in place."""

from __future__ import annotations

import numpy as np
import osqp
import scipy.sparse as sp

from controller.mpc.backends.base import BackendResult, QpNumbers, WarmStart
from controller.mpc.config import MpcSolverConfig
from controller.mpc.problem import MpcProblem
from reference.errors import raise_if_interrupted

__all__ = ["OsqpBackend"]

_USABLE = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_INTERRUPTED = osqp.SolverStatus.OSQP_SIGINT


class OsqpBackend:
    """ADMM (OSQP) on the fixed pattern, warm-started from the previous solution; needs the slack bounds as
    rows (no variable bounds). The condensed form updates P as well (it depends on the parameters)."""

    name = "osqp"
    uses_warm_start = True

    def __init__(self, problem: MpcProblem, config: MpcSolverConfig) -> None:
        self.problem, self.config = problem, config
        self._solver: osqp.OSQP | None = None

    def _setup(self, numbers: QpNumbers) -> osqp.OSQP:
        cfg, prob = self.config, self.problem
        a = sp.csc_matrix((numbers.a_nz.copy(), prob.a_indices, prob.a_indptr),
                          shape=(prob.n_con, prob.n_var))
        p_up = sp.csc_matrix((numbers.p_upper_nz.copy(), prob.p_upper_indices, prob.p_upper_indptr),
                             shape=(prob.n_var, prob.n_var))
        solver = osqp.OSQP()
        solver.setup(p_up, numbers.q, a, numbers.lower, numbers.upper, verbose=False, eps_abs=cfg.eps_abs,
                     eps_rel=cfg.eps_rel, max_iter=cfg.max_iter, polishing=cfg.polish, warm_starting=True,
                     check_termination=cfg.check_termination)
        return solver

    def solve(self, numbers: QpNumbers, warm: WarmStart | None) -> BackendResult:
        """One OSQP solve (usable: solved or solved-inaccurate with a finite x); a SIGINT caught by OSQP
        during the solve is raised as ``KeyboardInterrupt`` (``reference.errors.raise_if_interrupted``)."""
        if self._solver is None:
            self._solver = self._setup(numbers)
        elif self.problem.condensed:
            self._solver.update(q=numbers.q, l=numbers.lower, u=numbers.upper, Ax=numbers.a_nz,
                                Px=numbers.p_upper_nz)
        else:
            self._solver.update(q=numbers.q, l=numbers.lower, u=numbers.upper, Ax=numbers.a_nz)
        if warm is not None:
            self._solver.warm_start(x=warm.z, y=warm.lam_a)
        res = self._solver.solve(raise_error=False)
        raise_if_interrupted(res.info.status_val == _INTERRUPTED)
        ok = res.info.status_val in _USABLE and res.x is not None and bool(np.all(np.isfinite(res.x)))
        return BackendResult(status=res.info.status, ok=ok, z=res.x, lam_a=res.y, lam_x=None,
                             iterations=int(res.info.iter))

    def reset(self) -> None:
        """Nothing carries over but OSQP's own warm start, which the caller passes."""

    def recover(self) -> None:
        """OSQP restarts from any point: nothing to drop."""
