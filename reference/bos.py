"""Base of support and margin of stability, eq. (9) (reconstructed, see NOTES.md), and the XCoM.

Eq. (9) is missing from the paper. The BoS implemented here is the reconstruction of NOTES.md, written in
saddle-space axes (eq. 1) with the CoPs on the y_SS axis at y_R and y_L:

    y_c = (y_L + y_R)/2,  b = (y_L - y_R)/2 + e,  BoS = {(x_S, y_S): (|x_S|/a)^p + (|y_S - y_c|/b)^p <= 1}

p = 1 (default) is a diamond with its diagonals on the SS axes, p = 2 an ellipse; p, a, e are parameters
(a = e = d_h/2 = 5 cm reproduces the paper's claims). y_c is measured from the CoP midpoint, so the shape
does not depend on the leg lengths, which only move the SS origin along y_SS. MoS is the signed distance
from a point (the XCoM) to the border, positive inside.

With ``BosParams.sole_length_m`` / ``sole_width_m`` > 0 the BoS is the convex hull of that superellipse and
a rectangle of those sizes centred on each CoP along its foot's yaw (the soles, less an inset): the
paper's eq. 9 joined to Hof's support polygon (README, "the soles' hull"). Eq. 9 alone is thin at its two
CoPs (its width there is a e / b, 4 cm for Talos' ellipse against a 13 x 21 cm sole), so an XCoM over the
sole's heel or toe, which the ZMP can still hold, would count as outside. The hull needs each CoP's yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reference.errors import GeometryError, InvalidParameterError
from reference.support import convex_hull, sole_corners
from reference.validation import as_points, check_finite, check_positive

__all__ = ["DIAMOND_EDGES", "HULL_EDGES", "HULL_POLYGON_VERTICES", "HULL_ROWS", "BosParams", "bos_edges",
           "bos_halfplanes_from_cops", "bos_hull_vertices", "bos_polygon_vertices", "check_bos_exponent",
           "check_bos_soles",
           "hull_candidates", "hull_row_normals", "mean_yaw_rad", "mos", "unit_polygon", "xcom"]

_POLYLINE_SEGMENTS_PER_QUADRANT = 128
_CHUNK_POINTS = 8192


def check_bos_exponent(name: str, p: float) -> None:
    """Raise unless ``p`` is a finite superellipse exponent >= 1 (a convex BoS), naming ``name``."""
    check_finite(name, p)
    if p < 1.0:
        raise InvalidParameterError(name, p, "an exponent >= 1 (a convex BoS)")


def check_bos_soles(length_name: str, length_m: float, width_name: str, width_m: float) -> None:
    """Raise unless the BoS' sole rectangle is none (0 x 0: eq. 9 alone) or a real one (both > 0), naming the
    field at fault."""
    check_positive(length_name, length_m, allow_zero=True)
    check_positive(width_name, width_m, allow_zero=True)
    if (length_m > 0.0) != (width_m > 0.0):
        raise InvalidParameterError(width_name, width_m,
                                    f"a width > 0 with {length_name} > 0 (and 0 with 0: eq. 9 alone)")


@dataclass(frozen=True)
class BosParams:
    """Shape of the eq. (9) BoS (reconstruction).

    Attributes:
        p: exponent of the superellipse, >= 1 (convex); 1 = diamond, 2 = ellipse.
        a_m: half-width along x_SS [m].
        e_m: extension of the half-length along y_SS beyond each CoP [m].
        sole_length_m, sole_width_m: a rectangle centred on each CoP, its length along the foot's yaw [m],
            that the BoS holds too (the convex hull; module docstring); 0 and 0 (default): eq. 9 alone.
    """

    p: float = 1.0
    a_m: float = 0.05
    e_m: float = 0.05
    sole_length_m: float = 0.0
    sole_width_m: float = 0.0

    def __post_init__(self) -> None:
        check_bos_exponent("p", self.p)
        check_positive("a_m", self.a_m)
        check_positive("e_m", self.e_m)
        check_bos_soles("sole_length_m", self.sole_length_m, "sole_width_m", self.sole_width_m)

    @property
    def has_soles(self) -> bool:
        """Whether the BoS is the hull of eq. 9's superellipse and the soles (module docstring)."""
        return self.sole_length_m > 0.0

    @classmethod
    def from_d_h(cls, d_h_m: float, p: float = 1.0) -> BosParams:
        """a = e = d_h / 2 (NOTES.md); d_h is the heel-to-extrapolated-CoP distance [m]."""
        check_positive("d_h_m", d_h_m)
        return cls(p=p, a_m=0.5 * d_h_m, e_m=0.5 * d_h_m)


