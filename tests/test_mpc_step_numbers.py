"""The footstep MPC's per-solve numbers (``controller.mpc.step_numbers``, compiled) against their plain
numpy / CasADi formulas on recorded closed-loop solves on the exact LIP (undisturbed walk and a lateral
kick): the expansion point, its eq. 9 linearisation (CasADi's derivatives) and the nominal polygons
written into the QP's parameters, the adapted support polygons the ZMPs are pulled into, the rollout and
the exact eq. 9 margins of the report.

Tolerance 1e-12 m: the compiled loops do the same arithmetic in another order (no fused operations), so
they may differ from the numpy formulas by rounding (a few 1e-16 m on numbers of order 1 m), and a
difference of that size in the expansion point moves the QP's solution by as little.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import casadi as ca
import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, MpcSolution, StepAdaptation
from controller.mpc.diagnosis import halfplane_margin
from controller.mpc.footsteps import clip_to_limits
from controller.mpc.model import lip_flow, lip_rollout, project_into_polygons
from controller.mpc.step_bos import MIN_COP_DISTANCE_M, edge_distances, edge_linearisation
from controller.mpc.step_kernels import INACTIVE_ROW_M, edge_linearisations_into, relaxation_into
from reference import StepLimits
from reference.bos import DIAMOND_EDGES, BosParams, bos_edges, bos_halfplanes_from_cops
from reference.errors import InvalidParameterError

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
ADAPT = StepAdaptation(limits=StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1,
                                         max_width_m=0.45), w_footstep=100.0,
                       mos_tests="all")  # the formulas below are every test's (no capture scope)
PERIOD_S = 0.01
TOL_M = 1e-12
ROWS = edge_distances().map(2 * 16 + 1)
LIN = edge_linearisation()


@functools.cache
def _mapped(f: ca.Function, n: int) -> ca.Function:
    return f.map(n)


def _side_by_side(f: ca.Function, points: tuple[np.ndarray, ...], scalars: tuple[float, ...]) -> np.ndarray:
    """The (R, m_i) outputs of ``f`` side by side, (R, 7), at one point ((2,) arrays), or (n, R, 7) at n
    stacked points ((n, 2) arrays; one mapped CasADi call evaluating ``f`` at each)."""
    stacked = [np.atleast_2d(p) for p in points]
    n, n_rows = stacked[0].shape[0], f.size1_out(0)
    outs = _mapped(f, n)(*[p.T for p in stacked], *scalars)
    rows = np.concatenate([np.asarray(o).reshape(n_rows, n, -1).transpose(1, 0, 2) for o in outs], axis=2)
    return rows if np.ndim(points[0]) == 2 else rows[0]


def _casadi_linearisation(xi: np.ndarray, c1: np.ndarray, c2: np.ndarray, a_m: float,
                          e_m: float) -> np.ndarray:
    """(4, 7): g0, dg/dxi, dg/dc1, dg/dc2 by CasADi's automatic differentiation of the symbolic rows
    ((n, 4, 7) for n stacked points and pairs)."""
    return _side_by_side(LIN, (xi, c1, c2), (a_m, e_m))


def _held_axis_rows() -> ca.Function:
    """(xi, c1, c2, u, a, e) -> g0, dg/dxi, dg/dc1, dg/dc2 of the eq. 9 rows with the pair's axis u an input
    (not differentiated): built once, evaluated at every recorded solve."""
    x, p1, p2, u = (ca.SX.sym(n, 2) for n in ("xi", "c1", "c2", "u"))
    a_m, e_m = ca.SX.sym("a"), ca.SX.sym("e")
    v = ca.vertcat(u[1], -u[0])
    r = x - 0.5 * (p1 + p2)
    b = 0.5 * ca.norm_2(p2 - p1) + e_m
    scale = 1.0 / ca.sqrt(1.0 / a_m**2 + 1.0 / b**2)
    g = ca.vertcat(*[(sx * ca.dot(r, v) / a_m + sy * ca.dot(r, u) / b - 1.0) * scale
                     for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))])
    return ca.Function("held", [x, p1, p2, u, a_m, e_m], [g, ca.jacobian(g, x), ca.jacobian(g, p1),
                                                          ca.jacobian(g, p2)])


HELD = _held_axis_rows()


def _held_axis_linearisation(xi: np.ndarray, c1: np.ndarray, c2: np.ndarray, a_m: float,
                             e_m: float) -> np.ndarray:
    """(4, 7) as :func:`_casadi_linearisation` with the pair's axis u held at its value at (c1, c2): the CoPs
    move the diamond's centre and half-length b = |c2 - c1| / 2 + e only (CasADi, from the eq. 9 rows)."""
    u = (c2 - c1) / np.linalg.norm(c2 - c1, axis=-1, keepdims=True)
    return _side_by_side(HELD, (xi, c1, c2, u), (a_m, e_m))


