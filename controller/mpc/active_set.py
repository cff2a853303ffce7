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
import scipy.sparse as sp
from scipy.linalg import lapack

__all__ = ["ActiveSet", "BandedKkt", "KktCheck", "repair_active_set", "solve_on_active_set"]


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
        z: primal solution (n,); lam_w: multipliers of the working rows; lam_eq: of the equality rows
            (any sign); mu: of the fixed bounds.
        worst_row_dual, worst_bound_dual: index into the working rows / fixed bounds of the most negative
            multiplier, or -1 if none is below -tol_dual.
        worst_row_primal, worst_bound_primal: index (into all rows / all variables) of the most violated
            row / lower bound, or -1 if none is violated by more than tol_primal.
        row_gap, bound_gap: their (negative) margins u - a z / z - lbx, 0 if none is violated.
        stationary: the stationarity residual on the free variables is within tolerance.
    """

    z: np.ndarray
    lam_w: np.ndarray
    lam_eq: np.ndarray
    mu: np.ndarray
    worst_row_dual: int
    worst_bound_dual: int
    worst_row_primal: int
    worst_bound_primal: int
    row_gap: float
    bound_gap: float
    stationary: bool

    @property
    def certified(self) -> bool:
        """All KKT conditions of the full QP hold."""
        return self.stationary and max(self.worst_row_dual, self.worst_bound_dual,
                                       self.worst_row_primal, self.worst_bound_primal) < 0


class BandedKkt:
    """The working-set KKT system of a stage-structured QP, solved as a banded LU (LAPACK dgbsv).

    The unknowns (free variables and multipliers of the working rows) are sorted by stage keys
    (``MpcProblem.var_stage`` / ``row_stage``); every row and Hessian entry couples neighbouring stages
    only, so the matrix is banded with a bandwidth set by one stage's size: the cost is linear in the
    number of knots (a dense factorisation is cubic).

    Args:
        h: the constant Hessian (n, n), sparse.
        a_rows, a_cols: the fixed pattern of A, in the order of its nonzero values (COO indices).
        var_stage (n,), row_stage (m,): stage keys.
    """

    def __init__(self, h: sp.spmatrix, a_rows: np.ndarray, a_cols: np.ndarray, var_stage: np.ndarray,
                 row_stage: np.ndarray) -> None:
        h_coo = sp.coo_matrix(h)
        self._h = (h_coo.row.astype(np.int64), h_coo.col.astype(np.int64), h_coo.data.astype(float))
        self._a = (np.asarray(a_rows, np.int64), np.asarray(a_cols, np.int64))
        self._var_stage, self._row_stage = np.asarray(var_stage, float), np.asarray(row_stage, float)
        self.a_values = np.zeros(self._a[0].size)  # set by the caller before each solve

    def h_dot(self, z: np.ndarray) -> np.ndarray:
        """H z."""
        hr, hc, hv = self._h
        return np.bincount(hr, weights=hv * z[hc], minlength=self._var_stage.size)

    def a_dot(self, z: np.ndarray) -> np.ndarray:
        """A z (with the current ``a_values``)."""
        ar, ac = self._a
        return np.bincount(ar, weights=self.a_values * z[ac], minlength=self._row_stage.size)

    def at_dot(self, lam: np.ndarray) -> np.ndarray:
        """A' lam."""
        ar, ac = self._a
        return np.bincount(ac, weights=self.a_values * lam[ar], minlength=self._var_stage.size)

    def solve(self, rows: np.ndarray, free: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
        """Solve [H_FF A_WF'; A_WF 0] x = rhs (free variables first, then rows); None if singular."""
        n, m = self._var_stage.size, self._row_stage.size
        n_f = free.size
        keys = np.concatenate([self._var_stage[free], self._row_stage[rows]])
        order = np.argsort(keys, kind="stable")
        pos = np.empty(order.size, dtype=np.int64)
        pos[order] = np.arange(order.size)
        var_pos = np.full(n, -1, dtype=np.int64)
        var_pos[free] = pos[:n_f]
        row_pos = np.full(m, -1, dtype=np.int64)
        row_pos[rows] = pos[n_f:]
        hr, hc, hv = self._h
        hi, hj = var_pos[hr], var_pos[hc]
        keep = (hi >= 0) & (hj >= 0)
        ar, ac = self._a
        ai, aj = row_pos[ar], var_pos[ac]
        keep_a = (ai >= 0) & (aj >= 0)
        ai, aj, av = ai[keep_a], aj[keep_a], self.a_values[keep_a]
        i = np.concatenate([hi[keep], ai, aj])
        j = np.concatenate([hj[keep], aj, ai])
        v = np.concatenate([hv[keep], av, av])
        size = order.size
        if size == 0:
            return np.zeros(0)
        kl = int(np.max(i - j, initial=0))
        ku = int(np.max(j - i, initial=0))
        ab = np.zeros((2 * kl + ku + 1, size))
        np.add.at(ab, (kl + ku + i - j, j), v)
        _, _, x, info = lapack.dgbsv(kl, ku, ab, rhs[order])
        if info != 0:
            return None
        return x[pos]


class _DenseKkt:
    """Dense H and A; the KKT system by a dense LU (LAPACK dgesv, low call overhead)."""

    def __init__(self, h: np.ndarray, a: np.ndarray) -> None:
        self.h, self.a = h, a

    def h_dot(self, z: np.ndarray) -> np.ndarray:
        return self.h @ z

    def a_dot(self, z: np.ndarray) -> np.ndarray:
        return self.a @ z

    def at_dot(self, lam: np.ndarray) -> np.ndarray:
        return lam @ self.a

    def solve(self, rows: np.ndarray, free: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
        n_f, n_w = free.size, rows.size
        a_wf = self.a[rows[:, None], free]
        kkt = np.zeros((n_f + n_w, n_f + n_w))
        kkt[:n_f, :n_f] = self.h[free[:, None], free]
        kkt[n_f:, :n_f] = a_wf
        kkt[:n_f, n_f:] = a_wf.T
        _, _, sol, info = lapack.dgesv(kkt, rhs)  # LU with partial pivoting
        return None if info != 0 else sol


def _check(kkt: BandedKkt | _DenseKkt, g: np.ndarray, u: np.ndarray, lbx: np.ndarray, active: ActiveSet,
           tol_primal: float, tol_dual: float, eq_rows: np.ndarray) -> KktCheck | None:
    """Solve on ``active`` (plus the equality rows) and measure the KKT conditions; None if singular."""
    n = g.size
    rows = np.concatenate([eq_rows, active.rows]) if eq_rows.size else active.rows
    fixed = active.bounds
    free = active.free(n)
    n_f, n_w = free.size, rows.size
    if n_w > n_f:
        return None
    z = lbx.copy()
    z[free] = 0.0
    rhs = np.empty(n_f + n_w)
    rhs[:n_f] = -g[free]
    rhs[n_f:] = u[rows]
    if np.any(z[fixed] != 0.0):
        rhs[:n_f] -= kkt.h_dot(z)[free]
        rhs[n_f:] -= kkt.a_dot(z)[rows]
    sol = kkt.solve(rows, free, rhs)
    if sol is None or not np.isfinite(sol).all():  # singular: a dependent working set
        return None
    z[free] = sol[:n_f]
    lam = np.zeros(u.size)
    lam[rows] = sol[n_f:]  # H z + g + A_W' lam = mu (bound multipliers, >= 0 at lower bounds)
    grad = kkt.h_dot(z) + g + kkt.at_dot(lam)
    mu = grad[fixed]
    lam_w = sol[n_f + eq_rows.size :]

    def worst_low(values: np.ndarray, tol: float) -> int:
        if not values.size:
            return -1
        i = int(np.argmin(values))
        return i if values[i] < -tol else -1

    stationary = not n_f or np.abs(grad[free]).max() <= tol_dual * (1.0 + np.abs(g).max())
    viol = u - kkt.a_dot(z)
    viol[eq_rows] = np.inf  # held by construction (they are in every working set)
    below = z - lbx
    below[fixed] = np.inf
    worst_row, worst_bound = worst_low(viol, tol_primal), worst_low(below, tol_primal)
    return KktCheck(z=z, lam_w=lam_w, lam_eq=sol[n_f : n_f + eq_rows.size], mu=mu,
                    worst_row_dual=worst_low(lam_w, tol_dual), worst_bound_dual=worst_low(mu, tol_dual),
                    worst_row_primal=worst_row, worst_bound_primal=worst_bound,
                    row_gap=float(viol[worst_row]) if worst_row >= 0 else 0.0,
                    bound_gap=float(below[worst_bound]) if worst_bound >= 0 else 0.0,
                    stationary=bool(stationary))


def _multipliers(check: KktCheck, active: ActiveSet, eq_rows: np.ndarray, m: int,
                 n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lam_a = np.zeros(m)
    lam_a[eq_rows] = check.lam_eq
    lam_a[active.rows] = check.lam_w
    lam_x = np.zeros(n)
    lam_x[active.bounds] = -check.mu
    return check.z, lam_a, lam_x


def _eq_rows(eq_rows: np.ndarray | None) -> np.ndarray:
    return np.zeros(0, np.int64) if eq_rows is None else np.asarray(eq_rows, np.int64)


def _without(rows: np.ndarray, eq: np.ndarray, m: int) -> np.ndarray:
    """``rows`` minus the equality rows (a solver's multipliers mark them active too)."""
    if not eq.size:
        return rows
    is_eq = np.zeros(m, dtype=bool)
    is_eq[eq] = True
    return rows[~is_eq[rows]]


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
    eq_rows: np.ndarray | None = None,
    banded: BandedKkt | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Solve min 1/2 z'Hz + g'z s.t. A z <= u, z >= lbx on ``active``; None unless KKT-certified.

    Args:
        h: Hessian (n, n), symmetric positive definite on the free variables; g: (n,).
        a: rows (m, n); u: their upper bounds (m,) (finite or +inf); lbx: lower bounds (n,) (or -inf).
        active: the working set guess.
        tol_primal: allowed constraint violation; tol_dual: allowed negative multiplier / residual.
        eq_rows: rows held as equalities A z = u (always in the working set, multipliers of any sign).
        banded: solve the KKT system in stage order as a banded LU, with H and A (``banded.a_values``)
            from it (``h`` and ``a`` are then not used); default: dense ``h``, ``a`` and a dense LU.

    Returns:
        (z (n,), lam_a (m,), lam_x (n,)) in CasADi's sign convention, or None if the guess is not optimal
        (a multiplier is negative, a constraint is violated, or the KKT matrix is singular).
    """
    eq = _eq_rows(eq_rows)
    active = ActiveSet(_without(active.rows, eq, u.size), active.bounds)
    kkt = _DenseKkt(h, a) if banded is None else banded
    check = _check(kkt, g, u, lbx, active, tol_primal, tol_dual, eq)
    if check is None or not check.certified:
        return None
    return _multipliers(check, active, eq, u.size, g.size)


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
    eq_rows: np.ndarray | None = None,
    banded: BandedKkt | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, ActiveSet, int] | None:
    """Like :func:`solve_on_active_set`, but change the guess up to ``max_changes`` times until certified.

    Each change drops the working constraint with the most negative multiplier, or, if all multipliers are
    non-negative, adds the most violated row or bound (one constraint per change, so the working set stays
    independent in the usual cases; a singular KKT matrix ends the attempt). ``eq_rows`` and ``banded``
    as in :func:`solve_on_active_set`.

    Returns:
        (z, lam_a, lam_x, the certified working set (without ``eq_rows``), number of changes), or None.
    """
    n, m = g.size, u.size
    eq = _eq_rows(eq_rows)
    rows, bounds = _without(active.rows, eq, m), active.bounds
    kkt = _DenseKkt(h, a) if banded is None else banded
    for changes in range(max_changes + 1):
        current = ActiveSet(rows, bounds)
        check = _check(kkt, g, u, lbx, current, tol_primal, tol_dual, eq)
        if check is None:
            return None
        if check.certified:
            return (*_multipliers(check, current, eq, m, n), current, changes)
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
        if check.row_gap <= check.bound_gap:
            rows = np.sort(np.append(rows, check.worst_row_primal))
        else:
            bounds = np.sort(np.append(bounds, check.worst_bound_primal))
    return None
