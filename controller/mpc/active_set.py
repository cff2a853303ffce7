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

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.linalg import lapack

__all__ = ["ActiveSet", "BandedKkt", "KktCheck", "repair_active_set", "solve_on_active_set", "warm_up"]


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
        kkt = _dense_kkt_matrix(self.h, self.a, rows, free)  # [H_FF A_WF'; A_WF 0], one compiled gather
        _, _, sol, info = lapack.dgesv(kkt, rhs)  # LU with partial pivoting
        return None if info != 0 else sol


def _check(kkt: BandedKkt | _DenseKkt, g: np.ndarray, u: np.ndarray, lbx: np.ndarray, active: ActiveSet,
           tol_primal: float, tol_dual: float, eq_rows: np.ndarray) -> KktCheck | None:
    """Solve on ``active`` (plus the equality rows) and measure the KKT conditions; None if singular.

    The products with H and A are ``kkt``'s (BLAS or sparse); the index work around them (the right-hand
    side, scattering the solution, the residuals, the worst multiplier and violation) is three compiled
    calls (:func:`_kkt_rhs`, :func:`_kkt_scatter`, :func:`_kkt_measure`) instead of some thirty numpy ones,
    the same numbers bit for bit."""
    rows = np.concatenate([eq_rows, active.rows]) if eq_rows.size else active.rows
    fixed = active.bounds
    free, z, rhs, shifted = _kkt_rhs(g, u, lbx, rows, fixed)
    n_f, n_w = free.size, rows.size
    if n_w > n_f:
        return None
    if shifted:  # variables fixed away from 0
        rhs[:n_f] -= kkt.h_dot(z)[free]
        rhs[n_f:] -= kkt.a_dot(z)[rows]
    sol = kkt.solve(rows, free, rhs)
    if sol is None:
        return None
    lam = _kkt_scatter(sol, free, rows, z, u.size)  # H z + g + A_W' lam = mu (bound multipliers >= 0)
    if lam is None:  # singular: a dependent working set
        return None
    measured = _kkt_measure(kkt.h_dot(z), g, kkt.at_dot(lam), u, kkt.a_dot(z), z, lbx, sol, free, fixed,
                            eq_rows, tol_primal, tol_dual)
    mu, worst_row_dual, worst_bound_dual, worst_row, worst_bound, row_gap, bound_gap, stationary = measured
    return KktCheck(z=z, lam_w=sol[n_f + eq_rows.size :], lam_eq=sol[n_f : n_f + eq_rows.size], mu=mu,
                    worst_row_dual=worst_row_dual, worst_bound_dual=worst_bound_dual,
                    worst_row_primal=worst_row, worst_bound_primal=worst_bound, row_gap=row_gap,
                    bound_gap=bound_gap, stationary=stationary)


