"""Active-set reuse: the KKT certificate accepts exactly the optimal working set."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, MpcSolverConfig
from controller.mpc.active_set import ActiveSet, repair_active_set, solve_on_active_set


def _random_qp(seed: int, n: int = 5, m: int = 7, n_bounded: int = 2):
    rng = np.random.default_rng(seed)
    l_ = rng.normal(size=(n, n))
    h = l_ @ l_.T + 0.5 * np.eye(n)
    g = rng.normal(size=n) * 3.0
    a = rng.normal(size=(m, n))
    u = rng.uniform(0.1, 1.0, size=m)
    lbx = np.full(n, -np.inf)
    lbx[:n_bounded] = 0.0
    return h, g, a, u, lbx


def _reference(h, g, a, u, lbx):
    n, m = g.size, u.size
    solver = ca.conic("ref", "qpoases", {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity.dense(m, n)},
                      {"printLevel": "none", "error_on_fail": False})
    res = solver(h=h, g=g, a=a, lba=-np.inf * np.ones(m), uba=u, lbx=lbx, ubx=np.inf * np.ones(n))
    assert solver.stats()["success"]
    return np.asarray(res["x"]).ravel()


@pytest.mark.parametrize("seed", range(6))
def test_exactly_the_optimal_working_set_is_certified(seed: int) -> None:
    """Enumerate every working set of a small random QP: the certified ones all give the optimum."""
    h, g, a, u, lbx = _random_qp(seed)
    z_ref = _reference(h, g, a, u, lbx)
    certified = []
    for r in range(0, 6):
        for rows in itertools.combinations(range(7), r):
            for nb in range(3):
                for bounds in itertools.combinations(range(2), nb):
                    guess = ActiveSet(np.array(rows, int), np.array(bounds, int))
                    res = solve_on_active_set(h, g, a, u, lbx, guess)
                    if res is not None:
                        certified.append(res[0])
    assert certified, "the optimal working set must be certified"
    for z in certified:
        np.testing.assert_allclose(z, z_ref, atol=1e-7)


def test_wrong_guesses_are_rejected_and_multipliers_follow_casadi_signs() -> None:
    h, g, a, u, lbx = _random_qp(11)
    z_ref = _reference(h, g, a, u, lbx)
    active_rows = np.flatnonzero(a @ z_ref > u - 1e-8)
    active_bounds = np.flatnonzero(z_ref[:2] < 1e-8)
    assert active_rows.size >= 1
    good = solve_on_active_set(h, g, a, u, lbx, ActiveSet(active_rows, active_bounds))
    assert good is not None
    z, lam_a, lam_x = good
    np.testing.assert_allclose(z, z_ref, atol=1e-7)
    assert np.all(lam_a >= 0.0) and np.all(lam_x <= 0.0)
    np.testing.assert_allclose(h @ z + g + a.T @ lam_a + lam_x, 0.0, atol=1e-9)  # stationarity
    # dropping an active row violates it; adding an inactive one needs a negative multiplier
    assert solve_on_active_set(h, g, a, u, lbx, ActiveSet(active_rows[1:], active_bounds)) is None
    inactive = np.setdiff1d(np.arange(7), active_rows)[:1]
    extra = ActiveSet(np.r_[active_rows, inactive], active_bounds)
    assert solve_on_active_set(h, g, a, u, lbx, extra) is None


@pytest.mark.parametrize("constraint_set", ["none", "zmp+mos"])
def test_reuse_in_the_mpc_gives_the_solver_s_solution(constraint_set: str) -> None:
    """Closed loop: with and without the reuse the ZMP plans agree; the reuse carries most solves."""
    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    plans = {}
    for reuse in (True, False):
        cfg = MpcConfig(problem=MpcProblemConfig(constraint_set=constraint_set),
                        solver=MpcSolverConfig(reuse_active_set=reuse))
        mpc = Mpc(cfg)
        sols = []
        for t in np.arange(0.0, 1.5, 0.01):
            ref = gait.mpc_reference(t, cfg.problem)
            sols.append(mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, 0.05 * np.sin(7 * t)], ref))
        plans[reuse] = sols
    assert not any(s.fallback for s in plans[True]), {s.status for s in plans[True]}
    np.testing.assert_allclose([s.zmp for s in plans[True]], [s.zmp for s in plans[False]], atol=1e-8)
    n_reused = sum("reused" in s.solver_status for s in plans[True])
    assert n_reused > 0.5 * len(plans[True])
    assert not any("reused" in s.solver_status for s in plans[False])


@pytest.mark.parametrize("seed", range(8))
def test_repair_from_any_guess_is_the_optimum_or_gives_up(seed: int) -> None:
    """From random (mostly wrong) working sets the repair either returns the QP's optimum with a
    certified set, or None; from the empty set it finds small problems' optima within a few changes."""
    h, g, a, u, lbx = _random_qp(seed)
    z_ref = _reference(h, g, a, u, lbx)
    rng = np.random.default_rng(100 + seed)
    found = 0
    for _ in range(20):
        guess = ActiveSet(np.flatnonzero(rng.random(7) < 0.3), np.flatnonzero(rng.random(2) < 0.5))
        res = repair_active_set(h, g, a, u, lbx, guess, max_changes=10)
        if res is None:
            continue
        found += 1
        z, lam_a, lam_x, active, changes = res
        np.testing.assert_allclose(z, z_ref, atol=1e-7)
        assert 0 <= changes <= 10
        assert solve_on_active_set(h, g, a, u, lbx, active) is not None  # the returned set is certified
        np.testing.assert_allclose(h @ z + g + a.T @ lam_a + lam_x, 0.0, atol=1e-9)
    assert found >= 10, found
    res = repair_active_set(h, g, a, u, lbx, ActiveSet(np.zeros(0, int), np.zeros(0, int)), max_changes=20)
    assert res is not None
    np.testing.assert_allclose(res[0], z_ref, atol=1e-7)


