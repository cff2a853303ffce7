"""The eq. 9 BoS (reconstruction) of a CoP pair that moves with the footstep variables, as the R edges of its
polygon (``reference.bos.bos_edges``: the diamond p = 1 exactly, R = 4; for p > 1 the inscribed polygon of
``MpcProblemConfig.n_bos_rows`` edges), and its linearisation, in CasADi (the reference formula; the QP's
numbers are its compiled numeric twin, ``step_kernels.edge_rows_into`` / ``edge_linearisations_into``,
equal to rounding).

Pair (c1, c2), NOTES.md: u = (c2 - c1)/L, L = |c2 - c1|, v = (u_y, -u_x), centre m = (c1 + c2)/2,
half-length b = L/2 + e, half-width a. With r = xi - m and each edge's constants (alpha, beta, gamma) the
rows

    g(xi, c1, c2) = (alpha (r . v)/a + beta (r . u)/b - gamma) / sqrt(alpha^2/a^2 + beta^2/b^2)   (eq. 9 rows)

are the signed distances of xi beyond each edge line (unit normals; max_i g = -MoS inside the polygon, as
``reference.bos.bos_halfplanes_from_cops``; the diamond's edges are (s_x, s_y, 1), s = +-1). g is linear in
xi for fixed CoPs but not in the CoPs, so the QP uses its first-order expansion about (xi0, c1_0, c2_0) (the
previous solution):

    g_lin = g0 + G_xi (xi - xi0) + G_1 (c1 - c1_0) + G_2 (c2 - c2_0),

exact when the CoPs do not move (fixed footsteps) and with a second-order error otherwise, bounded by
Taylor's theorem: |g - g_lin| <= 1/2 max ||Hess g|| |delta|^2 over the segment (tested; reported per
solve as ``MpcSolution.bos_linearisation_error_m``).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from reference.bos import (
    DIAMOND_EDGES,
    HULL_EDGES,
    HULL_POLYGON_VERTICES,
    HULL_ROWS,
    BosParams,
    bos_edges,
    mean_yaw_rad,
    unit_polygon,
)
from reference.errors import InvalidParameterError

__all__ = ["MIN_COP_DISTANCE_M", "edge_distances", "edge_linearisation", "edge_rows", "edges_for_rows",
           "hull_linearisation", "hull_numbers", "hull_rows", "sole_axes"]

#: CoPs closer than this [m] are held apart in the formula (the BoS is undefined for coincident CoPs;
#: feet never come this close; ``step_kernels.edge_rows_into`` holds them apart alike).
MIN_COP_DISTANCE_M = 1e-3


def edges_for_rows(p: float, n_bos_rows: int, holds_soles: bool = False) -> np.ndarray:
    """The edges (R, 3) of the BoS polygon of exponent ``p`` as ``n_bos_rows`` footstep-MPC rows
    (``reference.bos.bos_edges``, C-contiguous), or an error naming ``n_bos_rows`` where that polygon has
    another count: the diamond (p = 1) has exactly 4 (an odd count is refused by ``MpcProblemConfig``).
    With ``holds_soles`` the BoS' 6 rows :data:`reference.bos.HULL_EDGES` (:func:`hull_rows`)."""
    if holds_soles:
        if n_bos_rows != HULL_ROWS:
            raise InvalidParameterError("n_bos_rows", n_bos_rows,
                                        f"{HULL_ROWS} with step adaptation and a BoS that holds the soles")
        return HULL_EDGES.copy()  # writeable, as bos_edges' (numba compiles read-only arrays apart)
    edges = np.ascontiguousarray(bos_edges(BosParams(p=p), n_bos_rows))
    if edges.shape[0] != n_bos_rows:
        raise InvalidParameterError("n_bos_rows", n_bos_rows,
                                    f"{edges.shape[0]} with step adaptation and the BoS exponent p = {p:g} "
                                    "(the diamond's edges)")
    return edges


def edge_rows(xi: ca.SX, c1: ca.SX, c2: ca.SX, a: ca.SX, e: ca.SX,
              edges: np.ndarray = DIAMOND_EDGES) -> ca.SX:
    """The R signed edge distances g (R,) [m] of ``xi`` (2,) to the BoS polygon of (c1, c2), ``edges``
    (R, 3) its (alpha, beta, gamma) (module docstring)."""
    d = c2 - c1
    length = ca.fmax(ca.norm_2(d), MIN_COP_DISTANCE_M)
    u = d / length
    v = ca.vertcat(u[1], -u[0])
    r = xi - 0.5 * (c1 + c2)
    b = 0.5 * length + e
    along, across = ca.dot(r, u), ca.dot(r, v)
    return ca.vertcat(*[(al * across / a + be * along / b - ga) / ca.sqrt(al**2 / a**2 + be**2 / b**2)
                        for al, be, ga in np.asarray(edges, dtype=float).tolist()])


def _symbols() -> tuple[ca.SX, ...]:
    return (ca.SX.sym("xi", 2), ca.SX.sym("c1", 2), ca.SX.sym("c2", 2), ca.SX.sym("a"), ca.SX.sym("e"))


