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
as controller.mpc_active_set, here with two-sided rows and fixed variables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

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
    ) -> None:
        self.n, self.m = n, m
        self.tol_primal, self.tol_dual = float(tol_primal), float(tol_dual)
        self.max_corrections = int(max_corrections)
        self.delta = float(delta)
        self.side = np.zeros(m, dtype=np.int8)  # +1 at upper, -1 at lower, 0 inactive (equalities: +1)
        self._kkt: dict[int, np.ndarray] = {}  # KKT work matrices by working-set size

    def _kkt_buffer(self, n_rows: int) -> np.ndarray:
        """The (n + n_rows)^2 KKT work matrix, its (W, W) block already ``-delta I`` (kept per size: LAPACK
        works on a copy, and each solve only rewrites the P and A_W blocks)."""
        kkt = self._kkt.get(n_rows)
        if kkt is None:
            size = self.n + n_rows
            kkt = np.zeros((size, size))
            kkt.reshape(-1)[(size + 1) * self.n :: size + 1] = -self.delta
            self._kkt[n_rows] = kkt
        return kkt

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
        side = self.side
        side[equality] = 1
        side *= allowed
        n = self.n
        tp, td = self.tol_primal, self.tol_dual
        inequality = ~equality
        bound = np.where(side > 0, u, l)
        for corrections in range(self.max_corrections + 1):
            rows = side.nonzero()[0]
            kkt = self._kkt_buffer(rows.size)
            kkt[:n, :n] = p
            a_w = a.take(rows, axis=0)
            kkt[n:, :n] = a_w
            kkt[:n, n:] = a_w.T
            rhs = np.empty(n + rows.size)
            np.negative(q, out=rhs[:n])
            bound.take(rows, out=rhs[n:])
            _, _, sol, info = lapack.dgesv(kkt, rhs)
            if info != 0:
                return None
            x = sol[:n]
            y = np.zeros(self.m)
            y[rows] = sol[n:]
            ax = a @ x
            # Rows left out of the working set hold at any x (no bounds) or at this one (all zero).
            primal_ok = float(np.maximum(ax - u, l - ax).max()) <= tp
            if primal_ok and float((y * (side * inequality)).min()) >= -td:
                residual = kkt @ sol
                residual -= rhs
                if float(residual @ residual) > 1e-18 * (1.0 + float(rhs @ rhs)):
                    return None  # ill-conditioned working set: not solved to rounding error
                return WorkingSetResult(x, y, corrections)
            drop = inequality & (side * y < -td)
            add_upper = (ax > u + tp) & allowed
            add_lower = (ax < l - tp) & allowed
            if not (drop.any() or add_upper.any() or add_lower.any()):
                return None  # an equality row missed or the system ill-conditioned: nothing to correct
            side[drop] = 0
            side[add_upper] = 1
            side[add_lower] = -1
            bound = np.where(side > 0, u, l)
        return None
