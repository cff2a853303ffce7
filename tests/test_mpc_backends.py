"""The QP backends behind one interface: each returns a BackendResult that is the QP's KKT point.

Every backend gets the same numbers of one MPC QP (a LIP gait pushed sideways, so that ZMP and MoS rows are
active); their results satisfy the KKT conditions of that QP (CasADi's sign convention: P z + q + A' lam_a
+ lam_x = 0, lam_a > 0 only on rows at their upper bound, lam_x < 0 only on variables at their lower
bound) and agree with each other.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import BACKENDS, Mpc, MpcConfig, MpcSolverConfig
from controller.mpc.backends import (
    BACKEND_CLASSES,
    ActiveSetFirst,
    BackendResult,
    DaqpBackend,
    OsqpBackend,
    QpNumbers,
    make_backend,
)

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
TIGHT = {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200000, "polish": True}


def _numbers(cfg: MpcConfig, t0_s: float = 0.83) -> tuple[Mpc, QpNumbers]:
    """The numbers of one QP, from a state 2 cm and 0.25 m/s off the reference (constraints active)."""
    mpc = Mpc(cfg)
    ref = GAIT.mpc_reference(t0_s, cfg.problem)
    pos, vel = ref.com_pos_w[0] + [0.0, 0.02], ref.com_vel_w[0] + [0.0, 0.25]
    omega = ref.omega_rps(cfg.problem.gravity_mps2)
    mpc._pack(pos, vel, ref, omega, cfg.problem.mos_margin_m, ref.zmp_w[0])
    q, a_nz, lower, upper, p_upper_nz, p_full_nz = mpc.problem.evaluate(mpc._p)
    return mpc, QpNumbers(t_s=ref.t_s.copy(), q=q, a_nz=a_nz, lower=lower, upper=upper,
                          p_upper_nz=p_upper_nz, p_full_nz=p_full_nz)


def _kkt_residuals(mpc: Mpc, numbers: QpNumbers, res: BackendResult) -> dict[str, float]:
    """Stationarity [abs], primal feasibility [abs] and complementarity (relative to the largest
    multiplier) of a result."""
    p_full, _, a, _, _ = mpc.problem.matrices(mpc._p)
    z, lam_a = res.z, res.lam_a
    grad = p_full @ z + numbers.q + a.T @ lam_a
    lbx = mpc.problem.lbx
    if res.lam_x is None:  # a backend without variable bounds: the slack bounds are rows
        assert not np.isfinite(lbx).any()
        lam_x = np.zeros_like(z)
    else:
        lam_x = res.lam_x
    az = a @ z
    lo_gap, up_gap = az - numbers.lower, numbers.upper - az
    x_gap = np.where(np.isfinite(lbx), z - lbx, 0.0)
    # complementarity relative to the largest multiplier (the exact L1 slack weights make them ~1e5)
    scale = max(1.0, float(np.abs(lam_a).max()), float(np.abs(lam_x).max()))
    comp = max(np.max(np.abs(np.maximum(lam_a, 0.0) * np.minimum(up_gap, 1.0))),
               np.max(np.abs(np.minimum(lam_a, 0.0) * np.minimum(lo_gap, 1.0))),
               np.max(np.abs(np.minimum(lam_x, 0.0) * np.minimum(x_gap, 1.0))))
    return {
        "stationarity": float(np.abs(grad + lam_x).max()),
        "primal": float(max(0.0, -lo_gap.min(), -up_gap.min(), np.max(lbx - z))),
        "complementarity": float(comp) / scale,
    }


def test_every_configured_backend_has_one_class_named_after_it() -> None:
    assert tuple(BACKEND_CLASSES) == BACKENDS
    cfg = MpcConfig(solver=MpcSolverConfig(formulation="sparse", backend="osqp"))
    mpc = Mpc(cfg)
    for name, cls in BACKEND_CLASSES.items():
        backend = cls(mpc.problem, dataclasses.replace(cfg.solver, backend=name))
        assert backend.name == name
    assert isinstance(mpc.backend, OsqpBackend)  # direct OSQP: no active-set path (no bound multipliers)
    default = Mpc()
    assert isinstance(default.backend, ActiveSetFirst) and isinstance(default.backend.fallback, DaqpBackend)
    assert default.backend.name == "casadi:daqp"


@pytest.mark.parametrize("backend", ["casadi:daqp", "casadi:qpoases", "casadi:highs", "casadi:osqp"])
def test_each_conic_backend_returns_the_kkt_point_of_the_condensed_qp(backend: str) -> None:
    solver = MpcSolverConfig(formulation="condensed", backend=backend, reuse_active_set=False, **TIGHT)
    mpc, numbers = _numbers(MpcConfig(solver=solver))
    res = BACKEND_CLASSES[backend](mpc.problem, solver).solve(numbers, None)
    assert res.ok, res.status
    assert res.z.shape == (mpc.problem.n_var,) and res.lam_a.shape == (mpc.problem.n_con,)
    kkt = _kkt_residuals(mpc, numbers, res)
    tol = 1e-5 if backend == "casadi:osqp" else 1e-7  # ADMM vs active-set / interior-point accuracy
    assert max(kkt.values()) < tol, kkt
    # the reference: daqp (exact active-set solver); all agree on the optimum
    ref_solver = MpcSolverConfig(formulation="condensed", reuse_active_set=False)
    exact = DaqpBackend(mpc.problem, ref_solver).solve(numbers, None)
    np.testing.assert_allclose(res.z, exact.z, atol=1e-4 if backend == "casadi:osqp" else 1e-6)
    assert np.any(exact.lam_a > 1e-6), "the test QP must have active rows"


def test_direct_osqp_returns_the_kkt_point_of_the_sparse_qp() -> None:
    solver = MpcSolverConfig(formulation="sparse", backend="osqp", **TIGHT)
    mpc, numbers = _numbers(MpcConfig(solver=solver))
    res = OsqpBackend(mpc.problem, solver).solve(numbers, None)
    assert res.ok and res.lam_x is None, res.status
    kkt = _kkt_residuals(mpc, numbers, res)
    assert max(kkt.values()) < 1e-5, kkt


@pytest.mark.parametrize("formulation", ["condensed", "sparse"])
def test_active_set_path_certifies_its_result_and_reuses_it(formulation: str) -> None:
    """First call: the fallback (daqp) solves, its active set is kept (sparse: polished on it); second
    call on the same numbers: the set is certified without the solver, to the same optimum."""
    solver = MpcSolverConfig(formulation=formulation)
    mpc, numbers = _numbers(MpcConfig(solver=solver))
    path = make_backend(mpc.problem, solver)
    assert isinstance(path, ActiveSetFirst)
    first = path.solve(numbers, None)
    assert first.ok
    if formulation == "sparse":  # no previous set: the cold guess is repaired first
        assert "KKT-certified" in first.status or "polished" in first.status, first.status
    else:
        assert first.status.startswith("daqp 1"), first.status
    again = path.solve(numbers, None)
    assert again.status == "active set reused (KKT-certified)" and again.iterations == 0
    np.testing.assert_allclose(again.z, first.z, atol=1e-9)
    assert max(_kkt_residuals(mpc, numbers, again).values()) < 1e-8
    path.reset()  # forgets the set: the next solve starts from nothing (rows are active: not certified as is)
    after_reset = path.solve(numbers, None)
    assert after_reset.status != "active set reused (KKT-certified)", after_reset.status
    np.testing.assert_allclose(after_reset.z, first.z, atol=1e-6)


def test_recover_rebuilds_a_conic_solver_and_failures_are_reported_not_raised() -> None:
    solver = MpcSolverConfig(formulation="condensed", backend="casadi:qpoases", reuse_active_set=False,
                             max_iter=1)
    mpc, numbers = _numbers(MpcConfig(solver=solver))
    backend = BACKEND_CLASSES["casadi:qpoases"](mpc.problem, solver)
    res = backend.solve(numbers, None)
    assert not res.ok and backend.built, res.status
    backend.recover()
    assert not backend.built
    backend.config = dataclasses.replace(solver, max_iter=1000)
    assert backend.solve(numbers, None).ok and backend.built
