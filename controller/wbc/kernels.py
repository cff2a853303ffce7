"""Compiled (numba) loops of the whole-body QP tick: the state check, each frame's Jacobians and rates, the
task stack's targets, the QP's assembly and scaling, the working-set KKT solve and the torque recovery.

Each function is the single implementation of its step (the Python classes in controller.wbc.terms,
controller.wbc.tasks.stack, controller.wbc.problem, controller.wbc.active_set and controller.wbc call them);
they loop over rows instead of chaining a dozen small numpy calls, which at nv = 38 cost more in call
overhead than in arithmetic. Compiled on first use and cached on disk (``cache=True``). Arguments are float64
/ bool / int8 arrays, C-contiguous (Pinocchio's matrices, column-major, where named).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "assemble_qp",
    "check_state",
    "frame_terms",
    "scale_qp",
    "stack_targets",
    "torques_from_solution",
    "warm_up",
    "working_set_kkt_solve",
]


@njit(cache=True, fastmath={"reassoc", "contract"})
def _dot(x: np.ndarray, y: np.ndarray, n: int) -> float:
    s = 0.0
    for i in range(n):
        s += x[i] * y[i]
    return s


@njit(cache=True)
def _block_structure(p: np.ndarray, n_dense: int) -> bool:
    """True if ``p`` is ``blkdiag(P_dd, diagonal)`` split at ``n_dense``."""
    n = p.shape[0]
    for r in range(n_dense, n):
        for c in range(n):
            if c != r and (p[r, c] != 0.0 or p[c, r] != 0.0):
                return False
        if not p[r, r] > 0.0:
            return False
    return True


@njit(cache=True)
def _cholesky_lower(m: np.ndarray, size: int) -> bool:
    """In-place Cholesky ``m[:size, :size] = L`` (lower triangle, upper left untouched); False if ``m`` is
    not numerically positive definite."""
    for j in range(size):
        d = m[j, j] - _dot(m[j], m[j], j)
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        m[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, size):
            m[i, j] = (m[i, j] - _dot(m[i], m[j], j)) * inv
    return True


@njit(cache=True)
def _forward(chol: np.ndarray, b: np.ndarray, out: np.ndarray, size: int) -> None:
    """``out = L^-1 b`` (L the lower triangle of ``chol``)."""
    for i in range(size):
        out[i] = (b[i] - _dot(chol[i], out, i)) / chol[i, i]


@njit(cache=True)
def _backward(chol: np.ndarray, b: np.ndarray, out: np.ndarray, size: int) -> None:
    """``out = L^-T b`` (L the lower triangle of ``chol``)."""
    for i in range(size - 1, -1, -1):
        s = b[i]
        for r in range(i + 1, size):
            s -= chol[r, i] * out[r]
        out[i] = s / chol[i, i]


@njit(cache=True)
def _kkt_lu(p, q, a, rows, k, b_w, delta, x, y_w) -> bool:
    """The KKT system ``[[P, A_W'], [A_W, -delta I]] [x; y_W] = [-q; b_W]`` by LU (general P)."""
    n = p.shape[0]
    size = n + k
    kkt = np.zeros((size, size))
    rhs = np.empty(size)
    kkt[:n, :n] = p
    rhs[:n] = -q
    for j in range(k):
        i = rows[j]
        for c in range(n):
            kkt[n + j, c] = a[i, c]
            kkt[c, n + j] = a[i, c]
        kkt[n + j, n + j] = -delta
        rhs[n + j] = b_w[j]
    try:
        sol = np.linalg.solve(kkt, rhs)
    except Exception:  # numba: the LinAlgError of a singular matrix
        return False
    x[:] = sol[:n]
    y_w[:k] = sol[n:]
    return True


@njit(cache=True)
def _kkt_schur(chol, z, p_diag, q, a, rows, k, b_w, delta, n_dense, x, y_w) -> bool:
    """The same KKT system by the Schur complement of ``P = blkdiag(L L', diag(p_diag))``:
    ``(A_W P^-1 A_W' + delta I) y = -b - A_W P^-1 q`` (Cholesky), ``x = -P^-1 (q + A_W' y)``, with
    ``z = L^-1 q_d``.
    False if the Schur complement is not numerically positive definite."""
    n = a.shape[1]
    nd = n_dense
    g = np.empty((k, nd))  # rows: L^-1 a_j (dense part)
    s = np.empty((k, k))
    rhs = np.empty(k)
    for j in range(k):
        _forward(chol, a[rows[j]], g[j], nd)
    for j1 in range(k):
        r1 = rows[j1]
        for j2 in range(j1 + 1):
            r2 = rows[j2]
            v = _dot(g[j1], g[j2], nd)
            for c in range(nd, n):
                v += a[r1, c] * a[r2, c] / p_diag[c - nd]
            s[j1, j2] = v
            s[j2, j1] = v
        s[j1, j1] += delta
        w = _dot(g[j1], z, nd)
        for c in range(nd, n):
            w += a[r1, c] * q[c] / p_diag[c - nd]
        rhs[j1] = -b_w[j1] - w
    if not _cholesky_lower(s, k):
        return False
    tmp = np.empty(k)
    _forward(s, rhs, tmp, k)
    _backward(s, tmp, y_w, k)
    t = z.copy()  # z + G' y, then x_d = -L^-T (z + G' y)
    for j in range(k):
        yj = y_w[j]
        for c in range(nd):
            t[c] += g[j, c] * yj
    xd = np.empty(nd)
    _backward(chol, t, xd, nd)
    for c in range(nd):
        x[c] = -xd[c]
    for c in range(nd, n):
        v = q[c]
        for j in range(k):
            v += a[rows[j], c] * y_w[j]
        x[c] = -v / p_diag[c - nd]
    return True


@njit(cache=True)
def working_set_kkt_solve(
    p: np.ndarray,
    q: np.ndarray,
    a: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    allowed: np.ndarray,
    equality: np.ndarray,
    side: np.ndarray,
    tol_primal: float,
    tol_dual: float,
    max_corrections: int,
    delta: float,
    n_dense: int,
    x_out: np.ndarray,
    y_out: np.ndarray,
) -> int:
    """Solve ``min 1/2 x'Px + q'x s.t. l <= Ax <= u`` on the working set ``side`` and certify it by KKT.

    ``side`` (m,) int8: +1 a row at its upper bound, -1 at its lower one, 0 inactive; equality rows are
    forced to +1 and rows not ``allowed`` to 0. Per attempt the equality-constrained QP on the working set
    W, ``[[P, A_W'], [A_W, -delta I]] [x; y_W] = [-q; b_W]``, is solved: when ``P = blkdiag(P_dd,
    diagonal)`` split at ``n_dense`` with ``P_dd`` positive definite (the whole-body QP: the v_dot block
    and the wrench regularisation), by the Schur complement on W (about 30k multiply-adds at nv = 38
    instead of an LU of the (n + |W|)^2 matrix); otherwise by LU. Then it is checked: every row within its
    bounds (``tol_primal``), every inequality multiplier of the sign of its side (OSQP's convention,
    ``tol_dual``), the KKT equations solved to rounding error. A failed check drops wrongly signed rows
    and adds violated ones, up to ``max_corrections`` times. ``side`` keeps the final working set.

    Returns:
        the number of corrections made (>= 0) with ``x_out`` (n,), ``y_out`` (m,) written, when
        certified; -1 when not (not solved to rounding error, nothing to correct, or too many
        corrections); -2 when the KKT matrix is singular.
    """
    n = p.shape[0]
    m = a.shape[0]
    for i in range(m):
        if equality[i]:
            side[i] = 1
        if not allowed[i]:
            side[i] = 0
    nd = n_dense if _block_structure(p, n_dense) else n
    chol = p[:nd, :nd].copy()  # (a contiguous p would not be copied by ascontiguousarray)
    schur = _cholesky_lower(chol, nd)
    z = np.empty(nd)
    p_diag = np.empty(n - nd)
    if schur:
        _forward(chol, q, z, nd)
        for c in range(nd, n):
            p_diag[c - nd] = p[c, c]
    rows = np.empty(m, dtype=np.int64)
    b_w = np.empty(m)
    y_w = np.empty(m)
    x = np.empty(n)
    ax = np.empty(m)
    px = np.empty(n)
    for corrections in range(max_corrections + 1):
        k = 0
        for i in range(m):
            if side[i] != 0:
                rows[k] = i
                b_w[k] = u[i] if side[i] > 0 else l[i]
                k += 1
        solved = schur and _kkt_schur(chol, z, p_diag, q, a, rows, k, b_w, delta, nd, x, y_w)
        if not solved and not _kkt_lu(p, q, a, rows, k, b_w, delta, x, y_w):
            return -2
        primal_ok = True
        for i in range(m):
            v = _dot(a[i], x, n)
            ax[i] = v
            if v - u[i] > tol_primal or l[i] - v > tol_primal:
                primal_ok = False
        dual_ok = True
        for j in range(k):
            i = rows[j]
            if not equality[i] and side[i] * y_w[j] < -tol_dual:
                dual_ok = False
        if primal_ok and dual_ok:
            # KKT residual: P x + q + A_W' y_W and A_W x - delta y_W - b_W, against the right-hand side
            for r in range(n):
                px[r] = _dot(p[r], x, n) + q[r]
            res2 = 0.0
            rhs2 = 0.0
            for j in range(k):
                i = rows[j]
                for c in range(n):
                    px[c] += a[i, c] * y_w[j]
                e = ax[i] - delta * y_w[j] - b_w[j]
                res2 += e * e
                rhs2 += b_w[j] * b_w[j]
            for r in range(n):
                res2 += px[r] * px[r]
                rhs2 += q[r] * q[r]
            if res2 > 1e-18 * (1.0 + rhs2):
                return -1  # ill-conditioned working set: not solved to rounding error
            x_out[:] = x
            y_out[:] = 0.0
            for j in range(k):
                y_out[rows[j]] = y_w[j]
            return corrections
        changed = False
        for j in range(k):  # drop wrongly signed inequality rows
            i = rows[j]
            if not equality[i] and side[i] * y_w[j] < -tol_dual:
                side[i] = 0
                changed = True
        for i in range(m):  # add violated rows
            if allowed[i]:
                if ax[i] > u[i] + tol_primal:
                    side[i] = 1
                    changed = True
                elif ax[i] < l[i] - tol_primal:
                    side[i] = -1
                    changed = True
        if not changed:
            return -1  # an equality row missed or the system ill-conditioned: nothing to correct
    return -1


@njit(cache=True)
def torques_from_solution(
    x: np.ndarray,
    a: np.ndarray,
    nonlinear: np.ndarray,
    mass_matrix: np.ndarray,
    m_uu_inv: np.ndarray,
    cone_face_matrix: np.ndarray,
    inv_face_fz: np.ndarray,
    left_contact: bool,
    right_contact: bool,
    rotation_left: np.ndarray,
    rotation_right: np.ndarray,
    residual_tol: float,
    tau_out: np.ndarray,
    v_dot_out: np.ndarray,
    wrench_left_w_out: np.ndarray,
    wrench_right_w_out: np.ndarray,
) -> float:
    """Torques, accelerations and world wrenches of the whole-body QP's solution ``x = [v_dot, w_l, w_r]``.

    First a stance wrench that misses its cone (rows ``U w <= 0``, every face with a negative fz
    coefficient) by the solver's tolerance gets the least extra normal force that puts it inside; a swing
    foot's wrench is exactly zero. The first nv rows of ``a`` are ``[M | -J_c^T]``, so ``g = a[:nv] x + h``
    is ``M v_dot + h - J_c^T w``: unless its floating-base rows already hold to ``residual_tol`` (the
    working-set solve's exact optimum), the base acceleration is corrected by ``M_uu^-1 g_u`` (the cached
    ``m_uu_inv``, refined by one residual step and replaced by a fresh inverse when that is not enough),
    and ``tau = g_a``, the actuated rows, with the corrected v_dot. Wrenches are returned in world axes
    (``R_sole [f; t]``), torque about the sole origin.

    Returns:
        the dynamics residual ``max |g_u|`` of the returned command [N, N m].
    """
    nv = mass_matrix.shape[0]
    n_faces = cone_face_matrix.shape[0]
    w = x[nv:].copy()  # (12,) both sole-frame wrenches
    for foot in range(2):
        o = 6 * foot
        if (left_contact if foot == 0 else right_contact):
            push = 0.0
            for f in range(n_faces):
                s = 0.0
                for c in range(6):
                    s += cone_face_matrix[f, c] * w[o + c]
                s *= inv_face_fz[f]
                if s > push:
                    push = s
            w[o + 2] += push
        else:
            w[o : o + 6] = 0.0
    v_dot_out[:] = x[:nv]
    xw = np.empty(nv + 12)
    xw[:nv] = x[:nv]
    xw[nv:] = w
    g = np.empty(nv)
    residual = 0.0
    for r in range(nv):
        s = nonlinear[r]
        for c in range(nv + 12):
            s += a[r, c] * xw[c]
        g[r] = s
        if r < 6 and abs(s) > residual:
            residual = abs(s)
    if residual > residual_tol:
        for _ in range(2):
            g_base = np.empty(6)
            for r in range(6):
                s = nonlinear[r]
                for c in range(nv + 12):
                    s += a[r, c] * xw[c]
                g_base[r] = s
            delta = np.zeros(6)
            for r in range(6):
                for c in range(6):
                    delta[r] += m_uu_inv[r, c] * g_base[c]
            step = g_base.copy()  # g_base - M_uu delta, then one refinement with the same inverse
            for r in range(6):
                for c in range(6):
                    step[r] -= mass_matrix[r, c] * delta[c]
            for r in range(6):
                for c in range(6):
                    delta[r] += m_uu_inv[r, c] * step[c]
            for r in range(6):
                xw[r] -= delta[r]
            residual = 0.0
            for r in range(6):
                s = nonlinear[r]
                for c in range(nv + 12):
                    s += a[r, c] * xw[c]
                if abs(s) > residual:
                    residual = abs(s)
            if residual <= residual_tol:
                break
            m_uu_inv[:, :] = np.linalg.inv(np.ascontiguousarray(mass_matrix[:6, :6]))
        v_dot_out[:6] = xw[:6]
        for r in range(6, nv):
            s = nonlinear[r]
            for c in range(nv + 12):
                s += a[r, c] * xw[c]
            g[r] = s
    tau_out[:] = g[6:]
    for foot in range(2):
        rot = rotation_left if foot == 0 else rotation_right
        out = wrench_left_w_out if foot == 0 else wrench_right_w_out
        o = 6 * foot
        for part in range(2):
            for i in range(3):
                s = 0.0
                for j in range(3):
                    s += rot[i, j] * w[o + 3 * part + j]
                out[3 * part + i] = s
    return residual


@njit(cache=True)
def assemble_qp(
    mass_matrix: np.ndarray,
    nonlinear: np.ndarray,
    j_left: np.ndarray,
    j_right: np.ndarray,
    stack_jacobian: np.ndarray,
    stack_target: np.ndarray,
    sqrt_w_rows: np.ndarray,
    diag_v: np.ndarray,
    q_joints: np.ndarray,
    v_joints: np.ndarray,
    q_nominal: np.ndarray,
    gains: np.ndarray,
    q_limits: np.ndarray,
    v_limits: np.ndarray,
    dyn_lower: np.ndarray,
    dyn_upper: np.ndarray,
    normal_bounds: np.ndarray,
    left_active: bool,
    right_active: bool,
    offsets: np.ndarray,
    a: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
) -> None:
    """Write one tick's numbers into the whole-body QP's dense buffers (layout: controller.wbc.problem).

    - rows ``[M | -J_l^T | -J_r^T]`` with bounds ``dyn_lower/upper - h`` (floating-base equality, torque
      limits), from M, h and the LOCAL sole Jacobians;
    - stance rows ``J v_dot = b``: the task stack's 6 rows of each sole's contact task, starting at stack
      row ``offsets[7]`` (left) and ``offsets[8]`` (right) (a swing foot's rows relaxed to
      ``(-inf, inf)``), and the normal-force bounds ``normal_bounds = [l_left, u_left, l_right, u_right]``
      [N];
    - cost ``P_vv = T'T + diag(diag_v)``, ``q_v = -T'b + lin_v`` with ``T``, ``b`` the stack's first
      ``len(sqrt_w_rows)`` rows (the cost tasks'), sqrt-weighted, and ``lin_v`` the closed-form posture
      task's linear term ``-w (kp (q_nom - q) - kd v)`` on the joints (its ``w I`` is in ``diag_v``);
    - joint acceleration bounds: velocity dampers ``q + v T + a T^2/2`` in ``q_limits`` and ``v + a T_v`` in
      ``v_limits``, clipped to ``+-max_acc``, the lower bound lowered to the upper one if a limit is
      already violated (never an empty interval).

    ``gains = [posture_kp, posture_kd, posture_weight, 2/T^2, 2/T, 1/T_v, max_acc]``; ``offsets`` = first
    column of each wrench, then the first row of: contact left, contact right, normal left, normal right,
    joints (rows of A), then the first stack row of the left and of the right contact task (all computed
    from the layout and the task list, controller.wbc.tasks.stack).
    """
    nv = mass_matrix.shape[0]
    na = nv - 6
    wl, wr = offsets[0], offsets[1]
    cl, cr, nl, nr, jr = offsets[2], offsets[3], offsets[4], offsets[5], offsets[6]
    sl, sr = offsets[7], offsets[8]
    for r in range(nv):
        for c in range(nv):
            a[r, c] = mass_matrix[r, c]
        for c in range(6):
            a[r, wl + c] = -j_left[c, r]
            a[r, wr + c] = -j_right[c, r]
        l[r] = dyn_lower[r] - nonlinear[r]
        u[r] = dyn_upper[r] - nonlinear[r]
    n_task = sqrt_w_rows.shape[0]
    for foot in range(2):
        row0 = cl if foot == 0 else cr
        active = left_active if foot == 0 else right_active
        for i in range(6):
            s = (sl if foot == 0 else sr) + i
            for c in range(nv):
                a[row0 + i, c] = stack_jacobian[s, c]
            if active:
                l[row0 + i] = stack_target[s]
                u[row0 + i] = stack_target[s]
            else:
                l[row0 + i] = -np.inf
                u[row0 + i] = np.inf
    l[nl], u[nl], l[nr], u[nr] = normal_bounds[0], normal_bounds[1], normal_bounds[2], normal_bounds[3]
    t = np.empty((n_task, nv))
    tb = np.empty(n_task)
    for r in range(n_task):
        w = sqrt_w_rows[r]
        for c in range(nv):
            t[r, c] = w * stack_jacobian[r, c]
        tb[r] = w * stack_target[r]
    ptt = np.dot(t.T, t)
    ptb = np.dot(t.T, tb)
    kp, kd, w_post = gains[0], gains[1], gains[2]
    for r in range(nv):
        for c in range(nv):
            p[r, c] = ptt[r, c]
        p[r, r] += diag_v[r]
        q[r] = -ptb[r]
    pos_gain, pos_vel_gain, vel_gain, max_acc = gains[3], gains[4], gains[5], gains[6]
    for j in range(na):
        qj, vj = q_joints[j], v_joints[j]
        q[6 + j] -= w_post * (kp * (q_nominal[j] - qj) - kd * vj)
        lo = max((q_limits[0, j] - qj) * pos_gain - vj * pos_vel_gain, (v_limits[0, j] - vj) * vel_gain)
        hi = min((q_limits[1, j] - qj) * pos_gain - vj * pos_vel_gain, (v_limits[1, j] - vj) * vel_gain)
        hi = min(hi, max_acc)
        lo = max(lo, -max_acc)
        l[jr + j] = min(lo, hi)
        u[jr + j] = hi


@njit(cache=True)
def scale_qp(
    p: np.ndarray,
    q: np.ndarray,
    a: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    p_outer: np.ndarray,
    a_outer: np.ndarray,
    fixed_diag: np.ndarray,
    dc: np.ndarray,
    e: np.ndarray,
    scaled_p: np.ndarray,
    scaled_q: np.ndarray,
    scaled_a: np.ndarray,
    scaled_l: np.ndarray,
    scaled_u: np.ndarray,
    equality: np.ndarray,
) -> None:
    """The equilibrated QP (controller.wbc.scaling): ``c D P D`` and ``E A D`` densely (the factors
    ``p_outer``, ``a_outer``, with the columns of fixed variables zeroed), the flat diagonal entries
    ``fixed_diag`` of fixed variables set to 1, ``c D q``, ``E l``, ``E u`` and the mask of equality rows
    (``l == u``). Infinite bounds stay infinite."""
    n = p.shape[0]
    m = a.shape[0]
    for r in range(n):
        for c in range(n):
            scaled_p[r, c] = p[r, c] * p_outer[r, c]
        scaled_q[r] = q[r] * dc[r]
    flat = scaled_p.reshape(-1)
    for i in range(fixed_diag.shape[0]):
        flat[fixed_diag[i]] = 1.0
    for r in range(m):
        for c in range(n):
            scaled_a[r, c] = a[r, c] * a_outer[r, c]
        scaled_l[r] = l[r] * e[r]
        scaled_u[r] = u[r] * e[r]
        equality[r] = l[r] == u[r]


@njit(cache=True)
def _rotate(r: np.ndarray, x: np.ndarray, out: np.ndarray, transpose: bool) -> None:
    """``out = R x`` or ``R^T x`` (3x3), summed in the order of Pinocchio's Eigen products (measured bit
    for bit): ``R^T x`` and the first two rows of ``R x`` left to right, the third row of ``R x`` as
    ``a0 + (a1 + a2)`` (Eigen's packet of two rows, then its unrolled scalar remainder)."""
    for i in range(3):
        if transpose:
            a0, a1, a2 = r[0, i] * x[0], r[1, i] * x[1], r[2, i] * x[2]
        else:
            a0, a1, a2 = r[i, 0] * x[0], r[i, 1] * x[1], r[i, 2] * x[2]
        out[i] = (a0 + a1) + a2 if transpose or i < 2 else a0 + (a1 + a2)


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def frame_terms(
    joint_jacobians: np.ndarray,
    columns: np.ndarray,
    frame_rotation: np.ndarray,
    frame_translation: np.ndarray,
    joint_rotation: np.ndarray,
    joint_velocity: np.ndarray,
    joint_acceleration: np.ndarray,
    placement: np.ndarray,
    local: bool,
    local_rates: bool,
    lwa: bool,
    jacobian_local_out: np.ndarray,
    jacobian_lwa_out: np.ndarray,
    rates_out: np.ndarray,
) -> None:
    """One frame's Jacobians and rates from Pinocchio's joint-level results, as Pinocchio's
    ``getFrameJacobian`` / ``getFrameVelocity`` / ``getFrameAcceleration`` /
    ``getFrameClassicalAcceleration`` compute them (the same expressions in the same order: equal bit
    for bit to those calls on the robots here; a test checks them to rounding).

    Inputs: ``joint_jacobians`` (6, nv) world-frame joint Jacobians (``data.J``); ``columns`` the dofs
    supporting the frame's parent joint (the other columns of the outputs stay as they are: zero);
    the frame's world pose (``data.oMf``: rotation, translation); the parent joint's world rotation
    (``data.oMi``), spatial velocity and acceleration at ``v_dot = 0`` in the joint frame (``data.v``,
    ``data.a``); ``placement`` (4, 3) the frame in its joint, rotation rows then translation.

    Outputs: with ``local`` the LOCAL Jacobian, with ``lwa`` the LOCAL_WORLD_ALIGNED one (both (6, nv),
    [linear; angular]); ``rates_out`` rows: with ``local_rates`` 0 the LOCAL velocity and 1 the LOCAL
    acceleration (``Jdot v``), with ``lwa`` 2 the world-aligned velocity and 3 the world-aligned classical
    acceleration.
    """
    t = np.empty(3)
    c = np.empty(3)
    o = np.empty(3)
    p = frame_translation
    for k in range(columns.shape[0]):
        col = columns[k]
        w = joint_jacobians[3:6, col]
        _cross(p, w, c)
        for i in range(3):
            t[i] = joint_jacobians[i, col] - c[i]  # linear part at the frame origin, world axes
        if lwa:
            for i in range(3):
                jacobian_lwa_out[i, col] = t[i]
                jacobian_lwa_out[3 + i, col] = w[i]
        if local:  # oMf.actInv: R^T (v - p x w), R^T w
            _rotate(frame_rotation, t, o, True)
            jacobian_local_out[0:3, col] = o
            _rotate(frame_rotation, w, o, True)
            jacobian_local_out[3:6, col] = o
    rot_p = placement[0:3]
    p_p = placement[3]
    for row, motion in ((0, joint_velocity), (1, joint_acceleration)):
        lin = motion[0:3]
        ang = motion[3:6]
        out = rates_out[row]
        if local_rates:  # placement.actInv(motion)
            _cross(p_p, ang, c)
            for i in range(3):
                t[i] = lin[i] - c[i]
            _rotate(rot_p, t, o, True)
            out[0:3] = o
            _rotate(rot_p, ang, o, True)
            out[3:6] = o
        if lwa:  # (R_joint (lin + ang x p_p), R_joint ang)
            out = rates_out[row + 2]
            _cross(ang, p_p, c)
            for i in range(3):
                t[i] = lin[i] + c[i]
            _rotate(joint_rotation, t, o, False)
            out[0:3] = o
            _rotate(joint_rotation, ang, o, False)
            out[3:6] = o
    if lwa:  # classical acceleration: + omega x v, world-aligned
        acc = rates_out[3]
        vel = rates_out[2]
        _cross(vel[3:6], vel[0:3], c)
        for i in range(3):
            acc[i] += c[i]


@njit(cache=True)
def stack_targets(parts: np.ndarray, gains: np.ndarray, target_out: np.ndarray) -> None:
    """``b = ((g0 p0 + g1 p1) + g2 p2) + g3 p3`` per row (column) of the (4, n) ``parts`` and ``gains``:
    the task stack's ``a_ff + kp e + kd e_dot - Jdot v`` with parts ``[e, e_dot, Jdot v, a_ff]`` and gains
    ``[kp, kd, -1, 1]``, summed in the order of numpy's ``(parts * gains).sum(axis=0)``."""
    for i in range(target_out.shape[0]):
        target_out[i] = (
            (parts[0, i] * gains[0, i] + parts[1, i] * gains[1, i]) + parts[2, i] * gains[2, i]
        ) + parts[3, i] * gains[3, i]


@njit(cache=True)
def check_state(q: np.ndarray, v: np.ndarray, quat_tol: float) -> int:
    """0 when ``q`` and ``v`` are finite (their sums of squares too: no overflow) and ``q[3:7]``'s squared
    norm is within ``quat_tol`` of 1; else 1 (q), 2 (v) or 3 (the quaternion)."""
    s = 0.0
    for x in q:
        s += x * x
    if not np.isfinite(s):
        return 1
    s = 0.0
    for x in v:
        s += x * x
    if not np.isfinite(s):
        return 2
    s = q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]
    if abs(s - 1.0) > quat_tol:
        return 3
    return 0


def warm_up() -> None:
    """Compile (first run) or load from the on-disk cache (later runs, ~0.2 s) every kernel, so that no
    control tick pays for it. numba specialises on the arguments' types (dtype, dimensions, memory
    layout), not on their sizes: the sizes here are arbitrary small ones, only the layouts are the tick's."""
    nv, n_cost, m_extra = 8, 5, 3
    n = nv + 12
    na = nv - 6
    m = nv + 14 + na + m_extra
    z = np.zeros
    p = np.eye(n)
    a = z((m, n))
    a[0, 0] = 1.0
    bounds = z(m)
    flags = z(m, dtype=np.bool_)
    flags[0] = True
    working_set_kkt_solve(p, z(n), a, bounds, bounds, flags, flags, z(m, dtype=np.int8),
                          1e-7, 1e-7, 1, 1e-10, nv, np.empty(n), np.empty(m))
    eye3 = np.asfortranarray(np.eye(3))  # the layouts Pinocchio hands over: M and rotations column-major
    eye_nv = np.asfortranarray(np.eye(nv))
    torques_from_solution(z(n), z((nv, n)), z(nv), eye_nv, np.eye(6), -np.ones((2, 6)), np.ones(2), True,
                          False, eye3, eye3, 1.0, np.empty(na), np.empty(nv), np.empty(6), np.empty(6))
    limits = np.vstack((-np.ones(na), np.ones(na)))
    offsets = np.array([nv, nv + 6, nv, nv + 6, nv + 12, nv + 13, nv + 14, n_cost, n_cost + 6])
    assemble_qp(eye_nv, z(nv), z((6, nv)), z((6, nv)), z((n_cost + 12, nv)), z(n_cost + 12), np.ones(n_cost),
                np.ones(nv), z(na), z(na), z(na), np.ones(7), limits, limits, z(nv), z(nv), z(4), True, False,
                offsets, z((m, n)), z(m), z(m), z((n, n)), z(n))
    check_state(np.ones(n), z(nv), 2e-3)
    jac, rot = np.asfortranarray(z((6, nv))), np.asfortranarray(eye3)  # Pinocchio's layouts: column-major
    frame_terms(jac, np.arange(nv), rot, z(3), rot, z(6), z(6), z((4, 3)), True, True, True, z((6, nv)),
                z((6, nv)), z((4, 6)))
    stack_targets(z((4, n_cost)), z((4, n_cost)), z(n_cost))
    scale_qp(z((n, n)), z(n), z((m, n)), z(m), z(m), np.ones((n, n)), np.ones((m, n)),
             np.array([0], dtype=np.int64), np.ones(n), np.ones(m), z((n, n)), z(n), z((m, n)), z(m), z(m),
             z(m, dtype=np.bool_))
