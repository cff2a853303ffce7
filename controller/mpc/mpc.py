"""Receding-horizon LIP MPC with ZMP and eq. 9 margin-of-stability (XCoM-in-BoS) soft constraints.

``Mpc(config).solve(com_pos_w, com_vel_w, reference)`` packs the parameters of the QP built once by
:func:`controller.mpc.problem.build_problem`, evaluates its numbers into fixed buffers
(:class:`controller.mpc.backends.QpNumbers`), hands them to the configured backend
(:func:`controller.mpc.backends.make_backend`: by default the KKT-certified active-set path in front of
daqp, which runs only when that fails, about 1 solve in 100 in the closed-loop walk), pulls the ZMPs into
their support polygons, rolls the exact LIP out from the measured state and reports margins, slacks and
status (``controller.mpc.diagnosis``). On a solver failure it returns the shifted previous solution with
``fallback=True`` (never raises from the solver, never returns silently). With step adaptation
(``MpcProblemConfig.step_adaptation``) the footstep parameters are packed and the solution measured against
the adapted polygons and the exact eq. 9 BoS by ``controller.mpc.step_numbers``.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from controller.mpc.active_set import warm_up as warm_up_active_set
from controller.mpc.backends import BackendResult, QpBackend, QpNumbers, make_backend
from controller.mpc.config import MpcConfig
from controller.mpc.diagnosis import AdaptedSteps, diagnose
from controller.mpc.knots import warm_up as warm_up_knots
from controller.mpc.model import project_into_polygons
from controller.mpc.problem import MpcProblem, build_problem
from controller.mpc.reference import MpcReference
from controller.mpc.solution import MpcSolution
from controller.mpc.step_kernels import xcom_into
from controller.mpc.step_numbers import StepNumbers, warm_up
from controller.mpc.warm_start import shifted_warm_start
from reference.bos import xcom
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = ["Mpc"]

_LOG = logging.getLogger(__name__)


def _vec2(name: str, value: np.ndarray) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,):
        raise InvalidParameterError(name, value, "an array of shape (2,)")
    if not (math.isfinite(arr[0]) and math.isfinite(arr[1])):
        check_finite(name, arr)  # raises, naming the value
    return arr


class Mpc:
    """LIP MPC (see module docstring). Build once, call :meth:`solve` every control period.

    Args:
        config: :class:`MpcConfig`; the constraint set, horizon, formulation and backend are fixed at
            build time.

    Attributes:
        config, problem (the built :class:`MpcProblem`), backend (the :class:`QpBackend` that solves it).
    """

    def __init__(self, config: MpcConfig | None = None) -> None:
        self.config = MpcConfig() if config is None else config
        if not isinstance(self.config, MpcConfig):
            raise InvalidParameterError("config", config, "an MpcConfig")
        self.problem: MpcProblem = build_problem(self.config)
        self._p = np.zeros(self.problem.params.size)
        f = self.problem.numbers
        outs = [np.zeros(f.numel_out(i)) for i in range(f.n_out())]
        self._buf, self._eval = f.buffer()
        self._buf.set_arg(0, memoryview(self._p))
        for i, out in enumerate(outs):
            self._buf.set_res(i, memoryview(out))
        k = self.config.problem.horizon_knots
        q, a_nz, lower, upper, p_upper_nz, p_full_nz = outs
        self._numbers = QpNumbers(t_s=np.zeros(k + 1), q=q, a_nz=a_nz, lower=lower, upper=upper,
                                  p_upper_nz=p_upper_nz, p_full_nz=p_full_nz)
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
        self.backend: QpBackend = make_backend(self.problem, self.config.solver)
        self._steps = StepNumbers(self.config.problem) if self.config.problem.adapts_steps else None
        warm_up_knots()  # the knot grid's and the working-set kernels, not in the first solve
        warm_up_active_set()
        if self._steps is not None:
            warm_up(self.config.problem, self.problem, self._numbers)  # its kernels, not in the first solve
        self._prev: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # t_s, z, lam_a
        self._prev_solution: MpcSolution | None = None

    def reset(self) -> None:
        """Forget the warm start and the active set (the solver's own hot start stays)."""
        self._prev = None
        self._prev_solution = None
        self.backend.reset()
        if self._steps is not None:
            self._steps.reset()

    # ------------------------------------------------------------------ parameters
    def _pack(self, pos: np.ndarray, vel: np.ndarray, ref: MpcReference, omega: np.ndarray,
              margin: float, zmp_prev: np.ndarray) -> None:
        cfg, lay, p = self.config.problem, self.problem.params, self._p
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
        if self._steps is not None:  # footstep parameters; the moved polygons replace the reference's
            self._steps.pack(p, sl, ref, omega, self._prev_solution, self._states)
            return
        if cfg.has_zmp:
            p[sl["support_a"]] = ref.support_a[:k].ravel()
            p[sl["support_b"]] = ref.support_b[:k].ravel()
        if cfg.has_mos:
            p[sl["bos_a"]] = ref.bos_a.ravel()
            p[sl["bos_b"]] = ref.bos_b.ravel()
        if cfg.has_terminal:
            p[sl["term_a"]] = ref.support_a[k].ravel()
            p[sl["term_b"]] = ref.support_b[k].ravel()

    def _states(self, zmp_w: np.ndarray) -> np.ndarray:
        """Exact LIP states (c_x, c_y, v_x, v_y) (K+1, 4) under the ZMPs (K, 2) from the packed x0 (the QP's
        own map, compiled), in a buffer that the next call overwrites."""
        self._u_roll[:] = zmp_w.ravel()
        self._roll()
        return self._x_roll.reshape(-1, 4)

    def _rollout(self, zmp_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact LIP CoM positions and velocities (K+1, 2) under the ZMPs (K, 2) from the packed x0
        (:meth:`_states`)."""
        x = self._states(zmp_w)
        return x[:, :2].copy(), x[:, 2:].copy()

    def _check_reference(self, reference: MpcReference) -> None:
        cfg = self.config.problem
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
    def _backend_solve(self, t_s: np.ndarray) -> BackendResult:
        """The backend on the evaluated numbers; a solver that raises instead of reporting is a failure."""
        self._numbers.t_s[:] = t_s
        warm = None
        if self.backend.uses_warm_start and self._prev is not None:
            warm = shifted_warm_start(self.problem, *self._prev, t_s)
        try:
            return self.backend.solve(self._numbers, warm)
        except (RuntimeError, ValueError) as err:
            return BackendResult(status=f"exception: {err}", ok=False, z=None, lam_a=None, lam_x=None,
                                 iterations=0)

    def solve(self, com_pos_w: np.ndarray, com_vel_w: np.ndarray, reference: MpcReference, *,
              mos_margin_m: float | None = None, zmp_prev_w: np.ndarray | None = None) -> MpcSolution:
        """Solve one MPC problem from the measured CoM state.

        Args:
            com_pos_w: measured horizontal CoM position (x, y) [m].
            com_vel_w: measured horizontal CoM velocity [m/s].
            reference: the horizon's references; ``reference.t_s[0]`` is the time of the measurement.
            mos_margin_m: BoS shrink [m] for this solve (default ``config.problem.mos_margin_m``).
            zmp_prev_w: the ZMP applied until now [m], for the rate penalty (default: the first ZMP of
                the previous solution, else the ZMP reference).

        Returns:
            :class:`MpcSolution` (check ``ok`` / ``status``; ``fallback`` on solver failure).
        """
        t_start = time.perf_counter()
        pc = self.config.problem
        pos = _vec2("com_pos_w", com_pos_w)
        vel = _vec2("com_vel_w", com_vel_w)
        self._check_reference(reference)
        margin = pc.mos_margin_m if mos_margin_m is None else mos_margin_m
        check_positive("mos_margin_m", margin, allow_zero=True)
        if zmp_prev_w is None:
            zmp_prev = self._prev_solution.zmp[0] if self._prev_solution is not None else reference.zmp_w[0]
        else:
            zmp_prev = _vec2("zmp_prev_w", zmp_prev_w)
        omega = reference.omega_rps(pc.gravity_mps2)
        self._pack(pos, vel, reference, omega, margin, zmp_prev)
        self._eval()
        res = self._backend_solve(reference.t_s)
        var, k = self.problem.var, pc.horizon_knots
        if res.ok:
            z = res.z
            self._prev = (reference.t_s.copy(), z.copy(), res.lam_a.copy())
            self._z_sol[:] = z
            self._zmp_of()
            zmp = self._u_sol.reshape(k, 2).copy()
            slacks = {n: np.maximum(z[var[n]], 0.0) for n in ("s_zmp", "s_mos", "s_term") if n in var}
            if "F" in var:
                slacks["F"] = z[var["F"]].reshape(-1, 2).copy()
        else:
            _LOG.warning("MPC solve failed at t=%.3f s (%s); using the shifted previous solution",
                         reference.t_s[0], res.status)
            zmp, slacks = self._fallback_zmp(reference), {}
            self._prev = None
            self.backend.recover()
        sol = self._solution(zmp, slacks, reference, omega, margin, res, t_start)
        self._prev_solution = sol
        return sol

    def _fallback_zmp(self, ref: MpcReference) -> np.ndarray:
        """ZMPs of the fallback: the previous solution's, shifted in time (the last one held), or the ZMP
        reference if there is none (K, 2)."""
        k, prev = self.config.problem.horizon_knots, self._prev_solution
        if prev is None:
            return ref.zmp_w[:k].copy()
        idx = np.clip(np.searchsorted(prev.t_s, ref.t_s[:k], side="right") - 1, 0, k - 1)
        return prev.zmp[idx].copy()

    def _solution(self, zmp: np.ndarray, slacks: dict[str, np.ndarray], ref: MpcReference, omega: np.ndarray,
                  margin: float, res: BackendResult, t_start: float) -> MpcSolution:
        """Pull the ZMPs into the support polygons, roll the exact LIP out, diagnose and report; with step
        adaptation against the adapted polygons and the exact eq. 9 BoS of the adapted CoPs (the reference
        positions on a fallback)."""
        k, steps = self.config.problem.horizon_knots, self._steps
        sup_a, sup_b, interior = ref.support_a, ref.support_b, ref.zmp_w
        f_xy = None
        if steps is not None:
            f_xy = slacks.pop("F", steps.layout.f_nominal)
            sup_a, sup_b, interior = steps.moved_support_polygons(f_xy, ref.zmp_w)
        zmp_qp = zmp
        if self.config.problem.has_zmp:
            zmp = project_into_polygons(zmp, sup_a[:k], sup_b[:k], interior[:k])
        states = self._states(zmp)  # exact LIP rollout from the measured state
        com_pos, com_vel = states[:, :2].copy(), states[:, 2:].copy()
        if steps is None:
            return diagnose(self.config, ref, omega, com_pos, com_vel, zmp, slacks, margin, res, t_start)
        xi = np.empty((k + 1, 2))
        xcom_into(states, omega, xi)
        mos, mos_end, rows = steps.bos_margins(xi, f_xy)
        lin_err = 0.0
        if res.ok and "mos" in self.problem.rows:  # at the QP's own XCoM (the same unless projected)
            if zmp is not zmp_qp and (zmp != zmp_qp).any():
                rows = steps.exact_rows(xcom(*self._rollout(zmp_qp), omega, validate=False), f_xy)
            lin_err = steps.linearisation_error(rows, self.problem, self._numbers, self._z_sol, margin,
                                                slacks["s_mos"])
        free = steps.layout.free.tolist()
        adapted = AdaptedSteps(support_a=sup_a, support_b=sup_b, xcom_w=xi, mos_m=mos, mos_end_m=mos_end,
                               footsteps_xy_w=f_xy[: len(free)].copy(),
                               footstep_indices=tuple(ref.footsteps.indices[j] for j in free),
                               bos_linearisation_error_m=lin_err,
                               mos_infeasible_tests=steps.mos_infeasible_tests,
                               mos_least_violation_m=steps.mos_least_violation_m)
        return diagnose(self.config, ref, omega, com_pos, com_vel, zmp, slacks, margin, res, t_start, adapted)
