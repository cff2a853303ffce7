"""Receding-horizon LIP MPC with ZMP and eq. 9 margin-of-stability (XCoM-in-BoS) soft constraints.

Defaults (measured, see ``bench/mpc.py``): the condensed QP (prestabilised, ZMP = XCoM + offset) up to
``sparse_above_knots`` knots, the sparse one (states kept, exact LIP rows) above. Each solve first tries
the previous active set, moved with the knots and repaired a few constraint changes at a time, accepted
only when KKT-certified (``controller.mpc.active_set``: dense LU for the condensed form, stage-ordered
banded LU for the sparse one, so the cost stays linear in the horizon); daqp through casadi.conic runs
only when that fails (about 1 solve in 100 in the closed-loop walk; before the shift and repair, 1 in 10).

``Mpc(config).solve(com_pos_w, com_vel_w, reference)`` packs the parameters of the QP built once by
:func:`controller.mpc.problem.build_problem`, updates the numbers of a fixed sparsity pattern, warm-starts
from the previous solution shifted in time, solves, checks the status and reports margins and slacks.
On a solver failure it returns the shifted previous solution with ``fallback=True`` (never raises from the
solver, never returns silently).
"""

from __future__ import annotations

import logging
import time

import casadi as ca
import numpy as np
import osqp
import scipy.sparse as sp

from controller.mpc.active_set import ActiveSet, BandedKkt, repair_active_set
from controller.mpc.config import MpcConfig
from controller.mpc.model import project_into_polygons, xcom
from controller.mpc.problem import MpcProblem, build_problem
from controller.mpc.reference import MpcReference
from controller.mpc.solution import MpcSolution
from controller.mpc.step_numbers import StepNumbers
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = ["Mpc"]

_LOG = logging.getLogger(__name__)
_WARM_STARTED = ("osqp", "casadi:osqp")
_DAQP_FLAGS = {2: "soft optimal", 1: "optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
               -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set"}
_ACTIVE_REL_TOL = 1e-10  # a solver's multiplier above this times the largest one marks an active constraint
_Warm = tuple[np.ndarray, np.ndarray] | None  # primal, dual
_Result = tuple[str, bool, np.ndarray, np.ndarray, int]  # status, usable, z, y, iterations


def _vec2(name: str, value: np.ndarray) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,):
        raise InvalidParameterError(name, value, "an array of shape (2,)")
    check_finite(name, arr)
    return arr