def _steered(held: np.ndarray, exact: np.ndarray, w: float) -> np.ndarray:
    """The expansion the QP gets with steering weight w from the held-axis and the exact ones: the turn of
    the axis scaled by w (the Jacobian is affine in that part: held axis + w (exact - held))."""
    return held + w * (exact - held)


def _steered_linearisation(xi: np.ndarray, c1: np.ndarray, c2: np.ndarray, a_m: float, e_m: float,
                           w: float) -> np.ndarray:
    """:func:`_steered` at (xi, c1, c2)."""
    points = (xi, c1, c2, a_m, e_m)
    return _steered(_held_axis_linearisation(*points), _casadi_linearisation(*points), w)


def test_outside_rows_do_not_turn_the_pair() -> None:
    """``StepAdaptation.steer_depth_m``: a test whose XCoM expansion point is inside its shrunk BoS by the
    depth or more gets the exact Jacobian; one on or beyond the edge gets the held-axis one (CasADi's, to
    1e-12), linear in between. What the held axis means: a touchdown c2 moved across the pair (along v)
    moves the diamond by half of it and does not turn it (dg/dc2 . v = -dg/dxi . v / 2); the exact rows
    add the turn, which for a point 0.3 m across a Talos-sized diagonal pair (a = 5.25 cm, a 0.25 m step
    0.17 m wide) halves that gradient (measured: -0.233 against -0.484 per m)."""
    a_m, e_m, depth = 0.0525, 0.05, 0.01
    c1, c2 = np.array([0.0, 0.085]), np.array([0.25, -0.085])
    u = (c2 - c1) / np.linalg.norm(c2 - c1)
    mid = 0.5 * (c1 + c2)
    cases = {"inside": mid + 0.02 * u, "edge": None, "across": mid + 0.3 * np.array([u[1], -u[0]])}
    bound = np.zeros((1, 1, 4))
    for name, xi in cases.items():
        if xi is None:  # a point whose worst row is -depth / 2: half way
            g0 = _casadi_linearisation(mid, c1, c2, a_m, e_m)[:, 0]
            bound[:] = -g0.max() - 0.5 * depth
            xi = mid
        else:
            bound[:] = 0.0
        out, steer = np.empty((1, 1, 4, 7)), np.empty((1, 1))
        edge_linearisations_into(np.array([xi, xi]), np.array([[c1, c2]] * 2), np.zeros((2, 2, 1)),
                                 np.zeros((2, 6)), np.zeros((1, 2)), a_m, e_m, DIAMOND_EDGES, np.zeros(3),
                                 MIN_COP_DISTANCE_M, bound, depth,
                                 steer, out)
        want_w = {"inside": 1.0, "edge": 0.5, "across": 0.0}[name]
        assert steer[0, 0] == pytest.approx(want_w, abs=1e-12)
        np.testing.assert_allclose(out[0, 0], _steered_linearisation(xi, c1, c2, a_m, e_m, want_w), rtol=0,
                                   atol=TOL_M)
    exact = _casadi_linearisation(cases["across"], c1, c2, a_m, e_m)
    held = _held_axis_linearisation(cases["across"], c1, c2, a_m, e_m)
    worst, v = int(np.argmax(exact[:, 0])), np.array([u[1], -u[0]])
    assert held[worst, 5:7] @ v == pytest.approx(-0.5 * held[worst, 1:3] @ v, abs=1e-12)
    assert exact[worst, 5:7] @ v == pytest.approx(-0.233, abs=1e-3)
    assert held[worst, 5:7] @ v == pytest.approx(-0.484, abs=1e-3)


