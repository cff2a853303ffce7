"""Compiled per-sample kernels of the plan's references: eq. (5) planar CoM jet, eq. (3)/(8) height jet,
eq. (7) swing-foot jet.

Each kernel loops once over the samples and writes into preallocated C-contiguous float64 outputs; one
Python call replaces the 10-30 numpy calls of an expression chain. Errors are not raised here (awkward in
numba): the kernels return the extreme value that the caller checks, raising our GeometryError.

Layouts (the caller packs them once per plan):

- ``com_prm`` (COM_PRM_SIZE + 2 K,): the planar CoM trajectory, see the ``P_*`` indices and
  :meth:`reference.com_trajectory.ComTrajectory.kernel_params`; after the COM_PRM_SIZE header, the K
  progress knots' speeds [m/s] and then their arc lengths [m].
- ``phase`` (P, 15) per contact phase: t_a, duration, blend (0/1), foot x (left, right), foot y (2), legs
  (2), eq. (8) pitch (2), w_a (2), w_b - w_a (2); ``bounds`` (P + 1,) phase starts and the end [s].
- ``seg`` (S, 16) per foot segment: t_lo, duration, swing (0/1), eq7 (0/1), from x, y, yaw, delta x, y,
  yaw, g_lo, 1 / (g_td - g_lo), stance x, y, cos, sin of the stance yaw; ``track_bounds`` (S_k + 1,) of
  one foot's segments, its rows at ``seg[offset:]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["COM_PRM_SIZE", "com_planar_jet", "foot_jet", "height_jet", "offset_jet", "progress_jet"]

# com_prm indices
P_KNOT0, P_KNOT_DT, P_N_KNOTS = 0, 1, 2  # first progress knot [s], knot spacing [s], K
P_FIRST_APEX, P_LAST_APEX, P_END, P_APEX, P_OMEGA = 4, 5, 6, 7, 8
P_OX, P_OY, P_C0, P_S0, P_YAW0, P_CURV, P_LAT = 9, 10, 11, 12, 13, 14, 15
P_HAS_OFFSET, P_OFF_X, P_OFF_Y, P_OFF_DUR = 16, 17, 18, 19
P_Y_START, P_Y_END = 20, 26  # 6 quintic coefficients each
P_LEAN_AMP, P_LEAN_T0, P_LEAN_DUR = 32, 33, 34  # the start's forward lean: bump height [m], start, length [s]
COM_PRM_SIZE = 35

_JIT = {"cache": True, "error_model": "numpy"}  # numpy semantics: no ZeroDivisionError checks in the loops


@njit(inline="always", **_JIT)
def _smoothstep5(tau: float) -> tuple[float, float, float]:
    """S(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, dS/dtau, d2S/dtau2 (tau not clamped)."""
    t2 = tau * tau
    u = 1.0 - tau
    tu = tau * u
    return t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2), 30.0 * tu * tu, 60.0 * tu * (u - tau)


@njit(inline="always", **_JIT)
def _quintic(c: np.ndarray, i0: int, t: float) -> tuple[float, float, float]:
    """Position, velocity, acceleration of sum_k c[i0 + k] t^k (Horner)."""
    c0, c1, c2, c3, c4, c5 = c[i0], c[i0 + 1], c[i0 + 2], c[i0 + 3], c[i0 + 4], c[i0 + 5]
    p = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))))
    v = c1 + t * (2.0 * c2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)))
    a = 2.0 * c2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5))
    return p, v, a


@njit(inline="always", **_JIT)
def _bump3(tau: float) -> tuple[float, float, float]:
    """B(tau) = 64 tau^3 (1 - tau)^3 (B(1/2) = 1) and its first two derivatives, 0 outside (0, 1): a bump
    whose value, slope and curvature vanish at both ends (C2 when added to a C2 curve)."""
    if tau <= 0.0 or tau >= 1.0:
        return 0.0, 0.0, 0.0
    u = 1.0 - tau
    tu = tau * u
    w = 1.0 - 2.0 * tau
    return 64.0 * tu * tu * tu, 192.0 * tu * tu * w, 384.0 * tu * (w * w - tu)


@njit(inline="always", **_JIT)
def _knot_progress_at(t: float, prm: np.ndarray) -> tuple[float, float, float]:
    """The knots' part of :func:`_progress_at` (without the start's lean)."""
    t0, dt = prm[P_KNOT0], prm[P_KNOT_DT]
    n_knots = int(prm[P_N_KNOTS])
    u = (t - t0) / dt
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= n_knots - 1:
        return prm[COM_PRM_SIZE + 2 * n_knots - 1], 0.0, 0.0
    i = min(int(u), n_knots - 2)
    tau = u - i
    v0 = prm[COM_PRM_SIZE + i]
    dv = prm[COM_PRM_SIZE + i + 1] - v0
    sm, dsm, _ = _smoothstep5(tau)
    t2 = tau * tau
    s = prm[COM_PRM_SIZE + n_knots + i] + dt * (v0 * tau + dv * (t2 * t2 * (2.5 - 3.0 * tau + t2)))
    return s, v0 + dv * sm, dv * dsm / dt


@njit(inline="always", **_JIT)
def _progress_at(t: float, prm: np.ndarray) -> tuple[float, float, float]:
    """Arc length s(t) [m], speed [m/s] and acceleration [m/s^2] along the path at t relative to t0 [s].

    Knots t_k = t_0 + k T (k = 0..K-1) with speeds v_k and arc lengths s_k; between two knots the speed is a
    quintic smoothstep from v_k to v_k+1: s = s_k + T (v_k tau + (v_k+1 - v_k) I(tau)), I(tau) = 2.5 tau^4 -
    3 tau^5 + tau^6 the integral of S, so s_k+1 = s_k + T (v_k + v_k+1) / 2 and the acceleration is 0 at every
    knot (C2). At rest (s = 0) before the first knot and (s = s_K-1) after the last one. Plus the start's
    forward lean, when its height A is not 0: A B((t - t_a) / D) (:func:`_bump3`) over [t_a, t_a + D], which
    ends at the second knot, so the knots' arc lengths and speeds are unchanged.
    """
    s, ds, dds = _knot_progress_at(t, prm)
    amp = prm[P_LEAN_AMP]
    if amp != 0.0:
        dur = prm[P_LEAN_DUR]
        b, db, ddb = _bump3((t - prm[P_LEAN_T0]) / dur)
        s += amp * b
        ds += amp * db / dur
        dds += amp * ddb / (dur * dur)
    return s, ds, dds


@njit(**_JIT)
def planar_com_at(t: float, prm: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Planar CoM (x, y, vx, vy, ax, ay) in TS at one time t in [0, end] relative to t0 [s].

    Progress s(t) along the path: :func:`_progress_at`. Lateral y: eq. (5) y = A_y cos(omega (t - t_apex))
    between the first and last apexes, quintics before and after. Then c = B(s) + (l + y) N with
    l = lateral_per_m s and, on a curve,
    c_dot = [(1 - k l) s_dot - k y s_dot] T + [lam s_dot + y_dot] N and
    c_ddot = [-2 k lam s_dot^2 + (1 - k l) s_ddot - k (2 y_dot s_dot + y s_ddot)] T
             + [k (1 - k l) s_dot^2 + lam s_ddot + y_ddot - k^2 y s_dot^2] N (dT/ds = k N, dN/ds = -k T);
    finally the initial offset blended out by a smoothstep.
    """
    s, ds, dds = _progress_at(t, prm)
    if t < prm[P_FIRST_APEX]:
        y, dy, ddy = _quintic(prm, P_Y_START, max(t, 0.0))
    elif t > prm[P_LAST_APEX]:
        y, dy, ddy = _quintic(prm, P_Y_END, min(t, prm[P_END]) - prm[P_LAST_APEX])
    else:  # eq. (5)
        w = prm[P_OMEGA]
        ph = w * (t - prm[P_FIRST_APEX])
        y = prm[P_APEX] * math.cos(ph)
        dy = -w * prm[P_APEX] * math.sin(ph)
        ddy = -(w * w) * y
    k, lam = prm[P_CURV], prm[P_LAT]
    ox, oy, c0, s0 = prm[P_OX], prm[P_OY], prm[P_C0], prm[P_S0]
    off_n = lam * s + y
    vel_n = lam * ds + dy
    if k == 0.0:
        acc_n = lam * dds + ddy
        x = ox + c0 * s - s0 * off_n
        yy = oy + s0 * s + c0 * off_n
        vx, vy = c0 * ds - s0 * vel_n, s0 * ds + c0 * vel_n
        ax, ay = c0 * dds - s0 * acc_n, s0 * dds + c0 * acc_n
    else:
        psi = prm[P_YAW0] + k * s
        c, sn = math.cos(psi), math.sin(psi)
        along = math.sin(k * s) / k
        half = math.sin(0.5 * k * s)
        across = 2.0 * half * half / k  # (1 - cos(k s)) / k without its cancellation at small k s
        one_kl = 1.0 - k * lam * s
        ds2 = ds * ds
        vel_t = (one_kl - k * y) * ds
        acc_t = -2.0 * k * lam * ds2 + one_kl * dds - k * (2.0 * dy * ds + y * dds)
        acc_n = k * one_kl * ds2 + lam * dds + ddy - k * k * y * ds2
        x = ox + c0 * along - s0 * across - sn * off_n
        yy = oy + s0 * along + c0 * across + c * off_n
        vx, vy = c * vel_t - sn * vel_n, sn * vel_t + c * vel_n
        ax, ay = c * acc_t - sn * acc_n, sn * acc_t + c * acc_n
    od = prm[P_OFF_DUR]
    if prm[P_HAS_OFFSET] != 0.0 and t < od:
        w0, dw, ddw = _smoothstep5(max(t / od, 0.0))
        fx, fy = prm[P_OFF_X], prm[P_OFF_Y]
        x += (1.0 - w0) * fx
        yy += (1.0 - w0) * fy
        vx -= (dw / od) * fx
        vy -= (dw / od) * fy
        ax -= (ddw / (od * od)) * fx
        ay -= (ddw / (od * od)) * fy
    return x, yy, vx, vy, ax, ay


