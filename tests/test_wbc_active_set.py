"""Working-set reuse of the whole-body QP: closed forms, degenerate rows, and the Talos QP vs a tight OSQP."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from wbc_scenarios import standing_pose, standing_reference

from controller.wbc import Wbc, WbcConfig
from controller.wbc.active_set import WorkingSet
from controller.wbc.osqp import PatternOsqp
from robots import ContactWrench, RobotState, load_robot


def _solve(ws: WorkingSet, p, q, a, l, u):
    return ws.solve(p, q, a, l, u, allowed=np.ones(a.shape[0], dtype=bool), equality=np.equal(l, u))


def test_closed_form_with_an_active_row_found_by_correction():
    """min 1/2 |x|^2 - (1, 1) x  s.t.  x1 + x2 <= 1: x = (1/2, 1/2), y = 1/2 (starting from W = {})."""
    p, q = np.eye(2), -np.ones(2)
    a, l, u = np.array([[1.0, 1.0]]), np.array([-np.inf]), np.array([1.0])
    ws = WorkingSet(2, 1)
    res = _solve(ws, p, q, a, l, u)
    assert res is not None and res.corrections == 1
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(res.y, [0.5], atol=1e-9)
    again = _solve(ws, p, q, a, l, u)  # the working set is kept: no correction the next time
    assert again is not None and again.corrections == 0


def test_lower_bound_multiplier_is_negative_and_wrong_signs_are_dropped():
    """min 1/2 x^2 + x  s.t.  0 <= x <= 5: x = 0 with y = -1; a guess 'x at 5' is corrected."""
    p, q, a = np.eye(1), np.ones(1), np.eye(1)
    l, u = np.zeros(1), np.array([5.0])
    ws = WorkingSet(1, 1)
    ws.side[:] = 1  # wrong guess: at the upper bound (multiplier would be -6 < 0)
    res = _solve(ws, p, q, a, l, u)
    assert res is not None and res.corrections >= 1
    assert res.x[0] == pytest.approx(0.0, abs=1e-9) and res.y[0] == pytest.approx(-1.0, abs=1e-8)


def test_dependent_active_rows_are_certified():
    """The same row twice (a degenerate vertex): the regularised system still gives the optimum."""
    p, q = np.eye(2), -np.ones(2)
    a = np.array([[1.0, 1.0], [2.0, 2.0]])
    l, u = np.full(2, -np.inf), np.array([1.0, 2.0])
    ws = WorkingSet(2, 2)
    ws.side[:] = 1
    res = _solve(ws, p, q, a, l, u)
    assert res is not None
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-8)
    np.testing.assert_allclose(p @ res.x + q + a.T @ res.y, 0.0, atol=1e-8)  # stationarity
    assert (res.y >= -1e-9).all()


def test_infeasible_rows_are_never_certified():
    """x >= 1 and x <= 0 at once: every working set fails, the caller must fall back."""
    p, q, a = np.eye(1), np.zeros(1), np.array([[1.0], [1.0]])
    l, u = np.array([1.0, -np.inf]), np.array([np.inf, 0.0])
    assert _solve(WorkingSet(1, 2, max_corrections=10), p, q, a, l, u) is None


@pytest.fixture(scope="module")
def built():
    robot = load_robot("talos")
    wbc = Wbc(robot)
    contact = dataclasses.replace(ContactWrench.zero(), in_contact=True)
    state = RobotState(0.0, robot.q_nominal.copy(), np.zeros(robot.nv), contact, contact, 0)
    ref = standing_reference(standing_pose(robot), right_contact=False)
    for k in range(20):  # through the unloading ramp (30 ms) into swing: the right wrench is fixed
        cmd = wbc.step(dataclasses.replace(state, t_s=0.002 * k), ref)
        assert cmd.ok
    return wbc


def test_talos_qp_working_set_matches_a_tight_osqp_solve(built):
    """From a tight OSQP solve's multipliers the working set reproduces its x to 1e-6 (scaled) and is a
    KKT point: rows within bounds, inequality multipliers with their sign."""
    b = built.builder
    mats = b.scaled_matrices()
    tight = PatternOsqp(
        mats, scaling=0, eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True, verbose=False
    ).solve()
    assert tight.solved
    ws = WorkingSet(b.layout.n_variables, b.layout.n_constraints, max_corrections=0)
    ws.set_from_multipliers(tight.y, threshold=1e-7)
    allowed = b.scale()
    # the right foot (bounds [0, 0] in swing) is fixed: identity in P, zero columns in A, rows not allowed
    right = b.layout.wrench_right
    np.testing.assert_array_equal(b.scaled_A_dense[:, right], 0.0)
    np.testing.assert_array_equal(b.scaled_P_dense[right, right], np.eye(6))
    assert not allowed[b.layout.cone_right].any() and allowed[b.layout.cone_left].all()
    res = ws.solve(
        b.scaled_P_dense, b.scaled_q, b.scaled_A_dense, b.scaled_l, b.scaled_u,
        allowed=allowed, equality=b.equality,
    )  # fmt: skip
    assert res is not None
    np.testing.assert_allclose(res.x, tight.x, atol=1e-6)
    ax = b.scaled_A_dense @ res.x
    assert (ax <= b.scaled_u + 1e-7).all() and (ax >= b.scaled_l - 1e-7).all()
    ineq = ~b.equality
    assert (res.y[ineq & (ws.side > 0)] >= -1e-7).all() and (res.y[ineq & (ws.side < 0)] <= 1e-7).all()
    assert (ws.side != 0).sum() > 6 + 6  # more than the dynamics and the stance foot's equalities


def test_closed_loop_ticks_reuse_the_working_set(built):
    """The next tick at the same state is solved on the kept working set, without OSQP."""
    robot_state = RobotState(
        0.04, built.robot.q_nominal.copy(), np.zeros(built.nv),
        dataclasses.replace(ContactWrench.zero(), in_contact=True),
        dataclasses.replace(ContactWrench.zero(), in_contact=True), 0,
    )  # fmt: skip
    ref = standing_reference(standing_pose(built.robot), right_contact=False)
    cmd = built.step(robot_state, ref)
    cmd = built.step(dataclasses.replace(robot_state, t_s=0.041), ref)
    assert cmd.ok and cmd.working_set_reused and cmd.iterations == 0
    assert cmd.dynamics_residual < 1e-6


def test_osqp_stopped_by_its_iteration_cap_still_gives_the_certified_optimum():
    """When the kept working set fails (a contact change) and OSQP stops at its iteration cap (20 < its
    first convergence check at 25, so it cannot report "solved"), the active set its multipliers name is
    solved exactly and certified by KKT: the tick is solved, with the torques of an uncapped solve."""
    robot = load_robot("talos")
    capped, uncapped = Wbc(robot, WbcConfig(osqp_max_iter=20)), Wbc(robot)
    assert capped.config.osqp_check_termination > 20
    contact = dataclasses.replace(ContactWrench.zero(), in_contact=True)
    state = RobotState(0.0, robot.q_nominal.copy(), np.zeros(robot.nv), contact, contact, 0)
    ref = standing_reference(standing_pose(robot), right_contact=False)
    capped_ticks = 0
    for k in range(20):  # through the right foot's unloading ramp (30 ms) into swing
        tick_state = dataclasses.replace(state, t_s=0.002 * k)
        cmd, exact = capped.step(tick_state, ref), uncapped.step(tick_state, ref)
        assert cmd.ok and cmd.status == "solved"
        np.testing.assert_allclose(cmd.tau, exact.tau, atol=1e-6)
        capped_ticks += int(cmd.iterations == 20)
    assert capped_ticks >= 1 and capped.n_failures == 0


def _block_qp(rng: np.random.Generator, n_dense: int, n_diag: int, m: int):
    """A strictly convex QP with P = blkdiag(dense SPD, positive diagonal) built around a known optimum: x*,
    the rows of W = {0, 2, 4, ...} at a bound with multipliers of the right sign (upper +, lower -), the
    others strictly inside, q from stationarity P x* + q + A' y* = 0.
    Returns (p, q, a, l, u, x*, y*, side)."""
    n = n_dense + n_diag
    b = rng.normal(size=(n_dense, n_dense))
    p = np.zeros((n, n))
    p[:n_dense, :n_dense] = b @ b.T + 0.1 * np.eye(n_dense)
    p[n_dense:, n_dense:] = np.diag(rng.uniform(0.5, 2.0, n_diag))
    a = rng.normal(size=(m, n))
    x = rng.normal(size=n)
    ax = a @ x
    side = np.zeros(m, dtype=np.int8)
    side[::2] = rng.choice(np.array([-1, 1], dtype=np.int8), size=len(side[::2]))
    y = side * rng.uniform(0.5, 2.0, m)
    l, u = ax - rng.uniform(0.5, 1.0, m), ax + rng.uniform(0.5, 1.0, m)
    l[side < 0] = ax[side < 0]
    u[side > 0] = ax[side > 0]
    return p, -(p @ x) - a.T @ y, a, l, u, x, y, side


@pytest.mark.parametrize("seed", range(6))
def test_schur_solve_recovers_a_known_optimum_like_the_lu_solve(seed):
    """On a QP with a known optimum, both the block (Schur complement, n_dense < n) and the one-block path
    (Cholesky of all of P) reproduce x* and y* from the optimal working set, and agree to rounding."""
    rng = np.random.default_rng(seed)
    p, q, a, l, u, x_opt, y_opt, side = _block_qp(rng, 8, 4, 10)
    results = []
    for n_dense in (8, 12):
        ws = WorkingSet(12, 10, max_corrections=0, n_dense=n_dense)
        ws.side[:] = side
        res = _solve(ws, p, q, a, l, u)
        assert res is not None
        np.testing.assert_allclose(res.x, x_opt, atol=1e-9)
        np.testing.assert_allclose(res.y, y_opt, atol=1e-9)
        results.append(res)
    np.testing.assert_allclose(results[0].x, results[1].x, atol=1e-11)


def test_a_wrong_working_set_is_corrected_to_the_known_optimum():
    """Starting from an empty working set, the corrections reach the known optimum (Schur path)."""
    p, q, a, l, u, x_opt, y_opt, _ = _block_qp(np.random.default_rng(11), 6, 3, 3)
    res = _solve(WorkingSet(9, 3, max_corrections=5, n_dense=6), p, q, a, l, u)
    assert res is not None and res.corrections >= 1
    np.testing.assert_allclose(res.x, x_opt, atol=1e-9)
    np.testing.assert_allclose(res.y, y_opt, atol=1e-9)


def test_positive_semidefinite_cost_uses_the_lu_path():
    """P = 0 on one variable (not positive definite, no Cholesky): min x0^2/2 - x0 - x1, x1 <= 2, x0 <= 5
    has x = (1, 2), y = (0, 1); the LU path of the same kernel solves it."""
    p = np.diag([1.0, 0.0])
    q = np.array([-1.0, -1.0])
    a, l, u = np.eye(2), np.full(2, -np.inf), np.array([5.0, 2.0])
    ws = WorkingSet(2, 2, n_dense=1)
    ws.side[:] = (0, 1)
    res = _solve(ws, p, q, a, l, u)
    assert res is not None
    np.testing.assert_allclose(res.x, [1.0, 2.0], atol=1e-9)
    np.testing.assert_allclose(res.y, [0.0, 1.0], atol=1e-8)


def test_the_solve_leaves_its_inputs_untouched():
    """The kernel factorises copies: P (even when the dense block is all of P) and A are not modified."""
    p, q, a, l, u, _, _, side = _block_qp(np.random.default_rng(7), 6, 0, 4)
    p0, a0 = p.copy(), a.copy()
    ws = WorkingSet(6, 4, max_corrections=0)
    ws.side[:] = side
    assert _solve(ws, p, q, a, l, u) is not None
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(a, a0)