def test_compiled_bos_linearisation_is_casadis() -> None:
    """The QP's expansion of the eq. 9 rows (``step_kernels.edge_linearisations_into``, derivatives by
    hand) equals CasADi's derivatives of the symbolic rows to 1e-12 at random points and CoP pairs, also
    with the CoPs closer than ``MIN_COP_DISTANCE_M`` (the held distance; measured: 2.3e-13 there, where
    the derivatives scale with 1 / 1 mm)."""
    rng = np.random.default_rng(4)
    for case in range(400):
        xi, c1 = rng.uniform(-0.5, 0.5, (2, 2))
        step = rng.uniform(-0.4, 0.4, 2) if case % 8 else rng.uniform(-0.6, 0.6, 2) * MIN_COP_DISTANCE_M
        cops = np.array([[c1, c1 + step]] * 2)  # knots 0, 1 (fixed CoPs): xi_lin[1] against knot 1's BoS
        a_m, e_m = rng.uniform(0.03, 0.15), rng.uniform(0.0, 0.2)
        out, steer = np.empty((1, 1, 4, 7)), np.empty((1, 1))
        edge_linearisations_into(np.array([xi, xi]), cops, np.zeros((2, 2, 1)), np.zeros((2, 6)),
                                 np.zeros((1, 2)), a_m, e_m, DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M,
                                 np.zeros((1, 1, 4)), 0.0, steer, out)
        assert steer[0, 0] == 1.0
        want = _casadi_linearisation(xi, *cops[1], a_m, e_m)
        np.testing.assert_allclose(out[0, 0], want, rtol=0, atol=TOL_M)


@pytest.mark.parametrize("p, n_rows", [(2.0, 8), (3.5, 12)])
def test_compiled_polygon_rows_are_casadis_and_the_reference_halfplanes(p: float, n_rows: int) -> None:
    """For p > 1 the footstep MPC's eq. 9 rows are the ``n_rows`` edges of the polygon ``reference.bos``
    inscribes (``bos_edges``): their compiled expansion (``step_kernels.edge_linearisations_into``,
    derivatives by hand) equals CasADi's derivatives of the symbolic rows to 1e-12, and the rows are
    ``bos_halfplanes_from_cops``' A xi - b (1e-12 m) whichever CoP of the pair comes first (the polygon is
    point-symmetric). For p = 3.5 ``bos_polygon_vertices``' polygon is point-symmetric only to about 1e-9
    (cos(pi/2) = 6e-17 raised to 2/p = 0.57 is 5e-10, at 3 pi/2 -1e-9), and swapping the CoPs compares it with
    its mirror image: 9e-11 m measured, 1e-9 m allowed."""
    edges = bos_edges(BosParams(p=p), n_rows)
    lin = edge_linearisation(edges)
    rng = np.random.default_rng(12)
    for _ in range(200):
        xi, c1 = rng.uniform(-0.5, 0.5, (2, 2))
        step = rng.uniform(-0.4, 0.4, 2)
        if np.linalg.norm(step) < 0.02:
            continue
        cops = np.array([[c1, c1 + step]] * 2)
        a_m, e_m = rng.uniform(0.03, 0.15), rng.uniform(0.01, 0.2)
        out, steer = np.empty((1, 1, n_rows, 7)), np.empty((1, 1))
        edge_linearisations_into(np.array([xi, xi]), cops, np.zeros((2, 2, 1)), np.zeros((2, 6)),
                                 np.zeros((1, 2)), a_m, e_m, edges, np.zeros(3), MIN_COP_DISTANCE_M,
                                 np.zeros((1, 1, n_rows)), 0.0, steer, out)
        np.testing.assert_allclose(out[0, 0], _side_by_side(lin, (xi, c1, c1 + step), (a_m, e_m)), rtol=0,
                                   atol=TOL_M)
        params = BosParams(p=p, a_m=a_m, e_m=e_m)
        for left, right in ((c1 + step, c1), (c1, c1 + step)):
            a, b = bos_halfplanes_from_cops(left, right, params, n_rows)
            np.testing.assert_allclose(np.sort(out[0, 0, :, 0]), np.sort(a[0] @ xi - b[0]), rtol=0,
                                       atol=1e-12 if p == 2.0 else 1e-9)


