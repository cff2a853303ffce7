"""Working-set reuse for the whole-body QP: solve on the previous tick's active rows, certify by KKT.

One control tick later the set of active constraints of the whole-body QP (stance equalities, a few cone
faces or torque/joint limits) is almost always the same, so instead of running OSQP the equality-constrained
QP on that working set W is solved directly,

    [P_FF  A_WF'] [x_F]   [-q_F]
    [A_WF  0    ] [y_W] = [ b_W ]      b_i = u_i (row at its upper bound) or l_i (at its lower bound),

with F the free variables (the wrench of a foot whose force bounds are ``[0, 0]`` is fixed at 0: its cone
then forces the whole wrench to zero, and its 16 dependent cone rows are left out; the caller passes a fixed
variable as an identity row of P and a zero column of A, so that no indexing is needed). The result is
accepted only if it is a KKT point of the full QP: every row within its bounds, every multiplier of an
inequality with its sign (OSQP's convention: ``y > 0`` at the upper bound, ``y < 0`` at the lower one) and
the linear system solved to rounding error. For a convex QP that is the exact optimum, tighter than OSQP's
tolerance. A rejected guess is corrected (violated rows added, wrongly signed ones dropped) a bounded number
of times before the caller falls back to OSQP, whose multipliers then seed the next working set. Same idea
as controller.mpc.active_set, here with two-sided rows and fixed variables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.wbc.kernels import working_set_kkt_solve

__all__ = ["WorkingSet", "WorkingSetResult"]


@dataclass(frozen=True)
class WorkingSetResult:
    """A KKT-certified solution: ``x`` (n,), ``y`` (m,) in OSQP's sign convention, ``corrections`` made
    (fresh arrays, not shared with the solver)."""

    x: np.ndarray
    y: np.ndarray
    corrections: int


class WorkingSet:
    """Working set of a QP ``min 1/2 x'Px + q'x  s.t.  l <= A x <= u`` with n variables and m rows.

    Args:
        n, m: numbers of variables and rows.
        tol_primal: accepted bound violation of a row [units of the (scaled) rows].
        tol_dual: accepted multiplier of the wrong sign [units of the (scaled) cost].
        max_corrections: working-set corrections tried before giving up.
        delta: dual regularisation, ``-delta I`` in the (W, W) block: dependent active rows (a wrench at a
            degenerate vertex of its cone) keep the system regular; it shifts the active rows by
            ``delta * y``, far inside ``tol_primal``, which checks it.
        n_dense: when P is ``blkdiag(P_dd, diagonal)`` with the dense block on the first ``n_dense``
            variables (the whole-body QP: v_dot, then the regularised wrenches), the KKT systems are solved by
            the Schur complement (controller.wbc.kernels); default n (one dense block: still Cholesky).
    """

    def __init__(
        self,
        n: int,
        m: int,
        *,
        tol_primal: float = 1e-7,
        tol_dual: float = 1e-7,
        max_corrections: int = 3,
        delta: float = 1e-10,
        n_dense: int | None = None,
    ) -> None:
        self.n, self.m = n, m
        self.tol_primal, self.tol_dual = float(tol_primal), float(tol_dual)
        self.max_corrections = int(max_corrections)
        self.delta = float(delta)
        self.n_dense = n if n_dense is None else int(n_dense)
        self.side = np.zeros(m, dtype=np.int8)  # +1 at upper, -1 at lower, 0 inactive (equalities: +1)

    def set_from_multipliers(self, y: np.ndarray, *, threshold: float = 1e-9) -> None:
        """Rows whose multiplier (OSQP's convention) exceeds ``threshold`` in magnitude become active."""
        self.side[:] = 0
        self.side[y > threshold] = 1
        self.side[y < -threshold] = -1

    def solve(
        self,
        p: np.ndarray,
        q: np.ndarray,
        a: np.ndarray,
        l: np.ndarray,
        u: np.ndarray,
        *,
        allowed: np.ndarray,
        equality: np.ndarray,
    ) -> WorkingSetResult | None:
        """Solve on the working set (corrected up to ``max_corrections`` times); None unless certified.

        Args:
            p: (n, n) symmetric cost matrix (both triangles); q: (n,).
            a: (m, n) rows; l, u: (m,) bounds (``+-inf`` or a solver's large infinity for a missing side).
            allowed: (m,) bool, rows that may enter the working set. A variable fixed at 0 is given as an
                identity row and column of ``p``, a zero ``q`` entry and a zero column of ``a``; rows that
                then are all zero must not be allowed (they are satisfied at 0 and would be singular).
            equality: (m,) bool, rows with ``l == u`` (always in the working set, multiplier of any sign).

        The working set is kept (updated by the corrections) for the next call.
        """
        x = np.empty(self.n)
        y = np.empty(self.m)
        corrections = working_set_kkt_solve(
            p, q, a, l, u, allowed, equality, self.side, self.tol_primal, self.tol_dual,
            self.max_corrections, self.delta, self.n_dense, x, y,
        )  # fmt: skip
        return WorkingSetResult(x, y, corrections) if corrections >= 0 else None
