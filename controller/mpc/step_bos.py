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

import casadi as ca
import numpy as np

from reference.bos import DIAMOND_EDGES, BosParams, bos_edges
from reference.errors import InvalidParameterError

__all__ = ["MIN_COP_DISTANCE_M", "edge_distances", "edge_linearisation", "edge_rows", "edges_for_rows"]

#: CoPs closer than this [m] are held apart in the formula (the BoS is undefined for coincident CoPs;
#: feet never come this close; ``step_kernels.edge_rows_into`` holds them apart alike).
MIN_COP_DISTANCE_M = 1e-3


def edges_for_rows(p: float, n_bos_rows: int) -> np.ndarray:
    """The edges (R, 3) of the BoS polygon of exponent ``p`` as ``n_bos_rows`` footstep-MPC rows
    (``reference.bos.bos_edges``, C-contiguous), or an error naming ``n_bos_rows`` where that polygon has
    another count: the diamond (p = 1) has exactly 4 (an odd count is refused by ``MpcProblemConfig``)."""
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