def _expected_expansion_point(mpc: Mpc, ref, pos: np.ndarray, vel: np.ndarray, omega: np.ndarray,
                              prev: MpcSolution | None) -> tuple[np.ndarray, np.ndarray]:
    """f_lin (n_f, 2) and xi_lin (K+1, 2) from the formulas of ``step_numbers``' module docstring."""
    lay, k = mpc._steps.layout, mpc.config.problem.horizon_knots
    f_lin = lay.f_nominal.copy()
    if prev is None:
        return clip_to_limits(lay, f_lin), ref.com_pos_w + ref.com_vel_w / omega[:, None]
    done = dict(zip(prev.footstep_indices, prev.footsteps_xy_w, strict=True))
    for s, j in enumerate(lay.free):
        f_lin[s] = done.get(ref.footsteps.indices[j], f_lin[s])
    held = np.clip(np.searchsorted(prev.t_s, ref.t_s[:k], side="right") - 1, 0, k - 1)
    c, cd = lip_rollout(pos, vel, prev.zmp[held], omega[:k], np.diff(ref.t_s))
    return clip_to_limits(lay, f_lin), c + cd / omega[:, None]


def _check_solve(mpc: Mpc, ref, pos: np.ndarray, vel: np.ndarray, prev: MpcSolution | None,
                 sol: MpcSolution) -> None:
    cfg = mpc.config.problem
    k, lay = cfg.horizon_knots, mpc._steps.layout
    omega = ref.omega_rps(cfg.gravity_mps2)
    p, sl = mpc._p, mpc.problem.params.slices
    # the packing: expansion point and nominal polygons (the reference's, the sliding sole where variable)
    f_lin, xi_lin = _expected_expansion_point(mpc, ref, pos, vel, omega, prev)
    np.testing.assert_allclose(p[sl["f_lin"]], f_lin.ravel(), rtol=0, atol=TOL_M)
    np.testing.assert_allclose(p[sl["xi_lin"]], xi_lin.ravel(), rtol=0, atol=TOL_M)
    var = lay.support_variable
    sup_a, sup_b = ref.support_a.copy(), ref.support_b.copy()
    sup_a[var], sup_b[var] = lay.support_a[var], lay.support_b[var]
    assert np.array_equal(p[sl["support_a"]], sup_a[:k].ravel())
    assert np.array_equal(p[sl["support_b"]], sup_b[:k].ravel())
    cops_lin = lay.cop_fixed + lay.cop_w @ f_lin  # the BoS expansion at (xi_lin_k, CoPs of knot j = k, k - 1)
    lin = p[sl["bos_lin"]].reshape(k, 2, 4, 7)
    bound = p[sl["margin"]][0] - p[sl["mos_relax"]].reshape(k, 2, 4)
    depth = mpc.config.problem.step_adaptation.steer_depth_m
    # every test (knot kk = 1..K against the BoS of knots j = kk, kk - 1) in one mapped CasADi call each
    at_k = np.repeat(np.arange(1, k + 1), 2)
    of_j = np.column_stack([np.arange(1, k + 1), np.arange(k)]).ravel()
    points = (xi_lin[at_k], cops_lin[of_j, 0], cops_lin[of_j, 1], GAIT.bos_a_m, GAIT.bos_e_m)
    exact = _casadi_linearisation(*points).reshape(k, 2, 4, 7)
    held = _held_axis_linearisation(*points).reshape(k, 2, 4, 7)
    for kk in range(1, k + 1):
        for jj in range(2):
            want = exact[kk - 1, jj]
            # the axis' turn scaled by the steering weight of the test's violation (StepAdaptation)
            # (to 1e-12 m / depth: the weight divides the rows' rounding by the 1 cm depth)
            w = 1.0 if depth is None else float(np.clip(-(want[:, 0] + bound[kk - 1, jj]).max() / depth,
                                                         0.0, 1.0))
            assert mpc._steps.steer[kk - 1, jj] == pytest.approx(w, abs=TOL_M / (depth or 1.0))
            want = _steered(held[kk - 1, jj], want, float(mpc._steps.steer[kk - 1, jj]))
            np.testing.assert_allclose(lin[kk - 1, jj], want, rtol=0, atol=TOL_M)
    # the report: the QP's ZMPs pulled into the polygons moved with the footsteps F
    f_xy = mpc._z_sol[mpc.problem.var["F"]].reshape(-1, 2)
    shift = lay.support_w @ (f_xy - lay.f_nominal)
    moved_b = sup_b + np.einsum("krj,kj->kr", sup_a, shift)
    zmp_qp = mpc._u_sol.reshape(k, 2)
    zmp = project_into_polygons(zmp_qp, sup_a[:k], moved_b[:k], (ref.zmp_w + shift)[:k])
    np.testing.assert_allclose(sol.zmp, zmp, rtol=0, atol=TOL_M)
    np.testing.assert_allclose(sol.zmp_margin_m, halfplane_margin(sup_a[:k], moved_b[:k], sol.zmp),
                               rtol=0, atol=TOL_M)
    c, cd = lip_rollout(pos, vel, sol.zmp, omega[:k], np.diff(ref.t_s))
    np.testing.assert_allclose(sol.com_pos, c, rtol=0, atol=TOL_M)
    np.testing.assert_allclose(sol.com_vel, cd, rtol=0, atol=TOL_M)
    xi = c + cd / omega[:, None]
    np.testing.assert_allclose(sol.xcom, xi, rtol=0, atol=TOL_M)
    # exact eq. 9 margins of the adapted CoPs (CasADi's symbolic rows): knots 0..K, then xi_{k+1} in BoS k
    cops = lay.cop_fixed + lay.cop_w @ f_xy
    knots = np.concatenate([np.arange(k + 1), np.arange(k)])
    pts = np.vstack([xi, xi[1:]])
    g = np.asarray(ROWS(pts.T, cops[knots, 0].T, cops[knots, 1].T, GAIT.bos_a_m, GAIT.bos_e_m)).T
    mos = -g.max(axis=1)
    np.testing.assert_allclose(sol.mos_m, mos[: k + 1], rtol=0, atol=TOL_M)
    np.testing.assert_allclose(sol.mos_interval_m, np.minimum(mos[:k], mos[k + 1 :]), rtol=0, atol=TOL_M)
    np.testing.assert_array_equal(sol.footsteps_xy_w, f_xy[: lay.free.size])
    # the packed relaxation (StepAdaptation.mos_from_reference): the reference's own XCoM against the BoS of
    # the footsteps at their nominal places, beyond the margin; plus "drop"'s offset on the tests that the
    # feasibility search found infeasible (v* > 0: the count and the largest v* reported)
    assert cfg.step_adaptation.mos_from_reference and cfg.step_adaptation.mos_feasibility == "drop"
    cops_nom = lay.cop_fixed + lay.cop_w @ lay.f_nominal
    xi_ref = ref.com_pos_w + ref.com_vel_w / omega[:, None]
    g_ref = np.asarray(ROWS(np.vstack([xi_ref, xi_ref[1:]]).T, cops_nom[knots, 0].T, cops_nom[knots, 1].T,
                            GAIT.bos_a_m, GAIT.bos_e_m)).T
    relax = np.maximum(np.stack((g_ref[1 : k + 1], g_ref[k + 1 :]), axis=1) + p[sl["margin"]][0], 0.0)
    # a test against a single-support BoS (knot k - jj) relaxed by at most the cap (no push detection here)
    adapt = cfg.step_adaptation
    single = ~np.stack((lay.double_support[1 : k + 1], lay.double_support[:k]), axis=1)
    cap = math.inf if adapt.single_support_relax_max_m is None else adapt.single_support_relax_max_m
    relax = np.where(single[:, :, None], np.minimum(relax, cap), relax)
    least = mpc._steps.least_violation
    relax += np.where(least > adapt.mos_feasibility_tolerance_m, INACTIVE_ROW_M, 0.0)[:, :, None]
    np.testing.assert_allclose(p[sl["mos_relax"]].reshape(k, 2, 4), relax, rtol=0, atol=TOL_M)
    assert sol.mos_infeasible_tests == np.count_nonzero(least)
    assert sol.mos_least_violation_m == least.max(initial=0.0)


