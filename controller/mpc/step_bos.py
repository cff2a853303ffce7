"""The eq. 9 BoS (reconstruction, diamond p = 1) of a CoP pair that moves with the footstep variables, and
its linearisation, in CasADi (used symbolically in the QP; the report's exact rows are its compiled numeric
twin, ``step_kernels.diamond_rows_into``, equal to rounding).

Diamond of the pair (c1, c2), NOTES.md: u = (c2 - c1)/L, L = |c2 - c1|, v = (u_y, -u_x), centre
m = (c1 + c2)/2, half-length b = L/2 + e, half-width a. With r = xi - m the four rows (s_x, s_y = +-1)

    g(xi, c1, c2) = (s_x (r . v)/a + s_y (r . u)/b - 1) / sqrt(1/a^2 + 1/b^2)          (eq. 9 rows)

are the signed distances of xi beyond each edge line (unit normals; max_i g = -MoS inside the diamond, as
``reference.bos.bos_halfplanes_from_cops``). g is linear in xi for fixed CoPs but not in the CoPs, so the
QP uses its first-order expansion about (xi0, c1_0, c2_0) (the previous solution):

    g_lin = g0 + G_xi (xi - xi0) + G_1 (c1 - c1_0) + G_2 (c2 - c2_0),

exact when the CoPs do not move (fixed footsteps) and with a second-order error otherwise, bounded by
Taylor's theorem: |g - g_lin| <= 1/2 max ||Hess g|| |delta|^2 over the segment (tested; reported per
solve as ``MpcSolution.bos_linearisation_error_m``).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["MIN_COP_DISTANCE_M", "diamond_distances", "diamond_linearisation", "diamond_rows"]

_ROWS = ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))
#: CoPs closer than this [m] are held apart in the formula (the diamond is undefined for coincident CoPs;
#: feet never come this close; ``step_kernels.diamond_rows_into`` holds them apart alike).
MIN_COP_DISTANCE_M = 1e-3


def diamond_rows(xi: ca.SX, c1: ca.SX, c2: ca.SX, a: ca.SX, e: ca.SX) -> ca.SX:
    """The 4 signed edge distances g (4,) [m] of ``xi`` (2,) to the diamond of (c1, c2) (module docstring)."""
    d = c2 - c1
    length = ca.fmax(ca.norm_2(d), MIN_COP_DISTANCE_M)
    u = d / length
    v = ca.vertcat(u[1], -u[0])
    r = xi - 0.5 * (c1 + c2)
    b = 0.5 * length + e
    along, across = ca.dot(r, u), ca.dot(r, v)
    scale = 1.0 / ca.sqrt(1.0 / a**2 + 1.0 / b**2)
    return ca.vertcat(*[(sx * across / a + sy * along / b - 1.0) * scale for sx, sy in _ROWS])


def _symbols() -> tuple[ca.SX, ...]:
    return (ca.SX.sym("xi", 2), ca.SX.sym("c1", 2), ca.SX.sym("c2", 2), ca.SX.sym("a"), ca.SX.sym("e"))


def diamond_distances() -> ca.Function:
    """CasADi function (xi, c1, c2, a, e) -> g (4,): the exact rows (numeric evaluation, ``.map``)."""
    xi, c1, c2, a, e = _symbols()
    return ca.Function("diamond_rows", [xi, c1, c2, a, e], [diamond_rows(xi, c1, c2, a, e)])


def diamond_linearisation() -> ca.Function:
    """CasADi function (xi0, c1_0, c2_0, a, e) -> (g0 (4,), G_xi (4, 2), G_1 (4, 2), G_2 (4, 2))."""
    xi, c1, c2, a, e = _symbols()
    g = diamond_rows(xi, c1, c2, a, e)
    return ca.Function("diamond_linearisation", [xi, c1, c2, a, e],
                       [g, ca.jacobian(g, xi), ca.jacobian(g, c1), ca.jacobian(g, c2)])

