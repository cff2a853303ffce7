"""Active-set reuse: solve the MPC's QP on the previous solve's active set and certify it by KKT.

Between two MPC solves 10 ms apart the set of active constraints rarely changes (qpOASES hot starts
report 0 working-set changes most of the time), yet a hot start still refactorises everything. Here the
equality-constrained QP on the previous active set is solved directly,

    [H_FF  A_WF'] [z_F]   [-g_F - H_FB z_B]
    [A_WF  0    ] [lam] = [ u_W - A_WB z_B]        (B: variables at their lower bound, F: the others),

and accepted only if it satisfies all KKT conditions of the full QP: primal feasibility of every row and
bound, non-negative multipliers of the active rows and bounds, stationarity (by construction, checked).
A rejected guess costs one small solve and the caller runs the full solver. The QP has the structure of
the MPC's condensed form: rows with an upper bound only (l = -inf) and variables with a lower bound only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

__all__ = ["ActiveSet", "solve_on_active_set"]


@dataclass(frozen=True)
class ActiveSet:
    """Working set: indices of active rows (A z = u) and of variables at their lower bound (z = l_x)."""

    rows: np.ndarray
    bounds: np.ndarray

    @classmethod
    def from_multipliers(cls, lam_a: np.ndarray, lam_x: np.ndarray, tol: float = 1e-12) -> ActiveSet:
        """From a solver's multipliers (CasADi sign convention: > 0 upper-active row, < 0 lower bound)."""
        return cls(rows=np.flatnonzero(lam_a > tol), bounds=np.flatnonzero(lam_x < -tol))

    def free(self, n: int) -> np.ndarray:
        """Indices of the variables not fixed at a bound."""
        mask = np.ones(n, dtype=bool)
        mask[self.bounds] = False
        return np.flatnonzero(mask)


def solve_on_active_set(
    h: np.ndarray,
    g: np.ndarray,
    a: np.ndarray,
    u: np.ndarray,
    lbx: np.ndarray,
    active: ActiveSet,
    *,
    tol_primal: float = 1e-9,
    tol_dual: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Solve min 1/2 z'Hz + g'z s.t. A z <= u, z >= lbx on ``active``; None unless KKT-certified.

    Args:
        h: Hessian (n, n), symmetric positive definite on the free variables; g: (n,).
        a: rows (m, n); u: their upper bounds (m,) (finite or +inf); lbx: lower bounds (n,) (or -inf).
        active: the working set guess.
        tol_primal: allowed constraint violation; tol_dual: allowed negative multiplier / residual.

    Returns:
        (z (n,), lam_a (m,), lam_x (n,)) in CasADi's sign convention, or None if the guess is not optimal
        (a multiplier is negative, a constraint is violated, or the KKT matrix is singular).
    """
    n = g.size
    rows, fixed = active.rows, active.bounds
    free = active.free(n)
    n_f, n_w = free.size, rows.size
    if n_w > n_f:
        return None
    z = lbx.copy()
    z[free] = 0.0
    a_wf = a[rows[:, None], free]
    kkt = np.zeros((n_f + n_w, n_f + n_w))
    kkt[:n_f, :n_f] = h[free[:, None], free]
    kkt[n_f:, :n_f] = a_wf
    kkt[:n_f, n_f:] = a_wf.T
    rhs = np.empty(n_f + n_w)
    rhs[:n_f] = -g[free]
    rhs[n_f:] = u[rows]
    z_b = z[fixed]
    if np.any(z_b != 0.0):
        rhs[:n_f] -= h[free[:, None], fixed] @ z_b
        rhs[n_f:] -= a[rows[:, None], fixed] @ z_b
    _, _, sol, info = lapack.dgesv(kkt, rhs)  # LU with partial pivoting (LAPACK, low call overhead)
    if info != 0:  # singular: a dependent working set
        return None
    z[free] = sol[:n_f]
    lam_w = sol[n_f:]  # H z + g + A_W' lam = mu (bound multipliers, >= 0 at lower bounds)
    if not np.isfinite(sol).all() or (n_w and lam_w.min() < -tol_dual):
        return None
    grad = h @ z + g + a[rows].T @ lam_w
    mu = grad[fixed]
    if fixed.size and mu.min() < -tol_dual:
        return None
    if n_f and np.abs(grad[free]).max() > tol_dual * (1.0 + np.abs(g).max()):
        return None  # stationarity lost to ill-conditioning
    if np.max(a @ z - u, initial=-np.inf) > tol_primal or (z[free] < lbx[free] - tol_primal).any():
        return None
    lam_a = np.zeros(a.shape[0])
    lam_a[rows] = lam_w
    lam_x = np.zeros(n)
    lam_x[fixed] = -mu
    return z, lam_a, lam_x