@njit(cache=True)
def _kkt_rhs(g: np.ndarray, u: np.ndarray, lbx: np.ndarray, rows: np.ndarray,
             fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """The free variables (those not in ``fixed``, ascending), z (lbx on the fixed ones, 0 on the free),
    the right-hand side [-g_F; u_W] of the working-set KKT system and whether a fixed z is nonzero (its
    column then moves to the right-hand side, by the caller: ``_check``'s docstring system)."""
    n = g.shape[0]
    is_free = np.ones(n, dtype=np.bool_)
    for i in fixed:
        is_free[i] = False
    n_f = 0
    for i in range(n):
        n_f += is_free[i]
    free = np.empty(n_f, dtype=np.int64)
    z = lbx.copy()
    rhs = np.empty(n_f + rows.shape[0])
    j = 0
    for i in range(n):
        if is_free[i]:
            free[j] = i
            z[i] = 0.0
            rhs[j] = -g[i]
            j += 1
    for r in range(rows.shape[0]):
        rhs[n_f + r] = u[rows[r]]
    shifted = False
    for i in fixed:
        if z[i] != 0.0:
            shifted = True
    return free, z, rhs, shifted


@njit(cache=True)
def _dense_kkt_matrix(h: np.ndarray, a: np.ndarray, rows: np.ndarray, free: np.ndarray) -> np.ndarray:
    """[H_FF A_WF'; A_WF 0] of the free variables and working rows (dense)."""
    n_f, n_w = free.shape[0], rows.shape[0]
    kkt = np.zeros((n_f + n_w, n_f + n_w))
    for i in range(n_f):
        for j in range(n_f):
            kkt[i, j] = h[free[i], free[j]]
    for r in range(n_w):
        for j in range(n_f):
            v = a[rows[r], free[j]]
            kkt[n_f + r, j] = v
            kkt[j, n_f + r] = v
    return kkt


@njit(cache=True)
def _kkt_scatter(sol: np.ndarray, free: np.ndarray, rows: np.ndarray, z: np.ndarray,
                 m: int) -> np.ndarray | None:
    """z on the free variables from the KKT solution (in place) and the row multipliers lam (m,), zero
    off the working rows; None if the solution is not finite (a singular system)."""
    for i in range(sol.shape[0]):
        if not math.isfinite(sol[i]):
            return None
    n_f = free.shape[0]
    for j in range(n_f):
        z[free[j]] = sol[j]
    lam = np.zeros(m)
    for r in range(rows.shape[0]):
        lam[rows[r]] = sol[n_f + r]
    return lam


@njit(inline="always", cache=True)
def _worst_low(values: np.ndarray, tol: float) -> int:
    """Index of the smallest value (np.argmin: the first one, or the first NaN) if it is below -tol, else
    -1 (also when empty)."""
    if values.shape[0] == 0:
        return -1
    i = 0
    for j in range(values.shape[0]):
        if math.isnan(values[j]):
            i = j
            break
        if values[j] < values[i]:
            i = j
    return i if values[i] < -tol else -1


@njit(inline="always", cache=True)
def _abs_max(values: np.ndarray, index: np.ndarray) -> float:
    """max |values[index]| (np.max: NaN if any is NaN); ``index`` non-empty."""
    out = abs(values[index[0]])
    for i in index:
        x = abs(values[i])
        if math.isnan(x):
            return x
        if x > out:
            out = x
    return out


@njit(cache=True)
def _kkt_measure(hz: np.ndarray, g: np.ndarray, at_lam: np.ndarray, u: np.ndarray, az: np.ndarray,
                 z: np.ndarray, lbx: np.ndarray, sol: np.ndarray, free: np.ndarray, fixed: np.ndarray,
                 eq_rows: np.ndarray, tol_primal: float, tol_dual: float
                 ) -> tuple[np.ndarray, int, int, int, int, float, float, bool]:
    """The KKT measures of a working-set solution from grad = (H z + g) + A' lam and A z: the fixed
    bounds' multipliers mu = grad[fixed], the worst working-row and bound multipliers (below -tol_dual),
    the worst row u - A z and bound z - lbx violations (below -tol_primal; the equality rows and the fixed
    bounds excluded), their gaps (0 if none) and the stationarity of the free variables,
    max |grad_F| <= tol_dual (1 + max |g|)."""
    n, m = g.shape[0], u.shape[0]
    grad = np.empty(n)
    for i in range(n):
        grad[i] = hz[i] + g[i] + at_lam[i]
    mu = np.empty(fixed.shape[0])
    for j in range(fixed.shape[0]):
        mu[j] = grad[fixed[j]]
    stationary = True
    if free.shape[0]:
        all_vars = np.arange(n)
        stationary = _abs_max(grad, free) <= tol_dual * (1.0 + _abs_max(g, all_vars))
    viol = np.empty(m)
    for r in range(m):
        viol[r] = u[r] - az[r]
    for r in eq_rows:
        viol[r] = np.inf  # held by construction (they are in every working set)
    below = np.empty(n)
    for i in range(n):
        below[i] = z[i] - lbx[i]
    for i in fixed:
        below[i] = np.inf
    worst_row, worst_bound = _worst_low(viol, tol_primal), _worst_low(below, tol_primal)
    n_f, n_eq = free.shape[0], eq_rows.shape[0]
    return (mu, _worst_low(sol[n_f + n_eq:], tol_dual), _worst_low(mu, tol_dual), worst_row, worst_bound,
            viol[worst_row] if worst_row >= 0 else 0.0, below[worst_bound] if worst_bound >= 0 else 0.0,
            stationary)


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


def warm_up() -> None:
    """Load the working-set kernels from numba's on-disk cache (or compile them) now, not in the first
    control period (:class:`controller.mpc.Mpc` calls this when it is built): a two-variable QP, one row
    active and one variable fixed at its bound, solved once, its lower bounds read-only as an
    :class:`controller.mpc.problem.MpcProblem`'s are (numba compiles a read-only array's kernel apart)."""
    h, a = np.eye(2), np.array([[1.0, 1.0]])
    lbx = np.array([-np.inf, 0.0])
    lbx.setflags(write=False)
    i64 = np.int64
    _check(_DenseKkt(h, a), np.array([-1.0, 0.5]), np.array([0.5]), lbx,
           ActiveSet(np.array([0], i64), np.array([1], i64)), 1e-9, 1e-9, np.zeros(0, i64))
