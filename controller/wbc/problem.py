"""The whole-body QP with a fixed sparsity pattern: layout, assembly into preallocated buffers, matrices.

Decision variable ``x = [v_dot (nv), w_left (6), w_right (6)]``; wrenches ``[f, t]`` in each sole frame,
torque about the sole origin. Torques are eliminated: ``tau = M_a v_dot + h_a - J_a^T w`` (actuated rows
of ``M v_dot + h = S^T tau + J_c^T w``), so the QP keeps only the 6 floating-base rows as equalities.

    minimise    1/2 x^T P x + q^T x         (sum of the cost tasks' weighted residuals, controller.wbc.tasks)
    subject to  l <= A x <= u, rows:
        dynamics   (6)   M_u v_dot - J_u^T w = -h_u                       (floating-base rows)
        torque     (na)  -tau_max - h_a <= M_a v_dot - J_a^T w <= tau_max - h_a
        contact    (12)  J_local v_dot = a_des - Jdot v   per foot (its ContactTask's rows); (-inf, inf)
                         when the foot is in swing
        cone       (32)  U w <= 0 per foot (controller.wbc.cone)
        normal     (2)   load * f_min <= fz <= load * f_max per foot (0 <= fz <= 0 in swing)
        joints     (na)  velocity damper on v_dot of the actuated joints

Both feet's wrenches are always variables and every structurally non-zero entry is always stored, so the
pattern never changes: each tick only rewrites numbers in place.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.sparse as sp

from controller.wbc.kernels import assemble_qp, scale_qp
from controller.wbc.scaling import QpScaling, ruiz_scaling
from controller.wbc.tasks.stack import TaskStack
from controller.wbc.types import WbcConfig

__all__ = ["QpLayout", "QpMatrices", "WbcProblemBuilder"]

INF = np.inf


@dataclass(frozen=True)
class QpLayout:
    """Row and column ranges of the QP (all ``slice``s into x or into the rows of A)."""

    n_variables: int
    n_constraints: int
    v_dot: slice
    wrench_left: slice
    wrench_right: slice
    dynamics: slice
    contact_left: slice
    contact_right: slice
    torque: slice
    cone_left: slice
    cone_right: slice
    normal_left: slice
    normal_right: slice
    joints: slice


@dataclass(frozen=True)
class QpMatrices:
    """``min 1/2 x^T P x + q^T x  s.t.  l <= A x <= u``; ``P`` is the upper triangle (CSC), ``A`` CSC."""

    P: sp.csc_matrix
    q: np.ndarray
    A: sp.csc_matrix
    l: np.ndarray
    u: np.ndarray
    layout: QpLayout


def _make_layout(nv: int, n_cone: int) -> QpLayout:
    na = nv - 6
    n = nv + 12
    bounds = np.cumsum([0, 6, na, 6, 6, n_cone, n_cone, 1, 1, na])
    s = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
    return QpLayout(
        n_variables=n,
        n_constraints=int(bounds[-1]),
        v_dot=slice(0, nv),
        wrench_left=slice(nv, nv + 6),
        wrench_right=slice(nv + 6, nv + 12),
        dynamics=s[0],
        torque=s[1],
        contact_left=s[2],
        contact_right=s[3],
        cone_left=s[4],
        cone_right=s[5],
        normal_left=s[6],
        normal_right=s[7],
        joints=s[8],
    )


def _dof_joint(model: pin.Model) -> np.ndarray:
    """Joint id of each velocity dof."""
    out = np.zeros(model.nv, dtype=int)
    for j in range(1, model.njoints):
        out[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]] = j
    return out


def structural_patterns(model: pin.Model, frame_ids: tuple[int, ...]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Structural non-zeros of M (nv, nv) and of each frame's Jacobian columns (nv,), from the kinematic tree.

    ``M_ij`` can be non-zero only if joint(i) supports joint(j) or the reverse; a frame Jacobian's column j
    only if joint(j) supports the frame's parent joint.
    """
    dof_joint = _dof_joint(model)
    supports = [set(model.supports[j]) for j in range(model.njoints)]
    related = np.zeros((model.njoints, model.njoints), dtype=bool)
    for i in range(model.njoints):
        for j in supports[i]:
            related[i, j] = related[j, i] = True
    m_pattern = related[np.ix_(dof_joint, dof_joint)]
    jac_patterns = []
    for fid in frame_ids:
        parent = model.frames[fid].parentJoint
        jac_patterns.append(np.array([dof_joint[c] in supports[parent] for c in range(model.nv)]))
    return m_pattern, jac_patterns


