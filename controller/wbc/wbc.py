"""Whole-body inverse-dynamics QP (Pinocchio + OSQP), one solve per control tick.

``Wbc(robot, config, tasks=[...])`` lays its task list out once (controller.wbc.tasks: one object per task,
each declaring its rows, weight, gains and frames; default: :func:`controller.wbc.tasks.default_tasks`).
``Wbc.step(state, ref)``: contact schedule (controller.wbc.contact) -> Pinocchio terms of the soles and of
every frame the tasks name (controller.wbc.terms) -> each task's rows, stacked (controller.wbc.tasks.stack)
-> the QP's dense buffers and their equilibrated copies (controller.wbc.problem, two compiled kernels of
controller.wbc.kernels) -> the previous tick's working set solved exactly and KKT-certified
(controller.wbc.active_set), else OSQP on the fixed sparsity pattern (``update`` + warm-started ``solve``)
whose multipliers seed the next working set -> torques ``tau = M_a v_dot + h_a - J_a^T w``. The status is
checked every tick; a failed solve holds the last good command and is counted (``WbcCommand.ok``,
``.status``, ``.n_failures``).
"""

from __future__ import annotations

import math
import time
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from controller.wbc.active_set import WorkingSet, WorkingSetResult
from controller.wbc.cone import rectangle_wrench_cone
from controller.wbc.contact import ContactStatus, FootContactScheduler
from controller.wbc.kernels import check_state, torques_from_solution, warm_up
from controller.wbc.osqp import PatternOsqp
from controller.wbc.problem import QpMatrices, WbcProblemBuilder
from controller.wbc.tasks import FootContacts, TaskStack, WbcTask, default_tasks
from controller.wbc.tasks.base import SIDES
from controller.wbc.terms import TermsReader, WbcTerms
from controller.wbc.types import WbcCommand, WbcConfig, WbcReference
from reference.errors import InvalidParameterError, RobotModelError, SolverError

__all__ = ["RELAXED_STATUS", "Wbc", "WbcCommand", "WbcConfig", "WbcReference"]

#: ``WbcCommand.status`` of a tick solved only with the joint-limit dampers relaxed to the acceleration
#: cap (``WbcConfig.relax_joint_limits_on_failure``): a fresh command (``ok``), counted in ``Wbc.n_relaxed``.
RELAXED_STATUS = "solved (joint-limit dampers relaxed)"


def _joint_slice(values: np.ndarray, n_full: int, n_joints: int, name: str) -> np.ndarray:
    """The actuated-joint part of a limit vector given per joint or per full q/v."""
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.size == n_full:
        return arr[n_full - n_joints :].copy()
    if arr.size == n_joints:
        return arr.copy()
    raise RobotModelError(f"{name} has {arr.size} entries; expected {n_full} or {n_joints}")


class _TickSolution(NamedTuple):
    """The scaled QP's solution of one tick (``x``, ``y`` in OSQP's convention) and how it was found
    (internal to :class:`Wbc`: a tuple, cheaper to build every tick than a dataclass)."""

    solved: bool
    status: str
    iterations: int
    x: np.ndarray
    y: np.ndarray
    working_set_reused: bool


