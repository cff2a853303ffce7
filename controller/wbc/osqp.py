"""OSQP for a QP whose sparsity pattern never changes: set up once, then update numbers and solve.

Setup goes through OSQP's public Python interface (it validates the data). Each tick then calls the
extension's solver object directly (``update_data_vec``, ``update_data_mat``, ``solve``): the public
wrapper re-reads constants, clips the bounds and copies every field of ``info`` and four solution vectors
into new Python objects per call, which costs more than a warm-started solve's iterations here. If the
installed osqp lacks that object, the public interface is used for every call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp

from controller.wbc.problem import QpMatrices
from reference.errors import raise_if_interrupted

__all__ = ["OsqpResult", "PatternOsqp"]

_SOLVED = osqp.SolverStatus.OSQP_SOLVED
_INTERRUPTED = osqp.SolverStatus.OSQP_SIGINT


@dataclass(frozen=True)
class OsqpResult:
    """One solve: ``solved`` is OSQP's status ``solved`` with a finite x; ``x``, ``y`` are copies."""

    solved: bool
    status: str
    iterations: int
    x: np.ndarray
    y: np.ndarray


class PatternOsqp:
    """OSQP on a fixed pattern. ``settings`` are OSQP's keyword settings (``eps_abs``, ``max_iter``...)."""

    def __init__(self, mats: QpMatrices, **settings: object) -> None:
        self._wrapper = osqp.OSQP()
        self._wrapper.setup(mats.P, mats.q, mats.A, mats.l, mats.u, **settings)
        self.infinity = float(self._wrapper.constant("OSQP_INFTY"))
        ext = getattr(self._wrapper, "_solver", None)
        needed = ("update_data_vec", "update_data_mat", "solve", "info", "solution")
        self._ext = ext if ext is not None and all(hasattr(ext, a) for a in needed) else None

    @property
    def direct(self) -> bool:
        """True when the extension object is called directly."""
        return self._ext is not None

    def update(self, px: np.ndarray, q: np.ndarray, ax: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        """New numbers in the fixed pattern; ``l``, ``u`` must already be clipped to ``+-infinity``."""
        if self._ext is None:
            self._wrapper.update(Px=px, q=q, Ax=ax, l=l, u=u)
            return
        self._ext.update_data_vec(q=q, l=l, u=u)
        self._ext.update_data_mat(P_x=px, P_i=None, A_x=ax, A_i=None)

    def update_settings(self, **settings: object) -> None:
        self._wrapper.update_settings(**settings)

    def warm_start(self, x: np.ndarray, y: np.ndarray) -> None:
        self._wrapper.warm_start(x=x, y=y)

    def solve(self) -> OsqpResult:
        """Solve (warm-started from the previous solution) and check the status; a SIGINT caught by OSQP
        during the solve is raised as ``KeyboardInterrupt`` (``reference.errors.raise_if_interrupted``)."""
        if self._ext is None:
            res = self._wrapper.solve(raise_error=False)
            status_val, status, iterations, x, y = (
                res.info.status_val, res.info.status, res.info.iter, np.array(res.x), np.array(res.y)
            )  # fmt: skip
        else:
            self._ext.solve()
            info = self._ext.info
            solution = self._ext.solution
            status_val, status, iterations = info.status_val, info.status, info.iter
            x, y = np.array(solution.x), np.array(solution.y)
        raise_if_interrupted(status_val == _INTERRUPTED)
        solved = status_val == _SOLVED and np.isfinite(x @ x)
        return OsqpResult(bool(solved), str(status), int(iterations), x, y)
