"""The footstep MPC's rows of the BoS that holds the soles (``step_kernels._hull_rows``, README "the soles'
hull"): the compiled rows and their hand Jacobian against CasADi's rows of the same formula
(``step_bos.hull_rows``, automatic differentiation of the active branch), against ``reference.bos``'
half-planes and against central finite differences; the turn scaling of the held axis."""

from __future__ import annotations

import numpy as np
import pytest

from controller.mpc.step_bos import (
    MIN_COP_DISTANCE_M,
    edges_for_rows,
    hull_linearisation,
    hull_numbers,
    sole_axes,
)
from controller.mpc.step_kernels import edge_linearisations_into, edge_rows_into
from reference.bos import HULL_EDGES, BosParams, bos_halfplanes_from_cops
from reference.errors import InvalidParameterError

TOL_M = 1e-12
LENGTH_M, WIDTH_M = 0.19, 0.11


def _compiled(xi, c1, c2, yaw_1, yaw_2, a_m, e_m, p, steer_depth_m=0.0):
    """(6, 7) g0, dg/dxi, dg/dc1, dg/dc2 of knot 1's fixed pair (c1, c2) at xi, and the turn weight."""
    out, steer = np.empty((1, 1, 6, 7)), np.empty((1, 1))
    edge_linearisations_into(np.array([xi, xi]), np.array([[c1, c2]] * 2), np.zeros((2, 2, 1)),
                             np.array([sole_axes(yaw_1, yaw_2)] * 2), np.zeros((1, 2)), a_m, e_m,
                             np.ascontiguousarray(HULL_EDGES), hull_numbers(LENGTH_M, WIDTH_M, p),
                             MIN_COP_DISTANCE_M, np.zeros((1, 1, 6)), steer_depth_m, steer, out)
    return out[0, 0], steer[0, 0]


def _rows(xi, c1, c2, yaw_1, yaw_2, a_m, e_m, p):
    out = np.empty((1, 6))
    edge_rows_into(np.array([xi]), np.array([c1]), np.array([c2]), np.array([sole_axes(yaw_1, yaw_2)]), a_m,
                   e_m, np.ascontiguousarray(HULL_EDGES), hull_numbers(LENGTH_M, WIDTH_M, p),
                   MIN_COP_DISTANCE_M, out)
    return out[0]


def _cases(seed: int, n: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        xi, c1 = rng.uniform(-0.5, 0.5, (2, 2))
        step = rng.uniform(-0.45, 0.45, 2)
        if np.linalg.norm(step) < 0.05:
            continue
        yield (xi, c1, c1 + step, *rng.uniform(-0.8, 0.8, 2), rng.uniform(0.03, 0.08), rng.uniform(0.02, 0.1),
               float(rng.choice([1.0, 2.0, 3.0])))


def test_compiled_hull_rows_are_casadis_and_the_reference_halfplanes() -> None:
    """At random points, pairs, yaws (distinct: no tie in the max) and p: the compiled rows and hand
    Jacobian equal CasADi's (1e-12), and the rows are ``bos_halfplanes_from_cops``' A xi - b for the same
    pair (1e-12 m; its CoP order: left first, so the rows come in another order)."""
    for xi, c1, c2, y1, y2, a_m, e_m, p in _cases(21, 300):
        got, steer = _compiled(xi, c1, c2, y1, y2, a_m, e_m, p)
        assert steer == 1.0
        want = hull_linearisation(LENGTH_M, WIDTH_M, p)(xi, c1, c2, y1, y2, a_m, e_m)
        want = np.hstack([np.asarray(w).reshape(6, -1) for w in want])
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL_M)
        params = BosParams(p=p, a_m=a_m, e_m=e_m, sole_length_m=LENGTH_M, sole_width_m=WIDTH_M)
        a, b = bos_halfplanes_from_cops(c2, c1, params, 6, y2, y1)
        np.testing.assert_allclose(np.sort(got[:, 0]), np.sort(a[0] @ xi - b[0]), rtol=0, atol=TOL_M)
        np.testing.assert_allclose(_rows(xi, c1, c2, y1, y2, a_m, e_m, p), got[:, 0], rtol=0, atol=TOL_M)


def test_hull_jacobian_is_the_rows_finite_differences() -> None:
    """Central differences (h = 1e-7 m) of the compiled rows in xi, c1 and c2 match the hand Jacobian to
    1e-6 (the rows are piecewise linear-fractional: differences that cross a kink of the max are skipped,
    found where the one-sided differences disagree by more than 1e-6)."""
    h, checked = 1e-7, 0
    for xi, c1, c2, y1, y2, a_m, e_m, p in _cases(8, 150):
        jac, _ = _compiled(xi, c1, c2, y1, y2, a_m, e_m, p)
        base = [xi, c1, c2]
        for arg in range(3):
            for axis in range(2):
                plus = [b.copy() for b in base]
                minus = [b.copy() for b in base]
                plus[arg][axis] += h
                minus[arg][axis] -= h
                g0 = _rows(*base, y1, y2, a_m, e_m, p)
                gp, gm = _rows(*plus, y1, y2, a_m, e_m, p), _rows(*minus, y1, y2, a_m, e_m, p)
                smooth = np.abs((gp - g0) - (g0 - gm)) / h < 1e-6
                col = 1 + 2 * arg + axis
                np.testing.assert_allclose(((gp - gm) / (2 * h))[smooth], jac[smooth, col], atol=1e-6)
                checked += int(smooth.sum())
    assert checked > 5000


def test_turn_weight_holds_the_pair_axis_of_the_hull_rows() -> None:
    """``StepAdaptation.steer_depth_m`` on the soles' rows: an expansion point beyond the BoS gets w = 0,
    whose Jacobian is the exact one less the pair axis' turn (the rows along the feet do not turn: their
    columns are the exact ones; the rows across the pair differ from them)."""
    xi, c1, c2 = np.array([0.2, 0.6]), np.array([0.0, -0.1]), np.array([0.3, 0.1])
    exact, w1 = _compiled(xi, c1, c2, 0.0, 0.0, 0.0525, 0.0525, 2.0)
    held, w0 = _compiled(xi, c1, c2, 0.0, 0.0, 0.0525, 0.0525, 2.0, steer_depth_m=0.01)
    assert (w1, w0) == (1.0, 0.0)
    np.testing.assert_allclose(held[:, :3], exact[:, :3], atol=TOL_M)  # g0 and dg/dxi
    np.testing.assert_allclose(held[2:], exact[2:], atol=TOL_M)
    assert np.abs(held[:2, 3:] - exact[:2, 3:]).max() > 0.1


def test_footstep_mpc_takes_the_soles_rows_by_count() -> None:
    """The soles' BoS has 6 rows in the footstep MPC (``edges_for_rows``), and another count is refused by
    name."""
    np.testing.assert_array_equal(edges_for_rows(2.0, 6, holds_soles=True), HULL_EDGES)
    with pytest.raises(InvalidParameterError, match="n_bos_rows"):
        edges_for_rows(2.0, 8, holds_soles=True)
