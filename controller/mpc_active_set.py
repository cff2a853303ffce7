"""Active-set reuse: solve the MPC's QP on the previous solve's active set and certify it by KKT.

Between two MPC solves 10 ms apart the set of active constraints rarely changes (qpOASES hot starts
report 0 working-set changes most of the time), yet a hot start still refactorises everything. Here the
equality-constrained QP on the previous active set is solved directly,

    [H_FF  A_WF'] [z_F]   [-g_F - H_FB z_B]
    [A_WF  0    ] [lam] = [ u_W - A_WB z_B]        (B: variables at their lower bound, F: the others),

and accepted only if it satisfies all KKT conditions of the full QP: primal feasibility of every row and
bound, non-negative multipliers of the active rows and bounds, stationarity (by construction, checked).
When the guess fails, :func:`repair_active_set` changes it one constraint at a time (drop the most
negative multiplier, else add the most violated constraint) and tries again, a few times; the QP is
strictly convex, so whatever passes the certificate is *the* optimum, and the heuristic only decides how
fast it is found (the caller runs the full solver when it gives up). The QP has the structure of the
MPC's condensed form: rows with an upper bound only (l = -inf) and variables with a lower bound only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

__all__ = ["ActiveSet", "KktCheck", "repair_active_set", "solve_on_active_set"]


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


@dataclass(frozen=True)
class KktCheck:
    """The equality-constrained QP on one working set and how far it is from the full QP's KKT point.

    Attributes:
        z: primal solution (n,); lam_w: multipliers of the working rows; mu: of the fixed bounds.
        worst_row_dual, worst_bound_dual: index into the working rows / fixed bounds of the most negative
            multiplier, or -1 if none is below -tol_dual.
        worst_row_primal, worst_bound_primal: index (into all rows / all variables) of the most violated
            row / lower bound, or -1 if none is violated by more than tol_primal.
        stationary: the stationarity residual on the free variables is within tolerance.
    """

    z: np.ndarray
    lam_w: np.ndarray
    mu: np.ndarray
    worst_row_dual: int
    worst_bound_dual: int
    worst_row_primal: int
    worst_bound_primal: int
    stationary: bool

    @property
    def certified(self) -> bool:
        """All KKT conditions of the full QP hold."""
        return self.stationary and max(self.worst_row_dual, self.worst_bound_dual,
                                       self.worst_row_primal, self.worst_bound_primal) < 0


def _check(h: np.ndarray, g: np.ndarray, a: np.ndarray, u: np.ndarray, lbx: np.ndarray, active: ActiveSet,
           tol_primal: float, tol_dual: float) -> KktCheck | None:
    """Solve on ``active`` and measure the KKT conditions; None if the KKT matrix is singular."""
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
    if info != 0 or not np.isfinite(sol).all():  # singular: a dependent working set
        return None
    z[free] = sol[:n_f]
    lam_w = sol[n_f:]  # H z + g + A_W' lam = mu (bound multipliers, >= 0 at lower bounds)
    grad = h @ z + g + a[rows].T @ lam_w
    mu = grad[fixed]

    def worst_low(values: np.ndarray, tol: float) -> int:
        if not values.size:
            return -1
        i = int(np.argmin(values))
        return i if values[i] < -tol else -1

    stationary = not n_f or np.abs(grad[free]).max() <= tol_dual * (1.0 + np.abs(g).max())
    viol = u - a @ z
    below = z - lbx
    below[fixed] = np.inf
    return KktCheck(z=z, lam_w=lam_w, mu=mu, worst_row_dual=worst_low(lam_w, tol_dual),
                    worst_bound_dual=worst_low(mu, tol_dual), worst_row_primal=worst_low(viol, tol_primal),
                    worst_bound_primal=worst_low(below, tol_primal), stationary=bool(stationary))


def _multipliers(check: KktCheck, active: ActiveSet, m: int, n: int) -> tuple[np.ndarray, np.ndarray,
                                                                              np.ndarray]:
    lam_a = np.zeros(m)
    lam_a[active.rows] = check.lam_w
    lam_x = np.zeros(n)
    lam_x[active.bounds] = -check.mu
    return check.z, lam_a, lam_x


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
    check = _check(h, g, a, u, lbx, active, tol_primal, tol_dual)
    if check is None or not check.certified:
        return None
    return _multipliers(check, active, u.size, g.size)


def repair_active_set(
    h: np.ndarray,
    g: np.ndarray,
    a: np.ndarray,
    u: np.ndarray,
    lbx: np.ndarray,
    active: ActiveSet,
    *,
    max_changes: int,
    tol_primal: float = 1e-9,
    tol_dual: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, ActiveSet, int] | None:
    """Like :func:`solve_on_active_set`, but change the guess up to ``max_changes`` times until certified.

    Each change drops the working constraint with the most negative multiplier, or, if all multipliers are
    non-negative, adds the most violated row or bound (one constraint per change, so the working set stays
    independent in the usual cases; a singular KKT matrix ends the attempt).

    Returns:
        (z, lam_a, lam_x, the certified working set, number of changes), or None (not certified).
    """
    n, m = g.size, u.size
    rows, bounds = active.rows, active.bounds
    for changes in range(max_changes + 1):
        current = ActiveSet(rows, bounds)
        check = _check(h, g, a, u, lbx, current, tol_primal, tol_dual)
        if check is None:
            return None
        if check.certified:
            return (*_multipliers(check, current, m, n), current, changes)
        if not check.stationary:
            return None  # ill-conditioned: leave it to the solver
        row_dual = check.lam_w[check.worst_row_dual] if check.worst_row_dual >= 0 else 0.0
        bound_dual = check.mu[check.worst_bound_dual] if check.worst_bound_dual >= 0 else 0.0
        if row_dual < 0.0 or bound_dual < 0.0:
            if row_dual <= bound_dual:
                rows = np.delete(rows, check.worst_row_dual)
            else:
                bounds = np.delete(bounds, check.worst_bound_dual)
            continue
        row_viol = u[check.worst_row_primal] - a[check.worst_row_primal] @ check.z \
            if check.worst_row_primal >= 0 else 0.0
        bound_viol = check.z[check.worst_bound_primal] - lbx[check.worst_bound_primal] \
            if check.worst_bound_primal >= 0 else 0.0
        if row_viol <= bound_viol:
            rows = np.sort(np.append(rows, check.worst_row_primal))
        else:
            bounds = np.sort(np.append(bounds, check.worst_bound_primal))
    return None