class Wbc:
    """Whole-body inverse-dynamics controller for a floating-base biped.

    Args:
        robot: a ``robots.RobotModel`` (Pinocchio model with a free flyer, sole frames and sizes, nominal
            posture, limits, mass).
        config: regularisation, contact, limits and solver settings, and the weights and gains of the
            default tasks.
        tasks: the task list (controller.wbc.tasks: cost tasks, one ``ContactTask`` per sole, at most one
            closed-form ``PostureTask``), in any order; ``None`` means ``default_tasks(robot, config)``.
            Every row offset is computed from this list (:class:`controller.wbc.tasks.TaskStack`).
        torso_frame: frame of the default torso task (only without ``tasks``); ``None`` means the robot
            config's ``torso_frame`` (``robots.RobotConfig``), else the base.

    Raises:
        RobotModelError: a model without a free flyer, or a task frame the model does not have.
        InvalidParameterError: ``config`` is not a :class:`WbcConfig`; a bad task list; ``torso_frame``
            together with ``tasks``.
    """

    def __init__(
        self,
        robot: Any,
        config: WbcConfig | None = None,
        *,
        tasks: list[WbcTask] | tuple[WbcTask, ...] | None = None,
        torso_frame: str | None = None,
    ) -> None:
        if config is not None and not isinstance(config, WbcConfig):
            raise InvalidParameterError("config", type(config).__name__, "a WbcConfig")
        if tasks is not None and torso_frame is not None:
            raise InvalidParameterError("torso_frame", torso_frame, "None when tasks are given")
        self.robot = robot
        self.config = cfg = config if config is not None else WbcConfig()
        model: pin.Model = robot.model
        self.model = model
        self.data = robot.new_data()
        nv, nq = model.nv, model.nq
        if model.joints[1].nq != 7 or nq - 7 != nv - 6:
            raise RobotModelError("Wbc needs a free-flyer root and 1-dof actuated joints (nq - 7 == nv - 6)")
        self.nv, self.na = nv, nv - 6
        self._left_id = int(robot.left_sole_frame_id)
        self._right_id = int(robot.right_sole_frame_id)
        if tasks is None:
            tasks = default_tasks(robot, cfg, torso_frame=torso_frame)
        self._stack = TaskStack(tasks, nv)
        self.tasks: tuple[WbcTask, ...] = tuple(tasks)
        frame_names = dict.fromkeys(name for task in self.tasks for name in task.frames)
        for name in frame_names:
            if not isinstance(name, str) or not model.existFrame(name):
                raise RobotModelError(f"task frame {name!r} is not a frame of the model")
        self._frame_ids = tuple((name, int(model.getFrameId(name))) for name in frame_names)
        self._mass_kg = float(pin.computeTotalMass(model))
        self._terms = TermsReader(
            model, self.data, left_sole_id=self._left_id, right_sole_id=self._right_id,
            frame_ids=self._frame_ids, total_mass_kg=self._mass_kg,
        )  # fmt: skip
        q_min = _joint_slice(robot.q_min, nq, self.na, "q_min")
        q_max = _joint_slice(robot.q_max, nq, self.na, "q_max")
        v_max = _joint_slice(robot.v_max, nv, self.na, "v_max")
        tau_max = _joint_slice(robot.tau_max, nv, self.na, "tau_max")
        offset = np.asarray(robot.sole_center_offset_m, dtype=float).reshape(-1)
        contact_point = np.zeros(3)
        contact_point[: min(3, offset.size)] = offset[:3]
        contact_point[2] -= float(getattr(robot, "sole_half_height_m", 0.0))
        self.cone_face_matrix = rectangle_wrench_cone(
            robot.sole_half_length_m,
            robot.sole_half_width_m,
            cfg.friction_coefficient,
            center_offset_m=contact_point,
            cop_margin_m=cfg.cop_margin_m,
        )
        self._m_uu_inv = np.eye(6)  # cached inverse of the locked inertia M[:6, :6]; refreshed on demand
        # floating-base residual accepted as rounding error [N, N m]: 1e-10 of the robot's weight
        self._residual_tol = 1e-10 * (1.0 + self._mass_kg * float(np.linalg.norm(model.gravity.linear)))
        self._inv_face_fz = 1.0 / -self.cone_face_matrix[:, 2]  # > 0: fz enters every face negatively
        self.cone_face_matrix = np.ascontiguousarray(self.cone_face_matrix)
        warm_up()  # compile or load the tick's kernels now, not inside the first control tick
        self._schedulers = {s: FootContactScheduler(cfg.contact_ramp_s) for s in SIDES}
        self.builder = WbcProblemBuilder(
            model,
            left_sole_id=self._left_id,
            right_sole_id=self._right_id,
            cone_face_matrix=self.cone_face_matrix,
            tau_max=tau_max,
            q_limits=np.vstack((q_min, q_max)),
            v_max=v_max,
            task_stack=self._stack,
            config=cfg,
        )
        self.layout = self.builder.layout
        self._normal_bounds = np.zeros(4)  # [l_left, u_left, l_right, u_right] on fz [N]
        self._anchors: dict[str, pin.SE3 | None] = {s: None for s in SIDES}
        self._statuses: dict[str, ContactStatus] = {}
        self._solver: PatternOsqp | None = None
        self._working = WorkingSet(self.layout.n_variables, self.layout.n_constraints, n_dense=nv)
        self._last_good: WbcCommand | None = None
        self._last_x: np.ndarray | None = None
        self._last_y: np.ndarray | None = None
        self._n_failures = 0
        self._n_relaxed = 0

    # ------------------------------------------------------------------ problem
    def _check_state(self, state: Any) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(state.q, dtype=float)
        v = np.asarray(state.v, dtype=float)
        bad = 1 if q.shape != (self.model.nq,) else 2 if v.shape != (self.nv,) else check_state(q, v, 2e-3)
        if bad == 1:
            raise InvalidParameterError(
                "state.q", state.q, f"{self.model.nq} finite numbers (quaternion xyzw)"
            )
        if bad == 2:
            raise InvalidParameterError("state.v", state.v, f"{self.nv} finite numbers")
        if bad == 3:
            raise InvalidParameterError("state.q[3:7]", q[3:7], "a unit quaternion (xyzw)")
        if not math.isfinite(state.t_s):
            raise InvalidParameterError("state.t_s", state.t_s, "a finite time [s]")
        return q, v

    def _prepare(self, state: Any, ref: WbcReference) -> WbcTerms:
        """Advance the contact schedule to ``state.t_s`` and write the QP's numbers into the buffers."""
        if not isinstance(ref, WbcReference):
            raise InvalidParameterError("ref", type(ref).__name__, "a WbcReference")
        q, v = self._check_state(state)
        cfg, b = self.config, self.builder
        t_s = float(state.t_s)
        left = self._schedulers["left"].update(
            t_s,
            planned_contact=bool(ref.left_contact),
            measured_contact=bool(state.left_wrench.in_contact),
            liftoff_in_s=ref.left_liftoff_in_s,
        )
        right = self._schedulers["right"].update(
            t_s,
            planned_contact=bool(ref.right_contact),
            measured_contact=bool(state.right_wrench.in_contact),
            liftoff_in_s=ref.right_liftoff_in_s,
        )
        self._statuses = {"left": left, "right": right}
        t0 = time.perf_counter_ns()
        left_contact, right_contact = left.is_contact, right.is_contact
        terms = self._terms(
            q, v, sole_lwa=(not left_contact, not right_contact),
            sole_local_rates=(left_contact, right_contact),
        )  # fmt: skip
        self._pin_us = (time.perf_counter_ns() - t0) * 1e-3
        normal = self._normal_bounds
        anchors = self._anchors
        for k, side, status, frame in (
            (0, "left", left, terms.left_sole), (2, "right", right, terms.right_sole)
        ):
            if status.is_contact:
                if status.touched_down or anchors[side] is None:
                    anchors[side] = frame.placement_w.copy()
                normal[k] = status.load * cfg.min_normal_force_n  # fz bounds [N], ramped by the load
                normal[k + 1] = status.load * cfg.max_normal_force_n
            else:
                anchors[side] = None
                normal[k : k + 2] = 0.0
        stack = self._stack
        stack.evaluate(terms, ref, FootContacts((left, right), (anchors["left"], anchors["right"])))
        rows = stack.rows
        b.assemble(
            terms.mass_matrix, terms.nonlinear, terms.left_sole.jacobian_local,
            terms.right_sole.jacobian_local, rows.jacobian, rows.target, q[7:], v[6:], normal,
            left_active=left.is_contact, right_active=right.is_contact,
        )  # fmt: skip
        return terms

    def build_problem(self, state: Any, ref: WbcReference) -> QpMatrices:
        """The QP ``(P, q, A, l, u)`` of this tick, without solving it.

        Advances the contact schedule to ``state.t_s`` exactly as :meth:`step` does (calling both at the
        same time is harmless).
        """
        self._prepare(state, ref)
        return self.builder.matrices()

    # ------------------------------------------------------------------ solve
    def _setup_solver(self) -> None:
        """Equilibrate once from the first tick's numbers, then set OSQP up on the scaled QP (its own
        scaling off: it would re-run Ruiz inside every matrix update)."""
        cfg = self.config
        self.builder.set_scaling(self.builder.current_scaling())
        self.builder.gather()
        self._solver = PatternOsqp(
            self.builder.scaled_matrices(),
            scaling=0,
            eps_abs=cfg.osqp_eps_abs,
            eps_rel=cfg.osqp_eps_rel,
            max_iter=int(cfg.osqp_first_max_iter),
            polishing=cfg.osqp_polish,
            adaptive_rho=cfg.osqp_adaptive_rho,
            rho=cfg.osqp_rho,
            adaptive_rho_interval=int(cfg.osqp_adaptive_rho_interval),
            check_termination=int(cfg.osqp_check_termination),
            warm_starting=True,
            verbose=False,
        )
        self.builder.bound_clip = self._solver.infinity
        self.builder.gather()

    def _working_set_solve(self) -> WorkingSetResult | None:
        """The scaled QP (as last :meth:`WbcProblemBuilder.scale`-d) solved on the working set
        (controller.wbc.active_set); None unless certified."""
        b = self.builder
        return self._working.solve(
            b.scaled_P_dense, b.scaled_q, b.scaled_A_dense, b.scaled_l, b.scaled_u,
            allowed=b.allowed_rows, equality=b.equality,
        )  # fmt: skip

    def _solve(self) -> _TickSolution:
        """This tick's scaled QP: the previous working set if KKT-certified, else OSQP (warm-started from the
        last good solution), whose multipliers give the working set that then polishes its solution, also
        when OSQP stopped short of its tolerances (its status then does not matter: the KKT check does)."""
        b = self.builder
        if self._solver is None:
            self._setup_solver()
        else:
            b.scale()
            ws = self._working_set_solve()
            if ws is not None:
                return _TickSolution(True, "solved", 0, ws.x, ws.y, True)
            b.clip_bounds()
            b.gather_matrices()
            self._solver.update(b.scaled_Px, b.scaled_q, b.scaled_Ax, b.scaled_l, b.scaled_u)
            self._solver.warm_start(self._last_x, self._last_y)
        first = self._osqp_solve()
        if first.solved or self._last_good is None or not self.config.relax_joint_limits_on_failure:
            return first
        # Graceful degradation: the same tick without the joint-limit dampers (their look-ahead is what
        # makes a tick infeasible at a stop after a push; WbcProblemBuilder.relax_joint_limits), rather
        # than the last good command, which is stale within a few ticks of a push.
        b.relax_joint_limits()
        b.scale()
        b.clip_bounds()
        b.gather_matrices()
        self._solver.update(b.scaled_Px, b.scaled_q, b.scaled_Ax, b.scaled_l, b.scaled_u)
        self._solver.warm_start(self._last_x, self._last_y)
        relaxed = self._osqp_solve()
        if not relaxed.solved:
            return first
        self._n_relaxed += 1
        return relaxed._replace(status=RELAXED_STATUS, iterations=first.iterations + relaxed.iterations)

    def _osqp_solve(self) -> _TickSolution:
        """OSQP on the scaled QP as updated, then the working set its multipliers name, KKT-certified."""
        res = self._solver.solve()
        if self._last_good is None:
            self._solver.update_settings(max_iter=int(self.config.osqp_max_iter))
        if np.isfinite(res.y @ res.y):
            # OSQP's multipliers name the active set even when its iterate has not met the tolerances
            # ("maximum iterations reached", "solved inaccurate"): that set solved exactly and certified
            # by KKT is the optimum, whatever OSQP's own status
            self._working.set_from_multipliers(res.y)
            ws = self._working_set_solve()
            if ws is not None:
                return _TickSolution(True, "solved", res.iterations, ws.x, ws.y, False)
        if not res.solved:
            return _TickSolution(False, res.status, res.iterations, res.x, res.y, False)
        return _TickSolution(True, "solved", res.iterations, res.x, res.y, False)

    @property
    def contact_statuses(self) -> dict[str, ContactStatus]:
        """Each foot's contact status at the last tick."""
        return dict(self._statuses)

    @property
    def n_failures(self) -> int:
        """Failed solves since construction."""
        return self._n_failures

    @property
    def n_relaxed(self) -> int:
        """Ticks solved only with the joint-limit dampers relaxed (:data:`RELAXED_STATUS`) since
        construction."""
        return self._n_relaxed

    def step(self, state: Any, ref: WbcReference) -> WbcCommand:
        """Solve one tick: ``state`` is a ``robots.RobotState`` (Pinocchio q with quaternion xyzw, v with the
        base twist in the base frame, measured contacts), ``ref`` the references at ``state.t_s``.

        Timing: ``pinocchio_time_us`` is the Pinocchio terms (:class:`controller.wbc.terms.TermsReader`),
        ``solve_time_us`` OSQP's update and solve, ``assembly_time_us`` everything else (checks, tasks,
        matrices, torques, command).

        Raises:
            InvalidParameterError: NaN/inf or wrongly shaped state or reference.
            SolverError: the very first solve fails (there is no last good command to hold).
        """
        t_start = time.perf_counter_ns()
        terms = self._prepare(state, ref)
        t0 = time.perf_counter_ns()
        res = self._solve()
        t1 = time.perf_counter_ns()
        solve_us = (t1 - t0) * 1e-3
        solved = res.solved
        if solved:
            self._last_x, self._last_y = res.x, res.y
            tau, v_dot, w_left, w_right, residual = self._torques_from_solution(
                terms, self.builder.unscale_x(res.x)
            )
            status = res.status
        else:
            self._n_failures += 1
            if self._last_good is None:
                raise SolverError(f"whole-body QP failed on its first tick: OSQP status {res.status!r}")
            held = self._last_good
            tau, v_dot, w_left, w_right = held.tau, held.v_dot, held.wrench_left, held.wrench_right
            residual = held.dynamics_residual
            status = f"held last good command: {res.status}"
        assembly_us = (time.perf_counter_ns() - t_start) * 1e-3 - solve_us - self._pin_us
        cmd = WbcCommand(
            tau=tau,
            v_dot=v_dot,
            wrench_left=w_left,
            wrench_right=w_right,
            status=status,
            ok=solved,
            solve_time_us=solve_us,
            pinocchio_time_us=self._pin_us,
            assembly_time_us=assembly_us,
            dynamics_residual=residual,
            n_failures=self._n_failures,
            left_load=self._statuses["left"].load,
            right_load=self._statuses["right"].load,
            iterations=res.iterations,
            working_set_reused=res.working_set_reused,
        )
        if solved:
            self._last_good = cmd
        return cmd

    def _torques_from_solution(
        self, terms: WbcTerms, x: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """``(tau, v_dot, wrench_left_w, wrench_right_w, dynamics_residual)`` from the QP's solution
        (:func:`controller.wbc.kernels.torques_from_solution`: cone repair of a stance wrench, zero swing
        wrench, floating-base residual correction, ``tau = M_a v_dot + h_a - J_a^T w``, world-axis wrenches
        with the torque about the sole origin)."""
        nv = self.nv
        tau, v_dot, w_left, w_right = np.empty(self.na), np.empty(nv), np.empty(6), np.empty(6)
        residual = torques_from_solution(
            x, self.builder.A, terms.nonlinear, terms.mass_matrix, self._m_uu_inv, self.cone_face_matrix,
            self._inv_face_fz, self._statuses["left"].is_contact, self._statuses["right"].is_contact,
            terms.left_sole.placement_w.rotation, terms.right_sole.placement_w.rotation, self._residual_tol,
            tau, v_dot, w_left, w_right,
        )  # fmt: skip
        return tau, v_dot, w_left, w_right, residual
