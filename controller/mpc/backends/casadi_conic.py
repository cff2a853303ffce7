"""QP solvers behind ``casadi.conic`` (daqp, qpOASES, OSQP, HiGHS), called through a zero-copy buffer.

One class per plugin; they differ only in their options (and daqp in how it reports its status). The
solver is built once on the problem's fixed sparsity patterns, its inputs bound to the :class:`QpNumbers`
buffers and its outputs to arrays of its own, so a solve copies nothing.
"""

from __future__ import annotations

from typing import Any, ClassVar

import casadi as ca
import numpy as np

from controller.mpc.backends.base import BackendResult, QpNumbers, WarmStart
from controller.mpc.config import MpcSolverConfig
from controller.mpc.problem import MpcProblem

__all__ = ["CasadiConicBackend", "CasadiOsqpBackend", "DaqpBackend", "HighsBackend", "QpoasesBackend"]

_DAQP_FLAGS = {2: "soft optimal", 1: "optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
               -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set"}


class CasadiConicBackend:
    """``casadi.conic(plugin)`` on the fixed patterns (subclasses name the plugin and its options)."""

    plugin: ClassVar[str] = ""
    uses_warm_start: ClassVar[bool] = False

    def __init__(self, problem: MpcProblem, config: MpcSolverConfig) -> None:
        self.problem, self.config = problem, config
        self._run: Any = None
        self._bound: QpNumbers | None = None

    @property
    def name(self) -> str:
        """``"casadi:<plugin>"``."""
        return f"casadi:{self.plugin}"

    @property
    def built(self) -> bool:
        """The solver is built (False before the first solve and after :meth:`recover`)."""
        return self._run is not None

    def options(self) -> dict[str, Any]:
        """The plugin's options (``error_on_fail`` is always off: the status is checked instead)."""
        return {}

    def status_text(self, status: Any) -> str:
        """The solver's ``return_status`` as text."""
        return str(status)

    def _build(self, numbers: QpNumbers) -> None:
        prob = self.problem
        a_sp = ca.Sparsity(prob.n_con, prob.n_var, prob.a_indptr.tolist(), prob.a_indices.tolist())
        h_sp = ca.Sparsity(prob.n_var, prob.n_var, prob.p_full_indptr.tolist(), prob.p_full_indices.tolist())
        solver = ca.conic("mpc_qp", self.plugin, {"h": h_sp, "a": a_sp}, {"error_on_fail": False,
                                                                          **self.options()})
        buf, run = solver.buffer()
        n = prob.n_var
        self._io = {
            "lbx": prob.lbx.copy(), "ubx": np.full(n, np.inf), "x0": np.zeros(n),
            "lam_x0": np.zeros(n), "lam_a0": np.zeros(prob.n_con), "q": np.zeros(0), "p": np.zeros(0),
            "x": np.zeros(n), "cost": np.zeros(1), "lam_a": np.zeros(prob.n_con), "lam_x": np.zeros(n),
        }
        inputs = {"h": numbers.p_full_nz, "g": numbers.q, "a": numbers.a_nz, "lba": numbers.lower,
                  "uba": numbers.upper}
        for i, name in enumerate(ca.conic_in()):
            buf.set_arg(i, memoryview(inputs[name] if name in inputs else self._io[name]))
        for i, name in enumerate(ca.conic_out()):
            buf.set_res(i, memoryview(self._io[name]))
        self._solver, self._buf, self._run, self._bound = solver, buf, run, numbers

    def solve(self, numbers: QpNumbers, warm: WarmStart | None) -> BackendResult:
        """One conic solve (usable: CasADi's ``success`` and a finite x)."""
        if self._run is None or numbers is not self._bound:
            self._build(numbers)
        io = self._io
        if warm is not None:
            io["x0"][:] = warm.z
            io["lam_a0"][:] = warm.lam_a
        self._run()
        stats = self._buf.stats()
        x = io["x"].copy()
        ok = bool(stats.get("success", False)) and bool(np.all(np.isfinite(x)))
        return BackendResult(status=self.status_text(stats.get("return_status", "unknown")), ok=ok, z=x,
                             lam_a=io["lam_a"].copy(), lam_x=io["lam_x"].copy(),
                             iterations=int(stats.get("iter_count", -1)))

    def reset(self) -> None:
        """Nothing carries over but the solver's own hot start, which stays."""

    def recover(self) -> None:
        """Rebuild the solver on the next solve (qpOASES cannot hot-start from an unsolved QP)."""
        self._run = None


class DaqpBackend(CasadiConicBackend):
    """daqp (dual active set; the default). The sparse form's Hessian is only semidefinite (x_0 has no
    cost): there it runs daqp's proximal iterations (``eps_prox``)."""

    plugin = "daqp"

    def options(self) -> dict[str, Any]:
        """daqp's iteration limit, and proximal iterations for the sparse form."""
        prox = {} if self.problem.condensed else {"eps_prox": 1e-6}
        return {"daqp": {"iter_limit": self.config.max_iter, **prox}}

    def status_text(self, status: Any) -> str:
        """daqp reports an exit flag: "daqp <flag>: <meaning>"."""
        if isinstance(status, (int, float)):
            return f"daqp {int(status)}: {_DAQP_FLAGS.get(int(status), 'unknown')}"
        return str(status)


class QpoasesBackend(CasadiConicBackend):
    """qpOASES (dense, hot-started from its own previous working set)."""

    plugin = "qpoases"

    def options(self) -> dict[str, Any]:
        """Quiet, dense, ``nWSR = max_iter`` working-set recalculations."""
        return {"printLevel": "none", "sparse": False, "nWSR": self.config.max_iter}


class CasadiOsqpBackend(CasadiConicBackend):
    """OSQP through casadi.conic, warm-started in primal and dual."""

    plugin = "osqp"
    uses_warm_start = True

    def options(self) -> dict[str, Any]:
        """The OSQP settings of :class:`MpcSolverConfig` and primal-dual warm starts."""
        cfg = self.config
        return {"osqp": {"verbose": False, "eps_abs": cfg.eps_abs, "eps_rel": cfg.eps_rel,
                         "max_iter": cfg.max_iter, "polish": cfg.polish,
                         "check_termination": cfg.check_termination},
                "warm_start_primal": True, "warm_start_dual": True}


class HighsBackend(CasadiConicBackend):
    """HiGHS (its QP solver; quiet)."""

    plugin = "highs"

    def options(self) -> dict[str, Any]:
        """Quiet."""
        return {"highs": {"output_flag": False}}
