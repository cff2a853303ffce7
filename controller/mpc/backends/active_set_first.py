"""The KKT-certified warm path: the previous active set, moved with the knots and repaired, before a backend.

Each solve first solves the QP on the previous solve's active set, shifted to the new knots and changed
one constraint at a time (``controller.mpc.active_set.repair_active_set``), and accepts it only if every
KKT condition of the new QP holds: the QP is strictly convex, so what is accepted is its unique optimum.
Only when that fails does the wrapped backend run; its multipliers give the next active set. The KKT
system is a dense LU for the condensed form and a stage-ordered banded LU for the sparse one (linear in
the horizon), where the backend's proximal iterations are also polished on their active set; with
footstep variables (their columns couple every stage, and the Hessian depends on the parameters) the
sparse form uses the dense LU too.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from controller.mpc.active_set import ActiveSet, BandedKkt, repair_active_set
from controller.mpc.backends.base import BackendResult, QpBackend, QpNumbers, WarmStart
from controller.mpc.config import MpcSolverConfig
from controller.mpc.problem import MpcProblem

__all__ = ["ActiveSetFirst"]

_ACTIVE_REL_TOL = 1e-10  # a solver's multiplier above this times the largest one marks an active constraint


class ActiveSetFirst:
    """The KKT-certified active-set path in front of ``fallback`` (a backend with variable bounds).

    Args:
        problem: the built QP (rows with upper bounds only or equalities, variables with lower bounds
            only: ``MpcSolverConfig.reuses_active_set``).
        config: gives ``active_set_max_changes`` and ``cold_start_max_changes``.
        fallback: the backend that runs when no certified set is found.
    """

    def __init__(self, problem: MpcProblem, config: MpcSolverConfig, fallback: QpBackend) -> None:
        self.problem, self.config, self.fallback = problem, config, fallback
        self._active: ActiveSet | None = None
        self._active_t: np.ndarray | None = None  # knot times of the QP that _active was found for
        self._dense_idx: tuple | None = None
        self._banded: BandedKkt | None = None
        self._eq_rows = np.zeros(0, dtype=np.int64)
        if not problem.condensed:  # the LIP rows are equalities
            self._eq_rows = np.arange(problem.rows["init"].start, problem.rows["dyn"].stop)
        if not problem.condensed and "F" not in problem.var:  # constant Hessian, stage-banded KKT
            a_cols = np.repeat(np.arange(problem.n_var), np.diff(problem.a_indptr))
            self._banded = BandedKkt(problem.p_full, problem.a_indices, a_cols, problem.var_stage,
                                     problem.row_stage)

    @property
    def name(self) -> str:
        """The fallback backend's name."""
        return self.fallback.name

    @property
    def uses_warm_start(self) -> bool:
        """As the fallback backend (the active set is this path's own warm start)."""
        return self.fallback.uses_warm_start

    def reset(self) -> None:
        """Forget the active set (the fallback's solver stays)."""
        self._active = None
        self.fallback.reset()

    def recover(self) -> None:
        """After a failed solve: forget the active set, let the fallback recover."""
        self._active = None
        self.fallback.recover()

    def solve(self, numbers: QpNumbers, warm: WarmStart | None) -> BackendResult:
        """The certified active set if one is found within the allowed changes, else the fallback's solve
        (whose multipliers then give the next active set; in the sparse form polished on it)."""
        reused = self._try_active_set(numbers)
        if reused is not None:
            return reused
        res = self.fallback.solve(numbers, warm)
        self._active, self._active_t = None, numbers.t_s.copy()
        if res.ok:
            # relative threshold: the proximal iterations (sparse form) leave ~1e-8 on inactive rows
            scale = max(1.0, float(np.abs(res.lam_a).max(initial=0.0)),
                        float(np.abs(res.lam_x).max(initial=0.0)))
            self._active = ActiveSet.from_multipliers(res.lam_a, res.lam_x, tol=_ACTIVE_REL_TOL * scale)
            if self._banded is not None:  # polish the proximal iterations' result: exact on its active set
                polished = self._repair(numbers, self._active, 0)
                if polished is not None:
                    res = dataclasses.replace(res, z=polished.z, lam_a=polished.lam_a,
                                              status=f"{res.status} (polished on its active set)")
        return res

    def _dense(self, numbers: QpNumbers) -> tuple[np.ndarray, np.ndarray]:
        """Dense H and A of the current numbers (their nonzeros scattered by flat index into fixed buffers:
        one call each, a fifth of a 2-D fancy assignment's cost)."""
        prob = self.problem
        if self._dense_idx is None:
            def flat(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
                return indices * prob.n_var + np.repeat(np.arange(indptr.size - 1), np.diff(indptr))
            self._dense_idx = (flat(prob.p_full_indptr, prob.p_full_indices),
                               flat(prob.a_indptr, prob.a_indices))
            self._h_dense = np.zeros((prob.n_var, prob.n_var))
            self._a_dense = np.zeros((prob.n_con, prob.n_var))
        h_flat, a_flat = self._dense_idx
        self._h_dense.reshape(-1)[h_flat] = numbers.p_full_nz
        self._a_dense.reshape(-1)[a_flat] = numbers.a_nz
        return self._h_dense, self._a_dense

    def _shifted_active_set(self, t_new: np.ndarray) -> ActiveSet:
        """The previous active set moved with the knots: a row or slack bound of knot k is active if the
        same row of the knot whose interval contains t_new[k] was (the grid moves one knot per dt)."""
        active, prob = self._active, self.problem
        k = prob.config.problem.horizon_knots
        t_old = self._active_t
        if t_old is None or (t_old[1] == t_new[1] and t_old[-1] == t_new[-1]):
            return active  # same knots after t_0 (grid alignment: 9 solves in 10)
        zmp_knot = np.clip(np.searchsorted(t_old, t_new[:k], side="right") - 1, 0, k - 1)
        mos_knot = np.clip(np.searchsorted(t_old, t_new[1:], side="right") - 1, 1, k) - 1  # blocks 1..K
        row_mask = np.zeros(prob.n_con, dtype=bool)
        row_mask[active.rows] = True
        bound_mask = np.zeros(prob.n_var, dtype=bool)
        bound_mask[active.bounds] = True
        for name, knot in (("zmp", zmp_knot), ("mos", mos_knot)):
            if name in prob.rows and prob.rows[name].stop > prob.rows[name].start:
                block = row_mask[prob.rows[name]].reshape(k, -1)
                row_mask[prob.rows[name]] = block[knot].ravel()
        for name, knot in (("s_zmp", zmp_knot), ("s_mos", mos_knot)):
            if name in prob.var:
                bound_mask[prob.var[name]] = bound_mask[prob.var[name]][knot]
        return ActiveSet(rows=np.flatnonzero(row_mask), bounds=np.flatnonzero(bound_mask))

    def _try_active_set(self, numbers: QpNumbers) -> BackendResult | None:
        """The previous active set (shifted with the knots, repaired a few times), KKT-certified on the new
        numbers (None: run the fallback). The sparse form, without a previous set or if it fails, also
        tries the cold guess "nothing active, slacks at 0"."""
        cfg, prob = self.config, self.problem
        if self._active is not None:
            warm = self._repair(numbers, self._shifted_active_set(numbers.t_s), cfg.active_set_max_changes)
            if warm is not None or self._banded is None:
                return warm
        if self._banded is None:
            return None
        # sparse form: daqp's proximal iterations are slow there (tens of ms at 32+ knots), so first this
        cold = ActiveSet(rows=np.zeros(0, dtype=np.int64), bounds=np.flatnonzero(np.isfinite(prob.lbx)))
        return self._repair(numbers, cold, cfg.cold_start_max_changes)

    def _repair(self, numbers: QpNumbers, guess: ActiveSet, max_changes: int) -> BackendResult | None:
        """``repair_active_set`` on the current numbers (dense or banded KKT); keeps the certified set."""
        if self._banded is None:
            h, a = self._dense(numbers)
        else:
            h, a = None, None
            self._banded.a_values = numbers.a_nz
        res = repair_active_set(h, numbers.q, a, numbers.upper, self.problem.lbx, guess,
                                max_changes=max_changes, eq_rows=self._eq_rows, banded=self._banded)
        if res is None:
            return None
        z, lam_a, lam_x, self._active, changes = res
        self._active_t = numbers.t_s.copy()
        status = ("active set reused (KKT-certified)" if changes == 0
                  else f"active set reused after {changes} changes (KKT-certified)")
        return BackendResult(status=status, ok=True, z=z, lam_a=lam_a, lam_x=lam_x, iterations=changes)