def _bos_frames(cop_left_w, cop_right_w):
    """Centre (N,2), x_SS and y_SS unit axes (N,2) and half-length b minus e (N,) of each CoP pair."""
    left = as_points("cop_left_w", cop_left_w)
    right = as_points("cop_right_w", cop_right_w)
    if len(left) != len(right) and 1 not in (len(left), len(right)):
        raise InvalidParameterError("cop_right_w", right.shape, f"{len(left)} or 1 rows like cop_left_w")
    seg = left - right
    dist = np.hypot(seg[:, 0], seg[:, 1])
    if np.any(dist < 1e-6):
        raise GeometryError("CoPs coincide: the eq. (9) BoS is undefined")
    u_y = seg / dist[:, None]
    u_x = np.stack([u_y[:, 1], -u_y[:, 0]], axis=1)
    return 0.5 * (left + right), u_x, u_y, 0.5 * dist


def _to_local(points_w, cop_left_w, cop_right_w, params: BosParams):
    pts = as_points("points_w", points_w)
    centre, u_x, u_y, half = _bos_frames(cop_left_w, cop_right_w)
    rel = pts - centre
    xs = np.abs(np.sum(rel * u_x, axis=1))
    ys = np.abs(np.sum(rel * u_y, axis=1))
    b = half + params.e_m
    return xs, ys, np.broadcast_to(b, xs.shape)


