"""Base of support and margin of stability, eq. (9) (reconstructed, see NOTES.md), and the XCoM.

Eq. (9) is missing from the paper. The BoS implemented here is the reconstruction of NOTES.md, written in
saddle-space axes (eq. 1) with the CoPs on the y_SS axis at y_R and y_L:

    y_c = (y_L + y_R)/2,  b = (y_L - y_R)/2 + e,  BoS = {(x_S, y_S): (|x_S|/a)^p + (|y_S - y_c|/b)^p <= 1}

p = 1 (default) is a diamond with its diagonals on the SS axes, p = 2 an ellipse; p, a, e are parameters
(a = e = d_h/2 = 5 cm reproduces the paper's claims). y_c is measured from the CoP midpoint, so the shape
does not depend on the leg lengths, which only move the SS origin along y_SS. MoS is the signed distance
from a point (the XCoM) to the border, positive inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reference.errors import GeometryError, InvalidParameterError
from reference.validation import as_points, check_finite, check_positive

__all__ = ["DIAMOND_EDGES", "BosParams", "bos_edges", "bos_halfplanes_from_cops", "bos_polygon_vertices",
           "check_bos_exponent", "mos", "xcom"]

_POLYLINE_SEGMENTS_PER_QUADRANT = 128
_CHUNK_POINTS = 8192


def check_bos_exponent(name: str, p: float) -> None:
    """Raise unless ``p`` is a finite superellipse exponent >= 1 (a convex BoS), naming ``name``."""
    check_finite(name, p)
    if p < 1.0:
        raise InvalidParameterError(name, p, "an exponent >= 1 (a convex BoS)")


@dataclass(frozen=True)
class BosParams:
    """Shape of the eq. (9) BoS (reconstruction).

    Attributes:
        p: exponent of the superellipse, >= 1 (convex); 1 = diamond, 2 = ellipse.
        a_m: half-width along x_SS [m].
        e_m: extension of the half-length along y_SS beyond each CoP [m].
    """

    p: float = 1.0
    a_m: float = 0.05
    e_m: float = 0.05

    def __post_init__(self) -> None:
        check_bos_exponent("p", self.p)
        check_positive("a_m", self.a_m)
        check_positive("e_m", self.e_m)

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

    Returns:
        MoS (N,) [m].
    """
    params = params or BosParams()
    xs, ys, b = _to_local(points_w, cop_left_w, cop_right_w, params)
    if params.p == 1.0:
        return _diamond_sd(xs, ys, params.a_m, b)
    return _superellipse_sd(xs, ys, params.a_m, np.ascontiguousarray(b, dtype=float), params.p)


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
    th = 2.0 * np.pi * np.arange(n_vertices) / n_vertices
    c, s = np.cos(th), np.sin(th)
    ex = 2.0 / params.p
    return np.stack([params.a_m * np.sign(c) * np.abs(c) ** ex, b * np.sign(s) * np.abs(s) ** ex], axis=1)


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
) -> tuple[np.ndarray, np.ndarray]:
    """The eq. (9) BoS of each CoP pair as ``A x <= b`` in TS, with unit-norm rows.

    ``b - A x`` is then the distance to each edge line, and ``min(b - A x)`` equals :func:`mos` inside a
    diamond exactly; for p > 1 the polygon is inscribed (conservative) with n_rows edges. Diamonds have 4
    edges and are padded with repeated rows, so every pair gives exactly n_rows rows.

    Returns:
        A (N, n_rows, 2), b (N, n_rows).
    """
    params = params or BosParams()
    if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")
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
