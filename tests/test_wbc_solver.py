"""Static equilibration, the fixed-pattern OSQP handle and the stacked PD rows of the whole-body QP."""

from __future__ import annotations

import dataclasses
import os
import signal
import threading

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from wbc_scenarios import standing_pose, standing_reference

from controller.wbc import Wbc
from controller.wbc.osqp import PatternOsqp
from controller.wbc.problem import QpMatrices
from controller.wbc.scaling import ruiz_scaling
from controller.wbc.tasks import PdRows, RowStack
from robots import ContactWrench, RobotState, load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("talos")


@pytest.fixture(scope="module")
def built(robot):
    """A Wbc after one tick at the nominal stance (its builder holds that tick's QP)."""
    wbc = Wbc(robot)
    contact = dataclasses.replace(ContactWrench.zero(), in_contact=True)
    state = RobotState(0.0, robot.q_nominal.copy(), np.zeros(robot.nv), contact, contact, 0)
    cmd = wbc.step(state, standing_reference(standing_pose(robot)))
    assert cmd.ok
    return wbc


def test_ruiz_equilibrates_the_kkt_matrix(built):
    b = built.builder
    scaling = ruiz_scaling(b.P, b.q, b.A)
    p_s = scaling.d[:, None] * b.P * scaling.d[None, :]
    a_s = scaling.e[:, None] * b.A * scaling.d[None, :]
    col = np.maximum(np.abs(p_s).max(axis=0), np.abs(a_s).max(axis=0))
    row = np.abs(a_s).max(axis=1)
    # before: row norms spread over more than 4 decades (masses, lever arms, unit rows); after: all ~1
    assert np.ptp(np.log10(col)) < 1e-3 and np.ptp(np.log10(row[row > 0])) < 1e-3
    raw_row = np.abs(b.A).max(axis=1)
    assert np.ptp(np.log10(raw_row[raw_row > 0])) > 4.0


def _tight(mats: QpMatrices, **kw) -> np.ndarray:
    solver = PatternOsqp(
        mats, eps_abs=1e-10, eps_rel=1e-10, max_iter=100000, polishing=True, verbose=False, **kw
    )
    res = solver.solve()
    assert res.solved, res.status
    return res.x


def test_scaled_problem_has_the_same_solution(built):
    """x = D x~: the equilibrated QP (OSQP's scaling off) and the raw QP (OSQP's own scaling) agree."""
    b = built.builder
    x_raw = _tight(b.matrices())
    x_scaled = b.unscale_x(_tight(b.scaled_matrices(), scaling=0))
    nv = built.nv
    np.testing.assert_allclose(x_scaled[:nv], x_raw[:nv], atol=1e-4)
    np.testing.assert_allclose(x_scaled[nv:], x_raw[nv:], atol=1e-3 * np.abs(x_raw[nv:]).max())


def test_direct_handle_matches_the_public_interface(built):
    mats = built.builder.scaled_matrices()
    kw = {"scaling": 0, "eps_abs": 1e-8, "eps_rel": 1e-8, "adaptive_rho_interval": 25, "verbose": False}
    direct = PatternOsqp(mats, **kw)
    assert direct.direct
    res = direct.solve()
    public = PatternOsqp(mats, **kw)
    public._ext = None  # force the public wrapper path
    ref = public.solve()
    assert res.solved and ref.solved
    np.testing.assert_array_equal(res.x, ref.x)  # same solver, deterministic settings: bit-identical
    # updating with new numbers (here: a shifted linear cost) gives the new optimum, like a fresh setup
    q2 = mats.q + 0.1
    direct.update(mats.P.data, q2, mats.A.data, mats.l, mats.u)
    fresh = PatternOsqp(dataclasses.replace(mats, q=q2), **kw)
    np.testing.assert_allclose(direct.solve().x, fresh.solve().x, atol=1e-3)


def test_infeasible_problem_is_reported_not_solved():
    p = sp.csc_matrix(np.eye(2))
    a = sp.csc_matrix(np.array([[1.0, 0.0], [1.0, 0.0]]))
    mats = QpMatrices(
        P=p, q=np.zeros(2), A=a, l=np.array([1.0, -np.inf]), u=np.array([np.inf, 0.0]), layout=None
    )
    res = PatternOsqp(mats, verbose=False).solve()
    assert not res.solved and "infeasible" in res.status



def test_a_sigint_during_an_osqp_solve_is_raised_not_swallowed():
    """OSQP swaps in its own SIGINT handler for the length of a solve and returns ``interrupted``; the
    solve must give Ctrl-C back as ``KeyboardInterrupt`` (``reference.errors.raise_if_interrupted``; else
    a walk signalled then runs on). The QP never terminates by itself (termination never checked, 1e9
    iterations), so the signal, sent 0.2 s after the solve is entered, lands inside it; without the check
    the solve returns at once, unsolved."""
    mats = QpMatrices(P=sp.csc_matrix(np.eye(2)), q=np.ones(2), A=sp.csc_matrix(np.eye(2)),
                      l=-np.ones(2), u=np.ones(2), layout=None)
    solver = PatternOsqp(mats, verbose=False, max_iter=10**9, check_termination=0)
    timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
    with pytest.raises(KeyboardInterrupt, match="SIGINT"):
        timer.start()
        solver.solve()
    timer.join()

@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1))
def test_stack_equals_each_block_alone(seed):
    """The vectorised stack computes exactly a_ff + kp e + kd e_dot - Jdot v of every block."""
    rng = np.random.default_rng(seed)
    nv, sizes = 7, (3, 6, 2)
    kp, kd = tuple(rng.uniform(0, 500, 3)), tuple(rng.uniform(0, 50, 3))
    blocks = [
        PdRows(
            rng.normal(size=(k, nv)),
            rng.normal(size=k),
            rng.normal(size=k),
            rng.normal(size=k) if i != 1 else None,
            rng.normal(size=k),
        )
        for i, k in enumerate(sizes)
    ]
    stack = RowStack(sizes, kp, kd, nv)
    stack.evaluate(blocks)
    start = 0
    for blk, k, kp_i, kd_i in zip(blocks, sizes, kp, kd, strict=True):
        np.testing.assert_allclose(stack.target[start : start + k], blk.target(kp_i, kd_i), atol=1e-12)
        np.testing.assert_array_equal(stack.jacobian[start : start + k], blk.jacobian)
        start += k
