"""Active-set reuse: the KKT certificate accepts exactly the optimal working set."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from controller.mpc import Mpc, MpcConfig
from controller.mpc_active_set import ActiveSet, repair_active_set, solve_on_active_set
from controller.mpc_lip_gait import LipGait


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
        cfg = MpcConfig(reuse_active_set=reuse, constraint_set=constraint_set)
        mpc = Mpc(cfg)
        sols = []
        for t in np.arange(0.0, 1.5, 0.01):
            ref = gait.mpc_reference(t, cfg)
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
        ref = gait.mpc_reference(t, cfg)
        sols.append(mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0], ref))
    assert not any(s.fallback for s in sols), {s.status for s in sols}
    n_solver = sum("reused" not in s.solver_status for s in sols[1:])
    assert n_solver <= 0.02 * len(sols), n_solver
