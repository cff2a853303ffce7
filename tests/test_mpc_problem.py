"""The parametric QP built with CasADi: dynamics rows, MoS rows, cost, pattern per constraint set."""

from __future__ import annotations

import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import CONSTRAINT_SETS, Mpc, MpcConfig, MpcProblemConfig, MpcSolverConfig, build_problem
from controller.mpc.model import lip_flow, lip_rollout
from reference.bos import xcom

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
SPARSE = MpcConfig(solver=MpcSolverConfig(formulation="sparse", backend="osqp"))
CONDENSED = MpcConfig(solver=MpcSolverConfig(formulation="condensed"))


def _packed(cfg: MpcConfig, t0: float, margin: float = 0.01):
    mpc = Mpc(cfg)
    ref = GAIT.mpc_reference(t0, cfg.problem)
    pos, vel = ref.com_pos_w[0] + [0.01, -0.02], ref.com_vel_w[0] + [0.05, 0.1]
    omega = ref.omega_rps(cfg.problem.gravity_mps2)
    mpc._pack(pos, vel, ref, omega, margin, ref.zmp_w[0])
    return mpc.problem, mpc._p.copy(), ref, pos, vel, omega


def _z_from(problem, pos, vel, zmp, omega, ref, slack=0.0):
    k = problem.config.problem.horizon_knots
    c, cd = lip_rollout(pos, vel, zmp, omega[:k], np.diff(ref.t_s))
    z = np.zeros(problem.n_var)
    if "X" in problem.var:
        z[problem.var["X"]] = np.hstack([c, cd]).ravel()
        z[problem.var["U"]] = zmp.ravel()
    else:  # condensed: offsets of the ZMPs from the XCoM
        z[problem.var["U"]] = (zmp - xcom(c[:-1], cd[:-1], omega[:k])).ravel()
    for name in ("s_zmp", "s_mos", "s_term"):
        if name in problem.var:
            z[problem.var[name]] = slack
    return z, c, cd


@pytest.mark.parametrize("t0", [0.0, 0.37, 4.93])
def test_dynamics_rows_hold_exactly_on_the_exact_lip_rollout(t0: float) -> None:
    problem, p, ref, pos, vel, omega = _packed(SPARSE, t0)
    rng = np.random.default_rng(1)
    zmp = ref.zmp_w[:-1] + rng.normal(scale=0.02, size=(16, 2))
    z, _, _ = _z_from(problem, pos, vel, zmp, omega, ref)
    _, _, a, lo, up = problem.matrices(p)
    r = a @ z
    for block in ("init", "dyn"):
        sl = problem.rows[block]
        np.testing.assert_allclose(r[sl], lo[sl], atol=1e-12)
        np.testing.assert_array_equal(lo[sl], up[sl])
    # a perturbed state violates them
    z[problem.var["X"].start + 9] += 1e-3
    assert np.max(np.abs((a @ z - lo)[problem.rows["dyn"]])) > 5e-4


@pytest.mark.parametrize("cfg", [SPARSE, CONDENSED], ids=["sparse", "condensed"])
def test_mos_rows_are_the_xcom_margin_to_the_shrunk_bos(cfg: MpcConfig) -> None:
    """In the condensed QP this also checks that the eliminated states are the exact LIP rollout."""
    margin = 0.013
    problem, p, ref, pos, vel, omega = _packed(cfg, 0.42, margin)
    z, c, cd = _z_from(problem, pos, vel, ref.zmp_w[:-1], omega, ref, slack=0.002)
    _, _, a, _, up = problem.matrices(p)
    sl = problem.rows["mos"]
    slack_minus_margin = (up - a @ z)[sl]  # = b - M xi + s
    nb = problem.config.problem.n_bos_rows
    xi = xcom(c, cd, omega)
    expected = []
    for k in range(1, 17):
        for j in (k, k - 1):
            expected.append(ref.bos_b[j] - margin - ref.bos_a[j] @ xi[k] + 0.002)
    np.testing.assert_allclose(slack_minus_margin, np.concatenate(expected), atol=1e-12)
    assert slack_minus_margin.size == 2 * 16 * nb


@pytest.mark.parametrize("cfg", [SPARSE, CONDENSED], ids=["sparse", "condensed"])
def test_zmp_rows_are_the_support_polygon_of_each_interval(cfg: MpcConfig) -> None:
    problem, p, ref, pos, vel, omega = _packed(cfg, 1.01)
    zmp = ref.zmp_w[:-1] + 0.03
    z, _, _ = _z_from(problem, pos, vel, zmp, omega, ref)
    _, _, a, _, up = problem.matrices(p)
    sl = problem.rows["zmp"]
    expected = np.concatenate([ref.support_b[k] - ref.support_a[k] @ zmp[k] for k in range(16)])
    np.testing.assert_allclose((up - a @ z)[sl], expected, atol=1e-12)