@njit(**_JIT)
def com_planar_jet(t: np.ndarray, prm: np.ndarray, out: np.ndarray) -> None:
    """Eq. (5) planar CoM jet (:func:`planar_com_at`) at times t (N,) in [0, end] [s] into out (3, 2, N):
    [position, velocity, acceleration] x [x, y] [m, m/s, m/s^2]."""
    for i in range(t.shape[0]):
        x, y, vx, vy, ax, ay = planar_com_at(t[i], prm)
        out[0, 0, i], out[0, 1, i] = x, y
        out[1, 0, i], out[1, 1, i] = vx, vy
        out[2, 0, i], out[2, 1, i] = ax, ay


@njit(**_JIT)
def progress_jet(t: np.ndarray, prm: np.ndarray, out: np.ndarray) -> None:
    """Path progress (:func:`_progress_at`) at times t (N,) [s] into out (3, N): arc length [m], speed
    [m/s], acceleration [m/s^2]."""
    for i in range(t.shape[0]):
        out[0, i], out[1, i], out[2, i] = _progress_at(t[i], prm)


@njit(inline="always", **_JIT)
def _bisect_right(a: np.ndarray, x: float) -> int:
    """Index of the first element of the sorted a greater than x (Python's bisect.bisect_right)."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(**_JIT)
def offset_jet(t: np.ndarray, knots: np.ndarray, coeffs: np.ndarray, out: np.ndarray) -> None:
    """A re-plan's piecewise-quintic CoM offset (:class:`reference.com_offset.ComOffset`) at relative times
    t (N,) [s] into out (3, 2, N) [offset, velocity, acceleration] x [x, y]: piece boundaries ``knots``
    (M + 1,), ``coeffs`` (M * 2 * 6,) the (M, 2, 6) coefficients flat; zero before the first knot, the
    end value at rest after the last (the time clipped into its piece, as ``np.clip`` does)."""
    m = knots.shape[0] - 1
    for i in range(t.shape[0]):
        k = _bisect_right(knots, t[i]) - 1
        piece = min(max(k, 0), m - 1)
        h = t[i] - knots[piece]
        if h < 0.0:
            h = 0.0
        d = knots[piece + 1] - knots[piece]
        if h > d:
            h = d
        for axis in range(2):
            if k < 0:
                p, v, a = 0.0, 0.0, 0.0
            else:
                p, v, a = _quintic(coeffs, (2 * piece + axis) * 6, h)
                if k >= m:
                    v, a = 0.0, 0.0
            out[0, axis, i], out[1, axis, i], out[2, axis, i] = p, v, a


@njit(**_JIT)
def height_jet(
    tr: np.ndarray, xy: np.ndarray, bounds: np.ndarray, phase: np.ndarray, d_h: float, z_off: float,
    z_off_dur: float, jet: np.ndarray, beta: np.ndarray, dbeta: np.ndarray, phase_index: np.ndarray,
) -> tuple[float, float, float]:
    """CoM jet (3, N, 3) from the planar jet xy (3, 2, N) and the eq. (3)/(8) height, at relative times tr.

    Per time: its phase (bisect of bounds, the last phase for later times) into phase_index, then eq. (3)
    h = sqrt(l^2 - r^2) of each pendulum with a weight (foot at r from the CoM), with
    h' = (l l' - r.c')/h and h'' = (l'^2 + l l'' - |c'|^2 - r.c'' - h'^2)/h; the leg l = l0 + 2 d_h
    sin(theta/2), theta = theta_hs (1 - S(tau)), extended by eq. (8) where the phase has a pitch. In
    double support z = (w_a + beta (w_b - w_a)) . h with beta = blend S(tau) (its rates into beta, dbeta);
    the initial z offset z_off is blended out by a smoothstep over z_off_dur [s].
    Returns the least l^2 - r^2, the greatest r^2 and the least l of the pendula (legs too short if the
    first is not > 0; then those heights are nan).
    """
    last = phase.shape[0] - 1
    min_h2, max_r2, min_leg = np.inf, 0.0, np.inf
    for i in range(tr.shape[0]):
        t = tr[i]
        p = min(_bisect_right(bounds, t) - 1, last)
        phase_index[i] = p
        blend = phase[p, 2]
        s = ds = dds = 0.0
        if blend != 0.0 or phase[p, 9] != 0.0 or phase[p, 10] != 0.0:
            dur = phase[p, 1]
            s, ds, dds = _smoothstep5((t - phase[p, 0]) / dur)
            ds /= dur
            dds /= dur * dur
        b, db, ddb = s * blend, ds * blend, dds * blend
        beta[i], dbeta[i] = b, db
        x, y, vx, vy, ax, ay = xy[0, 0, i], xy[0, 1, i], xy[1, 0, i], xy[1, 1, i], xy[2, 0, i], xy[2, 1, i]
        neg_vv = -(vx * vx) - vy * vy
        z = dz = ddz = 0.0
        for k in range(2):
            w_a, dw = phase[p, 11 + k], phase[p, 13 + k]
            if w_a == 0.0 and dw == 0.0:
                continue
            rx, ry = x - phase[p, 3 + k], y - phase[p, 5 + k]
            r2 = rx * rx + ry * ry
            leg, dleg, ddleg = phase[p, 7 + k], 0.0, 0.0
            pitch = phase[p, 9 + k]
            if pitch != 0.0:  # eq. (8)
                theta, dtheta, ddtheta = pitch * (1.0 - s), -pitch * ds, -pitch * dds
                sin_h, cos_h = math.sin(0.5 * theta), math.cos(0.5 * theta)
                leg = leg + 2.0 * d_h * sin_h
                dleg = d_h * cos_h * dtheta
                ddleg = d_h * (cos_h * ddtheta - 0.5 * sin_h * dtheta * dtheta)
            h2 = leg * leg - r2
            min_h2, max_r2, min_leg = min(min_h2, h2), max(max_r2, r2), min(min_leg, leg)
            if not h2 > 0.0:
                z = dz = ddz = np.nan
                break
            h = math.sqrt(h2)
            dh = (leg * dleg - rx * vx - ry * vy) / h
            ddh = (dleg * dleg + leg * ddleg + neg_vv - rx * ax - ry * ay - dh * dh) / h
            wk = w_a + b * dw
            z += wk * h
            dz += wk * dh + db * dw * h
            ddz += wk * ddh + ddb * dw * h + 2.0 * db * dw * dh
        if z_off != 0.0 and t < z_off_dur:
            w0, dw0, ddw0 = _smoothstep5(max(t / z_off_dur, 0.0))
            z += (1.0 - w0) * z_off
            dz -= dw0 / z_off_dur * z_off
            ddz -= ddw0 / (z_off_dur * z_off_dur) * z_off
        for d in range(3):
            jet[d, i, 0], jet[d, i, 1] = xy[d, 0, i], xy[d, 1, i]
        jet[0, i, 2], jet[1, i, 2], jet[2, i, 2] = z, dz, ddz
    return min_h2, max_r2, min_leg


@njit(**_JIT)
def foot_jet(
    tr: np.ndarray, track_bounds: np.ndarray, offset: int, seg: np.ndarray, swing_height_m: float,
    step_width_m: float, singular_m: float, com_prm: np.ndarray, pos: np.ndarray, yaw: np.ndarray,
) -> float:
    """One foot's sole jet (3, N, 3) [position, velocity, acceleration] x time x [x, y, z] and yaw jet (3, N)
    at relative times tr [s], from its segments ``seg[offset + j]`` tiling track_bounds.

    Stationary segment: its pose. Swing (tau = (t - t_lo)/T, S the minimum-jerk smoothstep): yaw = yaw_lo +
    S delta yaw; z = 64 h tau^3 (1 - tau)^3 (clearance); xy = from + q (to - from) with the progress q = S,
    or for an eq. (7) segment q = (g - g_lo)/(g_td - g_lo), g = d_SW X / |Y| of the CoM jet (X, Y) in the
    stance foot frame at the warped time t_w = t_lo + S T (clamped to the CoM motion), with
    g' = d_SW (X' - X Y'/Y)/Y, g'' = d_SW (X'' - 2 Y' g'/d_SW - X Y''/Y)/Y and the chain rule
    dt_w/dt = S'(tau), d2t_w/dt2 = S''(tau)/T.
    Returns the least |Y| of the eq. (7) rows (inf if none): eq. (7) is singular below singular_m, where
    the row is nan.
    """
    last = track_bounds.shape[0] - 2
    end_s = com_prm[P_END]
    kz = 64.0 * swing_height_m
    min_y = np.inf
    for i in range(tr.shape[0]):
        t = tr[i]
        j = offset + min(_bisect_right(track_bounds, t), last + 1) - 1
        if seg[j, 2] == 0.0:  # stationary
            for d in range(3):
                pos[d, i, 0] = pos[d, i, 1] = pos[d, i, 2] = 0.0
            pos[0, i, 0], pos[0, i, 1] = seg[j, 4], seg[j, 5]
            yaw[0, i], yaw[1, i], yaw[2, i] = seg[j, 6], 0.0, 0.0
            continue
        dur = seg[j, 1]
        tau = (t - seg[j, 0]) / dur
        s, ds_tau, dds_tau = _smoothstep5(tau)
        q, dq, ddq = s, ds_tau / dur, dds_tau / (dur * dur)
        yaw[0, i], yaw[1, i], yaw[2, i] = seg[j, 6] + seg[j, 9] * q, seg[j, 9] * dq, seg[j, 9] * ddq
        u = 1.0 - tau
        tu = tau * u
        pos[0, i, 2] = kz * tu * tu * tu
        pos[1, i, 2] = 3.0 * kz * tu * tu * (u - tau) / dur
        pos[2, i, 2] = 6.0 * kz * tu * (u * u - 3.0 * tu + tau * tau) / (dur * dur)
        if seg[j, 3] != 0.0:  # eq. (7) in the stance frame: (X, Y) = R (c - stance)
            cx, cy, cvx, cvy, cax, cay = planar_com_at(min(seg[j, 0] + dur * s, end_s), com_prm)
            c, sn = seg[j, 14], seg[j, 15]
            rx, ry = cx - seg[j, 12], cy - seg[j, 13]
            x_loc, y_rel = c * rx + sn * ry, -sn * rx + c * ry
            dx, dyr = c * cvx + sn * cvy, -sn * cvx + c * cvy
            ddx, ddyr = c * cax + sn * cay, -sn * cax + c * cay
            y_abs = abs(y_rel)
            min_y = min(min_y, y_abs)
            if not y_abs >= singular_m:
                q = dq = ddq = np.nan
            else:
                sign = 1.0 if y_rel > 0.0 else -1.0
                dy, ddy = sign * dyr, sign * ddyr
                d = step_width_m
                inv_y = 1.0 / y_abs
                g = d * x_loc * inv_y
                dg_y = (dx - x_loc * dy * inv_y) * inv_y
                ddg = d * (ddx - 2.0 * dy * dg_y - x_loc * ddy * inv_y) * inv_y
                dg = d * dg_y
                w2 = dds_tau / dur
                inv_span = seg[j, 11]
                q = (g - seg[j, 10]) * inv_span
                dq = dg * ds_tau * inv_span
                ddq = (ddg * ds_tau * ds_tau + dg * w2) * inv_span
        for k in range(2):
            delta = seg[j, 7 + k]
            pos[0, i, k] = seg[j, 4 + k] + q * delta
            pos[1, i, k] = dq * delta
            pos[2, i, k] = ddq * delta
    return min_y