def _halfplane_margin(a: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """min_i (b_i - a_i . p) per point: (N, R, 2), (N, R), (N, 2) -> (N,) [m] (unit normals)."""
    return np.min(b - np.einsum("nrj,nj->nr", a, pts), axis=1)


class Mpc:
    """LIP MPC (see module docstring). Build once, call :meth:`solve` every control period.

    Args:
        config: :class:`MpcConfig`; the constraint set and horizon are fixed at build time.
    """

    def __init__(self, config: MpcConfig | None = None) -> None:
        self.config = MpcConfig() if config is None else config
        if not isinstance(self.config, MpcConfig):
            raise InvalidParameterError("config", config, "an MpcConfig")
        self.problem: MpcProblem = build_problem(self.config)
        self._p = np.zeros(self.problem.params.size)
        f = self.problem.numbers
        self._outs = [np.zeros(f.numel_out(i)) for i in range(f.n_out())]
        self._buf, self._eval = f.buffer()
        self._buf.set_arg(0, memoryview(self._p))
        for i, out in enumerate(self._outs):
            self._buf.set_res(i, memoryview(out))
        k = self.config.horizon_knots
        self._u_roll, self._x_roll = np.zeros(2 * k), np.zeros(4 * (k + 1))
        self._roll_buf, self._roll = self.problem.states.buffer()
        self._roll_buf.set_arg(0, memoryview(self._p))
        self._roll_buf.set_arg(1, memoryview(self._u_roll))
        self._roll_buf.set_res(0, memoryview(self._x_roll))
        self._z_sol, self._u_sol = np.zeros(self.problem.n_var), np.zeros(2 * k)
        self._zmp_buf, self._zmp_of = self.problem.zmps.buffer()
        self._zmp_buf.set_arg(0, memoryview(self._p))
        self._zmp_buf.set_arg(1, memoryview(self._z_sol))
        self._zmp_buf.set_res(0, memoryview(self._u_sol))
        self._solver: osqp.OSQP | ca.Function | None = None
        self._active: ActiveSet | None = None
        self._active_t: np.ndarray | None = None  # knot times of the QP that _active was found for
        self._dense_idx: tuple | None = None
        # the reuse needs rows with upper bounds only (or equalities: the sparse form's dynamics) and
        # variables with lower bounds only, i.e. the slack bounds as variable bounds
        self._reuse = (self.config.reuse_active_set and self.config.backend != "osqp"
                       and not self.config.slack_rows)
        self._banded: BandedKkt | None = None
        self._eq_rows = np.zeros(0, dtype=np.int64)
        self._steps = StepNumbers(self.config) if self.config.adapts_steps else None
        if self._reuse and not self.problem.condensed and self._steps is None:  # constant Hessian, banded
            prob = self.problem
            self._eq_rows = np.arange(prob.rows["init"].start, prob.rows["dyn"].stop)
            a_cols = np.repeat(np.arange(prob.n_var), np.diff(prob.a_indptr))
            self._banded = BandedKkt(prob.p_full, prob.a_indices, a_cols, prob.var_stage, prob.row_stage)
        self._prev: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # t_s, z, y
        self._prev_solution: MpcSolution | None = None

    def reset(self) -> None:
        """Forget the warm start and the active set (the solver's own hot start stays)."""
        self._prev = None
        self._prev_solution = None
        self._active = None

    # ------------------------------------------------------------------ parameters
    def _pack(self, pos: np.ndarray, vel: np.ndarray, ref: MpcReference, omega: np.ndarray,
              margin: float, zmp_prev: np.ndarray) -> None:
        cfg, lay, p = self.config, self.problem.params, self._p
        k = cfg.horizon_knots
        sl = lay.slices
        p[sl["x0"]] = (pos[0], pos[1], vel[0], vel[1])
        p[sl["t_s"]] = ref.t_s
        p[sl["omega"]] = omega
        p[sl["com_ref"]] = ref.com_pos_w.ravel()
        p[sl["vel_ref"]] = ref.com_vel_w.ravel()
        p[sl["zmp_ref"]] = ref.zmp_w[:k].ravel()
        p[sl["zmp_prev"]] = zmp_prev
        p[sl["margin"]] = margin
        if cfg.has_zmp:
            p[sl["support_a"]] = ref.support_a[:k].ravel()
            p[sl["support_b"]] = ref.support_b[:k].ravel()
        if cfg.has_mos and self._steps is None:
            p[sl["bos_a"]] = ref.bos_a.ravel()
            p[sl["bos_b"]] = ref.bos_b.ravel()
        if cfg.has_terminal:
            p[sl["term_a"]] = ref.support_a[k].ravel()
            p[sl["term_b"]] = ref.support_b[k].ravel()
        if self._steps is not None:  # footstep parameters; the moved polygons replace the reference's
            self._steps.pack(p, sl, ref, omega, self._prev_solution, pos, vel)

    def _check_reference(self, reference: MpcReference) -> None:
        cfg = self.config
        if not isinstance(reference, MpcReference):
            raise InvalidParameterError("reference", type(reference).__name__, "an MpcReference")
        if reference.n_knots != cfg.horizon_knots:
            raise InvalidParameterError("reference.t_s", reference.t_s,
                                        f"{cfg.horizon_knots + 1} knot times (config.horizon_knots)")
        if reference.support_a.shape[1] != cfg.n_support_rows:
            raise InvalidParameterError("reference.support_a", reference.support_a.shape,
                                        f"{cfg.n_support_rows} rows per knot (config.n_support_rows)")
        if reference.bos_a.shape[1] != cfg.n_bos_rows:
            raise InvalidParameterError("reference.bos_a", reference.bos_a.shape,
                                        f"{cfg.n_bos_rows} rows per knot (config.n_bos_rows)")
        if self._steps is not None:
            self._steps.check(reference)

    # ------------------------------------------------------------------ solving
    def _warm_start(self, t_new: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Previous primal solution resampled at the new knot times (duals kept as they were)."""
        if self._prev is None:
            return None
        t_old, z_old, y_old = self._prev
        var, k = self.problem.var, self.config.horizon_knots
        z = z_old.copy()
        idx = np.clip(np.searchsorted(t_old, t_new[:k], side="right") - 1, 0, k - 1)
        if "X" in var:
            x_old = z_old[var["X"]].reshape(k + 1, 4)
            z[var["X"]] = np.stack([np.interp(t_new, t_old, x_old[:, j]) for j in range(4)], axis=1).ravel()
        z[var["U"]] = z_old[var["U"]].reshape(k, 2)[idx].ravel()
        for name in ("s_zmp", "s_mos"):
            if name in var:
                z[var[name]] = z_old[var[name]][idx]
        return z, y_old

    def _solve_osqp(self, warm: _Warm, t_new: np.ndarray) -> _Result:
        cfg, prob = self.config, self.problem
        q, a_nz, lo, up, pu_nz, _ = self._outs
        if self._solver is None:
            a = sp.csc_matrix((a_nz.copy(), prob.a_indices, prob.a_indptr), shape=(prob.n_con, prob.n_var))
            p_up = sp.csc_matrix((pu_nz.copy(), prob.p_upper_indices, prob.p_upper_indptr),
                                 shape=(prob.n_var, prob.n_var))
            solver = osqp.OSQP()
            solver.setup(p_up, q, a, lo, up, verbose=False, eps_abs=cfg.eps_abs, eps_rel=cfg.eps_rel,
                         max_iter=cfg.max_iter, polishing=cfg.polish, warm_starting=True,
                         check_termination=cfg.check_termination)
            self._solver = solver
        elif prob.condensed:
            self._solver.update(q=q, l=lo, u=up, Ax=a_nz, Px=pu_nz)
        else:
            self._solver.update(q=q, l=lo, u=up, Ax=a_nz)
        if warm is not None:
            self._solver.warm_start(x=warm[0], y=warm[1])
        res = self._solver.solve(raise_error=False)
        usable = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        ok = res.info.status_val in usable and res.x is not None and bool(np.all(np.isfinite(res.x)))
        return res.info.status, ok, res.x, res.y, int(res.info.iter)

    def _casadi_solver(self) -> None:
        """casadi.conic on the fixed patterns, called through a zero-copy buffer (set up once)."""
        cfg, prob = self.config, self.problem
        plugin = cfg.backend.split(":", 1)[1]
        a_sp = ca.Sparsity(prob.n_con, prob.n_var, prob.a_indptr.tolist(), prob.a_indices.tolist())
        h_sp = ca.Sparsity(prob.n_var, prob.n_var, prob.p_full_indptr.tolist(), prob.p_full_indices.tolist())
        opts: dict = {"error_on_fail": False}
        if plugin == "osqp":
            opts.update(osqp={"verbose": False, "eps_abs": cfg.eps_abs, "eps_rel": cfg.eps_rel,
                              "max_iter": cfg.max_iter, "polish": cfg.polish,
                              "check_termination": cfg.check_termination},
                        warm_start_primal=True, warm_start_dual=True)
        elif plugin == "qpoases":
            opts.update(printLevel="none", sparse=False, nWSR=cfg.max_iter)
        elif plugin == "daqp":  # the sparse form's Hessian is only semidefinite (x_0 has no cost)
            opts.update(daqp={"iter_limit": cfg.max_iter, **({} if prob.condensed else {"eps_prox": 1e-6})})
        elif plugin == "highs":
            opts.update(highs={"output_flag": False})
        solver = ca.conic("mpc_qp", plugin, {"h": h_sp, "a": a_sp}, opts)
        buf, run = solver.buffer()
        q, a_nz, lo, up, _, pf_nz = self._outs
        n = prob.n_var
        self._cas = {
            "lbx": prob.lbx.copy(), "ubx": np.full(n, np.inf), "x0": np.zeros(n),
            "lam_x0": np.zeros(n), "lam_a0": np.zeros(prob.n_con), "q": np.zeros(0), "p": np.zeros(0),
            "x": np.zeros(n), "cost": np.zeros(1), "lam_a": np.zeros(prob.n_con), "lam_x": np.zeros(n),
        }
        inputs = {"h": pf_nz, "g": q, "a": a_nz, "lba": lo, "uba": up}
        for i, name in enumerate(ca.conic_in()):
            buf.set_arg(i, memoryview(inputs[name] if name in inputs else self._cas[name]))
        for i, name in enumerate(ca.conic_out()):
            buf.set_res(i, memoryview(self._cas[name]))
        self._solver = solver
        self._cas_buf, self._cas_run = buf, run

    def _dense(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense H and A of the current numbers (for the active-set reuse)."""
        prob = self.problem
        a_nz, pf_nz = self._outs[1], self._outs[5]
        if self._dense_idx is None:
            def idx(indptr: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                return indices, np.repeat(np.arange(indptr.size - 1), np.diff(indptr))
            self._dense_idx = (idx(prob.p_full_indptr, prob.p_full_indices),
                               idx(prob.a_indptr, prob.a_indices))
            self._h_dense = np.zeros((prob.n_var, prob.n_var))
            self._a_dense = np.zeros((prob.n_con, prob.n_var))
        (hr, hc), (ar, ac) = self._dense_idx
        self._h_dense[hr, hc] = pf_nz
        self._a_dense[ar, ac] = a_nz
        return self._h_dense, self._a_dense

    def _shifted_active_set(self, t_new: np.ndarray) -> ActiveSet:
        """The previous active set moved with the knots: a row or slack bound of knot k is active if the
        same row of the knot whose interval contains t_new[k] was (the grid moves one knot per dt)."""
        active, prob, k = self._active, self.problem, self.config.horizon_knots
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

    def _try_active_set(self, t_new: np.ndarray) -> _Result | None:
        """The previous active set (shifted with the knots, repaired a few times), KKT-certified on the new
        numbers (None: run the solver). The sparse form, without a previous set or if it fails, also tries
        the cold guess "nothing active, slacks at 0"."""
        cfg, prob = self.config, self.problem
        if self._active is not None:
            warm = self._repair(t_new, self._shifted_active_set(t_new), cfg.active_set_max_changes)
            if warm is not None or self._banded is None:
                return warm
        if self._banded is None:
            return None
        # sparse form: daqp's proximal iterations are slow there (tens of ms at 32+ knots), so first this
        cold = ActiveSet(rows=np.zeros(0, dtype=np.int64), bounds=np.flatnonzero(np.isfinite(prob.lbx)))
        return self._repair(t_new, cold, cfg.cold_start_max_changes)

    def _repair(self, t_new: np.ndarray, guess: ActiveSet, max_changes: int) -> _Result | None:
        """``repair_active_set`` on the current numbers (dense or banded KKT); keeps the certified set."""
        q, a_nz, _, up, _, _ = self._outs
        if self._banded is None:
            h, a = self._dense()
        else:
            h, a = None, None
            self._banded.a_values = a_nz
        res = repair_active_set(h, q, a, up, self.problem.lbx, guess, max_changes=max_changes,
                                eq_rows=self._eq_rows, banded=self._banded)
        if res is None:
            return None
        z, lam_a, _, self._active, changes = res
        self._active_t = t_new.copy()
        if changes == 0:
            return "active set reused (KKT-certified)", True, z, lam_a, 0
        return f"active set reused after {changes} changes (KKT-certified)", True, z, lam_a, changes

    def _solve_casadi(self, warm: _Warm, t_new: np.ndarray) -> _Result:
        if self._solver is None:
            self._casadi_solver()
        if self._reuse:
            reused = self._try_active_set(t_new)
            if reused is not None:
                return reused
        cas = self._cas
        if warm is not None:
            cas["x0"][:] = warm[0]
            cas["lam_a0"][:] = warm[1]
        self._cas_run()
        stats = self._cas_buf.stats()
        status = stats.get("return_status", "unknown")
        if isinstance(status, (int, float)):  # daqp reports an exit flag
            status = f"daqp {int(status)}: {_DAQP_FLAGS.get(int(status), 'unknown')}"
        x, lam_a = cas["x"].copy(), cas["lam_a"].copy()
        ok = bool(stats.get("success", False)) and bool(np.all(np.isfinite(x)))
        self._active, self._active_t = None, t_new.copy()
        if ok:
            # relative threshold: the proximal iterations (sparse form) leave ~1e-8 on inactive rows
            scale = max(1.0, float(np.abs(lam_a).max(initial=0.0)),
                        float(np.abs(cas["lam_x"]).max(initial=0.0)))
            self._active = ActiveSet.from_multipliers(lam_a, cas["lam_x"], tol=_ACTIVE_REL_TOL * scale)
            if self._banded is not None:  # polish the proximal iterations' result: exact on its active set
                polished = self._repair(t_new, self._active, 0)
                if polished is not None:
                    x, lam_a = polished[2], polished[3]
                    status = f"{status} (polished on its active set)"
        return status, ok, x, lam_a, int(stats.get("iter_count", -1))

    def solve(self, com_pos_w: np.ndarray, com_vel_w: np.ndarray, reference: MpcReference, *,
              mos_margin_m: float | None = None, zmp_prev_w: np.ndarray | None = None) -> MpcSolution:
        """Solve one MPC problem from the measured CoM state.

        Args:
            com_pos_w: measured horizontal CoM position (x, y) [m].
            com_vel_w: measured horizontal CoM velocity [m/s].
            reference: the horizon's references; ``reference.t_s[0]`` is the time of the measurement.
            mos_margin_m: BoS shrink [m] for this solve (default ``config.mos_margin_m``).
            zmp_prev_w: the ZMP applied until now [m], for the rate penalty (default: the first ZMP of
                the previous solution, else the ZMP reference).

        Returns:
            :class:`MpcSolution` (check ``ok`` / ``status``; ``fallback`` on solver failure).
        """
        t_start = time.perf_counter()
        cfg = self.config
        pos = _vec2("com_pos_w", com_pos_w)
        vel = _vec2("com_vel_w", com_vel_w)
        self._check_reference(reference)
        margin = cfg.mos_margin_m if mos_margin_m is None else mos_margin_m
        check_positive("mos_margin_m", margin, allow_zero=True)
        if zmp_prev_w is None:
            zmp_prev = self._prev_solution.zmp[0] if self._prev_solution is not None else reference.zmp_w[0]
        else:
            zmp_prev = _vec2("zmp_prev_w", zmp_prev_w)
        omega = reference.omega_rps(cfg.gravity_mps2)
        self._pack(pos, vel, reference, omega, margin, zmp_prev)
        self._eval()
        # daqp / qpOASES start from an active set (the reuse's, or qpOASES's own hot start); OSQP from a guess
        warm = self._warm_start(reference.t_s) if cfg.backend in _WARM_STARTED else None
        solve = self._solve_osqp if cfg.backend == "osqp" else self._solve_casadi
        try:
            status, ok, z, y, iters = solve(warm, reference.t_s)
        except (RuntimeError, ValueError) as err:  # a solver that raises instead of reporting
            status, ok, z, y, iters = f"exception: {err}", False, None, None, 0
        var, k = self.problem.var, cfg.horizon_knots
        if ok:
            self._prev = (reference.t_s.copy(), z.copy(), y.copy())
            self._z_sol[:] = z
            self._zmp_of()
            zmp = self._u_sol.reshape(k, 2).copy()
            slacks = {n: np.maximum(z[var[n]], 0.0) for n in ("s_zmp", "s_mos", "s_term") if n in var}
            if "F" in var:
                slacks["F"] = z[var["F"]].reshape(-1, 2).copy()
        else:
            _LOG.warning("MPC solve failed at t=%.3f s (%s); using the shifted previous solution",
                         reference.t_s[0], status)
            zmp, slacks = self._fallback_zmp(reference), {}
            self._prev, self._active = None, None
            if cfg.backend != "osqp":  # qpOASES cannot hot-start from an unsolved QP: start afresh
                self._solver = None
        sol = self._solution(zmp, slacks, reference, omega, pos, vel, margin, status, not ok, iters, t_start)
        self._prev_solution = sol
        return sol

    def _fallback_zmp(self, ref: MpcReference) -> np.ndarray:
        """ZMPs of the fallback: the previous solution's, shifted in time (the last one held), or the ZMP
        reference if there is none (K, 2)."""
        k, prev = self.config.horizon_knots, self._prev_solution
        if prev is None:
            return ref.zmp_w[:k].copy()
        idx = np.clip(np.searchsorted(prev.t_s, ref.t_s[:k], side="right") - 1, 0, k - 1)
        return prev.zmp[idx].copy()

    def _solution(self, zmp: np.ndarray, slacks: dict[str, np.ndarray], ref: MpcReference, omega: np.ndarray,
                  pos: np.ndarray, vel: np.ndarray, margin: float, solver_status: str, fallback: bool,
                  iters: int, t_start: float) -> MpcSolution:
        """Diagnose a ZMP plan: pull it into the support polygons, roll the exact LIP out, measure margins."""
        cfg, k, steps = self.config, self.config.horizon_knots, self._steps
        sup_a, sup_b, interior = ref.support_a, ref.support_b, ref.zmp_w
        footsteps, free_idx, lin_err = np.zeros((0, 2)), (), 0.0
        if steps is not None:  # measured against the adapted polygons (the reference's on a fallback)
            f_xy = slacks.pop("F", steps.layout.f_nominal)
            sup_a, sup_b = steps.support_polygons(ref, f_xy)
            interior = ref.zmp_w + steps.shift(f_xy)
            n_free = steps.layout.free.size
            footsteps = f_xy[:n_free].copy()
            free_idx = tuple(ref.footsteps.indices[j] for j in steps.layout.free)
        if cfg.has_zmp:
            zmp = project_into_polygons(zmp, sup_a[:k], sup_b[:k], interior[:k])
        self._u_roll[:] = zmp.ravel()
        self._roll()  # exact LIP rollout from the measured state (the QP's own map, compiled)
        x = self._x_roll.reshape(k + 1, 4)
        com_pos, com_vel = x[:, :2].copy(), x[:, 2:].copy()
        xi = xcom(com_pos, com_vel, omega)
        if steps is not None:  # the exact eq. 9 diamond of the adapted CoPs
            mos, mos_end, lin_err = steps.bos_margins(xi, f_xy)
        else:
            mos = _halfplane_margin(ref.bos_a, ref.bos_b, xi)
            # XCoM segment of interval k (xi_k -> xi_{k+1}, straight) against the BoS of knot k
            mos_end = _halfplane_margin(ref.bos_a[:k], ref.bos_b[:k], xi[1:])
        mos_interval = np.minimum(mos[:k], mos_end)
        zmp_margin = _halfplane_margin(sup_a[:k], sup_b[:k], zmp)

        s_zmp = slacks.get("s_zmp", np.zeros(k))
        s_mos = slacks.get("s_mos", np.zeros(k))
        s_term = slacks.get("s_term", np.zeros(1))
        viol: dict[str, float] = {}
        if cfg.has_zmp:  # the ZMP itself is inside after the projection; report what the optimiser wanted
            viol["zmp"] = float(max(0.0, -zmp_margin.min(), s_zmp.max()))
        if cfg.has_mos:
            worst = min(mos[1:].min(), mos_end.min()) if cfg.mos_intersample else mos[1:].min()
            viol["mos"] = float(max(0.0, margin - worst))
        if cfg.has_terminal:
            term = _halfplane_margin(sup_a[k:], sup_b[k:], xi[k:])
            viol["terminal"] = float(max(0.0, -term[0]))
        violated = tuple(name for name, v in viol.items() if v > cfg.violation_tol_m)
        if fallback:
            status = f"failed:{solver_status}"
        elif violated:
            status = "violated:" + ",".join(violated)
        elif "inaccurate" in str(solver_status).lower():
            status = "solved_inaccurate"
        else:
            status = "solved"
        return MpcSolution(
            t_s=ref.t_s.copy(),
            omega_rps=omega.copy(),
            com_pos=com_pos,
            com_vel=com_vel,
            com_acc=omega[:k, None] ** 2 * (com_pos[:k] - zmp),
            zmp=zmp,
            xcom=xi,
            mos_m=mos,
            mos_interval_m=mos_interval,
            zmp_margin_m=zmp_margin,
            slack_zmp=s_zmp,
            slack_mos=s_mos,
            slack_terminal=float(s_term[0]),
            max_violation_m=max(viol.values(), default=0.0),
            violated=violated,
            status=status,
            solver_status=str(solver_status),
            ok=not fallback and not violated,
            fallback=fallback,
            solve_time_us=(time.perf_counter() - t_start) * 1e6,
            iterations=iters,
            constraint_set=cfg.constraint_set,
            mos_margin_m=float(margin),
            reference_time_us=float(ref.build_time_us),
            footsteps_xy_w=footsteps,
            footstep_indices=free_idx,
            bos_linearisation_error_m=lin_err,
        )
