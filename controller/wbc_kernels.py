"""Compiled (numba) loops of the whole-body QP tick: the working-set KKT solve and the torque recovery.

Each function is the single implementation of its step (the Python classes in controller.wbc_active_set
and controller.wbc call them); they loop over rows instead of chaining a dozen small numpy calls, which at
nv = 38 cost more in call overhead than in arithmetic. Compiled on first use and cached on disk
(``cache=True``). Arguments are float64 / bool / int8 arrays, C-contiguous.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["torques_from_solution", "warm_up", "working_set_kkt_solve"]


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
    x_out: np.ndarray,
    y_out: np.ndarray,
) -> int:
    """Solve ``min 1/2 x'Px + q'x s.t. l <= Ax <= u`` on the working set ``side`` and certify it by KKT.

    ``side`` (m,) int8: +1 a row at its upper bound, -1 at its lower one, 0 inactive; equality rows are
    forced to +1 and rows not ``allowed`` to 0. Per attempt the equality-constrained QP on the working set
    W is solved from its KKT system ``[[P, A_W'], [A_W, -delta I]] [x; y_W] = [-q; b_W]`` (LU), then
    checked: every row within its bounds (``tol_primal``), every inequality multiplier of the sign of its
    side (OSQP's convention, ``tol_dual``), the linear system solved to rounding error. A failed check
    drops wrongly signed rows and adds violated ones, up to ``max_corrections`` times. ``side`` keeps the
    final working set.

    Returns:
        the number of corrections made (>= 0) with ``x_out`` (n,), ``y_out`` (m,) written, when
        certified; -1 when not (a system not solved to rounding error, nothing to correct, or too many
        corrections); -2 when the KKT matrix is singular.
    """
    n = p.shape[0]
    m = a.shape[0]
    for i in range(m):
        if equality[i]:
            side[i] = 1
        if not allowed[i]:
            side[i] = 0
    rows = np.empty(m, dtype=np.int64)
    ax = np.empty(m)
    for corrections in range(max_corrections + 1):
        k = 0
        for i in range(m):
            if side[i] != 0:
                rows[k] = i
                k += 1
        size = n + k
        kkt = np.zeros((size, size))
        rhs = np.empty(size)
        for r in range(n):
            for c in range(n):
                kkt[r, c] = p[r, c]
            rhs[r] = -q[r]
        for j in range(k):
            i = rows[j]
            for c in range(n):
                v = a[i, c]
                kkt[n + j, c] = v
                kkt[c, n + j] = v
            kkt[n + j, n + j] = -delta
            rhs[n + j] = u[i] if side[i] > 0 else l[i]
        try:
            sol = np.linalg.solve(kkt, rhs)
        except Exception:  # numba: the LinAlgError of a singular matrix
            return -2
        primal_ok = True
        for i in range(m):
            s = 0.0
            for c in range(n):
                s += a[i, c] * sol[c]
            ax[i] = s
            if s - u[i] > tol_primal or l[i] - s > tol_primal:
                primal_ok = False
        dual_ok = True
        for j in range(k):
            i = rows[j]
            if not equality[i] and side[i] * sol[n + j] < -tol_dual:
                dual_ok = False
        if primal_ok and dual_ok:
            res2 = 0.0
            rhs2 = 0.0
            for r in range(size):
                s = -rhs[r]
                for c in range(size):
                    s += kkt[r, c] * sol[c]
                res2 += s * s
                rhs2 += rhs[r] * rhs[r]
            if res2 > 1e-18 * (1.0 + rhs2):
                return -1  # ill-conditioned working set: not solved to rounding error
            for c in range(n):
                x_out[c] = sol[c]
            y_out[:] = 0.0
            for j in range(k):
                y_out[rows[j]] = sol[n + j]
            return corrections
        changed = False
        for j in range(k):  # drop wrongly signed inequality rows
            i = rows[j]
            if not equality[i] and side[i] * sol[n + j] < -tol_dual:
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


def warm_up() -> None:
    """Compile (first run) or load from the on-disk cache (later runs, ~0.2 s) every kernel, so that no
    control tick pays for it."""
    n, m, nv = 50, 4, 38
    p = np.eye(n)
    a = np.zeros((m, n))
    a[0, 0] = 1.0
    bounds = np.zeros(m)
    flags = np.zeros(m, dtype=np.bool_)
    flags[0] = True
    working_set_kkt_solve(p, np.zeros(n), a, bounds, bounds, flags, flags, np.zeros(m, dtype=np.int8),
                          1e-7, 1e-7, 1, 1e-10, np.empty(n), np.empty(m))
    eye3 = np.asfortranarray(np.eye(3))  # the layouts Pinocchio hands over: M and rotations column-major
    cone = -np.ones((2, 6))
    torques_from_solution(np.zeros(nv + 12), np.zeros((nv, nv + 12)), np.zeros(nv),
                          np.asfortranarray(np.eye(nv)), np.eye(6),
                          cone, np.ones(2), True, False, eye3, eye3, 1.0, np.empty(nv - 6), np.empty(nv),
                          np.empty(6), np.empty(6))