@pytest.mark.parametrize("cfg", [SPARSE, CONDENSED], ids=["sparse", "condensed"])
def test_cost_matches_an_independent_numpy_evaluation(cfg: MpcConfig) -> None:
    problem, p, ref, pos, vel, omega = _packed(cfg, 0.66)
    p_full, q, _, _, _ = problem.matrices(p)
    assert abs(p_full - p_full.T).max() < 1e-12
    assert np.linalg.eigvalsh(p_full.toarray()).min() > -1e-9

    pc = cfg.problem

    def numpy_cost(z: np.ndarray) -> float:
        u = z[problem.var["U"]].reshape(16, 2).copy()
        if "X" in problem.var:
            x = z[problem.var["X"]].reshape(17, 4)
        else:  # ZMP = XCoM + offset, rolled out knot by knot
            x = np.zeros((17, 4))
            x[0] = np.r_[pos, vel]
            for k in range(16):
                u[k] += xcom(x[k, :2], x[k, 2:], omega[k])
                c1, v1, _ = lip_flow(x[k, :2], x[k, 2:], u[k], omega[k], ref.t_s[k + 1] - ref.t_s[k])
                x[k + 1] = np.r_[c1, v1]
        f = 0.0
        for k in range(1, 17):
            s = pc.w_terminal_scale if k == 16 else 1.0
            f += s * (pc.w_com_pos * np.sum((x[k, :2] - ref.com_pos_w[k]) ** 2)
                      + pc.w_com_vel * np.sum((x[k, 2:] - ref.com_vel_w[k]) ** 2))
        prev = ref.zmp_w[0]
        for k in range(16):
            f += pc.w_zmp * np.sum((u[k] - ref.zmp_w[k]) ** 2) + pc.w_zmp_rate * np.sum((u[k] - prev) ** 2)
            prev = u[k]
        for name, w in (("s_zmp", pc.slack_weight_zmp), ("s_mos", pc.slack_weight_mos)):
            s = z[problem.var[name]]
            f += w * s.sum() + 0.5 * pc.slack_quadratic_weight * np.sum(s**2)
        return f

    rng = np.random.default_rng(7)
    z1, z2 = rng.normal(size=problem.n_var) * 0.1, rng.normal(size=problem.n_var) * 0.1
    qp = [0.5 * z @ (p_full @ z) + q @ z for z in (z1, z2)]
    assert qp[0] - qp[1] == pytest.approx(numpy_cost(z1) - numpy_cost(z2), rel=1e-9)


@pytest.mark.parametrize("constraint_set", CONSTRAINT_SETS)
def test_row_blocks_follow_the_constraint_set(constraint_set: str) -> None:
    problem = build_problem(MpcConfig(problem=MpcProblemConfig(constraint_set=constraint_set),
                                      solver=SPARSE.solver))
    k, ns, nb = 16, 8, 4
    assert set(problem.rows) >= {"init", "dyn", "slack"}
    assert ("zmp" in problem.rows) == (constraint_set != "none")
    assert ("mos" in problem.rows) == ("mos" in constraint_set)
    assert ("term" in problem.rows) == ("terminal" in constraint_set)
    n_slack = k * (constraint_set != "none") + k * ("mos" in constraint_set) + ("terminal" in constraint_set)
    assert problem.n_var == 4 * (k + 1) + 2 * k + n_slack
    n_rows = 4 + 4 * k + ns * k * (constraint_set != "none") + 2 * nb * k * ("mos" in constraint_set)
    n_rows += ns * ("terminal" in constraint_set) + n_slack
    assert problem.n_con == n_rows
    assert np.all(np.isneginf(problem.lbx))
    # with a solver that takes variable bounds the slacks' s >= 0 are bounds, not rows
    bounded = build_problem(MpcConfig(problem=MpcProblemConfig(constraint_set=constraint_set),
                                      solver=CONDENSED.solver))
    assert bounded.n_con == n_rows - n_slack - 4 - 4 * k
    np.testing.assert_array_equal(bounded.lbx, np.r_[np.full(2 * k, -np.inf), np.zeros(n_slack)])


def test_pattern_is_fixed_across_parameters() -> None:
    """Axis-aligned polygons make some entries exactly 0, the pattern (and the nonzero count) stays."""
    cfg = SPARSE
    p1 = _packed(cfg, 0.0)[1]
    problem, p2 = _packed(cfg, 2.71)[:2]
    a1, a2 = problem.matrices(p1)[2], problem.matrices(p2)[2]
    assert a1.nnz == a2.nnz == problem.a_indices.size
    assert np.count_nonzero(a1.data == 0.0) > 0  # explicit zeros kept


def test_condensed_and_sparse_problems_have_the_same_optimum() -> None:
    """Same QP, two forms: the optimal ZMPs agree (sparse: polished OSQP; condensed: qpOASES, exact)."""
    sols = []
    for form, backend in (("sparse", "osqp"), ("condensed", "casadi:qpoases")):
        cfg = MpcConfig(solver=MpcSolverConfig(formulation=form, backend=backend, eps_abs=1e-7, eps_rel=1e-7,
                                               max_iter=20000, polish=True))
        mpc = Mpc(cfg)
        ref = GAIT.mpc_reference(0.83, cfg.problem)
        sols.append(mpc.solve(ref.com_pos_w[0] + [0.0, 0.02], ref.com_vel_w[0], ref))
    assert all(s.ok for s in sols), [s.status for s in sols]
    np.testing.assert_allclose(sols[0].zmp, sols[1].zmp, atol=1e-4)


def test_condensed_zmps_and_states_functions_invert_the_parametrisation() -> None:
    problem, p, ref, pos, vel, omega = _packed(CONDENSED, 2.02)
    zmp = ref.zmp_w[:-1] + 0.01
    z, c, cd = _z_from(problem, pos, vel, zmp, omega, ref)
    np.testing.assert_allclose(np.asarray(problem.zmps(p, z)).ravel(), zmp.ravel(), atol=1e-12)
    x = np.asarray(problem.states(p, zmp.ravel())).reshape(17, 4)
    np.testing.assert_allclose(x, np.hstack([c, cd]), atol=1e-12)