@pytest.mark.parametrize("kick_mps", [(0.0, 0.0), (0.0, -0.5)], ids=["walk", "lateral-kick"])
def test_compiled_step_numbers_equal_their_formulas_on_recorded_solves(kick_mps: tuple[float, float]) -> None:
    """150 closed-loop solves each (the kick at 2.2 s mid stance moves the footsteps by decimetres and
    projects ZMPs): every packed and reported number equals its formula to 1e-12 m. The kicked run holds
    the axis of the pairs whose XCoM is outside (``StepAdaptation.steer_depth_m`` = 1 cm), so that both
    expansions are checked; it exercises the held axis (some weights below 1). It also caps the single-support
    tests' relaxation at 0 and takes v* <= 5 mm as feasible (``single_support_relax_max_m``,
    ``mos_feasibility_tolerance_m``)."""
    kicked = kick_mps != (0.0, 0.0)
    depth = 0.01 if kicked else None
    adapt = dataclasses.replace(ADAPT, steer_depth_m=depth,
                                mos_feasibility_tolerance_m=0.005 if kicked else 0.0,
                                single_support_relax_max_m=0.0 if kicked else None)
    mpc = Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=adapt)))
    held = 0
    s0 = GAIT.sample(1.7)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    moved: dict[int, np.ndarray] = {}
    prev, projected, max_move = None, 0, 0.0
    for j in range(150):
        t = 1.7 + j * PERIOD_S
        if abs(t - 2.2) < 1e-9:
            vel = vel + np.asarray(kick_mps)
        ref = GAIT.mpc_reference(t, mpc.config.problem, moved)
        sol = mpc.solve(pos, vel, ref)
        assert not sol.fallback
        _check_solve(mpc, ref, pos, vel, prev, sol)
        held += int((mpc._steps.steer < 1.0).sum())
        projected += not np.array_equal(sol.zmp, mpc._u_sol.reshape(-1, 2))
        planned = GAIT.footsteps_w[list(sol.footstep_indices)]
        max_move = max(max_move, np.abs(sol.footsteps_xy_w - planned).max())
        moved.update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
        prev = sol
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
    if kicked:  # the recorded solves did exercise the projection and the moving footsteps
        assert projected > 0 and max_move > 0.1 and held > 0
    else:
        assert held == 0


