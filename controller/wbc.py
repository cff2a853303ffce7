"""Whole-body inverse-dynamics QP (Pinocchio + OSQP), one solve per control tick.

``Wbc.step(state, ref)``: Pinocchio terms (controller.wbc_terms) -> tasks (controller.wbc_tasks) and
constraints written into a QP with a fixed sparsity pattern (controller.wbc_problem) -> OSQP ``update`` +
warm-started ``solve`` -> torques ``tau = M_a v_dot + h_a - J_a^T w``. The status is checked every tick; a
failed solve holds the last good command and is counted (``WbcCommand.ok``, ``.status``, ``.n_failures``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import osqp
import pinocchio as pin

from controller.wbc_cone import rectangle_wrench_cone
from controller.wbc_contact import ContactStatus, FootContactScheduler
from controller.wbc_problem import QpMatrices, WbcProblemBuilder
from controller.wbc_tasks import (
    angular_momentum_task,
    com_task,
    contact_acceleration,
    foot_task,
    orientation_task,
    posture_target,
)
from controller.wbc_terms import WbcTerms, compute_terms
from controller.wbc_types import WbcCommand, WbcConfig, WbcReference
from reference.errors import InvalidParameterError, RobotModelError, SolverError

__all__ = ["Wbc", "WbcCommand", "WbcConfig", "WbcReference"]

_SIDES = ("left", "right")


def _joint_slice(values: np.ndarray, n_full: int, n_joints: int, name: str) -> np.ndarray:
    """The actuated-joint part of a limit vector given per joint or per full q/v."""
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.size == n_full:
        return arr[n_full - n_joints :].copy()
    if arr.size == n_joints:
        return arr.copy()
    raise RobotModelError(f"{name} has {arr.size} entries; expected {n_full} or {n_joints}")


class Wbc:
    """Whole-body inverse-dynamics controller for a floating-base biped.

    Args:
        robot: a ``robots.RobotModel`` (Pinocchio model with a free flyer, sole frames and sizes, nominal
            posture, limits, mass).
        config: weights, gains and limits.
        torso_frame: name of the frame whose orientation the torso task controls (``torso_2_link`` for
            Talos; falls back to the base when absent).
    """

    def __init__(
        self, robot: Any, config: WbcConfig | None = None, *, torso_frame: str = "torso_2_link"
    ) -> None:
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
        self._base_id = int(model.getFrameId("root_joint")) if model.existFrame("root_joint") else 1
        self._torso_id = (
            int(model.getFrameId(torso_frame)) if model.existFrame(torso_frame) else self._base_id
        )
        self._mass_kg = float(pin.computeTotalMass(model))
        self._q_nominal = np.asarray(robot.q_nominal, dtype=float)[7:].copy()
        self._q_min = _joint_slice(robot.q_min, nq, self.na, "q_min")
        self._q_max = _joint_slice(robot.q_max, nq, self.na, "q_max")
        self._v_max = _joint_slice(robot.v_max, nv, self.na, "v_max")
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
        fr, tr = cfg.force_regularization, cfg.torque_regularization
        self.builder = WbcProblemBuilder(
            model,
            left_sole_id=self._left_id,
            right_sole_id=self._right_id,
            cone_face_matrix=self.cone_face_matrix,
            tau_max=tau_max,
            wrench_regularization=np.array([fr, fr, fr, tr, tr, tr]),
        )
        self.layout = self.builder.layout
        self._schedulers = {s: FootContactScheduler(cfg.contact_ramp_s) for s in _SIDES}
        self._anchors: dict[str, pin.SE3 | None] = {s: None for s in _SIDES}
        self._statuses: dict[str, ContactStatus] = {}
        self._n_task_rows = 3 + 6 + 6 + 3 + 3 + 3
        self._task_j = np.zeros((self._n_task_rows, nv))
        self._task_b = np.zeros(self._n_task_rows)
        self._diag_v = np.full(nv, cfg.acceleration_regularization)
        self._diag_v[6:] += cfg.posture_weight
        self._lin_v = np.zeros(nv)
        self._solver: osqp.OSQP | None = None
        self._last_good: WbcCommand | None = None
        self._last_x: np.ndarray | None = None
        self._last_y: np.ndarray | None = None
        self._n_failures = 0
        self._terms: WbcTerms | None = None

    # ------------------------------------------------------------------ problem
    def _check_state(self, state: Any) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(state.q, dtype=float)
        v = np.asarray(state.v, dtype=float)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise InvalidParameterError(
                "state.q", state.q, f"{self.model.nq} finite numbers (quaternion xyzw)"
            )
        if v.shape != (self.nv,) or not np.all(np.isfinite(v)):
            raise InvalidParameterError("state.v", state.v, f"{self.nv} finite numbers")
        quat_norm = float(np.linalg.norm(q[3:7]))
        if abs(quat_norm - 1.0) > 1e-3:
            raise InvalidParameterError("state.q[3:7]", q[3:7], "a unit quaternion (xyzw)")
        if not np.isfinite(state.t_s):
            raise InvalidParameterError("state.t_s", state.t_s, "a finite time [s]")
        return q, v

    def _prepare(self, state: Any, ref: WbcReference) -> WbcTerms:
        """Advance the contact schedule to ``state.t_s`` and write the QP's numbers into the buffers."""
        if not isinstance(ref, WbcReference):
            raise InvalidParameterError("ref", type(ref).__name__, "a WbcReference")
        q, v = self._check_state(state)
        cfg, b = self.config, self.builder
        t0 = time.perf_counter_ns()
        terms = compute_terms(
            self.model,
            self.data,
            q,
            v,
            left_sole_id=self._left_id,
            right_sole_id=self._right_id,
            torso_id=self._torso_id,
            base_id=self._base_id,
            total_mass_kg=self._mass_kg,
        )
        t1 = time.perf_counter_ns()
        planned = {"left": bool(ref.left_contact), "right": bool(ref.right_contact)}
        measured = {"left": bool(state.left_wrench.in_contact), "right": bool(state.right_wrench.in_contact)}
        liftoff = {"left": ref.left_liftoff_in_s, "right": ref.right_liftoff_in_s}
        feet = {"left": terms.left_sole, "right": terms.right_sole}
        foot_refs = {
            "left": (
                ref.left_foot_pos_w,
                ref.left_foot_vel_w,
                ref.left_foot_acc_w,
                ref.left_foot_yaw_rad,
                ref.left_foot_yaw_rate_rps,
            ),
            "right": (
                ref.right_foot_pos_w,
                ref.right_foot_vel_w,
                ref.right_foot_acc_w,
                ref.right_foot_yaw_rad,
                ref.right_foot_yaw_rate_rps,
            ),
        }
        b.set_dynamics(
            terms.mass_matrix,
            terms.nonlinear,
            terms.left_sole.jacobian_local,
            terms.right_sole.jacobian_local,
        )
        tj, tb = self._task_j, self._task_b
        rows = 0

        def put(task_rows: Any, weight: float) -> None:
            nonlocal rows
            k = task_rows.target.shape[0]
            sw = np.sqrt(weight)
            tj[rows : rows + k] = sw * task_rows.jacobian
            tb[rows : rows + k] = sw * task_rows.target
            rows += k

        put(
            com_task(terms, ref.com_pos_w, ref.com_vel_w, ref.com_acc_w, cfg.com_kp, cfg.com_kd),
            cfg.com_weight,
        )
        for side in _SIDES:
            status = self._schedulers[side].update(
                float(state.t_s),
                planned_contact=planned[side],
                measured_contact=measured[side],
                liftoff_in_s=liftoff[side],
            )
            self._statuses[side] = status
            frame = feet[side]
            if status.touched_down or (status.is_contact and self._anchors[side] is None):
                self._anchors[side] = frame.placement_w.copy()
            if status.is_contact:
                anchor = self._anchors[side]
                contact = contact_acceleration(frame, anchor, cfg.contact_kp, cfg.contact_kd)
                b.set_contact(side, frame.jacobian_local, contact.target)
                b.set_normal_force_bounds(
                    side, status.load * cfg.min_normal_force_n, status.load * cfg.max_normal_force_n
                )
                put(foot_task(frame, *foot_refs[side], cfg.foot_kp, cfg.foot_kd), 0.0)
            else:
                self._anchors[side] = None
                b.set_contact(side, frame.jacobian_local, None)
                b.set_normal_force_bounds(side, 0.0, 0.0)
                descend = cfg.late_touchdown_descent_mps if status.descending else None
                put(
                    foot_task(frame, *foot_refs[side], cfg.foot_kp, cfg.foot_kd, descend_mps=descend),
                    cfg.foot_weight,
                )
        yaw = ref.torso_yaw
        put(orientation_task(terms.torso, yaw, cfg.orientation_kp, cfg.orientation_kd), cfg.torso_weight)
        put(orientation_task(terms.base, yaw, cfg.orientation_kp, cfg.orientation_kd), cfg.base_weight)
        put(angular_momentum_task(terms, cfg.angular_momentum_kd), cfg.angular_momentum_weight)
        self._lin_v[6:] = -cfg.posture_weight * posture_target(
            q[7:], v[6:], self._q_nominal, cfg.posture_kp, cfg.posture_kd
        )
        b.set_cost(tj, tb, self._diag_v, self._lin_v)
        b.set_joint_bounds(*self._joint_acceleration_bounds(q[7:], v[6:]))
        b.gather()
        t2 = time.perf_counter_ns()
        self._pin_us = (t1 - t0) * 1e-3
        self._assembly_us = (t2 - t1) * 1e-3
        self._terms = terms
        return terms

    def _joint_acceleration_bounds(self, q_j: np.ndarray, v_j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocity-damper bounds on actuated ``v_dot`` [rad/s^2].

        Position: ``q + v T + a T^2 / 2`` stays in ``[q_min, q_max]`` over the horizon ``T``; velocity:
        ``v + a T_v`` stays in ``[-v_max, v_max]``; both clipped to ``+-max_joint_acceleration``. If the state
        already violates a limit the lower bound is lowered to the upper one (never an empty interval).
        """
        cfg = self.config
        h, hv, a_max = cfg.joint_position_horizon_s, cfg.joint_velocity_horizon_s, cfg.max_joint_acceleration
        upper = np.minimum(2.0 * (self._q_max - q_j - v_j * h) / h**2, (self._v_max - v_j) / hv)
        lower = np.maximum(2.0 * (self._q_min - q_j - v_j * h) / h**2, (-self._v_max - v_j) / hv)
        upper = np.clip(upper, -a_max, a_max)
        lower = np.clip(lower, -a_max, a_max)
        return np.minimum(lower, upper), upper

    def build_problem(self, state: Any, ref: WbcReference) -> QpMatrices:
        """The QP ``(P, q, A, l, u)`` of this tick, without solving it.

        Advances the contact schedule to ``state.t_s`` exactly as :meth:`step` does (calling both at the
        same time is harmless).
        """
        self._prepare(state, ref)
        return self.builder.matrices()

    # ------------------------------------------------------------------ solve
    def _setup_solver(self) -> None:
        cfg = self.config
        mats = self.builder.matrices()
        self._solver = osqp.OSQP()
        self._solver.setup(
            mats.P,
            mats.q,
            mats.A,
            mats.l,
            mats.u,
            eps_abs=cfg.osqp_eps_abs,
            eps_rel=cfg.osqp_eps_rel,
            max_iter=int(cfg.osqp_first_max_iter),
            polishing=cfg.osqp_polish,
            adaptive_rho=cfg.osqp_adaptive_rho,
            warm_starting=True,
            verbose=False,
        )

    @property
    def contact_statuses(self) -> dict[str, ContactStatus]:
        """Each foot's contact status at the last tick."""
        return dict(self._statuses)

    @property
    def n_failures(self) -> int:
        """Failed solves since construction."""
        return self._n_failures

    def step(self, state: Any, ref: WbcReference) -> WbcCommand:
        """Solve one tick: ``state`` is a ``robots.RobotState`` (Pinocchio q with quaternion xyzw, v with the
        base twist in the base frame, measured contacts), ``ref`` the references at ``state.t_s``.

        Raises:
            InvalidParameterError: NaN/inf or wrongly shaped state or reference.
            SolverError: the very first solve fails (there is no last good command to hold).
        """
        terms = self._prepare(state, ref)
        b = self.builder
        t0 = time.perf_counter_ns()
        if self._solver is None:
            self._setup_solver()
        else:
            self._solver.update(Px=b.Px, q=b.q, Ax=b.Ax, l=b.l, u=b.u)
        res = self._solver.solve(raise_error=False)
        if self._last_good is None:
            self._solver.update_settings(max_iter=int(self.config.osqp_max_iter))
        solve_us = (time.perf_counter_ns() - t0) * 1e-3
        solved = res.info.status_val == osqp.SolverStatus.OSQP_SOLVED and bool(np.all(np.isfinite(res.x)))
        if not solved:
            self._n_failures += 1
            status = str(res.info.status)
            if self._last_good is None:
                raise SolverError(f"whole-body QP failed on its first tick: OSQP status {status!r}")
            if self._last_x is not None:
                self._solver.warm_start(x=self._last_x, y=self._last_y)
            held = self._last_good
            return WbcCommand(
                tau=held.tau,
                v_dot=held.v_dot,
                wrench_left=held.wrench_left,
                wrench_right=held.wrench_right,
                status=f"held last good command: {status}",
                ok=False,
                solve_time_us=solve_us,
                pinocchio_time_us=self._pin_us,
                assembly_time_us=self._assembly_us,
                dynamics_residual=held.dynamics_residual,
                n_failures=self._n_failures,
                left_load=self._statuses["left"].load,
                right_load=self._statuses["right"].load,
                iterations=int(res.info.iter),
            )
        self._last_x, self._last_y = res.x.copy(), res.y.copy()
        cmd = self._command_from_solution(terms, res.x, solve_us, str(res.info.status), int(res.info.iter))
        self._last_good = cmd
        return cmd

    def _command_from_solution(
        self, terms: WbcTerms, x: np.ndarray, solve_us: float, status: str, iterations: int
    ) -> WbcCommand:
        """Torques from the actuated dynamics rows; the base acceleration is re-solved from the 6
        floating-base rows so that ``(v_dot, tau, w)`` satisfies ``M v_dot + h = S^T tau + J_c^T w``
        exactly."""
        lay = self.layout
        v_dot = x[lay.v_dot].copy()
        w_left = x[lay.wrench_left].copy()
        w_right = x[lay.wrench_right].copy()
        if not self._statuses["left"].is_contact:
            w_left[:] = 0.0
        if not self._statuses["right"].is_contact:
            w_right[:] = 0.0
        m, h = terms.mass_matrix, terms.nonlinear
        jl, jr = terms.left_sole.jacobian_local, terms.right_sole.jacobian_local
        contact_force = jl.T @ w_left + jr.T @ w_right
        rhs = contact_force[:6] - h[:6] - m[:6, 6:] @ v_dot[6:]
        v_dot[:6] = np.linalg.solve(m[:6, :6], rhs)
        tau = m[6:] @ v_dot + h[6:] - contact_force[6:]
        residual = m @ v_dot + h - contact_force
        residual[6:] -= tau
        rl = terms.left_sole.placement_w.rotation
        rr = terms.right_sole.placement_w.rotation
        wl_w = np.concatenate((rl @ w_left[:3], rl @ w_left[3:]))
        wr_w = np.concatenate((rr @ w_right[:3], rr @ w_right[3:]))
        return WbcCommand(
            tau=tau,
            v_dot=v_dot,
            wrench_left=wl_w,
            wrench_right=wr_w,
            status=status,
            ok=True,
            solve_time_us=solve_us,
            pinocchio_time_us=self._pin_us,
            assembly_time_us=self._assembly_us,
            dynamics_residual=float(np.max(np.abs(residual))),
            n_failures=self._n_failures,
            left_load=self._statuses["left"].load,
            right_load=self._statuses["right"].load,
            iterations=iterations,
        )