def _segment_distance(qx, qy, x0, y0, x1, y1):
    """Distance from points (qx, qy) to segments (x0, y0)-(x1, y1), all broadcastable."""
    dx, dy = x1 - x0, y1 - y0
    t = np.clip(((qx - x0) * dx + (qy - y0) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(qx - x0 - t * dx, qy - y0 - t * dy)


def _diamond_sd(xs, ys, a, b):
    dist = _segment_distance(xs, ys, a, 0.0, 0.0, b)
    inside = xs / a + ys / b <= 1.0
    return np.where(inside, dist, -dist)


def _superellipse_sd(xs, ys, a, b, p):
    theta = np.linspace(0.0, 0.5 * np.pi, _POLYLINE_SEGMENTS_PER_QUADRANT + 1)
    cx = np.cos(theta) ** (2.0 / p)
    cy = np.sin(theta) ** (2.0 / p)
    out = np.empty_like(xs)
    for lo in range(0, len(xs), _CHUNK_POINTS):
        sl = slice(lo, lo + _CHUNK_POINTS)
        vx = a * cx[None, :]
        vy = b[sl, None] * cy[None, :]
        d = _segment_distance(xs[sl, None], ys[sl, None], vx[:, :-1], vy[:, :-1], vx[:, 1:], vy[:, 1:])
        dist = d.min(axis=1)
        inside = (xs[sl] / a) ** p + (ys[sl] / b[sl]) ** p <= 1.0
        out[sl] = np.where(inside, dist, -dist)
    return out


def mos(
    points_w: np.ndarray,
    cop_left_w: np.ndarray,
    cop_right_w: np.ndarray,
    params: BosParams | None = None,
    yaw_left_rad: float | np.ndarray | None = None,
    yaw_right_rad: float | np.ndarray | None = None,
) -> np.ndarray:
    """Margin of stability [m]: signed distance of each point to the eq. (9) BoS border, positive inside.

    Exact for the diamond (p = 1). For other p the border is a polyline of 128 chords per quadrant with its
    vertices on the curve; the distance error is below the largest chord sagitta (about 1e-5 m for the
    default sizes). The value is invariant under rigid motions, so the same call gives the MoS in SS:
    pass SS points with ``frame.cop_left_ss`` and ``frame.cop_right_ss`` of :func:`saddle_frame`.

    Args:
        points_w: test points (N, 2) in TS [m], usually the XCoM (:func:`xcom`).
        cop_left_w, cop_right_w: extrapolated CoPs, (2,) or (N, 2) in TS [m].
        params: BoS shape; default :class:`BosParams` ().
        yaw_left_rad, yaw_right_rad: the yaw of each CoP's foot, a scalar or (N,) [rad]; needed (and only
            used) where ``params.has_soles``: the distance to the hull of the superellipse's polyline and
            the sole rectangles, exact for that polygon (:func:`bos_hull_vertices`).

    Returns:
        MoS (N,) [m].
    """
    params = params or BosParams()
    if params.has_soles:
        return _hull_sd(points_w, cop_left_w, cop_right_w, params, yaw_left_rad, yaw_right_rad)
    xs, ys, b = _to_local(points_w, cop_left_w, cop_right_w, params)
    if params.p == 1.0:
        return _diamond_sd(xs, ys, params.a_m, b)
    return _superellipse_sd(xs, ys, params.a_m, np.ascontiguousarray(b, dtype=float), params.p)


def _sole_yaws(params: BosParams, n: int, yaw_left_rad, yaw_right_rad) -> np.ndarray:
    """The (n, 2) yaws [rad] of the CoPs' soles (left, right), checked: needed where the BoS holds them."""
    out = np.empty((n, 2))
    for i, (name, yaw) in enumerate((("yaw_left_rad", yaw_left_rad), ("yaw_right_rad", yaw_right_rad))):
        if yaw is None:
            raise InvalidParameterError(name, None, "the CoPs' sole yaws [rad]: the BoS holds the soles "
                                        f"({params.sole_length_m:g} x {params.sole_width_m:g} m)")
        check_finite(name, yaw)
        arr = np.asarray(yaw, dtype=float).reshape(-1)
        if arr.size not in (1, n):
            raise InvalidParameterError(name, arr.shape, f"a scalar or {n} yaws")
        out[:, i] = arr
    return out


def bos_hull_vertices(cop_left_w: np.ndarray, cop_right_w: np.ndarray, params: BosParams,
                      yaw_left_rad: float, yaw_right_rad: float) -> np.ndarray:
    """Vertices (M, 2), counter-clockwise, in TS [m], of one CoP pair's BoS where ``params.has_soles``: the
    convex hull of the superellipse (the 512-vertex polyline :func:`mos` uses) and the two sole rectangles
    (module docstring; :func:`hull_candidates` with 512 vertices)."""
    return convex_hull(hull_candidates(cop_left_w, cop_right_w, params, yaw_left_rad, yaw_right_rad,
                                       4 * _POLYLINE_SEGMENTS_PER_QUADRANT))


#: Rows of the BoS where it holds the soles (:func:`bos_halfplanes_from_cops`), and the vertices of the
#: eq. 9 polygon among its candidate points (:func:`hull_candidates`).
HULL_ROWS = 6
HULL_POLYGON_VERTICES = 8
#: The rows of :func:`hull_row_normals` as (kind, sign, 0): kind 0 across the CoP pair (v), 1 along the feet's
#: mean yaw (t), 2 across it (s); what the footstep MPC takes as its "edges" for the count and order of its
#: rows (``controller.mpc.step_kernels._hull_rows`` computes them in this order).
HULL_EDGES = np.array([[kind, sign, 0.0] for kind in range(3) for sign in (1.0, -1.0)])
HULL_EDGES.setflags(write=False)


def hull_row_normals(u_pair: np.ndarray, mean_yaw_rad: np.ndarray) -> np.ndarray:
    """The :data:`HULL_ROWS` unit normals (N, 6, 2) of the soles' BoS rows, in this order: +v, -v, +t, -t,
    +s, -s, with u (N, 2) the unit CoP pair axis (y_SS, right -> left CoP), v = (u_y, -u_x) (x_SS),
    t = (cos, sin) of the feet's mean yaw (N,) and s = t turned by +90 degrees. The hull of a sole and its
    translate has exactly these edges (the sole's four, two along the pair); a row along the pair would
    only touch it at a corner."""
    u = np.asarray(u_pair, dtype=float).reshape(-1, 2)
    v = np.stack([u[:, 1], -u[:, 0]], axis=1)
    yaw = np.asarray(mean_yaw_rad, dtype=float).reshape(-1)
    t = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
    s_ax = np.stack([-t[:, 1], t[:, 0]], axis=1)
    return np.stack([v, -v, t, -t, s_ax, -s_ax], axis=1)


def mean_yaw_rad(yaw_a_rad: np.ndarray, yaw_b_rad: np.ndarray) -> np.ndarray:
    """Circular mean of two yaws [rad] (the soles' rows' axes)."""
    return np.arctan2(np.sin(yaw_a_rad) + np.sin(yaw_b_rad), np.cos(yaw_a_rad) + np.cos(yaw_b_rad))


def hull_candidates(cop_left_w: np.ndarray, cop_right_w: np.ndarray, params: BosParams,
                    yaw_left_rad: float, yaw_right_rad: float,
                    n_vertices: int = HULL_POLYGON_VERTICES) -> np.ndarray:
    """The candidate points (n_vertices + 8, 2) [m] of one pair's BoS that holds the soles: the eq. 9
    polygon's ``n_vertices`` vertices (:func:`unit_polygon` at equally spaced angles from the +x_SS tip; for
    p = 1 with the 8 of the rows, the 4 tips and the 4 edge midpoints), then the left sole's 4 corners and
    the right's (:func:`reference.support.sole_corners`). With the default 8 vertices: the rows'
    (:func:`bos_halfplanes_from_cops`); with 512: the hull :func:`mos` measures."""
    left, right = np.asarray(cop_left_w, dtype=float)[:2], np.asarray(cop_right_w, dtype=float)[:2]
    centre, u_x, u_y, half = _bos_frames(left, right)
    unit = unit_polygon(params.p, n_vertices)
    local = unit * [params.a_m, float(half[0]) + params.e_m]
    return np.vstack([centre[0] + local @ np.stack([u_x[0], u_y[0]]),
                      sole_corners(left, float(yaw_left_rad), params.sole_length_m, params.sole_width_m),
                      sole_corners(right, float(yaw_right_rad), params.sole_length_m, params.sole_width_m)])


def unit_polygon(p: float, n: int) -> np.ndarray:
    """(cos, sin) of n equally spaced angles from 0, each raised to 2 / p keeping its sign (n, 2): the unit
    superellipse's points (the compiled rows, ``controller.mpc.step_kernels``, compute the same)."""
    th = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(th), np.sin(th)
    return np.stack([np.sign(c) * np.abs(c) ** (2.0 / p), np.sign(s) * np.abs(s) ** (2.0 / p)], axis=1)


def _hull_halfplanes(cop_left_w, cop_right_w, params: BosParams, n_rows: int, yaw_left_rad, yaw_right_rad):
    if n_rows < HULL_ROWS:
        raise InvalidParameterError("n_rows", n_rows, f">= {HULL_ROWS}: the rows of a BoS holding the soles")
    centre, _, u_y, _ = _bos_frames(cop_left_w, cop_right_w)
    n = len(centre)
    yaws = _sole_yaws(params, n, yaw_left_rad, yaw_right_rad)
    left = np.broadcast_to(as_points("cop_left_w", cop_left_w), (n, 2))
    right = np.broadcast_to(as_points("cop_right_w", cop_right_w), (n, 2))
    a_out = hull_row_normals(u_y, mean_yaw_rad(yaws[:, 0], yaws[:, 1]))
    b_out = np.empty((n, HULL_ROWS))
    for i in range(n):
        pts = hull_candidates(left[i], right[i], params, yaws[i, 0], yaws[i, 1])
        b_out[i] = (pts @ a_out[i].T).max(axis=0)
    idx = np.arange(n_rows) % HULL_ROWS  # padded with repeated rows, as the diamond's
    return a_out[:, idx], b_out[:, idx]


def _hull_sd(points_w, cop_left_w, cop_right_w, params: BosParams, yaw_left_rad, yaw_right_rad):
    """:func:`mos` where the BoS holds the soles: the signed distance to each pair's hull polygon
    (:func:`bos_hull_vertices`; built once per distinct pair and yaws), positive inside."""
    pts = as_points("points_w", points_w)
    n = len(pts)
    left, right = as_points("cop_left_w", cop_left_w), as_points("cop_right_w", cop_right_w)
    for name, arr in (("cop_left_w", left), ("cop_right_w", right)):
        if len(arr) not in (1, n):
            raise InvalidParameterError(name, arr.shape, f"1 or {n} rows like points_w")
    yaws = _sole_yaws(params, n, yaw_left_rad, yaw_right_rad)
    keys = np.hstack([np.broadcast_to(left, (n, 2)), np.broadcast_to(right, (n, 2)), yaws])
    out = np.empty(n)
    if n == 0:
        return out
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    for g, key in enumerate(uniq):
        sel = np.flatnonzero(inverse.reshape(-1) == g)
        verts = bos_hull_vertices(key[0:2], key[2:4], params, key[4], key[5])
        nxt = np.roll(verts, -1, axis=0)
        edge = nxt - verts
        normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.hypot(edge[:, 0], edge[:, 1])[:, None]
        q = pts[sel]
        inner = (np.sum(normal * verts, axis=1)[None, :] - q @ normal.T).min(axis=1)
        dist = _segment_distance(q[:, 0, None], q[:, 1, None], verts[None, :, 0], verts[None, :, 1],
                                 nxt[None, :, 0], nxt[None, :, 1]).min(axis=1)
        out[sel] = np.where(inner >= 0.0, inner, -dist)
    return out


def xcom(com_w: np.ndarray, com_vel_w: np.ndarray, omega0_rps: float | np.ndarray, *,
         validate: bool = True) -> np.ndarray:
    """Extrapolated CoM (Hof) / DCM / capture point, ``xi = c + c_dot / omega0`` [m]: the one definition.

    Args:
        com_w: CoM position (..., 2) or (..., 3) [m] (only x and y are used).
        com_vel_w: CoM velocity, same shape [m/s].
        omega0_rps: LIP frequency sqrt(g / z) [rad/s], a scalar or one per point (...,).
        validate: check the inputs (off only for callers whose inputs are validated already, e.g. the
            MPC's own rollout with its checked omega, the planner's samples).

    Returns:
        (..., 2) [m]. Raises :class:`InvalidParameterError` for a non-finite input or omega0 <= 0.
    """
    omega = np.asarray(omega0_rps, dtype=float)
    if validate and omega.size and not omega.min() > 0.0:  # also NaN; no points: nothing to check
        raise InvalidParameterError("omega0_rps", omega0_rps, "a number > 0")
    xi = (np.asarray(com_w, dtype=float)[..., :2]
          + np.asarray(com_vel_w, dtype=float)[..., :2] / (omega[..., None] if omega.ndim else omega))
    if validate and not np.isfinite(xi).all():  # name the culprit
        check_finite("com_w", com_w)
        check_finite("com_vel_w", com_vel_w)
        raise InvalidParameterError("omega0_rps", omega0_rps, "a number > 0 giving a finite XCoM")
    return xi


def bos_polygon_vertices(params: BosParams, half_length_m: float, n_vertices: int) -> np.ndarray:
    """Vertices (n, 2) of a polygon inscribed in the BoS, local axes (x_SS, y_SS - y_c), counter-clockwise.

    Uses the superellipse parameterisation x = a c|c|^(2/p - 1), y = b s|s|^(2/p - 1) at equally spaced
    angles starting on the +x_SS tip, so the four tips are vertices whenever n is a multiple of 4. For
    p = 1 only the 4 tips are returned (the diamond is exact).
    """
    b = half_length_m + params.e_m
    if params.p == 1.0:
        return np.array([[params.a_m, 0.0], [0.0, b], [-params.a_m, 0.0], [0.0, -b]])
    return unit_polygon(params.p, n_vertices) * [params.a_m, b]


#: :func:`bos_edges` of the diamond (p = 1): its 4 edges as (alpha, beta, gamma) = (s_x, s_y, 1), in the
#: order (s_x, s_y) = (+, +), (+, -), (-, +), (-, -).
DIAMOND_EDGES = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 1.0], [-1.0, 1.0, 1.0], [-1.0, -1.0, 1.0]])
DIAMOND_EDGES.setflags(write=False)