def test_a_step_adapting_mpc_compiles_its_kernels_when_built() -> None:
    """``Mpc`` with step adaptation compiles (or loads) every footstep kernel at construction
    (``step_numbers.warm_up``), with the argument types of the walk's solves: 30 solves on a plan's
    references, their footstep targets set as the walk's hook sets them, add no compiled signature, nor do
    30 more with 6 rows and the BoS that holds the soles (Talos' adapted walk)."""
    from controller.mpc import mpc_reference_from_plan
    from controller.mpc import step_kernels as sk
    from reference import GaitRequest, WalkerGeometry, plan

    kernels = (sk.layout_into, sk.expansion_into, sk.adapted_supports_into, sk.bos_rows_into,
               sk.bos_linearisation_error, sk.held_zmps_into, sk.xcom_into, sk.xcom_innovation)
    the_plan = plan(GaitRequest(), WalkerGeometry())
    t0 = the_plan.footsteps[1].t_liftoff_s
    soles = dataclasses.replace(the_plan.bos_params, p=2.0, sole_length_m=0.19, sole_width_m=0.11)
    for n_rows, bos in ((4, None), (6, soles)):
        mpc = Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=ADAPT, n_bos_rows=n_rows)))
        _solves_compile_nothing(mpc, kernels, the_plan, t0, bos, mpc_reference_from_plan)


