"""The swing ZMP shift (``controller.walk.swing_zmp``): the MPC's support rows and ZMP reference moved by
the gain times the planned swing foot's acceleration, exactly; nothing moves in double support or at 0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.mpc import MpcProblemConfig, mpc_reference_from_plan
from controller.walk.swing_zmp import SwingZmpShift, shift_for_swing
from reference import GaitRequest, WalkerGeometry, plan
from reference.errors import InvalidParameterError
from robots import ROBOT_CONFIGS

GAIN_S2 = -0.005  # the G1's (robots/config.py)


@pytest.fixture(scope="module")
def walk_plan():
    return plan(GaitRequest(speed_mps=0.4, n_steps=4), WalkerGeometry())


def test_support_rows_and_zmp_move_by_the_gain_times_the_swing_acceleration(walk_plan) -> None:
    step = walk_plan.footsteps[1]  # the right foot swings (the second footstep)
    t0 = step.t_liftoff_s + 0.05  # in its single support: the first intervals have a swing foot
    ref = mpc_reference_from_plan(walk_plan, t0, MpcProblemConfig())
    out = shift_for_swing(walk_plan, ref, GAIN_S2)
    t = ref.t_s
    mid = np.r_[0.5 * (t[:-1] + t[1:]), t[-1]]
    s = walk_plan.sample(mid)
    acc = np.zeros((len(t), 2))
    for k, (left_down, right_down) in enumerate(zip(s.left_in_contact, s.right_in_contact, strict=True)):
        for side, down in (("left", left_down), ("right", right_down)):
            if not down:  # the swing foot of interval k
                acc[k] = walk_plan.sample_foot(side, mid[k : k + 1])[2][0, :2]
    shift = GAIN_S2 * acc
    swinging = ~(s.left_in_contact & s.right_in_contact)
    assert swinging[0] and not swinging.all()  # the horizon holds single and double support
    assert np.abs(acc[swinging]).max() > 1.0  # a swing foot accelerating by m/s^2: a shift of mm
    np.testing.assert_allclose(out.zmp_w, ref.zmp_w + shift, atol=1e-12)
    # a contact ZMP p inside the old polygon by m is the effective ZMP p + d inside the new one by m
    rng = np.random.default_rng(0)
    p = rng.normal(scale=0.1, size=(len(t), 2))
    old = ref.support_b - np.einsum("kij,kj->ki", ref.support_a, p)
    new = out.support_b - np.einsum("kij,kj->ki", out.support_a, p + shift)
    np.testing.assert_allclose(new, old, atol=1e-12)
    # in double support nothing moves
    np.testing.assert_array_equal(out.support_b[~swinging], ref.support_b[~swinging])
    np.testing.assert_array_equal(out.zmp_w[~swinging], ref.zmp_w[~swinging])


def test_zero_gain_leaves_the_reference_and_bad_gains_are_named(walk_plan) -> None:
    ref = mpc_reference_from_plan(walk_plan, walk_plan.footsteps[0].t_liftoff_s + 0.1, MpcProblemConfig())
    out = shift_for_swing(walk_plan, ref, 0.0)
    np.testing.assert_array_equal(out.support_b, ref.support_b)
    np.testing.assert_array_equal(out.zmp_w, ref.zmp_w)
    for bad in (math.nan, math.inf):
        with pytest.raises(InvalidParameterError, match="swing_zmp_gain_s2"):
            SwingZmpShift(bad)
        with pytest.raises(InvalidParameterError, match="swing_zmp_gain_s2"):
            ROBOT_CONFIGS["g1"].__class__(**{**ROBOT_CONFIGS["g1"].__dict__, "swing_zmp_gain_s2": bad})
    # the G1 and iCub shift (their brisk walks need it); Talos' walk is the plain LIP's
    assert ({n for n, c in ROBOT_CONFIGS.items() if c.swing_zmp_gain_s2 != 0.0}
            == {"g1", "g1_full", "icub", "icub_full"})