def bos_edges(params: BosParams, n_rows: int) -> np.ndarray:
    """The edges (R, 3) of the polygon :func:`bos_polygon_vertices` inscribes in the BoS, as constants
    (alpha, beta, gamma) that do not depend on a or b: with the vertices at (a P_k, b Q_k) (P, Q the unit
    superellipse at equally spaced angles), edge k from vertex k to k + 1 is

        alpha = Q_{k+1} - Q_k,  beta = -(P_{k+1} - P_k),  gamma = alpha P_k + beta Q_k,

    and the point (x_S, y_S - y_c) = (across, along) lies at the signed distance

        g_k = (alpha across / a + beta along / b - gamma) / sqrt(alpha^2 / a^2 + beta^2 / b^2)

    beyond that edge's line (unit normal, outward; max_k g_k = -MoS inside the polygon). The diamond
    (p = 1: R = 4 whatever ``n_rows``) is :data:`DIAMOND_EDGES`, exact; for p > 1 R = ``n_rows`` (>= 4) edges
    of an inscribed, conservative polygon, the same one as :func:`bos_halfplanes_from_cops`'. This is how the
    step-adjusting MPC writes its eq. 9 rows (``controller.mpc.step_bos``), for any p."""
    if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")
    if params.p == 1.0:
        return DIAMOND_EDGES.copy()
    unit = bos_polygon_vertices(BosParams(p=params.p, a_m=1.0, e_m=1.0), 0.0, int(n_rows))
    nxt = np.roll(unit, -1, axis=0)
    alpha, beta = nxt[:, 1] - unit[:, 1], -(nxt[:, 0] - unit[:, 0])
    return np.stack([alpha, beta, alpha * unit[:, 0] + beta * unit[:, 1]], axis=1)


