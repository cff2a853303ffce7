"""The MPC in closed loop on the exact LIP (replanned every 10 ms), constraint studies, failure reports.

The plant is the exact LIP (``lip_flow``) driven by the first planned ZMP for 10 ms per solve; the
measured MoS is the XCoM of the plant state against the BoS of the reference at that time.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, MpcSolution, MpcSolverConfig
from controller.mpc.model import lip_flow
from reference.bos import xcom

pytestmark = pytest.mark.slow  # started first under xdist (tests/conftest.py)

# Talos-like: 0.16 m step width, 0.2 x 0.13 m soles, 0.5 s steps; BoS a = 0.10 m, e = 0.15 m
GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
# narrower, quicker steps for the push study: there the plan's own XCoM grazes the BoS
PUSH_GAIT = dataclasses.replace(GAIT, step_width_m=0.14, step_duration_s=0.4)
PERIOD_S = 0.01
TOL_M = 2e-4  # solver tolerance on margins (config.violation_tol_m)


@dataclasses.dataclass
class Run:
    t_s: np.ndarray
    measured_mos_m: np.ndarray
    com_err_m: np.ndarray
    solutions: list[MpcSolution]


def closed_loop(cfg: MpcConfig, t_end_s: float, push_t_s: float | None = None,
                push_vel_mps: tuple[float, float] = (0.0, 0.0), t_start_s: float = 0.0,
                gait: LipGait = GAIT) -> Run:
    mpc = Mpc(cfg)
    s0 = gait.sample(t_start_s)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    ts, mos, err, sols = [], [], [], []
    for j in range(round((t_end_s - t_start_s) / PERIOD_S)):
        t = t_start_s + j * PERIOD_S
        if push_t_s is not None and abs(t - push_t_s) < 1e-9:
            vel = vel + np.asarray(push_vel_mps)
        ref = gait.mpc_reference(t, cfg.problem)
        sol = mpc.solve(pos, vel, ref)
        xi = xcom(pos, vel, sol.omega_rps[0])
        ts.append(t)
        mos.append(np.min(ref.bos_b[0] - ref.bos_a[0] @ xi))
        err.append(np.linalg.norm(pos - ref.com_pos_w[0]))
        sols.append(sol)
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
    return Run(np.array(ts), np.array(mos), np.array(err), sols)


@pytest.fixture(scope="module")
def nominal() -> Run:
    return closed_loop(MpcConfig(problem=MpcProblemConfig(mos_margin_m=0.01)), GAIT.duration_s + 0.5)


def test_nominal_walk_keeps_zmp_in_support_and_xcom_in_shrunk_bos(nominal: Run) -> None:
    assert len(nominal.solutions) == 550  # 10 steps of 0.5 s + 0.5 s standing, every 10 ms
    for sol in nominal.solutions:
        assert not sol.fallback, sol.status
        assert sol.zmp_margin_m.min() >= -1e-6  # every knot's ZMP inside its support polygon
        if "mos" not in sol.violated:  # wherever feasible: XCoM inside the shrunk BoS over each interval
            assert sol.mos_m[1:].min() >= sol.mos_margin_m - TOL_M
            assert sol.mos_interval_m[1:].min() >= sol.mos_margin_m - TOL_M
        else:  # the report is truthful: the slack covers the measured violation
            assert sol.slack_mos.max() >= sol.max_violation_m - TOL_M
    n_ok = sum(s.ok for s in nominal.solutions)
    assert n_ok >= 0.97 * len(nominal.solutions)
    # the plant (not the MPC's prediction) keeps its XCoM inside the unshrunk BoS at every tick
    assert nominal.measured_mos_m.min() > 0.0
    # tracking of the LIP plan, and the walk ends on it, slowing down towards the final ZMP
    assert nominal.com_err_m.max() < 0.06
    assert nominal.com_err_m[-1] < 0.01
    last = nominal.solutions[-1]
    assert np.linalg.norm(last.com_vel[0]) < 0.1
    assert np.linalg.norm(last.com_pos[-1] - GAIT.footsteps_w[-2:].mean(axis=0)) < 0.01


@pytest.mark.parametrize("push_t_s", [2.15, 2.25])
def test_lateral_push_mos_constraint_keeps_xcom_inside_zmp_only_does_not(push_t_s: float) -> None:
    """0.2 m/s inward lateral push mid-stance (left stance of [2.0, 2.4] s).

    Measured (push at 2.2 s): min MoS after the push, ZMP-only -0.025 m, ZMP+MoS (margin 0.01 m) +0.008 m;
    both recover to within 3 cm of the plan. (Outward, +0.2 m/s: ZMP-only falls, min MoS -1.10 m;
    ZMP+MoS recovers with min MoS -0.008 m, reported as "violated:mos" while it lasts.)
    """
    res = {}
    for cs in ("zmp", "zmp+mos"):
        cfg = MpcConfig(problem=MpcProblemConfig(constraint_set=cs, mos_margin_m=0.01))
        run = closed_loop(cfg, push_t_s + 1.5, push_t_s,
                          (0.0, -0.2), t_start_s=push_t_s - 0.5, gait=PUSH_GAIT)
        res[cs] = run.measured_mos_m[run.t_s >= push_t_s].min()
        assert not any(s.fallback for s in run.solutions)
        assert run.com_err_m[-1] < 0.05  # recovered
    assert res["zmp+mos"] >= 0.0, res  # the XCoM never leaves the BoS
    assert res["zmp"] < -0.01, res  # ... which ZMP-only constraints let happen


def test_raising_the_margin_raises_the_minimum_mos() -> None:
    mins = []
    for margin in (0.0, 0.01, 0.02):
        cfg = MpcConfig(problem=MpcProblemConfig(mos_margin_m=margin))
        run = closed_loop(cfg, 3.0, 2.25, (0.0, -0.1), t_start_s=1.5)
        mins.append(run.measured_mos_m[run.t_s >= 2.25].min())
        assert mins[-1] >= margin - 2e-3  # measured at 10 ms ticks, planned at knots
    assert mins[0] < mins[1] < mins[2], mins


def test_margin_larger_than_the_bos_is_reported_not_raised() -> None:
    cfg = MpcConfig(problem=MpcProblemConfig(mos_margin_m=0.5))
    ref = GAIT.mpc_reference(1.2, cfg.problem)
    sol = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    assert not sol.fallback and not sol.ok
    assert sol.status == "violated:mos" and sol.violated == ("mos",)
    assert sol.max_violation_m > 0.3  # the BoS is ~0.1 m wide, it cannot hold a 0.5 m margin
    assert sol.slack_mos.max() == pytest.approx(sol.max_violation_m, abs=1e-3)
    assert sol.zmp_margin_m.min() >= -1e-9


def test_unstoppable_push_is_reported_not_raised() -> None:
    cfg = MpcConfig()
    ref = GAIT.mpc_reference(2.25, cfg.problem)
    sol = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, 3.0], ref)
    assert not sol.ok and not sol.fallback
    assert "mos" in sol.violated
    assert sol.max_violation_m > 0.5  # XCoM ~0.9 m outside: no ZMP in the foot brings it back
    assert sol.slack_mos.max() > 0.5
    assert sol.zmp_margin_m.min() >= -1e-9  # the ZMP itself stays physically possible
    assert np.all(np.isfinite(sol.com_pos))


def test_solver_failure_falls_back_to_the_shifted_previous_solution() -> None:
    cfg = MpcConfig(solver=MpcSolverConfig(formulation="sparse", backend="osqp", max_iter=1))
    ref0 = GAIT.mpc_reference(0.0, cfg.problem)
    mpc = Mpc(dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, max_iter=4000)))
    first = mpc.solve(ref0.com_pos_w[0], ref0.com_vel_w[0], ref0)
    assert first.ok
    failing = Mpc(cfg)
    failing._prev, failing._prev_solution = mpc._prev, first  # same warm start
    ref1 = GAIT.mpc_reference(0.01, cfg.problem)
    pos, vel, _ = lip_flow(ref0.com_pos_w[0], ref0.com_vel_w[0], first.zmp[0], first.omega_rps[0], 0.01)
    sol = failing.solve(pos, vel, ref1)
    assert sol.fallback and not sol.ok and sol.status.startswith("failed:")
    # shifted in time: the knot at 0.1 s keeps the previous plan's ZMP of [0.0, 0.1)... [0.1, 0.2)
    np.testing.assert_allclose(sol.zmp[1], first.zmp[1], atol=1e-12)
    # and the trajectory is the exact LIP from the measured state
    p1, v1, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], ref1.t_s[1] - ref1.t_s[0])
    np.testing.assert_allclose(sol.com_pos[1], p1, atol=1e-12)
    np.testing.assert_allclose(sol.com_vel[1], v1, atol=1e-12)


@pytest.mark.parametrize("backend", ["casadi:daqp", "casadi:qpoases"])
def test_solver_recovers_after_a_failure(backend: str) -> None:
    """One iteration / working-set recalculation is too few: the solve fails, reports it, falls back; the
    next solve starts the solver afresh (qpOASES cannot hot-start from an unsolved QP)."""
    cfg = MpcConfig(solver=MpcSolverConfig(max_iter=1, backend=backend))
    mpc = Mpc(cfg)
    ref = GAIT.mpc_reference(0.5, cfg.problem)
    sol = mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    assert sol.fallback and sol.status.startswith("failed:")
    np.testing.assert_allclose(sol.zmp, ref.zmp_w[:-1])  # no previous solution: the ZMP reference
    solver = mpc.backend.fallback  # behind the KKT-certified active-set path
    assert not solver.built  # rebuilt (cold) on the next call
    solver.config = dataclasses.replace(cfg.solver, max_iter=1000)
    assert mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0], ref).ok


def test_warm_start_does_not_change_the_solution() -> None:
    cfg = MpcConfig()
    warm = Mpc(cfg)
    for t in np.arange(0.0, 0.3, 0.01):
        ref = GAIT.mpc_reference(t, cfg.problem)
        sol_w = warm.solve(ref.com_pos_w[0], ref.com_vel_w[0], ref, zmp_prev_w=ref.zmp_w[0])
    sol_c = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref, zmp_prev_w=ref.zmp_w[0])
    assert sol_w.ok and sol_c.ok
    np.testing.assert_allclose(sol_w.zmp, sol_c.zmp, atol=1e-6)


def test_com_reference_follows_the_exact_lip_in_the_first_interval() -> None:
    cfg = MpcConfig()
    ref = GAIT.mpc_reference(0.437, cfg.problem)
    sol = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    pos, vel, acc = sol.com_reference_at(0.437)
    np.testing.assert_allclose(pos, ref.com_pos_w[0], atol=1e-12)
    np.testing.assert_allclose(vel, ref.com_vel_w[0], atol=1e-12)
    np.testing.assert_allclose(acc, sol.com_acc[0], atol=1e-12)
    end = sol.com_reference_at(sol.t_s[1])
    np.testing.assert_allclose(end.pos_w, sol.com_pos[1], atol=1e-12)
    np.testing.assert_allclose(end.vel_w, sol.com_vel[1], atol=1e-12)
    h = 1e-6  # acceleration is the derivative of the velocity (finite difference)
    fd = (sol.com_reference_at(0.46 + h).vel_w - sol.com_reference_at(0.46 - h).vel_w) / (2 * h)
    np.testing.assert_allclose(sol.com_reference_at(0.46).acc_w, fd, atol=1e-6)
    with pytest.raises(Exception, match="t_s"):
        sol.com_reference_at(0.3)


@pytest.mark.parametrize(("formulation", "backend"),
                         [("sparse", "osqp"), ("sparse", "casadi:osqp"), ("condensed", "casadi:daqp")])
def test_backends_agree(formulation: str, backend: str) -> None:
    """Against the default (condensed, qpOASES); OSQP on the sparse form (condensing the unstable LIP
    makes the Hessian ill-conditioned, which first-order OSQP does not cope with to 1e-4)."""
    tight = MpcSolverConfig(formulation=formulation, backend=backend, eps_abs=1e-7, eps_rel=1e-7, polish=True,
                            max_iter=20000)
    cfg = MpcConfig(solver=tight)
    ref = GAIT.mpc_reference(1.73, cfg.problem)
    args = (ref.com_pos_w[0] + [0.0, 0.03], ref.com_vel_w[0], ref)
    sol = Mpc(cfg).solve(*args)
    best = Mpc(MpcConfig()).solve(*args)
    assert sol.ok and best.ok, (sol.status, best.status)
    np.testing.assert_allclose(sol.zmp, best.zmp, atol=5e-4)


def test_terminal_dcm_constraint_holds_when_feasible() -> None:
    cfg = MpcConfig(problem=MpcProblemConfig(constraint_set="zmp+mos+terminal"))
    ref = GAIT.mpc_reference(4.2, cfg.problem)  # horizon ends standing on both feet
    sol = Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, 0.05], ref)
    assert sol.ok, sol.status
    assert np.min(ref.support_b[-1] - ref.support_a[-1] @ sol.xcom[-1]) >= -TOL_M
    assert sol.slack_terminal < TOL_M
