"""Bridge from the saddle-space planner: knots, heights, polygons; the MPC follows a real plan."""

from __future__ import annotations

import numpy as np
import pytest

from controller.mpc import Mpc, MpcConfig, mpc_reference_from_plan
from controller.mpc_model import lip_flow
from reference import GaitRequest, Plan, WalkerGeometry, plan


@pytest.fixture(scope="module")
def the_plan() -> Plan:
    return plan(GaitRequest(), WalkerGeometry())


def test_reference_from_plan_samples_the_plan_at_the_knots(the_plan: Plan) -> None:
    cfg = MpcConfig()
    ref = mpc_reference_from_plan(the_plan, 1.234, cfg)
    s = the_plan.sample(ref.t_s)
    assert ref.t_s[0] == 1.234 and ref.t_s[1] == pytest.approx(1.3) and ref.n_knots == 16
    np.testing.assert_array_equal(ref.com_pos_w, s.com_w[:, :2])
    np.testing.assert_array_equal(ref.zmp_w, s.zmp_ref_w)
    omega = ref.omega_rps(9.81)
    np.testing.assert_allclose(omega, np.sqrt((9.81 + s.com_acc_w[:, 2]) / s.com_w[:, 2]), rtol=1e-12)
    # the plan's ZMP reference lies in its own support polygon at every knot
    margin = np.min(ref.support_b - np.einsum("krj,kj->kr", ref.support_a, ref.zmp_w), axis=1)
    assert margin.min() >= -1e-9
    assert ref.bos_a.shape == (17, cfg.n_bos_rows, 2)


def test_mpc_follows_the_plan_on_the_lip(the_plan: Plan) -> None:
    """2 s of the default plan (0.4 m/s), replanned every 10 ms on the exact LIP plant."""
    cfg = MpcConfig()
    mpc = Mpc(cfg)
    s = the_plan.sample(0.0)
    pos, vel = s.com_w[0, :2], s.com_vel_w[0, :2]
    for j in range(200):
        ref = mpc_reference_from_plan(the_plan, 0.01 * j, cfg)
        sol = mpc.solve(pos, vel, ref)
        assert not sol.fallback and sol.zmp_margin_m.min() >= -1e-6
        assert np.linalg.norm(pos - ref.com_pos_w[0]) < 0.05
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], 0.01)