def test_repair_with_zero_changes_is_the_plain_certificate() -> None:
    h, g, a, u, lbx = _random_qp(3)
    for rows in itertools.combinations(range(7), 2):
        guess = ActiveSet(np.array(rows, int), np.zeros(0, int))
        plain = solve_on_active_set(h, g, a, u, lbx, guess)
        repaired = repair_active_set(h, g, a, u, lbx, guess, max_changes=0)
        assert (plain is None) == (repaired is None)
        if plain is not None:
            np.testing.assert_array_equal(plain[0], repaired[0])


def test_shifted_active_set_carries_the_walk_without_the_solver() -> None:
    """Across knot shifts (every dt) and step changes the shifted, repaired active set is certified in
    almost every solve; the plans equal the solver's (checked against no reuse above)."""
    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    cfg = MpcConfig()
    mpc = Mpc(cfg)
    sols = []
    for t in np.arange(0.0, 2.0, 0.01):
        ref = gait.mpc_reference(t, cfg.problem)
        sols.append(mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0], ref))
    assert not any(s.fallback for s in sols), {s.status for s in sols}
    n_solver = sum("reused" not in s.solver_status for s in sols[1:])
    assert n_solver <= 0.02 * len(sols), n_solver


def test_banded_kkt_solve_equals_the_dense_one_on_the_sparse_mpc_qp() -> None:
    """Same working set, same QP: the stage-ordered banded LU and the dense LU agree; the bandwidth does
    not grow with the horizon."""
    from controller.mpc.active_set import BandedKkt

    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    bands = {}
    for k in (8, 32):
        cfg = MpcConfig(problem=MpcProblemConfig(horizon_knots=k),
                        solver=MpcSolverConfig(formulation="sparse"))
        mpc = Mpc(cfg)
        ref = gait.mpc_reference(0.73, cfg.problem)
        sol = mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, 0.1], ref)
        assert sol.ok, sol.status
        prob = mpc.problem
        p_full, q, a, _, up = prob.matrices(mpc._p)
        eq = np.arange(prob.rows["init"].start, prob.rows["dyn"].stop)
        a_cols = np.repeat(np.arange(prob.n_var), np.diff(prob.a_indptr))
        banded = BandedKkt(p_full, prob.a_indices, a_cols, prob.var_stage, prob.row_stage)
        banded.a_values = a.data.copy()  # CSC order = the pattern's order
        rng = np.random.default_rng(k)
        ineq = np.arange(prob.rows["zmp"].start, prob.n_con)
        for _ in range(3):
            rows = np.sort(rng.choice(ineq, size=k // 2, replace=False))
            free = np.flatnonzero(rng.random(prob.n_var) < 0.9)
            w = np.r_[eq, rows]
            rhs = rng.normal(size=free.size + w.size)
            x_band = banded.solve(w, free, rhs)
            kkt = np.block([[p_full.toarray()[np.ix_(free, free)], a.toarray()[np.ix_(w, free)].T],
                            [a.toarray()[np.ix_(w, free)], np.zeros((w.size, w.size))]])
            if np.linalg.cond(kkt) > 1e10:
                continue
            np.testing.assert_allclose(x_band, np.linalg.solve(kkt, rhs), rtol=1e-8, atol=1e-8)
        # the certified repair from the banded solve gives the solver's ZMPs
        guess = ActiveSet(np.zeros(0, int), np.flatnonzero(np.isfinite(prob.lbx)))
        res = repair_active_set(None, q, None, up, prob.lbx, guess, max_changes=100, eq_rows=eq,
                                banded=banded)
        assert res is not None
        np.testing.assert_allclose(res[0][prob.var["U"]].reshape(k, 2), sol.zmp, atol=1e-9)
        bands[k] = banded
    assert bands[8]._var_stage.size < bands[32]._var_stage.size


def test_sparse_banded_and_condensed_plans_agree_in_closed_loop() -> None:
    """The sparse form (cold start by repair, banded reuse) and the condensed one give the same ZMP plans
    over knot shifts and steps with a lateral disturbance; the QP solver runs only for the rare working
    sets the one-change repair cannot reach (degenerate corners)."""
    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    plans, statuses = {}, {}
    for form in ("sparse", "condensed"):
        cfg = MpcConfig(solver=MpcSolverConfig(formulation=form))
        mpc = Mpc(cfg)
        sols = []
        for t in np.arange(0.0, 1.2, 0.01):
            ref = gait.mpc_reference(t, cfg.problem)
            sols.append(mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, 0.05 * np.sin(7 * t)], ref))
        plans[form] = np.array([s.zmp for s in sols])
        statuses[form] = [s.solver_status for s in sols]
        assert not any(s.fallback for s in sols)
    np.testing.assert_allclose(plans["sparse"], plans["condensed"], atol=1e-8)
    assert "reused" in statuses["sparse"][0]  # the cold start, without daqp
    for form in ("sparse", "condensed"):
        by_solver = [s for s in statuses[form][1:] if "reused" not in s]
        assert len(by_solver) <= 0.03 * len(statuses[form]), by_solver
    # daqp's proximal iterations on the sparse form are polished on their active set (condensed: exact)
    assert all("polished" in s for s in statuses["sparse"] if "reused" not in s)


def test_auto_formulation_switches_by_horizon_and_daqp_solves_the_sparse_form() -> None:
    assert MpcConfig().qp_form == "condensed"
    assert MpcConfig(problem=MpcProblemConfig(horizon_knots=25)).qp_form == "sparse"
    assert MpcSolverConfig(sparse_above_knots=30).qp_form(25) == "condensed"
    assert not Mpc(MpcConfig(problem=MpcProblemConfig(horizon_knots=32))).problem.condensed
    # without the reuse the sparse form goes to daqp (proximal iterations: semidefinite Hessian)
    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    cfg = MpcConfig(problem=MpcProblemConfig(horizon_knots=8),
                    solver=MpcSolverConfig(formulation="sparse", reuse_active_set=False))
    ref = gait.mpc_reference(0.31, cfg.problem)
    sol = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    condensed = MpcConfig(problem=cfg.problem, solver=MpcSolverConfig(formulation="condensed"))
    best = Mpc(condensed).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    assert sol.ok and "daqp" in sol.solver_status, sol.status
    np.testing.assert_allclose(sol.zmp, best.zmp, atol=1e-6)