def bos_halfplanes_from_cops(
    cop_left_w: np.ndarray,
    cop_right_w: np.ndarray,
    params: BosParams | None = None,
    n_rows: int = 8,
    yaw_left_rad: float | np.ndarray | None = None,
    yaw_right_rad: float | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The eq. (9) BoS of each CoP pair as ``A x <= b`` in TS, with unit-norm rows.

    ``b - A x`` is then the distance to each edge line, and ``min(b - A x)`` equals :func:`mos` inside a
    diamond exactly; for p > 1 the polygon is inscribed (conservative) with n_rows edges. Diamonds have 4
    edges and are padded with repeated rows, so every pair gives exactly n_rows rows.

    Where ``params.has_soles`` (the yaws of each CoP's foot, scalars or (N,) [rad], are then needed) the
    rows are the :data:`HULL_ROWS` = 6 half-planes :func:`hull_row_normals` names (across the CoP pair,
    along and across the feet's mean yaw; padded with repeated rows to n_rows >= 6), each at the largest
    reach along its normal of the candidate points (:func:`hull_candidates`: the eq. 9 polygon of
    :data:`HULL_POLYGON_VERTICES` vertices and the 8 sole corners): the hull of those points exactly where
    its edges have these normals, i.e. whenever the two soles have the same yaw and eq. 9's polygon lies
    inside the soles' hull (Talos: a = e = 5.25 cm < the soles' inset half-width 5.5 cm); otherwise a
    polygon around it (tested). The footstep MPC's rows are the same (``controller.mpc.step_bos.hull_rows``,
    exactly 6).

    Returns:
        A (N, n_rows, 2), b (N, n_rows).
    """
    params = params or BosParams()
    if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")
    if params.has_soles:
        return _hull_halfplanes(cop_left_w, cop_right_w, params, n_rows, yaw_left_rad, yaw_right_rad)
    centre, u_x, u_y, half = _bos_frames(cop_left_w, cop_right_w)
    n = len(centre)
    a_out = np.empty((n, n_rows, 2))
    b_out = np.empty((n, n_rows))
    rot = np.stack([u_x, u_y], axis=2)  # (N, 2, 2): local -> TS
    for i in range(n):
        verts = bos_polygon_vertices(params, float(half[i]), n_rows)
        edges = np.roll(verts, -1, axis=0) - verts
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        offsets = np.sum(normals * verts, axis=1)
        normals_w = normals @ rot[i].T
        rows = len(verts)
        idx = np.arange(n_rows) % rows
        a_out[i] = normals_w[idx]
        b_out[i] = offsets[idx] + normals_w[idx] @ centre[i]
    return a_out, b_out