class WbcProblemBuilder:
    """Preallocated dense buffers of the QP plus the fixed CSC pattern they are gathered into."""

    def __init__(
        self,
        model: pin.Model,
        *,
        left_sole_id: int,
        right_sole_id: int,
        cone_face_matrix: np.ndarray,
        tau_max: np.ndarray,
        q_limits: np.ndarray,
        v_max: np.ndarray,
        task_stack: TaskStack,
        config: WbcConfig,
    ) -> None:
        """Args:
        model: Pinocchio model with a free-flyer root (nv - 6 actuated 1-dof joints).
        left_sole_id, right_sole_id: Pinocchio frame ids of the soles.
        cone_face_matrix: (k, 6) contact wrench cone ``U`` in the sole frame.
        tau_max: (nv - 6,) torque limits [N m]. q_limits: (2, nv - 6) joint position limits [rad], lower
            then upper. v_max: (nv - 6,) joint speed limits [rad/s].
        task_stack: the task list laid out (controller.wbc.tasks.stack): the square roots of its cost
            rows' weights, the stack rows of the two soles' stance rows, and the closed-form posture task
            (its weight, gains and nominal posture), if any.
        config: the rest of the problem's constants: wrench regularisation, acceleration regularisation,
            joint-limit horizons and the acceleration cap.
        """
        cfg = config
        fr, ft, tr = cfg.force_regularization, cfg.tangential_force_regularization, cfg.torque_regularization
        wrench_regularization = np.array([ft, ft, fr, tr, tr, tr])
        nv = model.nv
        self.nv = nv
        self.na = nv - 6
        self.layout = lay = _make_layout(nv, cone_face_matrix.shape[0])
        n, m = lay.n_variables, lay.n_constraints
        self.tau_max = np.asarray(tau_max, dtype=float).copy()
        # l, u of the first nv rows are these minus h: equality for the base, +-tau_max for the joints.
        self._dyn_lower = np.concatenate((np.zeros(6), -self.tau_max))
        self._dyn_upper = np.concatenate((np.zeros(6), self.tau_max))
        self.A = np.zeros((m, n))
        self.l = np.zeros(m)
        self.u = np.zeros(m)
        self.P = np.zeros((n, n))
        self.q = np.zeros(n)
        # Constant rows.
        self.A[lay.cone_left, lay.wrench_left] = cone_face_matrix
        self.A[lay.cone_right, lay.wrench_right] = cone_face_matrix
        self.l[lay.cone_left] = -INF
        self.l[lay.cone_right] = -INF
        self.A[lay.normal_left, lay.wrench_left.start + 2] = 1.0
        self.A[lay.normal_right, lay.wrench_right.start + 2] = 1.0
        self.A[lay.joints, 6:nv] = np.eye(self.na)
        self._wrench_diag = np.concatenate((wrench_regularization, wrench_regularization))
        # per-tick constants of controller.wbc.kernels.assemble_qp
        self._task_sqrt_weights = np.asarray(task_stack.cost_sqrt_weights, dtype=float).copy()
        posture = task_stack.posture
        posture_kp, posture_kd, posture_weight = (
            (posture.kp, posture.kd, posture.weight) if posture is not None else (0.0, 0.0, 0.0)
        )
        self._diag_v = np.full(nv, cfg.acceleration_regularization)
        self._diag_v[6:] += posture_weight
        self._q_nominal = (
            np.array(posture.q_nominal, dtype=float) if posture is not None else np.zeros(self.na)
        )
        self._q_limits = np.ascontiguousarray(q_limits, dtype=float)
        v_max = np.asarray(v_max, dtype=float)
        self._v_limits = np.vstack((-v_max, v_max))
        h, hv = cfg.joint_position_horizon_s, cfg.joint_velocity_horizon_s
        self._gains = np.array(
            [posture_kp, posture_kd, posture_weight, 2.0 / h**2, 2.0 / h, 1.0 / hv,
             cfg.max_joint_acceleration]
        )  # fmt: skip
        self._offsets = np.array(
            [lay.wrench_left.start, lay.wrench_right.start, lay.contact_left.start, lay.contact_right.start,
             lay.normal_left.start, lay.normal_right.start, lay.joints.start, *task_stack.contact_rows],
            dtype=np.int64,
        )  # fmt: skip
        self.P[np.arange(nv, n), np.arange(nv, n)] = self._wrench_diag

        # Structural pattern of A.
        m_pat, (jl_pat, jr_pat) = structural_patterns(model, (left_sole_id, right_sole_id))
        pat = np.zeros((m, n), dtype=bool)
        pat[lay.dynamics, lay.v_dot] = m_pat[:6]
        pat[lay.dynamics, lay.wrench_left] = True
        pat[lay.dynamics, lay.wrench_right] = True
        pat[lay.contact_left, lay.v_dot] = jl_pat[None, :]
        pat[lay.contact_right, lay.v_dot] = jr_pat[None, :]
        pat[lay.torque, lay.v_dot] = m_pat[6:]
        pat[lay.torque, lay.wrench_left] = jl_pat[6:, None]
        pat[lay.torque, lay.wrench_right] = jr_pat[6:, None]
        pat |= self.A != 0.0
        self._a_rows, self._a_cols, self._a_indptr, self._a_flat = self._csc_pattern(pat)
        # P: dense upper triangle of the v_dot block, diagonal on the wrenches.
        p_pat = np.zeros((n, n), dtype=bool)
        p_pat[:nv, :nv] = np.triu(np.ones((nv, nv), dtype=bool))
        p_pat[np.arange(nv, n), np.arange(nv, n)] = True
        self._p_rows, self._p_cols, self._p_indptr, self._p_flat = self._csc_pattern(p_pat)
        self.Ax = np.zeros(self._a_flat.size)
        self.Px = np.zeros(self._p_flat.size)
        self.scaled_Ax = np.zeros(self._a_flat.size)
        self._p_dense_flat = self.P.reshape(-1)  # views of the dense buffers (C-contiguous)
        self._a_dense_flat = self.A.reshape(-1)
        self.scaled_Px = np.zeros(self._p_flat.size)
        self._p_factor = np.ones(self._p_flat.size)
        self._a_factor = np.ones(self._a_flat.size)
        self._d = np.ones(n)
        self._e = np.ones(m)
        self._c = 1.0
        self._dc = np.ones(n)
        self.bound_clip = INF
        self.scaled_q = np.zeros(n)
        self.scaled_l = np.zeros(m)
        self.scaled_u = np.zeros(m)
        # Dense scaled copies for the working-set solve (controller.wbc.active_set) and their factors.
        self.scaled_P_dense = np.zeros((n, n))
        self.scaled_A_dense = np.zeros((m, n))
        self.equality = np.zeros(m, dtype=bool)
        # Working-set solve (controller.wbc.active_set) per (left fixed, right fixed): a foot whose normal
        # force is bounded to [0, 0] has its wrench fixed at 0 (identity rows of P, zero columns of A) and
        # its cone and normal rows are not allowed in the working set; nor are a swing foot's contact rows
        # (no bounds), per (left active, right active).
        self._fixed_cols: dict[tuple[bool, bool], np.ndarray] = {}
        self._allowed: dict[tuple[bool, bool, bool, bool], np.ndarray] = {}
        for fixed_l, fixed_r, active_l, active_r in itertools.product((False, True), repeat=4):
            cols = np.zeros(n, dtype=bool)
            allowed = np.ones(m, dtype=bool)
            for is_fixed, is_active, wrench, cone, normal, contact in (
                (fixed_l, active_l, lay.wrench_left, lay.cone_left, lay.normal_left, lay.contact_left),
                (fixed_r, active_r, lay.wrench_right, lay.cone_right, lay.normal_right, lay.contact_right),
            ):
                if is_fixed:
                    cols[wrench] = True
                    allowed[cone] = allowed[normal] = False
                if not is_active:
                    allowed[contact] = False
            self._fixed_cols[fixed_l, fixed_r] = cols
            self._allowed[fixed_l, fixed_r, active_l, active_r] = allowed
        self._contact_active = (True, True)
        self.allowed_rows = self._allowed[False, False, True, True]  # rows the working set may use
        self._dense_outer: dict[tuple[bool, bool], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.set_scaling(QpScaling(d=np.ones(n), e=np.ones(m), c=1.0))

    @staticmethod
    def _csc_pattern(pattern: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n_cols = pattern.shape[1]
        cols, rows = np.nonzero(pattern.T)  # column-major order, rows sorted within a column
        indptr = np.searchsorted(cols, np.arange(n_cols + 1))
        flat = rows * pattern.shape[1] + cols
        return rows, cols, indptr.astype(np.int64), flat

    # ------------------------------------------------------------------ assembly
    def assemble(
        self,
        mass_matrix: np.ndarray,
        nonlinear: np.ndarray,
        j_left: np.ndarray,
        j_right: np.ndarray,
        stack_jacobian: np.ndarray,
        stack_target: np.ndarray,
        q_joints: np.ndarray,
        v_joints: np.ndarray,
        normal_bounds: np.ndarray,
        *,
        left_active: bool,
        right_active: bool,
    ) -> None:
        """Write this tick's numbers into the dense buffers (:func:`controller.wbc.kernels.assemble_qp`).

        M, h and the LOCAL sole Jacobians (6, nv) give the first nv rows ``[M | -J_left^T | -J_right^T]``
        (floating-base equality, then the torque limits); the task stack's cost rows (its first
        ``n_cost_rows``) give ``P_vv = T^T T + diag(diag_v)``, ``q_v = -T^T b + lin_v`` (``T``, ``b``
        sqrt-weighted, ``lin_v`` the closed-form posture term at the joints' ``q_joints``, ``v_joints``),
        the two contact tasks' rows the stance-foot rows ``J v_dot = b`` (an inactive foot's rows relaxed
        to ``(-inf, inf)``); ``normal_bounds`` = [l_left, u_left, l_right, u_right] on fz [N]; the joint rows
        get velocity-damper acceleration bounds. The wrench block of P (its regularisation) and the cone,
        normal and joint-row coefficients are constant, written once.
        """
        self._contact_active = (bool(left_active), bool(right_active))
        assemble_qp(
            mass_matrix, nonlinear, j_left, j_right, stack_jacobian, stack_target, self._task_sqrt_weights,
            self._diag_v, q_joints, v_joints, self._q_nominal, self._gains, self._q_limits, self._v_limits,
            self._dyn_lower, self._dyn_upper, normal_bounds, bool(left_active), bool(right_active),
            self._offsets, self.A, self.l, self.u, self.P, self.q,
        )  # fmt: skip

    def relax_joint_limits(self) -> None:
        """Widen the joint rows of the assembled tick to the acceleration cap ``+-max_joint_acceleration``:
        the position and velocity dampers (a look-ahead that keeps each joint off its stops) are dropped
        for this tick. After a push a leg can reach a stop (a wide recovery step at the hip roll limit)
        where the damper's deceleration, the stance feet's contact rows and the torque limits cannot all
        hold: the QP is then infeasible, and giving up the look-ahead for a tick is better than holding a
        stale command (MuJoCo's joint limits still stop the joint). The next :meth:`assemble` restores
        them."""
        cap = float(self._gains[6])
        rows = self.layout.joints
        self.l[rows] = -cap
        self.u[rows] = cap

    def set_scaling(self, scaling: QpScaling) -> None:
        """Use a fixed equilibration (controller.wbc.scaling) for :meth:`gather`'s scaled arrays."""
        self._p_factor, self._a_factor = scaling.entry_factors(
            self._p_rows, self._p_cols, self._a_rows, self._a_cols
        )
        self._d, self._e, self._c = scaling.d.copy(), scaling.e.copy(), scaling.c
        self._dc = self._c * self._d
        n = self.layout.n_variables
        for key, cols in self._fixed_cols.items():
            d_free = np.where(cols, 0.0, self._d)
            self._dense_outer[key] = (
                self._c * np.outer(d_free, d_free), np.outer(self._e, d_free), np.flatnonzero(cols) * (n + 1)
            )  # fmt: skip

    def current_scaling(self) -> QpScaling:
        """Ruiz equilibration of the buffers' current numbers."""
        return ruiz_scaling(self.P, self.q, self.A)

    def gather(self) -> None:
        """Scale every part into OSQP's arrays: :meth:`scale`, :meth:`clip_bounds`,
        :meth:`gather_matrices`."""
        self.scale()
        self.clip_bounds()
        self.gather_matrices()

    def clip_bounds(self) -> None:
        """``scaled_l/u`` clipped to ``+-bound_clip`` (the solver's infinity)."""
        np.maximum(self.scaled_l, -self.bound_clip, out=self.scaled_l)
        np.minimum(self.scaled_u, self.bound_clip, out=self.scaled_u)

    def gather_matrices(self) -> None:
        """Copy the dense buffers' pattern entries into ``Px``/``Ax`` (CSC order) and scale them:
        ``scaled_Px = c D P D``, ``scaled_Ax = E A D``."""
        self._p_dense_flat.take(self._p_flat, out=self.Px)
        self._a_dense_flat.take(self._a_flat, out=self.Ax)
        np.multiply(self.Px, self._p_factor, out=self.scaled_Px)
        np.multiply(self.Ax, self._a_factor, out=self.scaled_Ax)

    def scale(self) -> np.ndarray:
        """The scaled QP (:func:`controller.wbc.kernels.scale_qp`): ``scaled_q = c D q``, ``scaled_l/u =
        E l/u`` (infinite where a side is missing; OSQP needs :meth:`clip_bounds` first), the mask of
        equality rows (``l == u``), and the dense ``scaled_P_dense = c D P D`` (both triangles) and
        ``scaled_A_dense = E A D`` of the working-set solve, with the wrench of a foot whose normal force is
        bounded to ``[0, 0]`` fixed at 0 (identity rows and columns of P, zero columns of A; its linear
        cost is 0). Returns the mask of rows allowed in the working set (not those, nor a swing foot's
        unbounded contact rows)."""
        lay = self.layout
        key = (bool(self.u[lay.normal_left.start] <= 0.0), bool(self.u[lay.normal_right.start] <= 0.0))
        p_outer, a_outer, fixed_diag = self._dense_outer[key]
        scale_qp(
            self.P, self.q, self.A, self.l, self.u, p_outer, a_outer, fixed_diag, self._dc, self._e,
            self.scaled_P_dense, self.scaled_q, self.scaled_A_dense, self.scaled_l, self.scaled_u,
            self.equality,
        )  # fmt: skip
        self.allowed_rows = self._allowed[key + self._contact_active]
        return self.allowed_rows

    def unscale_x(self, x_scaled: np.ndarray) -> np.ndarray:
        """Solution of the original QP from the scaled one's: ``x = D x~``."""
        return self._d * x_scaled

    def scaled_matrices(self) -> QpMatrices:
        """The scaled QP that OSQP is given (same pattern), gathered from the current buffers."""
        n, m = self.layout.n_variables, self.layout.n_constraints
        self.gather()
        P = sp.csc_matrix((self.scaled_Px.copy(), self._p_rows.copy(), self._p_indptr.copy()), shape=(n, n))
        A = sp.csc_matrix((self.scaled_Ax.copy(), self._a_rows.copy(), self._a_indptr.copy()), shape=(m, n))
        return QpMatrices(
            P=P,
            q=self.scaled_q.copy(),
            A=A,
            l=self.scaled_l.copy(),
            u=self.scaled_u.copy(),
            layout=self.layout,
        )

    def matrices(self) -> QpMatrices:
        """Copies of the current QP as sparse matrices with the fixed pattern (explicit zeros kept)."""
        n, m = self.layout.n_variables, self.layout.n_constraints
        self.gather()
        P = sp.csc_matrix((self.Px.copy(), self._p_rows.copy(), self._p_indptr.copy()), shape=(n, n))
        A = sp.csc_matrix((self.Ax.copy(), self._a_rows.copy(), self._a_indptr.copy()), shape=(m, n))
        return QpMatrices(P=P, q=self.q.copy(), A=A, l=self.l.copy(), u=self.u.copy(), layout=self.layout)