def _solves_compile_nothing(mpc, kernels, the_plan, t0, bos, mpc_reference_from_plan) -> None:
    built = [list(kernel.signatures) for kernel in kernels]
    assert all(built)
    for j in range(30):
        ref = mpc_reference_from_plan(the_plan, t0 + j * PERIOD_S, mpc.config.problem, bos_params=bos)
        fs = ref.footsteps
        ref = ref.with_footsteps(fs.with_targets(fs.xy_w + 0.01, np.zeros(fs.n_footsteps, dtype=bool)))
        sol = mpc.solve(ref.com_pos_w[0] + 0.002, ref.com_vel_w[0], ref)
        assert not sol.fallback, sol.status  # solved: every kernel of a solve ran
    assert [list(kernel.signatures) for kernel in kernels] == built


def test_single_support_rows_are_relaxed_by_at_most_the_cap() -> None:
    """``StepAdaptation.single_support_relax_max_m``: with ``mos_from_reference`` each eq. 9 row is relaxed
    by what the reference's XCoM misses the BoS shrunk by the margin, max(g + margin, 0) with g CasADi's
    exact rows (``step_bos.edge_distances``); a test against a single-support BoS (its knot not in
    ``double_support``) is relaxed by at most the cap, so its rows still ask MoS >= margin - cap, while
    a double-support test keeps the full relaxation. Two knots: a Talos-sized single-support pair (stance
    CoP, touchdown 0.25 m ahead) and a double-support one, the reference's XCoM 4 cm beyond the touchdown's
    tip (the worst row g = 1.0 cm, its closed form; relaxed 2.0 cm uncapped), tested against both
    (intersample)."""
    a_m, e_m, margin = 0.0525, 0.0525, 0.01
    c1, c2 = np.array([0.0, 0.085]), np.array([0.25, -0.085])
    u = (c2 - c1) / np.linalg.norm(c2 - c1)
    xi = c2 + (e_m + 0.04) * u
    omega = np.full(3, 3.3)
    com_pos, com_vel = np.tile(xi, (3, 1)), np.zeros((3, 2))  # at rest: the XCoM is the CoM
    cop_fixed = np.array([[c1, c2]] * 3)
    g = np.asarray(edge_distances()(xi, c1, c2, a_m, e_m)).ravel()
    uncapped = np.maximum(g + margin, 0.0)
    half_length = 0.5 * np.linalg.norm(c2 - c1) + e_m  # the edge's distance: 4 cm times sin(half tip angle)
    assert g.max() == pytest.approx(0.04 * a_m / math.hypot(a_m, half_length), abs=1e-12)
    for ds_knots in ([True, False, True], [False, True, False]):
        double_support = np.array(ds_knots)
        for cap in (math.inf, 0.005, 0.0):
            assert cap == math.inf or uncapped.max() > cap + 0.01  # the XCoM is well outside: the cap binds
            relax, bound = np.empty((2, 2, 4)), np.empty((2, 2, 4))
            relaxation_into(com_pos, com_vel, omega, cop_fixed, np.zeros((3, 2, 1)), np.zeros((3, 6)),
                            np.zeros((1, 2)), a_m, e_m, DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M,
                            margin, True, relax, bound,
                            double_support, cap)
            for k in range(2):
                for jj in range(2):
                    want = uncapped if double_support[k + 1 - jj] else np.minimum(uncapped, cap)
                    np.testing.assert_allclose(relax[k, jj], want, rtol=0, atol=1e-12)
                    np.testing.assert_allclose(bound[k, jj], margin - want, rtol=0, atol=1e-12)
                    if not double_support[k + 1 - jj] and cap < math.inf:
                        assert (g + bound[k, jj]).max() > 0.0  # the reference violates the capped rows
                        assert bound[k, jj].min() >= margin - cap - 1e-12  # the rows ask MoS >= margin - cap


@pytest.mark.parametrize("cap", [math.nan, math.inf, -0.01, "0", True])
def test_single_support_relax_cap_must_be_a_finite_distance(cap: object) -> None:
    with pytest.raises(InvalidParameterError, match="single_support_relax_max_m"):
        dataclasses.replace(ADAPT, single_support_relax_max_m=cap)


@pytest.mark.parametrize("tol", [math.nan, -0.001])
def test_feasibility_tolerance_must_be_a_distance(tol: float) -> None:
    with pytest.raises(InvalidParameterError, match="mos_feasibility_tolerance_m"):
        dataclasses.replace(ADAPT, mos_feasibility_tolerance_m=tol)