def edge_distances(edges: np.ndarray = DIAMOND_EDGES) -> ca.Function:
    """CasADi function (xi, c1, c2, a, e) -> g (R,): the exact rows (numeric evaluation, ``.map``)."""
    xi, c1, c2, a, e = _symbols()
    return ca.Function("edge_rows", [xi, c1, c2, a, e], [edge_rows(xi, c1, c2, a, e, edges)])


def edge_linearisation(edges: np.ndarray = DIAMOND_EDGES) -> ca.Function:
    """CasADi function (xi0, c1_0, c2_0, a, e) -> (g0 (R,), G_xi (R, 2), G_1 (R, 2), G_2 (R, 2))."""
    xi, c1, c2, a, e = _symbols()
    g = edge_rows(xi, c1, c2, a, e, edges)
    return ca.Function("edge_linearisation", [xi, c1, c2, a, e],
                       [g, ca.jacobian(g, xi), ca.jacobian(g, c1), ca.jacobian(g, c2)])


def hull_numbers(sole_length_m: float, sole_width_m: float, p: float) -> np.ndarray:
    """The compiled soles' rows' shape array (19,) (``step_kernels._hull_rows``): (length, width, p) [m, m, -]
    and the unit superellipse's :data:`reference.bos.HULL_POLYGON_VERTICES` vertices (P_k, Q_k)
    (``reference.bos.unit_polygon``); a zero length: eq. 9's rows alone."""
    return np.concatenate([[sole_length_m, sole_width_m, p], unit_polygon(p, HULL_POLYGON_VERTICES).ravel()])


def sole_axes(yaw_1_rad: float, yaw_2_rad: float) -> np.ndarray:
    """The compiled rows' axes of a CoP pair's soles (6,): (cos, sin) of each yaw [rad] and of their circular
    mean (``reference.bos.mean_yaw_rad``), as ``step_kernels.knot_rows`` writes ``cop_axes``."""
    mean = mean_yaw_rad(yaw_1_rad, yaw_2_rad)
    return np.array([math.cos(yaw_1_rad), math.sin(yaw_1_rad), math.cos(yaw_2_rad), math.sin(yaw_2_rad),
                     math.cos(mean), math.sin(mean)])


def hull_rows(xi: ca.SX, c1: ca.SX, c2: ca.SX, yaw_1: ca.SX, yaw_2: ca.SX, a: ca.SX, e: ca.SX,
              sole_length_m: float, sole_width_m: float, p: float) -> ca.SX:
    """The 6 rows g (6,) [m] of ``xi`` (2,) against the BoS of (c1, c2) that holds the soles
    (``reference.bos.bos_halfplanes_from_cops``' rows: g_r = n_r . xi - max over the 16 candidate points of
    n_r . p, the normals of ``reference.bos.hull_row_normals``, the points of
    ``reference.bos.hull_candidates``), in CasADi: the reference formula of the compiled
    ``step_kernels._hull_rows`` (its Jacobian is CasADi's of the max's active branch)."""
    d = c2 - c1
    length = ca.fmax(ca.norm_2(d), MIN_COP_DISTANCE_M)
    u = d / length
    v = ca.vertcat(u[1], -u[0])
    m = 0.5 * (c1 + c2)
    b = 0.5 * length + e
    ps = ca.atan2(ca.sin(yaw_1) + ca.sin(yaw_2), ca.cos(yaw_1) + ca.cos(yaw_2))
    t = ca.vertcat(ca.cos(ps), ca.sin(ps))
    s = ca.vertcat(-t[1], t[0])
    unit = unit_polygon(p, HULL_POLYGON_VERTICES)
    pts = [m + a * float(pk) * v + b * float(qk) * u for pk, qk in unit.tolist()]
    for cop, yaw in ((c1, yaw_1), (c2, yaw_2)):
        f_t = ca.vertcat(ca.cos(yaw), ca.sin(yaw))
        f_s = ca.vertcat(-f_t[1], f_t[0])
        for sl, sw in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            pts.append(cop + sl * 0.5 * sole_length_m * f_t + sw * 0.5 * sole_width_m * f_s)
    rows = []
    for n in (v, -v, t, -t, s, -s):
        reach = ca.dot(n, pts[0])
        for q in pts[1:]:
            reach = ca.fmax(reach, ca.dot(n, q))
        rows.append(ca.dot(n, xi) - reach)
    return ca.vertcat(*rows)


def hull_linearisation(sole_length_m: float, sole_width_m: float, p: float) -> ca.Function:
    """CasADi function (xi0, c1_0, c2_0, yaw_1, yaw_2, a, e) -> (g0 (6,), G_xi (6, 2), G_1 (6, 2),
    G_2 (6, 2)) of :func:`hull_rows`."""
    xi, c1, c2, a, e = _symbols()
    yaw_1, yaw_2 = ca.SX.sym("yaw_1"), ca.SX.sym("yaw_2")
    g = hull_rows(xi, c1, c2, yaw_1, yaw_2, a, e, sole_length_m, sole_width_m, p)
    return ca.Function("hull_linearisation", [xi, c1, c2, yaw_1, yaw_2, a, e],
                       [g, ca.jacobian(g, xi), ca.jacobian(g, c1), ca.jacobian(g, c2)])
