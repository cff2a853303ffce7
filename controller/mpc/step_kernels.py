"""Compiled (numba) loops of the footstep variables' per-solve work: the layout
(``controller.mpc.footsteps.fill_knot_layout``), the packing's expansion point (held ZMPs, XCoM), eq. 9
relaxation, feasibility search and expansion, the exact eq. 9 rows and the linearisation check of the report
(``controller.mpc.step_numbers``).

One pass over the K+1 knots instead of some fifty small numpy calls (which cost more in call overhead
than in arithmetic at K = 16). The single numeric implementation of each; cached on disk (``cache=True``).
Arguments are float64 / int64 arrays, C-contiguous.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["INACTIVE_ROW_M", "adapted_supports_into", "bos_linearisation_error", "bos_rows_into",
           "capture_scope_into", "clip_into_limits", "edge_linearisations_into", "edge_rows_into",
           "expansion_into", "fade_clip_into", "fade_rows_into", "feasibility_into", "footstep_table",
           "held_zmps_into", "knot_rows", "layout_into", "least_violations_into", "liftoff_off_into",
           "midpoint_regions_into",
           "nominal_polygons_into", "relaxation_into", "xcom_innovation", "xcom_into"]

#: Offset of a never-active reach row (slots without a free footstep) [m].
INACTIVE_ROW_M = 1.0e3


@njit(cache=True)
def footstep_table(feet_xy_w: np.ndarray, feet_yaw_rad: np.ndarray, xy_w: np.ndarray, yaw_rad: np.ndarray,
                   side: np.ndarray, t_touchdown: np.ndarray, frozen: np.ndarray, target_xy_w: np.ndarray,
                   t0_s: float,
                   min_time_to_touchdown_s: float, limits: np.ndarray, xy: np.ndarray, yaw: np.ndarray,
                   offset: np.ndarray, slot: np.ndarray, side_of: np.ndarray, latest: np.ndarray,
                   free: np.ndarray, f_nominal: np.ndarray, f_target: np.ndarray, limit_a: np.ndarray,
                   limit_b: np.ndarray, limit_fixed: np.ndarray, limit_w: np.ndarray) -> int:
    """The placement table of :func:`knot_rows` and the slots' reach rows; returns the number m of
    variables (``free[:m]``: their footstep indices; the next ones landing later than the freeze time and
    not ``frozen``). Every output is overwritten (slots without a variable: zero weights and positions,
    axis-aligned rows at :data:`INACTIVE_ROW_M`); ``limits`` = (max_forward, max_backward, max_width,
    min_width, clearance, sole_length, sole_width) [m] (``reference.StepLimits``)."""
    n, n_f = xy_w.shape[0], free.size
    f_nominal[:], f_target[:], limit_fixed[:], limit_w[:] = 0.0, 0.0, 0.0, 0.0
    limit_b[:] = INACTIVE_ROW_M
    for s in range(n_f):  # the reach rows' normals before they are turned into the base foot's frame
        limit_a[s, 0, 0], limit_a[s, 0, 1], limit_a[s, 1, 0], limit_a[s, 1, 1] = 1.0, 0.0, -1.0, 0.0
        limit_a[s, 2, 0], limit_a[s, 2, 1], limit_a[s, 3, 0], limit_a[s, 3, 1] = 0.0, 1.0, 0.0, -1.0
    for i in range(2):
        xy[i, 0], xy[i, 1], yaw[i], side_of[i] = feet_xy_w[i, 0], feet_xy_w[i, 1], feet_yaw_rad[i], i
    m = 0
    for j in range(n):
        xy[2 + j, 0], xy[2 + j, 1], yaw[2 + j], side_of[2 + j] = xy_w[j, 0], xy_w[j, 1], yaw_rad[j], side[j]
        if m < n_f and not frozen[j] and t_touchdown[j] - t0_s > min_time_to_touchdown_s:
            free[m] = j
            m += 1
    for r in range(n + 2):
        slot[r] = -1
        offset[r, 0], offset[r, 1] = xy[r, 0], xy[r, 1]
    for s in range(m):  # the variables; the footsteps after the last one move rigidly with it
        slot[2 + free[s]] = s
        offset[2 + free[s], 0], offset[2 + free[s], 1] = 0.0, 0.0
    if m:
        last = 2 + free[m - 1]
        for r in range(last + 1, n + 2):
            slot[r] = m - 1
            offset[r, 0], offset[r, 1] = xy[r, 0] - xy[last, 0], xy[r, 1] - xy[last, 1]
    latest[0, 0], latest[0, 1] = 0, 1
    for j in range(n):
        latest[j + 1, 0], latest[j + 1, 1] = latest[j, 0], latest[j, 1]
        latest[j + 1, side_of[2 + j]] = 2 + j
    for s in range(m):
        j = free[s]
        f_nominal[s, 0], f_nominal[s, 1] = xy_w[j, 0], xy_w[j, 1]
        f_target[s, 0], f_target[s, 1] = target_xy_w[j, 0], target_xy_w[j, 1]
        base = latest[j, 1 - side_of[2 + j]]
        _reach_rows(xy, yaw, side_of, 2 + j, base, limits, limit_a[s], limit_b[s])
        if slot[base] >= 0:
            limit_w[s, slot[base]] = 1.0
        else:
            limit_fixed[s, 0], limit_fixed[s, 1] = xy[base, 0], xy[base, 1]
    return m


@njit(cache=True)
def _reach_rows(xy: np.ndarray, yaw: np.ndarray, side_of: np.ndarray, row: int, base: int, limits: np.ndarray,
                a_out: np.ndarray, b_out: np.ndarray) -> None:
    """The 4 reach rows a_out (4, 2), b_out (4,) of the table's footstep ``row`` placed from the foot
    ``base`` (``reference.StepLimits`` with the yaw fixed: a_out (p_row - p_base) <= b_out; ``limits`` as in
    :func:`footstep_table`), from their planned placement (which chooses the separating axis)."""
    hl, hw = 0.5 * limits[5], 0.5 * limits[6]
    c, sn = math.cos(yaw[base]), math.sin(yaw[base])
    toward = 1.0 if side_of[row] == 0 else -1.0  # the swing side of the base foot
    rows = ((c, sn), (-c, -sn), (-toward * sn, toward * c), (toward * sn, -toward * c))
    for r in range(4):
        a_out[r, 0], a_out[r, 1] = rows[r]
    dyaw = yaw[row] - yaw[base]
    cd, sd = abs(math.cos(dyaw)), abs(math.sin(dyaw))
    apart_y = hw + hl * sd + hw * cd + limits[4]  # StepLimits.min_lateral_m's overlap term
    apart_x = hl + hl * cd + hw * sd + limits[4]
    b_out[0], b_out[1], b_out[2] = limits[0], limits[1], limits[2]
    # the planner's separating-axis test, linear: the soles apart along the base's y axis, or along its
    # x axis where the planned step is apart only that way (side-stepping's short inner steps), and
    # with x_row_floor "planned" no closer along x than planned (the planner tests the swings too,
    # which pass the sole low and closer than at touchdown: controller.mpc.footsteps, "reach")
    dx = xy[row, 0] - xy[base, 0]
    dy = xy[row, 1] - xy[base, 1]
    along, across = c * dx + sn * dy, toward * (-sn * dx + c * dy)
    if across < apart_y and abs(along) - apart_x > across - apart_y:
        b_out[3] = -limits[3]  # no crossing only
        floor_x = max(apart_x, abs(along)) if limits[7] > 0.0 else apart_x  # StepAdaptation.x_row_floor
        if along >= 0.0:
            b_out[1] = -floor_x  # d_x >= apart_x ("sole"), or >= max(apart_x, planned d_x)
        else:
            b_out[0] = -floor_x  # d_x <= -apart_x, or <= min(-apart_x, planned d_x)
    else:
        b_out[3] = -max(limits[3], apart_y)  # StepLimits.min_lateral_m


@njit(cache=True)
def fade_rows_into(xy: np.ndarray, yaw: np.ndarray, side_of: np.ndarray, latest: np.ndarray,
                   free: np.ndarray, m: int, indices: np.ndarray, n_plan: int, limits: np.ndarray,
                   fade_a: np.ndarray, fade_b: np.ndarray, fade_fixed: np.ndarray,
                   fade_w: np.ndarray) -> None:
    """``StepAdaptation.fade_reach``: the reach rows (``fade_a`` (4, 2), ``fade_b`` (4,)) of the footstep N
    after the last variable F_m (footstep ``free[m - 1]`` of the placement table of :func:`footstep_table`)
    at the place the re-planner gives it, plan_N + w (F_m - plan_m), from F_m:
    fade_a (fade_fixed + sum_s fade_w[s] F_s) <= fade_b with fade_fixed = plan_N - w plan_m and
    fade_w[m - 1] = w - 1. w is ``reference.replan.remaining_step_displacements``' linear weight
    (c - i_N) / (c - i_m), c = ``n_plan`` - 2 the closing stance's first footstep, i the plan indices
    (``indices``, the reference's): 0 when N is the closing stance (F_m within a step of a fixed footstep).
    No row (every output inactive: zero weights, offsets :data:`INACTIVE_ROW_M`) without a variable, when N
    is not in the reference, when F_m is the closing stance or after it (w = 1: N moves with F_m, the row is
    the planned step's, a constant) or when N is not placed from F_m (sides not alternating)."""
    fade_fixed[:], fade_w[:] = 0.0, 0.0
    fade_b[:] = INACTIVE_ROW_M
    fade_a[0, 0], fade_a[0, 1], fade_a[1, 0], fade_a[1, 1] = 1.0, 0.0, -1.0, 0.0
    fade_a[2, 0], fade_a[2, 1], fade_a[3, 0], fade_a[3, 1] = 0.0, 1.0, 0.0, -1.0
    n = xy.shape[0] - 2
    if m == 0:
        return
    j_m = free[m - 1]
    j_n = j_m + 1
    close = n_plan - 2
    if j_n >= n or indices[j_m] >= close or latest[j_n, 1 - side_of[2 + j_n]] != 2 + j_m:
        return
    w = max(close - indices[j_n], 0) / (close - indices[j_m])
    _reach_rows(xy, yaw, side_of, 2 + j_n, 2 + j_m, limits, fade_a, fade_b)
    fade_fixed[0] = xy[2 + j_n, 0] - w * xy[2 + j_m, 0]
    fade_fixed[1] = xy[2 + j_n, 1] - w * xy[2 + j_m, 1]
    fade_w[m - 1] = w - 1.0


@njit(cache=True)
def fade_clip_into(limit_fixed: np.ndarray, limit_w: np.ndarray, limit_a: np.ndarray, limit_b: np.ndarray,
                   fade_a: np.ndarray, fade_b: np.ndarray, fade_fixed: np.ndarray, fade_w: np.ndarray,
                   f_xy_w: np.ndarray, n_rounds: int) -> None:
    """Move ``f_xy_w`` (n_f, 2) toward the reach limits and the rows of :func:`fade_rows_into` in place,
    then relax each of those rows to its value there where it is still above its bound (so that the QP's
    trust region around ``f_xy_w`` meets every hard row). ``n_rounds`` alternating projections
    (:func:`clip_into_limits`, then the slot of the fade rows into their box, the box of N's base frame
    scaled by 1 / (1 - w)), ending with :func:`clip_into_limits`: the intersection of two convex sets when
    it is not empty (exact after one round when both frames have one yaw); when it is empty (F_m's own box,
    from an earlier footstep moved far, does not meet the fade box) the rows are relaxed to where f_xy_w
    is, so they forbid only moving further from the fade box."""
    s = -1
    for t in range(fade_w.size):
        if fade_w[t] != 0.0:
            s = t
    if s < 0:
        return
    coef = fade_w[s]
    ax0, ax1, ay0, ay1 = fade_a[0, 0], fade_a[0, 1], fade_a[2, 0], fade_a[2, 1]
    for _ in range(n_rounds):
        clip_into_limits(limit_fixed, limit_w, limit_a, limit_b, f_xy_w)
        x0 = fade_fixed[0] + coef * f_xy_w[s, 0]
        x1 = fade_fixed[1] + coef * f_xy_w[s, 1]
        da = min(max(x0 * ax0 + x1 * ax1, -fade_b[1]), fade_b[0])
        db = min(max(x0 * ay0 + x1 * ay1, -fade_b[3]), fade_b[2])
        f_xy_w[s, 0] = (da * ax0 + db * ay0 - fade_fixed[0]) / coef
        f_xy_w[s, 1] = (da * ax1 + db * ay1 - fade_fixed[1]) / coef
    clip_into_limits(limit_fixed, limit_w, limit_a, limit_b, f_xy_w)
    x0 = fade_fixed[0] + coef * f_xy_w[s, 0]
    x1 = fade_fixed[1] + coef * f_xy_w[s, 1]
    for r in range(4):
        fade_b[r] = max(fade_b[r], fade_a[r, 0] * x0 + fade_a[r, 1] * x1)


@njit(cache=True)
def knot_rows(t_s: np.ndarray, zmp_ref_w: np.ndarray, xy: np.ndarray, yaw: np.ndarray, offset: np.ndarray,
              slot: np.ndarray, side_of: np.ndarray, latest: np.ndarray, t_liftoff: np.ndarray,
              t_touchdown: np.ndarray, half_length_m: float, half_width_m: float, support_a: np.ndarray,
              support_b: np.ndarray, support_w: np.ndarray, variable: np.ndarray, double_support: np.ndarray,
              cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray) -> None:
    """Fill the per-knot arrays of a :class:`~controller.mpc.footsteps.KnotLayout` (every output is
    overwritten): the contact schedule from the footstep times, the sliding sole (8 rows) at the nominal
    positions with its slot weights, whether the knot is in double support on two distinct feet
    (``double_support``; its BoS CoP pair is then the two feet) and the BoS CoP pair (fixed part, slot
    weights; ``cop_axes`` (K+1, 6) the axes of its two feet's soles and of their mean yaw, cos and sin:
    (cos psi_1, sin psi_1, cos psi_2, sin psi_2, cos psi_m, sin psi_m), psi_m the circular mean).

    Table rows: 0, 1 the current left / right foot, 2 + j footstep j; ``xy`` nominal positions, ``yaw``,
    ``offset`` / ``slot`` (position = offset + F_slot, slot -1: fixed), ``side_of`` (0 left, 1 right),
    ``latest[m, side]`` the row of that side's foot once footsteps 0..m-1 have landed.
    """
    n = t_liftoff.size
    hl, hw = half_length_m, half_width_m
    support_w[:], cop_w[:] = 0.0, 0.0
    for k in range(t_s.size):
        t = t_s[k]
        n_lo = np.searchsorted(t_liftoff, t, side="right")
        n_td = np.searchsorted(t_touchdown, t, side="right")
        swinging = n_lo > n_td
        j_sw = min(n_td, n - 1) if n > 0 else 0
        if n == 0:
            next_side = 0
        elif n_td < n:
            next_side = side_of[2 + n_td]
        else:
            next_side = 1 - side_of[1 + n]
        a_ds, b_ds = latest[n_td, next_side], latest[n_td, 1 - next_side]
        stance = latest[n_td, 1 - side_of[2 + j_sw]] if n > 0 else a_ds
        a = stance if swinging else a_ds
        b = stance if swinging else b_ds
        sx, sy = xy[b, 0] - xy[a, 0], xy[b, 1] - xy[a, 1]
        along = (zmp_ref_w[k, 0] - xy[a, 0]) * sx + (zmp_ref_w[k, 1] - xy[a, 1]) * sy
        beta = min(max(along / max(sx * sx + sy * sy, 1e-12), 0.0), 1.0)
        cx, cy = xy[a, 0] + beta * sx, xy[a, 1] + beta * sy
        dyaw = yaw[b] - yaw[a]
        cd, sd = abs(math.cos(dyaw)), abs(math.sin(dyaw))
        r1, r2 = hl * cd + hw * sd, hl * sd + hw * cd  # a rectangle's reach along the other's axes
        for foot in range(2):
            psi = yaw[a] if foot == 0 else yaw[b]
            w_own = 1.0 - beta if foot == 0 else beta
            c, s = math.cos(psi), math.sin(psi)
            for r in range(4):
                sign = 1.0 if r % 2 == 0 else -1.0
                nx, ny = (sign * c, sign * s) if r < 2 else (-sign * s, sign * c)
                row = 4 * foot + r
                support_a[k, row, 0], support_a[k, row, 1] = nx, ny
                own, other = (hl, r1) if r < 2 else (hw, r2)
                support_b[k, row] = w_own * own + (1.0 - w_own) * other + nx * cx + ny * cy
        if slot[a] >= 0:
            support_w[k, slot[a]] += 1.0 - beta
        if slot[b] >= 0:
            support_w[k, slot[b]] += beta
        variable[k] = slot[a] >= 0 or slot[b] >= 0
        double_support[k] = not swinging and a != b
        c1 = stance if swinging else a_ds
        c2 = 2 + j_sw if swinging else b_ds
        for i in range(2):
            row = c1 if i == 0 else c2
            cop_fixed[k, i, 0], cop_fixed[k, i, 1] = offset[row, 0], offset[row, 1]
            cop_axes[k, 2 * i], cop_axes[k, 2 * i + 1] = math.cos(yaw[row]), math.sin(yaw[row])
            if slot[row] >= 0:
                cop_w[k, i, slot[row]] = 1.0
        mean = math.atan2(cop_axes[k, 1] + cop_axes[k, 3], cop_axes[k, 0] + cop_axes[k, 2])
        cop_axes[k, 4], cop_axes[k, 5] = math.cos(mean), math.sin(mean)


@njit(cache=True)
def layout_into(feet_xy_w: np.ndarray, feet_yaw_rad: np.ndarray, xy_w: np.ndarray, yaw_rad: np.ndarray,
                side: np.ndarray, t_liftoff: np.ndarray, t_touchdown: np.ndarray, frozen: np.ndarray,
                target_xy_w: np.ndarray, min_time_to_touchdown_s: float, limits: np.ndarray, t_s: np.ndarray,
                zmp_ref_w: np.ndarray, xy: np.ndarray, yaw: np.ndarray, offset: np.ndarray, slot: np.ndarray,
                side_of: np.ndarray, latest: np.ndarray, free: np.ndarray, f_nominal: np.ndarray,
                f_target: np.ndarray, limit_a: np.ndarray, limit_b: np.ndarray, limit_fixed: np.ndarray,
                limit_w: np.ndarray, support_a: np.ndarray, support_b: np.ndarray, support_w: np.ndarray,
                variable: np.ndarray, double_support: np.ndarray, cop_fixed: np.ndarray,
                cop_w: np.ndarray, cop_axes: np.ndarray) -> int:
    """A :class:`~controller.mpc.footsteps.KnotLayout` in one call (``footsteps.fill_knot_layout``): the
    placement table and the slots' reach rows (:func:`footstep_table`, at the first knot's time t_s[0]),
    then the per-knot rows (:func:`knot_rows`, with the sole's half length and width ``limits[5:7] / 2``);
    returns the number m of variables."""
    m = footstep_table(feet_xy_w, feet_yaw_rad, xy_w, yaw_rad, side, t_touchdown, frozen, target_xy_w,
                       t_s[0], min_time_to_touchdown_s, limits, xy, yaw, offset, slot, side_of, latest, free,
                       f_nominal, f_target, limit_a, limit_b, limit_fixed, limit_w)
    knot_rows(t_s, zmp_ref_w, xy, yaw, offset, slot, side_of, latest, t_liftoff, t_touchdown, 0.5 * limits[5],
              0.5 * limits[6], support_a, support_b, support_w, variable, double_support, cop_fixed, cop_w,
              cop_axes)
    return m


@njit(cache=True)
def _hull_rows(xi_x: float, xi_y: float, c1_x: float, c1_y: float, c2_x: float, c2_y: float,
               axes: np.ndarray, a_m: float, e_m: float, hull: np.ndarray, min_cop_distance_m: float,
               turn: float, g: np.ndarray, jac: np.ndarray) -> None:
    """The 6 rows g of one point against the BoS that holds the soles (``reference.bos``: the hull of eq. 9's
    polygon and the soles; ``hull`` = (length, width, p, P_0, Q_0, ..., P_7, Q_7) [m, m, -, -]: the soles and
    the unit superellipse's 8 vertices, ``FootstepReference.bos_hull``; the rows of
    ``reference.bos.bos_halfplanes_from_cops``: g_r = n_r . xi - max_q n_r . q over the 16 candidate points
    q of ``reference.bos.hull_candidates``, the normals of ``reference.bos.hull_row_normals``) and, unless
    ``jac`` is empty, their Jacobian (6, 6) in (xi, c1, c2) (``controller.mpc.step_bos.hull_rows`` is
    CasADi's of the same rows; ``axes`` (6,): the soles' axes, as ``knot_rows``' ``cop_axes``). A sole's
    best corner along n is its support point, reach n . c + l/2 |n . t| + w/2 |n . s|. With q* the winning
    point, g = n . (xi - q*) (the envelope theorem: the support's derivative in n is q*): dg/dxi = n,
    dg/dc = -n' dq*/dc + (xi - q*)' dn/dc; n turns with the pair axis u for the rows across it (the part
    ``turn`` scales, as :func:`_edges`), not for the feet's axes (their yaws are the plan's)."""
    dx, dy = c2_x - c1_x, c2_y - c1_y
    raw = math.sqrt(dx * dx + dy * dy)
    length = max(raw, min_cop_distance_m)
    ux, uy = dx / length, dy / length
    vx, vy = uy, -ux
    mx, my = 0.5 * (c1_x + c2_x), 0.5 * (c1_y + c2_y)
    b = 0.5 * length + e_m
    lx, ly = (ux, uy) if raw > min_cop_distance_m else (0.0, 0.0)  # dL/dd
    # du/dd (rows u_x, u_y; columns d_x, d_y), scaled by turn; dv/dd = (du_y/dd, -du_x/dd)
    uxx, uxy = turn * (1.0 - ux * lx) / length, turn * -ux * ly / length
    uyx, uyy = turn * -uy * lx / length, turn * (1.0 - uy * ly) / length
    f1c, f1s, f2c, f2s, tx, ty = axes[0], axes[1], axes[2], axes[3], axes[4], axes[5]
    hl, hw = 0.5 * hull[0], 0.5 * hull[1]
    for r in range(6):
        kind, sign = r // 2, 1.0 if r % 2 == 0 else -1.0
        # the normal and dn/dd (rows n_x, n_y; columns d_x, d_y)
        if kind == 0:
            nx, ny = sign * vx, sign * vy
            n00, n01, n10, n11 = sign * uyx, sign * uyy, -sign * uxx, -sign * uxy
        elif kind == 1:
            nx, ny = sign * tx, sign * ty
            n00, n01, n10, n11 = 0.0, 0.0, 0.0, 0.0
        else:
            nx, ny = -sign * ty, sign * tx
            n00, n01, n10, n11 = 0.0, 0.0, 0.0, 0.0
        nm = nx * mx + ny * my
        # the eq. 9 polygon's vertices m + a P_k v + b Q_k u: along +-v its tips (P = +-1, k = 0, 4) reach
        # n . m + a; along the feet's axes, the best of the 8
        if kind == 0:
            best, w = nm + a_m, 0 if sign > 0.0 else 4
        else:
            nv, nu = nx * vx + ny * vy, nx * ux + ny * uy
            best, w = -math.inf, 0
            for k in range(8):
                reach = nm + a_m * hull[3 + 2 * k] * nv + b * hull[4 + 2 * k] * nu
                if reach > best:
                    best, w = reach, k
        q1t, q1s = nx * f1c + ny * f1s, ny * f1c - nx * f1s  # n . t_1, n . s_1
        reach = nx * c1_x + ny * c1_y + hl * abs(q1t) + hw * abs(q1s)
        if reach > best:
            best, w = reach, 8
        q2t, q2s = nx * f2c + ny * f2s, ny * f2c - nx * f2s
        reach = nx * c2_x + ny * c2_y + hl * abs(q2t) + hw * abs(q2s)
        if reach > best:
            best, w = reach, 9
        g[r] = nx * xi_x + ny * xi_y - best
        if jac.size == 0:
            continue
        # q* and n' dq*/dc1, n' dq*/dc2: for a polygon vertex dq/dd = D (dq/dc1 = I/2 - D, dq/dc2 = I/2 + D);
        # I in its own CoP for a corner
        if w < 8:
            pk, qk = hull[3 + 2 * w], hull[4 + 2 * w]
            px, py = mx + a_m * pk * vx + b * qk * ux, my + a_m * pk * vy + b * qk * uy
            # D = a P dv/dd + Q (u db/dd' + b du/dd), db/dd = (lx, ly) / 2
            d00 = a_m * pk * uyx + qk * (ux * 0.5 * lx + b * uxx)
            d01 = a_m * pk * uyy + qk * (ux * 0.5 * ly + b * uxy)
            d10 = -a_m * pk * uxx + qk * (uy * 0.5 * lx + b * uyx)
            d11 = -a_m * pk * uxy + qk * (uy * 0.5 * ly + b * uyy)
            nd_x, nd_y = nx * d00 + ny * d10, nx * d01 + ny * d11  # n' D
            p1_x, p1_y = 0.5 * nx - nd_x, 0.5 * ny - nd_y
            p2_x, p2_y = 0.5 * nx + nd_x, 0.5 * ny + nd_y
        else:
            cx, cy, fc, fs, qt, qs = ((c1_x, c1_y, f1c, f1s, q1t, q1s) if w == 8
                                      else (c2_x, c2_y, f2c, f2s, q2t, q2s))
            sl, sw = (1.0 if qt >= 0.0 else -1.0) * hl, (1.0 if qs >= 0.0 else -1.0) * hw
            px, py = cx + sl * fc - sw * fs, cy + sl * fs + sw * fc
            p1_x, p1_y, p2_x, p2_y = (nx, ny, 0.0, 0.0) if w == 8 else (0.0, 0.0, nx, ny)
        qx, qy = xi_x - px, xi_y - py
        rot_x, rot_y = qx * n00 + qy * n10, qx * n01 + qy * n11  # (xi - q*)' dn/dd
        jac[r, 0], jac[r, 1] = nx, ny
        jac[r, 2], jac[r, 3] = -p1_x - rot_x, -p1_y - rot_y
        jac[r, 4], jac[r, 5] = -p2_x + rot_x, -p2_y + rot_y


@njit(cache=True)
def _edges(xi_x: float, xi_y: float, c1_x: float, c1_y: float, c2_x: float, c2_y: float, axes: np.ndarray,
           a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray,
           min_cop_distance_m: float, turn: float, g: np.ndarray, jac: np.ndarray) -> None:
    """The R eq. 9 rows g of one point against the BoS polygon of one CoP pair, ``edges`` (R, 3) its
    (alpha, beta, gamma) (``reference.bos.bos_edges``; the formula of ``controller.mpc.step_bos.edge_rows``,
    same operations) and, unless ``jac`` is empty, their Jacobian (R, 6) in (xi, c1, c2) (by hand;
    where the BoS holds the soles, ``hull[0]`` > 0, the 6 rows of :func:`_hull_rows` instead, with the
    CoPs' sole axes ``axes`` (6,) (``knot_rows``' ``cop_axes``), unused otherwise;
    ``step_bos.edge_linearisation`` is CasADi's of the same rows). With d = c2 - c1, L = max(|d|, min),
    u = d / L, v = (u_y, -u_x), r = xi - (c1 + c2) / 2, b = L / 2 + e, per edge
    S = (alpha^2/a^2 + beta^2/b^2)^(-1/2) and N = alpha (r.v)/a + beta (r.u)/b - gamma, g = N S:
    dg/dxi = S (alpha v/a + beta u/b); dg/dd = S dN/dd + N (S^3 beta^2/b^3) db/dd with
    du/dd = (I - u dL/dd')/L, dL/dd = u (0 where L is held at the minimum), db/dd = dL/dd / 2;
    dg/dc1 = -dg/dxi/2 - dg/dd and dg/dc2 = -dg/dxi/2 + dg/dd. ``turn`` scales the part of dg/dd that turns
    the axis u (the du/dd terms; 1: the exact Jacobian, 0: the axis held, the CoPs moving the BoS' centre and
    length only)."""
    if hull[0] > 0.0:
        _hull_rows(xi_x, xi_y, c1_x, c1_y, c2_x, c2_y, axes, a_m, e_m, hull, min_cop_distance_m, turn,
                   g, jac)
        return
    dx, dy = c2_x - c1_x, c2_y - c1_y
    raw = math.sqrt(dx * dx + dy * dy)
    length = max(raw, min_cop_distance_m)
    ux, uy = dx / length, dy / length
    rx = xi_x - 0.5 * (c1_x + c2_x)
    ry = xi_y - 0.5 * (c1_y + c2_y)
    b = 0.5 * length + e_m
    along, across = rx * ux + ry * uy, rx * uy + ry * -ux
    lx, ly = (ux, uy) if raw > min_cop_distance_m else (0.0, 0.0)  # dL/dd
    # du/dd (rows: u_x, u_y; columns: d_x, d_y)
    uxx, uxy = (1.0 - ux * lx) / length, -ux * ly / length
    uyx, uyy = -uy * lx / length, (1.0 - uy * ly) / length
    along_x, along_y = turn * (rx * uxx + ry * uyx), turn * (rx * uxy + ry * uyy)  # d(r.u)/dd at fixed r
    across_x, across_y = turn * (rx * uyx - ry * uxx), turn * (rx * uyy - ry * uxy)  # d(r.v)/dd
    for r in range(edges.shape[0]):
        sx, sy, gamma = edges[r, 0], edges[r, 1], edges[r, 2]
        scale = 1.0 / math.sqrt(sx * sx / a_m**2 + sy * sy / b**2)
        n_r = sx * across / a_m + sy * along / b - gamma
        g[r] = n_r * scale
        if jac.size == 0:
            continue
        ds_db = scale**3 * sy * sy / b**3
        gx, gy = scale * (sx * uy / a_m + sy * ux / b), scale * (-sx * ux / a_m + sy * uy / b)
        dn_x = sx * across_x / a_m + sy * (along_x / b - along / b**2 * 0.5 * lx)
        dn_y = sx * across_y / a_m + sy * (along_y / b - along / b**2 * 0.5 * ly)
        gd_x = scale * dn_x + n_r * ds_db * 0.5 * lx
        gd_y = scale * dn_y + n_r * ds_db * 0.5 * ly
        jac[r, 0], jac[r, 1] = gx, gy
        jac[r, 2], jac[r, 3] = -0.5 * gx - gd_x, -0.5 * gy - gd_y
        jac[r, 4], jac[r, 5] = -0.5 * gx + gd_x, -0.5 * gy + gd_y


@njit(cache=True)
def edge_rows_into(xi: np.ndarray, cop_1: np.ndarray, cop_2: np.ndarray, axes: np.ndarray, a_m: float,
                   e_m: float, edges: np.ndarray, hull: np.ndarray, min_cop_distance_m: float,
                   out: np.ndarray) -> None:
    """The exact eq. 9 rows g (N, R) [m] of the points ``xi`` (N, 2) against the BoS polygons (``edges``
    (R, 3)) of the CoP pairs ``cop_1``, ``cop_2`` (N, 2) each, into ``out``: the formula of
    ``controller.mpc.step_bos.edge_rows`` (its single numeric twin, same operations); where ``hull[0]`` > 0
    the 6 rows of the BoS that holds the soles (:func:`_hull_rows`, ``axes`` (N, 6) each pair's sole axes
    as ``knot_rows``' ``cop_axes``; unused otherwise)."""
    no_jac = np.empty((0, 6))
    for n in range(xi.shape[0]):
        _edges(xi[n, 0], xi[n, 1], cop_1[n, 0], cop_1[n, 1], cop_2[n, 0], cop_2[n, 1], axes[n], a_m, e_m,
               edges, hull,
               min_cop_distance_m, 1.0, out[n], no_jac)


@njit(cache=True)
def edge_linearisations_into(xi_lin: np.ndarray, cop_fixed: np.ndarray, cop_w: np.ndarray,
                             cop_axes: np.ndarray, f_lin: np.ndarray, a_m: float, e_m: float,
                             edges: np.ndarray, hull: np.ndarray,
                             min_cop_distance_m: float, bound_m: np.ndarray, steer_depth_m: float,
                             steer: np.ndarray, out: np.ndarray) -> None:
    """The QP's expansion of its eq. 9 rows (``controller.mpc.step_problem.bos_rows``): for each knot
    k = 1..K and each BoS it is tested against (j = k, then k - 1 with ``out.shape[1]`` == 2), the rows g0
    and their Jacobians at xi_lin[k] (K+1, 2) and knot j's CoP pair with the footsteps at ``f_lin``
    (n_f, 2) (c_i = cop_fixed[j, i] + sum_s cop_w[j, i, s] F_s), into ``out`` (K, n_per, R, 7): per row
    g0, dg/dxi (2), dg/dc1 (2), dg/dc2 (2) (:func:`_edges`; the turn scaled by w).

    w = clip(-v / ``steer_depth_m``, 0, 1) (into ``steer`` (K, n_per); 1 with a depth <= 0) with
    v = max_r (g0_r + bound_r) the test's violation at the expansion point (``bound_m`` (K, n_per, R): the
    margin less the row's relaxation, so that g_lin <= -bound is the QP's row) scales the part of the CoP
    Jacobian that turns the pair's axis (:func:`_edges`' ``turn``): the exact expansion from the depth
    inside on, the axis held (the CoPs moving the BoS' centre and length only) from the edge out
    (``StepAdaptation.steer_depth_m``)."""
    n_rows = edges.shape[0]
    jac = np.empty((n_rows, 6))
    g = np.empty(n_rows)
    cop = np.empty((2, 2))
    for k in range(out.shape[0]):
        for jj in range(out.shape[1]):
            j = k + 1 - jj
            for i in range(2):
                cx, cy = 0.0, 0.0
                for s in range(f_lin.shape[0]):
                    cx += cop_w[j, i, s] * f_lin[s, 0]
                    cy += cop_w[j, i, s] * f_lin[s, 1]
                cop[i, 0], cop[i, 1] = cop_fixed[j, i, 0] + cx, cop_fixed[j, i, 1] + cy
            _edges(xi_lin[k + 1, 0], xi_lin[k + 1, 1], cop[0, 0], cop[0, 1], cop[1, 0], cop[1, 1],
                   cop_axes[j], a_m, e_m, edges, hull, min_cop_distance_m, 1.0, g, jac)
            violation = -math.inf
            for r in range(n_rows):
                violation = max(violation, g[r] + bound_m[k, jj, r])
            w = min(max(-violation / steer_depth_m, 0.0), 1.0) if steer_depth_m > 0.0 else 1.0
            steer[k, jj] = w
            if w < 1.0:  # the same rows, the axis' turn scaled by w
                _edges(xi_lin[k + 1, 0], xi_lin[k + 1, 1], cop[0, 0], cop[0, 1], cop[1, 0], cop[1, 1],
                       cop_axes[j], a_m, e_m, edges, hull, min_cop_distance_m, w, g, jac)
            for r in range(n_rows):
                out[k, jj, r, 0] = g[r]
                for c in range(6):
                    out[k, jj, r, 1 + c] = jac[r, c]


@njit(cache=True)
def bos_linearisation_error(nz_index: np.ndarray, nz_row: np.ndarray, nz_col: np.ndarray, a_nz: np.ndarray,
                            z: np.ndarray, upper: np.ndarray, row_start: int, n_knots: int, n_per_knot: int,
                            margin_m: float, relax_m: np.ndarray, s_mos: np.ndarray, exact: np.ndarray,
                            depth_m: float, steer: np.ndarray, work: np.ndarray) -> float:
    """Largest |g - g_lin| [m] of the QP's linearised eq. 9 rows at its solution ``z`` against the exact
    rows ``exact`` (2K+1, R) (``StepNumbers.exact_rows``), at points with MoS >= -``depth_m``, over the
    tests whose rows are the full first-order expansion (``steer`` (K, n_per_knot) == 1: the others are
    deliberately not, :func:`edge_linearisations_into`).

    g_lin = (A z)_r - u_r - bound + s_mos_k over the K n_per_knot R MoS rows from ``row_start``, bound the
    margin ``margin_m`` less each row's relaxation ``relax_m`` (K, n_per_knot, R), ``StepNumbers.mos_relax``
    (knot k + 1's XCoM against the BoS of knot k + 1, then of knot k). A's nonzeros ``a_nz`` in CSC order;
    those of the MoS rows (a fixed pattern) at ``nz_index``, in CSC order, their rows from ``row_start``
    ``nz_row`` and columns ``nz_col``; ``work`` holds (A z) for those rows (K n_per_knot R,)."""
    work[:] = 0.0
    for t in range(nz_index.size):
        work[nz_row[t]] += a_nz[nz_index[t]] * z[nz_col[t]]
    err = 0.0
    n_rows = exact.shape[1]
    for k in range(n_knots):
        for j in range(n_per_knot):
            e_row = 1 + k if j == 0 else n_knots + 1 + k
            worst = -math.inf
            for i in range(n_rows):
                worst = max(worst, exact[e_row, i])
            if -worst < -depth_m or steer[k, j] < 1.0:
                continue
            for i in range(n_rows):
                r = (k * n_per_knot + j) * n_rows + i
                g_lin = work[r] - upper[row_start + r] - (margin_m - relax_m[k, j, i]) + s_mos[k]
                err = max(err, abs(exact[e_row, i] - g_lin))
    return err


@njit(cache=True)
def clip_into_limits(limit_fixed: np.ndarray, limit_w: np.ndarray, limit_a: np.ndarray, limit_b: np.ndarray,
                     f_xy_w: np.ndarray) -> None:
    """Move ``f_xy_w`` (n_f, 2) into the reach limits in place, slot by slot (each slot's base foot is fixed
    or an earlier slot, already clipped): the box in the base foot's frame, coordinate-wise
    (``controller.mpc.footsteps.clip_to_limits``; layout arrays as in its ``KnotLayout``)."""
    n_f = f_xy_w.shape[0]
    for s in range(n_f):
        bx, by = limit_fixed[s, 0], limit_fixed[s, 1]
        wx, wy = 0.0, 0.0
        for t in range(n_f):
            wx += limit_w[s, t] * f_xy_w[t, 0]
            wy += limit_w[s, t] * f_xy_w[t, 1]
        bx, by = bx + wx, by + wy
        ax0, ax1, ay0, ay1 = limit_a[s, 0, 0], limit_a[s, 0, 1], limit_a[s, 2, 0], limit_a[s, 2, 1]
        rx, ry = f_xy_w[s, 0] - bx, f_xy_w[s, 1] - by
        dx = min(max(rx * ax0 + ry * ax1, -limit_b[s, 1]), limit_b[s, 0])
        dy = min(max(rx * ay0 + ry * ay1, -limit_b[s, 3]), limit_b[s, 2])
        f_xy_w[s, 0] = bx + dx * ax0 + dy * ay0
        f_xy_w[s, 1] = by + dx * ax1 + dy * ay1


@njit(cache=True)
def nominal_polygons_into(ref_a: np.ndarray, ref_b: np.ndarray, variable: np.ndarray, sole_a: np.ndarray,
                          sole_b: np.ndarray, a_out: np.ndarray, b_out: np.ndarray) -> None:
    """Support polygons (K+1, n_s, 2), (K+1, n_s) with the footsteps at their nominal places, into
    ``a_out``, ``b_out``: the reference's (``ref_a``, ``ref_b``) at knots whose feet are all fixed, the
    sliding sole (``sole_a``, ``sole_b``: (K+1, 8, 2), (K+1, 8); rows repeated to n_s) where ``variable``
    (``StepNumbers.support_polygons``)."""
    n_s = a_out.shape[1]
    for k in range(a_out.shape[0]):
        for r in range(n_s):
            if variable[k]:
                j = r % 8
                a_out[k, r, 0], a_out[k, r, 1], b_out[k, r] = sole_a[k, j, 0], sole_a[k, j, 1], sole_b[k, j]
            else:
                a_out[k, r, 0], a_out[k, r, 1], b_out[k, r] = ref_a[k, r, 0], ref_a[k, r, 1], ref_b[k, r]


@njit(cache=True)
def adapted_supports_into(support_w: np.ndarray, f_xy_w: np.ndarray, f_nominal: np.ndarray, a: np.ndarray,
                          b: np.ndarray, zmp_ref_w: np.ndarray, b_out: np.ndarray,
                          interior_out: np.ndarray) -> None:
    """The knots' support polygons with the footsteps at ``f_xy_w`` (n_f, 2): each knot's shift
    d_k = sum_s w_ks (F_s - F_s^nom) (``support_w`` (K+1, n_f)) moves the offsets of its nominal rows
    ``a`` (K+1, n_s, 2), ``b`` (K+1, n_s) to ``b_out`` = b + a d_k (the normals stay), and the ZMP
    reference ``zmp_ref_w`` (K+1, 2) to ``interior_out`` = zmp_ref + d_k (a point inside the moved
    polygon, for the projection)."""
    for k in range(a.shape[0]):
        dx, dy = 0.0, 0.0
        for s in range(f_xy_w.shape[0]):
            dx += support_w[k, s] * (f_xy_w[s, 0] - f_nominal[s, 0])
            dy += support_w[k, s] * (f_xy_w[s, 1] - f_nominal[s, 1])
        interior_out[k, 0], interior_out[k, 1] = zmp_ref_w[k, 0] + dx, zmp_ref_w[k, 1] + dy
        for r in range(a.shape[1]):
            b_out[k, r] = b[k, r] + (a[k, r, 0] * dx + a[k, r, 1] * dy)


@njit(cache=True)
def _pair_cops(cop_fixed: np.ndarray, cop_w: np.ndarray, knot: int, f_xy_w: np.ndarray, cop_1: np.ndarray,
               cop_2: np.ndarray) -> None:
    """Knot ``knot``'s CoP pair with the footsteps at ``f_xy_w`` (n_f, 2) into ``cop_1``, ``cop_2`` (2,):
    c_i = cop_fixed[knot, i] + sum_s cop_w[knot, i, s] F_s (the sum first)."""
    for i in range(2):
        cx, cy = 0.0, 0.0
        for s in range(f_xy_w.shape[0]):
            cx += cop_w[knot, i, s] * f_xy_w[s, 0]
            cy += cop_w[knot, i, s] * f_xy_w[s, 1]
        cop = cop_1 if i == 0 else cop_2
        cop[0], cop[1] = cop_fixed[knot, i, 0] + cx, cop_fixed[knot, i, 1] + cy


@njit(cache=True)
def bos_rows_into(xi: np.ndarray, cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray,
                  f_xy_w: np.ndarray, a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray,
                  min_cop_distance_m: float, xi_pts: np.ndarray, cop_1: np.ndarray, cop_2: np.ndarray,
                  axes: np.ndarray, rows: np.ndarray, mos: np.ndarray) -> None:
    """Exact eq. 9 rows (2K+1, R) and MoS (2K+1,) [m] of the XCoM ``xi`` (K+1, 2) with the footsteps at
    ``f_xy_w`` (n_f, 2): points xi_0..xi_K against their knots' BoS, then xi_1..xi_K against the BoS of
    knots 0..K-1; each knot's CoP pair c_i = cop_fixed[k, i] + sum_s cop_w[k, i, s] F_s. ``xi_pts``,
    ``cop_1``, ``cop_2`` (2K+1, 2) receive the points and pairs and ``axes`` (2K+1, 6) their sole axes
    (``cop_axes`` (K+1, 6) by knot); the rows are :func:`edge_rows_into`'s (``edges`` (R, 3), ``hull``),
    MoS = -max of the R rows (exact for the diamond; of the inscribed polygon for p > 1; of the soles' hull
    where the BoS holds them and the soles share a yaw)."""
    k_last = xi.shape[0] - 1
    for n in range(rows.shape[0]):
        knot, point = (n, n) if n <= k_last else (n - k_last - 1, n - k_last)
        xi_pts[n, 0], xi_pts[n, 1] = xi[point, 0], xi[point, 1]
        _pair_cops(cop_fixed, cop_w, knot, f_xy_w, cop_1[n], cop_2[n])
        axes[n] = cop_axes[knot]
    edge_rows_into(xi_pts, cop_1, cop_2, axes, a_m, e_m, edges, hull, min_cop_distance_m, rows)
    for n in range(rows.shape[0]):
        worst = -math.inf
        for r in range(rows.shape[1]):
            worst = max(worst, rows[n, r])
        mos[n] = -worst


@njit(cache=True)
def midpoint_regions_into(double_support: np.ndarray, variable: np.ndarray, cop_fixed: np.ndarray,
                          cop_w: np.ndarray, f_lin: np.ndarray, f_nominal: np.ndarray, zmp_ref_w: np.ndarray,
                          max_change_m: float, half_length_m: float, half_width_m: float,
                          support_a: np.ndarray, support_b: np.ndarray, support_w: np.ndarray) -> int:
    """Replace the sliding sole of the double-support knots with a variable foot by the midpoint rectangle
    where that is the larger region (``StepAdaptation.double_support_region = "midpoint"``); returns how many
    knots took it. Every footstep the QP may return lies in the trust region |F - f_lin|_inf <= delta
    (``max_change_m``, hard rows), so the rectangle holds for all of them:

    Frame: the mean yaw psi of the two feet (their yaws are fixed), u its x axis, v its y axis. Each sole
    (half-sizes hl, hw), turned by +-phi = +-|psi_b - psi_a| / 2 from it, contains the psi-aligned rectangle
    of half-sizes (k hl, k hw) about its centre, k = min(1, hl / (hl cos phi + hw sin phi),
    hw / (hl sin phi + hw cos phi)) (its corners (+-k hl, +-k hw) turned by phi stay inside). Two equal
    aligned rectangles R at p_a, p_b = p_a + (e u + d v) span R (+) [p_a, p_b], which contains the rectangle
    about the midpoint of half-sizes L = k hl - |e| / 2 >= 0, W = k hw + |d| / 2: its corner
    (s_x L, s_y W) is in R + m + s (e u + d v) for s = s_y sign(d) / 2. The difference p_b - p_a is affine in
    F with weights w_b - w_a (``cop_w`` of the knot's pair: the two feet in double support), so over the
    trust region |e| <= |e_lin| + delta sum_s |w_bs - w_as| (|u_x| + |u_y|) =: e_max and
    |d| >= |d_lin| - the same =: d_min (e_lin, d_lin at ``f_lin``, inside the reach limits); with L, W of
    e_max, d_min the rectangle is inside the two soles' hull for every footstep the QP may return. Its
    centre, the feet's midpoint, is affine in F (``support_w`` = the pair's weights / 2), its 4 edges have
    fixed normals: written into rows 0-3 of the knot and repeated in rows 4-7. Taken where L > 0, its area
    4 L W exceeds the sole's 4 hl hw, and it contains the ZMP reference (``zmp_ref_w`` (K+1, 2), so the
    reference stays feasible and the moved reference stays an interior point): side by side (the closing
    stance, side-stepping) it is wider than the sole by d_min / 2 on each side; with the feet a step apart
    along the sole (e_max > 2 k hl) the sliding sole stays."""
    hl, hw = half_length_m, half_width_m
    n_f = f_lin.shape[0]
    taken = 0
    for k in range(double_support.size):
        if not (double_support[k] and variable[k]):
            continue
        psi_a = math.atan2(support_a[k, 0, 1], support_a[k, 0, 0])  # the sliding sole's rows 0 and 4: the
        psi_b = math.atan2(support_a[k, 4, 1], support_a[k, 4, 0])  # x axes of feet a and b
        turn = (psi_b - psi_a + math.pi) % (2.0 * math.pi) - math.pi
        phi = 0.5 * abs(turn)
        cp, sp = math.cos(phi), math.sin(phi)
        shrink = min(1.0, hl / (hl * cp + hw * sp), hw / (hl * sp + hw * cp))
        psi = psi_a + 0.5 * turn
        ux, uy = math.cos(psi), math.sin(psi)
        rel_x = cop_fixed[k, 1, 0] - cop_fixed[k, 0, 0]
        rel_y = cop_fixed[k, 1, 1] - cop_fixed[k, 0, 1]
        mid_x = 0.5 * (cop_fixed[k, 0, 0] + cop_fixed[k, 1, 0])
        mid_y = 0.5 * (cop_fixed[k, 0, 1] + cop_fixed[k, 1, 1])
        moving = 0.0
        for s in range(n_f):
            dw = cop_w[k, 1, s] - cop_w[k, 0, s]
            rel_x += dw * f_lin[s, 0]
            rel_y += dw * f_lin[s, 1]
            moving += abs(dw)
            mw = 0.5 * (cop_w[k, 0, s] + cop_w[k, 1, s])
            mid_x += mw * f_nominal[s, 0]
            mid_y += mw * f_nominal[s, 1]
        spread = max_change_m * moving * (abs(ux) + abs(uy))
        e_max = abs(ux * rel_x + uy * rel_y) + spread
        d_min = max(abs(-uy * rel_x + ux * rel_y) - spread, 0.0)
        half_l, half_w = shrink * hl - 0.5 * e_max, shrink * hw + 0.5 * d_min
        if half_l <= 0.0 or half_l * half_w <= hl * hw:
            continue
        zx, zy = zmp_ref_w[k, 0] - mid_x, zmp_ref_w[k, 1] - mid_y
        if abs(ux * zx + uy * zy) > half_l or abs(-uy * zx + ux * zy) > half_w:
            continue
        for r in range(8):
            sign = 1.0 if r % 2 == 0 else -1.0
            nx, ny = (sign * ux, sign * uy) if r % 4 < 2 else (-sign * uy, sign * ux)
            support_a[k, r, 0], support_a[k, r, 1] = nx, ny
            support_b[k, r] = (half_l if r % 4 < 2 else half_w) + nx * mid_x + ny * mid_y
        for s in range(n_f):
            support_w[k, s] = 0.5 * (cop_w[k, 0, s] + cop_w[k, 1, s])
        taken += 1
    return taken


@njit(cache=True)
def _relax_test(relax: np.ndarray, bound: np.ndarray, i: int, jj: int, extra_m: float,
                margin_m: float) -> None:
    """Relax the R rows of eq. 9 test [i, jj] by ``extra_m`` (:data:`INACTIVE_ROW_M`: switched off), their
    bounds following (``bound`` = margin - relax)."""
    for r in range(relax.shape[2]):
        relax[i, jj, r] += extra_m
        bound[i, jj, r] = margin_m - relax[i, jj, r]


@njit(cache=True)
def capture_scope_into(xi_lin: np.ndarray, cop_w: np.ndarray, sup_a: np.ndarray, sup_b: np.ndarray,
                       support_w: np.ndarray, f_lin: np.ndarray, f_nominal: np.ndarray, margin_m: float,
                       relax: np.ndarray, bound: np.ndarray) -> int:
    """``StepAdaptation.mos_tests = "capture"``: the rows of every eq. 9 test (the XCoM ``xi_lin`` (K+1, 2)
    of knot k against knot j's CoP pair, j = k, k - 1: ``relax``, ``bound`` (K, n_per, R) at [k - 1, k - j])
    that is not a capture test switched off (``relax`` += :data:`INACTIVE_ROW_M`, ``bound`` = margin -
    relax): (1) a pair whose two CoPs move with the footstep variables, or one with a variable after the
    first (``cop_w`` (K+1, 2, n_f): the stance is a footstep that has not landed), or (2) an XCoM inside
    knot j's support polygon shrunk by ``margin_m`` (``sup_a``, ``sup_b`` (K+1, n_s, 2), (K+1, n_s), unit
    normals, at the nominal footsteps, moved by d_j = sum_s w_js (F_s^lin - F_s^nom): ``support_w``,
    ``f_lin``, ``f_nominal``). Tests already off are left alone. Returns how many it switched off."""
    n_f = cop_w.shape[2]
    count = 0
    for k in range(1, relax.shape[0] + 1):
        for jj in range(relax.shape[1]):
            if relax[k - 1, jj, 0] >= 0.5 * INACTIVE_ROW_M:
                continue
            j = k - jj
            n_moving, later = 0, False
            for i in range(2):
                moving = False
                for s in range(n_f):
                    if cop_w[j, i, s] != 0.0:
                        moving = True
                        later = later or s > 0
                n_moving += moving
            off = later or n_moving == 2
            if not off:
                dx, dy = 0.0, 0.0
                for s in range(n_f):
                    dx += support_w[j, s] * (f_lin[s, 0] - f_nominal[s, 0])
                    dy += support_w[j, s] * (f_lin[s, 1] - f_nominal[s, 1])
                worst = -math.inf
                for r in range(sup_a.shape[1]):
                    worst = max(worst, sup_a[j, r, 0] * (xi_lin[k, 0] - dx)
                                + sup_a[j, r, 1] * (xi_lin[k, 1] - dy) - sup_b[j, r])
                off = worst <= -margin_m
            if off:
                count += 1
                _relax_test(relax, bound, k - 1, jj, INACTIVE_ROW_M, margin_m)
    return count


@njit(cache=True)
def liftoff_off_into(double_support: np.ndarray, margin_m: float, relax: np.ndarray,
                     bound: np.ndarray) -> None:
    """``StepAdaptation.mos_liftoff_test``: the rows of every lift-off test, the XCoM of a single-support
    knot k against the BoS of the double-support knot k - 1 before it (``double_support`` (K+1,);
    ``relax``, ``bound`` (K, 2, R) at [k - 1, 1], the intersample tests), switched off like "drop"."""
    if relax.shape[1] < 2:
        return
    for k in range(1, relax.shape[0] + 1):
        if double_support[k - 1] and not double_support[k]:
            _relax_test(relax, bound, k - 1, 1, INACTIVE_ROW_M, margin_m)


@njit(cache=True)
def expansion_into(limit_fixed: np.ndarray, limit_w: np.ndarray, limit_a: np.ndarray, limit_b: np.ndarray,
                   com_pos_w: np.ndarray, com_vel_w: np.ndarray, omega_rps: np.ndarray, f_nominal: np.ndarray,
                   xi_lin: np.ndarray, cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray,
                   a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray,
                   min_cop_distance_m: float, margin_m: float, with_bos: bool, from_reference: bool,
                   feasibility_mode: int, n_grid: int, n_refine: int, ref_a: np.ndarray, ref_b: np.ndarray,
                   variable: np.ndarray, sole_a: np.ndarray, sole_b: np.ndarray, steer_depth_m: float,
                   relax: np.ndarray, bound: np.ndarray, least: np.ndarray, steer: np.ndarray,
                   f_lin: np.ndarray, bos_lin: np.ndarray, sup_a: np.ndarray, sup_b: np.ndarray,
                   midpoint: bool, double_support: np.ndarray, zmp_ref_w: np.ndarray, max_change_m: float,
                   half_length_m: float, half_width_m: float,
                   support_w: np.ndarray, capture_scope: bool,
                   single_support_relax_max_m: float,
                   feasibility_tolerance_m: float, liftoff_off: bool) -> tuple[int, float, int, int]:
    """The packing's per-solve numbers after the layout and the expansion point, in one call
    (``StepNumbers.pack``): the eq. 9 rows' relaxation relative to the reference and their bounds into
    ``relax``, ``bound`` (:func:`relaxation_into`, with ``from_reference``: the reference's
    ``com_pos_w``, ``com_vel_w``, ``omega_rps``, footsteps at ``f_nominal``; a single-support test's
    relaxation capped at ``single_support_relax_max_m``), with ``liftoff_off`` the lift-off tests switched
    off (:func:`liftoff_off_into`); with ``feasibility_mode`` >= 0
    (``StepAdaptation.mos_feasibility``: 0 "report", 1 "relax", 2 "drop"; -1 "off") the feasibility search
    about (``xi_lin``, ``f_lin``) and its row update (:func:`feasibility_into`, into ``least``, ``relax``,
    ``bound``; the tests with v* above ``feasibility_tolerance_m``); ``f_lin`` (n_f, 2) moved into the reach
    limits in place (:func:`clip_into_limits`), the eq. 9 expansion about (``xi_lin``, ``f_lin``) at the
    bounds into ``bos_lin`` and its steering weights
    into ``steer`` (:func:`edge_linearisations_into`; with ``with_bos``), with ``midpoint`` the
    double-support knots' midpoint rectangles about the trust region of ``f_lin`` into the layout's
    ``sole_a``, ``sole_b``, ``support_w`` (:func:`midpoint_regions_into`) and the nominal support polygons
    into ``sup_a``, ``sup_b`` (:func:`nominal_polygons_into`), and with ``capture_scope``
    (``StepAdaptation.mos_tests = "capture"``) the rows of the tests that are not capture tests switched off
    before the expansion (:func:`capture_scope_into`, against those polygons). Returns the feasibility
    search's number of infeasible tests and largest least violation (0, 0.0 without it), how many knots took
    a midpoint rectangle (0 without ``midpoint``) and how many tests ``capture_scope`` switched off (0
    without it)."""
    relaxation_into(com_pos_w, com_vel_w, omega_rps, cop_fixed, cop_w, cop_axes, f_nominal, a_m, e_m, edges,
                    hull, min_cop_distance_m, margin_m, from_reference, relax, bound, double_support,
                    single_support_relax_max_m)
    if with_bos and liftoff_off:
        liftoff_off_into(double_support, margin_m, relax, bound)
    n_infeasible, worst = 0, 0.0
    if feasibility_mode >= 0:
        n_infeasible, worst = feasibility_into(xi_lin, cop_fixed, cop_w, cop_axes, f_lin, limit_fixed,
                                               limit_w, limit_a, limit_b, a_m, e_m, edges, hull,
                                               min_cop_distance_m, margin_m, feasibility_mode, n_grid,
                                               n_refine, relax, bound, least, feasibility_tolerance_m)
    clip_into_limits(limit_fixed, limit_w, limit_a, limit_b, f_lin)
    taken = 0
    if midpoint:
        taken = midpoint_regions_into(double_support, variable, cop_fixed, cop_w, f_lin, f_nominal, zmp_ref_w,
                                      max_change_m, half_length_m, half_width_m, sole_a, sole_b, support_w)
    nominal_polygons_into(ref_a, ref_b, variable, sole_a, sole_b, sup_a, sup_b)
    n_scoped = 0
    if with_bos and capture_scope:
        n_scoped = capture_scope_into(xi_lin, cop_w, sup_a, sup_b, support_w, f_lin, f_nominal, margin_m,
                                      relax, bound)
    if with_bos:  # after the polygons and the scope (the steering weights read the bounds)
        edge_linearisations_into(xi_lin, cop_fixed, cop_w, cop_axes, f_lin, a_m, e_m, edges, hull,
                                 min_cop_distance_m, bound, steer_depth_m, steer, bos_lin)
    return n_infeasible, worst, taken, n_scoped


@njit(cache=True)
def _place(theta: np.ndarray, involved: np.ndarray, f_lin: np.ndarray, limit_fixed: np.ndarray,
           limit_w: np.ndarray, limit_a: np.ndarray, f_out: np.ndarray) -> None:
    """Footsteps ``f_out`` (n_f, 2): slot s with ``involved[s]`` = i >= 0 at its base foot plus
    theta[2 i] along the reach rows' forward axis and theta[2 i + 1] along their swing-side axis (the base
    foot: fixed, or an earlier slot as just placed), the others at ``f_lin``."""
    for s in range(f_lin.shape[0]):
        i = involved[s]
        if i < 0:
            f_out[s, 0], f_out[s, 1] = f_lin[s, 0], f_lin[s, 1]
            continue
        bx, by = limit_fixed[s, 0], limit_fixed[s, 1]
        for t in range(s):
            bx += limit_w[s, t] * f_out[t, 0]
            by += limit_w[s, t] * f_out[t, 1]
        dx, dy = theta[2 * i], theta[2 * i + 1]
        f_out[s, 0] = bx + dx * limit_a[s, 0, 0] + dy * limit_a[s, 2, 0]
        f_out[s, 1] = by + dx * limit_a[s, 0, 1] + dy * limit_a[s, 2, 1]


@njit(cache=True)
def _pair_violation(xi_x: float, xi_y: float, cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray,
                    j: int, f_xy: np.ndarray, a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray,
                    min_cop_distance_m: float,
                    bound: np.ndarray, g: np.ndarray, c: np.ndarray, no_jac: np.ndarray) -> float:
    """max_r (g_r + bound_r) of the point xi against knot j's CoP pair with the footsteps at ``f_xy``
    (``g`` (R,), ``c`` (4,), ``no_jac`` (0, 6): work arrays)."""
    for i in range(2):
        cx, cy = cop_fixed[j, i, 0], cop_fixed[j, i, 1]
        for s in range(f_xy.shape[0]):
            cx += cop_w[j, i, s] * f_xy[s, 0]
            cy += cop_w[j, i, s] * f_xy[s, 1]
        c[2 * i], c[2 * i + 1] = cx, cy
    _edges(xi_x, xi_y, c[0], c[1], c[2], c[3], cop_axes[j], a_m, e_m, edges, hull,
           min_cop_distance_m, 1.0, g, no_jac)
    worst = -math.inf
    for r in range(g.shape[0]):
        worst = max(worst, g[r] + bound[r])
    return worst


@njit(cache=True)
def least_violations_into(xi_lin: np.ndarray, cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray,
                          f_lin: np.ndarray, limit_fixed: np.ndarray, limit_w: np.ndarray,
                          limit_a: np.ndarray, limit_b: np.ndarray, a_m: float, e_m: float, edges: np.ndarray,
                          hull: np.ndarray,
                          min_cop_distance_m: float, bound_m: np.ndarray, n_grid: int, n_refine: int,
                          out: np.ndarray) -> None:
    """The least violation v* (K, n_per) [m] of each eq. 9 test over the reachable footsteps, into ``out``
    (``StepAdaptation.mos_feasibility``): v* = max(0, min_F max_r (g_r(xi_lin[k + 1], c(F)) + bound_r)),
    the exact rows (:func:`_edges`) of knot k + 1's expansion XCoM against the BoS of knot j = k + 1 - jj
    (as :func:`edge_linearisations_into`), ``bound_m`` (K, n_per, R) the margin less each row's
    relaxation, F over the reach box of every slot the pair depends on (``limit_a``, ``limit_b`` in the
    frame of the foot it is placed from, as :func:`clip_into_limits`; a slot placed from another slot of
    the pair is placed from that slot's candidate), the other slots at ``f_lin``.

    0 where the expansion point itself is inside (the rows are feasible at F = ``f_lin``, which must be
    inside the reach limits: :func:`clip_into_limits`) and where the pair moves with no footstep (its
    rows are the ZMPs' to meet, as with fixed footsteps). Otherwise the minimum over an ``n_grid`` per
    coordinate grid of the boxes (f_lin included), refined by ``n_refine`` halvings of a compass search
    (each coordinate +-h, clipped into the box; at most 8 sweeps per dimension and halving), stopping at the
    first candidate with v <= 0: an upper
    bound of the true minimum, equal to it where the grid or the search reaches it."""
    n_f = f_lin.shape[0]
    involved = np.empty(n_f, dtype=np.int64)
    lo, hi = np.empty(2 * n_f), np.empty(2 * n_f)
    theta, best, trial = np.empty(2 * n_f), np.empty(2 * n_f), np.empty(2 * n_f)
    f_try, g, c, no_jac = np.empty((n_f, 2)), np.empty(edges.shape[0]), np.empty(4), np.empty((0, 6))
    for k in range(out.shape[0]):
        for jj in range(out.shape[1]):
            j = k + 1 - jj
            out[k, jj] = 0.0
            xi_x, xi_y = xi_lin[k + 1, 0], xi_lin[k + 1, 1]
            bound = bound_m[k, jj]
            worst = _pair_violation(xi_x, xi_y, cop_fixed, cop_w, cop_axes, j, f_lin, a_m, e_m, edges, hull,
                                    min_cop_distance_m, bound, g, c, no_jac)
            if worst <= 0.0:
                continue
            n_inv = 0
            for s in range(n_f):
                involved[s] = -1
                if cop_w[j, 0, s] != 0.0 or cop_w[j, 1, s] != 0.0:
                    involved[s] = n_inv
                    lo[2 * n_inv], hi[2 * n_inv] = -limit_b[s, 1], limit_b[s, 0]
                    lo[2 * n_inv + 1], hi[2 * n_inv + 1] = -limit_b[s, 3], limit_b[s, 2]
                    n_inv += 1
            if n_inv == 0:
                continue
            n_dim = 2 * n_inv
            n_total = n_grid**n_dim
            v_best = worst  # F = f_lin
            for s in range(n_f):
                i = involved[s]
                if i >= 0:  # f_lin in the box coordinates of its base foot (placed from f_lin)
                    bx, by = limit_fixed[s, 0], limit_fixed[s, 1]
                    for t in range(s):
                        bx += limit_w[s, t] * f_lin[t, 0]
                        by += limit_w[s, t] * f_lin[t, 1]
                    rx, ry = f_lin[s, 0] - bx, f_lin[s, 1] - by
                    best[2 * i] = rx * limit_a[s, 0, 0] + ry * limit_a[s, 0, 1]
                    best[2 * i + 1] = rx * limit_a[s, 2, 0] + ry * limit_a[s, 2, 1]
            for idx in range(n_total):
                rest = idx
                for d in range(n_dim):
                    step = rest % n_grid
                    rest //= n_grid
                    theta[d] = lo[d] + (hi[d] - lo[d]) * step / (n_grid - 1)
                _place(theta, involved, f_lin, limit_fixed, limit_w, limit_a, f_try)
                v = _pair_violation(xi_x, xi_y, cop_fixed, cop_w, cop_axes, j, f_try, a_m, e_m, edges, hull,
                                    min_cop_distance_m, bound, g, c, no_jac)
                if v < v_best:
                    v_best = v
                    best[:n_dim] = theta[:n_dim]
                    if v_best <= 0.0:
                        break
            h = 0.5 / (n_grid - 1)
            for _ in range(n_refine):
                if v_best <= 0.0:
                    break
                improved, n_moves = True, 0
                while improved and v_best > 0.0 and n_moves < 8 * n_dim:
                    improved, n_moves = False, n_moves + 1
                    for d in range(n_dim):
                        for sign in (-1.0, 1.0):
                            trial[:n_dim] = best[:n_dim]
                            trial[d] = min(max(best[d] + sign * h * (hi[d] - lo[d]), lo[d]), hi[d])
                            _place(trial, involved, f_lin, limit_fixed, limit_w, limit_a, f_try)
                            v = _pair_violation(xi_x, xi_y, cop_fixed, cop_w, cop_axes, j, f_try, a_m, e_m,
                                                edges, hull, min_cop_distance_m, bound, g, c, no_jac)
                            if v < v_best - 1e-12:
                                v_best = v
                                best[:n_dim] = trial[:n_dim]
                                improved = True
                h *= 0.5
            out[k, jj] = max(v_best, 0.0)


@njit(cache=True)
def held_zmps_into(t_old_s: np.ndarray, t_new_s: np.ndarray, zmp_old_w: np.ndarray, out: np.ndarray) -> None:
    """The previous solution's ZMPs shifted in time, into ``out`` (K, 2): at each new knot t_new_s[k] the ZMP
    of the old interval holding it, i = clip(searchsorted(t_old_s, t_new_s[k], "right") - 1, 0, K - 1) (the
    last one held; ``StepNumbers.pack``'s expansion rollout)."""
    k_n = out.shape[0]
    for k in range(k_n):
        i = min(max(np.searchsorted(t_old_s, t_new_s[k], side="right") - 1, 0), k_n - 1)
        out[k, 0], out[k, 1] = zmp_old_w[i, 0], zmp_old_w[i, 1]


@njit(cache=True)
def xcom_innovation(x0: np.ndarray, t_s: float, knot_t_s: np.ndarray, omega_rps: np.ndarray,
                    com_pos: np.ndarray, com_vel: np.ndarray, zmp: np.ndarray) -> tuple[float, float, float]:
    """(t - t_0 [s], xi_m - xi_p (x, y) [m]) of ``step_numbers._xcom_innovation`` (its formula) for the
    previous solution's knots ``knot_t_s`` (K+1,), ``omega_rps``, ``com_pos``, ``com_vel`` (K+1, 2) and
    ``zmp`` (K, 2); the caller handles "no previous solution" and t_s <= t_0."""
    k = min(np.searchsorted(knot_t_s, t_s, side="right") - 1, zmp.shape[0] - 1)
    w = omega_rps[k]
    grow = math.exp(w * (t_s - knot_t_s[k]))
    d_x = x0[0] + x0[2] / w - (zmp[k, 0] + (com_pos[k, 0] + com_vel[k, 0] / w - zmp[k, 0]) * grow)
    d_y = x0[1] + x0[3] / w - (zmp[k, 1] + (com_pos[k, 1] + com_vel[k, 1] / w - zmp[k, 1]) * grow)
    return t_s - knot_t_s[0], d_x, d_y


@njit(cache=True)
def xcom_into(states: np.ndarray, omega_rps: np.ndarray, out: np.ndarray) -> None:
    """The XCoM xi = c + c_dot / omega (``reference.bos.xcom``, Hof's extrapolated CoM) of the LIP states
    ``states`` (K+1, 4) = (c_x, c_y, v_x, v_y) at the frequencies ``omega_rps`` (K+1,), into ``out``
    (K+1, 2)."""
    for k in range(out.shape[0]):
        out[k, 0] = states[k, 0] + states[k, 2] / omega_rps[k]
        out[k, 1] = states[k, 1] + states[k, 3] / omega_rps[k]


@njit(cache=True)
def relaxation_into(com_pos_w: np.ndarray, com_vel_w: np.ndarray, omega_rps: np.ndarray,
                    cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray, f_xy_w: np.ndarray,
                    a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray,
                    min_cop_distance_m: float, margin_m: float, from_reference: bool, relax: np.ndarray,
                    bound: np.ndarray, double_support: np.ndarray, single_support_relax_max_m: float) -> None:
    """The eq. 9 rows' relaxation relative to the reference (``StepAdaptation.mos_from_reference``) into
    ``relax`` (K, n_per, R) [m], and the rows' bounds ``bound`` = margin - relax (g_lin <= -bound):
    relax[k - 1, jj] = max(g(xi_k) + margin, 0) for knots k = 1..K against the BoS of knot k - jj, with
    xi = c + c_dot / omega the reference's own XCoM (``com_pos_w``, ``com_vel_w`` (K+1, 2), ``omega_rps``
    (K+1,)) and g the exact rows (:func:`_edges`) of the knot's CoP pair with the footsteps at ``f_xy_w``
    (the reference's places; the pair as :func:`bos_rows_into` sums it); 0 everywhere without
    ``from_reference``. A test against a single-support BoS (knot k - jj not in ``double_support``
    (K+1,)) is relaxed by at most ``single_support_relax_max_m`` (the ``StepAdaptation`` field of that
    name; inf: no cap)."""
    c1, c2, g, no_jac = np.empty(2), np.empty(2), np.empty(edges.shape[0]), np.empty((0, 6))
    for k in range(relax.shape[0]):
        xi_x = com_pos_w[k + 1, 0] + com_vel_w[k + 1, 0] / omega_rps[k + 1]
        xi_y = com_pos_w[k + 1, 1] + com_vel_w[k + 1, 1] / omega_rps[k + 1]
        for jj in range(relax.shape[1]):
            if from_reference:
                _pair_cops(cop_fixed, cop_w, k + 1 - jj, f_xy_w, c1, c2)
                j = k + 1 - jj
                _edges(xi_x, xi_y, c1[0], c1[1], c2[0], c2[1], cop_axes[j], a_m, e_m, edges,
                       hull, min_cop_distance_m, 1.0, g, no_jac)
            cap = math.inf if double_support[k + 1 - jj] else single_support_relax_max_m
            for r in range(relax.shape[2]):
                relax[k, jj, r] = min(max(g[r] + margin_m, 0.0), cap) if from_reference else 0.0
                bound[k, jj, r] = margin_m - relax[k, jj, r]


@njit(cache=True)
def feasibility_into(xi_lin: np.ndarray, cop_fixed: np.ndarray, cop_w: np.ndarray, cop_axes: np.ndarray,
                     f_lin: np.ndarray,
                     limit_fixed: np.ndarray, limit_w: np.ndarray, limit_a: np.ndarray, limit_b: np.ndarray,
                     a_m: float, e_m: float, edges: np.ndarray, hull: np.ndarray, min_cop_distance_m: float,
                     margin_m: float,
                     mode: int, n_grid: int, n_refine: int, relax: np.ndarray, bound: np.ndarray,
                     least: np.ndarray, tolerance_m: float) -> tuple[int, float]:
    """``StepAdaptation.mos_feasibility`` in one call: ``f_lin`` (n_f, 2) moved into the reach limits in place
    (:func:`clip_into_limits`), each eq. 9 test's least violation v* at the rows' bounds ``bound`` (K, n_per,
    R) into ``least`` (K, n_per) (:func:`least_violations_into`), and with ``mode`` 1 ("relax") / 2 ("drop")
    the rows of each test with v* > ``tolerance_m`` relaxed by v* / :data:`INACTIVE_ROW_M` in ``relax`` (K,
    n_per, R), their bounds margin - relax in ``bound`` (mode 0, "report": both unchanged; a test within the
    tolerance keeps its rows: ``StepAdaptation.mos_feasibility_tolerance_m``). Returns the number of tests
    with v* != 0 and the largest v* (0 if none)."""
    clip_into_limits(limit_fixed, limit_w, limit_a, limit_b, f_lin)
    least_violations_into(xi_lin, cop_fixed, cop_w, cop_axes, f_lin, limit_fixed, limit_w, limit_a, limit_b,
                          a_m, e_m, edges, hull, min_cop_distance_m, bound, n_grid, n_refine, least)
    n_infeasible, worst = 0, 0.0
    for k in range(relax.shape[0]):
        for jj in range(relax.shape[1]):
            v = least[k, jj]
            n_infeasible += v != 0.0
            worst = max(worst, v)
            if mode == 0 or v <= tolerance_m:
                continue
            _relax_test(relax, bound, k, jj, v if mode == 1 else INACTIVE_ROW_M, margin_m)  # v > tol >= 0
    return n_infeasible, worst
